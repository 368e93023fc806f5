#pragma once
// A simulated headset (the scene's Vive) replaying a script (hmd/Script.h) at 90 Hz, for session
// tests; null, with a test failure, when the script does not parse.

#include "hmd/HmdFactory.h"
#include "hmd/Script.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <string>

namespace pcvr::test {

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

}  // namespace pcvr::test
