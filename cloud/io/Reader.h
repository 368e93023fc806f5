#pragma once
// Point cloud readers: one interface, chosen by file content and extension.

#include "cloud/io/Points.h"
#include "cloud/io/ValueRanges.h"
#include "core/ByteSource.h"
#include "core/Result.h"
#include "geo/Crs.h"

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pcvr::cloud {

/** How a LAZ file is compressed (its LASzip VLR and chunk table). */
struct LazInfo {
    std::string compressor;       ///< "pointwise chunked" (formats 0-5), "pointwise" (one stream,
                                  ///< LASzip 1.x) or "layered chunked" (formats 6-10)
    std::string laszipVersion;    ///< of the writer, "3.4r3"
    std::uint32_t chunkSize = 0;  ///< points per chunk; 0 when chunks vary in size
    std::uint64_t chunks = 0;
    std::vector<std::string> items;  ///< "POINT10 v2", "RGB12 v2", ...
};

/** A COPC file's info VLR and a summary of its hierarchy (the octree of LAZ chunks). */
struct CopcInfo {
    glm::dvec3 center{0.0};
    double halfSize = 0.0;  ///< of the root cube, in file units
    double spacing = 0.0;   ///< between points at the root level
    std::uint64_t rootHierarchyOffset = 0, rootHierarchySize = 0;
    double gpsTimeMin = 0.0, gpsTimeMax = 0.0;
    std::uint64_t hierarchyPages = 0;  ///< pages read (the root and the pages it links)
    std::uint64_t nodes = 0;           ///< nodes with points
    std::uint64_t nodePoints = 0;      ///< points the nodes hold together
    int maxLevel = -1;                 ///< deepest octree level with points
};

/** One scan of a file that holds several, each in its own frame (E57 data3D entries). */
struct ScanHeader {
    std::string name;                  ///< as the file names it; may be empty
    std::uint64_t declaredPoints = 0;  ///< records, invalid ones included
    bool spherical = false;            ///< range/azimuth/elevation rather than x/y/z
    Pose pose;                         ///< scan -> file coordinates, applied by the reader
    std::vector<std::string> fields;   ///< the record's fields as the file names them
};

/** The linear units of a file's CRS (LAS GeoTIFF keys or WKT, E57 coordinateMetadata), as
 *  PROJ names them: metres per coordinate unit. */
struct LinearUnits {
    std::optional<double> horizontalM;  ///< metres per x/y unit; nullopt when angular or unknown
    std::optional<double> verticalM;    ///< metres per z unit; nullopt when unknown
    std::string horizontalName;  ///< "metre", "foot", "US survey foot", "degree"; "" if unknown
    std::string verticalName;
    bool geographic = false;       ///< x/y are longitude and latitude (angles), not lengths
    bool geocentric = false;       ///< x/y/z are Earth-centred (ECEF) lengths: z is not up
    bool verticalAssumed = false;  ///< no vertical unit stated: the horizontal one (or metres for
                                   ///< a geographic CRS) is assumed
    /** z was multiplied by this as it was read, into the horizontal unit (cloud/io/Transformed.h):
     *  the CRS's own z is z / zScaled. 1 for files as they are. */
    double zScaled = 1.0;
};

/** The units of a CRS as a reader reports them. */
LinearUnits linearUnitsOf(const geo::Crs& crs);

/** What a file says about itself before any point is read. */
struct CloudHeader {
    std::string format;    ///< "LAS", "LAZ", "PLY", "PTS", "PTX", "XYZ", "CSV"
    std::string version;   ///< "1.4", "binary_little_endian 1.0", ... ; empty if none
    int pointFormat = -1;  ///< LAS point data format 0-10; -1 for other formats
    std::optional<std::uint64_t> declaredPoints;  ///< the count the header states, if it states one
    std::optional<Box3d> headerBounds;            ///< the box the header states, if it states one
    std::uint32_t attributes = 0;  ///< Attribute bits every point of the file carries
    int declaredColorDepth = 0;    ///< 8 or 16 where the type says so (PLY uchar/ushort); 0: detect
    bool crs = false;  ///< a coordinate reference system is present (LAS GeoTIFF/WKT VLR)
    std::vector<ScanHeader> scans;  ///< E57: every scan in file order; empty for other formats
    std::string crsName;            ///< the CRS's name where the file gives one (LAS, E57)
    /** The CRS as OGC WKT (LAS): the file's WKT record as it holds it, else the WKT PROJ writes
     *  for its GeoTIFF keys (geo::Crs::wkt; "" where it cannot state them); "" without a CRS. */
    std::string crsWkt;
    std::optional<LinearUnits> units;  ///< from the CRS (LAS, E57); nullopt without one
    /** The CRS as PROJ read it (kind, EPSG code, units, ellipsoid: what a local frame is built
     *  from); nullopt without one or when it does not parse. */
    std::optional<geo::Crs> crsInfo;
    std::optional<LazInfo> laz;    ///< LAZ files only
    std::optional<CopcInfo> copc;  ///< COPC files (LAZ with a COPC info VLR) only
};

/** Streams the points of one file in chunks of bounded size, so files larger than RAM can be read.
 *  Errors carry `file: byte offset or line: what`. Not thread-safe; one reader per thread. */
class PointReader {
  public:
    virtual ~PointReader() = default;
    virtual const CloudHeader& header() const = 0;
    /** Resets out to header().attributes and fills it with up to maxPoints (> 0) next points.
     *  Returns how many were read; 0 means the end of the file. After an error the reader is
     *  unusable. */
    virtual Result<std::size_t> read(PointChunk& out, std::size_t maxPoints) = 0;
    /** Points read so far that the file marks invalid (E57 invalid states) and read() left out. */
    virtual std::uint64_t invalidPoints() const { return 0; }
};

/** Opens a point cloud file, choosing the reader by its first bytes and its extension.
 *  Unknown formats give a BadInput error saying they are not supported (yet). */
Result<std::unique_ptr<PointReader>> openReader(const std::filesystem::path& file);

/** A LAS or LAZ file (by its LASF signature; compression by its header) over any bytes (a
 *  URL), named by bytes->name(). Other formats are BadInput: their readers read local files
 *  only. A failed read of the bytes is their own error (a URL's: `URL: bytes A-B: what`). */
Result<std::unique_ptr<PointReader>> openReader(std::shared_ptr<const ByteSource> bytes);

/** A LAZ file over any bytes (a buffer, a URL), decoded on the calling thread: an EPT tile. */
Result<std::unique_ptr<PointReader>> openLazBytes(std::shared_ptr<const ByteSource> bytes);

/** What a full pass over a file finds. */
struct CloudInfo {
    CloudHeader header;
    std::uint64_t points = 0;  ///< points actually read
    Box3d bounds;              ///< from the points (empty if there are none)
    std::uint64_t pointsOutsideHeader =
        0;                            ///< points outside header.headerBounds (0 if none stated)
    int colorDepth = 0;               ///< 0 (no colour), 8 or 16: declared, else detected
    std::uint64_t invalidPoints = 0;  ///< left out as invalid by the file's own marks (E57)
    ValueRanges ranges;               ///< what its values hold, as colours map them
};

/** Reads every point of a file once (in bounded chunks) and reports what it holds. */
Result<CloudInfo> scanCloud(const std::filesystem::path& file);

/** Reads a whole file into memory; BadInput if it holds more than maxPoints points. */
Result<PointChunk> readAll(const std::filesystem::path& file, std::size_t maxPoints);

/** The number of points per chunk that scanCloud and readAll ask readers for. */
inline constexpr std::size_t kDefaultChunkPoints = 1u << 16;

}  // namespace pcvr::cloud
