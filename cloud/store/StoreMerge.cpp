// pcvr merge: the tiles' nodes are copied as they are; the tree above their roots is new and
// takes its points from the tiles' roots (docs/store.md, "Subset builds and merging"). The same
// join makes a layered store of its layers' stores (cloud/store/StoreLayers.h), with nothing
// taken up: the nodes above the layers' roots hold no point, so each layer stays its own
// balanced subtree.

#include "cloud/store/StoreMerge.h"

#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"
#include "cloud/store/StoreLayers.h"
#include "cloud/store/detail/PointOrder.h"
#include "cloud/store/detail/StoreBuild.h"
#include "cloud/store/detail/StoreFormat.h"
#include "core/AtomicFile.h"
#include "core/ByteSource.h"
#include "core/Log.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <deque>
#include <memory>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

namespace pcvr::cloud {
namespace {

using namespace detail;

/** A node of the tree above the tiles: a tile's root (tile >= 0) or an inner node. */
struct Upper {
    int tile = -1;
    int child[2] = {-1, -1};
    Box3d bounds;                // the subtree's points
    std::uint32_t top = 0;       // points before the parent takes its share
    std::uint32_t given = 0;     // points the parent takes: half of top, rounded down
    std::uint32_t newIndex = 0;  // in the merged table
};

struct TileFile {
    std::filesystem::path path;
    std::unique_ptr<Store> store;
    int fd = -1;
    ~TileFile() {
        if (fd >= 0) ::close(fd);
    }
};

/** Moves every second point along a Morton curve through the points' box (floor(n / 2) of
 *  them) from pts to up: both halves keep the spatial spread of the whole. */
void takeHalf(std::vector<BuildPoint>& pts, std::vector<BuildPoint>& up) {
    Box3d box;
    for (const BuildPoint& p : pts) box.extend(glm::dvec3(p.pos[0], p.pos[1], p.pos[2]));
    const glm::dvec3 size = glm::max(box.size(), glm::dvec3(1e-300));
    std::vector<std::pair<std::uint64_t, std::uint32_t>> order(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
        std::uint32_t cell[3];
        for (int a = 0; a < 3; ++a) {
            const double f = (pts[i].pos[a] - box.min[a]) / size[a];
            cell[a] = static_cast<std::uint32_t>(std::clamp(f, 0.0, 1.0) * 2097151.0);
        }
        order[i] = {mortonCode(cell[0], cell[1], cell[2]), static_cast<std::uint32_t>(i)};
    }
    std::sort(order.begin(), order.end());
    std::vector<BuildPoint> keep;
    keep.reserve(pts.size() - pts.size() / 2);
    for (std::size_t j = 0; j < order.size(); ++j)
        (j % 2 ? up : keep).push_back(pts[order[j].second]);
    pts.swap(keep);
}

std::vector<BuildPoint> toBuildPoints(const NodePoints& n) {
    std::vector<BuildPoint> out(n.size());
    for (std::size_t i = 0; i < n.size(); ++i) {
        BuildPoint& p = out[i];
        const glm::dvec3 pos = n.position(i);
        p.pos[0] = pos.x;
        p.pos[1] = pos.y;
        p.pos[2] = pos.z;
        p.rgb[0] = p.rgb[1] = p.rgb[2] = 0;
        if (!n.rgba8.empty())
            for (int c = 0; c < 3; ++c) p.rgb[c] = n.rgba8[i][c];
        if (!n.rgba16.empty())
            for (int c = 0; c < 3; ++c) p.rgb[c] = n.rgba16[i][c];
        p.intensity = n.intensity.empty() ? 0 : n.intensity[i];
        p.meta = n.classification.empty() ? 0 : n.classification[i];
    }
    return out;
}

class Merger {
  public:
    explicit Merger(const std::filesystem::path& store) : mStore(store) {}
    Result<MergeStats> run(std::span<const std::filesystem::path> paths);
    /** joinLayerStores: parts[i] for each layer with points. */
    Result<BuildStats> runLayers(std::span<const std::filesystem::path> parts,
                                 std::vector<StoreLayer> layers);

