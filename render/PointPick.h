#pragma once
// Picking along a controller's ray. Two answers: a scan point (pickPoint: an index pass lists the
// points in a window around the ray, and nearestScanPoint chooses one of them, reported at its
// exact coordinates) or the splat surface (pick: a small orthographic, depth-only render of the
// points looking down the ray, the depth at the window's centre on the ray's axis). Both have a
// precision that does not depend on the distance (the window is the same width near and far).

#include "core/Math.h"
#include "core/Result.h"
#include "render/RenderPass.h"
#include "render/gl/Gl.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace pcvr::render {

/** A see-through lens a pick looks through (docs/layers.md, "Lens"): the points of the layers
 *  whose bit layers sets (lensLayerMask: the context layers; bit 31, points in no layer: every
 *  point of a scene without layers) that lie inside lens as seen from eyeWorld (lensContains)
 *  answer no pick, as the points pass leaves them out of that eye's frame. */
struct PickLens {
    Lens lens;
    glm::dvec3 eyeWorld{0.0};
    std::uint32_t layers = 0;
};

/** One pick: the ray (world, unit direction), the half-width of the square window around it
 *  and the farthest distance along it, metres. */
struct PickQuery {
    Ray rayWorld;
    double radiusM = 0.01;
    double maxDistanceM = 1000.0;
    /** Bit l set: the points of layer l (RenderSettings::layers, hidden ones: hiddenLayerMask)
     *  answer no pick; a point in no layer always may. */
    std::uint32_t hiddenLayers = 0;
    /** The lens the pick looks through; nullopt: none. The pick pass tests the plain clouds'
     *  points in float (shaders/pick_lens.glsl); pick points are the caller's to leave out
     *  (StoreClouds::pickPoints does, in double: lensSkips). */
    std::optional<PickLens> lens;
};

/** Whether a point of layer (kNoLayer: none) at pointWorld is left out of picks by lens
 *  (PickLens): in double, render/Lens.h's lensContains. */
bool lensSkips(const PickLens& lens, std::uint8_t layer, const glm::dvec3& pointWorld);

/** A point handed to the pick pass by position (a store's, StoreClouds::pickPoints), with the
 *  spacing of the points around it, metres. */
struct PickPoint {
    glm::dvec3 position{0.0};
    double spacingM = 0.0;
};

/** The scan point a pick chooses among candidates (all points, exact coordinates, each with
 *  the spacing of the points around it): the real point nearest the ray in the window, nearest
 *  along the ray first, then nearest to the ray's axis (docs/interaction.md, "Picks"):
 *  - the window: points at most maxDistanceM along the ray, in front of its origin, and within
 *    max(radiusM, their spacing) of its axis (a window narrower than the points' spacing still
 *    meets their surface);
 *  - the front surface: from the point nearest along the ray, every next one (in order along
 *    the ray) that lies within kSurfaceGapSpacings of their spacings beyond the last one taken;
 *  - the depth where the axis meets it: the plane t = c + g . (x, y) fitted by least squares to
 *    the front surface's depths t over their offsets (x, y) across the axis, at (0, 0), kept
 *    within the front surface's depths (fewer than three points or points on one line: the
 *    depth of the point nearest the axis), so an oblique surface is met where the axis meets
 *    it, not at its nearest edge in the window;
 *  - the answer: among the points of the front surface within kBandSpacings of their spacing
 *    of that depth (the tolerance band: a surface has many points at nearly the same depth),
 *    the one nearest to the axis; where the band is empty, the front surface's point nearest
 *    to where the axis meets it. Ties go to the point nearer along the ray, then to the
 *    smaller x, y, z: every run answers alike.
 *  nullopt when the window holds no point. Pure: no GL. */
std::optional<PickPoint> nearestScanPoint(const PickQuery& query,
                                          std::span<const PickPoint> candidates);
/** Consecutive depths (along the ray) of one surface differ by at most this many spacings. */
inline constexpr double kSurfaceGapSpacings = 2.0;
/** Half-width of the tolerance band about the surface's depth, in spacings. */
inline constexpr double kBandSpacings = 0.5;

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

    /** The scan point nearest the ray (nearestScanPoint) among the plain clouds' points in the
     *  window and the given points (a store's, StoreClouds::pickPoints), at its exact
     *  coordinates: positions[i] holds clouds[i]'s points as loaded (world, double), index for
     *  index with its GPU points (an empty span leaves the cloud out). The plain clouds' points
     *  in the window are listed by a draw of their points ("pick.index", rasterisation off)
     *  into an index buffer (at most
     *  kIndexCapacity; a fuller window is narrowed to the depths nearest the ray's origin until
     *  it fits), read back and looked up in positions; nothing is rasterised. Where the index
     *  program cannot be built (a driver without storage buffers in the vertex stage; logged
     *  once) the surface point answers, with spacing 0. */
    std::optional<PickPoint> pickPoint(const PickQuery& query,
                                       std::span<const GpuCloud* const> clouds,
                                       std::span<const std::span<const glm::dvec3>> positions,
                                       std::span<const PickPoint> points = {});
    /** Indices the index pass holds at once. */
    static constexpr std::uint32_t kIndexCapacity = 1u << 20;

    /** Wall time of the last pick (either kind), draw and read-back, ms. */
    double lastMs() const { return mLastMs; }
    int sizePx() const { return mSizePx; }

  private:
    PointPick() = default;

    int mSizePx = 0;
    /** The plain clouds' points in the window, (cloud, index) in no order; false when the
     *  index program failed (logged once). */
    bool listPoints(const PickQuery& query, std::span<const GpuCloud* const> clouds,
                    std::span<const std::span<const glm::dvec3>> positions,
                    std::vector<glm::uvec2>& out);

    gl::Program mProgram;
    gl::Program mIndexProgram;  ///< made at the first pickPoint() with plain clouds
    gl::Buffer mHits;           ///< header (count, nearest depth bits), then kIndexCapacity uvec2
    bool mIndexFailed = false;
    gl::Texture mDepth;
    gl::Framebuffer mFramebuffer;
    gl::Buffer mPoints;  ///< pick points' float offsets from the ray's origin
    gl::VertexArray mPointsArray;
    std::size_t mPointsCapacity = 0;
    std::vector<float> mReadback;
    double mLastMs = 0.0;
};

}  // namespace pcvr::render
