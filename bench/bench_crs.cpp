// What reading coordinate systems through PROJ costs once a process has PROJ loaded: a parse of a
// WKT (each iteration a text PROJ has not seen, so geo::parseCrs's cache does not answer), an EPSG
// code, a header opened again (the cache answers: what the second and later opens of a file pay),
// and points moved into a local ENU frame. The once-per-process part (loading libproj and its
// libraries, opening its database: about 30 ms of CPU) is what bench/crs_open.sh measures, per
// shared file, against another build.
//
//   cmake --build build --target bench_crs && build/bench/bench_crs

#include "cloud/io/Reader.h"
#include "geo/Crs.h"
#include "geo/LocalFrame.h"

#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <vector>

using namespace pcvr;

namespace {

const std::filesystem::path kData = PCVR_SHARED_DATA;

void BM_ParseWkt(benchmark::State& state) {
    std::uint64_t i = 0;
    for (auto _ : state) {
        const std::string wkt =
            "COMPD_CS[\"bench " + std::to_string(i++) +
            "\",PROJCS[\"NAD83 / Oregon LCC (m)\",GEOGCS[\"NAD83\",DATUM[\"North_American_Datum_"
            "1983\",SPHEROID[\"GRS 1980\",6378137,298.257222101]],PRIMEM[\"Greenwich\",0],"
            "UNIT[\"degree\",0.0174532925199433]],PROJECTION[\"Lambert_Conformal_Conic_2SP\"],"
            "PARAMETER[\"latitude_of_origin\",41.75],PARAMETER[\"central_meridian\",-120.5],"
            "PARAMETER[\"standard_parallel_1\",43],PARAMETER[\"standard_parallel_2\",45.5],"
            "PARAMETER[\"false_easting\",400000],PARAMETER[\"false_northing\",0],"
            "UNIT[\"metre\",1]],VERT_CS[\"NAVD88 height (ftUS)\",VERT_DATUM[\"NAVD88\",2005],"
            "UNIT[\"US survey foot\",0.304800609601219]]]";
        benchmark::DoNotOptimize(geo::parseCrs(wkt));
    }
}
BENCHMARK(BM_ParseWkt)->Unit(benchmark::kMillisecond);

void BM_EpsgCode(benchmark::State& state) {
    // Codes of several kinds, each new to the cache the first time round only: PROJ's database
    // lookups, then the cache.
    const int codes[] = {4326, 4978, 32632, 2991, 26995, 2277, 25832, 5703};
    std::size_t i = 0;
    for (auto _ : state) benchmark::DoNotOptimize(geo::crsFromEpsg(codes[i++ % 8]));
}
BENCHMARK(BM_EpsgCode);

void BM_OpenHeaderAgain(benchmark::State& state, const char* file) {
    for (auto _ : state) benchmark::DoNotOptimize(cloud::openReader(kData / file));
}
BENCHMARK_CAPTURE(BM_OpenHeaderAgain, autzen_trim_7_las, "las/autzen_trim_7.las");
BENCHMARK_CAPTURE(BM_OpenHeaderAgain, epsg_4326_las, "las/epsg_4326.las");
BENCHMARK_CAPTURE(BM_OpenHeaderAgain, copc_laz, "laz/1.2-with-color.copc.laz");
BENCHMARK_CAPTURE(BM_OpenHeaderAgain, no_crs_las, "las/1.2-with-color.las");

void BM_LocalFramePoints(benchmark::State& state) {
    const auto wgs84 = geo::crsFromEpsg(4326);
    const auto frame = geo::LocalFrame::about(*wgs84, {7.0, 45.0, 0.0});
    std::vector<glm::dvec3> points(1u << 16);
    for (auto _ : state) {
        state.PauseTiming();
        for (std::size_t i = 0; i < points.size(); ++i)
            points[i] = {7.0 + 1e-6 * static_cast<double>(i), 45.0, 100.0};
        state.ResumeTiming();
        benchmark::DoNotOptimize(frame->toLocal(std::span<glm::dvec3>(points)));
    }
    state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(points.size()));
}
BENCHMARK(BM_LocalFramePoints)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
