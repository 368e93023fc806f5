// Points drawn per second: 1 M points, two eyes of 1080 x 1200, GL_POINTS of 2 px, on whatever
// headless GL 4.5 context this machine gives (llvmpipe without a GPU). Each iteration renders both
// eyes and waits for the GPU, so the rate is sustained throughput, not submission speed.

#include "render/GlContext.h"
#include "render/StereoRenderer.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>

namespace {

using namespace pcvr;

// A 1000 x 1000 grid over a gently rolling 40 m square, seen from 1.7 m above its edge, so that
// points spread over most of both eyes' images instead of piling onto a few pixels.
cloud::PointChunk benchCloud(int side) {
    cloud::PointChunk c;
    c.reset(cloud::kRgb);
    c.position.reserve(static_cast<std::size_t>(side) * side);
    c.rgb.reserve(static_cast<std::size_t>(side) * side);
    for (int i = 0; i < side; ++i)
        for (int j = 0; j < side; ++j) {
            const double x = 40.0 * i / side - 20.0;
            const double y = 40.0 * j / side;
            c.position.push_back({x, 0.3 * std::sin(0.5 * x) * std::cos(0.3 * y), -y});
            c.rgb.push_back(
                {static_cast<std::uint16_t>(i & 255), static_cast<std::uint16_t>(j & 255), 128});
        }
    return c;
}

void BM_StereoPoints(benchmark::State& state) {
    auto context = render::GlContext::createHeadless(render::ContextOptions{false});
    if (!context) {
        state.SkipWithError(context.error().message().c_str());
        return;
    }
    render::RenderSettings settings;
    settings.syncGpuTimes = true;
    auto created = render::StereoRenderer::create(settings);
    if (!created) {
        state.SkipWithError(created.error().message().c_str());
        return;
    }
    auto& renderer = *created;
    const int side = static_cast<int>(state.range(0));
    renderer->addCloud(benchCloud(side), 8);

    // Two eyes 64 mm apart, typical headset tangents (wider towards the temple).
    View left;
    left.eyeInWorld.position = {-0.032, 1.7, 0.0};
    left.eyeInWorld.orientation = glm::angleAxis(-0.35, glm::dvec3(1.0, 0.0, 0.0));
    left.fov = FovTangents{-1.39, 1.0, 1.11, -1.19};
    left.width = 1080;
    left.height = 1200;
    View right = left;
    right.eyeInWorld.position.x = 0.032;
    right.fov = FovTangents{-1.0, 1.39, 1.11, -1.19};
    const View views[] = {left, right};

    renderer->render(views);  // first frame allocates targets
    std::uint64_t points = 0;
    double gpuMs = 0.0;
    double cpuMs = 0.0;
    for (auto _ : state) {
        const render::FrameTimes t = renderer->render(views);
        points += t.pointsDrawn;
        gpuMs += t.gpuMs;
        cpuMs += t.cpuMs;
    }
    state.counters["points/s"] =
        benchmark::Counter(static_cast<double>(points), benchmark::Counter::kIsRate);
    state.counters["gpu_ms"] = benchmark::Counter(gpuMs, benchmark::Counter::kAvgIterations);
    state.counters["cpu_ms"] = benchmark::Counter(cpuMs, benchmark::Counter::kAvgIterations);
    state.SetLabel(context.value()->rendererName() + " via " + context.value()->platformName());
}
BENCHMARK(BM_StereoPoints)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
