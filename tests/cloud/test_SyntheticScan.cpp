#include "cloud/io/Reader.h"
#include "cloud/scan/SyntheticScan.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>

using namespace pcvr;
using namespace pcvr::cloud;

namespace {

struct Generated {
    PointChunk points;
    ScanLayout layout;
};

Generated generate(ScanKind kind, std::uint64_t n, std::uint64_t seed, unsigned threads = 1,
                   glm::dvec3 origin = glm::dvec3(0.0), std::size_t chunk = 50000) {
    ScanOptions o;
    o.kind = kind;
    o.points = n;
    o.seed = seed;
    o.threads = threads;
    o.origin = origin;
    auto scanner = SyntheticScanner::create(o);
    EXPECT_TRUE(scanner.ok());
    Generated g;
    g.layout = (*scanner)->layout();
    g.points.reset(kScanAttributes);
    PointChunk part;
    for (;;) {
        auto got = (*scanner)->next(part, chunk);
        EXPECT_TRUE(got.ok());
        if (!got.ok() || *got == 0) break;
        EXPECT_EQ(part.attributes, kScanAttributes);
        g.points.append(part);
    }
    return g;
}

void expectSame(const PointChunk& a, const PointChunk& b) {
    ASSERT_EQ(a.size(), b.size());
    EXPECT_TRUE(a.position == b.position);
    EXPECT_TRUE(a.intensity == b.intensity);
    EXPECT_TRUE(a.returnNumber == b.returnNumber);
    EXPECT_TRUE(a.numberOfReturns == b.numberOfReturns);
    EXPECT_TRUE(a.classification == b.classification);
    EXPECT_TRUE(a.gpsTime == b.gpsTime);
    EXPECT_TRUE(a.rgb == b.rgb);
}

std::map<int, double> classShares(const PointChunk& c) {
    std::map<int, double> shares;
    for (std::uint8_t k : c.classification) shares[k] += 1.0 / static_cast<double>(c.size());
    return shares;
}

const ScanKind kKinds[] = {ScanKind::Aerial, ScanKind::Mobile, ScanKind::Indoor};

}  // namespace

TEST(SyntheticScan, ParsesKindsAndRejectsBadOptions) {
    EXPECT_EQ(*parseScanKind("aerial"), ScanKind::Aerial);
    EXPECT_EQ(*parseScanKind("mobile"), ScanKind::Mobile);
    EXPECT_EQ(*parseScanKind("indoor"), ScanKind::Indoor);
    auto bad = parseScanKind("lunar");
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().kind, ErrorKind::BadInput);
    EXPECT_NE(bad.error().message().find("lunar"), std::string::npos);
    ScanOptions zero;
    zero.points = 0;
    auto none = SyntheticScanner::create(zero);
    ASSERT_FALSE(none.ok());
    EXPECT_EQ(none.error().exitCode(), 2);
}

TEST(SyntheticScan, ProducesExactlyTheRequestedCount) {
    for (ScanKind kind : kKinds) {
        for (std::uint64_t n : {1ull, 777ull, 123457ull}) {
            const Generated g = generate(kind, n, 5, 2, glm::dvec3(0.0), 10000);
            EXPECT_EQ(g.points.size(), n) << scanKindName(kind);
        }
    }
}

TEST(SyntheticScan, SameSeedSameBytesWhateverTheThreadCount) {
    for (ScanKind kind : kKinds) {
        const Generated one = generate(kind, 150000, 42, 1, glm::dvec3(0.0), 65536);
        const Generated two = generate(kind, 150000, 42, 2, glm::dvec3(0.0), 9999);
        const Generated three = generate(kind, 150000, 42, 3, glm::dvec3(0.0), 150000);
        expectSame(one.points, two.points);
        expectSame(one.points, three.points);
        const Generated other = generate(kind, 150000, 43, 2);
        ASSERT_EQ(other.points.size(), one.points.size());
        EXPECT_FALSE(other.points.position == one.points.position) << scanKindName(kind);
    }
}

TEST(SyntheticScan, OriginShiftsEveryPointAndNothingElse) {
    const glm::dvec3 origin(500000.0, 5700000.0, 100.0);
    for (ScanKind kind : kKinds) {
        const Generated local = generate(kind, 30000, 9);
        const Generated geo = generate(kind, 30000, 9, 2, origin);
        ASSERT_EQ(local.points.size(), geo.points.size());
        double worst = 0.0;
        for (std::size_t i = 0; i < local.points.size(); ++i) {
            const glm::dvec3 d = (geo.points.position[i] - origin) - local.points.position[i];
            worst = std::max({worst, std::abs(d.x), std::abs(d.y), std::abs(d.z)});
        }
        // Double rounding at 5.7e6 m is about 1e-9 m.
        EXPECT_LT(worst, 1e-8) << scanKindName(kind);
        EXPECT_TRUE(local.points.gpsTime == geo.points.gpsTime);
        EXPECT_TRUE(local.points.rgb == geo.points.rgb);
        EXPECT_TRUE(local.points.classification == geo.points.classification);
        EXPECT_NEAR(geo.layout.bounds.min.x - local.layout.bounds.min.x, origin.x, 1e-6);
        EXPECT_NEAR(geo.layout.bounds.max.y - local.layout.bounds.max.y, origin.y, 1e-6);
    }
}

