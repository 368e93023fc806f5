#include "mesh/Placement.h"

#include "core/RayBox.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcvr::mesh {

glm::dmat3 rotationOf(const glm::dvec3& deg) {
    const glm::dvec3 r = glm::radians(deg);
    const double cx = std::cos(r.x), sx = std::sin(r.x);
    const double cy = std::cos(r.y), sy = std::sin(r.y);
    const double cz = std::cos(r.z), sz = std::sin(r.z);
    // Columns of each: glm is column-major.
    const glm::dmat3 rx(1, 0, 0, 0, cx, sx, 0, -sx, cx);
    const glm::dmat3 ry(cy, 0, -sy, 0, 1, 0, sy, 0, cy);
    const glm::dmat3 rz(cz, sz, 0, -sz, cz, 0, 0, 0, 1);
    return rz * ry * rx;
}

ModelFrame frameOf(const Model& model, const Placement& placement) {
    ModelFrame f;
    f.linear = rotationOf(placement.rotationDeg) * placement.scale;
    f.origin = placement.origin + f.linear * model.center;
    return f;
}

Box3d worldBounds(const Chunk& chunk, const ModelFrame& frame) {
    Box3d box;
    for (int corner = 0; corner < 8; ++corner) {
        const glm::dvec3 local((corner & 1) ? chunk.boundsMax.x : chunk.boundsMin.x,
                               (corner & 2) ? chunk.boundsMax.y : chunk.boundsMin.y,
                               (corner & 4) ? chunk.boundsMax.z : chunk.boundsMin.z);
        box.extend(frame.origin + frame.linear * local);
    }
    return box;
}

std::optional<double> raycast(const Model& model, const Placement& placement, const Ray& ray,
                              double maxDistance) {
    if (!placement.visible || placement.scale <= 0.0 || model.chunks.empty()) return std::nullopt;
    // Into chunk space, where the vertices are: o' = R^T (o - origin) / s, d' = R^T d; a distance
    // t' there is s t' in the world.
    const ModelFrame frame = frameOf(model, placement);
    const glm::dmat3 toLocal = glm::transpose(rotationOf(placement.rotationDeg));
    const glm::dvec3 o = toLocal * (ray.origin - frame.origin) / placement.scale;
    const glm::dvec3 d = toLocal * ray.direction;
    double best = maxDistance / placement.scale;
    bool hit = false;
    for (const Chunk& chunk : model.chunks) {
        Box3d box;
        box.extend(glm::dvec3(chunk.boundsMin));
        box.extend(glm::dvec3(chunk.boundsMax));
        if (!rayBoxEntry(Ray{o, d}, box, best)) continue;
        const Lod& full = chunk.lods.front();
        const Vertex* v = model.vertices.data() + chunk.baseVertex;
        const std::uint32_t* idx = model.indices.data() + full.firstIndex;
        for (std::uint32_t i = 0; i + 2 < full.indexCount; i += 3) {
            // Moller-Trumbore in double, both faces.
            const glm::dvec3 a(v[idx[i]].position), b(v[idx[i + 1]].position),
                c(v[idx[i + 2]].position);
            const glm::dvec3 e1 = b - a, e2 = c - a;
            const glm::dvec3 p = glm::cross(d, e2);
            const double det = glm::dot(e1, p);
            if (std::abs(det) < 1e-300) continue;
            const double inv = 1.0 / det;
            const glm::dvec3 s = o - a;
            const double u = glm::dot(s, p) * inv;
            if (u < 0.0 || u > 1.0) continue;
            const glm::dvec3 q = glm::cross(s, e1);
            const double w = glm::dot(d, q) * inv;
            if (w < 0.0 || u + w > 1.0) continue;
            const double t = glm::dot(e2, q) * inv;
            if (t >= 0.0 && t < best) {
                best = t;
                hit = true;
            }
        }
    }
    if (!hit) return std::nullopt;
    return best * placement.scale;
}

}  // namespace pcvr::mesh
