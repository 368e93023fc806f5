// The compute rasterizer against GL_POINTS, side by side in one run on the same nodes and views:
// ms per stereo frame and points per second for render.method points, compute (basic) and
// compute (high quality), on the bundled reference scenes; and a plain CPU scatter of as many
// points into two eyes of the same size, the machine's own limit for a software rasterizer. Not a
// pass/fail test: figures go into the issue notes. Data is generated on first use
// ($XDG_CACHE_HOME/pcvr).
//
//   bench_compute [--sizes 1080x1200] [--frames 4] [--budgets 300000,3000000]
//                 [--scenes street_close,street_above,indoor_close] [--cpu-points 3000000]
//                 [--methods points,basic,high] [--store-caches LABEL=XDG_CACHE_HOME,...]
//                 [--hidden-area]
//   bench_compute --dynamic TARGET_MS,... [--frames 24] [--scenes ...] [--methods ...]
//                 [--hidden-area]
//   bench_compute --ceiling POINTS [--orders random,morton] [--sizes 1080x1200] [--frames 3]
//
// Sizes are per eye; a size's height follows the Vive's aspect (hmd.resolution_scale =
// WIDTH / 1080). Frame 0 is a warm-up (shader compilation, uploads) and is not counted. Points
// per second count a point once per eye it is projected into (FrameTimes::pointsDrawn) over the
// wall time of the frame (a replayed frame waits for the GPU). For the compute methods the table
// breaks the points pass down by its timed parts (FrameTimes::parts: init, depth, colour or
// blend, resolve), gives the share of batches the second pass skipped (FrameTimes::batches) and
// the point bytes read per eye-point that follow (GL_POINTS: a 16-byte vertex per eye).
// --hidden-area draws every scene with the headset's hidden-area mask (render.hidden_area);
// --store-caches draws each scene from the stores under each cache (stores built in another
// point order, say), side by side; --dynamic lets the budget controller hold each target (0: the
// scene's) and reports the points each method holds; --ceiling times GL_POINTS and compute
// through StereoRenderer against the simplest scatters of the same random or Morton-sorted points
// (one or two views, 1 px; shaders/bench_scatter.comp).

#include "app/session/Profile.h"
#include "app/session/Scene.h"
#include "app/session/Session.h"
#include "bench/BenchScenes.h"
#include "cloud/store/detail/PointOrder.h"
#include "core/Log.h"
#include "hmd/HmdFactory.h"
#include "hmd/Trace.h"
#include "render/GlContext.h"
#include "render/RenderPass.h"
#include "render/StereoRenderer.h"
#include "render/gl/Gl.h"
#include "scenes/Embedded.h"

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

/** n points in view's frustum between 2 and 20 m (as the compute tests' scatteredCloud). With
 *  morton, sorted along a 3D Morton curve (what a store's nodes come close to). */
cloud::PointChunk ceilingCloud(const View& view, std::size_t n, bool morton) {
    std::uint32_t state = 12345;
    const auto next = [&state] {
        state = state * 1664525u + 1013904223u;
        return (state >> 8) / double(1u << 24);
    };
    std::vector<glm::dvec3> pos(n);
    std::vector<glm::u16vec3> rgb(n);
    for (std::size_t i = 0; i < n; ++i) {
        const double d = 2.0 + 18.0 * next();
        const double tx = (2.0 * next() - 1.0) * view.fov.right;
        const double ty = (2.0 * next() - 1.0) * view.fov.up;
        pos[i] = {tx * d, ty * d, -d};
        rgb[i] = {static_cast<std::uint16_t>(next() * 255),
                  static_cast<std::uint16_t>(next() * 255),
                  static_cast<std::uint16_t>(next() * 255)};
    }
    std::vector<std::size_t> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = i;
    if (morton) {
        std::vector<std::uint64_t> code(n);
        for (std::size_t i = 0; i < n; ++i) {
            const glm::dvec3 u = (pos[i] + glm::dvec3(20, 20, 20)) / 40.0 * double(1 << 21);
            code[i] = cloud::detail::mortonCode(std::uint32_t(u.x), std::uint32_t(u.y),
                                                std::uint32_t(u.z));
        }
        std::sort(order.begin(), order.end(),
                  [&](std::size_t a, std::size_t b) { return code[a] < code[b]; });
    }
    cloud::PointChunk chunk;
    chunk.reset(cloud::kRgb);
    for (const std::size_t i : order) {
        chunk.position.push_back(pos[i]);
        chunk.rgb.push_back(rgb[i]);
    }
    return chunk;
}

