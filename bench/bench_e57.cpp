// E57 decode speed in points per second, on one thread and on every core (at most 8; record runs
// decoded on the reader's own threads): the shared files (../shared/data/e57) and a generated
// terrestrial-style scan of 1 M records (ScaledInteger x/y/z at 0.1 mm, 11-bit intensity, 8-bit
// colour, an invalid state; about 60 KB packets), beside the LAS reader on autzen_trim.las. Rates
// are per second of wall time (the all-core runs spend CPU on several threads). Files are read from
// the page cache after the first pass. bench_laz has the LAZ figures in the same form.
//
//   cmake --build build --target bench_e57 && build/bench/bench_e57

#include "cloud/io/Reader.h"
#include "cloud/io/detail/Readers.h"
#include "tests/cloud/E57TestFile.h"

#include <benchmark/benchmark.h>

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

using namespace pcvr;
using namespace pcvr::cloud;

namespace {

// ../shared/data beside the source tree, as the tests find it (an absolute path, so the benchmark
// runs from any folder).
const std::filesystem::path kData = PCVR_SHARED_DATA;

std::filesystem::path gGenerated;  // removed at exit once written

std::filesystem::path generated() {
    static const std::filesystem::path file = [] {
        namespace e = test::e57;
        const std::size_t n = 1000000;
        auto field = [](const char* name, const char* type, std::int64_t lo, std::int64_t hi) {
            e::Field f;
            f.name = name;
            f.type = type;
            f.minimum = lo;
            f.maximum = hi;
            f.scale = 0.0001;
            return f;
        };
        std::vector<e::Field> fields = {field("cartesianX", "ScaledInteger", -2000000, 2000000),
                                        field("cartesianY", "ScaledInteger", -2000000, 2000000),
                                        field("cartesianZ", "ScaledInteger", -2000000, 2000000),
                                        field("intensity", "Integer", 0, 2047),
                                        field("colorRed", "Integer", 0, 255),
                                        field("colorGreen", "Integer", 0, 255),
                                        field("colorBlue", "Integer", 0, 255),
                                        field("cartesianInvalidState", "Integer", 0, 2)};
        for (std::size_t i = 0; i < n; ++i) {
            const auto k = static_cast<double>(i);
            fields[0].values.push_back(std::fmod(k * 7919.0, 4000001.0) * 0.0001 - 200.0);
            fields[1].values.push_back(std::fmod(k * 104729.0, 4000001.0) * 0.0001 - 200.0);
            fields[2].values.push_back(std::fmod(k * 31.0, 4000001.0) * 0.0001 - 200.0);
            fields[3].values.push_back(static_cast<double>(i % 2048));
            fields[4].values.push_back(static_cast<double>(i % 256));
            fields[5].values.push_back(static_cast<double>(i / 3 % 256));
            fields[6].values.push_back(static_cast<double>(i / 7 % 256));
            fields[7].values.push_back(0.0);
        }
        e::Scan s;
        s.name = "generated";
        s.records = n;
        std::size_t bytes = 0;
        for (const e::Field& f : fields) bytes += (f.bits() * n + 7) / 8;
        s.packets = static_cast<int>(bytes / 60000 + 1);
        s.fields = std::move(fields);
        const std::string data = e::writeFile({s});
        const auto path = std::filesystem::temp_directory_path() /
                          ("pcvr_bench_e57_" + std::to_string(::getpid()) + ".e57");
        std::ofstream(path, std::ios::binary).write(data.data(), static_cast<long>(data.size()));
        gGenerated = path;
        return path;
    }();
    return file;
}

/** Reads file whole per iteration; threads 0 means openReader (the LAS reader). */
void readFile(benchmark::State& state, const std::filesystem::path& file, unsigned threads) {
    std::uint64_t points = 0;
    for (auto _ : state) {
        auto reader = threads ? detail::openE57(file, threads) : openReader(file);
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

void e57Generated1(benchmark::State& state) {
    readFile(state, generated(), 1);
}
void e57GeneratedAll(benchmark::State& state) {
    readFile(state, generated(), cores());
}
void e57BunnyDouble1(benchmark::State& state) {
    readFile(state, kData / "e57/bunnyDouble.e57", 1);
}
void e57BunnyDoubleAll(benchmark::State& state) {
    readFile(state, kData / "e57/bunnyDouble.e57", cores());
}
void e57BunnyInt32_1(benchmark::State& state) {
    readFile(state, kData / "e57/bunnyInt32.e57", 1);
}
void e57BunnyInt32All(benchmark::State& state) {
    readFile(state, kData / "e57/bunnyInt32.e57", cores());
}
void e57FloatRgb1(benchmark::State& state) {
    readFile(state, kData / "e57/tinyCartesianFloatRgb.e57", 1);
}
void lasAutzen(benchmark::State& state) {
    readFile(state, kData / "las/autzen_trim.las", 0);
}

}  // namespace

BENCHMARK(e57Generated1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(e57GeneratedAll)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(e57BunnyDouble1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(e57BunnyDoubleAll)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(e57BunnyInt32_1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(e57BunnyInt32All)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(e57FloatRgb1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(lasAutzen)->Unit(benchmark::kMillisecond)->UseRealTime();

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    std::error_code ec;
    if (!gGenerated.empty()) std::filesystem::remove(gGenerated, ec);
    return 0;
}
