#pragma once
// Internals of the store builder: the point record it sorts, the tree's shape, the priority
// grid that makes node samples spatially stratified, and the in-memory kd-tree builder.

#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"
#include "core/Math.h"
#include "core/Result.h"

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace pcvr::cloud::detail {

/** One point as the builder moves it (40 bytes, trivially copyable, also the temporary file
 *  record). meta packs the priority key (56 bits) above the classification (8 bits). */
struct BuildPoint {
    double pos[3];
    std::uint16_t rgb[3];
    std::uint16_t intensity;
    std::uint64_t meta;
};
static_assert(sizeof(BuildPoint) == 40);

/** The priority key: a node's sample is the K points of its subtree with the smallest keys.
 *  Key = level (6 bits, 0 = representative of the coarsest grid cell) above a 50-bit hash that is
 *  a bijection of the point's input sequence number, so keys are unique. */
inline constexpr int kHashBits = 50;
inline constexpr std::uint64_t kHashMask = (std::uint64_t{1} << kHashBits) - 1;
inline std::uint64_t keyOf(const BuildPoint& p) {
    return p.meta >> 8;
}
inline std::uint64_t hashOf(const BuildPoint& p) {
    return keyOf(p) & kHashMask;
}
inline void setLevel(BuildPoint& p, unsigned level) {
    p.meta = ((std::uint64_t{level} << kHashBits | hashOf(p)) << 8) | (p.meta & 0xFF);
}
/** Orders by key: the key is meta's high bits and keys are unique, so meta order is key order. */
inline bool keyLess(const BuildPoint& a, const BuildPoint& b) {
    return a.meta < b.meta;
}
/** A bijection of [0, 2^50): xorshifts and odd multiplications modulo 2^50. */
std::uint64_t hash50(std::uint64_t sequence);

/** Key histogram buckets: the key's top 14 bits (level and 8 hash bits). */
inline constexpr int kKeyBucketBits = 14;
inline constexpr std::size_t kKeyBuckets = std::size_t{1} << kKeyBucketBits;
inline std::uint32_t keyBucket(const BuildPoint& p) {
    return static_cast<std::uint32_t>(p.meta >> (64 - kKeyBucketBits));
}

/** Where each node goes in the tree and in the file; a function of the point count and K only,
 *  so node indices and payload offsets are known before any point is placed. */
struct ShapeNode {
    std::uint64_t subtree = 0;  ///< points of this node's subtree
    std::uint32_t points = 0;   ///< points of the node itself: min(subtree, K)
    std::int32_t firstChild = -1;
    std::uint32_t childCount = 0;
    std::int32_t parent = -1;
    std::uint32_t depth = 0;
};

/** Breadth-first shape: a node keeps K points; the rest, split into ceil(rest / K) node units,
 *  goes to a left child of floor(units / 2) * K points and a right child with the remainder (one
 *  child when a single unit is left), so only the rightmost leaf can be partial. */
std::vector<ShapeNode> computeShape(std::uint64_t points, std::uint32_t nodePoints);

/** Per-level minimum hashes over nested grids of cubic cells (level l: the bounds' longest edge
 *  split into 2^l). A point's level is the coarsest at which it holds its cell's minimum, so the
 *  smallest keys of any region are spread over it first and dense parts are thinned. */
class PriorityGrid {
  public:
    /** Uses as many levels as fit in maxCells 4-byte cells (at least level 0). */
    PriorityGrid(const Box3d& bounds, std::size_t maxCells);
    /** Records a point; thread-safe (level() is not, until every add() is done). */
    void add(const double* pos, std::uint64_t hash);
    /** The point's level: 0..levels()-1, or levels() when it is no cell's minimum. Thread-safe
     *  once every add() is done. */
    unsigned level(const double* pos, std::uint64_t hash) const;
    unsigned levels() const { return mFinest + 1; }

  private:
    void finestCell(const double* pos, std::uint32_t* cell) const;

    glm::dvec3 mMin{0.0};
    double mInvCell = 1.0;  // finest cells per metre
    unsigned mFinest = 0;
    std::uint32_t mDims[32][3] = {};
    std::size_t mOffset[32] = {};
    std::vector<std::uint32_t> mMinHash;
};

/** Maps a coordinate along one axis to one of `bins` equal bins over [min, max] (clamped). */
struct AxisBinner {
    int axis = 0;
    double min = 0.0;
    double scale = 0.0;
    std::uint32_t bins = 1;
    AxisBinner(const Box3d& box, int axis, std::uint32_t bins);
    std::uint32_t operator()(const BuildPoint& p) const {
        const double t = (p.pos[axis] - min) * scale;
        if (!(t > 0.0)) return 0;
        const auto b = static_cast<std::uint64_t>(t);
        return b >= bins ? bins - 1 : static_cast<std::uint32_t>(b);
    }
};

/** The split order along an axis: by coordinate, then by key (unique), a total order. Every split
 *  of the builder (in memory, on disk, by reading again) uses it, so which points go to which
 *  child depends on the points alone, never on the order they are held in: a store is the same
 *  whichever way, and on however many threads, it was built. */
inline bool axisLess(const BuildPoint& a, const BuildPoint& b, int axis) {
    return a.pos[axis] != b.pos[axis] ? a.pos[axis] < b.pos[axis] : a.meta < b.meta;
}

/** The axis of the box's longest edge (x on ties). */
int longestAxis(const Box3d& box);

/** Encodes points as a node payload (docs/store.md): float offsets from origin, then the
 *  attributes' arrays. */
void encodePayload(std::span<const BuildPoint> points, const glm::dvec3& origin,
                   std::uint32_t attributes, int colorDepth, std::vector<unsigned char>& buffer);

/** Writes node payloads at their precomputed offsets into the store's temporary file and keeps
 *  their table entries. emit() is thread-safe for distinct nodes. */
class NodeSink {
  public:
    NodeSink(int fd, std::string fileName, const std::vector<ShapeNode>& shape,
             std::uint32_t attributes, int colorDepth, std::uint64_t payloadOffset);
    /** Encodes points as the payload of node `index` (points.size() == shape[index].points). */
    void emit(std::uint32_t index, std::span<const BuildPoint> points, const Box3d& subtreeBounds);
    /** The first write error, if any. */
    Status status() const;
    std::vector<StoreNode>& nodes() { return mNodes; }
    std::uint64_t fileSize() const { return mFileSize; }
    std::uint64_t emitted() const { return mEmitted.load(); }
    /** Called after each node with the points emitted so far (from the emitting thread). */
    std::function<void(std::uint64_t)> onEmitted;
    /** The order of each node's points in its payload. */
    PointOrder order = PointOrder::ShuffledMorton;

  private:
    int mFd;
    std::string mFileName;
    const std::vector<ShapeNode>& mShape;
    std::uint32_t mAttributes;
    int mColorDepth;
    std::size_t mBytesPerPoint;
    std::vector<StoreNode> mNodes;
    std::uint64_t mFileSize = 0;
    std::atomic<std::uint64_t> mEmitted{0};
    mutable std::mutex mErrorMutex;
    std::optional<Error> mError;
};

/** Counts per key bucket of a set of points. */
using KeyHistogram = std::vector<std::uint32_t>;

/** Builds the subtree of node `index` from the points in place (they are reordered), on up to
 *  `threads` threads. bounds: exact bounds of the points; keys: their key histogram. */
void buildInMemory(std::span<BuildPoint> points, const Box3d& bounds, const KeyHistogram& keys,
                   std::uint32_t index, const std::vector<ShapeNode>& shape, NodeSink& sink,
                   unsigned threads);

}  // namespace pcvr::cloud::detail
