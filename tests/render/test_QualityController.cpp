// The adaptive look against modelled frame costs (deterministic): a frame takes a fixed cost, a
// cost per point and the cost of each effect that is on, measured three frames late as GPU timer
// results are, with the dynamic point budget (BudgetController) beside the quality controller
// as a live session runs them.

#include "render/BudgetController.h"
#include "render/QualityController.h"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <functional>
#include <limits>

namespace pcvr::render {
namespace {

constexpr int kFps = 90;
constexpr int kLatency = 3;  // frames until a GPU result arrives
constexpr double kTargetMs = 1000.0 / kFps;
constexpr TimeNs kFrameNs = 1'000'000'000 / kFps;

/** The machine and the view at one frame. */
struct World {
    double fixedMs = 1.0;
    double msPerPoint = 2e-6;
    std::uint64_t wanted = 1'500'000;  ///< points the view would draw without a budget
    std::vector<double> effectMs = {2.0, 1.0, 4.0};  ///< true cost of each step
    double noise = 0.0;  ///< relative amplitude of deterministic pseudo-noise
};

/** What the profile says: gains make the order edl (index 1), fill (0), ssao (2). */
std::vector<QualityStep> steps(std::vector<double> priorMs = {2.0, 1.0, 4.0}) {
    return {{"fill", priorMs[0], 0.05}, {"edl", priorMs[1], 0.08}, {"ssao", priorMs[2], 0.01}};
}

QualitySettings settings() {
    QualitySettings s;
    s.targetMs = kTargetMs;
    return s;
}

BudgetSettings budgetSettings() {
    BudgetSettings s;
    s.targetMs = kTargetMs;
    s.minPoints = 10'000;
    s.maxPoints = 100'000'000;
    return s;
}

double pseudoNoise(int f) {
    return std::fmod(std::sin(f * 12.9898) * 43758.5453, 1.0);  // -1..1
}

struct Frame {
    double ms = 0.0;
    std::uint64_t points = 0;
    std::uint64_t wanted = 0;
    std::size_t level = 0;
    bool changed = false;  ///< the level changed after this frame's measurement arrived
};

/** Runs frames [0, frames) of both controllers against world(f). */
std::vector<Frame> run(QualityController& q, int frames, const std::function<World(int)>& world,
                       std::optional<BudgetController> budget = BudgetController(budgetSettings(),
                                                                                 100'000)) {
    std::vector<Frame> out;
    struct InFlight {
        int frame;
        double ms;
        bool bound;
    };
    std::deque<InFlight> inFlight;
    for (int f = 0; f < frames; ++f) {
        const World w = world(f);
        Frame fr;
        fr.wanted = w.wanted;
        if (budget) budget->setKnownMs(q.onCostMs());
        fr.points = budget ? std::min(budget->budget(), w.wanted) : w.wanted;
        fr.level = q.level();
        double ms = w.fixedMs + w.msPerPoint * static_cast<double>(fr.points);
        for (std::size_t i = 0; i < w.effectMs.size(); ++i)
            if (q.isOn(i)) ms += w.effectMs[i];
        fr.ms = ms * (1.0 + w.noise * pseudoNoise(f));
        const bool bound = budget && budget->budget() < w.wanted &&
                           budget->budget() < budget->settings().maxPoints;
        if (budget) budget->drew(f, fr.points);
        q.drew(f, fr.points);
        inFlight.push_back({f, fr.ms, bound});
        if (static_cast<int>(inFlight.size()) > kLatency) {
            const InFlight m = inFlight.front();
            inFlight.pop_front();
            if (budget) budget->measured(m.frame, m.ms);
            PointPressure p;
            p.budgetBound = m.bound;
            p.msPerPoint = budget ? budget->costPerPointMs() : 0.0;
            fr.changed = q.measured(m.frame, m.ms, f * kFrameNs, p);
        }
        out.push_back(fr);
    }
    return out;
}

/** Frames from `from` on whose level differs from the previous frame's. */
std::vector<int> changes(const std::vector<Frame>& frames, int from = 1) {
    std::vector<int> at;
    for (int f = std::max(1, from); f < static_cast<int>(frames.size()); ++f)
        if (frames[f].level != frames[f - 1].level) at.push_back(f);
    return at;
}

/** No two level changes less than a second of display time apart. */
void expectOneChangePerSecond(const std::vector<Frame>& frames) {
    const std::vector<int> at = changes(frames);
    for (std::size_t i = 1; i < at.size(); ++i)
        EXPECT_GE((at[i] - at[i - 1]) * kFrameNs, 1'000'000'000)
            << "changes at " << at[i - 1] << " and " << at[i];
}

double heldShare(const std::vector<Frame>& frames, int from, int to) {
    int held = 0;
    for (int f = from; f < to; ++f) held += frames[f].ms <= kTargetMs;
    return static_cast<double>(held) / (to - from);
}

TEST(QualityController, RanksStepsByGainPerMs) {
    QualityController q(settings(), steps());
    EXPECT_EQ(q.order(), (std::vector<std::size_t>{1, 0, 2}));  // 0.08, 0.025, 0.0025 per ms
    EXPECT_EQ(q.level(), 0u);
    for (std::size_t i = 0; i < 3; ++i) EXPECT_FALSE(q.isOn(i));
    // A step that buys nothing (or costs accuracy) goes last, whatever it costs.
    QualityController r(settings(),
                        {{"edges", 0.1, -0.02}, {"blur", 5.0, 0.0}, {"fill", 2.0, 0.01}});
    EXPECT_EQ(r.order(), (std::vector<std::size_t>{2, 1, 0}));
}

TEST(QualityController, ConvergesToWhatFitsAndHoldsTheTarget) {
    QualityController q(settings(), steps());
    const auto frames = run(q, 30 * kFps, [](int) { return World{}; });
    // 1 + 3 ms of points, edl 1 and fill 2: 7 ms; ssao's 4 more would pass 0.85 of 11.1 ms.
    EXPECT_EQ(q.level(), 2u);
    EXPECT_TRUE(q.isOn(0) && q.isOn(1) && !q.isOn(2));
    const std::vector<int> at = changes(frames);
    ASSERT_EQ(at.size(), 2u);
    EXPECT_LT(at.back(), 3 * kFps) << "converged after " << at.back() << " frames";
    expectOneChangePerSecond(frames);
    EXPECT_GE(heldShare(frames, kFps, 30 * kFps), 0.99);
    // The costs it measured are the model's.
    EXPECT_NEAR(q.costMs(1), 1.0, 0.05);
    EXPECT_NEAR(q.costMs(0), 2.0, 0.05);
    // Every point the view wants is drawn: the effects took only spare time.
    EXPECT_EQ(frames.back().points, frames.back().wanted);
}

TEST(QualityController, LearnsCostsThePriorsGotWrong) {
    for (const double factor : {3.0, 0.1}) {
        // The profile's figures are factor times what this machine takes.
        QualityController q(settings(), steps({2.0 * factor, 1.0 * factor, 4.0 * factor}));
        const auto frames = run(q, 60 * kFps, [](int) { return World{}; });
        EXPECT_EQ(q.level(), 2u) << "factor " << factor;
        EXPECT_NEAR(q.costMs(0), 2.0, 0.05) << "factor " << factor;
        EXPECT_LE(changes(frames).size(), 4u) << "factor " << factor;
        expectOneChangePerSecond(frames);
        EXPECT_GE(heldShare(frames, kFps, 60 * kFps), 0.99) << "factor " << factor;
    }
}

TEST(QualityController, NoisyFramesStillHoldTheTarget) {
    QualityController q(settings(), steps());
    const auto frames = run(q, 60 * kFps, [](int) {
        World w;
        w.noise = 0.1;
        return w;
    });
    EXPECT_GE(heldShare(frames, kFps, 60 * kFps), 0.99);
    expectOneChangePerSecond(frames);
    EXPECT_LE(changes(frames).size(), 4u);
    EXPECT_GT(q.noiseMs(), 0.1);
}

TEST(QualityController, DropsEffectsBeforePoints) {
    // The view wants more and more points: 1.5 M to 5 M over 40 s.
    QualityController q(settings(), steps());
    const int frames = 50 * kFps;
    const auto out = run(q, frames, [](int f) {
        World w;
        const double grow = std::clamp((f - 5.0 * kFps) / (40.0 * kFps), 0.0, 1.0);
        w.wanted = static_cast<std::uint64_t>(1.5e6 + grow * 3.5e6);
        return w;
    });
    ASSERT_EQ(out[5 * kFps].level, 2u);  // fill and edl on while the points fit
    EXPECT_EQ(q.level(), 0u);
    // Points are cut only once every effect is off.
    int cut = 0;
    for (int f = kFps; f < frames; ++f) {
        if (out[f].points >= out[f].wanted) continue;
        ++cut;
        EXPECT_EQ(out[f].level, 0u) << "frame " << f << " cut points with effects on";
    }
    EXPECT_GT(cut, 0);  // at the end the budget holds the target by points
    EXPECT_GE(heldShare(out, kFps, frames), 0.99);
    expectOneChangePerSecond(out);
}

TEST(QualityController, ASuddenLoadGivesTheEffectsTimeToPoints) {
    QualityController q(settings(), steps());
    const int jump = 5 * kFps;
    const auto out = run(q, 15 * kFps, [&](int f) {
        World w;
        if (f >= jump) w.wanted = 20'000'000;  // far more than fits
        return w;
    });
    ASSERT_EQ(out[jump - 1].level, 2u);
    // The budget answers at once; the effects follow within two seconds, one a second.
    EXPECT_EQ(out[jump + 2 * kFps + kFps / 2].level, 0u);
    EXPECT_EQ(q.level(), 0u);
    expectOneChangePerSecond(out);
    // The points took the effects' 3 ms: near (0.97 * 11.1 - 1) / 2e-6 with no effect on.
    EXPECT_GT(out.back().points, (0.97 * kTargetMs - 1.0 - 0.5) / 2e-6);
    EXPECT_GE(heldShare(out, jump + kFps, 15 * kFps), 0.99);
}

TEST(QualityController, StepsUpWhenHeadroomReturns) {
    QualityController q(settings(), steps());
    const int calm = 10 * kFps;
    const auto out = run(q, 20 * kFps, [&](int f) {
        World w;
        if (f < calm) w.wanted = 20'000'000;
        return w;
    });
    EXPECT_EQ(out[calm - 1].level, 0u);  // the budget was bound: nothing on
    EXPECT_EQ(q.level(), 2u);
    const std::vector<int> at = changes(out, calm);
    ASSERT_EQ(at.size(), 2u);
    EXPECT_LT(at.back(), calm + 3 * kFps);
    expectOneChangePerSecond(out);
}

TEST(QualityController, NoFlickerAtTheBoundary) {
    // ssao's real cost puts the frame just past the drop line (7 + 3.5 = 10.5 ms > 0.93 * 11.1)
    // while its prior says it fits (7 + 2 < 0.85 * 11.1): one try, measured, then it stays off.
    QualityController q(settings(), steps({2.0, 1.0, 2.0}));
    const auto out = run(q, 120 * kFps, [](int) {
        World w;
        w.effectMs = {2.0, 1.0, 3.5};
        w.noise = 0.02;
        return w;
    });
    EXPECT_LE(changes(out).size(), 4u);
    EXPECT_EQ(q.level(), 2u);
    EXPECT_NEAR(q.costMs(2), 3.5, 0.3);
    expectOneChangePerSecond(out);
    // A load that swings across the boundary every 0.4 s: still at most one change a second,
    // and ever fewer as the wait grows.
    QualityController r(settings(), steps());
    const auto swing = run(r, 120 * kFps, [](int f) {
        World w;
        w.wanted = (f / 36) % 2 ? 3'500'000 : 1'500'000;
        return w;
    });
    expectOneChangePerSecond(swing);
    EXPECT_LT(changes(swing, 60 * kFps).size(), changes(swing).size() / 2 + 1);
    EXPECT_GT(r.raiseWaitNs(), settings().minIntervalNs);
}

TEST(QualityController, WithoutABudgetTheFrameTimeAloneDecides) {
    // A plain file (drawn whole, no budget) whose effects do not all fit.
    QualityController q(settings(), steps());
    const auto out = run(
        q, 20 * kFps,
        [](int) {
            World w;
            w.wanted = 3'000'000;  // 7 ms: edl fits (8 ms), fill would not (10 ms > 0.85 x 11.1)
            return w;
        },
        std::nullopt);
    EXPECT_EQ(q.level(), 1u);
    EXPECT_TRUE(q.isOn(1));
    EXPECT_GE(heldShare(out, kFps, 20 * kFps), 0.99);
}

TEST(QualityController, IgnoresUnusableAndStaleMeasurements) {
    QualityController q(settings(), steps());
    for (int f = 0; f < 10; ++f) q.drew(f, 1000);
    EXPECT_FALSE(q.measured(0, 0.0, 0));
    EXPECT_FALSE(q.measured(0, std::nan(""), 0));
    EXPECT_FALSE(q.measured(0, -1.0, 0));
    EXPECT_FALSE(q.measured(0, std::numeric_limits<double>::infinity(), 0));
    EXPECT_FALSE(q.measured(99, 1.0, 0));  // never drawn
    EXPECT_EQ(q.smoothedMs(), 0.0);
    // Five settled frames with room to spare: the first step goes on.
    bool changed = false;
    for (int f = 0; f < 5; ++f) changed = q.measured(f, 2.0, f * kFrameNs);
    EXPECT_TRUE(changed);
    EXPECT_EQ(q.level(), 1u);
    // Frames drawn before the change do not count for the new level.
    for (int f = 5; f < 10; ++f) EXPECT_FALSE(q.measured(f, 50.0, 2'000'000'000 + f * kFrameNs));
    EXPECT_EQ(q.level(), 1u);
    // The CPU side counts when it is the slower.
    for (int f = 10; f < 20; ++f) q.drew(f, 1000, 30.0);
    for (int f = 10; f < 20; ++f) q.measured(f, 2.0, 3'000'000'000 + f * kFrameNs);
    EXPECT_EQ(q.level(), 0u);
    EXPECT_NEAR(q.smoothedMs(), 30.0, 1e-9);
}

TEST(QualityController, SettingsAreValidated) {
    EXPECT_TRUE(validate(QualitySettings{}).empty());
    QualitySettings s;
    s.targetMs = 0.0;
    EXPECT_FALSE(validate(s).empty());
    s = QualitySettings{};
    s.raiseShare = 0.95;  // above dropShare: no band
    EXPECT_FALSE(validate(s).empty());
    s = QualitySettings{};
    s.minIntervalNs = 0;
    EXPECT_FALSE(validate(s).empty());
    s = QualitySettings{};
    s.maxWaitNs = s.minIntervalNs - 1;
    EXPECT_FALSE(validate(s).empty());
}

}  // namespace
}  // namespace pcvr::render
