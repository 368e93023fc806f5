#pragma once
// What a cloud's coordinates are in metres: the linear units of its CRS (or a scene's override),
// and, for geographic coordinates (degrees), the local metric frame the session views them in.

#include "cloud/io/Reader.h"
#include "core/Math.h"

#include <memory>
#include <optional>
#include <string>

namespace pcvr::session {

/** clouds[].units in a scene: what the scene says a cloud's coordinates are, over its CRS. */
struct UnitsOverride {
    double unitToMetre = 1.0;  ///< metres per coordinate unit, x, y and z; unused when geographic
    bool geographic = false;   ///< x, y are longitude and latitude in degrees, z metres
    std::string name;          ///< as the scene gave it ("foot", "0.3048")
};

/** A local east-north-up frame about a point given in longitude and latitude (degrees):
 *  equirectangular on the WGS 84 ellipsoid (the meridian and prime-vertical radii at the
 *  origin's latitude), in double. Within a few kilometres of the origin its distances are
 *  within 0.1 % of the ellipsoid's; z is kept, times the vertical unit. */
struct LocalFrame {
    glm::dvec2 originDeg{0.0};  ///< longitude, latitude of the frame's origin
    double metresPerDegLon = 0.0;
    double metresPerDegLat = 0.0;
    double verticalM = 1.0;  ///< metres per z unit

    /** The frame about (longitude, latitude) in degrees; latitude is clamped to +-89.9. */
    static LocalFrame about(glm::dvec2 originDeg, double verticalM);
    /** (longitude, latitude in degrees, z) to metres east, north of the origin and z metres. */
    glm::dvec3 toLocal(const glm::dvec3& lonLatZ) const;
    /** The inverse of toLocal: metres east, north and up back to longitude, latitude and z. */
    glm::dvec3 toGeographic(const glm::dvec3& local) const;
    /** The box of a box's points in the frame (exact: the mapping is affine per axis). */
    Box3d toLocal(const Box3d& lonLatZ) const;
};

/** One cloud's units as a session uses them. World coordinates are the cloud's own, except in a
 *  local frame (geographic clouds), where they are metres. */
struct CloudUnits {
    double unitToMetre = 1.0;          ///< metres per world unit along x and y
    double verticalUnitToMetre = 1.0;  ///< metres per world unit along z
    /** The file's own unit, as its CRS or the scene names it: "metre", "foot", "US survey
     *  foot", "degree"; "metre" (assumed) when neither says. */
    std::string name = "metre";
    /** Where the units came from: "crs" (the file's), "scene" (clouds[].units) or "assumed"
     *  (no CRS, or one without linear units: metres). */
    std::string source = "assumed";
    /** Set for geographic coordinates: the frame the points were moved into (world units are
     *  then metres). */
    std::optional<LocalFrame> localFrame;
    /** Set where the CRS's vertical unit differs from its horizontal one: the file's z times
     *  this is z in the horizontal unit (file vertical / horizontal metres). Plain files and the
     *  stores built of them are read so; verticalUnitToMetre is then unitToMetre. */
    double zScale = 1.0;
};

/** The units of a cloud with this header and the scene's override; warnings (geographic
 *  coordinates) and the z scale of a vertical unit that differs from the horizontal one are
 *  logged naming file. Geographic
 *  clouds get a local frame about the centre of centreBounds (longitude, latitude). */
CloudUnits resolveUnits(const cloud::CloudHeader& header,
                        const std::optional<UnitsOverride>& override, const Box3d& centreBounds,
                        const std::string& file);

/** A reader whose z comes out times zScale (positions and the header's bounds), its header's
 *  vertical unit then the horizontal one. */
std::unique_ptr<cloud::PointReader> withZScaled(std::unique_ptr<cloud::PointReader> reader,
                                                double zScale);

/** A reader whose points come out in a local frame (positions and the header's bounds). */
std::unique_ptr<cloud::PointReader> inLocalFrame(std::unique_ptr<cloud::PointReader> reader,
                                                 const LocalFrame& frame);

}  // namespace pcvr::session
