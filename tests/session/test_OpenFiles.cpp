// Point cloud files opened without a scene: units from the file's CRS (or the scene's override),
// geographic coordinates in a local metric frame, the default start and locomotion, and the
// cached stores of files too large to draw whole. On the shared scans.

#include "app/session/CloudUnits.h"
#include "app/session/FileStores.h"
#include "app/session/Replay.h"
#include "app/session/Scene.h"
#include "app/session/Session.h"

#include "cloud/io/LasWriter.h"
#include "cloud/io/Reader.h"
#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"
#include "hmd/HmdFactory.h"
#include "hmd/Profiles.h"
#include "hmd/Script.h"
#include "hmd/SimulatedHmd.h"
#include "tests/render/GlTest.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <chrono>
#include <cmath>
#include <numbers>

namespace pcvr::session {
namespace {

constexpr double kUsFootM = 1200.0 / 3937.0;

cloud::CloudHeader headerOf(const std::string& relative) {
    auto reader = cloud::openReader(test::sharedData(relative));
    EXPECT_TRUE(reader.ok()) << reader.error().message();
    return reader ? (*reader)->header() : cloud::CloudHeader{};
}

CloudUnits unitsOf(const std::string& relative,
                   const std::optional<UnitsOverride>& override = std::nullopt) {
    const cloud::CloudHeader h = headerOf(relative);
    return resolveUnits(h, override, h.headerBounds.value_or(Box3d{}), relative);
}

TEST(CloudUnits, FeetScansAreScaledByTheirCrsUnit) {
    for (const char* f : {"las/autzen_trim.las", "laz/autzen_trim.laz", "las/autzen_trim_7.las"}) {
        const CloudUnits u = unitsOf(f);
        EXPECT_EQ(u.unitToMetre, 0.3048) << f;
        EXPECT_EQ(u.verticalUnitToMetre, 0.3048) << f;
        EXPECT_EQ(u.name, "foot") << f;
        EXPECT_EQ(u.source, "crs") << f;
        EXPECT_FALSE(u.localFrame) << f;
    }
    for (const char* f : {"las/test1_4.las", "las/mvk-thin.las"}) {
        const CloudUnits u = unitsOf(f);
        EXPECT_NEAR(u.unitToMetre, kUsFootM, 1e-12) << f;
        EXPECT_NEAR(u.verticalUnitToMetre, kUsFootM, 1e-12) << f;
        EXPECT_EQ(u.name, "US survey foot") << f;
    }
    // No CRS: metres, assumed.
    const CloudUnits plain = unitsOf("las/1.2-with-color.las");
    EXPECT_EQ(plain.unitToMetre, 1.0);
    EXPECT_EQ(plain.source, "assumed");
}

TEST(CloudUnits, ASceneOverridesTheFile) {
    auto parsed = parseScene(
        nlohmann::json::parse(
            R"({"format": "pcvr-scene", "version": 1, "clouds": [{"path": "a.las", "units": "m"},
                {"path": "b.las", "units": 0.5}, {"path": "c.las", "units": "us_ft"},
                {"path": "d.las"}]})"),
        "scene.json", "/data");
    ASSERT_TRUE(parsed.ok()) << parsed.error().message();
    ASSERT_EQ(parsed->cloudUnits.size(), 4u);
    ASSERT_TRUE(parsed->cloudUnits[0] && parsed->cloudUnits[1] && parsed->cloudUnits[2]);
    EXPECT_FALSE(parsed->cloudUnits[3]);
    EXPECT_EQ(parsed->cloudUnits[1]->unitToMetre, 0.5);
    EXPECT_NEAR(parsed->cloudUnits[2]->unitToMetre, kUsFootM, 1e-15);

    const CloudUnits metres = unitsOf("las/autzen_trim.las", parsed->cloudUnits[0]);
    EXPECT_EQ(metres.unitToMetre, 1.0);
    EXPECT_EQ(metres.source, "scene");
    EXPECT_EQ(unitsOf("las/autzen_trim.las", parsed->cloudUnits[1]).unitToMetre, 0.5);

    auto bad = parseScene(nlohmann::json::parse(R"({"format": "pcvr-scene", "version": 1,
                              "clouds": [{"path": "a.las", "units": "furlong"}]})"),
                          "scene.json", "/data");
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(
        bad.error().message().rfind("scene.json: clouds[0].units: must be metres per unit", 0), 0u)
        << bad.error().message();
    bad = parseScene(nlohmann::json::parse(R"({"format": "pcvr-scene", "version": 1,
                         "clouds": [{"path": "a.las", "units": -1}]})"),
                     "scene.json", "/data");
    EXPECT_FALSE(bad.ok());
}

TEST(CloudUnits, GeographicCoordinatesAreViewedInALocalMetricFrame) {
    const cloud::CloudHeader h = headerOf("las/epsg_4326.las");
    ASSERT_TRUE(h.headerBounds);
    const CloudUnits u = resolveUnits(h, std::nullopt, *h.headerBounds, "epsg_4326.las");
    ASSERT_TRUE(u.localFrame);
    EXPECT_EQ(u.unitToMetre, 1.0);
    EXPECT_EQ(u.name, "degree");
    EXPECT_NEAR(u.localFrame->originDeg().x, h.headerBounds->center().x, 1e-12);
    EXPECT_NEAR(u.localFrame->originDeg().y, h.headerBounds->center().y, 1e-12);
    // The file spans about 0.0229 by 0.0106 degrees at 31 N: about 2.2 by 1.2 km, not 0.02 m.
    const Box3d local = u.localFrame->toLocal(*h.headerBounds);
    EXPECT_NEAR(local.size().x, h.headerBounds->size().x * 95490.0, 50.0);
    EXPECT_GT(local.size().x, 2000.0);
    EXPECT_LT(local.size().x, 2400.0);
    EXPECT_GT(local.size().y, 1000.0);
    EXPECT_LT(local.size().y, 1300.0);
    // About the centre: east symmetric; north within the parallels' curvature in the frame
    // (dlon^2 sin(lat) cos(lat) N / 2: 6 cm here).
    EXPECT_NEAR(local.center().x, 0.0, 1e-6);
    EXPECT_NEAR(local.center().y, 0.0, 0.1);

    // A CRS that says degrees over projected coordinates is not believed.
    const cloud::CloudHeader feet = headerOf("las/autzen_trim.las");
    cloud::CloudHeader lying = feet;
    lying.units->geographic = true;
    lying.units->horizontalM.reset();
    EXPECT_FALSE(resolveUnits(lying, std::nullopt, *feet.headerBounds, "lying").localFrame);
}

