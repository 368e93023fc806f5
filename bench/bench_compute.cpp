// The compute rasterizer against GL_POINTS, side by side in one run on the same nodes and views:
// ms per stereo frame and points per second for render.method points, compute (basic) and
// compute (high quality), on the bundled reference scenes; and a plain CPU scatter of as many
// points into two eyes of the same size, the machine's own limit for a software rasterizer. Not a
// pass/fail test: figures go into the issue notes. Data is generated on first use
// ($XDG_CACHE_HOME/pcvr).
//
//   bench_compute [--sizes 1080x1200] [--frames 4] [--budgets 300000,3000000]
//                 [--scenes street_close,street_above,indoor_close] [--cpu-points 3000000]
//
// Sizes are per eye; a size's height follows the Vive's aspect (hmd.resolution_scale =
// WIDTH / 1080). Frame 0 is a warm-up (shader compilation, uploads) and is not counted. Points
// per second count a point once per eye it is projected into (FrameTimes::pointsDrawn) over the
// wall time of the frame (a replayed frame waits for the GPU).

#include "app/session/Profile.h"
#include "app/session/Scene.h"
#include "app/session/Session.h"
#include "bench/BenchScenes.h"
#include "core/Log.h"
#include "hmd/HmdFactory.h"
#include "hmd/Trace.h"
#include "render/GlContext.h"
#include "render/RenderPass.h"
#include "scenes/Embedded.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using namespace pcvr;
using bench::bundledScene;
using bench::split;

struct Method {
    std::string name;
    render::RenderMethod method;
    render::ComputeQuality quality;
};

const std::vector<Method> kMethods = {
    {"GL_POINTS", render::RenderMethod::Points, render::ComputeQuality::Basic},
    {"compute basic", render::RenderMethod::Compute, render::ComputeQuality::Basic},
    {"compute high", render::RenderMethod::Compute, render::ComputeQuality::High},
};

/** A plain CPU scatter: n points, each projected into two eyes of width x height and kept where
 *  nearer than what the pixel holds (a packed depth and colour word, relaxed loads and stores, no
 *  read-modify-write: races may lose a point, as a limit it does not matter), on every hardware
 *  thread. Returns eye-points per second. */
double cpuScatter(std::size_t n, int width, int height) {
    struct P {
        float x, y, z;
        std::uint32_t rgba;
    };
    std::vector<P> points(n);
    std::uint32_t state = 1;
    const auto next = [&state] {
        state = state * 1664525u + 1013904223u;
        return (state >> 8) / float(1u << 24);
    };
    for (P& p : points) p = {next() * 8 - 4, next() * 8 - 4, -1 - 20 * next(), state | 0xFF000000u};
    View eye;
    eye.width = width;
    eye.height = height;
    std::array<glm::mat4, 2> mvp;
    for (int e = 0; e < 2; ++e) {
        View v = eye;
        v.eyeInWorld.position.x = e == 0 ? -0.032 : 0.032;
        mvp[e] = render::cameraRelativeMvp(v, glm::dvec3(0.0));
    }
    const std::size_t pixels = static_cast<std::size_t>(width) * height;
    std::vector<std::uint64_t> buffer(2 * pixels, 0);
    const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
    const auto scatter = [&](std::size_t from, std::size_t to) {
        for (std::size_t i = from; i < to; ++i) {
            const P& p = points[i];
            for (int e = 0; e < 2; ++e) {
                const glm::vec4 c = mvp[e] * glm::vec4(p.x, p.y, p.z, 1.0f);
                if (!(c.w > 0.0f) || std::abs(c.x) > c.w || std::abs(c.y) > c.w || c.z > c.w)
                    continue;
                const float inv = 1.0f / c.w;
                const int x =
                    std::min(width - 1, static_cast<int>((c.x * inv * 0.5f + 0.5f) * width));
                const int y =
                    std::min(height - 1, static_cast<int>((c.y * inv * 0.5f + 0.5f) * height));
                std::uint32_t depthBits;
                const float d = c.z * inv;
                std::memcpy(&depthBits, &d, 4);
                const std::uint64_t word = (std::uint64_t{depthBits} << 32) | p.rgba;
                std::atomic_ref<std::uint64_t> pixel(
                    buffer[e * pixels + static_cast<std::size_t>(y) * width + x]);
                if (pixel.load(std::memory_order_relaxed) < word)
                    pixel.store(word, std::memory_order_relaxed);
            }
        }
    };
    double best = 0.0;
    for (int rep = 0; rep < 3; ++rep) {
        const auto start = std::chrono::steady_clock::now();
        std::vector<std::thread> pool;
        for (unsigned t = 0; t < threads; ++t)
            pool.emplace_back(scatter, n * t / threads, n * (t + 1) / threads);
        for (std::thread& t : pool) t.join();
        const double s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        best = std::max(best, 2.0 * n / s);
    }
    return best;
}

