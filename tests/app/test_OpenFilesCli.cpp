// pcvr view and pcvr replay on point cloud files named in place of a scene: defaults that show
// the data, a store built once for a large file and reused, and bad input that writes nothing.

#include "tests/app/RunPcvr.h"
#include "tests/support/TestData.h"
#include "tests/support/XServer.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace pcvr::test {
namespace {

/** Column `name` of poses.csv's first row. */
double firstPose(const std::filesystem::path& poses, const std::string& name) {
    std::ifstream in(poses);
    std::string header, row;
    std::getline(in, header);
    std::getline(in, row);
    std::istringstream h(header), r(row);
    std::string col, value;
    while (std::getline(h, col, ',') && std::getline(r, value, ','))
        if (col == name) return std::stod(value);
    ADD_FAILURE() << name << " not in " << header;
    return 0.0;
}

std::size_t filesIn(const std::filesystem::path& dir) {
    std::size_t n = 0;
    if (std::filesystem::exists(dir))
        for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
    return n;
}

TEST(CliOpenFiles, ReplayOfAFeetScanStandsAboveItInMetresOfTheData) {
    const auto dir = scratchDir("cli_open_replay");
    const RunResult r = runPcvr({"replay", sharedData("las/autzen_trim.las").string(), "--trace",
                                 writeShortTrace(dir).string(), "--out", (dir / "out").string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find("locomotion: flying"), std::string::npos) << r.err;
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / "frames" / "000000_left.png"));
    // Feet: a tracking metre is 1/0.3048 world units. The data spans 636,001.8..637,179.2 by
    // 848,935.2..849,497.9 ft, up to 520.5 ft: the eyes are a fifth of its width (235 ft) south
    // of it and a tenth (118 ft) above its top.
    const auto poses = dir / "out" / "poses.csv";
    EXPECT_NEAR(firstPose(poses, "rig_scale"), 1.0 / 0.3048, 1e-12);
    EXPECT_LT(firstPose(poses, "head_y"), 848935.2 - 200.0);
    EXPECT_GT(firstPose(poses, "head_z"), 520.5 + 100.0);
    EXPECT_NEAR(firstPose(poses, "head_x"), (636001.76 + 637179.22) / 2, 5.0);
}

TEST(CliOpenFiles, ALargeFileIsBuiltIntoAStoreOnceAndReused) {
    const auto dir = scratchDir("cli_open_store");
    const auto stores = dir / "stores";
    const std::vector<std::string> args = {
        "view",          sharedData("laz/autzen_trim.laz").string(),
        "--hmd",         "sim:" + writeShortTrace(dir).string(),
        "--store",       stores.string(),
        "--store-above", "1000"};
    const RunResult first = runPcvr(args);
    ASSERT_EQ(first.exitCode, 0) << first.err;
    EXPECT_NE(first.err.find("too large to draw whole: building a LOD store once"),
              std::string::npos)
        << first.err;
    EXPECT_NE(first.err.find("building autzen_trim.laz: reading"), std::string::npos) << first.err;
    EXPECT_NE(first.err.find("stores open (streaming)"), std::string::npos) << first.err;
    ASSERT_EQ(filesIn(stores), 1u) << "the store and nothing partial";
    const auto store = std::filesystem::directory_iterator(stores)->path();
    EXPECT_EQ(store.extension(), ".pcvr");
    const auto built = std::filesystem::last_write_time(store);

    const RunResult second = runPcvr(args);
    ASSERT_EQ(second.exitCode, 0) << second.err;
    EXPECT_NE(second.err.find("built earlier"), std::string::npos) << second.err;
    EXPECT_EQ(second.err.find("building"), std::string::npos) << second.err;
    EXPECT_EQ(filesIn(stores), 1u);
    EXPECT_EQ(std::filesystem::last_write_time(store), built);
}