/** test1_4.las (US survey feet) with its vertical unit made the metre, in a scratch folder. */
std::filesystem::path metreHeights(const std::string& test) {
    std::string bytes = test::readFile(test::sharedData("las/test1_4.las"));
    const std::string from = "UNIT[\"US survey foot\",1.0]";
    const std::string to = "UNIT[\"metre\",1.0000000000]";
    EXPECT_EQ(from.size(), to.size());
    std::size_t n = 0;
    for (std::size_t at = bytes.find(from); at != std::string::npos; at = bytes.find(from, at))
        bytes.replace(at, from.size(), to), ++n;
    EXPECT_GE(n, 1u);
    const auto file = test::scratchDir(test) / "heights_in_metres.las";
    test::writeFile(file, bytes);
    return file;
}

// Horizontal US survey feet, heights in metres: z is scaled into feet (1 / 0.3048006...), so a
// rig that scales every axis alike shows true heights.
TEST(CloudUnits, AVerticalUnitOtherThanTheHorizontalOneScalesZ) {
    const auto file = metreHeights("vertical_units");
    auto reader = cloud::openReader(file);
    ASSERT_TRUE(reader.ok()) << reader.error().message();
    const cloud::CloudHeader h = (*reader)->header();
    ASSERT_TRUE(h.units && h.units->verticalM);
    ASSERT_EQ(*h.units->verticalM, 1.0);
    const CloudUnits u = resolveUnits(h, std::nullopt, *h.headerBounds, file.string());
    EXPECT_NEAR(u.unitToMetre, kUsFootM, 1e-15);
    EXPECT_NEAR(u.zScale, 1.0 / kUsFootM, 1e-12);
    EXPECT_EQ(u.verticalUnitToMetre, u.unitToMetre) << "world z is in the horizontal unit";
    EXPECT_EQ(unitsOf("las/test1_4.las").zScale, 1.0);
    EXPECT_EQ(unitsOf("las/autzen_trim.las").zScale, 1.0) << "vertical assumed alike";

    auto scaled = cloud::withZScaled(std::move(reader).value(), u.zScale);
    EXPECT_NEAR(scaled->header().headerBounds->max.z, h.headerBounds->max.z / kUsFootM, 1e-9);
    EXPECT_EQ(scaled->header().units->verticalM, scaled->header().units->horizontalM);
    EXPECT_NEAR(scaled->header().units->zScaled, u.zScale, 1e-15) << "the store keeps it";
    cloud::PointChunk chunk;
    ASSERT_TRUE(scaled->read(chunk, 10).ok());
    const cloud::PointChunk raw = cloud::readAll(file, 1u << 24).value();
    ASSERT_FALSE(chunk.position.empty());
    EXPECT_EQ(chunk.position[0].x, raw.position[0].x);
    EXPECT_NEAR(chunk.position[0].z, raw.position[0].z / kUsFootM, 1e-9);
}

TEST(OpenInputs, SceneFilesCloudFilesAndMistakes) {
    const auto dir = test::scratchDir("open_inputs");
    const std::string las = test::sharedData("las/autzen_trim.las").string();
    const std::string e57 = test::sharedData("e57/bunnyInt32.e57").string();
    auto files = openInputs({las, e57}, dir / "stores", 123);
    ASSERT_TRUE(files.ok()) << files.error().message();
    ASSERT_EQ(files->clouds.size(), 2u);
    EXPECT_EQ(files->cloudUnits.size(), 2u);
    EXPECT_EQ(files->locomotionBySize, Scene::BySize::TechniqueAndSpeeds);
    EXPECT_FALSE(files->startGiven);
    EXPECT_EQ(files->storeAbovePoints, 123u);
    EXPECT_EQ(files->storeDir, dir / "stores");

    test::writeFile(dir / "scene.json",
                    R"({"format": "pcvr-scene", "version": 1, "clouds": [{"path": ")" + las +
                        R"("}], "start": {"position": [1, 2, 3]}})");
    auto scene = openInputs({(dir / "scene.json").string()});
    ASSERT_TRUE(scene.ok()) << scene.error().message();
    EXPECT_TRUE(scene->startGiven);
    EXPECT_EQ(scene->locomotionBySize, Scene::BySize::Off);

    auto missing = openInputs({(dir / "nope.las").string()});
    ASSERT_FALSE(missing.ok());
    EXPECT_EQ(missing.error().message(), (dir / "nope.las").string() + ": no such file");
    EXPECT_EQ(missing.error().kind, ErrorKind::BadInput);
    auto mixed = openInputs({(dir / "scene.json").string(), las});
    ASSERT_FALSE(mixed.ok());
    EXPECT_NE(mixed.error().message().find("a scene file is opened alone"), std::string::npos);
}

