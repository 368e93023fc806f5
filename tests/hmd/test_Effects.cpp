#include "hmd/Effects.h"
#include "hmd/HiddenArea.h"
#include "hmd/SimulatedHmd.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace pcvr::hmd {
namespace {

using nlohmann::json;

json poseJ(glm::dvec3 p, glm::dquat q = {1, 0, 0, 0}) {
    return {{"position", {p.x, p.y, p.z}}, {"orientation", {q.w, q.x, q.y, q.z}}};
}

/** A trace of n+1 samples, dtNs apart; head, both hands moving along f(i). */
Trace makeTrace(int n, TimeNs dtNs, const std::function<glm::dvec3(int)>& f) {
    json samples = json::array();
    for (int i = 0; i <= n; ++i) {
        const glm::dvec3 p = f(i);
        const glm::dquat q = glm::angleAxis(0.01 * i, glm::dvec3(0, 1, 0));
        samples.push_back({{"t_ns", TimeNs(i) * dtNs},
                           {"head", poseJ(p + glm::dvec3(0, 1.7, 0), q)},
                           {"left", poseJ(p + glm::dvec3(-0.2, 1.2, -0.3), q)},
                           {"right", poseJ(p + glm::dvec3(0.2, 1.2, -0.3), q)}});
    }
    auto t = parseTrace({{"format", "pcvr-trace"}, {"version", 1}, {"samples", samples}}, "t.json");
    EXPECT_TRUE(t.ok()) << t.error().message();
    return *t;
}

Trace stillTrace(double seconds) {
    return makeTrace(1, static_cast<TimeNs>(seconds * 1e9), [](int) { return glm::dvec3(0.0); });
}

HmdProfile profileAt(double hz) {
    auto p = profileByName("vive");
    EXPECT_TRUE(p.ok());
    p->refreshHz = hz;
    return *p;
}

EffectsConfig effects(const json& j) {
    auto e = parseEffects(j, "scene.json");
    EXPECT_TRUE(e.ok()) << e.error().message();
    return e.ok() ? *e : EffectsConfig{};
}

std::vector<FrameInput> run(SimulatedHmd& hmd) {
    std::vector<FrameInput> frames;
    FrameInput f;
    while (hmd.waitFrame(f)) frames.push_back(f);
    return frames;
}

/** The rotation vector (radians) of q. */
glm::dvec3 rotationVectorOf(glm::dquat q) {
    if (q.w < 0) q = -q;
    const double s = std::sqrt(std::max(0.0, 1.0 - q.w * q.w));
    if (s < 1e-15) return glm::dvec3(0.0);
    return glm::dvec3(q.x, q.y, q.z) / s * (2.0 * std::acos(std::clamp(q.w, -1.0, 1.0)));
}

struct Stats {
    double mean = 0.0;
    double std = 0.0;
};
Stats stats(const std::vector<double>& v) {
    Stats s;
    for (double x : v) s.mean += x;
    s.mean /= static_cast<double>(v.size());
    for (double x : v) s.std += (x - s.mean) * (x - s.mean);
    s.std = std::sqrt(s.std / static_cast<double>(v.size() - 1));
    return s;
}

TEST(Effects, IdealHeadsetIsBitIdenticalToTraceSampling) {
    const Trace trace = makeTrace(40, 50'000'000, [](int i) {
        return glm::dvec3(std::sin(i * 0.3), 0.01 * i * i, -0.1 * i);
    });
    SimulatedHmd ideal(profileAt(90), trace);
    // The hidden area changes what the eyes see, never a pose.
    SimulatedHmd masked(profileAt(90), trace, 0, effects({{"hidden_area", true}}));
    const auto a = run(ideal);
    const auto b = run(masked);
    ASSERT_EQ(a.size(), static_cast<std::size_t>(ideal.frameCount()));
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        const TraceSample s = sampleAt(trace, ideal.frameTimeNs(static_cast<std::int64_t>(i)));
        for (const FrameInput* f : {&a[i], &b[i]}) {
            EXPECT_EQ(f->displayTimeNs, s.tNs);
            EXPECT_EQ(f->head.pose.position, s.head.pose.position);
            EXPECT_EQ(f->head.pose.orientation, s.head.pose.orientation);
            EXPECT_EQ(f->controllers[1].pose.position, s.controllers[1].pose.position);
            EXPECT_EQ(f->latePeriods, 0);
            EXPECT_FALSE(f->dropped);
        }
    }
    EXPECT_TRUE(ideal.eye(Eye::Left).hiddenArea.vertices.empty());
    EXPECT_FALSE(masked.eye(Eye::Left).hiddenArea.vertices.empty());
}

