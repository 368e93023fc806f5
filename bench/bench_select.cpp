// Per-frame node selection on a synthetic node table held in memory (no file): 100,000 nodes of
// 16,384 points (1.6 G points) over a 4 km x 4 km city 200 m deep, seen by two VR eyes
// (1440 x 1600 px each, about 100 degrees). Cases:
//   street/2M      standing in the city at 1.7 m, the VR budget of 2 M points
//   street/100M    the same with a 100 M budget: detail, not the budget, ends the traversal
//   above/all      high above, looking down, no budget or detail limit: every node is visited
//   four_stores/2M the same city as four stores of 25,000 nodes side by side, 2 M budget
// Each iteration turns the head to one of 16 headings so that no two frames in a row match.

#include "bench/BenchEyes.h"
#include "cloud/store/Selector.h"
#include "cloud/store/detail/SelectorSynthetic.h"

#include <benchmark/benchmark.h>
#include <glm/gtc/quaternion.hpp>

#include <array>
#include <cmath>
#include <vector>

namespace {

using namespace pcvr;
using cloud::StoreNode;

constexpr std::uint32_t kNodes = 100'000;
constexpr std::uint32_t kNodePoints = 16384;

Box3d cityBox(double x0, double y0, double x1, double y1) {
    Box3d b;
    b.extend(glm::dvec3(500000.0 + x0, 5700000.0 + y0, 0.0));
    b.extend(glm::dvec3(500000.0 + x1, 5700000.0 + y1, 200.0));
    return b;
}

void runSelect(benchmark::State& state, const std::vector<std::vector<StoreNode>>& tables,
               const cloud::SelectorSettings& settings, const glm::dvec3& head, double pitch) {
    std::vector<std::span<const StoreNode>> clouds(tables.begin(), tables.end());
    cloud::Selector selector(settings);
    cloud::Selection selection;
    std::array<std::array<View, 2>, 16> poses;
    for (int i = 0; i < 16; ++i)
        poses[i] = bench::vrEyes(head, i * 2.0 * 3.14159265358979 / 16.0, pitch);
    std::size_t frame = 0;
    double nodes = 0.0, visited = 0.0, points = 0.0;
    for (auto _ : state) {
        selector.select(clouds, poses[frame++ % poses.size()], selection);
        benchmark::DoNotOptimize(selection.nodes.data());
        nodes += selection.nodes.size();
        visited += selection.visited;
        points += static_cast<double>(selection.points);
    }
    const double n = static_cast<double>(state.iterations());
    state.counters["nodes"] = nodes / n;
    state.counters["visited"] = visited / n;
    state.counters["points"] = points / n;
}

const std::vector<std::vector<StoreNode>>& oneStore() {
    static const std::vector<std::vector<StoreNode>> tables{
        cloud::detail::syntheticNodeTable(cityBox(0, 0, 4000, 4000), kNodes, kNodePoints)};
    return tables;
}

const std::vector<std::vector<StoreNode>>& fourStores() {
    static const std::vector<std::vector<StoreNode>> tables = [] {
        std::vector<std::vector<StoreNode>> t;
        for (int i = 0; i < 4; ++i)
            t.push_back(cloud::detail::syntheticNodeTable(
                cityBox((i % 2) * 2000.0, (i / 2) * 2000.0, (i % 2) * 2000.0 + 2000.0,
                        (i / 2) * 2000.0 + 2000.0),
                kNodes / 4, kNodePoints));
        return t;
    }();
    return tables;
}

const glm::dvec3 kStreet{502000.0, 5702000.0, 1.7};

void streetBudget2M(benchmark::State& state) {
    cloud::SelectorSettings s;
    s.pointBudget = 2'000'000;
    runSelect(state, oneStore(), s, kStreet, 0.0);
}

void streetBudget100M(benchmark::State& state) {
    cloud::SelectorSettings s;
    s.pointBudget = 100'000'000;
    runSelect(state, oneStore(), s, kStreet, 0.0);
}

void aboveEverything(benchmark::State& state) {
    cloud::SelectorSettings s;
    s.pointBudget = ~std::uint64_t{0};
    s.pointsPerPixel = 1e30;
    runSelect(state, oneStore(), s, {502000.0, 5702000.0, 3000.0}, -1.5707);
}

void fourStoresBudget2M(benchmark::State& state) {
    cloud::SelectorSettings s;
    s.pointBudget = 2'000'000;
    runSelect(state, fourStores(), s, kStreet, 0.0);
}

}  // namespace

BENCHMARK(streetBudget2M)->Name("street/2M")->Unit(benchmark::kMicrosecond);
BENCHMARK(streetBudget100M)->Name("street/100M")->Unit(benchmark::kMicrosecond);
BENCHMARK(aboveEverything)->Name("above/all")->Unit(benchmark::kMicrosecond);
BENCHMARK(fourStoresBudget2M)->Name("four_stores/2M")->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
