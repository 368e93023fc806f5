// `pcvr replay scan model`: a model named beside a scan is drawn by its own timed pass; a
// malformed one is bad input naming the file (exit 2).

#include "tests/app/RunPcvr.h"
#include "tests/support/MeshFiles.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

namespace pcvr::test {
namespace {

TEST(CliMeshes, AModelBesideAScanIsDrawnAndTimedAsMeshes) {
    const auto dir = scratchDir("cli_meshes");
    // A 100 m block in the middle of the Autzen data, in its own (feet) coordinates.
    writeGltf(dir / "block.glb", boxMesh({636500.0, 849100.0, 400.0}, {636800.0, 849300.0, 500.0}));
    const RunResult r = runPcvr(
        {"replay", sharedData("las/autzen_trim.las").string(), (dir / "block.glb").string(),
         "--trace", writeShortTrace(dir).string(), "--out", (dir / "out").string(), "--no-images"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find("block.glb: 12 triangles"), std::string::npos) << r.err;
    const std::string frames = readOutput(dir / "out" / "frames.csv");
    EXPECT_NE(frames.find(",gpu_ms_points,gpu_ms_meshes"), std::string::npos)
        << frames.substr(0, 300);

    writeFile(dir / "bad.glb", "glTF, truncated");
    const RunResult bad =
        runPcvr({"replay", sharedData("las/autzen_trim.las").string(), (dir / "bad.glb").string(),
                 "--trace", writeShortTrace(dir).string(), "--out", (dir / "out2").string()});
    EXPECT_EQ(bad.exitCode, 2) << bad.err;
    EXPECT_NE(bad.err.find((dir / "bad.glb").string() + ": "), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace pcvr::test
