#pragma once
// See-through lenses (RenderSettings::lens, docs/layers.md "Lens"): where a lens lies in one
// view, as the "lens" pass draws it, and which depths it covers along a pixel's ray.

#include "core/Math.h"
#include "render/RenderSettings.h"

#include <optional>

namespace pcvr::render {

/** A lens as one eye sees it: eye space (x right, y up, looking down -z), metres, floats for
 *  the GPU, formed from the world in double. */
struct EyeLens {
    LensShape shape = LensShape::Sphere;
    glm::vec3 centre{0.0f};
    glm::mat3 eyeToBox{1.0f};  ///< Box: eye-space directions into the box's axes
    float radiusM = 0.0f;
};
EyeLens eyeLens(const Lens& lens, const View& view);

/** The reverse-Z depths (near / distance along the view axis) the lens covers along the ray
 *  through pixel (x, y) of view, in pixels from the bottom-left corner (GL's; a pixel's centre
 *  is at +0.5): {nearer, farther}, the nearer above 1 where the lens reaches the eye, the
 *  farther 0 where it goes on to infinity (a cone); nullopt where the ray misses it. A context
 *  fragment whose depth lies within is left out. Double precision: the pass computes the same
 *  in float. */
std::optional<glm::dvec2> lensDepthRange(const Lens& lens, const View& view, glm::dvec2 pixel);

/** Whether the point (world) lies inside the lens as seen from an eye at eyeWorld: the test
 *  lensDepthRange makes for the pixel the point falls on (the ray from the eye through the
 *  point enters the lens before it and leaves after it), in double. A sphere or box is the same
 *  from every eye; a cone is that eye's own. Picks through the lens skip such context points. */
bool lensContains(const Lens& lens, const glm::dvec3& eyeWorld, const glm::dvec3& pointWorld);

}  // namespace pcvr::render
