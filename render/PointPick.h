#pragma once
// Picking along a controller's ray: a small orthographic, depth-only render of the points looking
// down the ray. Where the ray's centre meets a point the depth gives the targeted point, at a
// precision that does not depend on the distance (the window is the same width near and far).

#include "core/Math.h"
#include "core/Result.h"
#include "render/RenderPass.h"
#include "render/gl/Gl.h"

#include <memory>
#include <optional>
#include <span>

namespace pcvr::render {

/** One pick: the ray (world, unit direction), the half-width of the square window around it
 *  and the farthest distance along it, metres. */
struct PickQuery {
    Ray rayWorld;
    double radiusM = 0.01;
    double maxDistanceM = 1000.0;
};

/** A point handed to the pick pass by position (a store's, StoreClouds::pickPoints), with the
 *  spacing of the points around it, metres. */
struct PickPoint {
    glm::dvec3 position{0.0};
    double spacingM = 0.0;
};

/** The pick pass ("pick"). Points are drawn as round splats of 1.5 times their spacing (a
 *  plain cloud's, a pick point's), at least one pixel, so a surface has no holes the ray slips
 *  through; the answer is the covered pixel nearest the window's centre, its depth taken along
 *  the ray's axis. The window is drawn wider than the query's radius by the largest splat's
 *  radius (a splat reaching into it from outside counts), and wider still where the sparsest
 *  splats would be larger than the driver's largest point (they keep their size); only its
 *  pixels within the radius answer. Needs the GL context current that was current at create(); must
 * be destroyed before it. Not thread-safe. */
class PointPick {
  public:
    /** The window is sizePx x sizePx pixels (odd, >= 3: the ray's centre is a pixel's). Error
     *  with the shader's info log when the program fails. */
    static Result<std::unique_ptr<PointPick>> create(int sizePx = 63);
    ~PointPick();
    PointPick(const PointPick&) = delete;
    PointPick& operator=(const PointPick&) = delete;

    /** Draws clouds and points into the window, waits for it and reads it back. The world
     *  point on the ray's axis at the depth of the surface found, or nullopt when the window
     *  holds no point within (0, maxDistanceM]. points are uploaded into a buffer of the pass
     *  (made at the first pick with points, grown as needed). */
    std::optional<glm::dvec3> pick(const PickQuery& query, std::span<const GpuCloud* const> clouds,
                                   std::span<const PickPoint> points = {});

    /** Wall time of the last pick, draw and read-back, ms. */
    double lastMs() const { return mLastMs; }
    int sizePx() const { return mSizePx; }

  private:
    PointPick() = default;

    int mSizePx = 0;
    gl::Program mProgram;
    gl::Texture mDepth;
    gl::Framebuffer mFramebuffer;
    gl::Buffer mPoints;  ///< pick points' float offsets from the ray's origin
    gl::VertexArray mPointsArray;
    std::size_t mPointsCapacity = 0;
    std::vector<float> mReadback;
    double mLastMs = 0.0;
};

}  // namespace pcvr::render
