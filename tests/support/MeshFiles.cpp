#include "tests/support/MeshFiles.h"

#include <stb/stb_image_write.h>

#include <cstring>
#include <fstream>
#include <sstream>

namespace pcvr::test {
namespace {

/** World (Z up) to file (Y up): the inverse of the reader's (x, y, z) -> (x, -z, y). */
glm::dvec3 toFile(const glm::dvec3& p) {
    return {p.x, p.z, -p.y};
}

void addQuad(TriangleMesh& m, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c,
             const glm::dvec3& d, const glm::vec3& normal) {
    const auto base = static_cast<std::uint32_t>(m.positions.size());
    for (const glm::dvec3& p : {a, b, c, d}) {
        m.positions.push_back(p);
        m.normals.push_back(normal);
    }
    m.uvs.insert(m.uvs.end(), {{0.0f, 0.0f}, {1.0f, 0.0f}, {1.0f, 1.0f}, {0.0f, 1.0f}});
    m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
}

}  // namespace

TriangleMesh boxMesh(const glm::dvec3& l, const glm::dvec3& h) {
    TriangleMesh m;
    addQuad(m, {l.x, l.y, h.z}, {l.x, h.y, h.z}, {l.x, h.y, l.z}, {l.x, l.y, l.z}, {-1, 0, 0});
    addQuad(m, {h.x, h.y, h.z}, {h.x, l.y, h.z}, {h.x, l.y, l.z}, {h.x, h.y, l.z}, {1, 0, 0});
    addQuad(m, {h.x, l.y, h.z}, {l.x, l.y, h.z}, {l.x, l.y, l.z}, {h.x, l.y, l.z}, {0, -1, 0});
    addQuad(m, {l.x, h.y, h.z}, {h.x, h.y, h.z}, {h.x, h.y, l.z}, {l.x, h.y, l.z}, {0, 1, 0});
    addQuad(m, {l.x, l.y, h.z}, {h.x, l.y, h.z}, {h.x, h.y, h.z}, {l.x, h.y, h.z}, {0, 0, 1});
    addQuad(m, {l.x, h.y, l.z}, {h.x, h.y, l.z}, {h.x, l.y, l.z}, {l.x, l.y, l.z}, {0, 0, -1});
    return m;
}

TriangleMesh wallMesh(double x, double y0, double y1, double z0, double z1) {
    TriangleMesh m;
    addQuad(m, {x, y1, z1}, {x, y0, z1}, {x, y0, z0}, {x, y1, z0}, {-1, 0, 0});
    return m;
}

void writeGltf(const std::filesystem::path& file, const TriangleMesh& mesh,
               const MeshMaterial& material, bool withNormals) {
    std::string bin;
    const auto put = [&](const void* p, std::size_t n) {
        bin.append(static_cast<const char*>(p), n);
    };
    glm::vec3 lo(1e30f), hi(-1e30f);
    for (const glm::dvec3& p : mesh.positions) {
        const glm::vec3 f(toFile(p));
        lo = glm::min(lo, f);
        hi = glm::max(hi, f);
        put(&f, sizeof f);
    }
    const std::size_t normalsAt = bin.size();
    for (const glm::vec3& n : mesh.normals) {
        const glm::vec3 f(toFile(glm::dvec3(n)));
        put(&f, sizeof f);
    }
    const std::size_t uvsAt = bin.size();
    put(mesh.uvs.data(), mesh.uvs.size() * sizeof(glm::vec2));
    const std::size_t indicesAt = bin.size();
    put(mesh.indices.data(), mesh.indices.size() * sizeof(std::uint32_t));
    const std::size_t n = mesh.positions.size();
    const bool glb = file.extension() == ".glb";
    const std::string binName = file.stem().string() + ".bin";

    std::ostringstream j;
    j << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
      << R"("meshes":[{"primitives":[{"attributes":{"POSITION":0,)"
      << (withNormals ? R"("NORMAL":1,)" : "") << R"("TEXCOORD_0":2},"indices":3,"material":0}]}],)"
      << R"("materials":[{"pbrMetallicRoughness":{"baseColorFactor":[)" << material.baseColor.r
      << "," << material.baseColor.g << "," << material.baseColor.b << "," << material.baseColor.a
      << "]" << (material.texture.empty() ? "" : R"(,"baseColorTexture":{"index":0})") << "}"
      << (material.baseColor.a < 1.0f ? R"(,"alphaMode":"BLEND")" : "") << "}],";
    if (!material.texture.empty())
        j << R"("textures":[{"source":0}],"images":[{"uri":")" << material.texture << R"("}],)";
    j << R"("buffers":[{)" << (glb ? "" : R"("uri":")" + binName + R"(",)") << R"("byteLength":)"
      << bin.size() << "}],"
      << R"("bufferViews":[)"
      << R"({"buffer":0,"byteOffset":0,"byteLength":)" << normalsAt << "},"
      << R"({"buffer":0,"byteOffset":)" << normalsAt << R"(,"byteLength":)" << uvsAt - normalsAt
      << "},"
      << R"({"buffer":0,"byteOffset":)" << uvsAt << R"(,"byteLength":)" << indicesAt - uvsAt << "},"
      << R"({"buffer":0,"byteOffset":)" << indicesAt << R"(,"byteLength":)"
      << bin.size() - indicesAt << "}],"
      << R"("accessors":[)"
      << R"({"bufferView":0,"componentType":5126,"count":)" << n << R"(,"type":"VEC3","min":[)"
      << lo.x << "," << lo.y << "," << lo.z << R"(],"max":[)" << hi.x << "," << hi.y << "," << hi.z
      << "]},"
      << R"({"bufferView":1,"componentType":5126,"count":)" << n << R"(,"type":"VEC3"},)"
      << R"({"bufferView":2,"componentType":5126,"count":)" << n << R"(,"type":"VEC2"},)"
      << R"({"bufferView":3,"componentType":5125,"count":)" << mesh.indices.size()
      << R"(,"type":"SCALAR"}]})";
    std::string json = j.str();
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    if (!glb) {
        out << json;
        std::ofstream(file.parent_path() / binName, std::ios::binary | std::ios::trunc) << bin;
        return;
    }
    while (json.size() % 4) json += ' ';
    while (bin.size() % 4) bin += '\0';
    const auto u32 = [&](std::uint32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); };
    u32(0x46546C67);  // "glTF"
    u32(2);
    u32(static_cast<std::uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
    u32(static_cast<std::uint32_t>(json.size()));
    u32(0x4E4F534A);  // "JSON"
    out << json;
    u32(static_cast<std::uint32_t>(bin.size()));
    u32(0x004E4942);  // "BIN\0"
    out << bin;
}

void writeObj(const std::filesystem::path& file, const TriangleMesh& mesh,
              const MeshMaterial& material, bool withNormals) {
    const std::string mtlName = file.stem().string() + ".mtl";
    {
        std::ofstream mtl(file.parent_path() / mtlName, std::ios::trunc);
        mtl.precision(9);
        mtl << "newmtl surface\nKd " << material.baseColor.r << " " << material.baseColor.g << " "
            << material.baseColor.b << "\nd " << material.baseColor.a << "\n";
        if (!material.texture.empty()) mtl << "map_Kd " << material.texture << "\n";
    }
    std::ofstream out(file, std::ios::trunc);
    out.precision(17);
    out << "mtllib " << mtlName << "\n";
    for (const glm::dvec3& p : mesh.positions) {
        const glm::dvec3 f = toFile(glm::dvec3(glm::vec3(p)));  // as float, like the glTF
        out << "v " << f.x << " " << f.y << " " << f.z << "\n";
    }
    for (const glm::vec3& n : mesh.normals) {
        const glm::vec3 f(toFile(glm::dvec3(n)));
        out << "vn " << f.x << " " << f.y << " " << f.z << "\n";
    }
    for (const glm::vec2& t : mesh.uvs) out << "vt " << t.x << " " << 1.0f - t.y << "\n";
    out << "usemtl surface\n";
    for (std::size_t i = 0; i + 2 < mesh.indices.size(); i += 3) {
        out << "f";
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t v = mesh.indices[i + k] + 1;
            out << " " << v << "/" << v;
            if (withNormals) out << "/" << v;
        }
        out << "\n";
    }
}

void writePng(const std::filesystem::path& file, int width, int height,
              const std::vector<std::uint8_t>& rgba) {
    stbi_write_png(file.string().c_str(), width, height, 4, rgba.data(), width * 4);
}

}  // namespace pcvr::test
