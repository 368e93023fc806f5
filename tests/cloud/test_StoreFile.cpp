// Stores built from the real files of ../shared/data and from generated scans, and damaged
// stores (made at test time in a scratch folder) that must be reported, never read as garbage.

#include "cloud/io/LasWriter.h"
#include "cloud/io/Reader.h"
#include "cloud/scan/SyntheticScan.h"
#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"
#include "cloud/store/detail/StoreFormat.h"
#include "tests/cloud/test_StoreSupport.h"
#include "tests/support/TestData.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace pcvr::cloud {
namespace {

using test::sharedData;
using ::testing::HasSubstr;

// Every input point must be matched by one stored point with the same attributes within the
// float-offset bound (2^-24 of the offset from the node's origin per axis), and no stored point
// twice: a multiset comparison that does not depend on rounding to a grid.
std::vector<test::BuiltPoint> inputPoints(const std::vector<std::filesystem::path>& files,
                                          std::uint32_t stored) {
    std::vector<test::BuiltPoint> out;
    for (const auto& f : files) {
        auto all = readAll(f, 10'000'000);
        EXPECT_TRUE(all.ok()) << all.error().message();
        if (!all.ok()) return out;
        for (std::size_t i = 0; i < all->size(); ++i) {
            test::BuiltPoint p;
            p.position = all->position[i];
            if (stored & kRgb) p.rgb = all->rgb[i];
            if (stored & kIntensity) p.intensity = all->intensity[i];
            if (stored & kClassification) p.classification = all->classification[i];
            out.push_back(p);
        }
    }
    return out;
}

void expectSameMultiset(const std::vector<test::BuiltPoint>& input, const Store& store) {
    auto storedOr = test::readAllNodes(store);
    ASSERT_TRUE(storedOr.ok()) << storedOr.error().message();
    const std::vector<test::BuiltPoint>& stored = *storedOr;
    ASSERT_EQ(stored.size(), input.size());
    const Box3d bounds = store.header().bounds;
    const double cell = std::max({bounds.size().x, bounds.size().y, bounds.size().z, 1e-6}) / 4096;
    const auto cellOf = [&](const glm::dvec3& p) {
        return glm::i64vec3(glm::floor((p - bounds.min) / cell));
    };
    struct Hash {
        std::size_t operator()(const glm::i64vec3& c) const {
            return std::hash<long long>()(c.x * 73856093LL ^ c.y * 19349663LL ^ c.z * 83492791LL);
        }
    };
    std::unordered_map<glm::i64vec3, std::vector<std::size_t>, Hash> grid;
    for (std::size_t i = 0; i < input.size(); ++i) grid[cellOf(input[i].position)].push_back(i);
    std::vector<char> used(input.size(), 0);
    std::size_t unmatched = 0;
    for (const test::BuiltPoint& s : stored) {
        const glm::i64vec3 c = cellOf(s.position);
        bool found = false;
        for (int dz = -1; dz <= 1 && !found; ++dz)
            for (int dy = -1; dy <= 1 && !found; ++dy)
                for (int dx = -1; dx <= 1 && !found; ++dx) {
                    auto it = grid.find(c + glm::i64vec3(dx, dy, dz));
                    if (it == grid.end()) continue;
                    for (std::size_t i : it->second) {
                        const test::BuiltPoint& p = input[i];
                        if (used[i] || p.rgb != s.rgb || p.intensity != s.intensity ||
                            p.classification != s.classification)
                            continue;
                        bool near = true;
                        for (int a = 0; a < 3; ++a)
                            near = near && std::abs(p.position[a] - s.position[a]) <=
                                               std::abs(s.offset[a]) * std::ldexp(1.0, -24) + 1e-9;
                        if (!near) continue;
                        used[i] = 1;
                        found = true;
                        break;
                    }
                }
        if (!found) ++unmatched;
    }
    EXPECT_EQ(unmatched, 0u) << "stored points without an input point";
}

struct FileCase {
    std::vector<const char*> files;
    std::uint32_t attributes;
    std::uint32_t nodePoints;  // small enough that the memory floor forces partitions
};

class StoreFromFiles : public ::testing::TestWithParam<FileCase> {};

TEST_P(StoreFromFiles, SameMultisetInMemoryAndOutOfCore) {
    const FileCase& c = GetParam();
    std::vector<std::filesystem::path> files;
    for (const char* f : c.files) files.push_back(sharedData(f));
    const auto dir = test::scratchDir("StoreFromFiles");
    for (bool outOfCore : {false, true}) {
        BuildOptions options;
        options.nodePoints = c.nodePoints;
        options.tempDir = dir;
        if (outOfCore) options.maxMemoryBytes = 1;
        const auto out = dir / (outOfCore ? "ooc.pcvr" : "mem.pcvr");
        auto stats = buildStore(files, out, options);
        ASSERT_TRUE(stats.ok()) << stats.error().message();
        EXPECT_EQ(stats->outOfCore, outOfCore);
        EXPECT_EQ(stats->attributes, c.attributes);
        auto store = Store::open(out);
        ASSERT_TRUE(store.ok()) << store.error().message();
        test::expectTreeInvariants(**store);
        expectSameMultiset(inputPoints(files, c.attributes), **store);
    }
}

INSTANTIATE_TEST_SUITE_P(
    SharedData, StoreFromFiles,
    ::testing::Values(FileCase{{"las/autzen_trim.las"}, kRgb | kIntensity | kClassification, 1024},
                      // Two inputs in one frame (both Autzen, feet): one store of 111,065 points.
                      FileCase{{"las/autzen_trim.las", "las/1.2-with-color.las"},
                               kRgb | kIntensity | kClassification,
                               1024},
                      // No colour; intensity as stored by the PLY reader.
                      FileCase{{"ply/bun_zipper.ply"}, kIntensity, 1024},
                      // Raw integers near the int32 limit, scale 1.16e-6, offsets 1.7e6.
                      FileCase{{"las/test1_4.las"}, kIntensity | kClassification, 64}),
    [](const ::testing::TestParamInfo<FileCase>& info) {
        std::string name = std::filesystem::path(info.param.files.front()).stem().string();
        if (info.param.files.size() > 1) name += "_and_more";
        for (char& ch : name)
            if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
        return name;
    });

TEST(StoreFromFiles, GeneratedScansOfEachKind) {
    const auto dir = test::scratchDir("StoreFromFiles.Scans");
    for (ScanKind kind : {ScanKind::Aerial, ScanKind::Mobile, ScanKind::Indoor}) {
        const auto las = dir / (std::string(scanKindName(kind)) + ".las");
        ScanOptions scan;
        scan.kind = kind;
        scan.points = 150'000;
        scan.seed = 5;
        scan.origin = glm::dvec3(5.0e5, 5.2e6, 100.0);  // UTM-sized coordinates
        ASSERT_TRUE(writeSyntheticScan(scan, las).ok());
        const std::vector<std::filesystem::path> files = {las};
        BuildOptions options;
        options.nodePoints = 4096;
        options.maxMemoryBytes = 8u << 20;  // forces partitions: 150,000 points need 6 MB
        options.tempDir = dir;
        auto stats = buildStore(files, dir / "scan.pcvr", options);
        ASSERT_TRUE(stats.ok()) << stats.error().message();
        auto store = Store::open(dir / "scan.pcvr");
        ASSERT_TRUE(store.ok());
        test::expectTreeInvariants(**store);
        const std::uint32_t attrs = kRgb | kIntensity | kClassification;
        expectSameMultiset(inputPoints(files, attrs), **store);
        // The root covers the scan: more than 90% of its extent along x and y.
        auto root = (*store)->readNode(0);
        ASSERT_TRUE(root.ok());
        Box3d box;
        for (std::size_t i = 0; i < root->size(); ++i) box.extend(root->position(i));
        const glm::dvec3 all = (*store)->header().bounds.size();
        EXPECT_GT(box.size().x, 0.9 * all.x) << scanKindName(kind);
        EXPECT_GT(box.size().y, 0.9 * all.y) << scanKindName(kind);
        std::filesystem::remove(las);
    }
}

// A small valid store to damage: autzen_trim's 110,000 points, K = 8192, 14 nodes.
std::string makeStore(const std::filesystem::path& dir) {
    const std::vector<std::filesystem::path> files = {sharedData("las/autzen_trim.las")};
    BuildOptions options;
    options.nodePoints = 8192;
    auto stats = buildStore(files, dir / "good.pcvr", options);
    EXPECT_TRUE(stats.ok());
    return test::readFile(dir / "good.pcvr");
}

Error openError(const std::filesystem::path& file) {
    auto store = Store::open(file);
    EXPECT_FALSE(store.ok());
    return store.ok() ? Error{} : store.error();
}

TEST(StoreDamaged, FlippedPayloadByteNamesTheNode) {
    const auto dir = test::scratchDir("StoreDamaged.Payload");
    std::string bytes = makeStore(dir);
    auto good = Store::open(dir / "good.pcvr");
    ASSERT_TRUE(good.ok());
    const StoreNode node = (*good)->nodes()[5];
    bytes[node.offset + node.byteSize / 2] ^= 0x10;
    test::writeFile(dir / "flip.pcvr", bytes);
    auto store = Store::open(dir / "flip.pcvr");
    ASSERT_TRUE(store.ok()) << "the table is intact; only node 5's payload is damaged";
    for (std::uint32_t i = 0; i < (*store)->nodes().size(); ++i)
        if (i != 5) {
            EXPECT_TRUE((*store)->readNode(i).ok()) << i;
        }
    auto bad = (*store)->readNode(5);
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().kind, ErrorKind::BadInput);
    EXPECT_THAT(bad.error().message(),
                HasSubstr("byte " + std::to_string(node.offset) + ": node 5: checksum mismatch"));
}

