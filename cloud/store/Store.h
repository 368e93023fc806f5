#pragma once
// The LOD store: a balanced multi-resolution kd-tree of a point cloud in one file (docs/store.md).
// Every node holds the same number of points K except one leaf; inner nodes hold a spatially
// stratified subsample of their region, so any cut through the tree is a level of detail.

#include "cloud/io/Points.h"
#include "cloud/io/Reader.h"
#include "cloud/io/ValueRanges.h"
#include "cloud/store/Tiling.h"
#include "core/Math.h"
#include "core/Result.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace pcvr::cloud {

/** The first 8 bytes of every store file. */
inline constexpr char kStoreMagic[8] = {'P', 'C', 'V', 'R', 'S', 'T', 'O', 'R'};
/** The format version this build writes and reads. */
inline constexpr std::uint32_t kStoreVersion = 1;
/** Attribute bits a store can hold besides positions (a subset of them is stored per store). */
inline constexpr std::uint32_t kStoreAttributes = kRgb | kIntensity | kClassification;

/** What the store's header says about the whole cloud. */
struct StoreHeader {
    std::uint32_t version = kStoreVersion;
    std::uint64_t points = 0;      ///< points in the store; each input point is stored once
    std::uint32_t nodeCount = 0;   ///< nodes in the tree; node 0 is the root
    std::uint32_t nodePoints = 0;  ///< K: points of every node but one leaf (which holds 1..K)
    std::uint32_t depth = 0;       ///< the deepest node's depth (root: 0)
    std::uint32_t attributes = 0;  ///< Attribute bits stored (a subset of kStoreAttributes)
    int colorDepth = 0;            ///< 0 (no colour), 8 (RGBA8 payloads) or 16 (RGBA16 payloads)
    bool crs = false;              ///< an input carried a coordinate reference system
    Box3d bounds;                  ///< exact bounds of every point, world units
    std::uint64_t fileSize = 0;    ///< bytes of the complete file
    /** A subset build's tile (`pcvr build --subset I/N`); count 0 for every other store. A tile
     *  may hold no point (then it has no node and all-zero bounds). */
    Subset subset{0, 0};
    /** Tiles and merged stores: the tiling of the inputs' horizontal bounds. */
    Tiling tiling;
    /** Tiles and merged stores: the points of all the inputs, in every tile together. */
    std::uint64_t inputPoints = 0;
    /** Joined from tiles by `pcvr merge`: nodes hold 0..K points and the node count is free;
     *  mergedTiles counts the tiles joined. */
    bool merged = false;
    std::uint32_t mergedTiles = 0;
    /** The inputs' linear units (their CRS; names follow from the factors); nullopt when unknown:
     *  an input without them, inputs that disagree, or a store written before units were kept. */
    std::optional<LinearUnits> units;
    /** The ranges of every input point's values (RangeAccumulator, over all inputs also in a
     *  tile), which colours are mapped through; nullopt in stores written before they were
     *  kept. */
    std::optional<ValueRanges> ranges;
};

/** One node of the tree. Nodes are in breadth-first order: a node's children are consecutive and
 *  come after it, so node 0 is the root and depth never decreases along the table. */
struct StoreNode {
    Box3d bounds;                  ///< bounds of every point of this node's subtree (world metres)
    glm::dvec3 origin{0.0};        ///< the node's points are float offsets from this position
    std::uint32_t points = 0;      ///< points stored in this node
    std::int32_t firstChild = -1;  ///< index of the first child, -1 for a leaf
    std::uint32_t childCount = 0;  ///< 0, 1 or 2; children are firstChild, firstChild + 1
    std::int32_t parent = -1;      ///< -1 for the root
    std::uint32_t depth = 0;       ///< root 0
    std::uint32_t checksum = 0;    ///< CRC-32C of the payload
    std::uint64_t offset = 0;      ///< byte offset of the payload in the file
    std::uint64_t byteSize = 0;    ///< payload bytes: points * bytesPerPoint
};

/** The points of one node. offsets always has size() entries; every other vector has size()
 *  entries when the store holds that attribute (rgba8 at colour depth 8, rgba16 at 16, alpha
 *  opaque) and is empty otherwise. A world position is origin + dvec3(offsets[i]); stored offsets
 *  are the world position minus origin rounded to float, so the error is at most 2^-24 times the
 *  offset's magnitude per axis (about 0.03 mm for a point 500 m from its node's origin). */
struct NodePoints {
    glm::dvec3 origin{0.0};
    std::vector<glm::vec3> offsets;
    std::vector<glm::u8vec4> rgba8;
    std::vector<glm::u16vec4> rgba16;
    std::vector<std::uint16_t> intensity;
    std::vector<std::uint8_t> classification;
    /** cloud::closingSpacingM of the offsets, metres, where the streamer was asked for it
     *  (StreamerSettings::closingSpacing; 0 where the points have none); -1: not measured. */
    double closingSpacingM = -1.0;

    std::size_t size() const { return offsets.size(); }
    /** World position of point i. */
    glm::dvec3 position(std::size_t i) const { return origin + glm::dvec3(offsets[i]); }
};

/** Bytes one point takes in a payload for these stored attributes and colour depth. */
std::size_t storeBytesPerPoint(std::uint32_t attributes, int colorDepth);

/** True when the file starts with kStoreMagic (false when it cannot be read). */
bool isStoreFile(const std::filesystem::path& file);

/** An open store: header and node table in memory, payloads read on demand. */
class Store {
  public:
    /** Reads and validates the header and node table: magic, version, header and table
     *  checksums, file size, every node's counts, links, depth and payload extent. A damaged or
     *  foreign file gives BadInput `file: byte N: what`; an unreadable one Other. */
    static Result<std::unique_ptr<Store>> open(const std::filesystem::path& file);
    ~Store();
    Store(const Store&) = delete;
    Store& operator=(const Store&) = delete;

    const std::filesystem::path& path() const { return mPath; }
    const StoreHeader& header() const { return mHeader; }
    std::span<const StoreNode> nodes() const { return mNodes; }
    /** Bytes per point of this store's payloads. */
    std::size_t bytesPerPoint() const { return mBytesPerPoint; }

    /** Reads one node's payload with pread and verifies its checksum before decoding.
     *  Thread-safe. BadInput `file: byte OFFSET: node I: what` for a short read or a checksum
     *  mismatch, or an index out of range. */
    Result<NodePoints> readNode(std::uint32_t index) const;

  private:
    Store() = default;

    std::filesystem::path mPath;
    int mFd = -1;
    StoreHeader mHeader;
    std::vector<StoreNode> mNodes;
    std::size_t mBytesPerPoint = 0;
};

/** Names one node of one of a scene's stores (the Streamer's, the Selector's clouds, the GPU
 *  pool's). */
struct NodeKey {
    std::uint32_t store = 0;  ///< index into the scene's stores
    std::uint32_t node = 0;   ///< index into that store's node table
    friend bool operator==(NodeKey, NodeKey) = default;
    std::uint64_t packed() const { return (std::uint64_t{store} << 32) | node; }
};

}  // namespace pcvr::cloud

template <>
struct std::hash<pcvr::cloud::NodeKey> {
    std::size_t operator()(pcvr::cloud::NodeKey k) const noexcept {
        return std::hash<std::uint64_t>{}(k.packed());
    }
};