TEST(Effects, JitterHasZeroMeanAndTheAskedStdDev) {
    const double posStd = 0.002;
    const double rotStdDeg = 0.15;
    SimulatedHmd hmd(
        profileAt(90), stillTrace(100.0), 0,
        effects({{"seed", 5},
                 {"jitter",
                  {{"head", {{"position_std_m", posStd}, {"orientation_std_deg", rotStdDeg}}}}}}));
    const auto frames = run(hmd);
    ASSERT_GT(frames.size(), 8000u);
    const Trace still = stillTrace(100.0);
    std::array<std::vector<double>, 6> comp;
    for (const FrameInput& f : frames) {
        const Pose truth = sampleAt(still, f.displayTimeNs).head.pose;
        const glm::dvec3 d = f.head.pose.position - truth.position;
        const glm::dvec3 r =
            rotationVectorOf(f.head.pose.orientation * glm::inverse(truth.orientation));
        for (int c = 0; c < 3; ++c) {
            comp[c].push_back(d[c]);
            comp[3 + c].push_back(r[c]);
        }
        // Controllers have no noise asked for: they stay exact.
        EXPECT_EQ(f.controllers[0].pose.position,
                  sampleAt(still, f.displayTimeNs).controllers[0].pose.position);
    }
    const double n = static_cast<double>(frames.size());
    for (int c = 0; c < 6; ++c) {
        const double want = c < 3 ? posStd : glm::radians(rotStdDeg);
        const Stats s = stats(comp[c]);
        EXPECT_NEAR(s.mean, 0.0, 4.0 * want / std::sqrt(n)) << "component " << c;
        EXPECT_NEAR(s.std, want, 0.1 * want) << "component " << c;
    }
}

TEST(Effects, TremorIsASlowWanderWithTheAskedStdDev) {
    const double tremor = 0.003;
    const double tau = 0.2;
    SimulatedHmd hmd(
        profileAt(90), stillTrace(600.0), 0,
        effects({{"jitter",
                  {{"seed", 11},
                   {"controllers", {{"tremor_std_m", tremor}, {"tremor_time_s", tau}}}}}}));
    const auto frames = run(hmd);
    const glm::dvec3 truth = stillTrace(1.0).samples[0].controllers[1].pose.position;
    std::vector<double> x;
    for (const FrameInput& f : frames) x.push_back(f.controllers[1].pose.position.x - truth.x);
    const Stats s = stats(x);
    EXPECT_NEAR(s.std, tremor, 0.1 * tremor);
    EXPECT_NEAR(s.mean, 0.0, 0.3 * tremor);
    // Consecutive frames are strongly correlated, as exp(-dt / tau) says: hands wander, not buzz.
    double num = 0.0;
    double den = 0.0;
    for (std::size_t i = 1; i < x.size(); ++i) {
        num += (x[i] - s.mean) * (x[i - 1] - s.mean);
        den += (x[i] - s.mean) * (x[i] - s.mean);
    }
    EXPECT_NEAR(num / den, std::exp(-1.0 / 90.0 / tau), 0.01);
}

TEST(Effects, PosesAreInvalidExactlyDuringALoss) {
    SimulatedHmd hmd(profileAt(100), stillTrace(3.0), 0,
                     effects({{"tracking_loss",
                               {{"intervals",
                                 {{{"device", "right"}, {"from_s", 1.0}, {"to_s", 1.5}},
                                  {{"device", "head"}, {"from_s", 2.0}, {"to_s", 2.02}}}}}}}));
    const auto frames = run(hmd);
    ASSERT_EQ(frames.size(), 301u);
    int lostRight = 0;
    for (const FrameInput& f : frames) {
        const double s = static_cast<double>(f.displayTimeNs) * 1e-9;
        EXPECT_EQ(f.controllers[1].valid, !(s >= 1.0 - 1e-9 && s < 1.5 - 1e-9)) << "t " << s;
        EXPECT_EQ(f.head.valid, !(s >= 2.0 - 1e-9 && s < 2.02 - 1e-9)) << "t " << s;
        EXPECT_TRUE(f.controllers[0].valid);
        lostRight += f.controllers[1].valid ? 0 : 1;
    }
    EXPECT_EQ(lostRight, 50);
    // While lost, the last known pose is what the runtime keeps reporting.
    EXPECT_EQ(frames[120].controllers[1].pose.position, frames[99].controllers[1].pose.position);
}

