// The "meshes" pass: a crafted box and a plane of points crossing it occlude each other
// pixel-exactly in both eyes, with either render method, single-pass stereo and the hidden-area
// mask, near the origin and at 5e6 m; glTF and OBJ of one box give the same frame; a textured
// quad shows its texture; effects see the mesh's depth; translucent meshes blend over the points;
// far chunks draw coarser levels.

#include "mesh/Model.h"
#include "render/StereoRenderer.h"
#include "tests/render/GlTest.h"
#include "tests/support/MeshFiles.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <array>
#include <cstring>

namespace pcvr::render::test {
namespace {

using MeshPass = GlTest;

constexpr int kWidth = 96;
constexpr int kHeight = 80;

/** Both eyes 6.4 cm apart at base, looking down -z. */
std::array<View, 2> eyes(const glm::dvec3& base) {
    const FovTangents fov{-0.6, 0.6, 0.5, -0.5};
    std::array<View, 2> v;
    for (int e = 0; e < 2; ++e) {
        Pose pose;
        pose.position = base + glm::dvec3(e == 0 ? -0.032 : 0.032, 0.0, 0.0);
        v[e] = makeView(kWidth, kHeight, pose, fov);
    }
    return v;
}

/** A box 1.2 m wide, 1 m deep, 4 to 5 m ahead, about base. */
std::shared_ptr<const mesh::Model> loadBox(const std::string& file) {
    const auto dir = pcvr::test::scratchDir("mesh_pass_box");
    const std::filesystem::path path = dir / file;
    const pcvr::test::TriangleMesh box = pcvr::test::boxMesh({-0.6, -0.6, -5.0}, {0.6, 0.6, -4.0});
    const pcvr::test::MeshMaterial material{glm::vec4(0.2f, 0.8f, 0.3f, 1.0f), ""};
    if (path.extension() == ".obj")
        pcvr::test::writeObj(path, box, material);
    else
        pcvr::test::writeGltf(path, box, material);
    auto m = mesh::loadModel(path);
    EXPECT_TRUE(m.ok()) << m.error().message();
    return m.ok() ? std::make_shared<const mesh::Model>(std::move(m).value()) : nullptr;
}

/** A plane of red points crossing the box: z = -4.5 + 1.5 x, so that it is in front of the
 *  box's front face (z = -4) for x > 1/3 and behind it, hidden, for x < 1/3. */
cloud::PointChunk crossingPlane(const glm::dvec3& base) {
    std::vector<glm::dvec3> p;
    for (int i = 0; i <= 120; ++i)
        for (int j = 0; j <= 100; ++j) {
            const double x = -1.2 + 0.02 * i, y = -1.0 + 0.02 * j;
            p.push_back(base + glm::dvec3(x, y, -4.5 + 1.5 * x));
        }
    return solidCloud(p, {220, 20, 20});
}

struct Frame {
    Image color[2];
    std::vector<float> depth[2];
};

Frame read(StereoRenderer& r) {
    Frame f;
    for (int e = 0; e < 2; ++e) {
        f.color[e] = r.readColor(e);
        f.depth[e] = r.readDepth(e);
    }
    return f;
}

bool samePixel(const Image& a, const Image& b, std::size_t i) {
    return std::memcmp(&a.pixels[4 * i], &b.pixels[4 * i], 4) == 0;
}

/** Points alone, points and mesh, mesh alone from one renderer: in every pixel of both eyes the
 *  combined frame is exactly the nearer of the two (reverse-Z: the larger depth), and each
 *  hides the other somewhere. */
void expectMutualOcclusion(RenderSettings settings, const glm::dvec3& base,
                           const std::vector<glm::vec2>& mask = {}) {
    settings.syncGpuTimes = true;
    auto created = StereoRenderer::create(settings);
    ASSERT_TRUE(created.ok()) << created.error().message();
    StereoRenderer& r = **created;
    if (!mask.empty()) {
        r.setHiddenArea(0, mask);
        r.setHiddenArea(1, mask);
    }
    const std::array<View, 2> views = eyes(base);
    const CloudId cloud = r.addCloud(crossingPlane(base), 8);
    r.render(views);
    const Frame points = read(r);
    mesh::Placement at;
    at.origin = base;
    auto model = loadBox("box.glb");
    ASSERT_TRUE(model);
    ASSERT_TRUE(r.addMesh(model, at).ok());
    const FrameTimes times = r.render(views);
    EXPECT_EQ(times.trianglesDrawn, 2u * 12u);
    const Frame both = read(r);
    r.removeCloud(cloud);
    r.render(views);
    const Frame meshOnly = read(r);
    for (int e = 0; e < 2; ++e) {
        int pointsInFront = 0, meshInFront = 0, masked = 0;
        ASSERT_EQ(both.depth[e].size(), std::size_t{kWidth} * kHeight);
        for (std::size_t i = 0; i < both.depth[e].size(); ++i) {
            const float p = points.depth[e][i], m = meshOnly.depth[e][i];
            const Frame& nearer = p >= m ? points : meshOnly;
            ASSERT_EQ(both.depth[e][i], std::max(p, m)) << "eye " << e << " pixel " << i;
            ASSERT_TRUE(samePixel(both.color[e], nearer.color[e], i))
                << "eye " << e << " pixel " << i << " (points depth " << p << ", mesh " << m << ")";
            if (p == 1.0f && m == 1.0f)
                ++masked;
            else if (p > m && m > 0.0f)
                ++pointsInFront;
            else if (m > p && p > 0.0f)
                ++meshInFront;
        }
        EXPECT_GT(pointsInFront, 100) << "eye " << e;
        EXPECT_GT(meshInFront, 300) << "eye " << e;
        if (!mask.empty()) EXPECT_GT(masked, kWidth * kHeight / 8) << "eye " << e;
    }
}

TEST_F(MeshPass, BoxAndPointsOccludeEachOtherInBothEyesWithGlPoints) {
    RenderSettings s;
    s.pointSize.px = 3.0f;
    expectMutualOcclusion(s, glm::dvec3(0.0));
}

TEST_F(MeshPass, BoxAndPointsOccludeEachOtherInBothEyesWithTheComputeMethod) {
    RenderSettings s;
    s.method = RenderMethod::Compute;
    s.pointSize.px = 3.0f;
    expectMutualOcclusion(s, glm::dvec3(0.0));
    s.computeQuality = ComputeQuality::High;
    expectMutualOcclusion(s, glm::dvec3(0.0));
}

TEST_F(MeshPass, OcclusionHoldsAtFiveMillionMetres) {
    const glm::dvec3 far(5e6, 4e6, 300.0);
    RenderSettings s;
    s.pointSize.px = 3.0f;
    expectMutualOcclusion(s, far);
    s.method = RenderMethod::Compute;
    expectMutualOcclusion(s, far);
}

TEST_F(MeshPass, OcclusionHoldsWithSinglePassStereoAndTheHiddenAreaMask) {
    // The left third of each eye masked (normalised viewport coordinates).
    const std::vector<glm::vec2> mask = {{0, 0}, {0.33f, 0}, {0.33f, 1},
                                         {0, 0}, {0.33f, 1}, {0, 1}};
    RenderSettings s;
    s.pointSize.px = 3.0f;
    s.hiddenArea = true;
    s.stereo = StereoMode::SinglePass;
    expectMutualOcclusion(s, glm::dvec3(0.0), mask);
    s.stereo = StereoMode::TwoPass;
    s.method = RenderMethod::Compute;
    expectMutualOcclusion(s, glm::dvec3(0.0), mask);
}

TEST_F(MeshPass, TheBoxAtFiveMillionMetresLooksAsItDoesAtTheOrigin) {
    std::vector<Frame> frames;
    for (const glm::dvec3 base : {glm::dvec3(0.0), glm::dvec3(5e6, 4e6, 300.0)}) {
        RenderSettings s;
        s.syncGpuTimes = true;
        auto r = StereoRenderer::create(s);
        ASSERT_TRUE(r.ok());
        mesh::Placement at;
        at.origin = base;
        ASSERT_TRUE((*r)->addMesh(loadBox("box.glb"), at).ok());
        (*r)->render(eyes(base));
        frames.push_back(read(**r));
    }
    for (int e = 0; e < 2; ++e) {
        int differ = 0;
        for (std::size_t i = 0; i < frames[0].depth[e].size(); ++i)
            differ += !samePixel(frames[0].color[e], frames[1].color[e], i);
        EXPECT_EQ(differ, 0) << "eye " << e;
    }
}

TEST_F(MeshPass, MsaaSmoothsTheBoxEdges) {
    RenderSettings s;
    s.msaa = 4;
    s.syncGpuTimes = true;
    auto r = StereoRenderer::create(s);
    ASSERT_TRUE(r.ok());
    ASSERT_TRUE((*r)->addMesh(loadBox("box.gltf"), {}).ok());
    (*r)->render(eyes(glm::dvec3(0.0)));
    EXPECT_EQ((*r)->passNames(),
              (std::vector<std::string>{"clear", "points", "meshes", "resolve"}));
    const Image image = (*r)->readColor(0);
    // Pixels on the box's silhouette are partly covered: neither background nor box green.
    int partial = 0;
    const auto green = image.at(kWidth / 2, kHeight / 2, 1);
    for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x) {
            const int g = image.at(x, y, 1);
            if (g > 5 && g < green - 5) ++partial;
        }
    EXPECT_GT(partial, 40);
}

TEST_F(MeshPass, GltfAndObjOfOneBoxGiveTheSameFrame) {
    std::vector<Frame> frames;
    for (const char* file : {"same.gltf", "same.obj"}) {
        RenderSettings s;
        s.syncGpuTimes = true;
        auto r = StereoRenderer::create(s);
        ASSERT_TRUE(r.ok());
        mesh::Placement at;
        at.rotationDeg = {0, 0, 20};
        ASSERT_TRUE((*r)->addMesh(loadBox(file), at).ok());
        (*r)->render(eyes(glm::dvec3(0.3, 0.0, 0.5)));
        frames.push_back(read(**r));
    }
    for (int e = 0; e < 2; ++e) {
        EXPECT_EQ(frames[0].color[e].pixels, frames[1].color[e].pixels) << "eye " << e;
        EXPECT_EQ(frames[0].depth[e], frames[1].depth[e]) << "eye " << e;
    }
}

TEST_F(MeshPass, ATexturedQuadShowsItsTexture) {
    const auto dir = pcvr::test::scratchDir("mesh_pass_texture");
    // 2 x 2 texels: red, green (top row), blue, white.
    const std::vector<std::uint8_t> rgba = {255, 0, 0,   255, 0,   255, 0,   255,
                                            0,   0, 255, 255, 255, 255, 255, 255};
    pcvr::test::writePng(dir / "quad.png", 2, 2, rgba);
    const pcvr::test::TriangleMesh quad = pcvr::test::wallMesh(0.0, -1.0, 1.0, -1.0, 1.0);
    for (const char* file : {"quad.gltf", "quad.obj"}) {
        if (std::string(file).ends_with(".obj"))
            pcvr::test::writeObj(dir / file, quad, {glm::vec4(1.0f), "quad.png"});
        else
            pcvr::test::writeGltf(dir / file, quad, {glm::vec4(1.0f), "quad.png"});
        auto m = mesh::loadModel(dir / file);
        ASSERT_TRUE(m.ok()) << m.error().message();
        RenderSettings s;
        s.syncGpuTimes = true;
        auto r = StereoRenderer::create(s);
        ASSERT_TRUE(r.ok());
        mesh::Placement at;
        at.origin = {0.0, 0.0, -3.0};
        // wallMesh faces -x, u to its right (-y), up +z: turned 90 about y, then 90 about z, it
        // faces the eye (+z) with u along +x and up +y.
        at.rotationDeg = {0.0, 90.0, 90.0};
        ASSERT_TRUE((*r)->addMesh(std::make_shared<const mesh::Model>(std::move(*m)), at).ok());
        View view = makeView(64, 64, Pose{}, FovTangents{-0.5, 0.5, 0.5, -0.5});
        (*r)->render(std::span(&view, 1));
        const Image image = (*r)->readColor(0);
        // The quad is 2 m wide at 3 m: it fills the view's middle 2/3. Quarter points of it:
        const auto at_ = [&](int x, int y) {
            return glm::ivec3(image.at(x, y, 0), image.at(x, y, 1), image.at(x, y, 2));
        };
        const glm::ivec3 topLeft = at_(22, 22), topRight = at_(42, 22), bottomLeft = at_(22, 42),
                         bottomRight = at_(42, 42);
        EXPECT_GT(topLeft.r, 200) << file;
        EXPECT_LT(topLeft.g, 30) << file;
        EXPECT_GT(topRight.g, 200) << file;
        EXPECT_LT(topRight.r, 30) << file;
        EXPECT_GT(bottomLeft.b, 200) << file;
        EXPECT_LT(bottomLeft.r, 30) << file;
        EXPECT_GT(bottomRight.r, 200) << file;
        EXPECT_GT(bottomRight.b, 200) << file;
    }
}

/** A wall of red points 8 m ahead, behind the box. */
cloud::PointChunk wallBehind() {
    std::vector<glm::dvec3> wall;
    for (int i = 0; i <= 200; ++i)
        for (int j = 0; j <= 200; ++j) wall.push_back({-3.0 + 0.03 * i, -3.0 + 0.03 * j, -8.0});
    return solidCloud(wall, {220, 20, 20});
}

TEST_F(MeshPass, EffectsSeeTheMeshDepth) {
    // With the box in front, EDL and SSAO darken the points beside its silhouette (they are far
    // behind a near neighbour), which they leave as they are without the box.
    for (const EffectKind kind : {EffectKind::Edl, EffectKind::Ssao}) {
        std::vector<Image> images;
        for (const bool withBox : {false, true}) {
            RenderSettings s;
            s.syncGpuTimes = true;
            s.pointSize.px = 3.0f;
            s.effects = {effectOf(kind)};
            auto r = StereoRenderer::create(s);
            ASSERT_TRUE(r.ok());
            (*r)->addCloud(wallBehind(), 8);
            if (withBox) ASSERT_TRUE((*r)->addMesh(loadBox("box.glb"), {}).ok());
            (*r)->render(eyes(glm::dvec3(0.0)));
            images.push_back((*r)->readColor(0));
        }
        // Points in both frames (the box's pixels are green), darker beside the box.
        int darker = 0;
        for (std::size_t i = 0; i < images[0].pixels.size(); i += 4) {
            const bool point = images[0].pixels[i] > 100 && images[1].pixels[i + 1] < 100;
            darker += point && images[1].pixels[i] + 3 < images[0].pixels[i];
        }
        EXPECT_GT(darker, 20) << nameOf(kind);
    }
}

TEST_F(MeshPass, TranslucentMeshesBlendOverThePointsBehind) {
    RenderSettings s;
    s.syncGpuTimes = true;
    s.pointSize.px = 3.0f;
    auto r = StereoRenderer::create(s);
    ASSERT_TRUE(r.ok());
    (*r)->addCloud(wallBehind(), 8);
    mesh::Placement at;
    at.opacity = 0.5f;
    ASSERT_TRUE((*r)->addMesh(loadBox("box.glb"), at).ok());
    const auto views = eyes(glm::dvec3(0.0));
    (*r)->render(views);
    const Image image = (*r)->readColor(0);
    const std::vector<float> depth = (*r)->readDepth(0);
    const std::size_t centre = std::size_t{kHeight / 2} * kWidth + kWidth / 2;
    // The box is in front, but translucent: red shows through its green, and the depth is the
    // points' (8 m: near / 8).
    EXPECT_GT(image.pixels[4 * centre], 60);
    EXPECT_GT(image.pixels[4 * centre + 1], 60);
    EXPECT_NEAR(depth[centre], 0.05f / 8.0f, 1e-4f);
}

TEST_F(MeshPass, FarChunksDrawCoarserLevels) {
    const auto dir = pcvr::test::scratchDir("mesh_pass_lod");
    pcvr::test::TriangleMesh grid;
    constexpr int kN = 129;
    for (int y = 0; y < kN; ++y)
        for (int x = 0; x < kN; ++x) {
            grid.positions.push_back(
                {x * 0.05, y * 0.05, 0.1 * std::sin(x * 0.4) * std::cos(y * 0.3)});
            grid.normals.push_back({0, 0, 1});
            grid.uvs.push_back({0, 0});
        }
    for (int y = 0; y + 1 < kN; ++y)
        for (int x = 0; x + 1 < kN; ++x) {
            const std::uint32_t a = y * kN + x;
            grid.indices.insert(grid.indices.end(), {a, a + 1, a + kN + 1, a, a + kN + 1, a + kN});
        }
    pcvr::test::writeGltf(dir / "grid.glb", grid);
    auto m = mesh::loadModel(dir / "grid.glb");
    ASSERT_TRUE(m.ok());
    const std::uint64_t full = m->triangles();
    auto model = std::make_shared<const mesh::Model>(std::move(*m));
    RenderSettings s;
    s.syncGpuTimes = true;
    auto r = StereoRenderer::create(s);
    ASSERT_TRUE(r.ok());
    mesh::Placement at;
    // A bumpy floor 6.4 m square 1.5 m below the eye, which looks down at it, then 400 m down.
    at.origin = {-3.2, -3.2, -1.5};
    const MeshId id = *(*r)->addMesh(model, at);
    const View view = makeView(256, 256);
    const std::uint64_t near = (*r)->render(std::span(&view, 1)).trianglesDrawn;
    at.origin = {-3.2, -3.2, -400.0};
    (*r)->setMeshPlacement(id, at);
    const std::uint64_t far = (*r)->render(std::span(&view, 1)).trianglesDrawn;
    EXPECT_GE(near, full / 4);
    EXPECT_LT(far * 8, near);
    at.visible = false;
    (*r)->setMeshPlacement(id, at);
    EXPECT_EQ((*r)->render(std::span(&view, 1)).trianglesDrawn, 0u);
}

TEST_F(MeshPass, ARendererWithoutMeshesHasNoMeshPass) {
    RenderSettings s;
    auto r = StereoRenderer::create(s);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ((*r)->passNames(), (std::vector<std::string>{"clear", "points"}));
    ASSERT_TRUE((*r)->addMesh(loadBox("box.glb"), {}).ok());
    ASSERT_TRUE((*r)->addMesh(loadBox("box.glb"), {}).ok());
    EXPECT_EQ((*r)->passNames(), (std::vector<std::string>{"clear", "points", "meshes"}));
}

}  // namespace
}  // namespace pcvr::render::test