double seconds(const std::function<void()>& f, int reps) {
    double best = 1e30;
    for (int r = 0; r < reps; ++r) {
        glFinish();
        const auto start = std::chrono::steady_clock::now();
        f();
        glFinish();
        best = std::min(
            best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    return best;
}

/** --ceiling: on the same n points in one (or two) 1080x1200 views, the whole GL_POINTS and
 *  compute paths through StereoRenderer against the simplest scatters (shaders/bench_scatter.comp):
 *  what bounds the compute path on this device, and what each bandwidth idea buys alone. */
int ceiling(std::size_t n, int width, int reps, const std::vector<bool>& orders) {
    const int height = width * 1200 / 1080;
    std::printf(
        "| order | what | views | ms | M point-views/s | bytes read per point |\n"
        "|---|---|---|---|---|---|\n");
    for (const bool morton : orders) {
        const char* order = morton ? "morton" : "random";
        View left;
        left.width = width;
        left.height = height;
        View right = left;
        right.eyeInWorld.position.x = 0.064;
        const std::array<View, 2> views = {left, right};
        const cloud::PointChunk cloud = ceilingCloud(left, n, morton);
        const auto row = [&](const std::string& what, int v, double s, double bytes) {
            std::printf("| %s | %s | %d | %.1f | %.1f | %.0f |\n", order, what.c_str(), v, 1e3 * s,
                        v * n / s / 1e6, bytes);
            std::fflush(stdout);
        };
        for (const render::RenderMethod method :
             {render::RenderMethod::Points, render::RenderMethod::Compute}) {
            render::RenderSettings settings;
            settings.method = method;
            settings.pointSize.px = 1.0f;
            auto r = render::StereoRenderer::create(settings);
            if (!r) {
                std::cerr << r.error().message() << "\n";
                return 1;
            }
            auto empty = render::StereoRenderer::create(settings);
            cloud::PointChunk one;
            one.reset(cloud::kRgb);
            one.position.push_back(cloud.position[0]);
            one.rgb.push_back(cloud.rgb[0]);
            (*empty)->addCloud(one, 8);
            (*r)->addCloud(cloud, 8);
            const std::string name = method == render::RenderMethod::Points
                                         ? "StereoRenderer GL_POINTS"
                                         : "StereoRenderer compute basic";
            for (const int v : {1, 2}) {
                const std::span<const View> span(views.data(), static_cast<std::size_t>(v));
                (*r)->render(span);
                (*empty)->render(span);
                const double fixed = seconds([&] { (*empty)->render(span); }, reps);
                const double s = seconds([&] { (*r)->render(span); }, reps);
                std::printf("| %s | %s, one point (fixed cost) | %d | %.1f | | |\n", order,
                            name.c_str(), v, 1e3 * fixed);
                row(name, v, s, 16);
            }
        }

        // The same points for the raw scatters: 16-byte points and 4-byte 10-10-10 words in
        // batches of the workgroup's size, each with its box.
        const glm::dvec3 origin(0.0);
        struct Packed {
            float offset[3];
            std::uint8_t rgba[4];
        };
        std::vector<Packed> packed(n);
        for (std::size_t i = 0; i < n; ++i) {
            const glm::vec3 p(cloud.position[i] - origin);
            packed[i] = {{p.x, p.y, p.z}, {0, 0, 0, 255}};
        }
        const gl::Buffer points16 = gl::Buffer::create(n * 16, packed.data());
        const glm::mat4 mvp[2] = {render::cameraRelativeMvp(left, origin),
                                  render::cameraRelativeMvp(right, origin)};
        View behind = left;
        behind.eyeInWorld.orientation = glm::angleAxis(glm::pi<double>(), glm::dvec3(0, 1, 0));
        const glm::mat4 away[2] = {render::cameraRelativeMvp(behind, origin),
                                   render::cameraRelativeMvp(right, origin)};
        gl::Buffer depth = gl::Buffer::create(2ull * width * height * 4, nullptr);
        gl::Buffer sink = gl::Buffer::create(n * 4, nullptr);
        for (const int wg : {64, 128, 256}) {
            const std::size_t batches = (n + wg - 1) / wg;
            std::vector<glm::vec4> boxes(2 * batches);
            std::vector<std::uint32_t> words(n);
            for (std::size_t b = 0; b < batches; ++b) {
                glm::vec3 lo(1e30f), hi(-1e30f);
                const std::size_t end = std::min(n, (b + 1) * wg);
                for (std::size_t i = b * wg; i < end; ++i) {
                    const glm::vec3 p(packed[i].offset[0], packed[i].offset[1],
                                      packed[i].offset[2]);
                    lo = glm::min(lo, p);
                    hi = glm::max(hi, p);
                }
                const glm::vec3 step = glm::max(hi - lo, glm::vec3(1e-6f)) / 1023.0f;
                boxes[2 * b] = glm::vec4(lo, -1.0f);
                boxes[2 * b + 1] = glm::vec4(step, 0.0f);
                for (std::size_t i = b * wg; i < end; ++i) {
                    const glm::vec3 p(packed[i].offset[0], packed[i].offset[1],
                                      packed[i].offset[2]);
                    const glm::uvec3 q = glm::min(glm::uvec3(glm::round((p - lo) / step)), 1023u);
                    words[i] = q.x | q.y << 10 | q.z << 20;
                }
            }
            const gl::Buffer points4 = gl::Buffer::create(n * 4, words.data());
            const gl::Buffer boxBuffer = gl::Buffer::create(boxes.size() * 16, boxes.data());
            struct Variant {
                const char* name;
                int layout, write, cull, views;
                bool away = false;  ///< view 0 turned away from every point
                int ppi = 1;        ///< points per invocation
            };
            std::vector<Variant> variants;
            if (wg == 128) {
                variants = {
                    {"16 B, no write", 0, 0, 0, 1},
                    {"16 B, plain store", 0, 1, 0, 1},
                    {"16 B, atomicMax", 0, 2, 0, 1},
                    {"16 B, read + atomicMax", 0, 3, 0, 1},
                    {"16 B, read + atomicMax", 0, 3, 0, 2},
                    {"4 B, no write", 1, 0, 0, 1},
                    {"4 B, read + atomicMax", 1, 3, 0, 1},
                    {"4 B, read + atomicMax", 1, 3, 0, 2},
                    {"4 B, read + atomicMax, batch cull", 1, 3, 1, 2},
                    {"4 B, read + atomicMax, turned away", 1, 3, 0, 1, true},
                    {"4 B, read + atomicMax, batch cull, turned away", 1, 3, 1, 1, true},
                    {"16 B, read + atomicMax, batch flag set", 0, 3, 2, 1, true},
                    {"16 B, read + atomicMax, 8 points per invocation", 0, 3, 0, 1, false, 8}};
            } else {
                variants = {{"16 B, read + atomicMax", 0, 3, 0, 1},
                            {"4 B, read + atomicMax", 1, 3, 0, 1}};
            }
            for (const Variant& v : variants) {
                auto program =
                    gl::Program::fromEmbedded({{GL_COMPUTE_SHADER, "bench_scatter.comp"}},
                                              {{"WG", std::to_string(wg)},
                                               {"VIEWS", std::to_string(v.views)},
                                               {"LAYOUT", std::to_string(v.layout)},
                                               {"WRITE", std::to_string(v.write)},
                                               {"CULL", std::to_string(v.cull)},
                                               {"PPI", std::to_string(v.ppi)}});
                if (!program) {
                    std::cerr << program.error().message() << "\n";
                    return 1;
                }
                program->use();
                const GLuint id = program->id();
                glProgramUniform1ui(id, 0, static_cast<GLuint>(n));
                glProgramUniform2ui(id, 1, width, height);
                glProgramUniformMatrix4fv(id, 2, 2, GL_FALSE,
                                          glm::value_ptr(v.away ? away[0] : mvp[0]));
                glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0,
                                 v.layout == 0 ? points16.id() : points4.id());
                glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, boxBuffer.id());
                glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, depth.id());
                glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 5, sink.id());
                const auto run = [&] {
                    const GLuint zero = 0;
                    glClearNamedBufferData(depth.id(), GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT,
                                           &zero);
                    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
                    glDispatchCompute(static_cast<GLuint>((batches + v.ppi - 1) / v.ppi), 1, 1);
                };
                run();
                const double clear = seconds(
                    [&] {
                        const GLuint zero = 0;
                        glClearNamedBufferData(depth.id(), GL_R32UI, GL_RED_INTEGER,
                                               GL_UNSIGNED_INT, &zero);
                    },
                    reps);
                const double s = std::max(1e-6, seconds(run, reps) - clear);
                row(std::string(v.name) + ", wg " + std::to_string(wg), v.views, s,
                    v.layout == 0 ? 16.0 : 4.0 + 32.0 / wg);
            }
        }
    }
    return 0;
}

