// The shape of the thesis's Tables 4.1 and 4.2 for the bundled reference scenes: ms per stereo
// frame at a fixed budget for the default renderer and each speed-up or style turned on alone,
// as a delta against the default; and the dynamic budget's hold on a target. Not a pass/fail
// test: figures go into the issue notes. Data is generated on first use ($XDG_CACHE_HOME/pcvr).
//
//   bench_stereo [--sizes 540x600,1080x1200] [--frames 4] [--budget 300000]
//                [--scenes street_close,street_above,indoor_close,demo_city]
//   bench_stereo --dynamic WIDTH TARGET_MS FRAMES [--scenes street_above]
//   bench_stereo --effects [--sizes ...] [--frames 4] [--budget 300000]
//                [--scenes street_close,...,../shared/data/las/autzen_trim.las]
//
// --effects: each post effect alone and the whole chain, against none: frame ms, the effect's
// own GPU timer ms, and (from a second run with render.accuracy) holes, PSNR and SSIM of the
// left eye against the reference rendering. A scene that is a path (a point cloud file or a
// scene .json) is opened as `pcvr view` would.
//
// Sizes are per eye; a size's height follows the Vive's aspect (hmd.resolution_scale =
// WIDTH / 1080). Frame 0 is a warm-up (shader compilation, uploads) and is not counted.

#include "app/session/Profile.h"
#include "app/session/Scene.h"
#include "app/session/Session.h"
#include "bench/BenchScenes.h"
#include "core/Log.h"
#include "hmd/HmdFactory.h"
#include "hmd/Trace.h"
#include "render/GlContext.h"
#include "scenes/Embedded.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace {

using namespace pcvr;
using bench::bundledScene;
using bench::split;

struct Variant {
    std::string name;
    std::function<void(session::Scene&)> apply;
};

int tables(const std::vector<std::string>& sceneNames, const std::vector<std::string>& sizes,
           std::int64_t frames, std::uint64_t budget) {
    const std::vector<Variant> variants = {
        {"default", [](session::Scene&) {}},
        {"hidden-area mesh", [](session::Scene& s) { s.render.hiddenArea = true; }},
        {"front to back", [](session::Scene& s) { s.nodeOrder = render::NodeOrder::FrontToBack; }},
        {"single-pass stereo",
         [](session::Scene& s) { s.render.stereo = render::StereoMode::SinglePass; }},
        {"adaptive sizes",
         [](session::Scene& s) { s.render.pointSize.mode = render::SizeMode::Adaptive; }},
        {"round splats", [](session::Scene& s) { s.render.primitive = render::Primitive::Round; }},
        {"paraboloids",
         [](session::Scene& s) { s.render.primitive = render::Primitive::Paraboloid; }},
        {"MSAA x4", [](session::Scene& s) { s.render.msaa = 4; }},
    };
    // Frame ms is the wall time of a replayed frame (it waits for the GPU): on llvmpipe the GPU
    // timer queries see only part of the deferred rasterisation, so the wall time is the figure;
    // on a GPU both agree.
    std::cout << "| scene | eye size | variant | frame ms | delta | GPU timer ms | points |\n"
              << "|---|---|---|---|---|---|---|\n";
    for (const std::string& name : sceneNames) {
        auto base = bundledScene(name);
        if (!base) {
            std::cerr << base.error().message() << "\n";
            return 2;
        }
        // The thesis's default: no speed-up on, nodes in priority order.
        base->nodeOrder = render::NodeOrder::Unordered;
        base->budgetPoints = budget;
        for (const std::string& size : sizes) {
            const int width = std::stoi(split(size, 'x')[0]);
            double defaultMs = 0.0;
            // A warm-up run first: llvmpipe compiles shader variants on first use, and the
            // first run of a process also pays for the data's page cache.
            {
                session::Scene warm = *base;
                warm.resolutionScale = width / 1080.0;
                const Status s = bench::runScene(warm, 2, true, [](const session::FrameResult&) {});
                if (!s) {
                    std::cerr << s.error().message() << "\n";
                    return 1;
                }
            }
            for (const Variant& v : variants) {
                session::Scene scene = *base;
                scene.resolutionScale = width / 1080.0;
                v.apply(scene);
                double gpu = 0.0, cpu = 0.0;
                std::uint64_t points = 0;
                int counted = 0;
                const Status s =
                    bench::runScene(scene, frames, true, [&](const session::FrameResult& r) {
                        if (r.frameIndex == 0) return;
                        gpu += r.times.gpuMs;
                        cpu += r.cpuMs;
                        points = r.times.pointsDrawn;
                        ++counted;
                    });
                if (!s) {
                    std::cerr << s.error().message() << "\n";
                    return 1;
                }
                gpu /= std::max(1, counted);
                cpu /= std::max(1, counted);
                if (v.name == "default") defaultMs = cpu;
                char row[256];
                std::snprintf(row, sizeof row, "| %s | %s | %s | %.1f | %+.1f%% | %.1f | %llu |\n",
                              name.c_str(), size.c_str(), v.name.c_str(), cpu,
                              defaultMs > 0 ? 100.0 * (cpu - defaultMs) / defaultMs : 0.0, gpu,
                              static_cast<unsigned long long>(points));
                std::cout << row << std::flush;
            }
        }
    }
    return 0;
}

