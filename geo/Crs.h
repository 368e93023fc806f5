#pragma once
// Coordinate reference systems through PROJ (libproj): what a file's CRS is (its name, EPSG code,
// kind, horizontal and vertical units), read from any text PROJ reads (OGC WKT1 and its ESRI
// dialect, WKT2, PROJJSON, "EPSG:n", "EPSG:h+v") or built from an EPSG code.

#include "core/Result.h"

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pcvr::geo {

/** What the horizontal part of a CRS is (of a compound CRS: its first sub-CRS). */
enum class CrsKind {
    Projected,    ///< x, y are lengths on a map projection
    Geographic,   ///< x, y are longitude and latitude (angles), z a height
    Geocentric,   ///< x, y, z are Earth-centred, Earth-fixed lengths (ECEF)
    Vertical,     ///< only heights: x, y have no stated unit
    Engineering,  ///< a local, unreferenced frame of lengths
};

/** "projected", "geographic", "geocentric", "vertical", "engineering". */
const char* kindName(CrsKind kind);

/** A unit as PROJ names it, with its size: metres per unit for lengths, radians per unit for
 *  angles. */
struct Unit {
    std::string name;   ///< "metre", "foot", "US survey foot", "degree"; "" when unknown
    double toSi = 0.0;  ///< metres or radians per unit; 0 when unknown
};

/** The ellipsoid of a geodetic datum. */
struct Ellipsoid {
    double semiMajorM = 0.0;
    double inverseFlattening = 0.0;  ///< 0 for a sphere
};

/** One CRS as pcvr uses it. Plain data: copy freely, from any thread. */
struct Crs {
    std::string name;                 ///< as the CRS names itself (a compound CRS: the whole)
    std::optional<int> epsg;          ///< the EPSG code the definition names (of a compound CRS
                                      ///< without one: its horizontal part's); nullopt without one
    std::optional<int> verticalEpsg;  ///< the EPSG code of its vertical part, where named
    CrsKind kind = CrsKind::Projected;
    bool compound = false;         ///< a horizontal and a vertical CRS
    std::string verticalName;      ///< the vertical CRS's name; "" without one
    Unit horizontal;               ///< of x and y: a length, or an angle for geographic CRSs
    Unit vertical;                 ///< of z: always a length (0 when unknown)
    bool verticalAssumed = false;  ///< no vertical unit stated: the horizontal one (metres for
                                   ///< geographic CRSs) is assumed
    std::optional<Ellipsoid> ellipsoid;  ///< of geographic and geocentric CRSs (and projected)
    double primeMeridianDeg = 0.0;       ///< longitude of its prime meridian east of Greenwich
    /** OGC WKT1 (GDAL's dialect, the one LAS 1.4 and COPC readers take) stating this CRS, for
     *  writers of formats that carry only WKT: set by crsFromGeoKeys where PROJ can state the
     *  keys' CRS with the same kind and units (the units the keys override put into its
     *  coordinate systems); empty otherwise, and for a parsed definition (its own text). */
    std::string wkt;
    /** Inconsistencies met and resolved (a unit named "US survey foot" with the factor 1: the
     *  name wins), each a sentence without the file's name. */
    std::vector<std::string> warnings;

    bool geographic() const { return kind == CrsKind::Geographic; }
    bool geocentric() const { return kind == CrsKind::Geocentric; }
};

/** Parses a CRS definition. WKT is read leniently (PROJ's STRICT=NO), as files in the wild are
 *  written; a WKT1 vertical CRS nested inside a projected one (libLAS wrote these) is read as the
 *  compound CRS it means. Results are cached per text for the life of the process (thread-safe).
 *  BadInput (file and where empty) with PROJ's reason when PROJ cannot read it or it is no CRS. */
Result<Crs> parseCrs(std::string_view definition);

/** The CRS of an EPSG code (projected, geographic, geocentric, vertical or compound), from
 *  PROJ's database; BadInput for codes it does not know. Cached like parseCrs. */
Result<Crs> crsFromEpsg(int code);

/** The EPSG length unit of this code (9001 metre, 9002 foot, 9003 US survey foot...) from PROJ's
 *  database; nullopt for codes that are no length unit. */
std::optional<Unit> linearUnitOfEpsg(int code);

/** The EPSG angle unit of this code (9102 degree, 9101 radian, 9105 grad...); nullopt for codes
 *  that are no angle unit. */
std::optional<Unit> angularUnitOfEpsg(int code);

/** The name of PROJ's length unit of this many metres ("metre", "foot", "US survey foot", ...,
 *  preferring these three); "" when none matches to 1e-9 relative. */
std::string linearUnitName(double metres);

}  // namespace pcvr::geo