TEST(StoreDamaged, TruncatedStores) {
    const auto dir = test::scratchDir("StoreDamaged.Truncated");
    const std::string bytes = makeStore(dir);
    for (std::size_t keep : {bytes.size() - 1, bytes.size() / 2, std::size_t{300}, std::size_t{100},
                             std::size_t{4}, std::size_t{0}}) {
        test::writeFile(dir / "cut.pcvr", bytes.substr(0, keep));
        const Error e = openError(dir / "cut.pcvr");
        EXPECT_EQ(e.kind, ErrorKind::BadInput) << keep;
        EXPECT_THAT(e.message(), HasSubstr("cut.pcvr: byte ")) << keep;
        if (keep >= detail::kStoreHeaderSize) {
            EXPECT_THAT(e.message(), HasSubstr("(truncated)")) << keep;
        }
    }
    // Extra bytes are as suspect as missing ones.
    test::writeFile(dir / "long.pcvr", bytes + "x");
    EXPECT_THAT(openError(dir / "long.pcvr").message(), HasSubstr("trailing data"));
}

TEST(StoreDamaged, BadMagicWrongVersionAndHeaderChecksum) {
    const auto dir = test::scratchDir("StoreDamaged.Header");
    const std::string bytes = makeStore(dir);
    std::string magic = bytes;
    magic[0] = 'Q';
    test::writeFile(dir / "magic.pcvr", magic);
    EXPECT_THAT(openError(dir / "magic.pcvr").message(), HasSubstr("byte 0: not a pcvr store"));
    EXPECT_FALSE(isStoreFile(dir / "magic.pcvr"));
    EXPECT_TRUE(isStoreFile(dir / "good.pcvr"));

    std::string version = bytes;
    version[detail::kHeaderVersionAt] = 2;
    test::writeFile(dir / "version.pcvr", version);
    EXPECT_THAT(openError(dir / "version.pcvr").message(),
                HasSubstr("byte 8: unsupported store version 2"));

    std::string header = bytes;
    header[detail::kHeaderPointsAt] ^= 1;
    test::writeFile(dir / "header.pcvr", header);
    EXPECT_THAT(openError(dir / "header.pcvr").message(),
                HasSubstr("byte 252: header checksum mismatch"));
}

