#pragma once
// The LOD store: a balanced multi-resolution kd-tree of a point cloud in one file (docs/store.md).
// Every node holds the same number of points K except one leaf; inner nodes hold a spatially
// stratified subsample of their region, so any cut through the tree is a level of detail.

#include "cloud/io/Points.h"
#include "cloud/io/Reader.h"
#include "cloud/io/ValueRanges.h"
#include "cloud/store/LodSource.h"
#include "cloud/store/Tiling.h"
#include "core/ByteSource.h"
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

/** Bytes one point takes in a payload for these stored attributes and colour depth. */
std::size_t storeBytesPerPoint(std::uint32_t attributes, int colorDepth);

/** storeNodeLayers' value for a node in no layer's subtree (above the layers' roots). */
inline constexpr std::uint8_t kNoStoreLayer = 255;

/** For each node of a layered store's table, the index of the layer whose subtree holds it
 *  (header.layers), kNoStoreLayer for the nodes above the layers' roots; all kNoStoreLayer for a
 *  store without layers. nodes in breadth-first order (a parent before its children). */
std::vector<std::uint8_t> storeNodeLayers(const StoreHeader& header,
                                          std::span<const StoreNode> nodes);

/** True when the file starts with kStoreMagic (false when it cannot be read). */
bool isStoreFile(const std::filesystem::path& file);

/** An open store: header and node table in memory, payloads read on demand. */
class Store final : public LodSource {
  public:
    /** Reads and validates the header and node table: magic, version, header and table
     *  checksums, file size, every node's counts, links, depth and payload extent. A damaged or
     *  foreign file gives BadInput `file: byte N: what`; an unreadable one Other. */
    static Result<std::unique_ptr<Store>> open(const std::filesystem::path& file);
    /** The same over any bytes (a URL: docs/sources.md); its reads' errors are returned. */
    static Result<std::unique_ptr<Store>> open(std::shared_ptr<const ByteSource> bytes);
    ~Store() override;
    Store(const Store&) = delete;
    Store& operator=(const Store&) = delete;

    const std::filesystem::path& path() const { return mPath; }
    const std::string& name() const override { return mName; }
    const char* kind() const override { return "pcvr-store"; }
    const StoreHeader& header() const override { return mHeader; }
    std::span<const StoreNode> nodes() const override { return mNodes; }
    /** Bytes per point of this store's payloads. */
    std::size_t bytesPerPoint() const { return mBytesPerPoint; }

    /** Reads one node's payload with pread and verifies its checksum before decoding.
     *  Thread-safe. BadInput `file: byte OFFSET: node I: what` for a short read or a checksum
     *  mismatch, or an index out of range. */
    Result<NodePoints> readNode(std::uint32_t index) const override;

  private:
    Store() = default;

    std::filesystem::path mPath;
    std::string mName;
    std::shared_ptr<const ByteSource> mBytes;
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
