// The dynamic point budget against a modelled frame cost (deterministic): frame ms = overhead +
// cost per point * points, measured three frames late as GPU timer results are.

#include "render/BudgetController.h"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <functional>
#include <limits>

namespace pcvr::render {
namespace {

constexpr int kFps = 90;
constexpr int kLatency = 3;  // frames until a GPU result arrives

struct Model {
    double overheadMs = 1.0;
    double msPerPoint = 1e-5;
    double ms(std::uint64_t points) const {
        return overheadMs + msPerPoint * static_cast<double>(points);
    }
};

/** Runs frames [0, frames) and returns each frame's modelled time; model(f) gives frame f's
 *  machine; measure(f, ms) may replace what the controller is told. */
std::vector<double> run(BudgetController& c, int frames, const std::function<Model(int)>& model,
                        const std::function<double(int, double)>& measure = {},
                        const std::function<std::uint64_t(std::uint64_t)>& drawnOf = {}) {
    std::vector<double> times;
    std::deque<std::pair<int, double>> inFlight;
    for (int f = 0; f < frames; ++f) {
        // The scene always has more to draw; drawnOf: what the selection makes of the budget.
        const std::uint64_t points = drawnOf ? drawnOf(c.budget()) : c.budget();
        c.drew(f, points);
        const double ms = model(f).ms(points);
        times.push_back(ms);
        inFlight.push_back({f, ms});
        if (static_cast<int>(inFlight.size()) > kLatency) {
            const auto [frame, t] = inFlight.front();
            inFlight.pop_front();
            c.measured(frame, measure ? measure(frame, t) : t);
        }
    }
    return times;
}

/** Share of frames in [from, to) within 5 % of target and not over it. */
double heldShare(const std::vector<double>& times, int from, int to, double target) {
    int held = 0;
    for (int f = from; f < to; ++f) held += times[f] <= target && times[f] >= 0.95 * target;
    return static_cast<double>(held) / (to - from);
}

BudgetSettings settings(double targetMs = 11.1) {
    BudgetSettings s;
    s.targetMs = targetMs;
    s.minPoints = 10'000;
    s.maxPoints = 100'000'000;
    return s;
}

TEST(BudgetController, ConvergesWithinASecondAndHolds) {
    BudgetController c(settings(), 100'000);
    const auto times = run(c, 10 * kFps, [](int) { return Model{}; });
    // Converged: within 5 % of the target before one second of frames has passed.
    int first = -1;
    for (int f = 0; f < kFps && first < 0; ++f)
        if (times[f] <= 11.1 && times[f] >= 0.95 * 11.1) first = f;
    ASSERT_GE(first, 0) << "not within 5 % after " << kFps << " frames";
    EXPECT_GE(heldShare(times, kFps, 10 * kFps, 11.1), 0.99);
    // The budget it settles at is what the model says fits: (0.97 * 11.1 - 1) / 1e-5.
    EXPECT_NEAR(static_cast<double>(c.budget()), (0.97 * 11.1 - 1.0) / 1e-5, 2000.0);
}

TEST(BudgetController, DoesNotOscillate) {
    BudgetController c(settings(), 5'000'000);  // starts far too high
    const auto times = run(c, 3 * kFps, [](int) { return Model{}; });
    // After the first correction the budget approaches from one side: no frame beyond the
    // first second swings more than 1 % around the settled time.
    const double settled = times.back();
    for (int f = kFps; f < 3 * kFps; ++f) EXPECT_NEAR(times[f], settled, 0.01 * settled) << f;
}

TEST(BudgetController, SurvivesCostStepsOfFourTimes) {
    for (const double factor : {4.0, 0.25}) {
        BudgetController c(settings(), 100'000);
        const int step = 2 * kFps;
        const auto times = run(c, 5 * kFps, [&](int f) {
            Model m;
            if (f >= step) m.msPerPoint *= factor;
            return m;
        });
        EXPECT_GE(heldShare(times, step + kFps, 5 * kFps, 11.1), 0.99) << "factor " << factor;
        // Reacts within a second: most frames of the second after the step are within the
        // target again (a dearer machine misses only the frames measured before it reacted).
        int within = 0;
        for (int f = step; f < step + kFps; ++f) within += times[f] <= 11.1;
        EXPECT_GT(within, kFps * 3 / 4) << "factor " << factor;
    }
}

TEST(BudgetController, NoisyFramesAimLowerAndStillHoldTheTarget) {
    // Each frame's time off its model by up to +-15 % (deterministic pseudo-noise).
    const auto noisy = [](int f) {
        const double u = std::fmod(std::sin(f * 12.9898) * 43758.5453, 1.0);  // -1..1
        Model m;
        m.overheadMs *= 1.0 + 0.15 * u;
        m.msPerPoint *= 1.0 + 0.15 * u;
        return m;
    };
    const auto within = [](const std::vector<double>& times) {
        int n = 0;
        for (int f = kFps; f < 10 * kFps; ++f) n += times[f] <= 11.1;
        return n;
    };
    BudgetController c(settings(), 100'000);
    EXPECT_GE(within(run(c, 10 * kFps, noisy)), static_cast<int>(0.99 * 9 * kFps));
    EXPECT_GT(c.noiseMs(), 0.1);
    // Without the margin the same noise misses often.
    BudgetSettings bare = settings();
    bare.noiseMargin = 0.0;
    BudgetController d(bare, 100'000);
    EXPECT_LT(within(run(d, 10 * kFps, noisy)), static_cast<int>(0.9 * 9 * kFps));
}

/** A store's selection: whole nodes of 16,384 points, none when the budget is below one. */
std::uint64_t wholeNodes(std::uint64_t budget) {
    return budget / 16'384 * 16'384;
}

// The compute method on llvmpipe costs about 4 ms a frame before its first point: a model of
// cost per point alone charged that to the points and settled below one node, drawing nothing.
TEST(BudgetController, AFixedCostOfFourMsAtNinetyHz) {
    const auto model = [](int) { return Model{4.0, 1e-6}; };
    for (const std::uint64_t start : {std::uint64_t{100'000}, std::uint64_t{20'000'000}}) {
        SCOPED_TRACE(start);
        BudgetController c(settings(), start);
        const auto times = run(c, 10 * kFps, model, {}, wholeNodes);
        EXPECT_GE(heldShare(times, kFps, 10 * kFps, 11.1), 0.99);
        EXPECT_NEAR(c.fixedMs(), 4.0, 0.05);
        EXPECT_NEAR(c.costPerPointMs(), 1e-6, 1e-8);
        // What fits: (0.97 * 11.1 - 4) / 1e-6 points, to within a node.
        EXPECT_NEAR(static_cast<double>(c.budget()), (0.97 * 11.1 - 4.0) / 1e-6, 16'384.0);
    }
    // With +-10 % noise on both terms it still holds the target on 99 % of the frames.
    const auto noisy = [](int f) {
        const double u = std::fmod(std::sin(f * 78.233) * 43758.5453, 1.0);
        return Model{4.0 * (1.0 + 0.1 * u), 1e-6 * (1.0 - 0.1 * u)};
    };
    BudgetController d(settings(), 100'000);
    const auto times = run(d, 10 * kFps, noisy, {}, wholeNodes);
    int over = 0;
    for (int f = kFps; f < 10 * kFps; ++f) over += times[f] > 11.1;
    EXPECT_LE(over, 9 * kFps / 100);
    EXPECT_NEAR(d.fixedMs(), 4.0, 1.0);
}

TEST(BudgetController, RecoversFromFramesThatDrewNothing) {
    // A budget below one node draws nothing; such frames measure the fixed cost, and the
    // budget grows until frames draw again.
    BudgetSettings s = settings();
    s.minPoints = 1'000;
    BudgetController c(s, 5'000);
    const auto times = run(
        c, 3 * kFps,
        [](int) {
            return Model{4.0, 1e-6};
        },
        {}, wholeNodes);
    EXPECT_GE(wholeNodes(c.budget()), 16'384u);
    EXPECT_GE(heldShare(times, kFps, 3 * kFps, 11.1), 0.99);
    // A fixed cost above the target leaves the floor and nothing else to do.
    BudgetController d(s, 1'000'000);
    run(
        d, kFps,
        [](int) {
            return Model{20.0, 1e-6};
        },
        {}, wholeNodes);
    EXPECT_EQ(d.budget(), 1'000u);
}

TEST(BudgetController, IgnoresZeroNanAndMissingTimes) {
    BudgetController c(settings(), 200'000);
    c.drew(0, 200'000);
    EXPECT_EQ(c.measured(0, 0.0), 200'000u);
    EXPECT_EQ(c.measured(0, std::nan("")), 200'000u);
    EXPECT_EQ(c.measured(0, -3.0), 200'000u);
    EXPECT_EQ(c.measured(0, std::numeric_limits<double>::infinity()), 200'000u);
    EXPECT_EQ(c.measured(7, 5.0), 200'000u);  // a frame never drawn
    EXPECT_EQ(c.costPerPointMs(), 0.0);
    // Every other measurement lost: it still converges on the ones that arrive.
    BudgetController d(settings(), 100'000);
    const auto times = run(
        d, 10 * kFps, [](int) { return Model{}; },
        [](int f, double ms) { return f % 2 ? std::nan("") : ms; });
    EXPECT_GE(heldShare(times, 2 * kFps, 10 * kFps, 11.1), 0.99);
}

TEST(BudgetController, AFloorAboveWhatFitsStaysAtTheFloor) {
    BudgetSettings s = settings();
    s.minPoints = 5'000'000;  // 51 ms at 1e-5 ms per point
    BudgetController c(s, 100'000);
    EXPECT_EQ(c.budget(), 5'000'000u);
    run(c, kFps, [](int) { return Model{}; });
    EXPECT_EQ(c.budget(), 5'000'000u);
    EXPECT_TRUE(c.missed(Model{}.ms(c.budget())));
}

TEST(BudgetController, NeverExceedsTheCeilingNorGrowsFasterThanAllowed) {
    BudgetSettings s = settings();
    s.maxPoints = 300'000;
    BudgetController c(s, 100'000);
    c.drew(0, 100'000);
    // Very cheap frame: the budget may grow by 1.5 at most per measurement...
    EXPECT_EQ(c.measured(0, 0.001), 150'000u);
    c.drew(1, 150'000);
    c.drew(2, 150'000);
    EXPECT_EQ(c.measured(2, 0.001), 225'000u);
    // ... and the frame measured before it is no longer known.
    EXPECT_EQ(c.measured(1, 100.0), 225'000u);
    c.drew(3, 225'000);
    EXPECT_EQ(c.measured(3, 0.001), 300'000u);
}

TEST(BudgetController, TheSlowerOfCpuAndGpuIsTheFrameTime) {
    BudgetController c(settings(10.0), 100'000);
    c.drew(0, 100'000, 20.0);  // CPU-bound: 20 ms, though the GPU took 5
    c.measured(0, 5.0);
    EXPECT_NEAR(c.costPerPointMs(), 20.0 / 100'000, 1e-12);
    EXPECT_EQ(c.budget(), static_cast<std::uint64_t>(0.97 * 10.0 / (20.0 / 100'000)));
    BudgetController d(settings(10.0), 100'000);
    d.drew(0, 100'000, std::nan(""));  // an unusable CPU time counts as unknown
    d.measured(0, 5.0);
    EXPECT_NEAR(d.costPerPointMs(), 5.0 / 100'000, 1e-12);
}

TEST(BudgetController, KnownTimeMovesTheBudgetAtOnceAndIsNotNoise) {
    // From frame 2 s on, 3 ms of each frame are effects the caller accounts for.
    const int step = 2 * kFps;
    const auto model = [&](int f) {
        Model m;
        if (f >= step) m.overheadMs += 3.0;
        return m;
    };
    BudgetController told(settings(), 100'000);
    std::vector<double> times;
    std::deque<std::pair<int, double>> inFlight;
    for (int f = 0; f < 4 * kFps; ++f) {
        if (f == step) {
            told.setKnownMs(3.0);
            // At once: the points give up what the known time takes.
            EXPECT_NEAR(static_cast<double>(told.budget()), (0.97 * 11.1 - 1.0 - 3.0) / 1e-5,
                        2000.0);
        }
        told.drew(f, told.budget());
        times.push_back(model(f).ms(told.budget()));
        inFlight.push_back({f, times.back()});
        if (inFlight.size() > kLatency) {
            told.measured(inFlight.front().first, inFlight.front().second);
            inFlight.pop_front();
        }
    }
    for (int f = step; f < 4 * kFps; ++f) EXPECT_LE(times[f], 11.1) << f;
    EXPECT_LT(told.noiseMs(), 0.05);
    EXPECT_NEAR(told.fixedMs(), 1.0, 0.05);  // the model's fixed cost is the points' side only
    // The same 3 ms unannounced: frames measured before the budget reacted miss.
    BudgetController untold(settings(), 100'000);
    const auto late = run(untold, 4 * kFps, model);
    int missed = 0;
    for (int f = step; f < 4 * kFps; ++f) missed += late[f] > 11.1;
    EXPECT_GT(missed, 0);
}

TEST(BudgetController, SettingsAreValidated) {
    EXPECT_TRUE(validate(BudgetSettings{}).empty());
    BudgetSettings s;
    s.targetMs = 0.0;
    EXPECT_FALSE(validate(s).empty());
    s = BudgetSettings{};
    s.minPoints = 10;
    s.maxPoints = 5;
    EXPECT_FALSE(validate(s).empty());
    s = BudgetSettings{};
    s.headroom = 1.5;
    EXPECT_FALSE(validate(s).empty());
}

}  // namespace
}  // namespace pcvr::render