/** Each effect alone, then all five, against none: cost and what it buys. */
int effects(const std::vector<std::string>& sceneNames, const std::vector<std::string>& sizes,
            std::int64_t frames, std::uint64_t budget) {
    using render::EffectKind;
    const std::vector<std::pair<std::string, std::vector<render::EffectSettings>>> variants = {
        {"none", {}},
        {"fill", {render::effectOf(EffectKind::Fill)}},
        {"edl", {render::effectOf(EffectKind::Edl)}},
        {"ssao", {render::effectOf(EffectKind::Ssao)}},
        {"blur", {render::effectOf(EffectKind::Blur)}},
        {"edges", {render::effectOf(EffectKind::Edges)}},
        {"fill+ssao+edl+blur+edges",
         {render::effectOf(EffectKind::Fill), render::effectOf(EffectKind::Ssao),
          render::effectOf(EffectKind::Edl), render::effectOf(EffectKind::Blur),
          render::effectOf(EffectKind::Edges)}},
    };
    std::cout << "| scene | eye size | effects | frame ms | delta ms | effect GPU ms | holes | "
                 "PSNR dB | SSIM |\n"
              << "|---|---|---|---|---|---|---|---|---|\n";
    for (const std::string& name : sceneNames) {
        auto base = bundledScene(name);
        if (!base) {
            std::cerr << base.error().message() << "\n";
            return 2;
        }
        base->budgetPoints = budget;
        const std::string label = std::filesystem::path(name).stem().string();
        for (const std::string& size : sizes) {
            const int width = std::stoi(split(size, 'x')[0]);
            base->resolutionScale = width / 1080.0;
            (void)bench::runScene(*base, 2, true, [](const session::FrameResult&) {});  // warm-up
            double noneMs = 0.0;
            for (const auto& [vname, fx] : variants) {
                session::Scene scene = *base;
                scene.render.effects = fx;
                double cpu = 0.0, effectGpu = 0.0;
                int counted = 0;
                Status st =
                    bench::runScene(scene, frames, true, [&](const session::FrameResult& r) {
                        if (r.frameIndex == 0) return;
                        cpu += r.cpuMs;
                        for (const render::PassTime& p : r.times.passes)
                            for (const render::EffectSettings& e : fx)
                                if (p.name == render::nameOf(e.kind)) effectGpu += p.gpuMs;
                        ++counted;
                    });
                if (!st) {
                    std::cerr << st.error().message() << "\n";
                    return 1;
                }
                cpu /= std::max(1, counted);
                effectGpu /= std::max(1, counted);
                if (vname == "none") noneMs = cpu;
                // Accuracy from its own run: the reference rendering is not the frame's cost.
                scene.accuracy = true;
                double holes = 0.0, psnr = 0.0, ssim = 0.0;
                int measured = 0;
                st = bench::runScene(scene, 2, true, [&](const session::FrameResult& r) {
                    if (r.frameIndex == 0 || !r.accuracy) return;
                    holes += r.accuracy->holes;
                    psnr += r.accuracy->psnrDb;
                    ssim += r.accuracy->ssim;
                    ++measured;
                });
                if (!st) {
                    std::cerr << st.error().message() << "\n";
                    return 1;
                }
                measured = std::max(1, measured);
                char row[320];
                std::snprintf(row, sizeof row,
                              "| %s | %s | %s | %.1f | %+.1f | %.2f | %.2f%% | %.2f | %.4f |\n",
                              label.c_str(), size.c_str(), vname.c_str(), cpu, cpu - noneMs,
                              effectGpu, 100.0 * holes / measured, psnr / measured,
                              ssim / measured);
                std::cout << row << std::flush;
            }
        }
    }
    return 0;
}