TEST(SyntheticScan, EveryPointLiesInsideTheSceneBounds) {
    for (ScanKind kind : kKinds) {
        const Generated g = generate(kind, 200000, 3, 2, glm::dvec3(1000.0, -2000.0, 50.0));
        ASSERT_FALSE(g.layout.bounds.empty());
        std::size_t outside = 0;
        for (const glm::dvec3& p : g.points.position)
            outside += g.layout.bounds.contains(p) ? 0 : 1;
        EXPECT_EQ(outside, 0u) << scanKindName(kind);
    }
}

TEST(SyntheticScan, AttributesArePlausible) {
    for (ScanKind kind : kKinds) {
        const Generated g = generate(kind, 100000, 11, 2);
        const PointChunk& c = g.points;
        EXPECT_EQ(colorDepthOf(c), 8) << scanKindName(kind);
        std::size_t multi = 0;
        for (std::size_t i = 0; i < c.size(); ++i) {
            ASSERT_GE(c.returnNumber[i], 1);
            ASSERT_LE(c.returnNumber[i], c.numberOfReturns[i]);
            ASSERT_LE(c.numberOfReturns[i], 5);
            if (i > 0) ASSERT_GE(c.gpsTime[i], c.gpsTime[i - 1]) << "point " << i;
            multi += c.numberOfReturns[i] > 1 ? 1 : 0;
        }
        const auto [lo, hi] = std::minmax_element(c.intensity.begin(), c.intensity.end());
        EXPECT_LT(*lo, *hi);
        if (kind == ScanKind::Indoor) {
            EXPECT_EQ(multi, 0u);  // hard surfaces only
        } else {
            EXPECT_GT(multi, c.size() / 200) << scanKindName(kind);  // echoes from tree crowns
        }
    }
}

TEST(SyntheticScan, AerialDensityIsRealisticOnTheGround) {
    const Generated g = generate(ScanKind::Aerial, 600000, 21, 2);
    const Box3d& b = g.layout.bounds;
    const double area = (b.max.x - b.min.x) * (b.max.y - b.min.y);
    const double mean = static_cast<double>(g.points.size()) / area;
    EXPECT_GE(mean, 10.0);
    EXPECT_LE(mean, 25.0);
    // Per 10 m cell away from the edges (where only one strip covers), the median density.
    const int cells = static_cast<int>((b.max.x - b.min.x) / 10.0);
    ASSERT_GE(cells, 6);
    std::vector<int> counts(static_cast<std::size_t>(cells * cells), 0);
    for (const glm::dvec3& p : g.points.position) {
        const int i = std::min(cells - 1, static_cast<int>((p.x - b.min.x) / 10.0));
        const int j = std::min(cells - 1, static_cast<int>((p.y - b.min.y) / 10.0));
        ++counts[static_cast<std::size_t>(j * cells + i)];
    }
    std::vector<double> density;
    for (int j = 1; j + 1 < cells; ++j)
        for (int i = 1; i + 1 < cells; ++i)
            density.push_back(counts[static_cast<std::size_t>(j * cells + i)] / 100.0);
    std::nth_element(density.begin(), density.begin() + density.size() / 2, density.end());
    const double median = density[density.size() / 2];
    EXPECT_GE(median, 10.0);
    EXPECT_LE(median, 25.0);
}

TEST(SyntheticScan, AerialAndMobileHoldGroundBuildingsAndVegetation) {
    for (ScanKind kind : {ScanKind::Aerial, ScanKind::Mobile}) {
        // Large enough for several city blocks or street lots.
        const Generated g = generate(kind, kind == ScanKind::Aerial ? 2000000 : 600000, 4, 2);
        auto shares = classShares(g.points);
        EXPECT_GT(shares[2], 0.05) << scanKindName(kind);
        EXPECT_GT(shares[6], 0.02) << scanKindName(kind);
        EXPECT_GT(shares[3] + shares[4] + shares[5], 0.01) << scanKindName(kind);
        double known = shares[1] + shares[2] + shares[3] + shares[4] + shares[5] + shares[6];
        EXPECT_NEAR(known, 1.0, 1e-9);
        if (kind == ScanKind::Mobile) EXPECT_GT(shares[1], 0.001);  // cars and poles
    }
}

