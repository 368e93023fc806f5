#include "cloud/io/detail/LasCrs.h"

#include "cloud/io/detail/LasFormat.h"
#include "core/LogOnce.h"
#include "geo/GeoKeys.h"

#include <array>
#include <cstring>
#include <fstream>
#include <vector>

namespace pcvr::cloud {

LinearUnits linearUnitsOf(const geo::Crs& crs) {
    LinearUnits u;
    u.geographic = crs.geographic();
    u.geocentric = crs.geocentric();
    u.horizontalName = crs.horizontal.name;
    if (!crs.geographic() && crs.horizontal.toSi > 0.0) u.horizontalM = crs.horizontal.toSi;
    u.verticalName = crs.vertical.name;
    if (crs.vertical.toSi > 0.0) u.verticalM = crs.vertical.toSi;
    u.verticalAssumed = crs.verticalAssumed;
    return u;
}

namespace detail {

void describeFileCrs(const std::string& file, const geo::Crs& crs, CloudHeader& header) {
    for (const std::string& w : crs.warnings) logWarnOnce(file + ": CRS: " + w);
    header.crsName = crs.name;
    header.units = linearUnitsOf(crs);
    header.crsInfo = crs;
}

namespace {

template <typename T>
T loadLe(const unsigned char* p) {
    T v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

/** Reads size bytes at offset; false on a short read. */
bool readAt(std::istream& in, std::uint64_t offset, unsigned char* dst, std::size_t size) {
    in.clear();
    in.seekg(static_cast<std::streamoff>(offset));
    in.read(reinterpret_cast<char*>(dst), static_cast<std::streamsize>(size));
    return static_cast<std::size_t>(in.gcount()) == size;
}

constexpr std::uint16_t kGeoDoubleParamsId = 34736;
constexpr std::uint16_t kGeoAsciiParamsId = 34737;
// CRS records are short (a WKT string, a few dozen GeoTIFF keys); a longer one is not read.
constexpr std::uint64_t kMaxCrsRecordBytes = std::uint64_t{1} << 20;

/** The CRS records of a file (LASF_Projection VLRs and EVLRs) as far as they could be read. */
struct CrsRecords {
    bool present = false;  // a GeoKeyDirectory or WKT record
    std::string keys, doubles, ascii, wkt;

    static bool wanted(const unsigned char* userId, std::uint16_t id) {
        return std::memcmp(userId, las::kProjectionUserId, sizeof las::kProjectionUserId) == 0 &&
               (id == las::kGeoKeyDirectoryId || id == kGeoDoubleParamsId ||
                id == kGeoAsciiParamsId || id == las::kWktId);
    }
    void keep(std::uint16_t id, std::string body) {
        present = present || id == las::kGeoKeyDirectoryId || id == las::kWktId;
        std::string& slot = id == las::kGeoKeyDirectoryId ? keys
                            : id == kGeoDoubleParamsId    ? doubles
                            : id == kGeoAsciiParamsId     ? ascii
                                                          : wkt;
        if (slot.empty()) slot = std::move(body);  // the first of duplicates counts
    }
};

/** Reads size bytes at offset into a string; false on a short read. */
bool readBody(std::istream& in, std::uint64_t offset, std::uint64_t size, std::string& out) {
    out.resize(static_cast<std::size_t>(size));
    return readAt(in, offset, reinterpret_cast<unsigned char*>(out.data()), out.size());
}

// The VLRs and EVLRs are only looked at for CRS records. A malformed record chain does not make
// the points unreadable, so it ends the walk with a warning instead of failing the file.
void findCrsInVlrs(std::istream& in, const std::string& name, std::uint64_t headerSize,
                   std::uint32_t vlrCount, std::uint64_t pointOffset, CrsRecords& crs) {
    std::uint64_t at = headerSize;
    for (std::uint32_t i = 0; i < vlrCount; ++i) {
        std::array<unsigned char, las::kVlrHeaderSize> h{};
        if (at + h.size() > pointOffset || !readAt(in, at, h.data(), h.size())) {
            logWarnOnce(name + ": byte " + std::to_string(at) + ": VLR " + std::to_string(i) +
                        " of " + std::to_string(vlrCount) +
                        " runs past the point data; ignoring the rest");
            break;
        }
        const auto id = loadLe<std::uint16_t>(h.data() + las::kVlrRecordId);
        const std::uint64_t length = loadLe<std::uint16_t>(h.data() + las::kVlrLength);
        if (CrsRecords::wanted(h.data() + las::kVlrUserId, id) &&
            at + h.size() + length <= pointOffset) {
            std::string body;
            if (readBody(in, at + h.size(), length, body)) crs.keep(id, std::move(body));
        }
        at += h.size() + length;
    }
}

void findCrsInEvlrs(std::istream& in, const std::string& name, std::uint64_t start,
                    std::uint32_t count, std::uint64_t fileSize, CrsRecords& crs) {
    std::uint64_t at = start;
    for (std::uint32_t i = 0; i < count; ++i) {
        std::array<unsigned char, las::kEvlrHeaderSize> h{};
        if (at > fileSize || fileSize - at < h.size() || !readAt(in, at, h.data(), h.size())) {
            logWarnOnce(name + ": byte " + std::to_string(at) + ": EVLR " + std::to_string(i) +
                        " of " + std::to_string(count) +
                        " runs past the end of the file; ignoring the rest");
            return;
        }
        const auto id = loadLe<std::uint16_t>(h.data() + las::kVlrRecordId);
        const auto length = loadLe<std::uint64_t>(h.data() + las::kVlrLength);
        if (CrsRecords::wanted(h.data() + las::kVlrUserId, id) &&
            length <= fileSize - at - h.size()) {
            std::string body;
            if (length > kMaxCrsRecordBytes)
                logWarnOnce(name + ": byte " + std::to_string(at) + ": CRS record of " +
                            std::to_string(length) + " bytes is too long to read; ignored");
            else if (readBody(in, at + h.size(), length, body))
                crs.keep(id, std::move(body));
        }
        if (length > fileSize) break;  // the next check would fail anyway; avoids overflow
        at += h.size() + length;
    }
}

/** The CRS from the records, through PROJ: the WKT where there is one (OGC WKT1, WKT2, or
 *  PROJJSON, which LAS does not define but PROJ reads in the same record), else the GeoTIFF keys.
 *  Every warning is said once per file and process (logWarnOnce): a command opens a file several
 *  times. */
void describeCrs(const std::string& name, const CrsRecords& r, CloudHeader& header) {
    const auto bytes = [](const std::string& s) {
        return std::span<const unsigned char>(reinterpret_cast<const unsigned char*>(s.data()),
                                              s.size());
    };
    std::string wktProblem;
    if (!r.wkt.empty()) {
        auto crs = geo::parseCrs(r.wkt);
        if (crs) {
            header.crsWkt = r.wkt.substr(0, r.wkt.find('\0'));
            describeFileCrs(name, *crs, header);
            return;
        }
        wktProblem = crs.error().what;
    }
    if (!r.keys.empty()) {
        auto crs = geo::crsFromGeoKeys(bytes(r.keys), bytes(r.doubles), r.ascii);
        if (crs) {
            if (!wktProblem.empty())
                logWarnOnce(name + ": CRS: " + wktProblem + "; the GeoTIFF keys are used");
            header.crsWkt = crs->wkt;
            describeFileCrs(name, *crs, header);
            return;
        }
        if (wktProblem.empty()) wktProblem = crs.error().what;
    }
    if (!wktProblem.empty())
        logWarnOnce(name + ": CRS: " + wktProblem + "; its units are unknown (metres assumed)");
    else if (header.crs)
        logWarnOnce(name +
                    ": a WKT CRS is flagged but no CRS record is there; its units are "
                    "unknown (metres assumed)");
}

}  // namespace

void readLasCrs(std::istream& in, const std::string& name, std::span<const unsigned char> header,
                std::uint64_t headerSize, std::uint64_t pointOffset, std::uint64_t fileSize,
                CloudHeader& out) {
    if (header.size() < las::kHeaderSize12) return;
    const int minor = header[las::kVersionMinor];
    const std::uint16_t encoding = loadLe<std::uint16_t>(header.data() + las::kGlobalEncoding);
    const std::uint32_t vlrCount = loadLe<std::uint32_t>(header.data() + las::kVlrCount);
    CrsRecords crs;
    findCrsInVlrs(in, name, headerSize, vlrCount, pointOffset, crs);
    if (minor >= 4 && header.size() >= las::kEvlrCount + 4) {
        const auto evlrStart = loadLe<std::uint64_t>(header.data() + las::kEvlrStart);
        const auto evlrCount = loadLe<std::uint32_t>(header.data() + las::kEvlrCount);
        if (evlrCount > 0) findCrsInEvlrs(in, name, evlrStart, evlrCount, fileSize, crs);
    }
    out.crs = (minor >= 4 && (encoding & las::kGlobalEncodingWkt) != 0) || crs.present;
    describeCrs(name, crs, out);
    in.clear();
}

}  // namespace detail
}  // namespace pcvr::cloud
