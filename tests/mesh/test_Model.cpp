// Reading models: glTF (.gltf, .glb) and OBJ of the same crafted box give the same geometry,
// textures decode or warn, malformed files are BadInput naming the file and what is wrong, and
// large models get simplified levels.

#include "mesh/Model.h"
#include "mesh/Placement.h"
#include "tests/support/MeshFiles.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>
#include <tuple>

namespace pcvr {
namespace {

using test::boxMesh;

/** Every triangle of the model at full detail as sorted corner triples (model coordinates). */
std::multiset<std::vector<std::tuple<double, double, double>>> triangleSet(const mesh::Model& m) {
    std::multiset<std::vector<std::tuple<double, double, double>>> out;
    for (const mesh::Chunk& c : m.chunks) {
        const mesh::Lod& full = c.lods.front();
        for (std::uint32_t i = 0; i < full.indexCount; i += 3) {
            std::vector<std::tuple<double, double, double>> t;
            for (int k = 0; k < 3; ++k) {
                const glm::dvec3 p =
                    m.center +
                    glm::dvec3(
                        m.vertices[c.baseVertex + m.indices[full.firstIndex + i + k]].position);
                t.emplace_back(p.x, p.y, p.z);
            }
            std::sort(t.begin(), t.end());
            out.insert(t);
        }
    }
    return out;
}

TEST(MeshModel, GltfGlbAndObjOfOneBoxAreTheSameTriangles) {
    const auto dir = test::scratchDir("mesh_same");
    const test::TriangleMesh box = boxMesh({1.0, 2.0, 0.0}, {3.0, 5.0, 1.5});
    test::writeGltf(dir / "box.gltf", box);
    test::writeGltf(dir / "box.glb", box);
    test::writeObj(dir / "box.obj", box);
    auto gltf = mesh::loadModel(dir / "box.gltf");
    auto glb = mesh::loadModel(dir / "box.glb");
    auto obj = mesh::loadModel(dir / "box.obj");
    ASSERT_TRUE(gltf.ok()) << gltf.error().message();
    ASSERT_TRUE(glb.ok()) << glb.error().message();
    ASSERT_TRUE(obj.ok()) << obj.error().message();
    EXPECT_EQ(gltf->triangles(), 12u);
    EXPECT_TRUE(gltf->hasNormals);
    EXPECT_TRUE(obj->hasNormals);
    // Y-up files come back Z up, where the box was made.
    EXPECT_DOUBLE_EQ(gltf->bounds.min.x, 1.0);
    EXPECT_DOUBLE_EQ(gltf->bounds.min.y, 2.0);
    EXPECT_DOUBLE_EQ(gltf->bounds.min.z, 0.0);
    EXPECT_DOUBLE_EQ(gltf->bounds.max.y, 5.0);
    EXPECT_DOUBLE_EQ(gltf->bounds.max.z, 1.5);
    EXPECT_EQ(triangleSet(*gltf), triangleSet(*glb));
    EXPECT_EQ(triangleSet(*gltf), triangleSet(*obj));
    EXPECT_TRUE(gltf->warnings.empty());
    EXPECT_TRUE(obj->warnings.empty());
}

TEST(MeshModel, ZUpFilesAreReadAsTheyAre) {
    const auto dir = test::scratchDir("mesh_zup");
    test::writeObj(dir / "box.obj", boxMesh({0, 0, 0}, {1, 2, 3}));
    mesh::LoadOptions options;
    options.up = mesh::UpAxis::Z;
    auto m = mesh::loadModel(dir / "box.obj", options);
    ASSERT_TRUE(m.ok()) << m.error().message();
    // The file holds (x, z, -y) of the box: read as Z up it is 1 x 3 x 2, y from -2.
    EXPECT_DOUBLE_EQ(m->bounds.min.y, 0.0);
    EXPECT_DOUBLE_EQ(m->bounds.max.y, 3.0);
    EXPECT_DOUBLE_EQ(m->bounds.min.z, -2.0);
}

TEST(MeshModel, TexturesDecodeAndMissingOnesWarn) {
    const auto dir = test::scratchDir("mesh_texture");
    std::vector<std::uint8_t> rgba(4 * 2 * 2, 255);
    rgba[0] = 10;  // top-left red
    test::writePng(dir / "tex.png", 2, 2, rgba);
    const test::TriangleMesh quad = test::wallMesh(0, 0, 1, 0, 1);
    test::writeGltf(dir / "a.gltf", quad, {glm::vec4(1), "tex.png"});
    test::writeObj(dir / "a.obj", quad, {glm::vec4(1), "tex.png"});
    for (const char* name : {"a.gltf", "a.obj"}) {
        auto m = mesh::loadModel(dir / name);
        ASSERT_TRUE(m.ok()) << m.error().message();
        ASSERT_EQ(m->textures.size(), 1u) << name;
        EXPECT_EQ(m->textures[0].width, 2);
        EXPECT_EQ(m->textures[0].rgba[0], 10) << name;  // rows top to bottom
        EXPECT_EQ(m->materials[m->chunks[0].material].texture, 0) << name;
        EXPECT_TRUE(m->warnings.empty()) << name;
    }
    test::writeGltf(dir / "b.gltf", quad, {glm::vec4(1), "gone.png"});
    test::writeObj(dir / "b.obj", quad, {glm::vec4(1), "gone.png"});
    test::writeFile(dir / "bad.png", "not a png at all");
    test::writeGltf(dir / "c.gltf", quad, {glm::vec4(1), "bad.png"});
    for (const char* name : {"b.gltf", "b.obj", "c.gltf"}) {
        auto m = mesh::loadModel(dir / name);
        ASSERT_TRUE(m.ok()) << name << ": " << m.error().message();
        EXPECT_TRUE(m->textures.empty()) << name;
        EXPECT_EQ(m->materials[m->chunks[0].material].texture, -1) << name;
        ASSERT_EQ(m->warnings.size(), 1u) << name;
        EXPECT_NE(m->warnings[0].find("drawn untextured"), std::string::npos) << m->warnings[0];
    }
}

TEST(MeshModel, WithoutNormalsTheModelIsFlatShaded) {
    const auto dir = test::scratchDir("mesh_flat");
    test::writeGltf(dir / "box.gltf", boxMesh({0, 0, 0}, {1, 1, 1}), {}, false);
    test::writeObj(dir / "box.obj", boxMesh({0, 0, 0}, {1, 1, 1}), {}, false);
    for (const char* name : {"box.gltf", "box.obj"}) {
        auto m = mesh::loadModel(dir / name);
        ASSERT_TRUE(m.ok()) << m.error().message();
        EXPECT_FALSE(m->hasNormals) << name;
    }
}

/** The error message of loading file, or "" when it loads. */
std::string errorOf(const std::filesystem::path& file) {
    auto m = mesh::loadModel(file);
    if (m.ok()) return "";
    EXPECT_EQ(m.error().kind, ErrorKind::BadInput);
    EXPECT_EQ(m.error().exitCode(), 2);
    return m.error().message();
}

TEST(MeshModel, MalformedFilesAreBadInputNamingTheFileAndTheFault) {
    const auto dir = test::scratchDir("mesh_bad");
    const test::TriangleMesh box = boxMesh({0, 0, 0}, {1, 1, 1});
    test::writeGltf(dir / "box.gltf", box);
    test::writeGltf(dir / "box.glb", box);
    const std::string gltf = test::readFile(dir / "box.gltf");
    const std::string glb = test::readFile(dir / "box.glb");
    const auto variant = [&](const std::string& name, std::string text) {
        test::writeFile(dir / name, text);
        return errorOf(dir / name);
    };
    const auto replaced = [&](std::string from, const std::string& a, const std::string& b) {
        const auto at = from.find(a);
        EXPECT_NE(at, std::string::npos) << a;
        return from.replace(at, a.size(), b);
    };
    EXPECT_NE(variant("text.gltf", "{ not json").find("text.gltf"), std::string::npos);
    EXPECT_NE(variant("trunc.glb", glb.substr(0, glb.size() / 2)).find("trunc.glb"),
              std::string::npos);
    // An accessor longer than its buffer view.
    std::string e = variant("long.gltf", replaced(gltf, R"("count":24,"type":"VEC3","min")",
                                                  R"("count":2400,"type":"VEC3","min")"));
    EXPECT_NE(e.find("long.gltf: meshes[0].primitives[0] POSITION: accessors[0]: runs past"),
              std::string::npos)
        << e;
    e = variant("view.gltf", replaced(gltf, R"("bufferView":3,)", R"("bufferView":9,)"));
    EXPECT_NE(e.find("view.gltf: accessor[3] invalid bufferView"), std::string::npos) << e;
    // An index naming a vertex the primitive does not have.
    std::string bin = test::readFile(dir / "box.bin");
    std::uint32_t big = 1000;
    std::memcpy(&bin[bin.size() - 4], &big, 4);
    test::writeFile(dir / "idx.bin", bin);
    e = variant("idx.gltf", replaced(gltf, "box.bin", "idx.bin"));
    EXPECT_NE(e.find("index 35 names a vertex past the 24 it has"), std::string::npos) << e;
    e = variant("draco.gltf",
                replaced(gltf, R"("asset":)",
                         R"("extensionsRequired":["KHR_draco_mesh_compression"],"asset":)"));
    EXPECT_NE(e.find("needs KHR_draco_mesh_compression, which pcvr does not read"),
              std::string::npos)
        << e;
    e = variant("nobin.gltf", replaced(gltf, "box.bin", "missing.bin"));
    EXPECT_NE(e.find("nobin.gltf"), std::string::npos) << e;
    e = variant("cycle.gltf", replaced(gltf, R"("nodes":[{"mesh":0}])",
                                       R"("nodes":[{"mesh":0,"children":[0]}])"));
    EXPECT_NE(e.find("nested deeper than"), std::string::npos) << e;
    // No triangles: OBJ of lines only, a glTF of points.
    e = variant("lines.obj", "v 0 0 0\nv 1 0 0\nl 1 2\n");
    EXPECT_EQ(e, (dir / "lines.obj").string() + ": the model has no triangles to draw");
    e = variant("face.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
    EXPECT_NE(e.find("face.obj"), std::string::npos) << e;
    e = variant("points.gltf", replaced(gltf, R"("material":0})", R"("material":0,"mode":0})"));
    EXPECT_NE(e.find("no triangles"), std::string::npos) << e;
    e = variant("model.fbx", "whatever");
    EXPECT_NE(e.find("model.fbx: not a model format pcvr reads"), std::string::npos) << e;
    e = errorOf(dir / "absent.obj");
    EXPECT_NE(e.find("absent.obj: cannot open"), std::string::npos) << e;
}

TEST(MeshModel, LargeModelsGetLevelsThatHalveTheirTriangles) {
    // A bumpy 256 x 256 grid: 131072 triangles in chunks of at most 16384.
    const auto dir = test::scratchDir("mesh_lod");
    test::TriangleMesh grid;
    constexpr int kN = 257;
    for (int y = 0; y < kN; ++y)
        for (int x = 0; x < kN; ++x) {
            grid.positions.push_back(
                {x * 0.1, y * 0.1, 0.05 * std::sin(x * 0.3) * std::cos(y * 0.2)});
            grid.normals.push_back({0, 0, 1});
            grid.uvs.push_back({x / 256.0f, y / 256.0f});
        }
    for (int y = 0; y + 1 < kN; ++y)
        for (int x = 0; x + 1 < kN; ++x) {
            const std::uint32_t a = y * kN + x;
            grid.indices.insert(grid.indices.end(), {a, a + 1, a + kN + 1, a, a + kN + 1, a + kN});
        }
    test::writeGltf(dir / "grid.glb", grid);
    auto m = mesh::loadModel(dir / "grid.glb");
    ASSERT_TRUE(m.ok()) << m.error().message();
    EXPECT_EQ(m->triangles(), 131072u);
    EXPECT_EQ(m->chunks.size(), 8u);
    for (const mesh::Chunk& c : m->chunks) {
        EXPECT_LE(c.lods[0].indexCount / 3, 16384u);
        ASSERT_GE(c.lods.size(), 4u);
        for (std::size_t i = 1; i < c.lods.size(); ++i) {
            EXPECT_LT(c.lods[i].indexCount, c.lods[i - 1].indexCount * 0.86);
            EXPECT_GE(c.lods[i].errorM, c.lods[i - 1].errorM);
        }
        // meshoptimizer's error (a quadric bound, model units) is positive for the coarse
        // levels of a bumpy surface and well below the chunk's 1.6 x 3.2 m.
        EXPECT_GT(c.lods.back().errorM, 0.0f);
        EXPECT_LT(c.lods.back().errorM, 0.5f);
        // lodFor: full detail for no error allowed, coarser as more is.
        EXPECT_EQ(mesh::lodFor(c, 0.0), 0u);
        EXPECT_EQ(mesh::lodFor(c, 1e9), c.lods.size() - 1);
        EXPECT_EQ(mesh::lodFor(c, c.lods[2].errorM), 2u);
    }
}

TEST(MeshPlacement, RaysHitTheNearestFaceInTheWorldFrame) {
    const auto dir = test::scratchDir("mesh_ray");
    test::writeGltf(dir / "box.glb", boxMesh({-1, -1, 0}, {1, 1, 2}));
    auto m = mesh::loadModel(dir / "box.glb");
    ASSERT_TRUE(m.ok());
    mesh::Placement at;
    at.origin = {5e6, 4e6, 100.0};  // a projected CRS's coordinates
    at.rotationDeg = {0, 0, 90};
    at.scale = 2.0;  // a box 4 m across, 4 m tall
    // From 10 m west of the origin, level with it plus 1 m: meets the west face 8 m on.
    Ray ray{at.origin + glm::dvec3(-10.0, 0.3, 1.0), {1, 0, 0}};
    auto t = mesh::raycast(*m, at, ray, 100.0);
    ASSERT_TRUE(t.has_value());
    EXPECT_NEAR(*t, 8.0, 1e-6);
    EXPECT_FALSE(mesh::raycast(*m, at, ray, 7.9).has_value());
    // From inside it meets the far face; upward it meets the top, 4 m over the origin.
    ray.origin = at.origin + glm::dvec3(0, 0, 1);
    EXPECT_NEAR(*mesh::raycast(*m, at, ray, 100.0), 2.0, 1e-6);
    ray.direction = {0, 0, 1};
    EXPECT_NEAR(*mesh::raycast(*m, at, ray, 100.0), 3.0, 1e-6);
    ray.origin = at.origin + glm::dvec3(3, 0, 1);  // beside it
    EXPECT_FALSE(mesh::raycast(*m, at, ray, 100.0).has_value());
    at.visible = false;
    ray.origin = at.origin + glm::dvec3(0, 0, 1);
    EXPECT_FALSE(mesh::raycast(*m, at, ray, 100.0).has_value());
}

TEST(MeshPlacement, RotationsTurnAboutXThenYThenZ) {
    const glm::dmat3 r = mesh::rotationOf({90, 0, 90});
    // x stays x under Rx, then Rz turns it to y.
    const glm::dvec3 x = r * glm::dvec3(1, 0, 0);
    EXPECT_NEAR(x.y, 1.0, 1e-12);
    // y goes to z under Rx and stays there.
    const glm::dvec3 y = r * glm::dvec3(0, 1, 0);
    EXPECT_NEAR(y.z, 1.0, 1e-12);
}

}  // namespace
}  // namespace pcvr