TEST(Effects, RandomLossesLastTheirDuration) {
    SimulatedHmd hmd(
        profileAt(100), stillTrace(200.0), 0,
        effects({{"tracking_loss",
                  {{"seed", 3},
                   {"random", {{"device", "left"}, {"rate_per_s", 0.5}, {"duration_s", 0.2}}}}}}));
    const auto frames = run(hmd);
    std::vector<int> runs;
    int current = 0;
    for (const FrameInput& f : frames) {
        EXPECT_TRUE(f.controllers[1].valid);
        if (!f.controllers[0].valid) {
            ++current;
        } else if (current > 0) {
            runs.push_back(current);
            current = 0;
        }
    }
    // About rate * time losses (a loss in progress suppresses new ones), each 20 frames long;
    // a loss may begin on the very frame the previous one ends, which joins them.
    std::size_t losses = 0;
    for (int r : runs) {
        EXPECT_EQ(r % 20, 0);
        losses += static_cast<std::size_t>(r / 20);
    }
    EXPECT_GT(losses, 70u);
    EXPECT_LT(losses, 110u);
}

TEST(Effects, LatencyWithoutPredictionLagsByWholeSamples) {
    const Trace trace =
        makeTrace(100, 10'000'000, [](int i) { return glm::dvec3(0.001 * i * i, 0, 0); });
    SimulatedHmd ideal(profileAt(100), trace);
    SimulatedHmd lagged(profileAt(100), trace, 0,
                        effects({{"latency", {{"ms", 30}, {"prediction", "none"}}}}));
    const auto a = run(ideal);
    const auto b = run(lagged);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 3; i < a.size(); ++i) {
        EXPECT_EQ(b[i].displayTimeNs, a[i].displayTimeNs);
        EXPECT_EQ(b[i].head.pose.position, a[i - 3].head.pose.position) << "frame " << i;
        EXPECT_EQ(b[i].controllers[0].pose.position, a[i - 3].controllers[0].pose.position);
    }
}

TEST(Effects, ConstantVelocityPredictionErrsOnlyWhenMotionChanges) {
    // 1 m/s along -Z for 1 s, then standing still.
    const Trace trace = makeTrace(200, 10'000'000,
                                  [](int i) { return glm::dvec3(0, 0, -0.01 * std::min(i, 100)); });
    SimulatedHmd ideal(profileAt(100), trace);
    SimulatedHmd predicted(profileAt(100), trace, 0, effects({{"latency", {{"ms", 40}}}}));
    const auto a = run(ideal);
    const auto b = run(predicted);
    ASSERT_EQ(a.size(), b.size());
    double steadyError = 0.0;
    double stopError = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        const double e = glm::distance(a[i].head.pose.position, b[i].head.pose.position);
        if ((i >= 10 && i <= 100) || i >= 150) steadyError = std::max(steadyError, e);
        if (i > 100 && i < 150) stopError = std::max(stopError, e);
    }
    EXPECT_LT(steadyError, 1e-9);
    // After the stop, the runtime keeps extrapolating the old velocity for the latency: 4 cm.
    EXPECT_NEAR(stopError, 0.04, 1e-6);
}

TEST(Effects, LateAndDroppedFramesSlipTheDisplayAndAreCounted) {
    SimulatedHmd hmd(profileAt(100), stillTrace(1.0), 0,
                     effects({{"frame_timing", {{"late_at", {10, 30}}, {"drop_at", {20}}}}}));
    const auto frames = run(hmd);
    // 101 refreshes; two were lost to late frames.
    ASSERT_EQ(frames.size(), 99u);
    EXPECT_EQ(frames[9].displayTimeNs, 90'000'000);
    EXPECT_EQ(frames[10].latePeriods, 1);
    EXPECT_EQ(frames[10].displayTimeNs, 110'000'000);
    EXPECT_EQ(frames[11].displayTimeNs, 120'000'000);
    EXPECT_TRUE(frames[20].dropped);
    EXPECT_EQ(frames[20].displayTimeNs, 210'000'000);
    EXPECT_EQ(frames[21].displayTimeNs, 220'000'000);
    EXPECT_EQ(frames[30].displayTimeNs, 320'000'000);
    EXPECT_EQ(frames.back().reprojectedRefreshes, 3);
    int late = 0;
    int dropped = 0;
    for (const FrameInput& f : frames) {
        late += f.latePeriods;
        dropped += f.dropped ? 1 : 0;
    }
    EXPECT_EQ(late, 2);
    EXPECT_EQ(dropped, 1);
}

