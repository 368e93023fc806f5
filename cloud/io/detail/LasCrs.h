#pragma once
// The coordinate reference system of a LAS file: its CRS records found (LASF_Projection VLRs and
// EVLRs) and handed to PROJ through geo/ (the WKT record, else the GeoTIFF keys).

#include "cloud/io/Reader.h"

#include <cstdint>
#include <istream>
#include <span>
#include <string>

namespace pcvr::cloud::detail {

/** Sets header's crsName, units and crsInfo from a CRS a file carries; logs the CRS's warnings
 *  once per file (logWarnOnce), naming file. */
void describeFileCrs(const std::string& file, const geo::Crs& crs, CloudHeader& header);

/** Walks the CRS records of a LAS or LAZ file (LASF_Projection VLRs after the header and, for LAS
 *  1.4, EVLRs) and sets out.crs, out.crsName and out.units. header holds the file's first bytes
 *  (the public header block, at least 227 bytes); sets out.crsInfo too. A broken record chain ends
 * the walk with a warning naming the file, as does a CRS that does not parse. */
void readLasCrs(std::istream& in, const std::string& name, std::span<const unsigned char> header,
                std::uint64_t headerSize, std::uint64_t pointOffset, std::uint64_t fileSize,
                CloudHeader& out);

}  // namespace pcvr::cloud::detail
