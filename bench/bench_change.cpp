// Change between epochs (cloud::changedAgainst, docs/layers.md): one epoch tagged against
// another, each N points spread uniformly over a 1 km x 1 km surface 5 cm thick at 5e5, 5e6
// (two samplings of the same ground, N / 1e6 points per m2), at distances 1 and 2 m.
// Args: points per epoch, distance in decimetres.

#include "cloud/store/Change.h"

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

namespace {

using namespace pcvr;

std::vector<glm::dvec3> sampling(std::size_t n, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1000.0), z(0.0, 0.05);
    std::vector<glm::dvec3> out(n);
    for (glm::dvec3& p : out) p = {5e5 + u(rng), 5e6 + u(rng), 100.0 + z(rng)};
    return out;
}

void changed(benchmark::State& state) {
    const auto n = static_cast<std::size_t>(state.range(0));
    const double d = static_cast<double>(state.range(1)) / 10.0;
    const std::vector<glm::dvec3> a = sampling(n, 1), b = sampling(n, 2);
    std::size_t tagged = 0;
    for (auto _ : state) {
        auto flags = cloud::changedAgainst(a, b, d);
        tagged = 0;
        for (const std::uint8_t f : *flags) tagged += f;
        benchmark::DoNotOptimize(tagged);
    }
    state.counters["changed"] = static_cast<double>(tagged);
    state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
}

BENCHMARK(changed)
    ->Args({1'000'000, 10})
    ->Args({1'000'000, 20})
    ->Args({4'000'000, 10})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