  private:
    Status openTiles(std::span<const std::filesystem::path> paths);
    Status openPart(std::size_t index, const std::filesystem::path& path);
    int buildUpper(std::uint32_t x0, std::uint32_t x1, std::uint32_t y0, std::uint32_t y1);
    /** A balanced binary tree over the layers [first, last) that have points. */
    int buildLayerUpper(std::size_t first, std::size_t last);
    int addJoin(int a, int b);
    std::uint32_t countTop(int u);
    void numberNodes();
    Result<std::vector<BuildPoint>> fillUpper(int u);
    Status writeNode(std::uint32_t index, std::span<const BuildPoint> pts);
    Status copyTileNodes();
    /** Writes the table (and the layer table of a layered store) and the header, and commits. */
    Status finish(StoreHeader& h, std::span<const unsigned char> layerTable);
    Error bad(const std::string& what) const { return badInput(mStore.string(), "", what); }

    std::filesystem::path mStore;
    std::vector<std::unique_ptr<TileFile>> mTiles;  // by tile index; null for empty tiles
    StoreHeader mFirst;
    std::uint32_t mEmpty = 0;
    std::vector<Upper> mUpper;
    int mRoot = -1;
    // The merged table, and where each tile's nodes went (tile, local index -> merged index).
    std::vector<StoreNode> mNodes;
    std::vector<std::vector<std::uint32_t>> mTileIndex;
    std::optional<AtomicFile> mOut;
    std::uint32_t mAttributes = 0;
    int mColorDepth = 0;
    std::vector<unsigned char> mBuffer;
    std::vector<BuildPoint> mOrdered;
    bool mLayered = false;  // joining layers: nothing is taken up from the parts' roots
    std::uint64_t mLayerTableBytes = 0;
};

Status Merger::openPart(std::size_t index, const std::filesystem::path& path) {
    auto opened = Store::open(path);
    if (!opened) return opened.error();
    auto tile = std::make_unique<TileFile>();
    tile->path = path;
    tile->store = std::move(*opened);
    tile->fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (tile->fd < 0)
        return Error{ErrorKind::Other, path.string(), "",
                     std::string("cannot open: ") + std::strerror(errno)};
    mTiles[index] = std::move(tile);
    return Ok{};
}

Status Merger::openTiles(std::span<const std::filesystem::path> paths) {
    if (paths.empty()) return bad("no tiles to merge");
    std::vector<std::string> seen;
    for (const std::filesystem::path& path : paths) {
        auto opened = Store::open(path);
        if (!opened) return opened.error();
        const StoreHeader& h = (*opened)->header();
        const std::string name = path.string();
        if (h.subset.count == 0)
            return badInput(name, "",
                            h.merged ? "already a merged store, not a tile"
                                     : "not a tile of a subset build (pcvr build --subset I/N)");
        if (mTiles.empty()) {
            mFirst = h;
            mTiles.resize(h.subset.count);
            seen.resize(h.subset.count);
        } else if (h.subset.count != mFirst.subset.count || !(h.tiling == mFirst.tiling) ||
                   h.inputPoints != mFirst.inputPoints || h.ranges != mFirst.ranges) {
            return badInput(name, "",
                            "a tile of another build (its tiling or inputs differ from " +
                                paths[0].string() + "'s)");
        } else if (h.nodePoints != mFirst.nodePoints || h.attributes != mFirst.attributes ||
                   h.colorDepth != mFirst.colorDepth) {
            return badInput(name, "",
                            "built with other settings than " + paths[0].string() +
                                " (points per node, attributes or colour depth)");
        }
        const std::uint32_t i = h.subset.index;
        if (!seen[i].empty())
            return badInput(
                name, "",
                "tile " + std::to_string(i) + " is given twice (also as " + seen[i] + ")");
        seen[i] = name;
        if (h.points == 0) {
            ++mEmpty;
            continue;
        }
        opened->reset();
        PCVR_TRY(openPart(i, path));
    }
    std::string missing;
    std::uint32_t missingCount = 0;
    for (std::uint32_t i = 0; i < seen.size(); ++i)
        if (seen[i].empty() && ++missingCount <= 8)
            missing += (missing.empty() ? "" : ", ") + std::to_string(i);
    if (missingCount)
        return bad(std::to_string(missingCount) + " of the " + std::to_string(seen.size()) +
                   " tiles missing (" + missing + (missingCount > 8 ? ", ..." : "") +
                   "): give every tile of the build");
    std::uint64_t points = 0;
    for (const auto& t : mTiles)
        if (t) points += t->store->header().points;
    if (points != mFirst.inputPoints)
        return bad("the tiles hold " + std::to_string(points) + " points, their inputs " +
                   std::to_string(mFirst.inputPoints));
    mAttributes = mFirst.attributes;
    mColorDepth = mFirst.colorDepth;
    return Ok{};
}

// A kd-tree over the grid cells [x0, x1) x [y0, y1): halved along its longer side in the world
// (columns or rows), down to single tiles. Empty tiles drop out; a side without tiles is skipped.
int Merger::buildUpper(std::uint32_t x0, std::uint32_t x1, std::uint32_t y0, std::uint32_t y1) {
    const Tiling& t = mFirst.tiling;
    if (x1 - x0 == 1 && y1 - y0 == 1) {
        const std::uint32_t tile = y0 * t.gridX + x0;
        if (!mTiles[tile]) return -1;
        Upper u;
        u.tile = static_cast<int>(tile);
        u.bounds = mTiles[tile]->store->header().bounds;
        mUpper.push_back(u);
        return static_cast<int>(mUpper.size() - 1);
    }
    const double w = (t.maxX - t.minX) / t.gridX * (x1 - x0);
    const double h = (t.maxY - t.minY) / t.gridY * (y1 - y0);
    int a, b;
    if (y1 - y0 == 1 || (x1 - x0 > 1 && w >= h)) {
        const std::uint32_t mid = x0 + (x1 - x0) / 2;
        a = buildUpper(x0, mid, y0, y1);
        b = buildUpper(mid, x1, y0, y1);
    } else {
        const std::uint32_t mid = y0 + (y1 - y0) / 2;
        a = buildUpper(x0, x1, y0, mid);
        b = buildUpper(x0, x1, mid, y1);
    }
    return addJoin(a, b);
}

int Merger::addJoin(int a, int b) {
    if (a < 0 || b < 0) return a < 0 ? b : a;
    Upper u;
    u.child[0] = a;
    u.child[1] = b;
    u.bounds = mUpper[a].bounds;
    u.bounds.extend(mUpper[b].bounds);
    mUpper.push_back(u);
    return static_cast<int>(mUpper.size() - 1);
}

int Merger::buildLayerUpper(std::size_t first, std::size_t last) {
    if (last - first == 1) {
        if (!mTiles[first]) return -1;
        Upper u;
        u.tile = static_cast<int>(first);
        u.bounds = mTiles[first]->store->header().bounds;
        mUpper.push_back(u);
        return static_cast<int>(mUpper.size() - 1);
    }
    const std::size_t mid = first + (last - first) / 2;
    const int a = buildLayerUpper(first, mid);
    const int b = buildLayerUpper(mid, last);
    return addJoin(a, b);
}

std::uint32_t Merger::countTop(int u) {
    Upper& n = mUpper[u];
    if (n.tile >= 0) {
        n.top = mTiles[n.tile]->store->nodes()[0].points;
    } else {
        n.top = 0;
        for (int c : n.child) {
            countTop(c);
            mUpper[c].given = mLayered ? 0 : mUpper[c].top / 2;
            n.top += mUpper[c].given;
        }
    }
    return n.top;
}

// Breadth-first over the whole merged tree: the upper nodes, then each tile's own nodes below
// its root, so a node's children are consecutive and come after it.
void Merger::numberNodes() {
    struct Item {
        int upper;  // >= 0: an upper node (a tile root included)
        int tile;   // else: tile and its local node
        std::uint32_t local;
        std::int32_t parent;
        std::uint32_t depth;
    };
    mTileIndex.assign(mTiles.size(), {});
    for (std::size_t t = 0; t < mTiles.size(); ++t)
        if (mTiles[t]) mTileIndex[t].assign(mTiles[t]->store->nodes().size(), 0);
    std::deque<Item> queue{{mRoot, -1, 0, -1, 0}};
    const std::size_t bytesPerPoint = storeBytesPerPoint(mAttributes, mColorDepth);
    while (!queue.empty()) {
        const Item item = queue.front();
        queue.pop_front();
        const auto index = static_cast<std::uint32_t>(mNodes.size());
        StoreNode node;
        std::vector<Item> children;
        int tile = item.tile;
        std::uint32_t local = item.local;
        if (item.upper >= 0) {
            Upper& u = mUpper[item.upper];
            u.newIndex = index;
            node.bounds = u.bounds;
            node.points = u.top - u.given;
            if (u.tile >= 0) {
                tile = u.tile;
                local = 0;
            } else {
                for (int c : u.child) children.push_back({c, -1, 0, 0, 0});
            }
        }
        if (tile >= 0) {
            const std::span<const StoreNode> table = mTiles[tile]->store->nodes();
            const StoreNode& own = table[local];
            mTileIndex[tile][local] = index;
            // Copied as it is, but for its links and place (a layer's root too: it gave nothing).
            if (item.upper < 0 || mLayered) node = own;
            for (std::uint32_t c = 0; c < own.childCount; ++c)
                children.push_back(
                    {-1, tile, static_cast<std::uint32_t>(own.firstChild) + c, 0, 0});
        }
        node.parent = item.parent;
        node.depth = item.depth;
        node.childCount = static_cast<std::uint32_t>(children.size());
        node.firstChild =
            children.empty() ? -1 : static_cast<std::int32_t>(mNodes.size() + 1 + queue.size());
        node.byteSize = std::uint64_t{node.points} * bytesPerPoint;
        mNodes.push_back(node);
        for (Item c : children) {
            c.parent = static_cast<std::int32_t>(index);
            c.depth = item.depth + 1;
            queue.push_back(c);
        }
    }
    std::uint64_t offset =
        kStoreHeaderSize + mNodes.size() * kStoreNodeRecordSize + mLayerTableBytes;
    for (StoreNode& n : mNodes) {
        n.offset = offset;
        offset += n.byteSize;
    }
}

Status Merger::writeNode(std::uint32_t index, std::span<const BuildPoint> pts) {
    StoreNode& node = mNodes[index];
    Box3d own;
    for (const BuildPoint& p : pts) own.extend(glm::dvec3(p.pos[0], p.pos[1], p.pos[2]));
    node.origin = own.empty() ? node.bounds.center() : own.center();
    // The payload order of the builder's nodes (docs/store.md, point order within a node).
    const std::span<const BuildPoint> ordered =
        orderPoints(pts, PointOrder::ShuffledMorton, index, mOrdered);
    encodePayload(ordered, node.origin, mAttributes, mColorDepth, mBuffer);
    node.checksum = crc32c(mBuffer.data(), mBuffer.size());
    if (mBuffer.size() != node.byteSize)
        return Error{ErrorKind::Other, mStore.string(), "", "internal: payload size mismatch"};
    return mOut->writeAt(mBuffer.data(), mBuffer.size(), node.offset);
}

// Post-order: a node's points are half of each child's (before the child is written), so at
// most two points sets per level are held at once.
Result<std::vector<BuildPoint>> Merger::fillUpper(int u) {
    const Upper& n = mUpper[u];
    std::vector<BuildPoint> mine;
    if (n.tile >= 0) {
        auto root = mTiles[n.tile]->store->readNode(0);
        if (!root) return root.error();
        return toBuildPoints(*root);
    }
    for (int c : n.child) {
        auto pts = fillUpper(c);
        if (!pts) return pts.error();
        takeHalf(*pts, mine);
        PCVR_TRY(writeNode(mUpper[c].newIndex, *pts));
    }
    return mine;
}

Status Merger::copyTileNodes() {
    for (std::size_t t = 0; t < mTiles.size(); ++t) {
        if (!mTiles[t]) continue;
        const TileFile& tile = *mTiles[t];
        const std::span<const StoreNode> table = tile.store->nodes();
        for (std::uint32_t j = mLayered ? 0 : 1; j < table.size(); ++j) {
            const StoreNode& from = table[j];
            mBuffer.resize(from.byteSize);
            const long long got = preadAll(tile.fd, mBuffer.data(), mBuffer.size(), from.offset);
            if (got < 0)
                return Error{ErrorKind::Other, tile.path.string(), "", std::strerror(errno)};
            if (static_cast<std::uint64_t>(got) != from.byteSize)
                return badInputAt(tile.path.string(), from.offset + got,
                                  "node " + std::to_string(j) + ": truncated payload");
            if (crc32c(mBuffer.data(), mBuffer.size()) != from.checksum)
                return badInputAt(tile.path.string(), from.offset,
                                  "node " + std::to_string(j) + ": checksum mismatch");
            const std::uint64_t to = mNodes[mTileIndex[t][j]].offset;
            PCVR_TRY(mOut->writeAt(mBuffer.data(), mBuffer.size(), to));
            // Written back now, so that the one fsync at the end has little left to wait for.
            ::sync_file_range(mOut->fd(), static_cast<off_t>(to),
                              static_cast<off_t>(mBuffer.size()), SYNC_FILE_RANGE_WRITE);
        }
    }
    return Ok{};
}

Result<MergeStats> Merger::run(std::span<const std::filesystem::path> paths) {
    PCVR_TRY(openTiles(paths));
    const Tiling& t = mFirst.tiling;
    mRoot = buildUpper(0, t.gridX, 0, t.gridY);
    if (mRoot < 0) return bad("every tile is empty");
    countTop(mRoot);
    numberNodes();

    auto created = AtomicFile::create(mStore);
    if (!created) return created.error();
    mOut.emplace(std::move(*created));
    auto rootPoints = fillUpper(mRoot);
    if (!rootPoints) return rootPoints.error();
    PCVR_TRY(writeNode(mUpper[mRoot].newIndex, *rootPoints));
    PCVR_TRY(copyTileNodes());

    StoreHeader h;
    h.tiling = t;
    h.inputPoints = mFirst.inputPoints;
    h.merged = true;
    h.mergedTiles = mFirst.subset.count;
    PCVR_TRY(finish(h, {}));

    MergeStats stats;
    stats.points = h.points;
    stats.nodes = h.nodeCount;
    stats.depth = h.depth;
    stats.tiles = mFirst.subset.count;
    stats.emptyTiles = mEmpty;
    stats.upperNodes = 0;
    for (const Upper& u : mUpper) stats.upperNodes += u.tile < 0;
    stats.fileBytes = h.fileSize;
    return stats;
}

Status Merger::finish(StoreHeader& h, std::span<const unsigned char> layerTable) {
    std::vector<unsigned char> table(mNodes.size() * kStoreNodeRecordSize);
    for (std::size_t i = 0; i < mNodes.size(); ++i) {
        encodeNode(mNodes[i], &table[i * kStoreNodeRecordSize]);
        h.depth = std::max(h.depth, mNodes[i].depth);
        h.points += mNodes[i].points;
    }
    for (const auto& tile : mTiles) {
        if (!tile) continue;
        h.bounds.extend(tile->store->header().bounds);
        h.crs = h.crs || tile->store->header().crs;
    }
    h.nodeCount = static_cast<std::uint32_t>(mNodes.size());
    h.nodePoints = mFirst.nodePoints;
    h.attributes = mAttributes;
    h.colorDepth = mColorDepth;
    h.units = mFirst.units;    // the parts of one build share their inputs' units
    h.ranges = mFirst.ranges;  // and the ranges of every input point
    h.fileSize = mNodes.back().offset + mNodes.back().byteSize;
    HeaderFields fields;
    fields.header = h;
    fields.tableOffset = kStoreHeaderSize;
    fields.payloadOffset = kStoreHeaderSize + table.size() + layerTable.size();
    fields.tableChecksum = crc32c(table.data(), table.size());
    fields.layerTableBytes = static_cast<std::uint32_t>(layerTable.size());
    const auto header = encodeHeader(fields);
    PCVR_TRY(mOut->writeAt(table.data(), table.size(), kStoreHeaderSize));
    if (!layerTable.empty())
        PCVR_TRY(
            mOut->writeAt(layerTable.data(), layerTable.size(), kStoreHeaderSize + table.size()));
    PCVR_TRY(mOut->writeAt(header.data(), header.size(), 0));
    return mOut->commit();
}

Result<BuildStats> Merger::runLayers(std::span<const std::filesystem::path> parts,
                                     std::vector<StoreLayer> layers) {
    mLayered = true;
    mTiles.resize(layers.size());
    bool first = true;
    for (std::size_t i = 0; i < layers.size(); ++i) {
        if (layers[i].points == 0) continue;
        PCVR_TRY(openPart(i, parts[i]));
        const StoreHeader& h = mTiles[i]->store->header();
        if (first) {
            mFirst = h;
            first = false;
        } else if (h.nodePoints != mFirst.nodePoints || h.attributes != mFirst.attributes ||
                   h.colorDepth != mFirst.colorDepth) {
            return badInput(parts[i].string(), "",
                            "built with other settings than the first layer's store");
        }
        if (h.points != layers[i].points)
            return badInput(parts[i].string(), "",
                            "holds " + std::to_string(h.points) + " points, its layer " +
                                std::to_string(layers[i].points));
    }
    if (first) return bad("every layer is empty");
    mAttributes = mFirst.attributes;
    mColorDepth = mFirst.colorDepth;
    // Fixed-width fields: the table's size is known before the roots are.
    mLayerTableBytes = encodeLayers(layers).size();
    mRoot = buildLayerUpper(0, layers.size());
    countTop(mRoot);
    numberNodes();

    auto created = AtomicFile::create(mStore);
    if (!created) return created.error();
    mOut.emplace(std::move(*created));
    for (const Upper& u : mUpper)
        if (u.tile < 0) PCVR_TRY(writeNode(u.newIndex, {}));
    PCVR_TRY(copyTileNodes());
    for (const Upper& u : mUpper) {
        if (u.tile < 0) continue;
        StoreLayer& l = layers[static_cast<std::size_t>(u.tile)];
        l.root = u.newIndex;
        l.nodes = static_cast<std::uint32_t>(mTiles[u.tile]->store->nodes().size());
    }
    StoreHeader h;
    h.layers = layers;
    const std::vector<unsigned char> layerTable = encodeLayers(layers);
    PCVR_TRY(finish(h, layerTable));

    BuildStats stats;
    stats.points = h.points;
    stats.nodes = h.nodeCount;
    stats.depth = h.depth;
    stats.colorDepth = h.colorDepth;
    stats.attributes = h.attributes;
    stats.fileBytes = h.fileSize;
    return stats;
}

}  // namespace

Result<BuildStats> joinLayerStores(std::span<const std::filesystem::path> parts,
                                   std::vector<StoreLayer> layers,
                                   const std::filesystem::path& store) {
    Merger merger(store);
    return merger.runLayers(parts, std::move(layers));
}

Result<MergeStats> mergeStores(std::span<const std::filesystem::path> tiles,
                               const std::filesystem::path& store) {
    Merger merger(store);
    return merger.run(tiles);
}

}  // namespace pcvr::cloud
