#pragma once
// The seam below the selector: anything that gives a level-of-detail tree of nodes with bounds,
// spacing and points. pcvr stores, COPC files and EPT datasets (cloud/source) are all sources;
// the selector, the streamer and the renderer see nothing else.

#include "cloud/io/Points.h"
#include "cloud/io/Reader.h"
#include "cloud/io/ValueRanges.h"
#include "cloud/store/Tiling.h"
#include "core/Math.h"
#include "core/Result.h"

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace pcvr::cloud {

/** The format version this build writes and reads. */
inline constexpr std::uint32_t kStoreVersion = 1;
/** Attribute bits a store can hold besides positions (a subset of them is stored per store). */
inline constexpr std::uint32_t kStoreAttributes = kRgb | kIntensity | kClassification;

/** One layer of a layered store (`pcvr build --layers`, docs/layers.md): its points form one
 *  balanced subtree of the store, under nodes of no points that join the layers' roots. */
struct StoreLayer {
    std::string name;
    /** The select rule as JSON (docs/layers.md, `select`); the last layer of a layer file,
     *  the points in none of the others, has `{"rest": true}`. */
    std::string rule;
    /** The classes the layer's points have, when the layer is exactly the points of these
     *  classes (a rule of classes only, or the rest of such rules); bit c of word c / 64. */
    std::optional<std::array<std::uint64_t, 4>> classes;
    std::uint32_t root = 0;    ///< the subtree's root in the node table (none when points is 0)
    std::uint32_t nodes = 0;   ///< nodes of the subtree: ceil(points / K)
    std::uint64_t points = 0;  ///< points of the layer
};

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
    /** A LOD source's own tree copied as it is (cloud/store/StoreCopy.h: a COPC octree's
     *  nodes): nodes hold 0..K points (0 only for nodes with children), K the largest, and the
     *  node count is free. */
    bool sourceTree = false;
    /** The inputs' linear units (their CRS; names follow from the factors); nullopt when unknown:
     *  an input without them, inputs that disagree, or a store written before units were kept. */
    std::optional<LinearUnits> units;
    /** The ranges of every input point's values (RangeAccumulator, over all inputs also in a
     *  tile), which colours are mapped through; nullopt in stores written before they were
     *  kept. */
    std::optional<ValueRanges> ranges;
    /** A layered store's layers in build order (empty for every other store). Every node is
     *  in one layer's subtree but the nodes above the layers' roots, which hold no point. */
    std::vector<StoreLayer> layers;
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

/** A tree of nodes in the store's terms (above): a header for the whole cloud and
 *  a node table in breadth-first order, node 0 the root, each node's children consecutive after
 *  it (at most two: an octree's nodes come as binary splits of 0-point nodes), boxes that hold
 *  every point of the node's subtree (a source that knows its boxes only from its format's
 *  cubes and header may have points up to one coordinate step beyond them). Sources of other
 * formats fill the store fields they have: header.nodePoints is the largest node's points,
 * header.fileSize the bytes the source holds, node checksum, offset and byteSize what locates the
 * node in its format (0 where nothing). Implementations are thread-safe; the table does not change
 * once open. */
class LodSource {
  public:
    virtual ~LodSource() = default;
    /** The path or URL, as errors and logs name the source. */
    virtual const std::string& name() const = 0;
    /** "pcvr-store", "copc" or "ept". */
    virtual const char* kind() const = 0;
    virtual const StoreHeader& header() const = 0;
    virtual std::span<const StoreNode> nodes() const = 0;
    /** Reads and checks one node's points (positions within the node's box, the format's own
     *  checks: store CRCs, LAZ point counts and decoder end). BadInput `name: where: node I:
     *  what` for damaged data, an index out of range; Other for a failed read. */
    virtual Result<NodePoints> readNode(std::uint32_t index) const = 0;
    /** The spacing of the points drawn in node index's box when it and its ancestors are
     *  drawn, as the source's own tree defines it (an octree level's spacing), metres; 0 where
     *  the source defines none and the renderer derives it from points and boxes (stores). */
    virtual double nodeSpacingM(std::uint32_t) const { return 0.0; }
};

}  // namespace pcvr::cloud
