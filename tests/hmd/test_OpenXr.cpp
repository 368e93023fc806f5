#include "hmd/OpenXrHmd.h"
#include "hmd/detail/XrConvert.h"
#include "tests/support/ScopedEnv.h"

#include <gtest/gtest.h>

#include <cstdlib>

namespace pcvr::hmd {
namespace {

TEST(OpenVrConvert, ProjectionRawTopAndBottomAreFlipped) {
    // A Vive's left eye as GetProjectionRaw reports it: top negative, bottom positive.
    const FovTangents f = detail::fovFromOpenVrRaw(-1.396f, 1.246f, -1.466f, 1.472f);
    EXPECT_FLOAT_EQ(static_cast<float>(f.left), -1.396f);
    EXPECT_FLOAT_EQ(static_cast<float>(f.right), 1.246f);
    EXPECT_FLOAT_EQ(static_cast<float>(f.up), 1.466f);
    EXPECT_FLOAT_EQ(static_cast<float>(f.down), -1.472f);
}

#ifdef PCVR_HAVE_OPENXR

TEST(OpenXrConvert, FovAnglesToTangentsAndBack) {
    const XrFovf fov{-0.9f, 0.8f, 0.85f, -0.95f};
    const FovTangents t = detail::fovFromXr(fov);
    EXPECT_NEAR(t.left, std::tan(-0.9), 1e-6);
    EXPECT_NEAR(t.right, std::tan(0.8), 1e-6);
    EXPECT_NEAR(t.up, std::tan(0.85), 1e-6);
    EXPECT_NEAR(t.down, std::tan(-0.95), 1e-6);
    const XrFovf back = detail::fovToXr(t);
    EXPECT_NEAR(back.angleLeft, fov.angleLeft, 1e-6);
    EXPECT_NEAR(back.angleDown, fov.angleDown, 1e-6);
}

TEST(OpenXrConvert, ProjectionMapsTheFovEdgesToClipEdges) {
    const XrFovf fov{-0.9f, 0.8f, 0.85f, -0.95f};
    const glm::mat4 p = detail::projectionFromXr(fov, 0.05);
    const FovTangents t = detail::fovFromXr(fov);
    const auto ndc = [&](double x, double y, double z) {
        const glm::vec4 c = p * glm::vec4(static_cast<float>(x), static_cast<float>(y),
                                          static_cast<float>(z), 1.0f);
        return glm::vec3(c) / c.w;
    };
    const double z = -3.0;
    EXPECT_NEAR(ndc(t.left * -z, 0, z).x, -1.0, 1e-5);
    EXPECT_NEAR(ndc(t.right * -z, 0, z).x, 1.0, 1e-5);
    EXPECT_NEAR(ndc(0, t.up * -z, z).y, 1.0, 1e-5);
    EXPECT_NEAR(ndc(0, t.down * -z, z).y, -1.0, 1e-5);
    EXPECT_NEAR(ndc(0, 0, -0.05).z, 1.0, 1e-5);  // reverse Z: the near plane at depth 1
    EXPECT_LT(ndc(0, 0, -1000.0).z, 1e-3);
}

TEST(OpenXrConvert, PosesKeepQuaternionOrderAndAreRenormalised) {
    XrPosef p;
    p.position = {1.0f, 2.0f, -3.0f};
    const glm::dquat q = glm::angleAxis(0.7, glm::normalize(glm::dvec3(1, 2, 3)));
    // OpenXR stores x, y, z, w; a float quaternion is slightly off unit length.
    p.orientation = {static_cast<float>(q.x) * 1.0001f, static_cast<float>(q.y) * 1.0001f,
                     static_cast<float>(q.z) * 1.0001f, static_cast<float>(q.w) * 1.0001f};
    const Pose pose = detail::poseFromXr(p);
    EXPECT_EQ(pose.position, glm::dvec3(1, 2, -3));
    EXPECT_NEAR(glm::length(pose.orientation), 1.0, 1e-12);
    EXPECT_NEAR(std::abs(glm::dot(pose.orientation, q)), 1.0, 1e-6);
    const XrPosef back = detail::poseToXr(pose);
    EXPECT_NEAR(back.orientation.w, q.w, 1e-6);
    EXPECT_NEAR(back.orientation.x, q.x, 1e-6);
    EXPECT_EQ(back.position.z, -3.0f);

    XrSpaceLocation loc{XR_TYPE_SPACE_LOCATION};
    loc.pose = p;
    TrackedPose last;
    last.pose = Pose{glm::dvec3(7, 8, 9), glm::angleAxis(0.2, glm::dvec3(0, 1, 0))};
    last.valid = true;
    // Orientation only (position lost): the new orientation, the last position, invalid.
    loc.locationFlags = XR_SPACE_LOCATION_ORIENTATION_VALID_BIT;
    TrackedPose t = detail::trackedFromXr(loc, last);
    EXPECT_FALSE(t.valid);
    EXPECT_EQ(t.pose.position, glm::dvec3(7, 8, 9));
    EXPECT_NEAR(std::abs(glm::dot(t.pose.orientation, q)), 1.0, 1e-6);
    // Nothing valid: the last pose, whatever the runtime wrote.
    loc.locationFlags = 0;
    loc.pose.position = {NAN, NAN, NAN};
    t = detail::trackedFromXr(loc, last);
    EXPECT_FALSE(t.valid);
    EXPECT_EQ(t.pose.position, last.pose.position);
    EXPECT_EQ(t.pose.orientation, last.pose.orientation);
    // Both valid.
    loc.pose = p;
    loc.locationFlags =
        XR_SPACE_LOCATION_ORIENTATION_VALID_BIT | XR_SPACE_LOCATION_POSITION_VALID_BIT;
    t = detail::trackedFromXr(loc, last);
    EXPECT_TRUE(t.valid);
    EXPECT_EQ(t.pose.position, glm::dvec3(1, 2, -3));
}

TEST(OpenXrConvert, VisibilityMaskBecomesAHiddenAreaMeshInTheViewport) {
    const XrFovf fov{-0.9f, 0.8f, 0.85f, -0.95f};
    const FovTangents t = detail::fovFromXr(fov);
    const std::vector<XrVector2f> vertices = {
        {static_cast<float>(t.left), static_cast<float>(t.down)},
        {static_cast<float>(t.right), static_cast<float>(t.down)},
        {static_cast<float>(t.left), static_cast<float>(t.up)},
        {0.0f, 0.0f}};
    const std::vector<std::uint32_t> indices = {0, 1, 2, 0, 3, 1};
    auto mesh = detail::hiddenAreaFromXrMask(vertices, indices, fov);
    ASSERT_TRUE(mesh.ok()) << mesh.error().message();
    ASSERT_EQ(mesh->vertices.size(), 6u);
    EXPECT_NEAR(mesh->vertices[0].x, 0.0f, 1e-6f);
    EXPECT_NEAR(mesh->vertices[0].y, 0.0f, 1e-6f);
    EXPECT_NEAR(mesh->vertices[1].x, 1.0f, 1e-6f);
    EXPECT_NEAR(mesh->vertices[2].y, 1.0f, 1e-6f);
    // The optical axis lands where tangent 0 is in this asymmetric viewport.
    EXPECT_NEAR(mesh->vertices[4].x, -t.left / (t.right - t.left), 1e-6);
    EXPECT_NEAR(mesh->vertices[4].y, -t.down / (t.up - t.down), 1e-6);
    EXPECT_NEAR(hiddenAreaFraction(*mesh), 0.5 + 0.5 * (-t.down / (t.up - t.down)), 1e-5);

    const std::vector<std::uint32_t> past = {0, 1, 7};
    EXPECT_NE(
        detail::hiddenAreaFromXrMask(vertices, past, fov).error().message().find("index 2 is 7"),
        std::string::npos);
    const std::vector<std::uint32_t> partial = {0, 1};
    EXPECT_FALSE(detail::hiddenAreaFromXrMask(vertices, partial, fov).ok());
}

#endif

TEST(OpenXrHmd, WithoutARuntimeSaysWhatToInstallAndExitsWithThree) {
    test::ScopedEnv missing("XR_RUNTIME_JSON", "/nonexistent/pcvr-test/openxr_runtime.json");
    auto hmd = createOpenXrHmd(nullptr);
    const Status probe = probeOpenXrRuntime();
    ASSERT_FALSE(probe.ok());
    EXPECT_EQ(probe.error().kind, ErrorKind::MissingRuntime);
    ASSERT_FALSE(hmd.ok());
    EXPECT_EQ(hmd.error().kind, ErrorKind::MissingRuntime);
    EXPECT_EQ(hmd.error().exitCode(), 3);
    const std::string m = hmd.error().message();
#ifdef PCVR_HAVE_OPENXR
    EXPECT_NE(m.find("XR_RUNTIME_JSON is '/nonexistent/pcvr-test/openxr_runtime.json'"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("monado"), std::string::npos) << m;
#else
    EXPECT_NE(m.find("OpenXR"), std::string::npos) << m;
#endif
}

}  // namespace
}  // namespace pcvr::hmd
