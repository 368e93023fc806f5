#pragma once
// Mesh models beside the points (docs/meshes.md): glTF 2.0 (.gltf, .glb) through tinygltf and
// Wavefront OBJ (.obj, .mtl) through tinyobjloader, read into one form: float vertices relative
// to a double centre, triangles in spatial chunks, each chunk with meshoptimizer's simplified
// levels of detail.

#include "core/Math.h"
#include "core/Result.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace pcvr::mesh {

/** One vertex as the GPU takes it (32 bytes). */
struct Vertex {
    glm::vec3 position{0.0f};  ///< model units, relative to Model::center, Z up
    glm::vec3 normal{0.0f};    ///< unit length; zero when the model has none (Model::hasNormals)
    glm::vec2 uv{0.0f};        ///< glTF's convention: (0, 0) is the image's top-left corner
};

/** A decoded texture: RGBA8, rows top to bottom. */
struct Texture {
    std::string name;  ///< its file or its place in the model, for messages
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgba;
};

/** glTF's alphaMode; OBJ materials with d < 1 are Blend. */
enum class AlphaMode { Opaque, Mask, Blend };

struct Material {
    std::string name;
    glm::vec4 baseColor{1.0f};  ///< RGBA 0..1, multiplied with the texture
    int texture = -1;           ///< index into Model::textures; -1: untextured
    AlphaMode alpha = AlphaMode::Opaque;
    float alphaCutoff = 0.5f;  ///< Mask: fragments with less alpha are discarded
};

/** One level of detail of a chunk: indices [firstIndex, firstIndex + indexCount) of
 *  Model::indices, relative to the chunk's baseVertex. */
struct Lod {
    std::uint32_t firstIndex = 0;
    std::uint32_t indexCount = 0;
    /** The largest distance of this level's surface from the full-detail one, model units
     *  (meshoptimizer's error; 0 for level 0). */
    float errorM = 0.0f;
};

/** Triangles of one material in one region: vertices [baseVertex, baseVertex + vertexCount) of
 *  Model::vertices (shared by its levels), levels finest first with growing error. */
struct Chunk {
    std::uint32_t material = 0;
    std::uint32_t baseVertex = 0;
    std::uint32_t vertexCount = 0;
    glm::vec3 boundsMin{0.0f};  ///< of its vertices, relative to Model::center
    glm::vec3 boundsMax{0.0f};
    std::vector<Lod> lods;  ///< never empty; lods[0] is every triangle
};

/** A model as read: owns its geometry and decoded textures. */
struct Model {
    std::string file;        ///< for messages
    glm::dvec3 center{0.0};  ///< model coordinates of the vertices' (0, 0, 0): their bounds' centre
    std::vector<Vertex> vertices;
    std::vector<std::uint32_t> indices;  ///< triangles, each chunk's relative to its baseVertex
    std::vector<Chunk> chunks;
    std::vector<Material> materials;  ///< at least one
    std::vector<Texture> textures;
    /** False when the file gave no normals: faces are shaded flat (from the screen-space
     *  derivatives of their position). */
    bool hasNormals = true;
    Box3d bounds;  ///< model coordinates (the file's units, Z up)
    /** What was wrong but did not stop the read (a missing texture: drawn untextured). */
    std::vector<std::string> warnings;

    /** Triangles at full detail. */
    std::uint64_t triangles() const;
};

/** Which axis of the file points up; pcvr's world is Z up, so Y-up files are turned +90 degrees
 *  about X on reading: (x, y, z) -> (x, -z, y). glTF is Y up by its specification. */
enum class UpAxis { Y, Z };

struct LoadOptions {
    UpAxis up = UpAxis::Y;
    /** Chunks hold at most this many triangles (spatial halves of a material's triangles). */
    std::uint32_t chunkTriangles = 16384;
    /** Chunks of more triangles than this get simplified levels. */
    std::uint32_t lodMinTriangles = 1024;
    /** Largest number of vertices or indices a model may have (a bound on what a file may make
     *  us allocate); more is BadInput. */
    std::uint64_t maxElements = std::uint64_t{1} << 28;
};

/** The formats loadModel reads, by extension: ".gltf", ".glb", ".obj" (case-insensitive). */
bool isModelFile(const std::filesystem::path& file);

/** Reads a model file. BadInput `file: where: what` for a malformed or unsupported file (an
 *  unknown extension, a glTF with no triangles, an accessor outside its buffer, Draco
 *  compression); a texture that cannot be read is a warning in Model::warnings (and logged), its
 *  material drawn untextured. */
Result<Model> loadModel(const std::filesystem::path& file, const LoadOptions& options = {});

/** loadModel from bytes of the format ext names (".gltf", ".glb", ".obj"); name labels
 *  messages and the files the model refers to (buffers, textures, materials) are looked up in
 *  baseDir. What the fuzz harness calls. */
Result<Model> parseModel(std::span<const std::uint8_t> bytes, std::string_view ext,
                         const std::string& name, const std::filesystem::path& baseDir,
                         const LoadOptions& options = {});

/** The coarsest level of chunk whose error is at most allowedErrorM (model units); 0 when none
 *  is (or allowedErrorM is not positive). */
std::size_t lodFor(const Chunk& chunk, double allowedErrorM);

}  // namespace pcvr::mesh
