#pragma once
// The local metric frame pcvr views geographic and geocentric data in: east-north-up metres about
// a point on the ellipsoid, through PROJ (its cart and topocentric operations), and back.
//
// Why a local ENU frame rather than the UTM zone of the data's centre: it is a rigid motion of
// Earth-centred coordinates, so the straight-line distances, areas and angles measured in it are
// those of the data in 3D to the ellipsoid's precision (UTM scales lengths by up to 1.0004 inside
// a zone and more outside it); it is defined everywhere (poles, zone borders, data spanning
// zones); and Z is up at the origin for geographic and geocentric data alike. Its plane is
// tangent at the origin, so far from it the ground falls below z = 0 (about 8 m at 10 km), which
// a viewer of a few kilometres of scan does not see.

#include "core/Math.h"
#include "core/Result.h"
#include "geo/Crs.h"

#include <cstddef>
#include <memory>
#include <span>
#include <string>

namespace pcvr::geo {

/** A frame of metres east, north and up about a point on the ellipsoid, for coordinates of a
 *  geographic CRS (x longitude, y latitude in its angle unit, z height in its vertical unit, as
 *  LAS stores them whatever the CRS's axis order) or of a geocentric one (x, y, z in its unit).
 *  Heights in the frame are about the ellipsoid at the origin: a gravity-related height (a
 *  compound CRS's) is taken as ellipsoidal, which shifts z by the geoid's undulation but no
 *  length. Each copy owns its own PROJ context and operation: use one copy per thread. */
class LocalFrame {
  public:
    /** The frame of crs (geographic or geocentric, with an ellipsoid) about the point on the
     *  ellipsoid below centre (in crs's coordinates). BadInput when crs is of another kind or
     *  PROJ cannot build the operation. */
    static Result<LocalFrame> about(const Crs& crs, const glm::dvec3& centre);

    LocalFrame(const LocalFrame& other);
    LocalFrame& operator=(const LocalFrame& other);
    LocalFrame(LocalFrame&&) noexcept;
    LocalFrame& operator=(LocalFrame&&) noexcept;
    ~LocalFrame();

    /** A point of the CRS in the frame (metres); infinite coordinates where PROJ cannot transform
     *  it (a latitude beyond 90 degrees). */
    glm::dvec3 toLocal(const glm::dvec3& crsPoint) const;
    /** Points of the CRS moved into the frame in place; returns how many PROJ could not transform
     *  (those become infinite). */
    std::size_t toLocal(std::span<glm::dvec3> crsPoints) const;
    /** The inverse: a point of the frame back in the CRS's coordinates and units. */
    glm::dvec3 toCrs(const glm::dvec3& local) const;
    /** A box of the frame that holds the image of a box of the CRS: exact for geocentric CRSs (a
     *  rigid motion), for geographic ones from a grid of the box's points widened by more than
     *  the curvature between them. An empty box stays empty. */
    Box3d toLocal(const Box3d& crsBox) const;

    /** The origin's longitude and latitude (degrees, east of Greenwich) on the ellipsoid. */
    glm::dvec2 originDeg() const;
    /** The kind of CRS the frame is of (geographic or geocentric). */
    CrsKind kind() const;
    /** Text naming the frame exactly (its ellipsoid, origin, units): equal frames, equal text;
     *  for the names of cached stores. */
    std::string key() const;

  private:
    struct State;
    explicit LocalFrame(std::unique_ptr<State> state);
    std::unique_ptr<State> mState;
};

}  // namespace pcvr::geo