int dynamic(const std::string& name, int width, double targetMs, std::int64_t frames) {
    auto scene = bundledScene(name);
    if (!scene) {
        std::cerr << scene.error().message() << "\n";
        return 2;
    }
    scene->resolutionScale = width / 1080.0;
    scene->budgetMode = session::BudgetMode::Dynamic;
    scene->budgetTargetMs = targetMs;
    scene->budget.minPoints = 10'000;
    scene->budget.maxPoints = 5'000'000;
    std::vector<double> ms;
    std::vector<std::uint64_t> budgets;
    const Status s = bench::runScene(*scene, frames, true, [&](const session::FrameResult& r) {
        ms.push_back(std::max(r.times.gpuMs, r.cpuMs));
        budgets.push_back(r.budget);
    });
    if (!s) {
        std::cerr << s.error().message() << "\n";
        return 1;
    }
    const std::size_t first = std::min<std::size_t>(90, ms.size());  // the first second at 90 Hz
    std::size_t met = 0;
    for (std::size_t i = first; i < ms.size(); ++i) met += ms[i] <= targetMs;
    std::vector<std::uint64_t> last(budgets.begin() + first, budgets.end());
    std::sort(last.begin(), last.end());
    std::printf(
        "dynamic budget, %s, eyes %dx%d, target %.1f ms: %zu frames after the first "
        "second, %.1f%% met the target; budget settled at %llu points (median), first "
        "frame %llu\n",
        name.c_str(), width, static_cast<int>(width * 1200 / 1080), targetMs, ms.size() - first,
        ms.size() > first ? 100.0 * met / (ms.size() - first) : 0.0,
        last.empty() ? 0ull : static_cast<unsigned long long>(last[last.size() / 2]),
        budgets.empty() ? 0ull : static_cast<unsigned long long>(budgets[0]));
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> sceneNames = {"street_close", "street_above", "indoor_close",
                                           "demo_city"};
    std::vector<std::string> sizes = {"540x600", "1080x1200"};
    std::int64_t frames = 4;
    std::uint64_t budget = 300'000;
    bool dyn = false;
    bool fx = false;
    int dynWidth = 320;
    double dynTarget = 11.1;
    std::int64_t dynFrames = 270;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const auto next = [&] { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
        if (a == "--sizes")
            sizes = split(next(), ',');
        else if (a == "--scenes")
            sceneNames = split(next(), ',');
        else if (a == "--frames")
            frames = std::stoll(next());
        else if (a == "--budget")
            budget = std::stoull(next());
        else if (a == "--effects")
            fx = true;
        else if (a == "--dynamic") {
            dyn = true;
            dynWidth = std::stoi(next());
            dynTarget = std::stod(next());
            dynFrames = std::stoll(next());
        } else {
            std::cerr << "usage: see the comment at the top of bench/bench_stereo.cpp\n";
            return 2;
        }
    }
    auto context = bench::benchContext();
    if (!context) return 3;
    if (dyn)
        return dynamic(sceneNames.size() == 4 ? "street_above" : sceneNames[0], dynWidth, dynTarget,
                       dynFrames);
    if (fx) return effects(sceneNames, sizes, frames, budget);
    return tables(sceneNames, sizes, frames, budget);
}
