#pragma once
// A scene's mesh models loaded for a session: on the renderer, where the scene places them, and
// answering the tools' rays.

#include "app/session/Scene.h"
#include "core/Math.h"
#include "core/Result.h"
#include "mesh/Model.h"
#include "mesh/Placement.h"
#include "render/StereoRenderer.h"

#include <memory>
#include <optional>
#include <vector>

namespace pcvr::session {

struct SessionMeshes {
    /** Reads every model of scene.meshes (BadInput naming the file for a malformed one) and adds
     *  it to renderer, scaled from its units into world units (unitToMetre: metres per world
     *  unit, SessionClouds::unitToMetre). Needs the renderer's GL context current. */
    static Result<SessionMeshes> load(const Scene& scene, double unitToMetre,
                                      render::StereoRenderer& renderer);

    /** The distance along ray (world units) to the nearest triangle of a visible model within
     *  maxDistance; nullopt when none is met. */
    std::optional<double> raycast(const Ray& ray, double maxDistance) const;

    std::vector<std::shared_ptr<const mesh::Model>> models;
    std::vector<mesh::Placement> placements;  ///< in world units, one per model
    std::vector<render::MeshId> ids;
    std::uint64_t triangles = 0;  ///< full detail, all models
};

}  // namespace pcvr::session