// Re-seals a damaged header or table so that checks past the checksums are reached.
void reseal(std::string& bytes) {
    using namespace detail;
    auto* b = reinterpret_cast<unsigned char*>(bytes.data());
    const auto nodes = getLe<std::uint32_t>(b + kHeaderNodeCountAt);
    const std::size_t table = std::min<std::size_t>(std::size_t{nodes} * kStoreNodeRecordSize,
                                                    bytes.size() - kStoreHeaderSize);
    putLe<std::uint32_t>(b + kHeaderTableChecksumAt, crc32c(b + kStoreHeaderSize, table));
    putLe<std::uint32_t>(b + kHeaderChecksumAt, crc32c(b, kHeaderChecksumAt));
}

TEST(StoreDamaged, InconsistentTablesBehindValidChecksums) {
    using namespace detail;
    const auto dir = test::scratchDir("StoreDamaged.Table");
    const std::string bytes = makeStore(dir);
    const std::size_t node3 = kStoreHeaderSize + 3 * kStoreNodeRecordSize;
    struct Damage {
        const char* name;
        std::function<void(unsigned char*)> apply;
        const char* message;
    };
    const std::vector<Damage> cases = {
        {"table byte", [](unsigned char* b) { b[kStoreHeaderSize + 7] ^= 1; },
         "node table checksum mismatch"},
        {"count", [&](unsigned char* b) { putLe<std::uint32_t>(b + node3 + kNodePointsAt, 9000); },
         "node 3: point count"},
        {"offset past end",
         [&](unsigned char* b) { putLe<std::uint64_t>(b + node3 + kNodeOffsetAt, 1ull << 40); },
         "node 3: payload past the end of the file"},
        {"size", [&](unsigned char* b) { putLe<std::uint64_t>(b + node3 + kNodeByteSizeAt, 12); },
         "node 3: payload size inconsistent"},
        {"parent", [&](unsigned char* b) { putLe<std::int32_t>(b + node3 + kNodeParentAt, 7); },
         "node 3: invalid parent"},
        {"depth", [&](unsigned char* b) { putLe<std::uint32_t>(b + node3 + kNodeDepthAt, 9); },
         "node 3: depth inconsistent"},
        {"child", [&](unsigned char* b) { putLe<std::int32_t>(b + node3 + kNodeFirstChildAt, 1); },
         "node 3: invalid children"},
        {"node count", [&](unsigned char* b) { putLe<std::uint32_t>(b + kHeaderNodeCountAt, 99); },
         "byte 24: 99 nodes inconsistent with 110000 points"},
        {"points", [&](unsigned char* b) { putLe<std::uint64_t>(b + kHeaderPointsAt, 109999); },
         "nodes hold 110000 points, header says 109999"},
        {"colour depth",
         [&](unsigned char* b) { putLe<std::uint32_t>(b + kHeaderColorDepthAt, 12); },
         "colour depth 12"},
    };
    for (const Damage& d : cases) {
        std::string damaged = bytes;
        auto* b = reinterpret_cast<unsigned char*>(damaged.data());
        d.apply(b);
        if (std::string(d.name) != "table byte") reseal(damaged);
        test::writeFile(dir / "bad.pcvr", damaged);
        const Error e = openError(dir / "bad.pcvr");
        EXPECT_EQ(e.kind, ErrorKind::BadInput) << d.name;
        EXPECT_THAT(e.message(), HasSubstr(d.message)) << d.name;
        EXPECT_THAT(e.message(), HasSubstr("bad.pcvr: byte ")) << d.name;
    }
}