TEST(CliOpenFiles, SeveralFilesAndAGeographicOne) {
    const auto dir = scratchDir("cli_open_geographic");
    const RunResult r =
        runPcvr({"replay", sharedData("las/epsg_4326.las").string(), "--trace",
                 writeShortTrace(dir).string(), "--out", (dir / "out").string(), "--no-images"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find("geographic coordinates (longitude and latitude in degrees) are not a "
                         "length unit; viewed in a local metric frame"),
              std::string::npos)
        << r.err;
    // The local frame is about the cloud's centre, in metres: the start is a few hundred metres
    // south of it, not at longitude -94.
    const auto poses = dir / "out" / "poses.csv";
    EXPECT_EQ(firstPose(poses, "rig_scale"), 1.0);
    EXPECT_LT(firstPose(poses, "head_y"), -500.0);
    EXPECT_GT(firstPose(poses, "head_y"), -2000.0);
    EXPECT_NEAR(firstPose(poses, "head_x"), 0.0, 1.0);

    const RunResult two =
        runPcvr({"replay", sharedData("las/1.2-with-color.las").string(),
                 sharedData("ply/bun_zipper.ply").string(), "--trace",
                 writeShortTrace(dir).string(), "--out", (dir / "out2").string(), "--no-images"});
    ASSERT_EQ(two.exitCode, 0) << two.err;
}

// The desk window backend on files: a plain file in feet and a file built into a store and
// streamed live, each in a small window (Xvfb when there is no display).
TEST(CliOpenFiles, TheDeskWindowShowsFiles) {
    std::string why;
    ASSERT_TRUE(ensureXDisplay(why)) << why;
    const auto dir = scratchDir("cli_open_desk");
    const RunResult plain =
        runPcvr({"view", sharedData("las/autzen_trim.las").string(), "--hmd", "desktop", "--frames",
                 "3", "--width", "160", "--height", "100"});
    ASSERT_EQ(plain.exitCode, 0) << plain.err;
    EXPECT_NE(plain.err.find("headset: desktop"), std::string::npos) << plain.err;
    EXPECT_NE(plain.err.find("locomotion: flying (for data 359 m across"), std::string::npos)
        << plain.err;
    EXPECT_NE(plain.err.find("showed 3 frames"), std::string::npos) << plain.err;

    const RunResult stored =
        runPcvr({"view", sharedData("e57/bunnyDouble.e57").string(), "--hmd", "desktop", "--frames",
                 "3", "--width", "160", "--height", "100", "--store", (dir / "stores").string(),
                 "--store-above", "1000"});
    ASSERT_EQ(stored.exitCode, 0) << stored.err;
    EXPECT_NE(stored.err.find("stores open (streaming)"), std::string::npos) << stored.err;
    EXPECT_NE(stored.err.find("locomotion: teleport"), std::string::npos) << stored.err;
    EXPECT_EQ(filesIn(dir / "stores"), 1u);
}

TEST(CliOpenFiles, CopcOpensInPlaceAndWritesNoStore) {
    // However many points: a COPC file already is a LOD tree, so nothing goes to the cache.
    const auto dir = scratchDir("cli_open_copc");
    const auto stores = dir / "stores";
    const RunResult r =
        runPcvr({"replay", sharedData("laz/1.2-with-color.copc.laz").string(), "--trace",
                 writeShortTrace(dir).string(), "--out", (dir / "out").string(), "--no-images",
                 "--store", stores.string(), "--store-above", "0"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find("COPC opened in place, 1065 points"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("stores open (synchronous)"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("building"), std::string::npos) << r.err;
    EXPECT_EQ(filesIn(stores), 0u);
}

TEST(CliOpenFiles, BadInputNamesTheFileAndWritesNothing) {
    const auto dir = scratchDir("cli_open_bad");
    const auto trace = writeShortTrace(dir).string();
    RunResult r = runPcvr(
        {"replay", (dir / "nope.las").string(), "--trace", trace, "--out", (dir / "out").string()});
    EXPECT_EQ(r.exitCode, 2);
    EXPECT_NE(r.err.find((dir / "nope.las").string() + ": no such file"), std::string::npos)
        << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out"));

    writeFile(dir / "bad.las", "LASF, and then nothing a header needs");
    r = runPcvr({"view", (dir / "bad.las").string(), "--hmd", "sim:" + trace, "--store",
                 (dir / "stores").string(), "--store-above", "0"});
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_NE(r.err.find("bad.las: "), std::string::npos) << r.err;
    EXPECT_EQ(filesIn(dir / "stores"), 0u);

    r = runPcvr({"replay", sharedData("las/1.2-with-color.las").string(), (dir / "s.json").string(),
                 "--trace", trace, "--out", (dir / "out").string()});
    EXPECT_EQ(r.exitCode, 2);
    EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

}  // namespace
}  // namespace pcvr::test
