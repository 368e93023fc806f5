#pragma once
// What session tests share: a simulated headset on a script, and the scene of a real scan seen
// from its south edge.

#include "app/session/Scene.h"
#include "hmd/HmdFactory.h"
#include "hmd/Script.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

namespace pcvr::test {

/** A simulated headset (the scene's Vive) replaying script (hmd/Script.h) at 90 Hz; null, with a
 *  test failure, when the script does not parse. */
inline std::unique_ptr<hmd::Hmd> scriptedHmd(const std::string& script,
                                             std::int64_t frameLimit = 0) {
    auto trace = hmd::parseScriptText(script, "test.pcvrscript", 90.0);
    EXPECT_TRUE(trace.ok()) << trace.error().message();
    if (!trace) return nullptr;
    hmd::HmdRequest request;
    request.spec = hmd::HmdSpec{hmd::HmdKind::Simulated, "test.pcvrscript"};
    request.trace = std::move(*trace);
    request.frameLimit = frameLimit;
    auto created = hmd::createHmd(request);
    EXPECT_TRUE(created.ok()) << created.error().message();
    return created ? std::move(created).value() : nullptr;
}

/** cloud (las/autzen_trim.las or a store of it) seen from the south edge, 60 m up, looking
 *  north: a fixed start, the scene defaults otherwise. */
inline session::Scene autzenFromSouth(const std::filesystem::path& cloud) {
    session::Scene scene;
    scene.file = "test";
    scene.clouds = {cloud};
    scene.startGiven = true;
    scene.start.positionWorld = {636600.0, 848900.0, 460.0};
    return scene;
}

}  // namespace pcvr::test
