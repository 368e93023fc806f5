// A COPC file as a LOD source: the octree of its hierarchy turned into the store's binary node
// table (detail/Octree.h), so that the selector, the streamer and the renderer take it as they
// take a store.

#include "cloud/io/Copc.h"
#include "cloud/io/ValueRanges.h"
#include "cloud/source/Sources.h"
#include "cloud/source/detail/Octree.h"

#include <cmath>

namespace pcvr::cloud {
namespace {

class CopcSource final : public detail::OctreeSource {
  public:
    const std::string& name() const override { return mFile->bytes().name(); }
    const char* kind() const override { return "copc"; }

    Status build(std::unique_ptr<CopcFile> file, const SourceOptions& options);

  private:
    Result<NodePoints> readEntry(std::uint32_t index, std::size_t entry) const override {
        auto chunk = mFile->readNode(entry);
        if (!chunk) {
            Error e = chunk.error();
            e.what = "node " + std::to_string(index) + ": " + e.what;
            return e;
        }
        Error at =
            badInputAt(name(), mTable.nodes[index].offset, "node " + std::to_string(index) + ": ");
        return mTable.toNode(*chunk, index, mHeader.attributes, at);
    }

    std::unique_ptr<CopcFile> mFile;
};

Status CopcSource::build(std::unique_ptr<CopcFile> file, const SourceOptions& options) {
    mFile = std::move(file);
    const CloudHeader& h = mFile->header();
    const CopcInfo& info = mFile->info();
    const double zScale = detail::zScaleOf(options, h.units, mFile->bytes().name());
    detail::OctreeFrame frame;
    frame.center = info.center;
    frame.halfSize = info.halfSize;
    frame.clip = h.headerBounds;
    frame.rootSpacing = info.spacing;
    frame.zScale = zScale;
    frame.step =
        glm::abs(mFile->scale()) * glm::dvec3(1.0, 1.0, std::abs(zScale)) + glm::dvec3(1e-9);
    auto table =
        detail::OctreeTable::build(mFile->bytes().name(), mFile->entries(), frame, "COPC node");
    if (!table) return table.error();
    mTable = std::move(table).value();
    mTable.fill(mHeader, frame);
    mHeader.attributes = h.attributes & kStoreAttributes;
    mHeader.colorDepth = (h.attributes & kRgb) ? 16 : 0;
    mHeader.crs = h.crs;
    mHeader.fileSize = mFile->bytes().size();
    mHeader.units = h.units;
    detail::scaleUnits(mHeader.units, zScale);
    // The root samples the whole cloud: its ranges stand for every point's.
    if (mTable.entry.front() >= 0) {
        auto chunk = mFile->readNode(static_cast<std::size_t>(mTable.entry.front()));
        if (!chunk) return chunk.error();
        for (glm::dvec3& p : chunk->position) p.z *= zScale;
        RangeAccumulator ranges;
        ranges.add(*chunk);
        mHeader.ranges = ranges.ranges();
    }
    return Ok{};
}

}  // namespace

Result<std::unique_ptr<LodSource>> openCopc(std::shared_ptr<const ByteSource> bytes,
                                            const SourceOptions& options) {
    auto file = CopcFile::open(std::move(bytes));
    if (!file) return file.error();
    auto source = std::make_unique<CopcSource>();
    PCVR_TRY(source->build(std::move(file).value(), options));
    return std::unique_ptr<LodSource>(std::move(source));
}

}  // namespace pcvr::cloud