TEST(Effects, RandomFrameDropsFollowTheirProbability) {
    SimulatedHmd hmd(profileAt(100), stillTrace(100.0), 0,
                     effects({{"frame_timing",
                               {{"seed", 9},
                                {"drop_probability", 0.05},
                                {"late_probability", 0.02},
                                {"max_late_periods", 3}}}}));
    const auto frames = run(hmd);
    int dropped = 0;
    int lateFrames = 0;
    for (const FrameInput& f : frames) {
        dropped += f.dropped ? 1 : 0;
        lateFrames += f.latePeriods > 0 ? 1 : 0;
        EXPECT_LE(f.latePeriods, 3);
    }
    const double n = static_cast<double>(frames.size());
    EXPECT_NEAR(dropped / n, 0.05, 0.01);
    EXPECT_NEAR(lateFrames / n, 0.02, 0.006);
    EXPECT_EQ(frames.back().reprojectedRefreshes,
              static_cast<std::int64_t>(10001 - frames.size()) + dropped);
}

TEST(Effects, SameSeedSameFramesOtherSeedOthers) {
    const json fx = {{"jitter",
                      {{"head", {{"position_std_m", 0.001}, {"orientation_std_deg", 0.1}}},
                       {"controllers", {{"tremor_std_m", 0.002}}}}},
                     {"tracking_loss", {{"random", {{"device", "all"}, {"rate_per_s", 1.0}}}}},
                     {"latency", {{"ms", 20}}},
                     {"frame_timing", {{"drop_probability", 0.1}, {"late_probability", 0.1}}}};
    const Trace trace = makeTrace(20, 100'000'000, [](int i) { return glm::dvec3(0.1 * i, 0, 0); });
    const auto runSeed = [&](int seed) {
        json j = fx;
        j["seed"] = seed;
        SimulatedHmd hmd(profileAt(90), trace, 0, effects(j));
        return run(hmd);
    };
    const auto a = runSeed(1);
    const auto b = runSeed(1);
    const auto c = runSeed(2);
    ASSERT_EQ(a.size(), b.size());
    bool differs = a.size() != c.size();
    for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a[i].displayTimeNs, b[i].displayTimeNs);
        EXPECT_EQ(a[i].dropped, b[i].dropped);
        EXPECT_EQ(a[i].head.valid, b[i].head.valid);
        EXPECT_EQ(a[i].head.pose.position, b[i].head.pose.position);
        EXPECT_EQ(a[i].head.pose.orientation, b[i].head.pose.orientation);
        EXPECT_EQ(a[i].controllers[1].pose.position, b[i].controllers[1].pose.position);
        if (i < c.size()) differs = differs || a[i].head.pose.position != c[i].head.pose.position;
    }
    EXPECT_TRUE(differs);
}

TEST(Effects, MalformedEffectsNameTheKey) {
    const auto err = [](const json& j) {
        auto e = parseEffects(j, "s.json");
        return e.ok() ? std::string("ok") : e.error().message();
    };
    EXPECT_EQ(err({{"jiter", {}}}), "s.json: effects: unknown key 'jiter'");
    EXPECT_EQ(err({{"jitter", {{"head", {{"position_std_m", -1}}}}}}),
              "s.json: effects.jitter.head.position_std_m: must be within 0.000000..1.000000");
    EXPECT_EQ(err({{"jitter", {{"head", {{"position_std_m", "x"}}}}}}),
              "s.json: effects.jitter.head.position_std_m: must be a number");
    EXPECT_NE(err({{"tracking_loss",
                    {{"intervals", {{{"device", "right"}, {"from_s", 2}, {"to_s", 1}}}}}}})
                  .find("effects.tracking_loss.intervals[0]: to_s must be after from_s"),
              std::string::npos);
    EXPECT_NE(err({{"tracking_loss",
                    {{"intervals", {{{"device", "nose"}, {"from_s", 0}, {"to_s", 1}}}}}}})
                  .find("unknown device 'nose'"),
              std::string::npos);
    EXPECT_NE(err({{"latency", {{"prediction", "none"}}}}).find("effects.latency: needs ms"),
              std::string::npos);
    EXPECT_NE(err({{"latency", {{"ms", 10}, {"prediction", "magic"}}}}).find("prediction"),
              std::string::npos);
    EXPECT_NE(err({{"frame_timing", {{"drop_at", {-1}}}}}).find("drop_at"), std::string::npos);
    EXPECT_NE(err({{"frame_timing", {{"drop_probability", 0.7}, {"late_probability", 0.7}}}})
                  .find("exceeds 1"),
              std::string::npos);
    EXPECT_NE(err({{"seed", -3}}).find("effects.seed"), std::string::npos);
    EXPECT_NE(err({{"hidden_area", {{"radius", {0.5}}}}}).find("hidden_area.radius"),
              std::string::npos);
    EXPECT_EQ(err(json()), "ok");
    auto none = parseEffects(json(), "s.json");
    ASSERT_TRUE(none.ok());
    EXPECT_TRUE(none->empty());
}

