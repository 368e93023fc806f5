#include "mesh/Model.h"

#include "core/Log.h"
#include "mesh/detail/Soup.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iterator>
#include <numeric>

namespace pcvr::mesh {

std::uint64_t Model::triangles() const {
    std::uint64_t n = 0;
    for (const Chunk& c : chunks) n += c.lods.front().indexCount / 3;
    return n;
}

namespace {

std::string lowerExtension(const std::filesystem::path& file) {
    std::string ext = file.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return ext;
}

/** Levels past the first a chunk gets at most, each about half the triangles of the last. */
constexpr int kMaxLods = 8;
/** A level that keeps more than this share of the last one's triangles ends the chain (the
 *  chunk's locked border leaves the simplifier nothing more to take). */
constexpr double kLeastReduction = 0.85;
/** meshoptimizer's error bound for a level, relative to the chunk's extent: large, since levels
 *  are chosen by the error they report, not by this bound. */
constexpr float kTargetError = 0.25f;

/** The triangles of one material split into spatial halves (at the median of their centroids
 *  along the longest axis of the centroids' box) until each holds at most limit. */
void splitTriangles(std::span<std::uint32_t> tris, const std::vector<glm::dvec3>& centroids,
                    std::uint32_t limit, std::vector<std::span<std::uint32_t>>& out) {
    if (tris.size() <= limit) {
        out.push_back(tris);
        return;
    }
    Box3d box;
    for (std::uint32_t t : tris) box.extend(centroids[t]);
    const glm::dvec3 size = box.size();
    const int axis = size.x >= size.y && size.x >= size.z ? 0 : size.y >= size.z ? 1 : 2;
    const std::size_t half = tris.size() / 2;
    std::nth_element(
        tris.begin(), tris.begin() + static_cast<std::ptrdiff_t>(half), tris.end(),
        [&](std::uint32_t a, std::uint32_t b) { return centroids[a][axis] < centroids[b][axis]; });
    splitTriangles(tris.subspan(0, half), centroids, limit, out);
    splitTriangles(tris.subspan(half), centroids, limit, out);
}

/** Appends the simplified levels of a chunk whose full-detail indices (local) are the last
 *  chunk.lods[0].indexCount of model.indices. */
void addLods(Model& model, Chunk& chunk) {
    const float* positions = &model.vertices[chunk.baseVertex].position.x;
    const float scale = meshopt_simplifyScale(positions, chunk.vertexCount, sizeof(Vertex));
    // Every level is simplified from full detail, so that the error meshoptimizer reports is
    // its distance from full detail (levels made from the last one add up errors that only
    // bound it, and choose levels too fine).
    const std::vector<std::uint32_t> full(model.indices.end() - chunk.lods[0].indexCount,
                                          model.indices.end());
    std::vector<std::uint32_t> next(full.size());
    std::size_t last = full.size();
    for (int level = 0; level < kMaxLods; ++level) {
        const std::size_t target = last / 6 * 3;
        if (target < 3 * 64) break;
        float error = 0.0f;
        // Borders locked: a chunk's edges stay where its neighbours' are, so levels of
        // neighbouring chunks meet without cracks.
        const std::size_t n = meshopt_simplify(next.data(), full.data(), full.size(), positions,
                                               chunk.vertexCount, sizeof(Vertex), target,
                                               kTargetError, meshopt_SimplifyLockBorder, &error);
        if (n == 0 || static_cast<double>(n) > kLeastReduction * last) break;
        chunk.lods.push_back(Lod{static_cast<std::uint32_t>(model.indices.size()),
                                 static_cast<std::uint32_t>(n),
                                 std::max(error * scale, chunk.lods.back().errorM)});
        model.indices.insert(model.indices.end(), next.begin(), next.begin() + n);
        last = n;
    }
}

}  // namespace

bool isModelFile(const std::filesystem::path& file) {
    const std::string ext = lowerExtension(file);
    return ext == ".gltf" || ext == ".glb" || ext == ".obj";
}

std::size_t lodFor(const Chunk& chunk, double allowedErrorM) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < chunk.lods.size(); ++i)
        if (chunk.lods[i].errorM <= allowedErrorM) best = i;
    return best;
}

