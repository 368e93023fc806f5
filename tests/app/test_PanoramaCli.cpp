// pcvr panorama: a file of the asked size from a real scan; a bad width is exit code 2 naming it.

#include "render/Image.h"
#include "tests/app/RunPcvr.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace pcvr::test {
namespace {

TEST(PanoramaCli, WritesMonoAndStereoImagesOfTheAskedSize) {
    const auto dir = scratchDir("PanoramaCli");
    const std::string cloud = sharedData("las/autzen_trim.las").string();
    RunResult mono = runPcvr(
        {"panorama", cloud, "--out", dir.string(), "--width", "64", "--at", "636590,849216,440"});
    ASSERT_EQ(mono.exitCode, 0) << mono.err;
    auto image = render::readImage(dir / "mono.png");
    ASSERT_TRUE(image.ok()) << image.error().message();
    EXPECT_EQ(image->width, 64);
    EXPECT_EQ(image->height, 32);
    // Standing inside the scan, points are all around: most of the lower half is drawn.
    int drawn = 0;
    for (int y = 16; y < 32; ++y)
        for (int x = 0; x < 64; ++x) drawn += image->at(x, y, 0) + image->at(x, y, 1) > 0;
    EXPECT_GT(drawn, 64 * 16 / 2);

    RunResult stereo = runPcvr({"panorama", cloud, "--out", dir.string(), "--width", "64",
                                "--stereo", "--strips", "8", "--format", "jpeg"});
    ASSERT_EQ(stereo.exitCode, 0) << stereo.err;
    auto pair = render::readImage(dir / "stereo.jpg");
    ASSERT_TRUE(pair.ok()) << pair.error().message();
    EXPECT_EQ(pair->width, 64);
    EXPECT_EQ(pair->height, 64);
}

TEST(PanoramaCli, BadParametersAreExitCodeTwoNamingThem) {
    const auto dir = scratchDir("PanoramaCliBad");
    const std::string cloud = sharedData("las/autzen_trim.las").string();
    RunResult odd = runPcvr({"panorama", cloud, "--out", dir.string(), "--width", "63"});
    EXPECT_EQ(odd.exitCode, 2);
    EXPECT_NE(odd.err.find("width"), std::string::npos) << odd.err;
    RunResult strips = runPcvr(
        {"panorama", cloud, "--out", dir.string(), "--width", "64", "--stereo", "--strips", "5"});
    EXPECT_EQ(strips.exitCode, 2);
    EXPECT_NE(strips.err.find("strips"), std::string::npos) << strips.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "mono.png"));
}

}  // namespace
}  // namespace pcvr::test

namespace pcvr::test {
namespace {

TEST(ServeCli, AMissingFileIsExitCodeTwoAndAnAddressItCannotBindOne) {
    RunResult missing = runPcvr({"serve", "no_such_file.las", "--port", "0"});
    EXPECT_EQ(missing.exitCode, 2) << missing.err;
    EXPECT_NE(missing.err.find("no_such_file.las"), std::string::npos) << missing.err;
    RunResult unbindable = runPcvr({"serve", sharedData("las/autzen_trim.las").string(), "--bind",
                                    "192.0.2.1", "--port", "0"});
    EXPECT_EQ(unbindable.exitCode, 1) << unbindable.err;
    EXPECT_NE(unbindable.err.find("cannot listen"), std::string::npos) << unbindable.err;
}

TEST(PanoramaCli, AScenesNamedStyleIsAStyleAndAnUnknownOneExitCodeTwo) {
    const auto dir = scratchDir("PanoramaCliStyle");
    const nlohmann::json scene = {
        {"format", "pcvr-scene"},
        {"version", 1},
        {"clouds", {{{"path", sharedData("las/autzen_trim.las").string()}}}},
        {"render",
         {{"primitive", "square"}, {"point_size_px", 2}, {"effects", nlohmann::json::array()}}},
        {"styles", {{"heights", {{"color", "elevation"}, {"point_size_px", 4}}}}}};
    writeFile(dir / "scene.json", scene.dump());
    const std::vector<std::string> common = {
        "panorama", (dir / "scene.json").string(), "--width", "64",
        "--at",     "636590,849216,440",           "--out"};
    std::vector<std::string> plain = common, styled = common, unknown = common;
    plain.push_back((dir / "plain").string());
    styled.insert(styled.end(), {(dir / "styled").string(), "--style", "heights"});
    unknown.insert(unknown.end(), {(dir / "unknown").string(), "--style", "height"});
    RunResult a = runPcvr(plain);
    ASSERT_EQ(a.exitCode, 0) << a.err;
    RunResult b = runPcvr(styled);
    ASSERT_EQ(b.exitCode, 0) << b.err;
    auto p = render::readImage(dir / "plain" / "mono.png");
    auto s = render::readImage(dir / "styled" / "mono.png");
    ASSERT_TRUE(p.ok() && s.ok());
    EXPECT_GT(render::compareImages(*p, *s, 8).differingPixels, 100u);
    RunResult c = runPcvr(unknown);
    EXPECT_EQ(c.exitCode, 2);
    EXPECT_NE(c.err.find("request: style: 'height'"), std::string::npos) << c.err;
    EXPECT_NE(c.err.find("a style of the scene (heights)"), std::string::npos) << c.err;
}

TEST(JoinCli, ReplayAndViewNameABadServerUrlAndSayWhenNoneAnswers) {
    const auto dir = scratchDir("JoinCli");
    const std::string scene = sourcePath("scenes/measure_room.json").string();
    const std::string trace = writeShortTrace(dir).string();
    RunResult https = runPcvr({"replay", scene, "--trace", trace, "--out", dir.string(),
                               "--no-images", "--server", "https://127.0.0.1:8080"});
    EXPECT_EQ(https.exitCode, 2);
    EXPECT_NE(https.err.find("https://127.0.0.1:8080: url: "), std::string::npos) << https.err;
    RunResult view = runPcvr({"view", scene, "--hmd", "sim:" + trace, "--out", dir.string(),
                              "--server", "http://127.0.0.1:8080/scene"});
    EXPECT_EQ(view.exitCode, 2);
    EXPECT_NE(view.err.find("url: a server's URL has no path"), std::string::npos) << view.err;
    // Port 1 on loopback: nobody answers; the session does not start.
    RunResult nobody = runPcvr({"replay", scene, "--trace", trace, "--out", dir.string(),
                                "--no-images", "--server", "http://127.0.0.1:1"});
    EXPECT_EQ(nobody.exitCode, 1);
    EXPECT_NE(nobody.err.find("GET /scene: no answer"), std::string::npos) << nobody.err;
}

}  // namespace
}  // namespace pcvr::test
