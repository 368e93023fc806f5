// The measure tool's pick, ms per pick: the splat surface (interaction.pick surface, the pick as
// it was) against the scan point (the default: the index pass over plain clouds and the rule
// over the candidates), on issue 24's held-out shape, a plane of points on a 4 cm grid at
// (5e6, 5e6, 100), picked at grazing angles (10 to 30 degrees) from 2 to 20 m with the tools'
// window (1 cm, 1000 m). Cases:
//   plain_90k/...   the 12 x 12 m plane (90,601 points) as a plain cloud
//   plain_4M/...    a 80 x 80 m plane (4,004,001 points: the most a plain file is drawn whole)
//   store_90k/...   the 12 x 12 m plane built into a store of 4096-point nodes
// Each iteration is one pick, cycling through 12 rays. Not a pass/fail test: figures go into the
// issue notes.
//
//   bench_pick [--benchmark_filter=plain_90k]

#include "cloud/io/LasWriter.h"
#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"
#include "render/GlContext.h"
#include "render/PointPick.h"
#include "render/StereoRenderer.h"
#include "render/StoreClouds.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>
#include <vector>

namespace {

using namespace pcvr;

const glm::dvec3 kCentre(5e6, 5e6, 100.0);
constexpr double kGridM = 0.04;

std::vector<glm::dvec3> plane(int halfCells) {
    std::vector<glm::dvec3> pts;
    pts.reserve(static_cast<std::size_t>(2 * halfCells + 1) * (2 * halfCells + 1));
    for (int i = -halfCells; i <= halfCells; ++i)
        for (int j = -halfCells; j <= halfCells; ++j)
            pts.push_back(kCentre + glm::dvec3(i * kGridM, j * kGridM, 0.0));
    return pts;
}

std::vector<render::PickQuery> rays() {
    std::vector<render::PickQuery> out;
    int k = 0;
    for (const double distance : {2.0, 5.0, 20.0})
        for (const double grazingDeg : {10.0, 20.0, 30.0, 25.0}) {
            const double g = grazingDeg * std::numbers::pi / 180.0;
            const double a = (37.0 * k++) * std::numbers::pi / 180.0;
            const glm::dvec3 dir(std::cos(g) * std::cos(a), std::cos(g) * std::sin(a),
                                 -std::sin(g));
            const glm::dvec3 target = kCentre + glm::dvec3(0.3 * k - 1.7, 0.011 * k, 0.0);
            out.push_back({Ray{target - distance * dir, dir}, 0.01, 1000.0});
        }
    return out;
}

/** The context, renderer and pass shared by every case (one GL context per process). */
struct Gl {
    std::unique_ptr<render::GlContext> context;
    std::unique_ptr<render::StereoRenderer> renderer;
    std::unique_ptr<render::PointPick> pass;
};

Gl& gl() {
    static Gl g = [] {
        Gl out;
        out.context = render::GlContext::createHeadless().value();
        out.renderer = render::StereoRenderer::create(render::RenderSettings{}).value();
        out.pass = render::PointPick::create().value();
        return out;
    }();
    return g;
}

cloud::PointChunk chunkOf(const std::vector<glm::dvec3>& pts) {
    cloud::PointChunk c;
    c.reset(0);
    c.position = pts;
    return c;
}

void plainCase(benchmark::State& state, int halfCells, bool point) {
    Gl& g = gl();
    const std::vector<glm::dvec3> pts = plane(halfCells);
    const render::CloudId id = g.renderer->addCloud(chunkOf(pts), 8);
    const std::vector<const render::GpuCloud*> clouds = g.renderer->gpuClouds();
    const std::span<const glm::dvec3> positions[1] = {pts};
    const std::vector<render::PickQuery> queries = rays();
    std::size_t i = 0, hits = 0;
    for (auto _ : state) {
        const render::PickQuery& q = queries[i++ % queries.size()];
        const bool hit = point ? g.pass->pickPoint(q, clouds, positions).has_value()
                               : g.pass->pick(q, clouds).has_value();
        hits += hit ? 1 : 0;
        state.SetIterationTime(g.pass->lastMs() * 1e-3);
    }
    state.counters["hit_share"] = static_cast<double>(hits) / std::max<std::size_t>(1, i);
    g.renderer->removeCloud(id);
}

void storeCase(benchmark::State& state, bool point) {
    Gl& g = gl();
    const auto dir = std::filesystem::temp_directory_path() / "pcvr_bench_pick";
    std::filesystem::create_directories(dir);
    const auto las = dir / "plane.las";
    const auto storeFile = dir / "plane.pcvr";
    if (!std::filesystem::exists(storeFile)) {
        cloud::LasWriteOptions o;
        o.scale = glm::dvec3(1e-4);
        o.offset = kCentre;
        auto writer = cloud::LasWriter::create(las, o).value();
        (void)writer->write(chunkOf(plane(150)));
        (void)writer->close();
        cloud::BuildOptions build;
        build.nodePoints = 4096;
        const std::filesystem::path inputs[1] = {las};
        (void)cloud::buildStore(inputs, storeFile, build);
    }
    std::vector<std::unique_ptr<cloud::LodSource>> stores;
    stores.push_back(cloud::Store::open(storeFile).value());
    render::StoreCloudsSettings settings;
    settings.synchronous = true;
    auto clouds = render::StoreClouds::create(std::move(stores), settings).value();
    const std::vector<render::PickQuery> queries = rays();
    std::size_t i = 0, hits = 0;
    for (auto _ : state) {
        const render::PickQuery& q = queries[i++ % queries.size()];
        // As the session picks: the stores' points along the ray (read from the file), then the
        // pass; timed whole.
        const auto start = std::chrono::steady_clock::now();
        const std::vector<render::PickPoint> points = clouds->pickPoints(q).value();
        const bool hit = point ? g.pass->pickPoint(q, {}, {}, points).has_value()
                               : g.pass->pick(q, {}, points).has_value();
        hits += hit ? 1 : 0;
        state.SetIterationTime(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    state.counters["hit_share"] = static_cast<double>(hits) / std::max<std::size_t>(1, i);
}

}  // namespace

BENCHMARK_CAPTURE(plainCase, plain_90k / surface, 150, false)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(plainCase, plain_90k / point, 150, true)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(plainCase, plain_4M / surface, 1000, false)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(plainCase, plain_4M / point, 1000, true)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(storeCase, store_90k / surface, false)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(storeCase, store_90k / point, true)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