// What checksums cannot catch: a store written wrong (or forged) with matching checksums must not
// put NaN, infinities or far-off points on the GPU.
TEST(StoreDamaged, NonFiniteOrStrayOriginsAndPositionsBehindValidChecksums) {
    using namespace detail;
    const auto dir = test::scratchDir("StoreDamaged.Values");
    const std::string bytes = makeStore(dir);
    const std::size_t node3 = kStoreHeaderSize + 3 * kStoreNodeRecordSize;
    for (double bad : {std::nan(""), 1e308, -std::numeric_limits<double>::infinity()}) {
        std::string damaged = bytes;
        auto* b = reinterpret_cast<unsigned char*>(damaged.data());
        putLe<double>(b + node3 + kNodeOriginAt + 8, bad);
        reseal(damaged);
        test::writeFile(dir / "origin.pcvr", damaged);
        const Error e = openError(dir / "origin.pcvr");
        EXPECT_EQ(e.kind, ErrorKind::BadInput) << bad;
        EXPECT_THAT(e.message(),
                    HasSubstr("origin.pcvr: byte " + std::to_string(node3 + kNodeOriginAt) +
                              ": node 3: origin"))
            << bad;
        EXPECT_THAT(e.message(), HasSubstr("is not a finite position inside the node's bounds"))
            << bad;
    }

    auto good = Store::open(dir / "good.pcvr");
    ASSERT_TRUE(good.ok());
    const StoreNode node = (*good)->nodes()[5];
    for (float bad : {std::nanf(""), 1e30f}) {
        std::string damaged = bytes;
        auto* b = reinterpret_cast<unsigned char*>(damaged.data());
        const std::size_t point = 7;
        putLe<float>(b + node.offset + point * 12 + 4, bad);
        putLe<std::uint32_t>(b + kStoreHeaderSize + 5 * kStoreNodeRecordSize + kNodeChecksumAt,
                             crc32c(b + node.offset, node.byteSize));
        reseal(damaged);
        test::writeFile(dir / "points.pcvr", damaged);
        auto store = Store::open(dir / "points.pcvr");
        ASSERT_TRUE(store.ok()) << store.error().message();
        EXPECT_TRUE((*store)->readNode(4).ok());
        auto read = (*store)->readNode(5);
        ASSERT_FALSE(read.ok()) << bad;
        EXPECT_EQ(read.error().kind, ErrorKind::BadInput);
        EXPECT_THAT(read.error().message(),
                    HasSubstr("points.pcvr: byte " + std::to_string(node.offset + point * 12) +
                              ": node 5: point 7 at ("))
            << bad;
        EXPECT_THAT(read.error().message(), HasSubstr("lies outside the node's bounds")) << bad;
    }
}

