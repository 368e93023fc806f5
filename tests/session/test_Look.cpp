// The shipped look and a session's adaptive effects (render.quality): a scene without render
// keys gets the shipped look; replays keep the scene's effects on; a dynamic session switches
// them on one a second of display time in order of gain per ms while frames have headroom, not
// at all without it, and stops when effects are switched by hand. On a real scan
// (las/autzen_trim.las) on llvmpipe.

#include "app/session/Look.h"
#include "app/session/Session.h"

#include "tests/render/GlTest.h"
#include "tests/session/SessionSupport.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

namespace pcvr::session {
namespace {

using render::EffectKind;
using render::test::GlTest;

TEST(Look, TheShippedLookIsValidAndWhatAScenelessFileGets) {
    const render::RenderSettings look = shippedRender();
    EXPECT_EQ(render::validate(look), "");
    const Scene files = sceneForClouds({"a.las"});
    EXPECT_EQ(files.render.primitive, look.primitive);
    EXPECT_EQ(files.render.pointSize.mode, look.pointSize.mode);
    EXPECT_EQ(effectList(files.render.effects), effectList(look.effects));
    // The profile's row changes the look's keys only.
    render::RenderSettings scene;
    scene.background = glm::vec3(0.0f, 0.0f, 1.0f);
    scene.color.mode = render::ColorMode::Intensity;
    scene.pointSize.px = 5.0f;
    applyShippedLook(scene);
    EXPECT_EQ(scene.background, glm::vec3(0.0f, 0.0f, 1.0f));
    EXPECT_EQ(scene.color.mode, render::ColorMode::Intensity);
    EXPECT_EQ(scene.primitive, look.primitive);
    EXPECT_EQ(scene.pointSize.mode, look.pointSize.mode);
    EXPECT_EQ(effectList(scene.effects), effectList(look.effects));
}

TEST(Look, StepsCostTheProfilesFiguresAtTheSessionsPixels) {
    const std::vector<render::EffectSettings> effects = {render::effectOf(EffectKind::Fill),
                                                         render::effectOf(EffectKind::Edl)};
    const std::vector<render::QualityStep> half = qualitySteps(effects, 0.5e6);
    const std::vector<render::QualityStep> full = qualitySteps(effects, 2.0e6);
    ASSERT_EQ(half.size(), 2u);
    EXPECT_EQ(half[0].name, "fill");
    EXPECT_EQ(half[1].name, "edl");
    for (std::size_t i = 0; i < 2; ++i) {
        const EffectFigures f = effectFigures(effects[i].kind);
        EXPECT_GT(f.msPerMegapixel, 0.0);
        EXPECT_DOUBLE_EQ(half[i].costMs, 0.5 * f.msPerMegapixel);
        EXPECT_DOUBLE_EQ(full[i].costMs, 4.0 * half[i].costMs);
        EXPECT_EQ(half[i].gain, f.ssimGain);
    }
}

/** autzen_trim.las from the south edge at 0.05 of a Vive's eye, with fill and edl listed. */
Scene autzenScene() {
    Scene scene = test::autzenFromSouth(test::sharedData("las/autzen_trim.las"));
    scene.resolutionScale = 0.05;
    scene.render.effects = {render::effectOf(EffectKind::Fill), render::effectOf(EffectKind::Edl)};
    return scene;
}

std::unique_ptr<hmd::Hmd> simulated(std::int64_t frames, const std::string& script = "") {
    return test::scriptedHmd(script.empty() ? "start 0 1.7 0\nhold 10 s\n" : script, frames);
}

/** The effect passes each frame ran, "fill+edl" ("" for none), and the frames' display times. */
struct LookRun {
    std::vector<std::string> effects;
    std::vector<TimeNs> timesNs;
    bool adaptiveAtEnd = false;
};

LookRun run(const Scene& scene, std::int64_t frames, const std::string& script = "",
            const std::function<Status(Session&, std::int64_t)>& after = {}) {
    LookRun out;
    auto hmd = simulated(frames, script);
    auto session = Session::create(scene, *hmd, SessionOptions{});
    EXPECT_TRUE(session.ok()) << session.error().message();
    if (!session) return out;
    Session& s = **session;
    EXPECT_TRUE(s.run([&](const hmd::FrameInput& in, const FrameResult& r) {
                     std::string names;
                     for (const render::PassTime& p : r.times.passes)
                         if (p.name == "fill" || p.name == "edl")
                             names += (names.empty() ? "" : "+") + p.name;
                     out.effects.push_back(names);
                     out.timesNs.push_back(in.displayTimeNs);
                     return after ? after(s, in.frameIndex) : Status(Ok{});
                 }).ok());
    out.adaptiveAtEnd = s.adaptiveEffects() != nullptr;
    return out;
}

class AdaptiveLook : public GlTest {};

TEST_F(AdaptiveLook, ReplaysKeepTheScenesEffectsOn) {
    const LookRun r = run(autzenScene(), 3);
    EXPECT_EQ(r.effects, (std::vector<std::string>{"fill+edl", "fill+edl", "fill+edl"}));
    EXPECT_FALSE(r.adaptiveAtEnd);
}

TEST_F(AdaptiveLook, WithHeadroomEffectsComeOnOneASecondBestFirst) {
    Scene scene = autzenScene();
    scene.quality = QualityMode::Dynamic;
    scene.budgetTargetMs = 1000.0;  // every frame of llvmpipe has room
    const LookRun r = run(scene, 110);
    ASSERT_EQ(r.effects.size(), 110u);
    EXPECT_EQ(r.effects.front(), "");
    EXPECT_EQ(r.effects.back(), "fill+edl");
    EXPECT_TRUE(r.adaptiveAtEnd);
    // The better buy per ms first, by the profile's figures.
    const auto perMs = [](EffectKind k) {
        return effectFigures(k).ssimGain / effectFigures(k).msPerMegapixel;
    };
    const std::string first = perMs(EffectKind::Fill) > perMs(EffectKind::Edl) ? "fill" : "edl";
    std::vector<std::size_t> changes;
    for (std::size_t f = 1; f < r.effects.size(); ++f)
        if (r.effects[f] != r.effects[f - 1]) changes.push_back(f);
    ASSERT_EQ(changes.size(), 2u);
    EXPECT_EQ(r.effects[changes[0]], first);
    EXPECT_GE(r.timesNs[changes[1]] - r.timesNs[changes[0]], 1'000'000'000);
}

TEST_F(AdaptiveLook, WithoutHeadroomNoEffectComesOn) {
    Scene scene = autzenScene();
    scene.quality = QualityMode::Dynamic;
    scene.budgetTargetMs = 0.1;  // no frame fits
    const LookRun r = run(scene, 20);
    for (const std::string& e : r.effects) EXPECT_EQ(e, "");
}

TEST_F(AdaptiveLook, EffectsSwitchedByHandStopTheController) {
    Scene scene = autzenScene();
    scene.quality = QualityMode::Dynamic;
    scene.budgetTargetMs = 1000.0;
    const LookRun r = run(scene, 20, "", [](Session& s, std::int64_t frame) {
        if (frame != 12) return Status(Ok{});
        EXPECT_NE(s.adaptiveEffects(), nullptr);
        return s.setEffects({});
    });
    ASSERT_EQ(r.effects.size(), 20u);
    EXPECT_NE(r.effects[12], "");  // one was on by then
    for (std::size_t f = 13; f < r.effects.size(); ++f) EXPECT_EQ(r.effects[f], "") << f;
    EXPECT_FALSE(r.adaptiveAtEnd);
}

}  // namespace
}  // namespace pcvr::session
