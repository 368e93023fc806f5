#pragma once
// COPC (cloud-optimized LAZ) read node by node: the octree its hierarchy describes, each node
// one LAZ chunk decoded on its own, from a local file or any other ByteSource.

#include "cloud/io/Points.h"
#include "cloud/io/Reader.h"
#include "core/ByteSource.h"
#include "core/Result.h"

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace pcvr::cloud {

/** One node of the hierarchy that holds points: octree key (level; x, y, z cells of the level's
 *  2^level per axis) and its chunk. */
struct CopcEntry {
    std::int32_t level = 0, x = 0, y = 0, z = 0;
    std::uint64_t offset = 0;  ///< of the chunk, in the file
    std::uint32_t bytes = 0;   ///< of the chunk
    std::uint32_t points = 0;  ///< > 0
};

/** An open COPC file: header, info and every hierarchy entry in memory, chunks read on demand. */
class CopcFile {
  public:
    /** Reads the LAS header, the VLRs (LASzip, COPC info, CRS) and every hierarchy page. A file
     *  that is LAZ but not COPC, or damaged, gives BadInput `file: byte N: what`; a failed read
     *  of a remote source its own error. */
    static Result<std::unique_ptr<CopcFile>> open(std::shared_ptr<const ByteSource> bytes);
    ~CopcFile();

    const CloudHeader& header() const;
    const CopcInfo& info() const { return *header().copc; }
    std::span<const CopcEntry> entries() const;
    const ByteSource& bytes() const;
    /** The LAS scale: the step of the file's coordinates, which writers' cubes and header
     *  boxes may miss by up to one. */
    glm::dvec3 scale() const;

    /** Reads and decodes entry i's chunk: exactly its points, the decoder ending on the chunk's
     *  last byte, else BadInput `file: byte OFFSET: COPC node L-X-Y-Z: what`. Thread-safe. */
    Result<PointChunk> readNode(std::size_t i) const;

  private:
    CopcFile() = default;
    struct State;
    std::unique_ptr<State> mState;
};

/** "L-X-Y-Z", the key as COPC tools write it. */
std::string copcKey(const CopcEntry& e);

}  // namespace pcvr::cloud