// Units: the inputs' CRS units go into header bytes 132..163; stores without them (no CRS, inputs
// that disagree, stores from before units were kept) say nothing and still open.
TEST(StoreUnits, TheInputsUnitsAreKept) {
    const auto dir = test::scratchDir("StoreUnits.Kept");
    BuildOptions options;
    options.nodePoints = 8192;
    const std::vector<std::filesystem::path> feet = {sharedData("las/autzen_trim.las")};
    ASSERT_TRUE(buildStore(feet, dir / "feet.pcvr", options).ok());
    auto store = Store::open(dir / "feet.pcvr");
    ASSERT_TRUE(store.ok()) << store.error().message();
    const std::optional<LinearUnits>& u = (*store)->header().units;
    ASSERT_TRUE(u.has_value());
    EXPECT_EQ(u->horizontalM, 0.3048);
    EXPECT_EQ(u->verticalM, 0.3048);
    EXPECT_EQ(u->horizontalName, "foot");
    EXPECT_TRUE(u->verticalAssumed);
    EXPECT_FALSE(u->geographic);

    const std::vector<std::filesystem::path> survey = {sharedData("las/test1_4.las")};
    ASSERT_TRUE(buildStore(survey, dir / "survey.pcvr", options).ok());
    store = Store::open(dir / "survey.pcvr");
    ASSERT_TRUE(store.ok());
    ASSERT_TRUE((*store)->header().units.has_value());
    // PROJ's US survey foot (its database's 0.30480060960121902) is within an ulp or two of
    // 1200/3937.
    EXPECT_NEAR(*(*store)->header().units->horizontalM, 1200.0 / 3937.0, 1e-15);
    EXPECT_EQ((*store)->header().units->verticalName, "US survey foot");
    EXPECT_FALSE((*store)->header().units->verticalAssumed);

    const std::vector<std::filesystem::path> geographic = {sharedData("las/epsg_4326.las")};
    ASSERT_TRUE(buildStore(geographic, dir / "degrees.pcvr", options).ok());
    store = Store::open(dir / "degrees.pcvr");
    ASSERT_TRUE(store.ok());
    ASSERT_TRUE((*store)->header().units.has_value());
    EXPECT_TRUE((*store)->header().units->geographic);
    EXPECT_FALSE((*store)->header().units->horizontalM.has_value());
    EXPECT_EQ((*store)->header().units->horizontalName, "degree");

    const std::vector<std::filesystem::path> none = {sharedData("las/1.2-with-color.las")};
    ASSERT_TRUE(buildStore(none, dir / "none.pcvr", options).ok());
    store = Store::open(dir / "none.pcvr");
    ASSERT_TRUE(store.ok());
    EXPECT_FALSE((*store)->header().units.has_value());
    const std::vector<std::filesystem::path> mixed = {sharedData("las/autzen_trim.las"),
                                                      sharedData("las/test1_4.las")};
    ASSERT_TRUE(buildStore(mixed, dir / "mixed.pcvr", options).ok());
    store = Store::open(dir / "mixed.pcvr");
    ASSERT_TRUE(store.ok());
    EXPECT_FALSE((*store)->header().units.has_value());
}

