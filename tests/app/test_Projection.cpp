// A replayed frame of a real scan against projections computed here, independently of the
// renderer: every point of 1.2-with-color.las is projected from the eye pose of poses.csv with the
// Vive's left-eye tangents, rasterised as a 3 px square with the nearest point winning, and the
// image pcvr wrote must light the same pixels in the points' own colours.

#include "cloud/io/Reader.h"
#include "render/Image.h"
#include "tests/app/RunPcvr.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>
#include <glm/gtc/quaternion.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

namespace pcvr::test {
namespace {

std::vector<double> row(const std::filesystem::path& csv, std::size_t index) {
    std::ifstream in(csv);
    std::string line;
    for (std::size_t i = 0; i <= index && std::getline(in, line); ++i) {
    }
    std::vector<double> out;
    std::stringstream s(line);
    for (std::string c; std::getline(s, c, ',');) out.push_back(std::stod(c));
    return out;
}

TEST(CliReplay, PointsLandWhereTheyProjectInTheirColours) {
    const auto dir = scratchDir("cli_projection");
    const auto las = sharedData("las/1.2-with-color.las");
    const auto scene = writeAutzenScene(dir, "scene.json", las);  // points 3 px, Vive
    const RunResult r = runPcvr({"replay", scene.string(), "--trace", writeShortTrace(dir).string(),
                                 "--out", (dir / "out").string(), "--frames", "1"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    auto image = render::readImage(dir / "out/frames/000000_left.png");
    ASSERT_TRUE(image.ok()) << image.error().message();

    // The head's world pose as replayed (frame,t_ns,x,y,z,qw,qx,qy,qz,...); the left eye sits half
    // the default IPD (0.064 m) to the head's left; Vive left-eye tangents and resolution.
    const std::vector<double> pose = row(dir / "out/poses.csv", 1);
    ASSERT_GE(pose.size(), 9u);
    const glm::dvec3 head(pose[2], pose[3], pose[4]);
    const glm::dquat q(pose[5], pose[6], pose[7], pose[8]);
    const glm::dvec3 eye = head + q * glm::dvec3(-0.032, 0.0, 0.0);
    const double left = -1.396, right = 1.246, up = 1.466, down = -1.472;
    const int w = 1080, h = 1200;
    ASSERT_EQ(image->width, w);
    ASSERT_EQ(image->height, h);

    auto info = cloud::scanCloud(las);
    auto points = cloud::readAll(las, 1u << 20);
    ASSERT_TRUE(info.ok() && points.ok());
    const double colourMax = info->colorDepth == 16 ? 65535.0 : 255.0;

    // Expected image: the nearest point's colour on each pixel whose centre lies in its square.
    std::vector<double> nearest(static_cast<std::size_t>(w) * h, INFINITY);
    std::vector<glm::ivec3> expected(nearest.size(), glm::ivec3(-1));
    std::size_t inView = 0;
    for (std::size_t i = 0; i < points->size(); ++i) {
        const glm::dvec3 p = glm::inverse(q) * (points->position[i] - eye);  // eye: -Z forward
        const double depth = -p.z;
        if (depth < 0.05) continue;
        const double tx = p.x / depth, ty = p.y / depth;
        if (tx < left || tx > right || ty < down || ty > up) continue;
        ++inView;
        const double x = (tx - left) / (right - left) * w;
        const double yUp = (ty - down) / (up - down) * h;  // GL window y, bottom up
        const glm::ivec3 colour(glm::round(glm::dvec3(points->rgb[i]) * (255.0 / colourMax)));
        for (int py = static_cast<int>(std::floor(yUp - 2)); py <= yUp + 2; ++py)
            for (int px = static_cast<int>(std::floor(x - 2)); px <= x + 2; ++px) {
                if (px < 0 || py < 0 || px >= w || py >= h) continue;
                if (std::abs(px + 0.5 - x) >= 1.5 || std::abs(py + 0.5 - yUp) >= 1.5) continue;
                const std::size_t k = static_cast<std::size_t>(h - 1 - py) * w + px;
                if (depth < nearest[k]) {
                    nearest[k] = depth;
                    expected[k] = colour;
                }
            }
    }
    ASSERT_GT(inView, 500u) << "the view must hold most of the scan";

    std::size_t wantLit = 0, lit = 0, both = 0, stray = 0, sameColour = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t k = static_cast<std::size_t>(y) * w + x;
            const glm::ivec3 got(image->at(x, y, 0), image->at(x, y, 1), image->at(x, y, 2));
            const bool isLit = got != glm::ivec3(0);
            const bool want = expected[k].x >= 0;
            wantLit += want;
            lit += isLit;
            if (isLit && !want) ++stray;
            if (isLit && want) {
                ++both;
                const glm::ivec3 d = glm::abs(got - expected[k]);
                if (std::max({d.x, d.y, d.z}) <= 1) ++sameColour;
            }
        }
    // Pixels on a square's edge may round either way, and a dark point colour is not "lit":
    // within 2 % of the pixels; the colours are the points' own.
    EXPECT_GT(wantLit, 2000u);
    EXPECT_GE(both, wantLit * 98 / 100) << both << " of " << wantLit << " expected pixels lit";
    EXPECT_LE(stray, lit * 2 / 100) << stray << " of " << lit << " lit pixels where no point lands";
    EXPECT_GE(sameColour, both * 97 / 100)
        << sameColour << " of " << both << " in the point's colour";
}

}  // namespace
}  // namespace pcvr::test
