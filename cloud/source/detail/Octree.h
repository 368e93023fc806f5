#pragma once
// An octree of nodes with points (COPC's hierarchy, EPT's) as the store's binary node table, and
// the check of a node's decoded points against its octree cube: shared by the COPC and EPT
// sources, whose octrees differ only in where their hierarchy and points come from
// (docs/sources.md).

#include "cloud/io/Copc.h"
#include "cloud/io/Points.h"
#include "cloud/io/Reader.h"
#include "cloud/source/Sources.h"
#include "cloud/store/LodSource.h"
#include "core/Math.h"
#include "core/Result.h"

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace pcvr::cloud::detail {

/** What places an octree in the world. Lengths in the file's units, z before scaling. */
struct OctreeFrame {
    glm::dvec3 center{0.0};     ///< of the root cube
    double halfSize = 0.0;      ///< of the root cube, > 0
    std::optional<Box3d> clip;  ///< the points' box as the format states it (cubes are clipped to
                                ///< it, widened by a thousandth: writers round it); none: the cube
    double rootSpacing = 0.0;   ///< the root level's point spacing; halved per level
    double zScale = 1.0;        ///< z is multiplied by this as boxes and points are read
    glm::dvec3 step{0.0};       ///< how far points may lie past their cube (the coordinates' step)
};

/** The factor z of the source name opened with options is multiplied by, its CRS's units
 *  given: options.zScale, or with zIntoHorizontalUnit the one that moves z into the horizontal
 *  unit (said once per name at info level when it is not 1, as openInHorizontalUnits says it). */
double zScaleOf(const SourceOptions& options, const std::optional<LinearUnits>& units,
                const std::string& name);

/** units as a source whose z was multiplied by zScale says them (as a store built so does): the
 *  vertical unit is the horizontal one, zScaled the factor. Nothing for 1 or no units. */
void scaleUnits(std::optional<LinearUnits>& units, double zScale);

/** The node table of an octree: nodes in breadth-first order, node 0 the root, an octree node
 *  with more than two children split into 0-point nodes that halve its children along x, then
 *  y, then z; boxes the cubes clipped to the frame's clip box (a child's to its parent's);
 *  spacing the level's (a split's its octree node's). */
struct OctreeTable {
    std::vector<StoreNode> nodes;
    std::vector<int> entry;       ///< per node: its index in the entries built from, -1 for none
    std::vector<Box3d> cube;      ///< per node: the cube its points must lie in (z scaled)
    std::vector<double> spacing;  ///< per node, file units
    double zScale = 1.0;
    glm::dvec3 step{0.0};

    /** Builds the table of entries (each with points > 0; offset where the format locates it,
     *  for errors). BadInput `name: byte OFFSET: LABEL L-X-Y-Z: what` for a key outside the
     *  octree or listed twice, `name: no node ...` without a root or a finite root cube. label:
     *  "COPC node", "EPT node". */
    static Result<OctreeTable> build(const std::string& name, std::span<const CopcEntry> entries,
                                     const OctreeFrame& frame, const std::string& label);

    /** Sets the header's points, nodeCount, nodePoints, depth and bounds (the clip box, z
     *  scaled, else the root's box). */
    void fill(StoreHeader& header, const OctreeFrame& frame) const;

    /** Node index's points from a decoded chunk: z scaled, every point finite and inside the
     *  node's octree cube (a damaged chunk that still decodes must not put stray points on the
     *  GPU), colours as RGBA16 where attributes has kRgb. at: the error's file and place; what
     *  follows its what ("point I lies outside its octree cube"). */
    Result<NodePoints> toNode(PointChunk& chunk, std::uint32_t index, std::uint32_t attributes,
                              const Error& at) const;
};

/** A LOD source over an octree table (COPC's, EPT's): its header, nodes and spacing; readNode
 *  checks the index, answers nodes without points with none and hands the others to
 *  readEntry. */
class OctreeSource : public LodSource {
  public:
    const StoreHeader& header() const override { return mHeader; }
    std::span<const StoreNode> nodes() const override { return mTable.nodes; }
    double nodeSpacingM(std::uint32_t i) const override {
        return i < mTable.spacing.size() ? mTable.spacing[i] : 0.0;
    }
    Result<NodePoints> readNode(std::uint32_t index) const override {
        if (index >= mTable.nodes.size())
            return badInput(name(), "",
                            "node " + std::to_string(index) + " out of range (" +
                                std::to_string(mTable.nodes.size()) + " nodes)");
        if (mTable.entry[index] < 0) {
            NodePoints out;
            out.origin = mTable.nodes[index].origin;
            return out;
        }
        return readEntry(index, static_cast<std::size_t>(mTable.entry[index]));
    }

  protected:
    /** Reads and checks node index's points, entry its index in the entries the table was
     *  built from. */
    virtual Result<NodePoints> readEntry(std::uint32_t index, std::size_t entry) const = 0;

    StoreHeader mHeader;
    OctreeTable mTable;
};

}  // namespace pcvr::cloud::detail
