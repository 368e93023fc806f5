// Synthetic scan throughput: points per second generated in memory and written to LAS, for each
// scanner, at 1 M and 10 M points. Wall-clock rates (the scanner uses all cores).

#include "cloud/scan/SyntheticScan.h"

#include <benchmark/benchmark.h>

#include <unistd.h>
#include <filesystem>
#include <string>

using namespace pcvr;
using namespace pcvr::cloud;

namespace {

ScanOptions options(const benchmark::State& state) {
    ScanOptions o;
    o.kind = static_cast<ScanKind>(state.range(0));
    o.points = static_cast<std::uint64_t>(state.range(1));
    o.seed = 7;
    o.origin = glm::dvec3(500000.0, 5700000.0, 100.0);
    return o;
}

void generateInMemory(benchmark::State& state) {
    const ScanOptions o = options(state);
    state.SetLabel(scanKindName(o.kind));
    for (auto _ : state) {
        auto scanner = SyntheticScanner::create(o);
        if (!scanner) {
            state.SkipWithError(scanner.error().message().c_str());
            return;
        }
        PointChunk chunk;
        std::uint64_t total = 0;
        for (;;) {
            auto n = (*scanner)->next(chunk, 1u << 16);
            if (!n || *n == 0) break;
            total += *n;
        }
        benchmark::DoNotOptimize(total);
    }
    state.counters["points/s"] =
        benchmark::Counter(static_cast<double>(o.points) * static_cast<double>(state.iterations()),
                           benchmark::Counter::kIsRate);
}

void writeLas(benchmark::State& state) {
    const ScanOptions o = options(state);
    state.SetLabel(scanKindName(o.kind));
    const auto file = std::filesystem::temp_directory_path() /
                      ("pcvr_bench_gen_" + std::to_string(::getpid()) + ".las");
    for (auto _ : state) {
        const Status s = writeSyntheticScan(o, file);
        if (!s) {
            state.SkipWithError(s.error().message().c_str());
            break;
        }
    }
    std::error_code ec;
    std::filesystem::remove(file, ec);
    state.counters["points/s"] =
        benchmark::Counter(static_cast<double>(o.points) * static_cast<double>(state.iterations()),
                           benchmark::Counter::kIsRate);
}

void sizes(benchmark::internal::Benchmark* b) {
    for (int kind = 0; kind < 3; ++kind)
        for (std::int64_t n : {1000000, 10000000}) b->Args({kind, n});
    b->ArgNames({"kind", "points"})->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
}

}  // namespace

BENCHMARK(generateInMemory)->Apply(sizes);
BENCHMARK(writeLas)->Apply(sizes);
BENCHMARK_MAIN();
