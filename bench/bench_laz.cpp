// LAZ decode speed in points per second, on one thread and on several (chunks decoded ahead on a
// reader's own threads), beside the LAS reader on the same points:
//  - point-wise codec: laz/autzen_trim.laz (110,000 points, 3 chunks of 50,000, format 3) against
//    las/autzen_trim.las;
//  - layered codec: laz/1.2-with-color.copc.laz (1,065 points in small variable COPC chunks,
//    format 7), whose per-chunk model set-up dominates, against las/1.2-with-color.las.
// Threads: 1 and the number of cores (at most 8). Files come from the page cache after the
// first pass.
//
//   cmake --build build --target bench_laz && build/bench/bench_laz

#include "cloud/io/Reader.h"
#include "cloud/io/detail/Readers.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>
#include <thread>

using namespace pcvr;
using namespace pcvr::cloud;

namespace {

// ../shared/data beside the source tree, as the tests find it (an absolute path, so the benchmark
// runs from any folder).
const std::filesystem::path kData = PCVR_SHARED_DATA;

/** Reads file whole per iteration; threads 0 means the LAS reader (openReader). */
void readFile(benchmark::State& state, const std::filesystem::path& file, unsigned threads) {
    std::uint64_t points = 0;
    for (auto _ : state) {
        auto reader = threads ? detail::openLaz(file, threads) : openReader(file);
        if (!reader) {
            state.SkipWithError(reader.error().message().c_str());
            return;
        }
        PointChunk chunk;
        for (;;) {
            auto n = (*reader)->read(chunk, kDefaultChunkPoints);
            if (!n) {
                state.SkipWithError(n.error().message().c_str());
                return;
            }
            if (*n == 0) break;
            points += *n;
            benchmark::DoNotOptimize(chunk.position.data());
        }
    }
    state.counters["points/s"] =
        benchmark::Counter(static_cast<double>(points), benchmark::Counter::kIsRate);
}

unsigned cores() {
    return std::clamp(std::thread::hardware_concurrency(), 1u, 8u);
}

void lazPointwise1(benchmark::State& state) {
    readFile(state, kData / "laz/autzen_trim.laz", 1);
}
void lazPointwiseAll(benchmark::State& state) {
    readFile(state, kData / "laz/autzen_trim.laz", cores());
}
void lasAutzen(benchmark::State& state) {
    readFile(state, kData / "las/autzen_trim.las", 0);
}
void lazLayered1(benchmark::State& state) {
    readFile(state, kData / "laz/1.2-with-color.copc.laz", 1);
}
void lazLayeredAll(benchmark::State& state) {
    readFile(state, kData / "laz/1.2-with-color.copc.laz", cores());
}
void lasColor(benchmark::State& state) {
    readFile(state, kData / "las/1.2-with-color.las", 0);
}

}  // namespace

BENCHMARK(lazPointwise1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(lazPointwiseAll)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(lasAutzen)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(lazLayered1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(lazLayeredAll)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(lasColor)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