TEST(DefaultStart, TheEyesAreAboveAndOutsideTheBoundsLookingAcross) {
    Box3d b;
    b.extend(glm::dvec3(1000.0, 2000.0, 100.0));
    b.extend(glm::dvec3(1400.0, 2200.0, 150.0));
    Scene scene;  // no start
    for (const double unit : {1.0, 0.3048}) {
        const Rig rig = startRig(scene, b, unit);
        EXPECT_DOUBLE_EQ(rig.scale, 1.0 / unit);
        EXPECT_EQ(rig.headingDeg, 0.0);
        const glm::dvec3 eye = rig.worldPoint({0.0, 1.7, 0.0});
        EXPECT_DOUBLE_EQ(eye.x, 1200.0);
        EXPECT_DOUBLE_EQ(eye.y, 2000.0 - 0.2 * 400.0) << "south of the bounds";
        EXPECT_DOUBLE_EQ(eye.z, 150.0 + 0.1 * 400.0) << "above their top";
    }
    // A small object: half a metre back at least, beyond the near plane.
    Box3d bunny;
    bunny.extend(glm::dvec3(0.0));
    bunny.extend(glm::dvec3(0.15, 0.15, 0.12));
    EXPECT_DOUBLE_EQ(startRig(scene, bunny).worldPoint({0.0, 1.7, 0.0}).y, -0.5);
    // A scene's own start wins; its scale is in metres of the data.
    scene.startGiven = true;
    scene.start.positionWorld = {1.0, 2.0, 3.0};
    scene.start.scale = 2.0;
    const Rig given = startRig(scene, b, 0.3048);
    EXPECT_EQ(given.positionWorld, glm::dvec3(1.0, 2.0, 3.0));
    EXPECT_DOUBLE_EQ(given.scale, 2.0 / 0.3048);
}

TEST(DefaultLocomotion, FollowsTheDataSize) {
    Box3d room;
    room.extend(glm::dvec3(0.0));
    room.extend(glm::dvec3(8.0, 6.0, 3.0));
    EXPECT_EQ(locomotionForSize(room, 1.0).technique, locomotion::Technique::PointTeleport);
    // 8 m of feet is still a room; 300 ft wide is not.
    EXPECT_EQ(locomotionForSize(room, 0.3048).technique, locomotion::Technique::PointTeleport);
    Box3d city;
    city.extend(glm::dvec3(0.0));
    city.extend(glm::dvec3(3000.0, 1500.0, 80.0));
    const locomotion::Config c = locomotionForSize(city, 1.0);
    EXPECT_EQ(c.technique, locomotion::Technique::JoystickFlying);
    EXPECT_DOUBLE_EQ(c.settings.flySpeedMps, 200.0) << "3 km in 15 s";
    EXPECT_DOUBLE_EQ(locomotionForSize(city, 0.3048).settings.flySpeedMps, 3000.0 * 0.3048 / 15.0);
    EXPECT_TRUE(locomotion::validateSettings(c.settings, "test").ok());
    EXPECT_EQ(locomotionForSize(Box3d{}, 1.0).technique, locomotion::Technique::PointTeleport);
}

TEST(FileStores, NamedByPathSizeAndTimeBuiltOnceAndReused) {
    const auto dir = test::scratchDir("file_stores");
    const auto las = dir / "scan.las";
    std::filesystem::copy_file(test::sharedData("las/1.2-with-color.las"), las);
    auto path = fileStorePath(las, dir / "stores", std::nullopt);
    ASSERT_TRUE(path.ok()) << path.error().message();
    EXPECT_EQ(path->parent_path(), dir / "stores");
    EXPECT_EQ(path->filename().string().rfind("scan-", 0), 0u);
    auto again = fileStorePath(las, dir / "stores", std::nullopt);
    EXPECT_EQ(*again, *path);
    auto frame = geo::LocalFrame::about(*geo::crsFromEpsg(4326), {1.0, 2.0, 0.0});
    ASSERT_TRUE(frame);
    auto framed = fileStorePath(las, dir / "stores", *frame);
    EXPECT_NE(*framed, *path) << "the local frame is part of the key";

    // An interrupted build's leftover is not a store.
    std::filesystem::create_directories(dir / "stores");
    test::writeFile(path->string() + ".partial", "PCVRSTOR half a store");
    ASSERT_TRUE(ensureFileStore(las, *path, std::nullopt).ok());
    ASSERT_TRUE(cloud::isStoreFile(*path));
    EXPECT_FALSE(std::filesystem::exists(path->string() + ".partial"));
    auto store = cloud::Store::open(*path);
    ASSERT_TRUE(store.ok()) << store.error().message();
    EXPECT_EQ((*store)->header().points, 1065u);
    const auto built = std::filesystem::last_write_time(*path);
    ASSERT_TRUE(ensureFileStore(las, *path, std::nullopt).ok());
    EXPECT_EQ(std::filesystem::last_write_time(*path), built) << "reused, not rebuilt";

    // An edited file gets a new store.
    std::filesystem::last_write_time(
        las, std::filesystem::last_write_time(las) + std::chrono::seconds(5));
    EXPECT_NE(*fileStorePath(las, dir / "stores", std::nullopt), *path);
    // A bad file: its reader's error, and no store.
    const auto bad = dir / "bad.las";
    test::writeFile(bad, "LASF and nothing else");
    auto badPath = fileStorePath(bad, dir / "stores", std::nullopt);
    auto failed = ensureFileStore(bad, *badPath, std::nullopt);
    ASSERT_FALSE(failed.ok());
    EXPECT_EQ(failed.error().kind, ErrorKind::BadInput);
    EXPECT_FALSE(std::filesystem::exists(*badPath));
}

