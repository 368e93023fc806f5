// The command line end to end: pcvr info and pcvr replay on real data, exit codes, output files.

#include "render/Image.h"
#include "tests/app/RunPcvr.h"
#include "tests/support/ScopedEnv.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace pcvr::test {
namespace {

using nlohmann::json;

TEST(CliInfo, JsonDescribesARealLasFile) {
    const RunResult r = runPcvr({"info", "--json", sharedData("las/autzen_trim.las").string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const json j = json::parse(r.out);
    EXPECT_EQ(j["format"], "LAS");
    EXPECT_EQ(j["points"], 110000);
    EXPECT_EQ(j["color_depth"], 8);
    EXPECT_EQ(j["crs"], true);
    EXPECT_EQ(j["points_outside_header"], 0);
    EXPECT_TRUE(j["header_bounds"].is_object());
    // Full double precision: the bounds parse back to the exact values of the points.
    EXPECT_DOUBLE_EQ(j["bounds"]["min"][0].get<double>(), 636001.76);
    EXPECT_DOUBLE_EQ(j["bounds"]["max"][2].get<double>(), 520.51);
    const auto attributes = j["attributes"].get<std::vector<std::string>>();
    EXPECT_NE(std::find(attributes.begin(), attributes.end(), "rgb"), attributes.end());
}

TEST(CliInfo, JsonForTextAndPlyFilesHasNullHeaderBounds) {
    const RunResult r = runPcvr({"info", "--json", sharedData("ply/bun_zipper_res4.ply").string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const json j = json::parse(r.out);
    EXPECT_EQ(j["format"], "PLY");
    EXPECT_EQ(j["points"], 453);
    EXPECT_TRUE(j["header_bounds"].is_null());
    EXPECT_EQ(j["color_depth"], 0);
    EXPECT_EQ(j["crs"], false);
}

TEST(CliInfo, HeaderBoxThatMissesPointsIsReported) {
    const RunResult r = runPcvr({"info", "--json", sharedData("las/test1_4.las").string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const json j = json::parse(r.out);
    EXPECT_EQ(j["points"], 1000);
    EXPECT_GT(j["points_outside_header"].get<int>(), 0);
}

TEST(CliInfo, JsonReportsUnitsAndCrsName) {
    const RunResult feet = runPcvr({"info", "--json", sharedData("las/autzen_trim.las").string()});
    ASSERT_EQ(feet.exitCode, 0) << feet.err;
    const json j = json::parse(feet.out);
    EXPECT_EQ(j["crs_name"], "NAD_1983_HARN_Lambert_Conformal_Conic");
    EXPECT_EQ(j["units"]["horizontal_m"], 0.3048);
    EXPECT_EQ(j["units"]["vertical_m"], 0.3048);
    EXPECT_EQ(j["units"]["horizontal"], "foot");
    EXPECT_EQ(j["units"]["vertical_assumed"], true);
    EXPECT_EQ(j["units"]["geographic"], false);

    const RunResult degrees = runPcvr({"info", "--json", sharedData("las/epsg_4326.las").string()});
    ASSERT_EQ(degrees.exitCode, 0) << degrees.err;
    const json g = json::parse(degrees.out);
    EXPECT_TRUE(g["units"]["horizontal_m"].is_null());
    EXPECT_EQ(g["units"]["horizontal"], "degree");
    EXPECT_EQ(g["units"]["geographic"], true);

    // The CRS as PROJ names it: the COPC file's compound CRS, EPSG codes and units.
    const RunResult copc =
        runPcvr({"info", "--json", sharedData("laz/1.2-with-color.copc.laz").string()});
    ASSERT_EQ(copc.exitCode, 0) << copc.err;
    const json c = json::parse(copc.out)["crs_info"];
    EXPECT_EQ(c["name"], "NAD83 / Oregon LCC (m) + NAVD88 height (ftUS)");
    EXPECT_EQ(c["kind"], "projected");
    EXPECT_EQ(c["compound"], true);
    EXPECT_EQ(c["epsg"], 2991);
    EXPECT_EQ(c["vertical_epsg"], 6360);
    EXPECT_EQ(c["horizontal_unit"]["name"], "metre");
    EXPECT_EQ(c["vertical_unit"]["name"], "US survey foot");
    EXPECT_EQ(g["crs_info"]["kind"], "geographic");
    EXPECT_EQ(g["crs_info"]["epsg"], 4326);

    const RunResult none =
        runPcvr({"info", "--json", sharedData("las/1.2-with-color.las").string()});
    ASSERT_EQ(none.exitCode, 0) << none.err;
    EXPECT_TRUE(json::parse(none.out)["units"].is_null());
    EXPECT_TRUE(json::parse(none.out)["crs_name"].is_null());
    EXPECT_TRUE(json::parse(none.out)["crs_info"].is_null());

    const RunResult text = runPcvr({"info", sharedData("las/mvk-thin.las").string()});
    ASSERT_EQ(text.exitCode, 0) << text.err;
    // PROJ's US survey foot: 1200/3937 as its database gives it (an ulp from 1200.0 / 3937.0).
    EXPECT_NE(text.out.find("units:         horizontal US survey foot (0.30480060960121924 m); "
                            "vertical US survey foot (0.30480060960121924 m)"),
              std::string::npos)
        << text.out;
}

TEST(CliInfo, AStoreReportsTheUnitsItWasBuiltWith) {
    const auto dir = scratchDir("cli_store_units");
    const auto feet = dir / "feet.pcvr";
    const RunResult built =
        runPcvr({"build", sharedData("las/autzen_trim.las").string(), "-o", feet.string()});
    ASSERT_EQ(built.exitCode, 0) << built.err;
    const RunResult info = runPcvr({"info", "--json", feet.string()});
    ASSERT_EQ(info.exitCode, 0) << info.err;
    const json j = json::parse(info.out);
    EXPECT_EQ(j["format"], "pcvr-store");
    EXPECT_EQ(j["units"]["horizontal_m"], 0.3048);
    EXPECT_EQ(j["units"]["vertical_m"], 0.3048);
    EXPECT_EQ(j["units"]["horizontal"], "foot");
    EXPECT_EQ(j["units"]["vertical_assumed"], true);
    const RunResult text = runPcvr({"info", feet.string()});
    ASSERT_EQ(text.exitCode, 0) << text.err;
    EXPECT_NE(text.out.find("units:         horizontal foot (0.30480000000000002 m); vertical "
                            "foot (0.30480000000000002 m), assumed"),
              std::string::npos)
        << text.out;

    const auto none = dir / "none.pcvr";
    ASSERT_EQ(runPcvr({"build", sharedData("las/1.2-with-color.las").string(), "-o", none.string()})
                  .exitCode,
              0);
    const RunResult unknown = runPcvr({"info", "--json", none.string()});
    ASSERT_EQ(unknown.exitCode, 0) << unknown.err;
    EXPECT_TRUE(json::parse(unknown.out)["units"].is_null());
}

TEST(CliInfo, JsonDescribesAnE57File) {
    const RunResult r =
        runPcvr({"info", "--json", sharedData("e57/tinyCartesianFloatRgb.e57").string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const json j = json::parse(r.out);
    EXPECT_EQ(j["format"], "E57");
    EXPECT_EQ(j["version"], "1.0");
    EXPECT_EQ(j["points"], 2090);
    EXPECT_EQ(j["declared_points"], 2090);
    EXPECT_EQ(j["invalid_points"], 0);
    EXPECT_EQ(j["color_depth"], 8);
    EXPECT_EQ(j["attributes"], json::array({"rgb"}));
    EXPECT_EQ(j["points_outside_header"], 0);
    EXPECT_DOUBLE_EQ(j["bounds"]["max"][2].get<double>(), 298.53216552734375);
    ASSERT_EQ(j["scans"].size(), 1u);
    EXPECT_EQ(j["scans"][0]["name"], "exp2.fls.subsampled");
    EXPECT_EQ(j["scans"][0]["declared_points"], 2090);
    EXPECT_EQ(j["scans"][0]["coordinates"], "cartesian");
    EXPECT_EQ(j["scans"][0]["pose"]["rotation"], json::array({1.0, 0.0, 0.0, 0.0}));
    EXPECT_EQ(j["scans"][0]["fields"].size(), 6u);

    const RunResult text = runPcvr({"info", sharedData("e57/bunnyInt32.e57").string()});
    ASSERT_EQ(text.exitCode, 0) << text.err;
    EXPECT_NE(text.out.find("format:        E57 1.0"), std::string::npos) << text.out;
    EXPECT_NE(text.out.find("points:        30571"), std::string::npos) << text.out;
    EXPECT_NE(text.out.find("0 bunny: 30571 records, cartesian"), std::string::npos) << text.out;
}

TEST(CliInfo, UnsupportedAndMalformedInputExitWithTwo) {
    const auto dir = scratchDir("cli_bad_input");
    std::string e57 = readFile(sharedData("e57/bunnyDouble.e57"));
    e57[5 * 1024 + 7] ^= 0x40;
    writeFile(dir / "damaged.e57", e57);
    const RunResult damaged = runPcvr({"info", (dir / "damaged.e57").string()});
    EXPECT_EQ(damaged.exitCode, 2);
    EXPECT_NE(damaged.err.find((dir / "damaged.e57").string() + ": page 5: checksum mismatch"),
              std::string::npos)
        << damaged.err;
    EXPECT_TRUE(damaged.out.empty());

    const std::string las = readFile(sharedData("las/1.2-with-color.las"));
    writeFile(dir / "truncated.las", las.substr(0, 200));
    const RunResult t = runPcvr({"info", (dir / "truncated.las").string()});
    EXPECT_EQ(t.exitCode, 2);
    EXPECT_NE(t.err.find((dir / "truncated.las").string() + ": byte"), std::string::npos) << t.err;

    EXPECT_EQ(runPcvr({"info", (dir / "missing.las").string()}).exitCode, 2);
    EXPECT_EQ(runPcvr({"no-such-command"}).exitCode, 2);
    EXPECT_EQ(runPcvr({"info"}).exitCode, 2);
}

// Strings from a file reach JSON valid: a PLY format version with a byte that is not UTF-8 (106
// bytes) aborted `info --json` (the serializer threw, uncaught).
TEST(CliInfo, JsonIsValidWhateverBytesAFileHolds) {
    const auto dir = scratchDir("cli_info_utf8");
    const std::string ply =
        "ply\nformat ascii 1.\x80\nelement vertex 1\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n1 2 3\n";
    ASSERT_EQ(ply.size(), 106u);
    writeFile(dir / "v.ply", ply);
    const RunResult r = runPcvr({"info", "--json", (dir / "v.ply").string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const json j = json::parse(r.out, nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << r.out;
    EXPECT_EQ(j["version"], "ascii 1.\xEF\xBF\xBD");  // U+FFFD in place of the byte
    EXPECT_EQ(j["points"], 1);
}

// Errors that name the file, the place and the reason in words a user can act on.
TEST(CliInfo, ErrorsSayWhichFileAndWhy) {
    const auto dir = scratchDir("cli_info_errors");
    const auto err = [](const std::vector<std::string>& args) {
        const RunResult r = runPcvr(args);
        EXPECT_EQ(r.exitCode, 2) << r.err;
        EXPECT_TRUE(r.out.empty()) << r.out;
        return r.err;
    };
    EXPECT_EQ(err({"info", (dir / "missing.las").string()}),
              "pcvr: " + (dir / "missing.las").string() + ": no such file\n");
    EXPECT_EQ(err({"info", dir.string()}),
              "pcvr: " + dir.string() + ": is a folder, not a point cloud file\n");
    writeFile(dir / "empty.xyz", "");
    EXPECT_EQ(err({"info", (dir / "empty.xyz").string()}),
              "pcvr: " + (dir / "empty.xyz").string() + ": the file is empty (0 bytes)\n");
    writeFile(dir / "big.ptx",
              "1\n1\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1e308 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n"
              "10 2 3 0.5\n");
    EXPECT_NE(err({"info", "--json", (dir / "big.ptx").string()})
                  .find("big.ptx: line 11: coordinate is NaN or infinite after the transform"),
              std::string::npos);
    // build names the input, not "input 1", and exits with 2 rather than crashing.
    writeFile(dir / "far.xyz", "-1e308 -1e308 -1e308\n1e308 1e308 1e308\n");
    const std::string build =
        err({"build", (dir / "far.xyz").string(), "-o", (dir / "far.pcvr").string()});
    EXPECT_NE(build.find("pcvr: " + (dir / "far.xyz").string() + ": coordinate -1e+308 along x"),
              std::string::npos)
        << build;
    EXPECT_FALSE(std::filesystem::exists(dir / "far.pcvr"));
}

/** A scene with the small coloured Autzen file, standing on its south edge looking north. */
std::filesystem::path writeScene(const std::filesystem::path& dir) {
    return writeAutzenScene(dir, "scene.json", sharedData("las/1.2-with-color.las"));
}

std::vector<std::string> lines(const std::filesystem::path& file) {
    std::ifstream in(file);
    std::vector<std::string> out;
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
}

TEST(CliReplay, WritesBothEyesFrameTimesAndPoses) {
    const auto dir = scratchDir("cli_replay");
    const RunResult r = runPcvr({"replay", writeScene(dir).string(), "--trace",
                                 writeShortTrace(dir).string(), "--out", (dir / "out").string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    // 30 ms at 90 Hz: frames at 0, 11.1 and 22.2 ms.
    const auto frames = lines(dir / "out/frames.csv");
    ASSERT_EQ(frames.size(), 4u);
    // The scene draws a plain file: no store budget, no nodes; the default passes.
    EXPECT_EQ(frames[0],
              "frame,t_ns,cpu_ms,gpu_ms,points,budget,nodes,target_ms,missed,gpu_ms_clear,"
              "gpu_ms_points");
    EXPECT_EQ(frames[2].substr(0, 11), "1,11111111,");
    // GPU time of every frame is positive and bounded by a sane wall time (llvmpipe once gave
    // the machine's uptime for the first elapsed-time query of a context).
    for (std::size_t i = 1; i < frames.size(); ++i) {
        std::vector<std::string> cols;
        std::stringstream row(frames[i]);
        for (std::string c; std::getline(row, c, ',');) cols.push_back(c);
        ASSERT_EQ(cols.size(), 11u) << frames[i];
        EXPECT_EQ(cols[4], "2130") << frames[i];              // 1065 points, both eyes
        EXPECT_EQ(cols[5], "0");                              // budget
        EXPECT_EQ(cols[6], "0");                              // nodes
        EXPECT_DOUBLE_EQ(std::stod(cols[7]), 1000.0 / 90.0);  // the Vive's refresh period
        // Missed: the slower of the GPU time and the step's wall time (within cpu_ms) was over.
        const double target = 1000.0 / 90.0;
        if (std::stod(cols[3]) > target) EXPECT_EQ(cols[8], "1") << frames[i];
        if (std::max(std::stod(cols[2]), std::stod(cols[3])) <= target)
            EXPECT_EQ(cols[8], "0") << frames[i];
        const double gpuMs = std::stod(cols[3]);
        EXPECT_GT(gpuMs, 0.0) << frames[i];
        EXPECT_LT(gpuMs, 60'000.0) << frames[i];
        // The passes' columns add up to the frame's GPU time.
        EXPECT_NEAR(std::stod(cols[9]) + std::stod(cols[10]), gpuMs, 1e-6 * gpuMs + 1e-9);
    }
    const auto poses = lines(dir / "out/poses.csv");
    ASSERT_EQ(poses.size(), 4u);
    EXPECT_EQ(poses[1].rfind("0,0,637200,848900,421.69", 0), 0u) << poses[1];

    for (const char* eye : {"left", "right"}) {
        auto img = render::readImage(dir / "out/frames" / (std::string("000002_") + eye + ".png"));
        ASSERT_TRUE(img.ok()) << img.error().message();
        EXPECT_EQ(img->width, 1080);
        EXPECT_EQ(img->height, 1200);
        std::size_t lit = 0;
        for (int y = 0; y < img->height; ++y)
            for (int x = 0; x < img->width; ++x)
                if (img->at(x, y, 0) + img->at(x, y, 1) + img->at(x, y, 2) > 0) ++lit;
        EXPECT_GT(lit, 500u) << eye << " eye shows no points";
    }
    EXPECT_FALSE(std::filesystem::exists(dir / "out/frames.csv.partial"));
}

TEST(CliReplay, IsDeterministic) {
    const auto dir = scratchDir("cli_replay_twice");
    const auto scene = writeScene(dir);
    const auto trace = writeShortTrace(dir);
    for (const char* out : {"a", "b"})
        ASSERT_EQ(runPcvr({"replay", scene.string(), "--trace", trace.string(), "--out",
                           (dir / out).string(), "--frames", "2"})
                      .exitCode,
                  0);
    // readOutput fails on a missing or empty file: two runs that wrote nothing are no proof.
    const std::string poses = readOutput(dir / "a/poses.csv");
    EXPECT_EQ(lines(dir / "a/poses.csv").size(), 3u) << "a header and 2 frames";
    EXPECT_EQ(poses, readOutput(dir / "b/poses.csv"));
    for (const char* f : {"frames/000001_left.png", "frames/000001_right.png"})
        EXPECT_EQ(readOutput(dir / "a" / f), readOutput(dir / "b" / f)) << f;
}

TEST(CliReplay, BadSceneOrTraceExitsWithTwoAndWritesNothing) {
    const auto dir = scratchDir("cli_replay_bad");
    writeFile(dir / "bad_trace.json",
              R"({"format":"pcvr-trace","version":1,"samples":[{"t_ns":0}]})");
    const RunResult r =
        runPcvr({"replay", writeScene(dir).string(), "--trace", (dir / "bad_trace.json").string(),
                 "--out", (dir / "out").string()});
    EXPECT_EQ(r.exitCode, 2);
    EXPECT_NE(r.err.find("bad_trace.json: sample 0: missing head"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out"));

    writeFile(dir / "bad_scene.json", R"({"format":"pcvr-scene","version":1,"clouds":[]})");
    const RunResult s = runPcvr({"replay", (dir / "bad_scene.json").string(), "--trace",
                                 writeShortTrace(dir).string(), "--out", (dir / "out").string()});
    EXPECT_EQ(s.exitCode, 2);
    EXPECT_NE(s.err.find("bad_scene.json: clouds: must be a non-empty array"), std::string::npos)
        << s.err;
}

TEST(CliReplay, WithoutOpenGl45ExitsWithThreeAndWritesNothing) {
    const auto dir = scratchDir("cli_replay_no_gl45");
    // Mesa then offers at most OpenGL 3.3, as an old driver would.
    const ScopedEnv oldDriver("MESA_GL_VERSION_OVERRIDE", "3.3");
    const RunResult r = runPcvr({"replay", writeScene(dir).string(), "--trace",
                                 writeShortTrace(dir).string(), "--out", (dir / "out").string()});
    EXPECT_EQ(r.exitCode, 3) << r.err;
    EXPECT_NE(r.err.find("OpenGL 4.5"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out/frames.csv"));
}

}  // namespace
}  // namespace pcvr::test
