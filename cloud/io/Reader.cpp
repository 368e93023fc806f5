#include "cloud/io/Reader.h"

#include "cloud/io/detail/FileCheck.h"
#include "cloud/io/detail/Readers.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <fstream>

namespace pcvr::cloud {
namespace {

std::string lowerExtension(const std::filesystem::path& file) {
    std::string ext = file.extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return ext;
}

}  // namespace

Result<std::unique_ptr<PointReader>> openLazBytes(std::shared_ptr<const ByteSource> bytes) {
    return detail::openLaz(std::move(bytes), 1);
}

Result<std::unique_ptr<PointReader>> openReader(std::shared_ptr<const ByteSource> bytes) {
    const std::string name = bytes->name();
    if (bytes->size() == 0) return badInput(name, "", "the file is empty (0 bytes)");
    std::array<char, 4> magic{};
    const std::size_t head = static_cast<std::size_t>(std::min<std::uint64_t>(4, bytes->size()));
    PCVR_TRY(bytes->read(0, magic.data(), head));
    if (head == 4 && std::string(magic.data(), 4) == "LASF") return detail::openLas(bytes);
    return badInputAt(name, 0,
                      "not a LAS or LAZ file (no LASF signature): only LAS and LAZ files are "
                      "read from a URL; copy other formats to a local file first");
}

Result<std::unique_ptr<PointReader>> openReader(const std::filesystem::path& file) {
    const std::string name = file.string();
    PCVR_TRY(detail::checkRegularFile(file));
    std::ifstream in(file, std::ios::binary);
    if (!in) return detail::openError(name);
    std::array<char, 8> magic{};
    in.read(magic.data(), magic.size());
    const std::string head(magic.data(), static_cast<std::size_t>(in.gcount()));
    in.close();
    // One rule for every format: a file of 0 bytes is not a point cloud and is bad input (a text
    // file of blank lines, or a LAS or PLY header that declares no point, holds 0 points).
    if (head.empty()) return badInput(name, "", "the file is empty (0 bytes)");

    const std::string ext = lowerExtension(file);
    if (ext == ".laz") return detail::openLaz(file);
    if (head.rfind("ASTM-E57", 0) == 0 || ext == ".e57") return detail::openE57(file);
    if (head.rfind("LASF", 0) == 0) return detail::openLas(file);
    if (head.rfind("ply", 0) == 0) return detail::openPly(file);
    if (ext == ".las") return badInputAt(name, 0, "not a LAS file (no LASF signature)");
    if (ext == ".ply") return badInputAt(name, 0, "not a PLY file (no ply magic)");
    if (ext == ".pts") return detail::openPts(file);
    if (ext == ".ptx") return detail::openPtx(file);
    if (ext == ".xyz" || ext == ".txt" || ext == ".csv") return detail::openXyz(file);
    if (ext == ".pcvr")
        return badInputAt(name, 0,
                          "not a pcvr store: its first bytes are not the store's magic (damaged "
                          "or not a store; rebuild it with pcvr build)");
    if (ext.empty())
        return badInput(name, "",
                        "no file extension to tell the format by (LAS and PLY files are known by "
                        "their first bytes; text files need .pts, .ptx, .xyz, .txt or .csv)");
    return badInput(name, "", "unknown point cloud format '" + ext + "': not supported (yet)");
}

Result<CloudInfo> scanCloud(const std::filesystem::path& file) {
    auto reader = openReader(file);
    if (!reader) return reader.error();
    CloudInfo info;
    info.header = (*reader)->header();
    const std::optional<Box3d>& hb = info.header.headerBounds;
    int detected = 0;
    PointChunk chunk;
    RangeAccumulator ranges;
    for (;;) {
        auto n = (*reader)->read(chunk, kDefaultChunkPoints);
        if (!n) return n.error();
        if (*n == 0) break;
        info.points += *n;
        ranges.add(chunk);
        for (const glm::dvec3& p : chunk.position) {
            info.bounds.extend(p);
            if (hb && !hb->contains(p)) ++info.pointsOutsideHeader;
        }
        detected = std::max(detected, colorDepthOf(chunk));
    }
    info.invalidPoints = (*reader)->invalidPoints();
    info.ranges = ranges.ranges();
    const bool hasColor = (info.header.attributes & kRgb) != 0;
    info.colorDepth = !hasColor                        ? 0
                      : info.header.declaredColorDepth ? info.header.declaredColorDepth
                                                       : (detected ? detected : 8);
    return info;
}

Result<PointChunk> readAll(const std::filesystem::path& file, std::size_t maxPoints) {
    auto reader = openReader(file);
    if (!reader) return reader.error();
    PointChunk all;
    all.reset((*reader)->header().attributes);
    PointChunk chunk;
    for (;;) {
        auto n = (*reader)->read(chunk, kDefaultChunkPoints);
        if (!n) return n.error();
        if (*n == 0) break;
        if (all.size() + *n > maxPoints)
            return badInput(file.string(), "",
                            "more than " + std::to_string(maxPoints) + " points to hold in memory");
        all.append(chunk);
    }
    return all;
}

}  // namespace pcvr::cloud