TEST(FileStores, AnEditedFilesOldStoreGoesWhenTheNewOneIsBuilt) {
    const auto dir = test::scratchDir("file_stores_prune");
    const auto stores = dir / "stores";
    const auto las = dir / "scan.las";
    const auto other = dir / "sub" / "scan.las";  // the same name in another folder
    std::filesystem::create_directories(other.parent_path());
    std::filesystem::copy_file(test::sharedData("las/1.2-with-color.las"), las);
    std::filesystem::copy_file(test::sharedData("las/1.2-with-color.las"), other);
    const auto first = fileStorePath(las, stores, std::nullopt).value();
    const auto neighbour = fileStorePath(other, stores, std::nullopt).value();
    ASSERT_NE(first, neighbour);
    ASSERT_TRUE(ensureFileStore(las, first, std::nullopt).ok());
    ASSERT_TRUE(ensureFileStore(other, neighbour, std::nullopt).ok());
    const auto unrelated = stores / "notes.txt";
    test::writeFile(unrelated, "kept");

    // The file changes (its modification time here): its new store replaces the old one only.
    std::filesystem::last_write_time(
        las, std::filesystem::last_write_time(las) + std::chrono::seconds(5));
    const auto second = fileStorePath(las, stores, std::nullopt).value();
    ASSERT_NE(second, first);
    EXPECT_TRUE(std::filesystem::exists(first)) << "kept until the new one is built";
    ASSERT_TRUE(ensureFileStore(las, second, std::nullopt).ok());
    EXPECT_TRUE(cloud::isStoreFile(second));
    EXPECT_FALSE(std::filesystem::exists(first));
    EXPECT_TRUE(std::filesystem::exists(neighbour)) << "another file of the same name";
    EXPECT_TRUE(std::filesystem::exists(unrelated));
    // Reusing a store removes nothing; a size change is a new version too.
    ASSERT_TRUE(ensureFileStore(other, neighbour, std::nullopt).ok());
    EXPECT_TRUE(std::filesystem::exists(second));
    std::filesystem::resize_file(other, std::filesystem::file_size(other) + 1);
    const auto grown = fileStorePath(other, stores, std::nullopt).value();
    ASSERT_NE(grown, neighbour);
    ASSERT_TRUE(ensureFileStore(other, grown, std::nullopt).ok());
    EXPECT_FALSE(std::filesystem::exists(neighbour));
    EXPECT_TRUE(std::filesystem::exists(second));
}

/** A simulated Vive standing still for a few frames. */
std::unique_ptr<hmd::Hmd> standing() {
    auto trace = hmd::parseScriptText("start 0 1.7 0\nhold 0.03 s\n", "test.pcvrscript", 90.0);
    EXPECT_TRUE(trace.ok()) << trace.error().message();
    hmd::HmdRequest request;
    request.spec = hmd::HmdSpec{hmd::HmdKind::Simulated, "test.pcvrscript"};
    request.trace = std::move(*trace);
    auto created = hmd::createHmd(request);
    EXPECT_TRUE(created.ok()) << created.error().message();
    return created ? std::move(created).value() : nullptr;
}

class OpenFilesSession : public render::test::GlTest {};

TEST_F(OpenFilesSession, AFeetScanIsScaledAndALargeOneGoesThroughACachedStore) {
    const auto dir = test::scratchDir("open_files_session");
    Scene scene = sceneForClouds({test::sharedData("las/autzen_trim.las")});
    scene.storeAbovePoints = 100'000;  // autzen_trim holds 110,000
    scene.storeDir = dir;
    scene.resolutionScale = 0.1;
    auto hmd = standing();
    ASSERT_TRUE(hmd);
    auto session = Session::create(scene, *hmd, SessionOptions{});
    ASSERT_TRUE(session.ok()) << session.error().message();
    const SessionClouds& clouds = (*session)->clouds();
    ASSERT_TRUE(clouds.stores) << "built into a store";
    ASSERT_EQ(clouds.units.size(), 1u);
    EXPECT_EQ(clouds.unitToMetre, 0.3048);
    EXPECT_EQ(clouds.units[0].name, "foot");
    EXPECT_DOUBLE_EQ((*session)->rig().scale, 1.0 / 0.3048);
    EXPECT_EQ(clouds.locomotion->technique(), locomotion::Technique::JoystickFlying);
    auto store = fileStorePath(scene.clouds[0], dir, std::nullopt);
    EXPECT_TRUE(cloud::isStoreFile(*store));
    hmd::FrameInput input;
    ASSERT_TRUE(hmd->waitFrame(input));
    auto frame = (*session)->step(input);
    ASSERT_TRUE(frame.ok()) << frame.error().message();
    EXPECT_GT(frame->times.pointsDrawn, 0u);
    expectNoGlErrors();
}

TEST_F(OpenFilesSession, AStoreNamedInASceneKeepsItsUnits) {
    const auto dir = test::scratchDir("open_files_store_units");
    const std::vector<std::filesystem::path> feet = {test::sharedData("las/autzen_trim.las")};
    ASSERT_TRUE(cloud::buildStore(feet, dir / "feet.pcvr", cloud::BuildOptions{}).ok());
    Scene scene = sceneForClouds({dir / "feet.pcvr"});
    scene.resolutionScale = 0.1;
    auto hmd = standing();
    ASSERT_TRUE(hmd);
    auto session = Session::create(scene, *hmd, SessionOptions{});
    ASSERT_TRUE(session.ok()) << session.error().message();
    ASSERT_EQ((*session)->clouds().units.size(), 1u);
    EXPECT_EQ((*session)->clouds().unitToMetre, 0.3048);
    EXPECT_EQ((*session)->clouds().units[0].name, "foot");
    EXPECT_EQ((*session)->clouds().units[0].source, "crs");
    EXPECT_DOUBLE_EQ((*session)->rig().scale, 1.0 / 0.3048);

    // clouds[].units still overrides the store's.
    scene.cloudUnits = {UnitsOverride{1.0, false, "metre"}};
    auto hmd2 = standing();
    ASSERT_TRUE(hmd2);
    auto overridden = Session::create(scene, *hmd2, SessionOptions{});
    ASSERT_TRUE(overridden.ok()) << overridden.error().message();
    EXPECT_EQ((*overridden)->clouds().unitToMetre, 1.0);
    EXPECT_EQ((*overridden)->clouds().units[0].source, "scene");
}

