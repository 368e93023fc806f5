// Store builder and reader: every input point stored exactly once (within the float-offset
// precision), node sizes, hierarchy invariants, spatial representativeness of the root,
// determinism, and the out-of-core path forced with a tiny memory budget.

#include "cloud/io/LasWriter.h"
#include "cloud/io/Reader.h"
#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"
#include "cloud/store/detail/StoreBuild.h"
#include "tests/cloud/test_StoreSupport.h"
#include "tests/support/TestData.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>

namespace pcvr::cloud {
namespace {

using test::BuiltPoint;
using test::sharedData;

// Every stored coordinate is origin + float(p - origin): off by at most 2^-24 of the offset
// (half an ulp) plus double rounding far below a nanometre.
double tolerance(double offset) {
    return std::abs(offset) * std::ldexp(1.0, -24) + 1e-9;
}

std::uint64_t idOf(std::uint16_t intensity, std::uint8_t cls) {
    return intensity + (std::uint64_t{cls} << 16);
}

// Matches every stored point to the input point with its id; checks the count, positions
// within tolerance, colour, and that no id is seen twice.
void expectSamePointsById(const PointChunk& input, const std::vector<BuiltPoint>& stored) {
    ASSERT_EQ(stored.size(), input.size());
    std::vector<char> seen(input.size(), 0);
    double worst = 0.0;
    for (const BuiltPoint& s : stored) {
        const std::uint64_t id = idOf(s.intensity, s.classification);
        ASSERT_LT(id, input.size());
        ASSERT_FALSE(seen[id]) << "point " << id << " stored twice";
        seen[id] = 1;
        for (int a = 0; a < 3; ++a) {
            const double err = std::abs(s.position[a] - input.position[id][a]);
            ASSERT_LE(err, tolerance(s.offset[a])) << "point " << id << " axis " << a;
            worst = std::max(worst, err);
        }
        ASSERT_EQ(s.rgb, input.rgb[id]);
    }
    // The clouds here are at most 1 km across: the stated precision is then 0.1 mm.
    EXPECT_LE(worst, 1e-4);
}

/** The store at `path` opens, holds exactly the input's points (expectSamePointsById) and keeps
 *  the tree's invariants. */
void expectStoreHolds(const std::filesystem::path& path, const PointChunk& input) {
    auto store = Store::open(path);
    ASSERT_TRUE(store.ok()) << store.error().message();
    auto points = test::readAllNodes(**store);
    ASSERT_TRUE(points.ok());
    expectSamePointsById(input, *points);
    test::expectTreeInvariants(**store);
}

TEST(StoreShape, AllNodesFullButTheRightmostLeaf) {
    for (std::uint64_t n :
         {1ull, 1000ull, 1024ull, 1025ull, 2048ull, 3000ull, 100000ull, 1234567ull}) {
        const std::uint32_t k = 1024;
        const auto shape = detail::computeShape(n, k);
        ASSERT_EQ(shape.size(), (n + k - 1) / k) << n;
        std::uint64_t total = 0;
        int partial = 0;
        for (std::size_t i = 0; i < shape.size(); ++i) {
            const auto& s = shape[i];
            total += s.points;
            if (s.points != k) {
                ++partial;
                EXPECT_EQ(s.childCount, 0u) << "the partial node is a leaf";
                // Rightmost: every ancestor step goes to the last child.
                for (std::int32_t c = static_cast<std::int32_t>(i); shape[c].parent >= 0;
                     c = shape[c].parent) {
                    const auto& p = shape[shape[c].parent];
                    EXPECT_EQ(c, p.firstChild + static_cast<std::int32_t>(p.childCount) - 1);
                }
            }
            if (s.childCount == 2) {
                EXPECT_EQ(shape[s.firstChild].subtree % k, 0u) << "left side is a multiple of K";
                EXPECT_EQ(shape[s.firstChild].subtree + shape[s.firstChild + 1].subtree + s.points,
                          s.subtree);
            }
            if (i > 0) {
                EXPECT_LE(shape[i - 1].depth, s.depth) << "breadth-first order";
            }
        }
        EXPECT_EQ(total, n);
        EXPECT_LE(partial, 1);
    }
}

TEST(StoreShape, BalancedDepth) {
    const auto shape = detail::computeShape(100'000'000, 16384);
    std::uint32_t depth = 0;
    for (const auto& s : shape) depth = std::max(depth, s.depth);
    // 6104 nodes: a perfectly balanced binary tree of them is 12 levels deep.
    EXPECT_LE(depth, 13u);
}

TEST(StoreBuild, UniformCloudRoundTrip) {
    const auto dir = test::scratchDir("StoreBuild.Uniform");
    const PointChunk input =
        test::idCloud(200'000, glm::dvec3(1000.0, -200.0, 30.0), glm::dvec3(800.0, 500.0, 40.0), 7);
    BuildOptions options;
    options.nodePoints = 1024;
    auto stats = test::buildFromChunks({input}, dir / "u.pcvr", options);
    ASSERT_TRUE(stats.ok()) << stats.error().message();
    EXPECT_FALSE(stats->outOfCore);
    EXPECT_EQ(stats->points, 200'000u);
    EXPECT_EQ(stats->colorDepth, 8);

    auto store = Store::open(dir / "u.pcvr");
    ASSERT_TRUE(store.ok()) << store.error().message();
    const StoreHeader& h = (*store)->header();
    EXPECT_EQ(h.points, 200'000u);
    EXPECT_EQ(h.nodePoints, 1024u);
    EXPECT_EQ(h.nodeCount, (200'000u + 1023) / 1024);
    EXPECT_EQ(h.attributes, kRgb | kIntensity | kClassification);
    auto points = test::readAllNodes(**store);
    ASSERT_TRUE(points.ok()) << points.error().message();
    expectSamePointsById(input, *points);
    test::expectTreeInvariants(**store);
}

TEST(StoreBuild, RootIsSpatiallyRepresentative) {
    const auto dir = test::scratchDir("StoreBuild.Root");
    const glm::dvec3 size(1000.0, 400.0, 60.0);
    const PointChunk input = test::idCloud(300'000, glm::dvec3(0.0), size, 11);
    BuildOptions options;
    options.nodePoints = 2048;
    ASSERT_TRUE(test::buildFromChunks({input}, dir / "r.pcvr", options).ok());
    auto store = Store::open(dir / "r.pcvr");
    ASSERT_TRUE(store.ok());
    auto root = (*store)->readNode(0);
    ASSERT_TRUE(root.ok());
    Box3d box;
    for (std::size_t i = 0; i < root->size(); ++i) box.extend(root->position(i));
    for (int a = 0; a < 3; ++a) EXPECT_GT(box.size()[a], 0.9 * size[a]) << "axis " << a;
    // And spread evenly: every cell of a 16 x 8 grid over x, y holds root points.
    std::vector<int> cells(16 * 8, 0);
    for (std::size_t i = 0; i < root->size(); ++i) {
        const glm::dvec3 p = root->position(i);
        const int cx = std::min(15, static_cast<int>(p.x / size.x * 16));
        const int cy = std::min(7, static_cast<int>(p.y / size.y * 8));
        ++cells[cy * 16 + cx];
    }
    EXPECT_GT(*std::min_element(cells.begin(), cells.end()), 0);
}

TEST(StoreBuild, RootThinsDenseClusters) {
    // 90% of the points in a 1 m cube, 10% spread over 1 km: a random root would put about 90%
    // of its points into the cube; the stratified sample covers the whole extent instead.
    const auto dir = test::scratchDir("StoreBuild.Cluster");
    PointChunk input = test::idCloud(270'000, glm::dvec3(500.0, 500.0, 10.0), glm::dvec3(1.0), 3);
    const PointChunk spread =
        test::idCloud(30'000, glm::dvec3(0.0), glm::dvec3(1000.0, 1000.0, 20.0), 4);
    input.append(spread);
    BuildOptions options;
    options.nodePoints = 2048;
    ASSERT_TRUE(test::buildFromChunks({input}, dir / "c.pcvr", options).ok());
    auto store = Store::open(dir / "c.pcvr");
    ASSERT_TRUE(store.ok());
    auto root = (*store)->readNode(0);
    ASSERT_TRUE(root.ok());
    std::size_t inCluster = 0;
    for (std::size_t i = 0; i < root->size(); ++i) {
        const glm::dvec3 p = root->position(i);
        if (p.x >= 500.0 && p.x <= 501.0 && p.y >= 500.0 && p.y <= 501.0) ++inCluster;
    }
    EXPECT_LT(inCluster, root->size() / 2);
}

TEST(StoreBuild, LargeCoordinatesKeepSubMillimetrePrecision) {
    const auto dir = test::scratchDir("StoreBuild.Large");
    const PointChunk input =
        test::idCloud(50'000, glm::dvec3(1.0e7, -2.0e7, 1.0e5), glm::dvec3(300.0, 200.0, 20.0), 5);
    BuildOptions options;
    options.nodePoints = 512;
    ASSERT_TRUE(test::buildFromChunks({input}, dir / "l.pcvr", options).ok());
    auto store = Store::open(dir / "l.pcvr");
    ASSERT_TRUE(store.ok());
    auto points = test::readAllNodes(**store);
    ASSERT_TRUE(points.ok());
    expectSamePointsById(input, *points);
}

TEST(StoreBuild, DeterministicAcrossRunsAndThreadCounts) {
    const auto dir = test::scratchDir("StoreBuild.Determinism");
    const PointChunk input =
        test::idCloud(400'000, glm::dvec3(0.0), glm::dvec3(100.0, 100.0, 10.0), 9);
    BuildOptions options;
    options.nodePoints = 1024;
    options.threads = 2;
    ASSERT_TRUE(test::buildFromChunks({input}, dir / "a.pcvr", options).ok());
    ASSERT_TRUE(test::buildFromChunks({input}, dir / "b.pcvr", options).ok());
    options.threads = 1;
    ASSERT_TRUE(test::buildFromChunks({input}, dir / "c.pcvr", options).ok());
    const std::string a = test::readFile(dir / "a.pcvr");
    EXPECT_FALSE(a.empty());
    EXPECT_TRUE(a == test::readFile(dir / "b.pcvr"));
    EXPECT_TRUE(a == test::readFile(dir / "c.pcvr"));
}

TEST(StoreBuild, OutOfCoreGivesTheSamePoints) {
    const auto dir = test::scratchDir("StoreBuild.OutOfCore");
    const PointChunk input =
        test::idCloud(300'000, glm::dvec3(-50.0, 20.0, 0.0), glm::dvec3(600.0, 300.0, 30.0), 13);
    BuildOptions options;
    options.nodePoints = 1024;
    options.maxMemoryBytes = 1;  // raised to the floor: a few node buffers
    options.tempDir = dir;
    auto stats = test::buildFromChunks({input}, dir / "o.pcvr", options);
    ASSERT_TRUE(stats.ok()) << stats.error().message();
    EXPECT_TRUE(stats->outOfCore);
    EXPECT_GE(stats->diskLevels, 2u);
    EXPECT_LT(stats->inMemoryCapacity, 100'000u);
    expectStoreHolds(dir / "o.pcvr", input);
    // Only the store is left behind: partitions and the temporary store are gone.
    std::vector<std::string> left;
    for (const auto& e : std::filesystem::directory_iterator(dir))
        left.push_back(e.path().filename());
    EXPECT_THAT(left, ::testing::ElementsAre("o.pcvr"));
}

// Every split orders by coordinate, then key (detail::axisLess): which child a point goes to
// depends on the points alone, not on how a path holds them. So a build out of core (slabs on
// disk, splits by reading again, in-memory subtrees) writes the very bytes of the build in
// memory with the same priority grid, also where many points share a coordinate (a scan on a
// 5 cm grid: ties at every split) and where all of them do.
TEST(StoreBuild, OutOfCoreWritesTheSameBytesAsInMemory) {
    const auto dir = test::scratchDir("StoreBuild.OutOfCoreSameBytes");
    PointChunk gridded =
        test::idCloud(200'000, glm::dvec3(-20.0, 5.0, 0.0), glm::dvec3(40.0, 30.0, 4.0), 21);
    for (glm::dvec3& p : gridded.position) p = glm::round(p * 20.0) / 20.0;
    PointChunk identical = test::idCloud(30'000, glm::dvec3(0.0), glm::dvec3(1.0), 2);
    for (glm::dvec3& p : identical.position) p = glm::dvec3(3.5, -1.25, 2.0);
    int built = 0;
    for (const PointChunk* input : {&gridded, &identical}) {
        SCOPED_TRACE(input == &gridded ? "5 cm grid" : "one position");
        BuildOptions options;
        options.nodePoints = 512;
        options.threads = 2;
        options.priorityCells = 4096;  // the grid the smallest bound gets
        const auto inMemory = dir / ("m" + std::to_string(built) + ".pcvr");
        auto m = test::buildFromChunks({*input}, inMemory, options);
        ASSERT_TRUE(m.ok()) << m.error().message();
        EXPECT_FALSE(m->outOfCore);
        options.maxMemoryBytes = 1;  // raised to the floor: a few node buffers
        options.tempDir = dir;
        const auto outOfCore = dir / ("o" + std::to_string(built) + ".pcvr");
        auto o = test::buildFromChunks({*input}, outOfCore, options);
        ASSERT_TRUE(o.ok()) << o.error().message();
        EXPECT_TRUE(o->outOfCore);
        EXPECT_GE(o->diskLevels, input == &gridded ? 2u : 1u);
        const std::string bytes = test::readFile(inMemory);
        EXPECT_FALSE(bytes.empty());
        EXPECT_TRUE(bytes == test::readFile(outOfCore));
        expectStoreHolds(outOfCore, *input);
        ++built;
    }
}

// From a file whose header states its box and count, an out-of-core build reads the input
// twice (the priority grid is filled during the first pass, over the header's box), and splits
// the nodes that fit in memory twice over by reading their partitions again, without writing
// them. A header whose box is far larger than the points' costs the third pass again.
TEST(StoreBuild, OutOfCoreFromAFileReadsItTwice) {
    const auto dir = test::scratchDir("StoreBuild.OutOfCoreFile");
    const PointChunk cloud =
        test::idCloud(150'000, glm::dvec3(-50.0, 20.0, 0.0), glm::dvec3(600.0, 300.0, 30.0), 7);
    const std::filesystem::path las = dir / "in.las";
    {
        auto writer = LasWriter::create(las, LasWriteOptions{});
        ASSERT_TRUE(writer.ok());
        ASSERT_TRUE((*writer)->write(cloud).ok());
        ASSERT_TRUE((*writer)->close().ok());
    }
    // The header's max x, 10 km too far (LAS header byte 179).
    const std::filesystem::path wide = dir / "wide.las";
    std::filesystem::copy_file(las, wide);
    {
        std::fstream f(wide, std::ios::in | std::ios::out | std::ios::binary);
        double maxX = 0.0;
        f.seekg(179);
        f.read(reinterpret_cast<char*>(&maxX), 8);
        maxX += 10'000.0;
        f.seekp(179);
        f.write(reinterpret_cast<const char*>(&maxX), 8);
    }
    // What the builder sees: the file's points as read.
    PointChunk input;
    {
        auto reader = openReader(las);
        ASSERT_TRUE(reader.ok());
        PointChunk chunk;
        for (;;) {
            auto got = (*reader)->read(chunk, 1 << 16);
            ASSERT_TRUE(got.ok());
            if (*got == 0) break;
            input.append(chunk);
        }
    }
    BuildOptions options;
    options.nodePoints = 1024;
    options.maxMemoryBytes = 1;  // raised to the floor
    options.tempDir = dir / "temp";
    for (const auto& [file, passes] : {std::pair{las, 2u}, std::pair{wide, 3u}}) {
        SCOPED_TRACE(file.filename().string());
        const auto store = dir / (file.stem().string() + ".pcvr");
        auto stats = buildStore(std::span(&file, 1), store, options);
        ASSERT_TRUE(stats.ok()) << stats.error().message();
        EXPECT_TRUE(stats->outOfCore);
        EXPECT_EQ(stats->inputPasses, passes);
        EXPECT_GT(stats->rereadSplits, 0u);
        expectStoreHolds(store, input);
    }
    // Nothing is left of the partitions.
    EXPECT_TRUE(std::filesystem::is_empty(dir / "temp"));
}

// Up to twice what fits in memory, even the root is split by reading the inputs again: each
// child is read out of them in turn and built in memory, and no temporary file is written.
TEST(StoreBuild, OutOfCoreRootSplitByReadingTheInputsAgain) {
    const auto dir = test::scratchDir("StoreBuild.RootSplit");
    const PointChunk input =
        test::idCloud(7'000, glm::dvec3(3.0, -2.0, 1.0), glm::dvec3(40.0, 25.0, 5.0), 17);
    BuildOptions options;
    options.nodePoints = 1024;
    options.maxMemoryBytes = 1;  // the floor: 4 K points in memory
    options.tempDir = dir / "temp";
    auto stats = test::buildFromChunks({input}, dir / "r.pcvr", options);
    ASSERT_TRUE(stats.ok()) << stats.error().message();
    EXPECT_TRUE(stats->outOfCore);
    EXPECT_EQ(stats->inMemoryCapacity, 4096u);
    EXPECT_EQ(stats->rereadSplits, 1u);
    EXPECT_EQ(stats->diskLevels, 0u);
    // Bounds, priority grid, then the split's three reads.
    EXPECT_EQ(stats->inputPasses, 5u);
    EXPECT_FALSE(std::filesystem::exists(dir / "temp"));
    expectStoreHolds(dir / "r.pcvr", input);
}

// The phases a build reports are the ones it ran, in order, each with its wall and CPU time, so
// that bench_build's cores-busy figures mean what they say.
TEST(StoreBuild, ReportsEachPhaseWithItsWallAndCpuTime) {
    const auto dir = test::scratchDir("StoreBuild.Phases");
    const PointChunk input =
        test::idCloud(7'000, glm::dvec3(3.0, -2.0, 1.0), glm::dvec3(40.0, 25.0, 5.0), 17);
    BuildOptions options;
    options.nodePoints = 1024;
    const auto names = [](const BuildStats& stats) {
        std::vector<std::string> out;
        for (const BuildStats::Phase& p : stats.phases) {
            EXPECT_GE(p.seconds, 0.0) << p.name;
            EXPECT_GE(p.cpuSeconds, 0.0) << p.name;
            out.push_back(p.name);
        }
        return out;
    };
    auto inMemory = test::buildFromChunks({input}, dir / "m.pcvr", options);
    ASSERT_TRUE(inMemory.ok()) << inMemory.error().message();
    EXPECT_EQ(names(*inMemory), (std::vector<std::string>{"read", "check", "priority grid", "build",
                                                          "table and sync"}));
    options.maxMemoryBytes = 1;  // the floor: out of core
    options.tempDir = dir / "temp";
    auto outOfCore = test::buildFromChunks({input}, dir / "o.pcvr", options);
    ASSERT_TRUE(outOfCore.ok()) << outOfCore.error().message();
    EXPECT_EQ(names(*outOfCore),
              (std::vector<std::string>{"read", "check", "priority grid", "partition and build",
                                        "table and sync"}));
    // More than twice what fits: the root is partitioned on disk, a phase of its own.
    const PointChunk large =
        test::idCloud(30'000, glm::dvec3(3.0, -2.0, 1.0), glm::dvec3(40.0, 25.0, 5.0), 18);
    auto partitioned = test::buildFromChunks({large}, dir / "p.pcvr", options);
    ASSERT_TRUE(partitioned.ok()) << partitioned.error().message();
    EXPECT_GT(partitioned->diskLevels, 0u);
    EXPECT_EQ(names(*partitioned),
              (std::vector<std::string>{"read", "check", "priority grid", "root partition",
                                        "subtrees", "table and sync"}));
}

// Inputs are read several times out of core; one that changes between the split's reads fails
// the build (never a store from two different sets of points, never a write past the buffer).
TEST(StoreBuild, InputsThatChangeBetweenReadsFailTheBuild) {
    const auto dir = test::scratchDir("StoreBuild.Changed");
    const PointChunk input =
        test::idCloud(7'000, glm::dvec3(3.0, -2.0, 1.0), glm::dvec3(40.0, 25.0, 5.0), 17);
    // From the fourth open on (bounds, grid and the split's first read are done), every point
    // of the lower x half moves to the upper end: the left child's read comes up short.
    PointChunk moved = input;
    for (glm::dvec3& p : moved.position)
        if (p.x < 23.0) p.x = 42.9;
    int opens = 0;
    const InputOpener open = [&](std::size_t) -> Result<std::unique_ptr<PointReader>> {
        return std::unique_ptr<PointReader>(
            std::make_unique<test::ChunkReader>(++opens <= 3 ? input : moved));
    };
    BuildOptions options;
    options.nodePoints = 1024;
    options.maxMemoryBytes = 1;
    options.tempDir = dir / "temp";
    auto stats = buildStore(1, open, dir / "c.pcvr", options);
    ASSERT_FALSE(stats.ok());
    EXPECT_THAT(stats.error().message(), ::testing::HasSubstr("changed between two reads"));
    EXPECT_FALSE(std::filesystem::exists(dir / "c.pcvr"));
}

// After the read pass a build reports one phase, "building", whose total is known from the
// start (points read by partitions and splits, and points stored) and which ends at it, in
// memory and out of core alike, so that the time left can be estimated throughout. Points that
// no split plane separates make the splits fall back to disk, and the total follows.
TEST(StoreBuild, ProgressIsOnePhaseThatEndsAtItsTotal) {
    const auto dir = test::scratchDir("StoreBuild.Progress");
    const PointChunk spread =
        test::idCloud(60'000, glm::dvec3(0.0), glm::dvec3(200.0, 100.0, 10.0), 4);
    PointChunk same = spread;
    for (glm::dvec3& p : same.position) p = glm::dvec3(1.5, 2.5, 3.5);
    struct Case {
        const char* name;
        const PointChunk& input;
        std::uint64_t memory;
    };
    for (const Case& c : {Case{"in memory", spread, 0}, Case{"out of core", spread, 1},
                          Case{"one position, out of core", same, 1}}) {
        SCOPED_TRACE(c.name);
        const PointChunk& input = c.input;
        const std::uint64_t memory = c.memory;
        BuildOptions options;
        options.nodePoints = 1024;
        options.maxMemoryBytes = memory;
        options.tempDir = dir;
        std::vector<BuildProgress> reports;
        std::vector<std::string> phases;
        auto stats =
            test::buildFromChunks({input}, dir / "p.pcvr", options, [&](const BuildProgress& p) {
                reports.push_back(p);
                phases.emplace_back(p.phase);
            });
        ASSERT_TRUE(stats.ok()) << stats.error().message();
        EXPECT_EQ(stats->outOfCore, memory != 0);
        std::uint64_t last = 0, total = 0;
        for (std::size_t i = 0; i < reports.size(); ++i) {
            if (phases[i] != "building") {
                EXPECT_EQ(phases[i], "reading");
                EXPECT_EQ(total, 0u) << "reading after building";
                continue;
            }
            if (total == 0) total = reports[i].total;
            EXPECT_EQ(reports[i].total, total);
            EXPECT_GE(reports[i].done, last);
            EXPECT_LE(reports[i].done, total);
            last = reports[i].done;
        }
        ASSERT_FALSE(reports.empty());
        EXPECT_EQ(phases.back(), "building");
        EXPECT_EQ(last, total);
        // Out of core the total counts the partitions' reads besides the points stored.
        if (memory)
            EXPECT_GT(total, 2 * input.size());
        else
            EXPECT_EQ(total, input.size());
    }
}

TEST(StoreBuild, OutOfCoreWithIdenticalPoints) {
    // Every point at one position: no split plane separates them, so partitions larger than
    // memory are split by key; each node still gets exactly K points.
    const auto dir = test::scratchDir("StoreBuild.Identical");
    PointChunk input = test::idCloud(60'000, glm::dvec3(0.0), glm::dvec3(1.0), 1);
    for (glm::dvec3& p : input.position) p = glm::dvec3(12.5, -3.25, 7.0);
    BuildOptions options;
    options.nodePoints = 256;
    options.maxMemoryBytes = 1;
    options.tempDir = dir;
    auto stats = test::buildFromChunks({input}, dir / "i.pcvr", options);
    ASSERT_TRUE(stats.ok()) << stats.error().message();
    EXPECT_TRUE(stats->outOfCore);
    // No node of these can be split by reading its partitions again (one boundary bin holds
    // them all): every split is written to disk.
    EXPECT_EQ(stats->rereadSplits, 0u);
    expectStoreHolds(dir / "i.pcvr", input);
}

TEST(StoreBuild, SixteenBitColour) {
    const auto dir = test::scratchDir("StoreBuild.Colour16");
    PointChunk input = test::idCloud(5'000, glm::dvec3(0.0), glm::dvec3(10.0), 2);
    for (std::size_t i = 0; i < input.size(); ++i)
        input.rgb[i] = glm::u16vec3(i * 13 % 65536, 65535 - i, 300 + i);
    BuildOptions options;
    options.nodePoints = 256;
    auto stats = test::buildFromChunks({input}, dir / "c.pcvr", options);
    ASSERT_TRUE(stats.ok());
    EXPECT_EQ(stats->colorDepth, 16);
    auto store = Store::open(dir / "c.pcvr");
    ASSERT_TRUE(store.ok());
    EXPECT_EQ((*store)->header().colorDepth, 16);
    auto node = (*store)->readNode(0);
    ASSERT_TRUE(node.ok());
    EXPECT_TRUE(node->rgba8.empty());
    ASSERT_EQ(node->rgba16.size(), node->size());
    EXPECT_EQ(node->rgba16[0].a, 65535);
    auto points = test::readAllNodes(**store);
    ASSERT_TRUE(points.ok());
    expectSamePointsById(input, *points);
}

// The header keeps the ranges of every input point (what colours map through), the same in
// memory and out of core, and the same as the file's own (pcvr info's, a plain cloud's).
TEST(StoreBuild, KeepsTheValueRangesOfEveryPoint) {
    const auto dir = test::scratchDir("StoreBuild.Ranges");
    PointChunk cloud = test::idCloud(40'000, glm::dvec3(0.0), glm::dvec3(50.0, 50.0, 5.0), 4);
    for (std::size_t i = 0; i < cloud.size(); ++i)
        cloud.intensity[i] = static_cast<std::uint16_t>(17 + (i * 7919) % 2670);
    const std::filesystem::path las = dir / "in.las";
    {
        auto writer = LasWriter::create(las, LasWriteOptions{});
        ASSERT_TRUE(writer.ok());
        ASSERT_TRUE((*writer)->write(cloud).ok());
        ASSERT_TRUE((*writer)->close().ok());
    }
    auto info = scanCloud(las);
    ASSERT_TRUE(info.ok());
    ASSERT_TRUE(info->ranges.intensity);
    EXPECT_LT(info->ranges.intensity->hi, 2700);
    for (const std::uint64_t memory : {std::uint64_t{0}, std::uint64_t{1}}) {
        SCOPED_TRACE(memory ? "out of core" : "in memory");
        BuildOptions options;
        options.nodePoints = 1024;
        options.maxMemoryBytes = memory;  // 1: raised to the floor, out of core
        options.tempDir = dir;
        const auto store = dir / ("s" + std::to_string(memory) + ".pcvr");
        auto stats = buildStore(std::span(&las, 1), store, options);
        ASSERT_TRUE(stats.ok()) << stats.error().message();
        EXPECT_EQ(stats->outOfCore, memory != 0);
        auto opened = Store::open(store);
        ASSERT_TRUE(opened.ok());
        EXPECT_EQ((*opened)->header().ranges, info->ranges);
    }
}

TEST(StoreBuild, SeveralInputsKeepCommonAttributes) {
    const auto dir = test::scratchDir("StoreBuild.Several");
    PointChunk a = test::idCloud(3'000, glm::dvec3(0.0), glm::dvec3(10.0), 21);
    PointChunk b = test::idCloud(2'000, glm::dvec3(10.0, 0.0, 0.0), glm::dvec3(10.0), 22);
    b.attributes &= ~kRgb;
    b.rgb.clear();
    BuildOptions options;
    options.nodePoints = 512;
    auto stats = test::buildFromChunks({a, b}, dir / "s.pcvr", options);
    ASSERT_TRUE(stats.ok());
    EXPECT_EQ(stats->points, 5'000u);
    EXPECT_EQ(stats->attributes, kIntensity | kClassification);
    EXPECT_EQ(stats->colorDepth, 0);
    auto store = Store::open(dir / "s.pcvr");
    ASSERT_TRUE(store.ok());
    Box3d both;
    for (const glm::dvec3& p : a.position) both.extend(p);
    for (const glm::dvec3& p : b.position) both.extend(p);
    EXPECT_EQ((*store)->header().bounds.min, both.min);
    EXPECT_EQ((*store)->header().bounds.max, both.max);
}

TEST(StoreBuild, RejectsEmptyInputAndBadOptions) {
    const auto dir = test::scratchDir("StoreBuild.Reject");
    PointChunk empty;
    empty.reset(kIntensity);
    auto none = test::buildFromChunks({empty}, dir / "e.pcvr", BuildOptions{});
    ASSERT_FALSE(none.ok());
    EXPECT_EQ(none.error().kind, ErrorKind::BadInput);
    EXPECT_THAT(none.error().message(), ::testing::HasSubstr("no point"));
    BuildOptions tiny;
    tiny.nodePoints = 8;
    auto bad = test::buildFromChunks({test::idCloud(100, glm::dvec3(0.0), glm::dvec3(1.0), 1)},
                                     dir / "t.pcvr", tiny);
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().kind, ErrorKind::BadInput);
    EXPECT_FALSE(std::filesystem::exists(dir / "e.pcvr"));
    EXPECT_TRUE(std::filesystem::is_empty(dir));
}

TEST(StoreBuild, FailingInputLeavesNoStore) {
    const auto dir = test::scratchDir("StoreBuild.Failing");
    const std::string las = test::readFile(sharedData("las/autzen_trim.las"));
    test::writeFile(dir / "cut.las", las.substr(0, las.size() / 2));
    const std::vector<std::filesystem::path> inputs = {dir / "cut.las"};
    BuildOptions options;
    options.nodePoints = 1024;
    options.maxMemoryBytes = 1;
    options.tempDir = dir;
    auto stats = buildStore(inputs, dir / "f.pcvr", options);
    ASSERT_FALSE(stats.ok());
    EXPECT_EQ(stats.error().kind, ErrorKind::BadInput);
    std::vector<std::string> left;
    for (const auto& e : std::filesystem::directory_iterator(dir))
        left.push_back(e.path().filename());
    EXPECT_THAT(left, ::testing::ElementsAre("cut.las"));
}

// Finite coordinates whose extent overflows a double crashed the build (all three axes) or
// stored infinite float offsets (one axis); coordinates so large that a node's centre overflows
// are as bad.
TEST(StoreBuild, ExtentsAndCoordinatesBeyondAFloatOffsetAreBadInput) {
    const auto dir = test::scratchDir("StoreBuild.Extent");
    struct Case {
        const char* file;
        const char* text;
        const char* what;
    };
    const std::vector<Case> cases = {
        {"all.xyz", "-1e308 -1e308 -1e308\n1e308 1e308 1e308\n", "coordinate -1e+308 along x"},
        {"one.xyz", "-1e300 0 0\n1e300 0 0\n", "coordinate -1e+300 along x"},
        {"wide.xyz", "0 0 -6e8\n0 0 6e8\n", "the points span 1.2e+09 m along z"},
        {"far.xyz", "0 1.6e308 0\n0 1.6e308 0\n", "coordinate 1.6e+308 along y"},
    };
    for (const Case& c : cases) {
        test::writeFile(dir / c.file, c.text);
        const std::vector<std::filesystem::path> inputs = {dir / c.file};
        auto stats = buildStore(inputs, dir / "s.pcvr", BuildOptions{});
        ASSERT_FALSE(stats.ok()) << c.file;
        EXPECT_EQ(stats.error().kind, ErrorKind::BadInput) << c.file;
        EXPECT_EQ(stats.error().file, (dir / c.file).string()) << c.file;
        EXPECT_THAT(stats.error().what, ::testing::HasSubstr(c.what)) << c.file;
        EXPECT_FALSE(std::filesystem::exists(dir / "s.pcvr")) << c.file;
    }
    // Up to the limits the build works and keeps finite offsets.
    test::writeFile(dir / "ok.xyz", "0 0 -4e8\n0 0 4e8\n1e7 2e7 0\n");
    const std::vector<std::filesystem::path> ok = {dir / "ok.xyz"};
    ASSERT_TRUE(buildStore(ok, dir / "ok.pcvr", BuildOptions{}).ok());
    auto store = Store::open(dir / "ok.pcvr");
    ASSERT_TRUE(store.ok()) << store.error().message();
    auto points = test::readAllNodes(**store);
    ASSERT_TRUE(points.ok()) << points.error().message();
    EXPECT_EQ(points->size(), 3u);
}

TEST(StoreBuild, DefaultMemoryIsAShareOfThePhysical) {
    EXPECT_GT(defaultBuildMemory(), 0u);
}

}  // namespace
}  // namespace pcvr::cloud
