// Meshes in a session: the scene's meshes block and models named beside clouds, placement in the
// world's units, and the tools' picks, which hit a mesh wall in front of the points and the
// points in front of it or past it.

#include "app/session/Scene.h"
#include "app/session/SessionClouds.h"
#include "app/session/SessionMeshes.h"
#include "app/session/SessionPick.h"
#include "tests/render/GlTest.h"
#include "tests/session/PlaneFile.h"
#include "tests/support/MeshFiles.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace pcvr::session {
namespace {

using nlohmann::json;

json sceneWith(const json& meshes) {
    return {{"format", "pcvr-scene"},
            {"version", 1},
            {"clouds", {{{"path", "scan.las"}}}},
            {"meshes", meshes}};
}

TEST(SceneMeshes, TheMeshesBlockIsReadWithItsDefaults) {
    auto scene = parseScene(sceneWith({{{"path", "a.glb"}},
                                       {{"path", "/abs/b.obj"},
                                        {"origin", {636590.5, 849216.0, 420.0}},
                                        {"rotation_deg", {0, 0, 30}},
                                        {"scale", 2.0},
                                        {"units", "foot"},
                                        {"up", "z"},
                                        {"opacity", 0.5},
                                        {"visible", false}}}),
                            "s.json", "/data");
    ASSERT_TRUE(scene.ok()) << scene.error().message();
    ASSERT_EQ(scene->meshes.size(), 2u);
    const SceneMesh& a = scene->meshes[0];
    EXPECT_EQ(a.path, "/data/a.glb");
    EXPECT_EQ(a.placement.origin, glm::dvec3(0.0));
    EXPECT_EQ(a.placement.scale, 1.0);
    EXPECT_EQ(a.placement.opacity, 1.0f);
    EXPECT_TRUE(a.placement.visible);
    EXPECT_FALSE(a.unitToMetre);
    EXPECT_EQ(a.up, mesh::UpAxis::Y);
    const SceneMesh& b = scene->meshes[1];
    EXPECT_EQ(b.path, "/abs/b.obj");
    EXPECT_EQ(b.placement.origin, glm::dvec3(636590.5, 849216.0, 420.0));
    EXPECT_EQ(b.placement.rotationDeg, glm::dvec3(0, 0, 30));
    EXPECT_EQ(b.placement.scale, 2.0);
    EXPECT_EQ(b.unitToMetre, 0.3048);
    EXPECT_EQ(b.up, mesh::UpAxis::Z);
    EXPECT_EQ(b.placement.opacity, 0.5f);
    EXPECT_FALSE(b.placement.visible);
}

TEST(SceneMeshes, MistakesInTheBlockSayWhere) {
    const std::vector<std::pair<json, std::string>> cases = {
        {json::object(), "s.json: meshes: must be an array"},
        {{{{"origin", {0, 0, 0}}}}, "s.json: meshes[0]: needs a \"path\" string"},
        {{{{"path", "a.glb"}, {"colour", 1}}}, "s.json: meshes[0].colour: unknown key"},
        {{{{"path", "a.glb"}, {"up", "x"}}}, "s.json: meshes[0].up: must be \"y\" or \"z\""},
        {{{{"path", "a.glb"}, {"opacity", 2}}}, "s.json: meshes[0].opacity: must be within 0..1"},
        {{{{"path", "a.glb"}, {"scale", 0}}}, "s.json: meshes[0].scale: must be within"},
        {{{{"path", "a.glb"}, {"origin", {1, 2}}}},
         "s.json: meshes[0].origin: must be an array of 3 numbers"},
        {{{{"path", "a.glb"}, {"units", "degree"}}},
         "s.json: meshes[0].units: a model's units must be a length"},
        {{{{"path", "a.glb"}, {"visible", 1}}}, "s.json: meshes[0].visible: must be true or false"},
    };
    for (const auto& [meshes, expected] : cases) {
        auto scene = parseScene(sceneWith(meshes), "s.json", "/data");
        ASSERT_FALSE(scene.ok()) << expected;
        EXPECT_EQ(scene.error().message().substr(0, expected.size()), expected);
    }
}

TEST(SceneMeshes, ModelFilesBesideCloudsAreMeshes) {
    const auto dir = pcvr::test::scratchDir("scene_meshes_inputs");
    const auto las = test::writePlaneLas(dir / "scan.las", {0, 0, 0}, 2, 0.1);
    pcvr::test::writeGltf(dir / "model.glb", pcvr::test::boxMesh({0, 0, 0}, {1, 1, 1}));
    auto scene = openInputs(std::vector<std::string>{las.string(), (dir / "model.glb").string()});
    ASSERT_TRUE(scene.ok()) << scene.error().message();
    EXPECT_EQ(scene->clouds.size(), 1u);
    ASSERT_EQ(scene->meshes.size(), 1u);
    EXPECT_EQ(scene->meshes[0].path, dir / "model.glb");
    auto alone = openInputs(std::vector<std::string>{(dir / "model.glb").string()});
    ASSERT_FALSE(alone.ok());
    EXPECT_NE(alone.error().message().find("name a point cloud beside the models"),
              std::string::npos);
}

class SessionMeshesGl : public render::test::GlTest {};

// A scanned floor (points 2 cm apart at 5e6 m) with a planned wall standing on it (a mesh 20 cm
// thick, 2 m long, 2 m tall): a ray through the wall answers on the wall, a ray past it and one
// that meets the floor first answer with the floor's scan points.
TEST_F(SessionMeshesGl, PicksHitTheWallInFrontAndThePointsPastIt) {
    const auto dir = pcvr::test::scratchDir("session_meshes_pick");
    const glm::dvec3 centre(5e6, 4e6, 100.0);
    Scene scene = sceneForClouds(
        {test::writePlaneLas(dir / "floor.las", centre, 100, 0.02, glm::u16vec3(200))});
    pcvr::test::writeGltf(dir / "wall.glb",
                          pcvr::test::boxMesh({-0.1, -1.0, 0.0}, {0.1, 1.0, 2.0}));
    SceneMesh wall{dir / "wall.glb"};
    wall.placement.origin = centre;
    scene.meshes.push_back(wall);
    render::RenderSettings settings;
    auto renderer = render::StereoRenderer::create(settings);
    ASSERT_TRUE(renderer.ok());
    auto clouds = SessionClouds::load(scene, scene.locomotion, **renderer, {});
    ASSERT_TRUE(clouds.ok()) << clouds.error().message();
    auto meshes = SessionMeshes::load(scene, clouds->unitToMetre, **renderer);
    ASSERT_TRUE(meshes.ok()) << meshes.error().message();
    EXPECT_EQ(meshes->triangles, 12u);
    SessionPicker picker(**renderer, *clouds, &*meshes);

    const auto rayTo = [&](const glm::dvec3& from, const glm::dvec3& to) {
        interaction::PickRequest r;
        r.rayWorld = Ray{centre + from, glm::normalize(to - from)};
        r.radiusM = 0.01;
        return r;
    };
    // Through the wall's west face at x = -0.1, 0.55 m up.
    auto hit = picker.pick(rayTo({-2.0, 0.0, 1.5}, {1.0, 0.0, 0.0}));
    ASSERT_TRUE(hit.has_value());
    EXPECT_NEAR(hit->x - centre.x, -0.1, 1e-6);
    EXPECT_NEAR(hit->y - centre.y, 0.0, 1e-6);
    EXPECT_NEAR(hit->z - centre.z, 0.55, 1e-6);
    // Past the wall's end (y = 1.5): the floor's scan point near (-1, 1.5, 0).
    hit = picker.pick(rayTo({-2.0, 1.5, 1.5}, {-1.0, 1.5, 0.0}));
    ASSERT_TRUE(hit.has_value());
    EXPECT_NEAR(hit->z, centre.z, 1e-6);
    EXPECT_NEAR(hit->x - centre.x, -1.0, 0.03);
    // The floor before the wall: the ray meets the points at x = -1 first.
    hit = picker.pick(rayTo({-2.0, 0.0, 1.5}, {-1.0, 0.0, 0.0}));
    ASSERT_TRUE(hit.has_value());
    EXPECT_NEAR(hit->z, centre.z, 1e-6);
    EXPECT_NEAR(hit->x - centre.x, -1.0, 0.03);
    // A hidden wall is not picked.
    render::StereoRenderer& r = **renderer;
    meshes->placements[0].visible = false;
    r.setMeshPlacement(meshes->ids[0], meshes->placements[0]);
    hit = picker.pick(rayTo({-2.0, 0.0, 1.5}, {1.0, 0.0, 0.0}));
    ASSERT_TRUE(hit.has_value());
    EXPECT_NEAR(hit->z, centre.z, 1e-6);
    expectNoGlErrors();
}

TEST_F(SessionMeshesGl, ModelsAreScaledFromTheirUnitsIntoTheWorlds) {
    // A scan in feet (autzen_trim's CRS): a 10 m box in metres is 32.8 world units across.
    const auto dir = pcvr::test::scratchDir("session_meshes_units");
    pcvr::test::writeGltf(dir / "box.glb", pcvr::test::boxMesh({0, 0, 0}, {10, 10, 10}));
    Scene scene = sceneForClouds({pcvr::test::sharedData("las/autzen_trim.las")});
    SceneMesh box{dir / "box.glb"};
    box.unitToMetre = 1.0;
    box.placement.origin = {636590.0, 849216.0, 420.0};
    scene.meshes.push_back(box);
    auto renderer = render::StereoRenderer::create(render::RenderSettings{});
    ASSERT_TRUE(renderer.ok());
    auto meshes = SessionMeshes::load(scene, 0.3048, **renderer);
    ASSERT_TRUE(meshes.ok()) << meshes.error().message();
    EXPECT_DOUBLE_EQ(meshes->placements[0].scale, 1.0 / 0.3048);
    const Ray down{box.placement.origin + glm::dvec3(5.0, 5.0, 100.0), {0, 0, -1}};
    EXPECT_NEAR(*meshes->raycast(down, 1000.0), 100.0 - 10.0 / 0.3048, 1e-6);
    // A malformed model is the scene's error, naming the file.
    pcvr::test::writeFile(dir / "bad.glb", "glTF but not really");
    scene.meshes[0].path = dir / "bad.glb";
    auto bad = SessionMeshes::load(scene, 0.3048, **renderer);
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().exitCode(), 2);
    EXPECT_NE(bad.error().message().find("bad.glb"), std::string::npos);
}

}  // namespace
}  // namespace pcvr::session
