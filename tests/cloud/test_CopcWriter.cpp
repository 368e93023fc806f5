// COPC writer: pcvr's COPC reader opens what it writes in place; every input point comes back
// once (the multiset of quantized positions and attributes), every node's points lie in its cube
// and keep the spacing rule, hierarchy counts are the chunks' counts; in memory and through
// temporary files; several inputs, formats 6-8 and the WKT CRS carried; bad outputs and inputs.

#include "cloud/io/Copc.h"
#include "cloud/io/CopcWriter.h"
#include "cloud/io/LasWriter.h"
#include "cloud/io/Reader.h"
#include "core/ByteSource.h"
#include "tests/support/TestData.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <sstream>
#include <tuple>
#include <vector>

namespace pcvr::cloud {
namespace {

using ::testing::HasSubstr;

/** A point as a comparable tuple: position on the writer's millimetre grid, every attribute. */
using Point =
    std::tuple<long long, long long, long long, int, int, int, int, double, int, int, int, int>;
void addPoints(const PointChunk& c, std::vector<Point>& out) {
    for (std::size_t i = 0; i < c.size(); ++i)
        out.emplace_back(std::llround(c.position[i].x * 1000), std::llround(c.position[i].y * 1000),
                         std::llround(c.position[i].z * 1000), c.intensity[i], c.returnNumber[i],
                         c.numberOfReturns[i], c.classification[i],
                         c.has(kGpsTime) ? c.gpsTime[i] : 0.0, c.has(kRgb) ? c.rgb[i].r : 0,
                         c.has(kRgb) ? c.rgb[i].g : 0, c.has(kRgb) ? c.rgb[i].b : 0,
                         c.has(kNir) ? c.nir[i] : 0);
}

std::vector<Point> inputPoints(const std::vector<std::filesystem::path>& files) {
    std::vector<Point> points;
    for (const auto& f : files) {
        auto all = readAll(f, 1u << 18);
        EXPECT_TRUE(all) << all.error().message();
        if (all) addPoints(*all, points);
    }
    std::sort(points.begin(), points.end());
    return points;
}

/** Opens a written file with pcvr's COPC reader and checks it node by node; its points. */
std::vector<Point> copcPoints(const std::filesystem::path& file, std::uint32_t leafPoints) {
    std::vector<Point> points;
    auto bytes = openFileBytes(file);
    EXPECT_TRUE(bytes) << bytes.error().message();
    if (!bytes) return points;
    auto copc = CopcFile::open(*bytes);
    EXPECT_TRUE(copc) << copc.error().message();
    if (!copc) return points;
    const CopcInfo& info = (*copc)->info();
    // The spacing rule: the root's is its cube's edge / 128.
    EXPECT_NEAR(info.spacing, 2 * info.halfSize / 128, 1e-9 * info.halfSize);
    const auto entries = (*copc)->entries();
    EXPECT_EQ(entries.size(), (*copc)->header().laz->chunks);  // one chunk per node
    std::uint64_t total = 0;
    std::set<std::tuple<int, int, int, int>> keys;
    for (const CopcEntry& e : entries) keys.emplace(e.level, e.x, e.y, e.z);
    const glm::dvec3 step = (*copc)->scale();
    for (std::size_t i = 0; i < entries.size(); ++i) {
        const CopcEntry& e = entries[i];
        auto node = (*copc)->readNode(i);
        EXPECT_TRUE(node) << node.error().message();
        if (!node) continue;
        EXPECT_EQ(node->size(), e.points) << copcKey(e);
        total += node->size();
        const double edge = 2 * info.halfSize / std::ldexp(1.0, e.level);
        const glm::dvec3 lo = info.center - info.halfSize + glm::dvec3(e.x, e.y, e.z) * edge;
        bool hasChildren = false;
        for (int c = 0; c < 8; ++c)
            hasChildren =
                hasChildren || keys.count({e.level + 1, 2 * e.x + (c >> 2),
                                           2 * e.y + ((c >> 1) & 1), 2 * e.z + (c & 1)}) != 0;
        std::set<std::tuple<int, int, int>> cells;
        std::size_t outside = 0, shared = 0;
        for (std::size_t k = 0; k < node->size(); ++k) {
            const glm::dvec3 p = node->position[k];
            for (int a = 0; a < 3; ++a)
                if (p[a] < lo[a] - step[a] || p[a] > lo[a] + edge + step[a]) ++outside;
            const glm::ivec3 cell = glm::ivec3(glm::floor((p - lo) / (edge / 128)));
            if (!cells.emplace(cell.x, cell.y, cell.z).second) ++shared;
        }
        EXPECT_EQ(outside, 0u) << copcKey(e);
        // A node with children holds a subsample: one point per cell of its spacing; a leaf
        // holds at most leafPoints.
        if (hasChildren)
            EXPECT_EQ(shared, 0u) << copcKey(e);
        else
            EXPECT_LE(node->size(), std::max<std::size_t>(leafPoints, cells.size())) << copcKey(e);
        addPoints(*node, points);
    }
    EXPECT_EQ(total, *(*copc)->header().declaredPoints);
    std::sort(points.begin(), points.end());
    return points;
}

TEST(CopcWriter, EveryPointOfARealScanOnceInMemoryAndThroughTemporaryFiles) {
    const auto dir = test::scratchDir("CopcWriter_Autzen");
    const std::vector<std::filesystem::path> in = {test::sharedData("las/autzen_trim_7.las")};
    const std::vector<Point> expected = inputPoints(in);
    ASSERT_EQ(expected.size(), 110000u);
    for (std::uint64_t memory : {std::uint64_t{1} << 30, std::uint64_t{2} << 20}) {
        SCOPED_TRACE(memory);
        CopcWriteOptions o;
        o.maxMemoryBytes = memory;
        o.leafPoints = 2000;
        // Out of core also with the hierarchy in pages (a page per level-3 subtree).
        if (memory < (1u << 20) * 10) o.pageEntries = 16;
        const auto out = dir / ("m" + std::to_string(memory) + ".copc.laz");
        auto stats = writeCopc(in, out, o);
        ASSERT_TRUE(stats) << stats.error().message();
        EXPECT_EQ(stats->points, 110000u);
        EXPECT_EQ(stats->pointFormat, 7);
        if (memory < (1u << 20) * 10)
            EXPECT_GT(stats->subtrees, 1u);
        else
            EXPECT_EQ(stats->subtrees, 0u);
        EXPECT_GE(stats->depth, 3u);
        EXPECT_EQ(stats->pages > 1, o.pageEntries == 16);
        EXPECT_TRUE(copcPoints(out, o.leafPoints) == expected);
        // The CRS of the input, carried as WKT.
        auto a = scanCloud(in[0]);
        auto b = scanCloud(out);
        ASSERT_TRUE(a && b);
        EXPECT_EQ(b->header.crsWkt, a->header.crsWkt);
        EXPECT_FALSE(b->header.crsWkt.empty());
        // Temporary files are gone.
        std::size_t files = 0;
        for (const auto& f : std::filesystem::directory_iterator(dir))
            files += f.path().string().find("copc-tmp") != std::string::npos;
        EXPECT_EQ(files, 0u);
    }
}

TEST(CopcWriter, SeveralInputsOfNirBecomeFormat8) {
    const auto dir = test::scratchDir("CopcWriter_Nir");
    std::vector<std::filesystem::path> in;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0, 500);
    for (int f = 0; f < 2; ++f) {
        PointChunk c;
        c.reset(kIntensity | kReturnNumber | kNumberOfReturns | kClassification | kGpsTime | kRgb |
                kNir);
        for (int i = 0; i < 30000; ++i) {
            c.position.push_back(glm::dvec3(1000 + u(rng) + f * 400, 2000 + u(rng), u(rng) / 20));
            c.intensity.push_back(static_cast<std::uint16_t>(rng()));
            c.returnNumber.push_back(1);
            c.numberOfReturns.push_back(1);
            c.classification.push_back(static_cast<std::uint8_t>(rng() % 20));
            c.gpsTime.push_back(i * 0.001);
            c.rgb.push_back(glm::u16vec3(rng(), rng(), rng()));
            c.nir.push_back(static_cast<std::uint16_t>(rng()));
        }
        LasWriteOptions o;
        o.pointFormat = 8;
        const auto file = dir / ("in" + std::to_string(f) + ".las");
        auto w = LasWriter::create(file, o);
        ASSERT_TRUE(w);
        ASSERT_TRUE((*w)->write(c));
        ASSERT_TRUE((*w)->close());
        in.push_back(file);
    }
    CopcWriteOptions o;
    o.maxMemoryBytes = 1 << 20;
    o.leafPoints = 500;
    const auto out = dir / "both.copc.laz";
    auto stats = writeCopc(in, out, o);
    ASSERT_TRUE(stats) << stats.error().message();
    EXPECT_EQ(stats->pointFormat, 8);
    EXPECT_EQ(stats->points, 60000u);
    EXPECT_TRUE(copcPoints(out, o.leafPoints) == inputPoints(in));
}

TEST(CopcWriter, LaszipDecodesAWrittenFileToTheSamePoints) {
    // tests/cloud/data/pcvr_colour.copc.laz: `pcvr build las/1.2-with-color.las -o
    // pcvr_colour.copc.laz --node-points 64`; its CSV LASzip's decode (tests/cloud/data).
    const auto file = test::sourcePath("tests/cloud/data/pcvr_colour.copc.laz");
    const std::string bytes = test::readFile(file);
    double so[6];
    std::memcpy(so, bytes.data() + 131, sizeof so);  // x, y, z scale, then offset
    std::istringstream csv(
        test::readFile(test::sourcePath("tests/cloud/data/pcvr_colour.laszip.csv")));
    std::string line;
    std::getline(csv, line);
    std::vector<Point> laszip;
    while (std::getline(csv, line) && !line.empty()) {
        std::vector<std::string> f;
        std::stringstream row(line);
        for (std::string v; std::getline(row, v, ',');) f.push_back(v);
        ASSERT_EQ(f.size(), 19u);
        auto mm = [&](int a) { return std::llround((std::stod(f[a]) * so[a] + so[3 + a]) * 1000); };
        laszip.emplace_back(mm(0), mm(1), mm(2), std::stoi(f[3]), std::stoi(f[4]), std::stoi(f[5]),
                            std::stoi(f[10]), std::stod(f[14]), std::stoi(f[15]), std::stoi(f[16]),
                            std::stoi(f[17]), 0);
    }
    std::sort(laszip.begin(), laszip.end());
    ASSERT_EQ(laszip.size(), 1065u);
    const std::vector<Point> mine = copcPoints(file, 64);
    EXPECT_TRUE(mine == laszip);
    EXPECT_TRUE(mine == inputPoints({test::sharedData("las/1.2-with-color.las")}));
}

TEST(CopcWriter, BadOutputsAndInputsLeaveNoFile) {
    const auto dir = test::scratchDir("CopcWriter_Bad");
    const std::vector<std::filesystem::path> good = {test::sharedData("las/1.2-with-color.las")};
    auto missing = writeCopc(good, dir / "no" / "such" / "a.copc.laz", {});
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.error().kind, ErrorKind::BadInput);
    EXPECT_EQ(missing.error().exitCode(), 2);
    EXPECT_THAT(missing.error().message(), HasSubstr("a.copc.laz: output: its folder"));
    auto folder = writeCopc(good, dir, {});
    ASSERT_FALSE(folder);
    EXPECT_THAT(folder.error().message(), HasSubstr("is a folder"));
    // A damaged input: its reader's error, and neither the output nor its partial file.
    std::string bytes = test::readFile(test::sharedData("las/1.2-with-color.las"));
    bytes.resize(bytes.size() / 2);
    test::writeFile(dir / "cut.las", bytes);
    const std::vector<std::filesystem::path> damaged = {dir / "cut.las"};
    auto cut = writeCopc(damaged, dir / "cut.copc.laz", {});
    ASSERT_FALSE(cut);
    EXPECT_EQ(cut.error().kind, ErrorKind::BadInput);
    EXPECT_THAT(cut.error().message(), HasSubstr("cut.las"));
    for (const auto& f : std::filesystem::directory_iterator(dir))
        EXPECT_EQ(f.path().filename(), "cut.las");
}

}  // namespace
}  // namespace pcvr::cloud