// Scene lengths in metres are metres of the data: for a scan in feet they reach the pick and the
// renderer divided by 0.3048; locomotion.bounds are coordinates (as start.position) and stay.
TEST_F(OpenFilesSession, SceneMetresAreMetresOfTheDataInAFeetScan) {
    const auto dir = test::scratchDir("open_files_scene_metres");
    for (const char* data : {"las/autzen_trim.las", "las/1.2-with-color.las"}) {
        const bool feet = std::string(data) == "las/autzen_trim.las";
        const double unit = feet ? 0.3048 : 1.0;  // 1.2-with-color has no CRS: metres
        const nlohmann::json doc = {
            {"format", "pcvr-scene"},
            {"version", 1},
            {"clouds", {{{"path", test::sharedData(data).string()}}}},
            {"hmd", {{"resolution_scale", 0.1}}},
            {"render",
             {{"point_size", {{"mode", "attenuated"}, {"size_m", 0.05}}},
              {"effects", {{{"name", "ssao"}, {"radius_m", 0.5}}}}}},
            {"locomotion",
             {{"technique", "teleport"},
              {"snap_to_surface", true},
              {"pick_radius_m", 0.1},
              {"bounds", {{636100.0, 849000.0, 0.0}, {637000.0, 849400.0, 600.0}}}}}};
        auto scene = parseScene(doc, (dir / "scene.json").string(), dir);
        ASSERT_TRUE(scene.ok()) << scene.error().message();
        auto hmd = standing();
        ASSERT_TRUE(hmd);
        auto session = Session::create(*scene, *hmd, SessionOptions{});
        ASSERT_TRUE(session.ok()) << session.error().message();
        Session& s = **session;
        EXPECT_EQ(s.clouds().unitToMetre, unit) << data;
        EXPECT_DOUBLE_EQ(s.renderer().settings().pointSize.sizeM, 0.05 / unit) << data;
        ASSERT_EQ(s.renderer().settings().effects.size(), 1u);
        EXPECT_DOUBLE_EQ(s.renderer().settings().effects[0].ssao.radiusM, 0.5 / unit) << data;
        ASSERT_TRUE(s.clouds().pick);
        EXPECT_DOUBLE_EQ(s.clouds().pick->radiusM(), 0.1 / unit) << data;
        EXPECT_EQ(s.clouds().locomotion->settings().bounds.min,
                  glm::dvec3(636100.0, 849000.0, 0.0));
        // Effects set while the session runs are metres of the data too; the scene keeps metres.
        std::vector<render::EffectSettings> effects = s.scene().render.effects;
        effects[0].ssao.radiusM = 2.0;
        ASSERT_TRUE(s.setEffects(effects).ok());
        EXPECT_DOUBLE_EQ(s.renderer().settings().effects[0].ssao.radiusM, 2.0 / unit) << data;
        EXPECT_DOUBLE_EQ(s.scene().render.effects[0].ssao.radiusM, 2.0) << data;
        hmd::FrameInput input;
        ASSERT_TRUE(hmd->waitFrame(input));
        ASSERT_TRUE(s.step(input).ok());
    }
    expectNoGlErrors();
}

TEST_F(OpenFilesSession, HeightsInAnotherUnitAreScaledInFilesAndTheirStores) {
    const auto file = metreHeights("vertical_units_session");
    const Box3d raw = cloud::scanCloud(file).value().bounds;
    const double zScale = 1.0 / kUsFootM;
    for (const bool throughStore : {false, true}) {
        Scene scene = sceneForClouds({file});
        scene.resolutionScale = 0.1;
        scene.storeDir = file.parent_path() / "stores";
        if (throughStore) scene.storeAbovePoints = 1;
        auto hmd = standing();
        ASSERT_TRUE(hmd);
        auto session = Session::create(scene, *hmd, SessionOptions{});
        ASSERT_TRUE(session.ok()) << session.error().message();
        const SessionClouds& clouds = (*session)->clouds();
        EXPECT_EQ(static_cast<bool>(clouds.stores), throughStore);
        EXPECT_NEAR(clouds.bounds.min.z, raw.min.z * zScale, 1e-6) << throughStore;
        EXPECT_NEAR(clouds.bounds.max.z, raw.max.z * zScale, 1e-6) << throughStore;
        EXPECT_EQ(clouds.bounds.min.x, raw.min.x) << throughStore;
    }
    // A store built of the file (pcvr build) has z scaled the same way and keeps the factor in
    // its header, so its heights look right and measurements go back into the file's metres.
    const std::vector<std::filesystem::path> inputs = {file};
    const auto store = file.parent_path() / "direct.pcvr";
    ASSERT_TRUE(cloud::buildStore(inputs, store, cloud::BuildOptions{}).ok());
    auto opened = cloud::Store::open(store);
    ASSERT_TRUE(opened);
    EXPECT_NEAR((*opened)->header().units->zScaled, zScale, 1e-12);
    EXPECT_EQ((*opened)->header().units->verticalM, (*opened)->header().units->horizontalM);
    Scene scene = sceneForClouds({store});
    scene.resolutionScale = 0.1;
    auto hmd = standing();
    auto session = Session::create(scene, *hmd, SessionOptions{});
    ASSERT_TRUE(session.ok()) << session.error().message();
    EXPECT_NEAR((*session)->clouds().units[0].zScale, zScale, 1e-12);
    EXPECT_NEAR((*session)->clouds().units[0].verticalUnitToMetre, kUsFootM, 1e-15);
    EXPECT_NEAR((*session)->clouds().bounds.max.z, raw.max.z * zScale, 1e-6);
    // A store of the file's z as it is (as pcvr build wrote them before it scaled z; built here
    // from plain readers) is viewed as before: heights in the vertical unit, warned about.
    const auto rawStore = file.parent_path() / "raw.pcvr";
    const cloud::InputOpener plain = [&](std::size_t) { return cloud::openReader(file); };
    ASSERT_TRUE(cloud::buildStore(1, plain, rawStore, cloud::BuildOptions{}).ok());
    Scene rawScene = sceneForClouds({rawStore});
    rawScene.resolutionScale = 0.1;
    auto rawHmd = standing();
    auto rawSession = Session::create(rawScene, *rawHmd, SessionOptions{});
    ASSERT_TRUE(rawSession.ok()) << rawSession.error().message();
    EXPECT_EQ((*rawSession)->clouds().units[0].zScale, 1.0);
    EXPECT_EQ((*rawSession)->clouds().units[0].verticalUnitToMetre, 1.0);
    EXPECT_NEAR((*rawSession)->clouds().bounds.max.z, raw.max.z, 1e-6);
}

