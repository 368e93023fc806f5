#pragma once
// What the format readers hand the model builder: triangles over flat vertex arrays in the
// file's coordinates (double), materials and textures already converted.

#include "mesh/Model.h"

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace pcvr::mesh::detail {

struct Soup {
    std::vector<glm::dvec3> positions;
    std::vector<glm::vec3> normals;        ///< one per position, or empty (no normals)
    std::vector<glm::vec2> uvs;            ///< one per position, or empty (no texture coordinates)
    std::vector<std::uint32_t> triangles;  ///< index triples into positions
    std::vector<std::uint32_t> triangleMaterial;  ///< one per triangle, into materials
    std::vector<Material> materials;
    std::vector<Texture> textures;
    std::vector<std::string> warnings;
};

/** The model of soup: up axis applied, degenerate triangles dropped, chunks and their levels of
 *  detail built. BadInput naming name when it has no triangle or a position that is not
 *  finite. */
Result<Model> buildModel(Soup soup, const std::string& name, const LoadOptions& options);

/** glTF's reader: .gltf (json true) or .glb bytes into a soup. */
Result<Soup> readGltf(std::span<const std::uint8_t> bytes, bool json, const std::string& name,
                      const std::filesystem::path& baseDir, const LoadOptions& options);
/** The OBJ reader (its .mtl files and textures looked up in baseDir). */
Result<Soup> readObj(std::span<const std::uint8_t> bytes, const std::string& name,
                     const std::filesystem::path& baseDir, const LoadOptions& options);

/** PNG, JPEG, BMP, TGA, ... bytes (stb_image) as RGBA8; nullopt with why set when they cannot
 *  be decoded. */
std::optional<Texture> decodeImage(std::span<const std::uint8_t> bytes, const std::string& name,
                                   std::string& why);
/** decodeImage of a file's bytes; why says when the file cannot be read. */
std::optional<Texture> readImage(const std::filesystem::path& file, std::string& why);

}  // namespace pcvr::mesh::detail
