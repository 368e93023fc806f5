#include "app/session/SessionMeshes.h"

#include "core/Log.h"

#include <chrono>

namespace pcvr::session {

Result<SessionMeshes> SessionMeshes::load(const Scene& scene, double unitToMetre,
                                          render::StereoRenderer& renderer) {
    SessionMeshes s;
    for (const SceneMesh& m : scene.meshes) {
        const auto start = std::chrono::steady_clock::now();
        mesh::LoadOptions options;
        options.up = m.up;
        auto model = mesh::loadModel(m.path, options);
        if (!model) return model.error();
        mesh::Placement placement = m.placement;
        placement.scale *= m.unitToMetre.value_or(1.0) / unitToMetre;
        auto shared = std::make_shared<const mesh::Model>(std::move(model).value());
        auto id = renderer.addMesh(shared, placement);
        if (!id) return id.error();
        s.triangles += shared->triangles();
        std::size_t levels = 0;
        for (const mesh::Chunk& c : shared->chunks) levels = std::max(levels, c.lods.size());
        logInfo(m.path.string() + ": " + std::to_string(shared->triangles()) + " triangles in " +
                std::to_string(shared->chunks.size()) + " chunks, up to " + std::to_string(levels) +
                " levels, read in " +
                std::to_string(std::chrono::duration<double, std::milli>(
                                   std::chrono::steady_clock::now() - start)
                                   .count()) +
                " ms");
        s.models.push_back(std::move(shared));
        s.placements.push_back(placement);
        s.ids.push_back(*id);
    }
    return s;
}

std::optional<double> SessionMeshes::raycast(const Ray& ray, double maxDistance) const {
    std::optional<double> best;
    for (std::size_t i = 0; i < models.size(); ++i) {
        const auto t = mesh::raycast(*models[i], placements[i], ray, best.value_or(maxDistance));
        if (t) best = t;
    }
    return best;
}

}  // namespace pcvr::session