TEST_F(OpenFilesSession, AGeographicScanIsViewedInMetres) {
    Scene scene = sceneForClouds({test::sharedData("las/epsg_4326.las")});
    scene.resolutionScale = 0.1;
    auto hmd = standing();
    ASSERT_TRUE(hmd);
    auto session = Session::create(scene, *hmd, SessionOptions{});
    ASSERT_TRUE(session.ok()) << session.error().message();
    const SessionClouds& clouds = (*session)->clouds();
    EXPECT_FALSE(clouds.stores);
    ASSERT_EQ(clouds.units.size(), 1u);
    EXPECT_TRUE(clouds.units[0].localFrame);
    EXPECT_EQ(clouds.unitToMetre, 1.0);
    EXPECT_GT(clouds.bounds.size().x, 2000.0);
    EXPECT_LT(clouds.bounds.size().x, 2400.0);
    EXPECT_NEAR(clouds.bounds.center().x, 0.0, 200.0);
    EXPECT_EQ((*session)->rig().scale, 1.0);
    hmd::FrameInput input;
    ASSERT_TRUE(hmd->waitFrame(input));
    auto frame = (*session)->step(input);
    ASSERT_TRUE(frame.ok()) << frame.error().message();
    expectNoGlErrors();
}

}  // namespace
}  // namespace pcvr::session

