// The gesture transform: grabbed world points follow the hands, only the heading turns, and a
// long gesture ends where its start and its last hands say (no drift).

#include "interaction/Gesture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace pcvr::interaction {
namespace {

Rig rigAt(glm::dvec3 p, double headingDeg, double scale) {
    Rig r;
    r.positionWorld = p;
    r.headingDeg = headingDeg;
    r.scale = scale;
    return r;
}

void expectNear(const glm::dvec3& a, const glm::dvec3& b, double eps) {
    EXPECT_NEAR(a.x, b.x, eps);
    EXPECT_NEAR(a.y, b.y, eps);
    EXPECT_NEAR(a.z, b.z, eps);
}

TEST(Gesture, OneHandDragsTheWorldPointUnderIt) {
    for (double scale : {0.001, 1.0, 1000.0}) {
        const Rig start = rigAt({5e6, 5e6, 100.0}, 30.0, scale);
        const glm::dvec3 h0(0.2, 1.2, -0.3), h1(-0.4, 1.5, 0.2);
        const Rig r = oneHandGrab(start, h0, h1);
        expectNear(r.worldPoint(h1), start.worldPoint(h0), 1e-9 * std::max(1.0, scale) + 1e-9);
        EXPECT_EQ(r.headingDeg, start.headingDeg);
        EXPECT_EQ(r.scale, start.scale);
    }
}

TEST(Gesture, TwoHandsScaleByTheirDistanceAndTurnAboutTheVertical) {
    const Rig start = rigAt({5e6, 5e6, 100.0}, 10.0, 2.0);
    const std::array<glm::dvec3, 2> h0{glm::dvec3(-0.2, 1.2, -0.4), glm::dvec3(0.2, 1.2, -0.4)};
    // Apart to twice the distance and turned 40 degrees counter-clockwise about the midpoint.
    const glm::dvec3 mid(0.0, 1.2, -0.4);
    const glm::dquat turn = glm::angleAxis(glm::radians(40.0), glm::dvec3(0, 1, 0));
    const std::array<glm::dvec3, 2> h1{mid + turn * ((h0[0] - mid) * 2.0),
                                       mid + turn * ((h0[1] - mid) * 2.0)};
    const Rig r = twoHandGrab(start, h0, h1);
    EXPECT_NEAR(r.scale, 1.0, 1e-12);  // the world looks twice as large
    EXPECT_NEAR(r.headingDeg, 10.0 - 40.0, 1e-9);
    // The world points under each hand stayed under it.
    for (int h = 0; h < 2; ++h) expectNear(r.worldPoint(h1[h]), start.worldPoint(h0[h]), 1e-8);
}

TEST(Gesture, RaisingOneHandNeverPitches) {
    const Rig start = rigAt({0, 0, 0}, 0.0, 1.0);
    const std::array<glm::dvec3, 2> h0{glm::dvec3(-0.3, 1.2, -0.4), glm::dvec3(0.3, 1.2, -0.4)};
    const std::array<glm::dvec3, 2> h1{glm::dvec3(-0.3, 1.0, -0.4), glm::dvec3(0.3, 1.4, -0.4)};
    const Rig r = twoHandGrab(start, h0, h1);
    EXPECT_NEAR(r.headingDeg, 0.0, 1e-12);  // the hands' line turned about X only
    // The rig has no pitch or roll by construction: tracking up is still world up.
    expectNear(r.worldFromTracking().orientation * glm::dvec3(0, 1, 0), {0, 0, 1}, 1e-12);
}

TEST(Gesture, LimitsAndCoincidentHands) {
    const Rig start = rigAt({1, 2, 3}, 0.0, 1.0);
    GestureLimits limits;
    limits.maxScale = 4.0;
    const std::array<glm::dvec3, 2> h0{glm::dvec3(-0.5, 1, 0), glm::dvec3(0.5, 1, 0)};
    const std::array<glm::dvec3, 2> close{glm::dvec3(-0.05, 1, 0), glm::dvec3(0.05, 1, 0)};
    EXPECT_EQ(twoHandGrab(start, h0, close, limits).scale, 4.0);
    // Hands together at the start: translation only.
    const std::array<glm::dvec3, 2> together{glm::dvec3(0, 1, 0), glm::dvec3(0, 1, 0)};
    const Rig r = twoHandGrab(start, together, h0, limits);
    EXPECT_EQ(r.scale, 1.0);
    EXPECT_EQ(r.headingDeg, 0.0);
    EXPECT_TRUE(std::isfinite(r.positionWorld.x));
}

TEST(Gesture, ALongGestureDoesNotDrift) {
    // 100 000 frames of wandering hands, then back to where they started: the rig is the start
    // rig, bit for bit, because every frame derives from the start.
    const Rig start = rigAt({5e6, 5e6, 100.0}, 33.0, 1.5);
    const std::array<glm::dvec3, 2> h0{glm::dvec3(-0.25, 1.1, -0.4), glm::dvec3(0.3, 1.3, -0.35)};
    std::mt19937 rng(3);
    std::normal_distribution<double> step(0.0, 0.01);
    std::array<glm::dvec3, 2> h = h0;
    Rig r = start;
    for (int i = 0; i < 100000; ++i) {
        for (auto& p : h) p += glm::dvec3(step(rng), step(rng), step(rng));
        r = twoHandGrab(start, h0, h);
    }
    EXPECT_TRUE(std::isfinite(r.scale));
    r = twoHandGrab(start, h0, h0);
    EXPECT_EQ(r.positionWorld, start.positionWorld);
    EXPECT_EQ(r.headingDeg, start.headingDeg);
    EXPECT_EQ(r.scale, start.scale);
}

}  // namespace
}  // namespace pcvr::interaction
