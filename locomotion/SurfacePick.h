#pragma once
// Where a ray meets the scene's surface, for snapping teleport and dash targets onto it.
// locomotion/ asks through this interface only; the renderer or the point data answers.

#include "core/Math.h"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <vector>

namespace pcvr::locomotion {

/** Answers "what surface does this world-space ray hit first?". */
class SurfacePick {
  public:
    virtual ~SurfacePick() = default;
    /** The world position (metres, Z up) the ray hits, or nullopt where it hits nothing.
     *  ray.direction is unit length. Called at most once per frame. */
    virtual std::optional<glm::dvec3> pick(const Ray& rayWorld) = 0;
};

/** A pick from point data: the points within radiusM of the ray (perpendicular distance), in
 *  front of its origin and at most maxDistanceM along it, stand for the surface; the hit is the
 *  one of them nearest the origin along the ray, returned as the point itself. Taking the nearest
 *  along the ray rather than the nearest to the ray's axis keeps points that lie behind the hit
 *  surface (and so are hidden) from being chosen.
 *
 *  Points are sorted along a Morton curve into blocks of kBlockPoints with a bounding box each;
 *  a pick tests the blocks' boxes first and visits blocks nearest first, so it touches only the
 *  blocks the ray passes near. Construction is O(n log n); memory is 24 bytes per point. */
class PointSetPick final : public SurfacePick {
  public:
    static constexpr std::size_t kBlockPoints = 256;

    /** Copies the points (world metres) and their tags (empty, or one per point: a group such
     *  as the point's data layer, below 32 or none). radiusM > 0 and maxDistanceM > 0 by
     *  contract; non-finite points are dropped. */
    PointSetPick(std::span<const glm::dvec3> pointsWorld, double radiusM,
                 double maxDistanceM = std::numeric_limits<double>::infinity(),
                 std::span<const std::uint8_t> tags = {});

    std::optional<glm::dvec3> pick(const Ray& rayWorld) override;
    /** From the next pick on, points whose tag t has bit t of mask set are no surface (a
     *  hidden layer's); tags of 32 and above never are. 0: every point is. */
    void setHiddenTags(std::uint32_t mask) { mHiddenTags = mask; }
    /** From the next pick on, the points for which skip(point, tag) holds are no surface either
     *  (the points a see-through lens masks; tag 255 where the points carry none); empty: none
     *  are skipped. Called for the points near the ray only. */
    void setSkip(std::function<bool(const glm::dvec3&, std::uint8_t)> skip) {
        mSkip = std::move(skip);
    }

    std::size_t size() const { return mPoints.size(); }
    double radiusM() const { return mRadiusM; }

  private:
    struct Block {
        Box3d bounds;  ///< of the block's points, grown by the radius
        std::size_t begin = 0;
        std::size_t end = 0;
    };

    std::vector<glm::dvec3> mPoints;
    std::vector<std::uint8_t> mTags;  ///< empty, or one per mPoints
    std::uint32_t mHiddenTags = 0;
    std::function<bool(const glm::dvec3&, std::uint8_t)> mSkip;
    std::vector<Block> mBlocks;
    double mRadiusM;
    double mMaxDistanceM;
};

}  // namespace pcvr::locomotion