int tables(const std::vector<std::string>& sceneNames, const std::vector<std::string>& sizes,
           const std::vector<std::uint64_t>& budgets, std::int64_t frames, double cpuLimit) {
    std::cout << "| scene | eye size | budget | method | frame ms | points pass GPU ms | "
                 "eye-points | M points/s | x GL_POINTS | of CPU scatter |\n"
              << "|---|---|---|---|---|---|---|---|---|---|\n";
    for (const std::string& name : sceneNames) {
        auto base = bundledScene(name);
        if (!base) {
            std::cerr << base.error().message() << "\n";
            return 2;
        }
        for (const std::string& size : sizes) {
            const int width = std::stoi(split(size, 'x')[0]);
            for (const std::uint64_t budget : budgets) {
                double pointsRate = 0.0;
                for (const Method& m : kMethods) {
                    session::Scene scene = *base;
                    scene.resolutionScale = width / 1080.0;
                    scene.budgetPoints = budget;
                    scene.render.method = m.method;
                    scene.render.computeQuality = m.quality;
                    scene.render.msaa = 0;
                    double ms = 0.0, passMs = 0.0;
                    std::uint64_t points = 0;
                    int counted = 0;
                    const Status s =
                        bench::runScene(scene, frames, true, [&](const session::FrameResult& r) {
                            if (r.frameIndex == 0) return;
                            ms += r.cpuMs;
                            for (const render::PassTime& p : r.times.passes)
                                if (p.name == "points") passMs += p.gpuMs;
                            points += r.times.pointsDrawn;
                            ++counted;
                        });
                    if (!s) {
                        std::cerr << s.error().message() << "\n";
                        return 1;
                    }
                    counted = std::max(1, counted);
                    ms /= counted;
                    passMs /= counted;
                    const double perFrame = static_cast<double>(points) / counted;
                    const double rate = ms > 0.0 ? perFrame / (ms / 1000.0) : 0.0;
                    if (m.method == render::RenderMethod::Points) pointsRate = rate;
                    char row[320];
                    std::snprintf(row, sizeof row,
                                  "| %s | %s | %llu | %s | %.1f | %.1f | %.0f | %.1f | %.1fx | "
                                  "%.0f%% |\n",
                                  name.c_str(), size.c_str(),
                                  static_cast<unsigned long long>(budget), m.name.c_str(), ms,
                                  passMs, perFrame, rate / 1e6,
                                  pointsRate > 0.0 ? rate / pointsRate : 0.0,
                                  cpuLimit > 0.0 ? 100.0 * rate / cpuLimit : 0.0);
                    std::cout << row << std::flush;
                }
            }
        }
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> sceneNames = {"street_close", "street_above", "indoor_close"};
    std::vector<std::string> sizes = {"1080x1200"};
    std::vector<std::uint64_t> budgets = {300'000, 3'000'000};
    std::int64_t frames = 4;
    std::size_t cpuPoints = 3'000'000;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const auto next = [&] { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
        if (a == "--sizes") {
            sizes = split(next(), ',');
        } else if (a == "--scenes") {
            sceneNames = split(next(), ',');
        } else if (a == "--frames") {
            frames = std::stoll(next());
        } else if (a == "--budgets") {
            budgets.clear();
            for (const std::string& b : split(next(), ',')) budgets.push_back(std::stoull(b));
        } else if (a == "--cpu-points") {
            cpuPoints = std::stoull(next());
        } else {
            std::cerr << "usage: see the comment at the top of bench/bench_compute.cpp\n";
            return 2;
        }
    }
    auto context = bench::benchContext();
    if (!context) return 3;
    const int width = std::stoi(split(sizes[0], 'x')[0]);
    const double cpuLimit = cpuPoints > 0 ? cpuScatter(cpuPoints, width, width * 1200 / 1080) : 0;
    if (cpuLimit > 0)
        std::printf("plain CPU scatter, %zu points into two %dx%d eyes: %.1f M eye-points/s\n",
                    cpuPoints, width, width * 1200 / 1080, cpuLimit / 1e6);
    return tables(sceneNames, sizes, budgets, frames, cpuLimit);
}
