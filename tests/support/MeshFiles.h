#pragma once
// Crafted model files for the mesh tests: boxes and quads written as glTF 2.0 (.gltf with a .bin,
// or .glb) and as OBJ with its .mtl, from geometry given in pcvr's Z-up world frame (the files
// are Y up, as glTF says and OBJ exporters write).

#include <glm/glm.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace pcvr::test {

/** Triangles with one normal and uv per vertex, Z up. */
struct TriangleMesh {
    std::vector<glm::dvec3> positions;
    std::vector<glm::vec3> normals;
    std::vector<glm::vec2> uvs;  ///< glTF's convention: v = 0 at the image's top
    std::vector<std::uint32_t> indices;
};

/** An axis-aligned box: 6 faces of 2 triangles, 4 vertices each (flat normals). */
TriangleMesh boxMesh(const glm::dvec3& lo, const glm::dvec3& hi);
/** A square in the plane x = const facing -x, from (y0, z0) to (y1, z1), its uv (0, 0) at the
 *  top-left corner as seen from -x (y1, z1) and u running toward y0. */
TriangleMesh wallMesh(double x, double y0, double y1, double z0, double z1);

struct MeshMaterial {
    glm::vec4 baseColor{1.0f};
    std::string texture;  ///< a file name beside the model, or empty
};

/** Writes mesh as .gltf (+ NAME.bin beside it) or .glb, by file's extension. withNormals false
 *  leaves NORMAL out. */
void writeGltf(const std::filesystem::path& file, const TriangleMesh& mesh,
               const MeshMaterial& material = {}, bool withNormals = true);
/** Writes mesh as .obj with NAME.mtl beside it. */
void writeObj(const std::filesystem::path& file, const TriangleMesh& mesh,
              const MeshMaterial& material = {}, bool withNormals = true);
/** An RGBA8 PNG (rows top to bottom). */
void writePng(const std::filesystem::path& file, int width, int height,
              const std::vector<std::uint8_t>& rgba);

}  // namespace pcvr::test
