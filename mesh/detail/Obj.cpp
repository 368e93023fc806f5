// Wavefront OBJ through tinyobjloader (libtinyobjloader-dev, its double build: BIM and survey
// exports carry projected coordinates of 1e6 m and more). Faces are triangulated by tinyobj;
// each (position, normal, uv) triple becomes one vertex.

#include "mesh/detail/Soup.h"

#include <tiny_obj_loader.h>

#include <map>
#include <sstream>
#include <tuple>

namespace pcvr::mesh::detail {
namespace {

// The tinyobjloader_double target defines TINYOBJLOADER_USE_DOUBLE for its users.
static_assert(sizeof(tinyobj::real_t) == sizeof(double));

std::string oneLine(std::string text) {
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    for (char& c : text)
        if (c == '\n') c = ';';
    return text;
}

}  // namespace

Result<Soup> readObj(std::span<const std::uint8_t> bytes, const std::string& name,
                     const std::filesystem::path& baseDir, const LoadOptions& options) {
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> materials;
    std::string warn, err;
    std::istringstream in(std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    tinyobj::MaterialFileReader mtl(baseDir.empty() ? std::string(".") : baseDir.string() + "/");
    if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, &in, &mtl, true, false))
        return badInput(name, "", err.empty() ? "not a Wavefront OBJ file" : oneLine(err));

    Soup soup;
    if (!warn.empty()) soup.warnings.push_back(oneLine(warn));
    // Textures by file name, each read once.
    std::map<std::string, int> textures;
    for (const tinyobj::material_t& m : materials) {
        Material out;
        out.name = m.name;
        out.baseColor =
            glm::clamp(glm::vec4(m.diffuse[0], m.diffuse[1], m.diffuse[2], m.dissolve), 0.0f, 1.0f);
        if (out.baseColor.a < 1.0f) out.alpha = AlphaMode::Blend;
        if (!m.diffuse_texname.empty()) {
            auto [it, added] = textures.emplace(m.diffuse_texname, -1);
            if (added) {
                std::string why;
                std::optional<Texture> t = readImage(baseDir / m.diffuse_texname, why);
                if (t) {
                    t->name = m.diffuse_texname;
                    it->second = static_cast<int>(soup.textures.size());
                    soup.textures.push_back(std::move(*t));
                }
            }
            if (it->second < 0)
                soup.warnings.push_back("material " + m.name + ": texture " + m.diffuse_texname +
                                        " is missing or cannot be read; drawn untextured");
            out.texture = it->second;
        }
        soup.materials.push_back(out);
    }
    const auto defaultMaterial = static_cast<std::uint32_t>(soup.materials.size());
    soup.materials.push_back(Material{"default"});

    const std::size_t positions = attrib.vertices.size() / 3;
    const std::size_t normals = attrib.normals.size() / 3;
    const std::size_t uvs = attrib.texcoords.size() / 2;
    bool allNormals = true;
    std::map<std::tuple<int, int, int>, std::uint32_t> vertices;
    for (const tinyobj::shape_t& shape : shapes) {
        const tinyobj::mesh_t& mesh = shape.mesh;
        std::size_t at = 0;
        for (std::size_t f = 0; f < mesh.num_face_vertices.size(); ++f) {
            const std::size_t n = mesh.num_face_vertices[f];
            if (at + n > mesh.indices.size())
                return badInput(name, "shape " + shape.name, "faces run past their indices");
            const std::string where = "shape " + shape.name + ", face " + std::to_string(f + 1);
            if (n != 3) {  // tinyobj leaves faces it could not triangulate as they are
                at += n;
                continue;
            }
            std::uint32_t corner[3];
            for (std::size_t k = 0; k < 3; ++k) {
                const tinyobj::index_t& i = mesh.indices[at + k];
                if (i.vertex_index < 0 || static_cast<std::size_t>(i.vertex_index) >= positions)
                    return badInput(name, where, "names a vertex it does not have");
                const int normal =
                    i.normal_index >= 0 && static_cast<std::size_t>(i.normal_index) < normals
                        ? i.normal_index
                        : -1;
                const int uv =
                    i.texcoord_index >= 0 && static_cast<std::size_t>(i.texcoord_index) < uvs
                        ? i.texcoord_index
                        : -1;
                allNormals = allNormals && normal >= 0;
                auto [it, added] =
                    vertices.emplace(std::tuple(i.vertex_index, normal, uv),
                                     static_cast<std::uint32_t>(soup.positions.size()));
                if (added) {
                    if (soup.positions.size() >= options.maxElements)
                        return badInput(
                            name, where,
                            "more than " + std::to_string(options.maxElements) + " vertices");
                    const double* p = &attrib.vertices[3 * i.vertex_index];
                    soup.positions.emplace_back(p[0], p[1], p[2]);
                    soup.normals.push_back(normal >= 0 ? glm::vec3(attrib.normals[3 * normal],
                                                                   attrib.normals[3 * normal + 1],
                                                                   attrib.normals[3 * normal + 2])
                                                       : glm::vec3(0.0f));
                    // OBJ's v runs up from the image's bottom row; glTF's (ours) down from its
                    // top.
                    soup.uvs.push_back(uv >= 0 ? glm::vec2(attrib.texcoords[2 * uv],
                                                           1.0 - attrib.texcoords[2 * uv + 1])
                                               : glm::vec2(0.0f));
                }
                corner[k] = it->second;
            }
            at += 3;
            soup.triangles.insert(soup.triangles.end(), corner, corner + 3);
            const int m = f < mesh.material_ids.size() ? mesh.material_ids[f] : -1;
            soup.triangleMaterial.push_back(m >= 0 && static_cast<std::size_t>(m) < materials.size()
                                                ? static_cast<std::uint32_t>(m)
                                                : defaultMaterial);
        }
    }
    if (!allNormals) soup.normals.clear();
    return soup;
}

}  // namespace pcvr::mesh::detail