/** A store cache to draw the scenes' generated clouds from: a label for the rows and the
 *  XDG_CACHE_HOME it is under (empty: the environment's). */
struct StoreCache {
    std::string label;
    std::string dir;
};

int tables(const std::vector<std::string>& sceneNames, const std::vector<std::string>& sizes,
           const std::vector<std::uint64_t>& budgets, std::int64_t frames, double cpuLimit,
           const std::vector<StoreCache>& caches, const std::vector<Method>& methods,
           bool hiddenArea) {
    std::cout
        << "| scene | eye size | budget | method | frame ms | points pass GPU ms | "
           "of which GPU ms | batches skipped | point bytes read per eye-point | eye-points | "
           "M points/s | x GL_POINTS | of CPU scatter |\n"
        << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const std::string& name : sceneNames) {
        for (const std::string& size : sizes) {
            const int width = std::stoi(split(size, 'x')[0]);
            for (const std::uint64_t budget : budgets) {
                for (const StoreCache& cache : caches) {
                    // A scene names its generated stores in the cache when it is parsed.
                    if (!cache.dir.empty()) setenv("XDG_CACHE_HOME", cache.dir.c_str(), 1);
                    auto base = bundledScene(name);
                    if (!base) {
                        std::cerr << base.error().message() << "\n";
                        return 2;
                    }
                    double pointsRate = 0.0;
                    for (const Method& m : methods) {
                        session::Scene scene = *base;
                        scene.resolutionScale = width / 1080.0;
                        scene.budgetPoints = budget;
                        scene.render.method = m.method;
                        scene.render.computeQuality = m.quality;
                        scene.render.msaa = 0;
                        if (hiddenArea) scene.render.hiddenArea = true;
                        double ms = 0.0, passMs = 0.0;
                        std::uint64_t points = 0, batches = 0, batchesDrawn = 0;
                        std::vector<render::PassTime> parts;  // summed over the frames
                        int counted = 0;
                        const Status s = bench::runScene(
                            scene, frames, true, [&](const session::FrameResult& r) {
                                if (r.frameIndex == 0) return;
                                ms += r.cpuMs;
                                for (const render::PassTime& p : r.times.passes)
                                    if (p.name == "points") passMs += p.gpuMs;
                                for (const render::PassTime& p : r.times.parts) {
                                    auto at = std::find_if(parts.begin(), parts.end(),
                                                           [&](const render::PassTime& q) {
                                                               return q.name == p.name;
                                                           });
                                    if (at == parts.end())
                                        parts.push_back(p);
                                    else
                                        at->gpuMs += p.gpuMs;
                                }
                                points += r.times.pointsDrawn;
                                batches += r.times.batches;
                                batchesDrawn += r.times.batchesDrawn;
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
                        // The points pass's parts ("points.depth" as "depth 10.2"), per frame.
                        std::string partText;
                        for (const render::PassTime& p : parts) {
                            char part[64];
                            std::snprintf(
                                part, sizeof part, "%s%s %.1f", partText.empty() ? "" : ", ",
                                p.name.substr(p.name.find('.') + 1).c_str(), p.gpuMs / counted);
                            partText += part;
                        }
                        char skipped[32] = "";
                        if (batches > 0)
                            std::snprintf(skipped, sizeof skipped, "%.0f%%",
                                          100.0 * static_cast<double>(batches - batchesDrawn) /
                                              static_cast<double>(batches));
                        // GL_POINTS fetches a 16-byte vertex per eye; compute reads it once for
                        // both eyes in the depth pass, and again in the batches the second pass
                        // draws (128 points each, the last of a draw fewer: an upper bound).
                        const double bytes = m.method == render::RenderMethod::Points
                                                 ? 16.0
                                                 : 16.0 *
                                                       (static_cast<double>(points) / 2.0 +
                                                        128.0 * static_cast<double>(batchesDrawn)) /
                                                       std::max(1.0, static_cast<double>(points));
                        char row[480];
                        std::snprintf(
                            row, sizeof row,
                            "| %s | %s | %llu | %s | %.1f | %.1f | %s | %s | %.1f | %.0f | %.1f | "
                            "%.1fx | %.0f%% |\n",
                            name.c_str(), size.c_str(), static_cast<unsigned long long>(budget),
                            (m.name + (cache.label.empty() ? "" : ", " + cache.label)).c_str(), ms,
                            passMs, partText.c_str(), skipped, bytes, perFrame, rate / 1e6,
                            pointsRate > 0.0 ? rate / pointsRate : 0.0,
                            cpuLimit > 0.0 ? 100.0 * rate / cpuLimit : 0.0);
                        std::cout << row << std::flush;
                    }
                }
            }
        }
    }
    return 0;
}

/** --dynamic: each scene live-budgeted (budget.mode dynamic, synchronous streaming) at each
 *  target (0: the scene's own, the headset's refresh period) with each method: the budget the
 *  controller settles on and the points it holds, averaged over the last quarter of the frames. */
int dynamicBudgets(const std::vector<std::string>& sceneNames, const std::vector<double>& targets,
                   std::int64_t frames, const std::vector<Method>& methods, bool hiddenArea) {
    std::cout << "| scene | target ms | method | settled budget | eye-points | frame ms | "
                 "missed | x GL_POINTS points |\n"
              << "|---|---|---|---|---|---|---|---|\n";
    for (const std::string& name : sceneNames) {
        auto base = bundledScene(name);
        if (!base) {
            std::cerr << base.error().message() << "\n";
            return 2;
        }
        for (const double target : targets) {
            double pointsHeld = 0.0;
            for (const Method& m : methods) {
                session::Scene scene = *base;
                scene.budgetMode = session::BudgetMode::Dynamic;
                if (target > 0.0) scene.budgetTargetMs = target;
                scene.budget.minPoints = 1'000;
                scene.render.method = m.method;
                scene.render.computeQuality = m.quality;
                scene.render.msaa = 0;
                if (hiddenArea) scene.render.hiddenArea = true;
                const std::int64_t from = frames - std::max<std::int64_t>(1, frames / 4);
                double budget = 0.0, points = 0.0, ms = 0.0, targetMs = 0.0;
                int counted = 0, missed = 0;
                const Status s =
                    bench::runScene(scene, frames, true, [&](const session::FrameResult& r) {
                        targetMs = r.targetMs;
                        if (r.frameIndex < from) return;
                        budget += static_cast<double>(r.budget);
                        points += static_cast<double>(r.times.pointsDrawn);
                        ms += r.cpuMs;
                        missed += r.missed;
                        ++counted;
                    });
                if (!s) {
                    std::cerr << s.error().message() << "\n";
                    return 1;
                }
                counted = std::max(1, counted);
                points /= counted;
                if (m.method == render::RenderMethod::Points) pointsHeld = points;
                char row[320];
                std::snprintf(
                    row, sizeof row, "| %s | %.1f | %s | %.0f | %.0f | %.1f | %d/%d | %.1fx |\n",
                    name.c_str(), targetMs, m.name.c_str(), budget / counted, points, ms / counted,
                    missed, counted, pointsHeld > 0.0 ? points / pointsHeld : 0.0);
                std::cout << row << std::flush;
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
    std::size_t ceilingPoints = 0;
    std::vector<bool> orders = {false, true};
    std::vector<StoreCache> caches = {{}};
    std::vector<Method> methods = kMethods;
    std::vector<double> targets;
    bool hiddenArea = false;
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
        } else if (a == "--store-caches") {
            caches.clear();
            for (const std::string& c : split(next(), ',')) {
                const auto eq = c.find('=');
                caches.push_back(
                    {c.substr(0, eq), eq == std::string::npos ? "" : c.substr(eq + 1)});
            }
        } else if (a == "--methods") {
            methods.clear();
            for (const std::string& name : split(next(), ','))
                for (const Method& m : kMethods)
                    if (m.name == name || m.name == "compute " + name ||
                        (name == "points" && m.method == render::RenderMethod::Points))
                        methods.push_back(m);
        } else if (a == "--dynamic") {
            for (const std::string& t : split(next(), ',')) targets.push_back(std::stod(t));
        } else if (a == "--orders") {
            orders.clear();
            for (const std::string& o : split(next(), ',')) orders.push_back(o == "morton");
        } else if (a == "--hidden-area") {
            hiddenArea = true;
        } else if (a == "--ceiling") {
            ceilingPoints = std::stoull(next());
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
    if (!targets.empty()) return dynamicBudgets(sceneNames, targets, frames, methods, hiddenArea);
    if (ceilingPoints > 0) return ceiling(ceilingPoints, width, static_cast<int>(frames), orders);
    const double cpuLimit = cpuPoints > 0 ? cpuScatter(cpuPoints, width, width * 1200 / 1080) : 0;
    if (cpuLimit > 0)
        std::printf("plain CPU scatter, %zu points into two %dx%d eyes: %.1f M eye-points/s\n",
                    cpuPoints, width, width * 1200 / 1080, cpuLimit / 1e6);
    return tables(sceneNames, sizes, budgets, frames, cpuLimit, caches, methods, hiddenArea);
}