TEST(StoreUnits, OldStoresOpenAndDamagedUnitsAreRefused) {
    using namespace detail;
    const auto dir = test::scratchDir("StoreUnits.Damaged");
    const std::string bytes = makeStore(dir);  // autzen: feet
    std::string old = bytes;
    std::fill(old.begin() + 132, old.begin() + 164, '\0');  // as written before units were kept
    reseal(old);
    test::writeFile(dir / "old.pcvr", old);
    auto store = Store::open(dir / "old.pcvr");
    ASSERT_TRUE(store.ok()) << store.error().message();
    EXPECT_FALSE((*store)->header().units.has_value());

    std::string nan = bytes;
    putLe<double>(reinterpret_cast<unsigned char*>(nan.data()) + kHeaderUnitsAt + 8, std::nan(""));
    reseal(nan);
    test::writeFile(dir / "nan.pcvr", nan);
    EXPECT_THAT(openError(dir / "nan.pcvr").message(), HasSubstr("byte 140: invalid units"));
    std::string negative = bytes;
    putLe<double>(reinterpret_cast<unsigned char*>(negative.data()) + kHeaderUnitsAt, -0.3048);
    reseal(negative);
    test::writeFile(dir / "negative.pcvr", negative);
    EXPECT_THAT(openError(dir / "negative.pcvr").message(), HasSubstr("byte 132: invalid units"));
    std::string flags = bytes;
    // Bits 0-3 are known (bit 3 geocentric); bit 4 is not.
    putLe<std::uint32_t>(reinterpret_cast<unsigned char*>(flags.data()) + kHeaderUnitsFlagsAt, 17);
    reseal(flags);
    test::writeFile(dir / "flags.pcvr", flags);
    EXPECT_THAT(openError(dir / "flags.pcvr").message(),
                HasSubstr("byte 148: unknown units flags"));
    std::string zScale = bytes;
    putLe<double>(reinterpret_cast<unsigned char*>(zScale.data()) + kHeaderZScaledAt, -2.0);
    reseal(zScale);
    test::writeFile(dir / "zscale.pcvr", zScale);
    EXPECT_THAT(openError(dir / "zscale.pcvr").message(), HasSubstr("byte 152: invalid z scale"));
}

TEST(StoreUnits, HeightsInAnotherUnitAreBuiltIntoTheHorizontalOne) {
    // A compound CRS: UTM metres over heights in international feet. The store holds z in
    // metres, says so, and keeps the factor (0.3048) for measurements to go back by.
    const auto dir = test::scratchDir("StoreUnits.ZScaled");
    const auto las = dir / "feet.las";
    LasWriteOptions o;
    o.pointFormat = 6;
    o.offset = {500000.0, 5000000.0, 0.0};
    o.wktCrs = true;
    o.crsWkt =
        "COMPD_CS[\"UTM 32N + height (ft)\",PROJCS[\"WGS 84 / UTM zone 32N\",GEOGCS[\"WGS 84\","
        "DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,298.257223563]],PRIMEM[\"Greenwich\",0],"
        "UNIT[\"degree\",0.0174532925199433]],PROJECTION[\"Transverse_Mercator\"],"
        "PARAMETER[\"central_meridian\",9],PARAMETER[\"scale_factor\",0.9996],"
        "PARAMETER[\"false_easting\",500000],UNIT[\"metre\",1]],"
        "VERT_CS[\"height (ft)\",VERT_DATUM[\"x\",2005],UNIT[\"foot\",0.3048]]]";
    PointChunk points;
    points.reset(0);
    for (int i = 0; i < 100; ++i) points.position.push_back({500000.0 + i, 5000000.0, 10.0 * i});
    auto w = LasWriter::create(las, o);
    ASSERT_TRUE(w);
    ASSERT_TRUE((*w)->write(points));
    ASSERT_TRUE((*w)->close());
    const std::vector<std::filesystem::path> inputs = {las};
    ASSERT_TRUE(buildStore(inputs, dir / "s.pcvr", BuildOptions{}).ok());
    auto store = Store::open(dir / "s.pcvr");
    ASSERT_TRUE(store.ok()) << store.error().message();
    const LinearUnits& u = *(*store)->header().units;
    EXPECT_DOUBLE_EQ(u.zScaled, 0.3048);
    EXPECT_EQ(u.verticalM, 1.0);
    EXPECT_EQ(u.horizontalM, 1.0);
    EXPECT_NEAR((*store)->header().bounds.max.z, 990.0 * 0.3048, 1e-3);
    EXPECT_NEAR((*store)->header().bounds.min.x, 500000.0, 1e-3);
}

