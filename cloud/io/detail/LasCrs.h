#pragma once
// The coordinate reference system of a LAS file, reduced to its name and linear units: from the
// GeoTIFF keys (GeoKeyDirectory, GeoDoubleParams, GeoAsciiParams records) or from OGC WKT
// (WKT1, as LAS 1.4 writers store it, and the WKT2 keywords PROJCRS/GEOGCRS/COMPOUNDCRS).

#include "cloud/io/Reader.h"

#include <cstdint>
#include <fstream>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace pcvr::cloud::detail {

/** What a CRS says about itself that the reader reports. */
struct CrsSummary {
    std::string name;  ///< the CRS's own name; may be empty
    LinearUnits units;
    std::vector<std::string> warnings;  ///< inconsistencies met (a unit's name against its factor)
};

/** From the GeoTIFF records' payloads (as little-endian bytes; doubles and ascii may be empty).
 *  nullopt when the key directory is malformed or holds no key that names a CRS. */
std::optional<CrsSummary> crsFromGeoTiff(std::span<const unsigned char> keys,
                                         std::span<const unsigned char> doubles,
                                         std::string_view ascii);

/** The name of a known linear unit of this many metres ("metre", "foot", "US survey foot", ...);
 *  empty when none matches to 1e-9. */
std::string linearUnitName(double metres);

/** From OGC WKT text; nullopt when it does not parse or names no CRS. */
std::optional<CrsSummary> crsFromWkt(std::string_view wkt);

/** Walks the CRS records of a LAS or LAZ file (LASF_Projection VLRs after the header and, for LAS
 *  1.4, EVLRs) and sets out.crs, out.crsName and out.units. header holds the file's first bytes
 *  (the public header block, at least 227 bytes); a broken record chain ends the walk with a
 *  warning naming the file, as does a CRS that does not parse. */
void readLasCrs(std::ifstream& in, const std::string& name, std::span<const unsigned char> header,
                std::uint64_t headerSize, std::uint64_t pointOffset, std::uint64_t fileSize,
                CloudHeader& out);

/** Metres per unit for a unit name as WKT and GeoTIFF citations write it ("metre", "foot",
 *  "US survey foot", "foot_us", "ftUS", ...); nullopt for names it does not know. */
std::optional<double> metresPerUnitNamed(std::string_view name);

}  // namespace pcvr::cloud::detail
