// Inputs the fuzz harnesses (tests/fuzz) once crashed on, kept in tests/fuzz/regressions/NAME/:
// each is bad input now, refused with a `file: where: what` error rather than an exception.

#include "app/session/Scene.h"
#include "hmd/Trace.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>

namespace pcvr {
namespace {

/** The files of tests/fuzz/regressions/name, by file name. */
std::map<std::string, nlohmann::json> regressions(const std::string& name) {
    std::map<std::string, nlohmann::json> out;
    for (const auto& e :
         std::filesystem::directory_iterator(test::sourcePath("tests/fuzz/regressions/" + name))) {
        const nlohmann::json doc = nlohmann::json::parse(test::readFile(e.path()), nullptr, false);
        EXPECT_FALSE(doc.is_discarded()) << e.path();
        out[e.path().filename().string()] = doc;
    }
    return out;
}

TEST(FuzzRegressions, TracesWithFieldsOfTheWrongTypeAreBadInput) {
    // Before: nlohmann::json::value() threw type_error out of parseTrace (an abort under
    // libFuzzer, "internal error" and exit 1 from pcvr).
    const std::map<std::string, std::string> expected = {
        {"format_not_a_string.json", "t.json: format must be \"pcvr-trace\""},
        {"valid_not_a_bool.json", "t.json: sample 0: valid must be true or false"},
        {"profile_not_a_string.json", "t.json: profile must be a string"},
        {"grip_not_a_bool.json", "t.json: sample 0: grip must be true or false"},
    };
    const auto inputs = regressions("trace");
    ASSERT_EQ(inputs.size(), expected.size());
    for (const auto& [name, doc] : inputs) {
        auto trace = hmd::parseTrace(doc, "t.json");
        ASSERT_FALSE(trace.ok()) << name;
        EXPECT_EQ(trace.error().kind, ErrorKind::BadInput) << name;
        ASSERT_TRUE(expected.count(name)) << name;
        EXPECT_EQ(trace.error().message(), expected.at(name)) << name;
    }
}

TEST(FuzzRegressions, ScenesWithFieldsOfTheWrongTypeAreBadInput) {
    const auto inputs = regressions("scene");
    ASSERT_EQ(inputs.size(), 1u);
    for (const auto& [name, doc] : inputs) {
        auto scene = session::parseScene(doc, "s.json", "/data");
        ASSERT_FALSE(scene.ok()) << name;
        EXPECT_EQ(scene.error().message(), "s.json: format: must be \"pcvr-scene\"") << name;
    }
}

}  // namespace
}  // namespace pcvr