TEST(SyntheticScan, IndoorDensityFallsWithDistanceFromTheStation) {
    const Generated g = generate(ScanKind::Indoor, 800000, 8, 2);
    ASSERT_EQ(g.layout.stations.size(), 1u);
    const glm::dvec3 st = g.layout.stations[0];
    // Floor points binned in 25 cm cells; median of the lit cells by horizontal distance.
    std::map<std::pair<int, int>, int> cells;
    for (const glm::dvec3& p : g.points.position)
        if (p.z < g.layout.bounds.min.z + 1e-6)
            ++cells[{static_cast<int>(std::floor(p.x / 0.25)),
                     static_cast<int>(std::floor(p.y / 0.25))}];
    std::vector<double> nearBand, farBand;
    for (const auto& [key, n] : cells) {
        const double cx = (key.first + 0.5) * 0.25 - st.x, cy = (key.second + 0.5) * 0.25 - st.y;
        const double r = std::sqrt(cx * cx + cy * cy);
        if (r > 1.0 && r < 1.5) nearBand.push_back(n);
        if (r > 2.5 && r < 3.0) farBand.push_back(n);
    }
    ASSERT_GT(nearBand.size(), 10u);
    ASSERT_GT(farBand.size(), 10u);
    auto median = [](std::vector<double> v) {
        std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
        return v[v.size() / 2];
    };
    EXPECT_GT(median(nearBand), 3.0 * median(farBand));
}

TEST(SyntheticScan, IndoorWallsOccludeAndDoorwaysLetRaysThrough) {
    // Two stations in two rooms side by side.
    const Generated g = generate(ScanKind::Indoor, 3000000, 12, 2);
    const ScanLayout& l = g.layout;
    ASSERT_EQ(l.stations.size(), 2u);
    ASSERT_EQ(l.rooms.size(), 2u);
    ASSERT_EQ(l.doorways.size(), 1u);
    auto grown = [](Box3d b, double e) {
        b.min -= glm::dvec3(e);
        b.max += glm::dvec3(e);
        return b;
    };
    std::size_t home = 0;
    while (home < l.rooms.size() && !l.rooms[home].contains(l.stations[0])) ++home;
    ASSERT_LT(home, l.rooms.size());
    const Box3d room = grown(l.rooms[home], 1e-6);
    // The first station's points come before the first gap in GPS time (moving the tripod).
    std::size_t inHome = 0, beyond = 0, n = 0;
    for (std::size_t i = 0; i < g.points.size(); ++i) {
        if (i > 0 && g.points.gpsTime[i] - g.points.gpsTime[i - 1] > 60.0) break;
        ++n;
        const glm::dvec3 p = g.points.position[i];
        if (room.contains(p)) {
            ++inHome;
            continue;
        }
        ++beyond;
        // Where the ray left the room, there must be an opening.
        const glm::dvec3 d = p - l.stations[0];
        double tExit = 1.0;
        for (int a = 0; a < 3; ++a) {
            if (d[a] > 0.0) tExit = std::min(tExit, (room.max[a] - l.stations[0][a]) / d[a]);
            if (d[a] < 0.0) tExit = std::min(tExit, (room.min[a] - l.stations[0][a]) / d[a]);
        }
        const glm::dvec3 exit = l.stations[0] + d * tExit;
        bool throughDoor = false;
        for (const Box3d& door : l.doorways)
            throughDoor = throughDoor || grown(door, 1e-6).contains(exit);
        ASSERT_TRUE(throughDoor) << "point " << i << " seen through a wall";
    }
    EXPECT_GT(inHome, n * 8 / 10);
    EXPECT_GT(beyond, 0u);
}

TEST(SyntheticScan, WrittenFileReadsBackWithinAMillimetre) {
    const auto dir = test::scratchDir("synthetic_scan_write");
    const auto file = dir / "mobile.las";
    ScanOptions o;
    o.kind = ScanKind::Mobile;
    o.points = 70000;
    o.seed = 17;
    o.origin = glm::dvec3(500000.0, 5700000.0, 100.0);
    ASSERT_TRUE(writeSyntheticScan(o, file).ok());
    const Generated g = generate(o.kind, o.points, o.seed, 2, o.origin);
    auto back = readAll(file, 1000000);
    ASSERT_TRUE(back.ok()) << back.error().message();
    ASSERT_EQ(back->size(), g.points.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < g.points.size(); ++i) {
        const glm::dvec3 d = back->position[i] - g.points.position[i];
        worst = std::max({worst, std::abs(d.x), std::abs(d.y), std::abs(d.z)});
    }
    EXPECT_LE(worst, 0.0005 + 1e-9);
    ASSERT_TRUE(back->has(kRgb) && back->has(kGpsTime) && back->has(kClassification));
    EXPECT_TRUE(back->rgb == g.points.rgb);
    EXPECT_TRUE(back->gpsTime == g.points.gpsTime);
    EXPECT_TRUE(back->classification == g.points.classification);
    EXPECT_TRUE(back->intensity == g.points.intensity);
    EXPECT_TRUE(back->returnNumber == g.points.returnNumber);
}
