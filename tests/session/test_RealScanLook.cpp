// Real scans look right from the first frame: a laser-only scan with 12-bit intensities (what
// most national lidar ships) is drawn through the range its intensities hold, not 0..65535,
// and a store colours the same points the same as the file it was built from.

#include "app/session/Session.h"

#include "cloud/io/Reader.h"
#include "cloud/scan/SyntheticScan.h"
#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"
#include "hmd/HmdFactory.h"
#include "hmd/Script.h"
#include "render/ChunkPool.h"
#include "render/detail/PointPacking.h"
#include "tests/render/GlTest.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

namespace pcvr::session {
namespace {

using render::test::GlTest;
class RealScanLook : public GlTest {};

/** An aerial city of laser points only, intensities 0..4095, written once per test binary. */
std::filesystem::path twelveBitScan() {
    static const std::filesystem::path las = [] {
        const auto path = test::scratchDir("look_12bit") / "aerial12.las";
        cloud::ScanOptions scan;
        scan.kind = cloud::ScanKind::Aerial;
        scan.points = 120'000;
        scan.seed = 3;
        scan.origin = {500000.0, 5700000.0, 100.0};
        scan.intensityBits = 12;
        scan.rgb = false;
        EXPECT_TRUE(cloud::writeSyntheticScan(scan, path).ok());
        return path;
    }();
    return las;
}

/** Luma (0..255) of the pixels a frame covered. */
std::vector<double> coveredLuma(const render::StereoRenderer& renderer) {
    const render::Image colour = renderer.readColor(0);
    const std::vector<float> depth = renderer.readDepth(0);
    std::vector<double> luma;
    for (int y = 0; y < colour.height; ++y)
        for (int x = 0; x < colour.width; ++x)
            if (depth[static_cast<std::size_t>(y) * colour.width + x] > 0.0f)
                luma.push_back(0.2126 * colour.at(x, y, 0) + 0.7152 * colour.at(x, y, 1) +
                               0.0722 * colour.at(x, y, 2));
    return luma;
}

/** The first frame of a scene of the scan, at a small eye, seen from the default start. */
std::vector<double> firstFrameLuma(const render::ColorSettings& color) {
    Scene scene;
    scene.file = "test";
    scene.clouds = {twelveBitScan()};
    scene.resolutionScale = 0.2;
    scene.render.color = color;
    auto trace = hmd::parseScriptText("start 0 1.7 0\nhold 0.05 s\n", "look.pcvrscript", 90.0);
    EXPECT_TRUE(trace.ok());
    hmd::HmdRequest request;
    request.spec = hmd::HmdSpec{hmd::HmdKind::Simulated, "look.pcvrscript"};
    request.trace = std::move(*trace);
    request.frameLimit = 1;
    auto hmd = hmd::createHmd(request);
    EXPECT_TRUE(hmd.ok());
    auto session = Session::create(scene, **hmd, SessionOptions{});
    EXPECT_TRUE(session.ok()) << session.error().message();
    if (!session) return {};
    std::vector<double> luma;
    const auto frames = (*session)->run([&](const hmd::FrameInput&, const FrameResult&) {
        luma = coveredLuma((*session)->renderer());
        return Status(Ok{});
    });
    EXPECT_TRUE(frames.ok());
    return luma;
}

struct Spread {
    double mean = 0.0;
    double p10 = 0.0;
    double p90 = 0.0;
};

Spread spreadOf(std::vector<double> v) {
    Spread s;
    if (v.empty()) return s;
    for (double x : v) s.mean += x / static_cast<double>(v.size());
    std::sort(v.begin(), v.end());
    s.p10 = v[v.size() / 10];
    s.p90 = v[v.size() * 9 / 10];
    return s;
}

TEST_F(RealScanLook, TwelveBitIntensitiesAreBrightWithASpread) {
    // The default colour: auto, which takes intensity for a scan without colour.
    const std::vector<double> luma = firstFrameLuma({});
    ASSERT_GT(luma.size(), 2000u) << "the scan fills part of the view";
    const Spread s = spreadOf(luma);
    EXPECT_GT(s.mean, 60.0);
    EXPECT_GT(s.p90 - s.p10, 60.0) << "greys across the range, not one flat tone";

    // A range fixed by hand is used as given: the scanner's full 12 bits, and 0..65535, which
    // is what drew such scans almost black.
    render::ColorSettings fixed;
    fixed.intensityRange = std::array<double, 2>{0.0, 4095.0};
    const Spread twelve = spreadOf(firstFrameLuma(fixed));
    EXPECT_GT(twelve.mean, 30.0);
    EXPECT_GT(twelve.p90 - twelve.p10, 20.0);
    EXPECT_LT(twelve.mean, s.mean);
    fixed.intensityRange = std::array<double, 2>{0.0, 65535.0};
    EXPECT_LT(spreadOf(firstFrameLuma(fixed)).mean, 10.0);
    // A gamma above 1 brightens the middle greys.
    render::ColorSettings bright;
    bright.intensityGamma = 2.0;
    EXPECT_GT(spreadOf(firstFrameLuma(bright)).mean, s.mean + 10.0);
}

TEST_F(RealScanLook, AStoreColoursThePointsLikeItsFile) {
    const std::filesystem::path las = twelveBitScan();
    const auto store = las.parent_path() / "aerial12.pcvr";
    cloud::BuildOptions build;
    build.nodePoints = 4096;
    const std::filesystem::path inputs[1] = {las};
    ASSERT_TRUE(cloud::buildStore(inputs, store, build).ok());
    auto opened = cloud::Store::open(store);
    ASSERT_TRUE(opened.ok());
    const cloud::Store& s = **opened;
    auto all = cloud::readAll(las, 1'000'000);
    ASSERT_TRUE(all.ok());
    auto root = s.readNode(0);
    ASSERT_TRUE(root.ok());
    for (const render::ColorMode mode : {render::ColorMode::Auto, render::ColorMode::Elevation}) {
        SCOPED_TRACE(render::nameOf(mode));
        render::ColorSettings color;
        color.mode = mode;
        // The file's colours by position on its millimetre grid; the store keeps positions to
        // well under half a millimetre here.
        const render::detail::PackedCloud plain = render::detail::packPoints(*all, 0, color);
        using Key = std::tuple<long long, long long, long long>;
        const auto keyOf = [](const glm::dvec3& p) {
            return Key{std::llround(p.x * 1000.0), std::llround(p.y * 1000.0),
                       std::llround(p.z * 1000.0)};
        };
        std::multimap<Key, std::array<std::uint8_t, 4>> byPosition;
        for (std::size_t i = 0; i < all->size(); ++i)
            byPosition.emplace(keyOf(all->position[i]), plain.points[i].rgba);
        const render::NodeColoring coloring = render::coloringFor(s.header(), *root, color);
        std::size_t checked = 0;
        for (std::uint32_t n = 0; n < s.nodes().size(); ++n) {
            auto node = s.readNode(n);
            ASSERT_TRUE(node.ok());
            std::vector<render::detail::PackedPoint> packed(node->size());
            render::packNode(*node, coloring, packed.data());
            for (std::size_t i = 0; i < node->size(); ++i) {
                const auto [first, last] = byPosition.equal_range(keyOf(node->position(i)));
                ASSERT_NE(first, last) << "node " << n << " point " << i;
                // Intensity: the same grey. Heights: the store's z is within a float offset of
                // the file's, so the ramp may round one step apart.
                const int allowed = mode == render::ColorMode::Elevation ? 1 : 0;
                bool same = false;
                for (auto it = first; it != last; ++it) {
                    int worst = 0;
                    for (int c = 0; c < 4; ++c)
                        worst = std::max(worst, std::abs(it->second[c] - packed[i].rgba[c]));
                    same = same || worst <= allowed;
                }
                ASSERT_TRUE(same) << "node " << n << " point " << i;
                ++checked;
            }
        }
        EXPECT_EQ(checked, all->size());
    }
}

}  // namespace
}  // namespace pcvr::session