TEST(Effects, SceneEffectsOverrideTheTraceHeader) {
    const json fromTrace = {{"latency", {{"ms", 20}}},
                            {"jitter", {{"head", {{"position_std_m", 0.1}}}}}};
    const json fromScene = {{"latency", {{"ms", 5}}}, {"jitter", nullptr}};
    auto e = resolveEffects(fromTrace, "t.json", fromScene, "s.json");
    ASSERT_TRUE(e.ok()) << e.error().message();
    ASSERT_TRUE(e->latency.has_value());
    EXPECT_EQ(e->latency->latencyNs, 5'000'000);
    EXPECT_FALSE(e->jitter.has_value());
    auto bad = resolveEffects({{"latency", {{"ms", -1}}}}, "t.json", json(), "s.json");
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().file, "t.json");
}

TEST(HiddenArea, EllipseLeavesItsInsideVisibleAndCoversTheCorners) {
    const HiddenAreaMesh mesh = ellipseHiddenArea({0.5, 0.5}, {0.4, 0.3}, 256);
    EXPECT_EQ(mesh.vertices.size() % 3, 0u);
    EXPECT_NEAR(hiddenAreaFraction(mesh), 1.0 - std::numbers::pi * 0.4 * 0.3, 1e-3);
    EXPECT_FALSE(hiddenAreaCovers(mesh, {0.5, 0.5}));
    EXPECT_FALSE(hiddenAreaCovers(mesh, {0.85, 0.5}));
    EXPECT_TRUE(hiddenAreaCovers(mesh, {0.95, 0.5}));
    EXPECT_TRUE(hiddenAreaCovers(mesh, {0.02, 0.02}));
    EXPECT_TRUE(hiddenAreaCovers(mesh, {0.98, 0.97}));
    for (const glm::vec2 v : mesh.vertices) {
        EXPECT_GE(v.x, 0.0f);
        EXPECT_LE(v.x, 1.0f);
        EXPECT_GE(v.y, 0.0f);
        EXPECT_LE(v.y, 1.0f);
    }
    // An ellipse that reaches past the viewport is clipped to it; one that covers it hides nothing.
    const HiddenAreaMesh wide = ellipseHiddenArea({0.5, 0.5}, {0.6, 0.45}, 128);
    EXPECT_TRUE(hiddenAreaCovers(wide, {0.01, 0.99}));
    EXPECT_FALSE(hiddenAreaCovers(wide, {0.99, 0.5}));
    EXPECT_NEAR(hiddenAreaFraction(ellipseHiddenArea({0.5, 0.5}, {0.8, 0.8}, 64)), 0.0, 1e-12);
}

TEST(HiddenArea, LensEllipseIsCentredOnTheOpticalAxis) {
    auto vive = profileByName("vive");
    ASSERT_TRUE(vive.ok());
    const FovTangents fov = vive->eyes[0].fov;
    const glm::dvec2 axis{-fov.left / (fov.right - fov.left), -fov.down / (fov.up - fov.down)};
    const HiddenAreaMesh mesh = lensHiddenArea(fov, {0.3, 0.3}, 128);
    EXPECT_FALSE(hiddenAreaCovers(mesh, axis + glm::dvec2(0.29, 0.0)));
    EXPECT_TRUE(hiddenAreaCovers(mesh, axis + glm::dvec2(-0.31, 0.0)));
    SimulatedHmd hmd(*vive, stillTrace(1.0), 0,
                     effects({{"hidden_area", {{"radius", {0.5, 0.45}}, {"segments", 32}}}}));
    const double f = hiddenAreaFraction(hmd.eye(Eye::Right).hiddenArea);
    EXPECT_GT(f, 0.1);
    EXPECT_LT(f, 1.0 - std::numbers::pi * 0.5 * 0.45 + 0.05);
}

}  // namespace
}  // namespace pcvr::hmd
