#pragma once
// What a cloud's coordinates are in metres: the linear units of its CRS (or a scene's override),
// and, for geographic (degrees) and geocentric (ECEF) coordinates, the local metric frame the
// session views them in (geo/LocalFrame.h: east-north-up metres through PROJ).

#include "cloud/io/Reader.h"
#include "cloud/io/Transformed.h"
#include "core/Math.h"
#include "geo/LocalFrame.h"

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

/** One cloud's units as a session uses them. World coordinates are the cloud's own, except in a
 *  local frame (geographic and geocentric clouds), where they are metres east, north and up. */
struct CloudUnits {
    double unitToMetre = 1.0;          ///< metres per world unit along x and y
    double verticalUnitToMetre = 1.0;  ///< metres per world unit along z
    /** The file's own unit, as its CRS or the scene names it: "metre", "foot", "US survey
     *  foot", "degree"; "metre" (assumed) when neither says. */
    std::string name = "metre";
    /** Where the units came from: "crs" (the file's), "scene" (clouds[].units) or "assumed"
     *  (no CRS, or one without linear units: metres). */
    std::string source = "assumed";
    /** Set for geographic and geocentric coordinates: the frame the points were moved into
     *  (world units are then metres); its toCrs writes measurements back in the file's CRS. */
    std::optional<geo::LocalFrame> localFrame;
    /** Set where the CRS's vertical unit differs from its horizontal one: the file's z times
     *  this is z in the horizontal unit (file vertical / horizontal metres), world z. Plain files
     *  are read so, stores are built so (docs/store.md); verticalUnitToMetre is then
     *  unitToMetre. Measurements go back to the CRS's z by dividing by it. */
    double zScale = 1.0;
};

/** The units of a cloud with this header and the scene's override; what they make the session
 *  do (a local frame, z scaled) is logged once per file, naming file. Geographic and geocentric
 *  clouds get a local frame (of the header's CRS, WGS 84 where only its units are known) about
 *  the centre of centreBounds, in the file's coordinates; coordinates that cannot be of such a
 *  CRS (degrees beyond +-540/90, ECEF far from the Earth's surface) are viewed as metres. */
CloudUnits resolveUnits(const cloud::CloudHeader& header,
                        const std::optional<UnitsOverride>& override, const Box3d& centreBounds,
                        const std::string& file);

}  // namespace pcvr::session