TEST(StoreRanges, OldStoresOpenWithoutThemAndDamagedOnesAreRefused) {
    using namespace detail;
    const auto dir = test::scratchDir("StoreRanges.Damaged");
    const std::string bytes = makeStore(dir);  // autzen: intensity and colour
    auto good = Store::open(dir / "good.pcvr");
    ASSERT_TRUE(good.ok());
    ASSERT_TRUE((*good)->header().ranges);
    EXPECT_TRUE((*good)->header().ranges->intensity);
    EXPECT_TRUE((*good)->header().ranges->z);
    const auto at = [](std::string& b, std::size_t offset) {
        return reinterpret_cast<unsigned char*>(b.data()) + offset;
    };
    // As written before the ranges were kept: flag and fields zero.
    std::string old = bytes;
    std::fill(old.begin() + kHeaderRangesAt, old.begin() + kHeaderRangesAt + 24, '\0');
    putLe<std::uint32_t>(at(old, kHeaderFlagsAt),
                         getLe<std::uint32_t>(at(old, kHeaderFlagsAt)) & ~kFlagRanges);
    reseal(old);
    test::writeFile(dir / "old.pcvr", old);
    auto store = Store::open(dir / "old.pcvr");
    ASSERT_TRUE(store.ok()) << store.error().message();
    EXPECT_FALSE((*store)->header().ranges.has_value());

    std::string backwards = bytes;
    putLe<std::uint16_t>(at(backwards, kHeaderRangesAt), 60000);
    putLe<std::uint16_t>(at(backwards, kHeaderRangesAt + 2), 10);
    reseal(backwards);
    test::writeFile(dir / "backwards.pcvr", backwards);
    EXPECT_THAT(openError(dir / "backwards.pcvr").message(),
                HasSubstr("byte 224: intensity range runs backwards"));
    std::string nan = bytes;
    putLe<double>(at(nan, kHeaderRangesAt + 16), std::nan(""));
    reseal(nan);
    test::writeFile(dir / "nan.pcvr", nan);
    EXPECT_THAT(openError(dir / "nan.pcvr").message(), HasSubstr("byte 232: invalid height range"));
}

TEST(StoreDamaged, ReadNodeOutOfRange) {
    const auto dir = test::scratchDir("StoreDamaged.Range");
    makeStore(dir);
    auto store = Store::open(dir / "good.pcvr");
    ASSERT_TRUE(store.ok());
    auto r = (*store)->readNode(static_cast<std::uint32_t>((*store)->nodes().size()));
    ASSERT_FALSE(r.ok());
    EXPECT_THAT(r.error().message(), HasSubstr("out of range"));
}

TEST(StoreFormatCrc, KnownVectors) {
    // CRC-32C check value of "123456789" (RFC 3720 / iSCSI).
    EXPECT_EQ(detail::crc32c("123456789", 9), 0xE3069283u);
    EXPECT_EQ(detail::crc32c("", 0), 0u);
    // Continuation equals one pass.
    const std::string s = "the quick brown fox jumps over the lazy dog, twice over";
    EXPECT_EQ(detail::crc32c(s.data() + 10, s.size() - 10, detail::crc32c(s.data(), 10)),
              detail::crc32c(s.data(), s.size()));
}

}  // namespace
}  // namespace pcvr::cloud
