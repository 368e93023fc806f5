#pragma once
// GeoTIFF keys (the GeoKeyDirectory, GeoDoubleParams and GeoAsciiParams records a LAS file
// carries) decoded into a CRS. PROJ reads no GeoKeyDirectory, so this decoding stays pcvr's: the
// keys give EPSG codes (projected, geographic, geocentric and vertical CRS keys) or user-defined
// parameters, and PROJ builds the CRS of them.

#include "core/Result.h"
#include "geo/Crs.h"

#include <span>
#include <string_view>

namespace pcvr::geo {

/** The CRS of GeoTIFF keys, given the records' payloads as little-endian bytes (doubles and
 *  ascii may be empty). Units the keys state (ProjLinearUnits, ProjLinearUnitSize,
 *  GeogAngularUnits, VerticalUnits) override those of the EPSG CRS they name, as GeoTIFF says;
 *  the name is the keys' citation where they give one. A user-defined projection of a method the
 *  decoder does not know keeps its citation and units (all pcvr needs of a projected CRS).
 *  BadInput (no file) when the directory is malformed or holds no key that names a CRS. */
Result<Crs> crsFromGeoKeys(std::span<const unsigned char> keys,
                           std::span<const unsigned char> doubles, std::string_view ascii);

}  // namespace pcvr::geo
