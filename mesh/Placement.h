#pragma once
// Where a model stands in the scene's world frame, how it looks there, and what a ray meets on
// it. Positions are formed in double, so a model at 5e6 m is placed to well below a millimetre.

#include "core/Math.h"
#include "mesh/Model.h"

#include <optional>

namespace pcvr::mesh {

/** A model's place in the world: world = origin + R * scale * modelPoint, with R the rotations
 *  about world x, then y, then z by rotationDeg (R = Rz * Ry * Rx). */
struct Placement {
    glm::dvec3 origin{0.0};  ///< world position of the model's (0, 0, 0), world units
    glm::dvec3 rotationDeg{0.0};
    double scale = 1.0;    ///< world units per model unit (> 0): the scene's scale and units
    float opacity = 1.0f;  ///< 0..1, multiplied with the materials' alpha; < 1 is translucent
    bool visible = true;   ///< false: neither drawn nor picked
};

/** R of a placement's rotationDeg. */
glm::dmat3 rotationOf(const glm::dvec3& rotationDeg);

/** A chunk space to world map: world = origin + linear * v for a vertex position v (relative to
 *  Model::center); linear is R * scale. */
struct ModelFrame {
    glm::dvec3 origin{0.0};
    glm::dmat3 linear{1.0};
};
ModelFrame frameOf(const Model& model, const Placement& placement);

/** The world box of a chunk's vertices under frame (the box of its eight corners). */
Box3d worldBounds(const Chunk& chunk, const ModelFrame& frame);

/** Where ray first meets a triangle of model (full detail, both faces) within maxDistance, as a
 *  distance along the ray (world units); nullopt when it meets none or placement is not
 *  visible. */
std::optional<double> raycast(const Model& model, const Placement& placement, const Ray& ray,
                              double maxDistance);

}  // namespace pcvr::mesh
