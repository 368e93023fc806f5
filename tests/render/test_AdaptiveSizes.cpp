// Adaptive point sizes close a surface near the eye: a plane scanned in lines (points close
// along each line, far across, as a mobile scanner's profiles), seen from a standing user's
// eyes, shows no background inside its silhouette, at full depth of detail and at a budget
// that draws it only in part (a node drawn beside children that are not keeps its own size
// there), with either render method and square or round points.

#include "cloud/io/LasWriter.h"
#include "cloud/store/Spacing.h"
#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"
#include "render/StoreClouds.h"
#include "tests/render/GlTest.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

namespace pcvr::render::test {
namespace {

using AdaptiveSizes = GlTest;

constexpr double kLineGapM = 0.06;           // between scan lines (y)
constexpr double kAlongM = 0.005;            // along a line (x)
constexpr double kSideM = 8.0;               // the plane's extent in x and y
const glm::dvec3 kCorner{5e5, 5.6e6, 40.0};  // georeferenced, as a real scan

/** The plane z = kCorner.z over [0, kSideM]^2 from kCorner, scanned in lines along x. */
cloud::PointChunk linePlane() {
    cloud::PointChunk c;
    c.reset(cloud::kRgb);
    for (double y = 0.0; y <= kSideM + 1e-9; y += kLineGapM)
        for (double x = 0.0; x <= kSideM + 1e-9; x += kAlongM) {
            c.position.push_back(kCorner + glm::dvec3(x, y, 0.0));
            c.rgb.push_back({200, 200, 200});
        }
    return c;
}

std::filesystem::path planeStore() {
    static const std::filesystem::path store = [] {
        const auto dir = pcvr::test::scratchDir("adaptive_plane");
        const auto las = dir / "plane.las";
        cloud::LasWriteOptions options;
        options.offset = kCorner;  // millimetre integers from the corner
        auto writer = cloud::LasWriter::create(las, options);
        EXPECT_TRUE(writer.ok());
        EXPECT_TRUE((*writer)->write(linePlane()).ok());
        EXPECT_TRUE((*writer)->close().ok());
        cloud::BuildOptions build;
        build.nodePoints = 4096;
        const std::filesystem::path inputs[1] = {las};
        EXPECT_TRUE(cloud::buildStore(inputs, dir / "plane.pcvr", build).ok());
        return dir / "plane.pcvr";
    }();
    return store;
}

/** A standing user's eye 1.7 m above the plane's near edge, looking along it, 35 degrees down,
 *  with a headset's wide field of view. */
View standingView() {
    const glm::dvec3 eye = kCorner + glm::dvec3(0.5 * kSideM, 0.3, 1.7);
    const glm::dvec3 at = eye + glm::dvec3(0.0, std::cos(0.61), -std::sin(0.61));
    const glm::dmat4 lookAt = glm::lookAt(eye, at, glm::dvec3(0, 0, 1));
    return makeView(160, 180, Pose{eye, glm::quat_cast(glm::inverse(glm::dmat3(lookAt)))},
                    FovTangents{-1.2, 1.1, 1.3, -1.4});
}

/** Pixels whose centre's ray meets the plane at least `margin` inside its edges within
 *  `nearM` metres of the eye, and of those, how many show the background. The image's outer
 *  two pixels are left out: points are clipped by their centre (GL's rule, which the compute
 *  method follows), so one centred just outside the view does not reach into it. */
struct Holes {
    int inside = 0;
    int background = 0;
};

Holes holesInside(const View& view, const std::vector<float>& depth, double nearM, double margin) {
    Holes h;
    for (int y = 2; y < view.height - 2; ++y)
        for (int x = 2; x < view.width - 2; ++x) {
            const glm::dvec3 far = unprojectPixel(view, {x + 0.5, y + 0.5}, 1.0);
            const glm::dvec3 eye = view.eyeInWorld.position;
            const glm::dvec3 dir = far - eye;
            if (dir.z >= 0.0) continue;
            const double t = (kCorner.z - eye.z) / dir.z;
            const glm::dvec3 hit = eye + t * dir - kCorner;
            if (glm::length(t * dir) > nearM) continue;
            if (hit.x < margin || hit.y < margin || hit.x > kSideM - margin ||
                hit.y > kSideM - margin)
                continue;
            ++h.inside;
            h.background += depth[static_cast<std::size_t>(y) * view.width + x] == 0.0f;
        }
    return h;
}

TEST(ClosingSpacing, IsTheGapBetweenScanLines) {
    // Along x every 5 mm, lines 6 cm apart: the mean spacing (17 mm) would leave the lines
    // apart; the closing spacing is the gap.
    const cloud::PointChunk plane = linePlane();
    std::vector<glm::vec3> offsets;
    for (const glm::dvec3& p : plane.position) offsets.push_back(glm::vec3(p - kCorner));
    Box3d box;
    for (const glm::dvec3& p : plane.position) box.extend(p);
    const double mean = cloud::pointSpacingM(box, static_cast<double>(plane.size()));
    EXPECT_NEAR(mean, std::sqrt(kLineGapM * kAlongM), 0.002);
    EXPECT_NEAR(cloud::closingSpacingM(offsets, mean), kLineGapM, 1e-4);
    // An even grid's closing spacing is its step; a line of points (no neighbour across) and
    // too few points have none.
    std::vector<glm::vec3> grid, line;
    for (int i = 0; i < 100; ++i)
        for (int j = 0; j < 100; ++j) grid.push_back({0.02f * i, 0.02f * j, 0.0f});
    for (int i = 0; i < 1000; ++i) line.push_back({0.01f * i, 0.0f, 0.0f});
    EXPECT_NEAR(cloud::closingSpacingM(grid, 0.02), 0.02, 1e-6);
    EXPECT_EQ(cloud::closingSpacingM(line, 0.01), 0.0);
    EXPECT_EQ(cloud::closingSpacingM(std::span(grid).first(10), 0.02), 0.0);
    EXPECT_EQ(cloud::closingSpacingM(grid, 0.0), 0.0);
}

TEST_F(AdaptiveSizes, APlaneScannedInLinesIsClosedNearTheEye) {
    const View view = standingView();
    const auto total = cloud::Store::open(planeStore()).value()->header().points;
    for (const RenderMethod method : {RenderMethod::Points, RenderMethod::Compute})
        for (const Primitive primitive : {Primitive::Square, Primitive::Round})
            for (const std::uint64_t budget : {total, total / 6}) {
                SCOPED_TRACE(std::string(nameOf(method)) + " " + std::string(nameOf(primitive)) +
                             " budget " + std::to_string(budget));
                StoreCloudsSettings settings;
                settings.budgetPoints = budget;
                settings.adaptiveSpacing = true;
                std::vector<std::unique_ptr<cloud::LodSource>> stores;
                stores.push_back(cloud::Store::open(planeStore()).value());
                auto clouds = StoreClouds::create(std::move(stores), settings);
                ASSERT_TRUE(clouds.ok()) << clouds.error().message();
                RenderSettings rs;
                rs.method = method;
                rs.primitive = primitive;
                rs.pointSize.mode = SizeMode::Adaptive;
                // A disc inscribed in the square of the spacing leaves the corners open.
                rs.pointSize.scale = primitive == Primitive::Round ? 1.5 : 1.0;
                auto renderer = StereoRenderer::create(rs);
                ASSERT_TRUE(renderer.ok()) << renderer.error().message();
                ASSERT_TRUE((*clouds)->render(**renderer, std::span(&view, 1)).ok());
                const std::uint64_t drawn = (*clouds)->selection().points;
                if (budget < total) EXPECT_LT(drawn, total / 2) << "the budget draws it in part";
                const Holes h = holesInside(view, (*renderer)->readDepth(0), 6.0, 0.1);
                ASSERT_GT(h.inside, 5000);
                EXPECT_EQ(h.background, 0) << "of " << h.inside << " pixels inside the plane";
                std::cout << nameOf(method) << " " << nameOf(primitive) << ": " << drawn
                          << " points drawn, " << h.background << " of " << h.inside
                          << " pixels inside the plane within 6 m show the background\n";
            }
}

}  // namespace
}  // namespace pcvr::render::test
