#include "core/Math.h"
#include "core/RayBox.h"
#include "core/Result.h"

#include <gtest/gtest.h>

namespace pcvr {
namespace {

TEST(Pose, InverseUndoesTransform) {
    Pose p{{5e6, -3.0, 12.5}, glm::normalize(glm::dquat(0.9, 0.1, -0.3, 0.2))};
    const glm::dvec3 x{1.0, 2.0, 3.0};
    const glm::dvec3 back = p.inverse().transformPoint(p.transformPoint(x));
    EXPECT_NEAR(back.x, x.x, 1e-9);
    EXPECT_NEAR(back.y, x.y, 1e-9);
    EXPECT_NEAR(back.z, x.z, 1e-9);
}

TEST(Pose, MatrixMatchesTransformPoint) {
    Pose p{{1.0, 2.0, 3.0}, glm::angleAxis(0.7, glm::normalize(glm::dvec3(1, 1, 0)))};
    const glm::dvec3 x{-4.0, 0.5, 2.0};
    const glm::dvec3 viaMatrix = glm::dvec3(p.matrix() * glm::dvec4(x, 1.0));
    const glm::dvec3 direct = p.transformPoint(x);
    EXPECT_NEAR(glm::distance(viaMatrix, direct), 0.0, 1e-12);
}

TEST(Box3d, EmptyUntilExtended) {
    Box3d b;
    EXPECT_TRUE(b.empty());
    EXPECT_EQ(b.size(), glm::dvec3(0.0));
    b.extend(glm::dvec3(1, 2, 3));
    EXPECT_FALSE(b.empty());
    EXPECT_TRUE(b.contains(glm::dvec3(1, 2, 3)));
    EXPECT_FALSE(b.contains(glm::dvec3(1, 2, 3.0001)));
}

TEST(Projection, ReverseZMapsNearToOneAndFarTowardZero) {
    const FovTangents fov{-1.0, 1.0, 1.0, -1.0};
    const glm::mat4 m = reverseZProjection(fov, 0.05);
    const glm::vec4 nearClip = m * glm::vec4(0, 0, -0.05f, 1);
    EXPECT_NEAR(nearClip.z / nearClip.w, 1.0, 1e-6);
    const glm::vec4 farClip = m * glm::vec4(0, 0, -1e6f, 1);
    EXPECT_GT(farClip.z / farClip.w, 0.0);
    EXPECT_LT(farClip.z / farClip.w, 1e-6);
}

TEST(Projection, AsymmetricTangentsMapEdgesToNdcEdges) {
    const FovTangents fov{-1.2, 0.8, 1.1, -0.9};
    const glm::mat4 m = reverseZProjection(fov, 0.05);
    const glm::vec4 left = m * glm::vec4(-1.2f * 2.0f, 0, -2.0f, 1);
    const glm::vec4 top = m * glm::vec4(0, 1.1f * 3.0f, -3.0f, 1);
    EXPECT_NEAR(left.x / left.w, -1.0, 1e-6);
    EXPECT_NEAR(top.y / top.w, 1.0, 1e-6);
}

TEST(Error, MessageJoinsFileWhereWhat) {
    const Error e = badInputAt("a.las", 227, "truncated header");
    EXPECT_EQ(e.message(), "a.las: byte 227: truncated header");
    EXPECT_EQ(e.exitCode(), 2);
    EXPECT_EQ((Error{ErrorKind::MissingRuntime, "", "", "no GL 4.5"}).message(), "no GL 4.5");
}

}  // namespace
}  // namespace pcvr

#include "core/Rig.h"

namespace pcvr {
namespace {

TEST(Rig, TrackingUpIsWorldUpAndForwardFollowsHeading) {
    Rig rig{{5e6, 1e6, 100.0}, 0.0, 1.0};
    const glm::dvec3 up = rig.worldPoint({0, 1, 0}) - rig.positionWorld;
    EXPECT_NEAR(glm::distance(up, glm::dvec3(0, 0, 1)), 0.0, 1e-9);
    const glm::dvec3 fwd = rig.worldPoint({0, 0, -1}) - rig.positionWorld;
    EXPECT_NEAR(glm::distance(fwd, glm::dvec3(0, 1, 0)), 0.0, 1e-9);
    rig.headingDeg = 90.0;  // counter-clockwise: forward turns from north to west
    const glm::dvec3 west = rig.worldPoint({0, 0, -1}) - rig.positionWorld;
    EXPECT_NEAR(glm::distance(west, glm::dvec3(-1, 0, 0)), 0.0, 1e-9);
    rig.scale = 10.0;
    EXPECT_NEAR(glm::length(rig.worldPoint({0, 0, -1}) - rig.positionWorld), 10.0, 1e-9);
}

}  // namespace
}  // namespace pcvr

namespace pcvr {
namespace {

TEST(RayBox, EntersAtTheNearFaceFromOutsideAndAtZeroFromInside) {
    Box3d box;
    box.extend(glm::dvec3(-1.0, -1.0, -1.0));
    box.extend(glm::dvec3(1.0, 1.0, 1.0));
    EXPECT_DOUBLE_EQ(*rayBoxEntry(Ray{{-5, 0, 0}, {1, 0, 0}}, box, 100.0), 4.0);
    EXPECT_DOUBLE_EQ(*rayBoxEntry(Ray{{0, 0, 0}, {0, 0, 1}}, box, 100.0), 0.0);
    EXPECT_FALSE(rayBoxEntry(Ray{{-5, 0, 0}, {1, 0, 0}}, box, 3.9));     // beyond maxT
    EXPECT_FALSE(rayBoxEntry(Ray{{-5, 0, 0}, {-1, 0, 0}}, box, 100.0));  // behind
    EXPECT_FALSE(rayBoxEntry(Ray{{-5, 2, 0}, {1, 0, 0}}, box, 100.0));   // parallel, outside
}

}  // namespace
}  // namespace pcvr