namespace pcvr::session {
namespace {

// WGS 84 geodetic to ECEF, written out here (not through PROJ) to make a geocentric scan of.
glm::dvec3 ecefOf(const glm::dvec3& lonLatH) {
    const double a = 6378137.0, f = 1.0 / 298.257223563, e2 = f * (2.0 - f);
    const double lon = lonLatH.x * std::numbers::pi / 180.0;
    const double lat = lonLatH.y * std::numbers::pi / 180.0;
    const double n = a / std::sqrt(1.0 - e2 * std::sin(lat) * std::sin(lat));
    return {(n + lonLatH.z) * std::cos(lat) * std::cos(lon),
            (n + lonLatH.z) * std::cos(lat) * std::sin(lon),
            (n * (1.0 - e2) + lonLatH.z) * std::sin(lat)};
}

const char* kGeoccs =
    "GEOCCS[\"WGS 84\",DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,298.257223563]],"
    "PRIMEM[\"Greenwich\",0],UNIT[\"metre\",1]]";

/** Points written as LAS 1.4 (millimetre steps) with this WKT, in a scratch folder. */
std::filesystem::path writeLas(const std::string& test, const cloud::PointChunk& points,
                               const std::string& wkt) {
    const auto file = test::scratchDir(test) / "scan.las";
    cloud::LasWriteOptions o;
    o.pointFormat = 6;
    o.offset = glm::round(points.position.front());
    o.wktCrs = true;
    o.crsWkt = wkt;
    auto w = cloud::LasWriter::create(file, o);
    EXPECT_TRUE(w) << w.error().message();
    EXPECT_TRUE((*w)->write(points));
    EXPECT_TRUE((*w)->close());
    return file;
}

/** epsg_4326.las moved into ECEF metres, with a GEOCCS WKT (as aerial scans ship). */
std::filesystem::path geocentricScan(const std::string& test) {
    const cloud::PointChunk degrees =
        cloud::readAll(test::sharedData("las/epsg_4326.las"), 10000).value();
    cloud::PointChunk points;
    points.reset(0);
    for (const glm::dvec3& p : degrees.position) points.position.push_back(ecefOf(p));
    return writeLas(test, points, kGeoccs);
}

/** The one measurement of a replay from start (world coordinates) with the distance tool:
 *  a pick straight down, then one asideM to the side (tracking space), as measurements.json
 *  writes it; an empty object (and a test failure) otherwise. */
nlohmann::json measureTwoPicks(const std::filesystem::path& file, const glm::dvec3& start,
                               double asideM, const std::string& name) {
    const nlohmann::json doc = {
        {"format", "pcvr-scene"},
        {"version", 1},
        {"clouds", {{{"path", file.string()}}}},
        {"start",
         {{"position", {start.x, start.y, start.z}}, {"heading_deg", 0.0}, {"scale", 1.0}}},
        {"hmd", {{"profile", "vive"}, {"resolution_scale", 0.05}}},
        {"interaction", {{"tool", "measure"}, {"measure_mode", "distance"}}}};
    auto scene = parseScene(doc, name + ".json", "/");
    EXPECT_TRUE(scene.ok()) << scene.error().message();
    auto trace = hmd::parseScriptText(
        "point left at -0.2 -100 -0.3 in 0.1 s\npress left trigger 1 for 0.1 s\nhold 0.1 s\n"
        "point left at " +
            std::to_string(-0.2 - asideM) +
            " -100 -0.3 in 0.1 s\npress left trigger 1 for 0.1 s\nhold 0.1 s\n",
        name + ".pcvrscript", 90.0);
    EXPECT_TRUE(trace.ok()) << trace.error().message();
    if (!scene || !trace) return nlohmann::json::object();
    hmd::SimulatedHmd hmd(*hmd::profileByName("vive"), *trace);
    ReplayOptions options;
    options.outDir = test::scratchDir(name);
    options.writeImages = false;
    auto summary = runReplay(*scene, hmd, options);
    EXPECT_TRUE(summary.ok()) << summary.error().message();
    if (!summary) return nlohmann::json::object();
    nlohmann::json out =
        nlohmann::json::parse(test::readFile(options.outDir / "measurements.json"));
    EXPECT_EQ(out["measurements"].size(), 1u) << out.dump();
    return out["measurements"].empty() ? nlohmann::json::object() : out["measurements"][0];
}

/** A measurement's two points as written. */
std::array<glm::dvec3, 2> pointsOf(const nlohmann::json& m) {
    std::array<glm::dvec3, 2> p;
    for (int i = 0; i < 2; ++i)
        p[i] = {m["points"][i][0].get<double>(), m["points"][i][1].get<double>(),
                m["points"][i][2].get<double>()};
    return p;
}

TEST(CloudUnits, GeocentricCoordinatesRoundTripThroughTheLocalFrame) {
    const auto file = geocentricScan("geocentric_units");
    auto reader = cloud::openReader(file);
    ASSERT_TRUE(reader) << reader.error().message();
    const cloud::CloudHeader h = (*reader)->header();
    ASSERT_TRUE(h.units && h.units->geocentric);
    const CloudUnits u = resolveUnits(h, std::nullopt, *h.headerBounds, file.string());
    ASSERT_TRUE(u.localFrame);
    EXPECT_EQ(u.unitToMetre, 1.0);
    EXPECT_EQ(u.source, "crs");
    const cloud::PointChunk points = cloud::readAll(file, 10000).value();
    Box3d local;
    for (const glm::dvec3& p : points.position) {
        const glm::dvec3 l = u.localFrame->toLocal(p);
        local.extend(l);
        ASSERT_LT(glm::distance(u.localFrame->toCrs(l), p), 1e-6) << "the file's coordinates";
    }
    // Z up: the heights (39..78 m) and the Earth's curvature over 2 km, not ECEF's tilted box.
    EXPECT_GT(local.size().x, 2000.0);
    EXPECT_LT(local.size().z, 50.0);
    EXPECT_GT(local.min.z, 38.0);
}

TEST_F(OpenFilesSession, AGeocentricScanIsViewedWithZUpAndMeasuresBackInEcef) {
    const auto file = geocentricScan("geocentric_session");
    {
        Scene scene = sceneForClouds({file});
        scene.resolutionScale = 0.1;
        auto hmd = standing();
        auto session = Session::create(scene, *hmd, SessionOptions{});
        ASSERT_TRUE(session.ok()) << session.error().message();
        const SessionClouds& clouds = (*session)->clouds();
        ASSERT_TRUE(clouds.units[0].localFrame);
        EXPECT_LT(clouds.bounds.size().z, 50.0);
        EXPECT_GT(clouds.bounds.size().x, 2000.0);
    }
    // From 100 m above the frame's origin, picks straight down and 45 degrees aside (as the
    // geographic replay of test_MeasureReplay does).
    nlohmann::json m = measureTwoPicks(file, {0.0, 0.0, 100.0}, 100.0, "geocentric_measure");
    ASSERT_EQ(m["points"].size(), 2u) << m.dump();
    const std::array<glm::dvec3, 2> ecef = pointsOf(m);
    // Written in the file's ECEF metres: on the Earth's surface, and a rigid motion away from
    // the frame the length was measured in, so the ECEF distance is the length.
    for (const glm::dvec3& p : ecef) {
        EXPECT_GT(glm::length(p), 6.37e6);
        EXPECT_LT(glm::length(p), 6.38e6);
    }
    const double length = m["length_m"].get<double>();
    EXPECT_GT(length, 15.0);
    EXPECT_NEAR(glm::distance(ecef[0], ecef[1]), length, 1e-6);
    // Picks are scan points (interaction.pick point): each written point is a point of the file,
    // at the file's own coordinates to 1e-6 m after the round trip through the frame.
    const cloud::PointChunk filePoints = cloud::readAll(file, 10000).value();
    for (const glm::dvec3& p : ecef) {
        double nearest = 1e30;
        for (const glm::dvec3& q : filePoints.position)
            nearest = std::min(nearest, glm::distance(p, q));
        EXPECT_LT(nearest, 1e-6);
    }
    // Back through the session's frame they are the points picked, 23..62 m below the start.
    const cloud::CloudHeader h = (*cloud::openReader(file))->header();
    const CloudUnits u = resolveUnits(h, std::nullopt, *h.headerBounds, file.string());
    for (const glm::dvec3& p : ecef) {
        const glm::dvec3 l = u.localFrame->toLocal(p);
        EXPECT_GT(l.z, 35.0);
        EXPECT_LT(l.z, 80.0);
        EXPECT_LT(glm::distance(u.localFrame->toCrs(l), p), 1e-6);
    }
}

TEST_F(OpenFilesSession, MeasurementsGoBackIntoTheVerticalUnit) {
    // A ground 200 m square (2 m grid) at 100..104 international feet under UTM metres: the
    // session views z in metres; the points a measurement writes are the file's, z in feet.
    cloud::PointChunk points;
    points.reset(0);
    for (int i = 0; i <= 100; ++i)
        for (int j = 0; j <= 100; ++j)
            points.position.push_back(
                {500000.0 + 2.0 * i, 5000000.0 + 2.0 * j, 100.0 + 0.04 * ((i * 7 + j * 3) % 100)});
    const auto file = writeLas(
        "measure_feet", points,
        "COMPD_CS[\"UTM 32N + height (ft)\",PROJCS[\"WGS 84 / UTM zone 32N\",GEOGCS[\"WGS 84\","
        "DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,298.257223563]],PRIMEM[\"Greenwich\",0],"
        "UNIT[\"degree\",0.0174532925199433]],PROJECTION[\"Transverse_Mercator\"],"
        "PARAMETER[\"central_meridian\",9],PARAMETER[\"scale_factor\",0.9996],"
        "PARAMETER[\"false_easting\",500000],UNIT[\"metre\",1]],"
        "VERT_CS[\"height (ft)\",VERT_DATUM[\"x\",2005],UNIT[\"foot\",0.3048]]]");
    nlohmann::json m =
        measureTwoPicks(file, {500100.0, 5000100.0, 100.0}, 50.0, "measure_feet_out");
    ASSERT_EQ(m["points"].size(), 2u) << m.dump();
    const cloud::PointChunk stored = cloud::readAll(file, 20000).value();
    const std::array<glm::dvec3, 2> written = pointsOf(m);
    for (int i = 0; i < 2; ++i) {
        double nearest = 1e30;
        for (const glm::dvec3& q : stored.position)
            nearest = std::min(nearest, glm::distance(written[i], q));
        EXPECT_LT(nearest, 1e-6) << "a file point, z in feet: " << m.dump();
    }
    // The length is the metres between them: z differences count 0.3048 m per foot.
    const glm::dvec3 d = written[1] - written[0];
    EXPECT_NEAR(m["length_m"].get<double>(), glm::length(glm::dvec3(d.x, d.y, d.z * 0.3048)), 1e-6);
}

TEST_F(OpenFilesSession, ACompoundCrsWithFootHeightsScalesZOfFilesAndStores) {
    // UTM metres over heights in international feet: the points' z times 0.3048 is what the
    // session shows, read plainly and through a cached store, and the file's warning (a foot
    // written with the factor 1) is said once though the session opens the file several times.
    cloud::PointChunk points;
    points.reset(0);
    for (int i = 0; i < 200; ++i)
        points.position.push_back({500000.0 + i, 5000000.0 + 0.5 * i, 100.0 + 3.0 * i});
    const auto file = writeLas(
        "compound_feet", points,
        "COMPD_CS[\"WGS 84 / UTM 32N + height (ft)\",PROJCS[\"WGS 84 / UTM zone 32N\","
        "GEOGCS[\"WGS 84\",DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,298.257223563]],"
        "PRIMEM[\"Greenwich\",0],UNIT[\"degree\",0.0174532925199433]],"
        "PROJECTION[\"Transverse_Mercator\"],PARAMETER[\"latitude_of_origin\",0],"
        "PARAMETER[\"central_meridian\",9],PARAMETER[\"scale_factor\",0.9996],"
        "PARAMETER[\"false_easting\",500000],PARAMETER[\"false_northing\",0],UNIT[\"metre\",1]],"
        "VERT_CS[\"height (ft)\",VERT_DATUM[\"x\",2005],UNIT[\"foot\",1]]]");
    for (const bool throughStore : {false, true}) {
        Scene scene = sceneForClouds({file});
        scene.resolutionScale = 0.1;
        scene.storeDir = file.parent_path() / "stores";
        if (throughStore) scene.storeAbovePoints = 1;
        auto hmd = standing();
        testing::internal::CaptureStderr();
        auto session = Session::create(scene, *hmd, SessionOptions{});
        const std::string err = testing::internal::GetCapturedStderr();
        ASSERT_TRUE(session.ok()) << session.error().message();
        const SessionClouds& clouds = (*session)->clouds();
        EXPECT_EQ(static_cast<bool>(clouds.stores), throughStore);
        EXPECT_EQ(clouds.unitToMetre, 1.0);
        EXPECT_NEAR(clouds.units[0].zScale, 0.3048, 1e-15);
        EXPECT_NEAR(clouds.bounds.min.z, 100.0 * 0.3048, 1e-3) << throughStore;
        EXPECT_NEAR(clouds.bounds.max.z, (100.0 + 3.0 * 199) * 0.3048, 1e-3) << throughStore;
        EXPECT_NEAR(clouds.bounds.min.x, 500000.0, 1e-3);
        if (!throughStore) {
            const std::string warning = "\"foot\" has the factor 1";
            const std::size_t first = err.find(warning);
            ASSERT_NE(first, std::string::npos) << err;
            EXPECT_EQ(err.find(warning, first + 1), std::string::npos) << err;
        }
    }
}

}  // namespace
}  // namespace pcvr::session