namespace detail {

Result<Model> buildModel(Soup soup, const std::string& name, const LoadOptions& options) {
    const std::size_t vertexCount = soup.positions.size();
    if (!soup.normals.empty() && soup.normals.size() != vertexCount) soup.normals.clear();
    if (!soup.uvs.empty() && soup.uvs.size() != vertexCount) soup.uvs.clear();
    if (soup.materials.empty()) soup.materials.push_back(Material{"default"});
    Model model;
    model.file = name;
    model.hasNormals = !soup.normals.empty();
    model.materials = std::move(soup.materials);
    model.textures = std::move(soup.textures);
    model.warnings = std::move(soup.warnings);
    for (glm::dvec3& p : soup.positions) {
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            return badInput(name, "vertex " + std::to_string(&p - soup.positions.data()),
                            "position is not a finite number");
        if (options.up == UpAxis::Y) p = glm::dvec3(p.x, -p.z, p.y);
    }
    if (options.up == UpAxis::Y)
        for (glm::vec3& n : soup.normals) n = glm::vec3(n.x, -n.z, n.y);
    for (glm::vec3& n : soup.normals) {
        const float length = glm::length(n);
        n = std::isfinite(length) && length > 0.0f ? n / length : glm::vec3(0.0f);
    }

    // Triangles that cover no area draw nothing and only cost the simplifier.
    std::vector<std::uint32_t> byMaterial;
    std::vector<glm::dvec3> centroids(soup.triangles.size() / 3);
    for (std::uint32_t t = 0; t < centroids.size(); ++t) {
        const std::uint32_t* i = &soup.triangles[3 * t];
        if (i[0] == i[1] || i[1] == i[2] || i[0] == i[2]) continue;
        const glm::dvec3& a = soup.positions[i[0]];
        const glm::dvec3& b = soup.positions[i[1]];
        const glm::dvec3& c = soup.positions[i[2]];
        if (glm::length(glm::cross(b - a, c - a)) == 0.0) continue;
        centroids[t] = (a + b + c) / 3.0;
        byMaterial.push_back(t);
        model.bounds.extend(a);
        model.bounds.extend(b);
        model.bounds.extend(c);
    }
    if (byMaterial.empty()) return badInput(name, "", "the model has no triangles to draw");
    model.center = model.bounds.center();
    std::stable_sort(byMaterial.begin(), byMaterial.end(), [&](std::uint32_t a, std::uint32_t b) {
        return soup.triangleMaterial[a] < soup.triangleMaterial[b];
    });

    // Each chunk gets its own copy of the vertices it uses (those on a chunk border twice), so
    // that it simplifies and draws alone.
    std::vector<std::uint32_t> local(vertexCount, ~0u);
    std::span<std::uint32_t> all(byMaterial);
    for (std::size_t begin = 0; begin < all.size();) {
        const std::uint32_t material = soup.triangleMaterial[all[begin]];
        std::size_t end = begin;
        while (end < all.size() && soup.triangleMaterial[all[end]] == material) ++end;
        std::vector<std::span<std::uint32_t>> parts;
        splitTriangles(all.subspan(begin, end - begin), centroids,
                       std::max<std::uint32_t>(1, options.chunkTriangles), parts);
        for (std::span<std::uint32_t> part : parts) {
            Chunk chunk;
            chunk.material = material < model.materials.size() ? material : 0;
            chunk.baseVertex = static_cast<std::uint32_t>(model.vertices.size());
            Lod full{static_cast<std::uint32_t>(model.indices.size()), 0, 0.0f};
            std::vector<std::uint32_t> used;
            for (std::uint32_t t : part)
                for (int k = 0; k < 3; ++k) {
                    const std::uint32_t v = soup.triangles[3 * t + k];
                    if (local[v] == ~0u) {
                        local[v] = static_cast<std::uint32_t>(used.size());
                        used.push_back(v);
                    }
                    model.indices.push_back(local[v]);
                }
            full.indexCount = static_cast<std::uint32_t>(model.indices.size() - full.firstIndex);
            glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
            for (std::uint32_t v : used) {
                Vertex out;
                out.position = glm::vec3(soup.positions[v] - model.center);
                if (model.hasNormals) out.normal = soup.normals[v];
                if (!soup.uvs.empty()) out.uv = soup.uvs[v];
                lo = glm::min(lo, out.position);
                hi = glm::max(hi, out.position);
                model.vertices.push_back(out);
                local[v] = ~0u;
            }
            chunk.vertexCount = static_cast<std::uint32_t>(used.size());
            chunk.boundsMin = lo;
            chunk.boundsMax = hi;
            chunk.lods.push_back(full);
            if (full.indexCount / 3 > options.lodMinTriangles) addLods(model, chunk);
            model.chunks.push_back(std::move(chunk));
            if (model.vertices.size() > options.maxElements ||
                model.indices.size() > options.maxElements)
                return badInput(
                    name, "",
                    "more than " + std::to_string(options.maxElements) + " vertices or indices");
        }
        begin = end;
    }
    return model;
}

}  // namespace detail

Result<Model> parseModel(std::span<const std::uint8_t> bytes, std::string_view ext,
                         const std::string& name, const std::filesystem::path& baseDir,
                         const LoadOptions& options) {
    Result<detail::Soup> soup = badInput(name, "", "");
    if (ext == ".gltf" || ext == ".glb")
        soup = detail::readGltf(bytes, ext == ".gltf", name, baseDir, options);
    else if (ext == ".obj")
        soup = detail::readObj(bytes, name, baseDir, options);
    else
        return badInput(name, "",
                        "not a model format pcvr reads (glTF 2.0 .gltf or .glb, Wavefront .obj)");
    if (!soup) return soup.error();
    auto model = detail::buildModel(std::move(soup).value(), name, options);
    if (!model) return model.error();
    for (const std::string& w : model->warnings) logWarn(name + ": " + w);
    return model;
}

Result<Model> loadModel(const std::filesystem::path& file, const LoadOptions& options) {
    const std::string ext = lowerExtension(file);
    if (!isModelFile(file))
        return badInput(file.string(), "",
                        "not a model format pcvr reads (glTF 2.0 .gltf or .glb, Wavefront .obj)");
    std::ifstream in(file, std::ios::binary);
    if (!in) return badInput(file.string(), "", "cannot open the file");
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                          std::istreambuf_iterator<char>());
    return parseModel(bytes, ext, file.string(), file.parent_path(), options);
}

}  // namespace pcvr::mesh
