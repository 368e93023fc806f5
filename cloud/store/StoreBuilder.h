#pragma once
// Builds a LOD store (cloud/store/Store.h) from point cloud files, out of core: memory stays under
// a bound however large the inputs are.

#include "cloud/io/Reader.h"
#include "cloud/store/StoreLayers.h"
#include "cloud/store/Tiling.h"
#include "core/Result.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace pcvr::cloud {

/** The order of each node's points in its payload (cloud/store/detail/PointOrder.h). */
enum class PointOrder : std::uint8_t {
    Build,           ///< as the builder happens to leave them
    Morton,          ///< along a 3D Morton curve over the node's points
    ShuffledMorton,  ///< Morton, then shuffled in batches of 128 points
};

/** How a store is built. */
struct BuildOptions {
    std::uint32_t nodePoints = 16384;  ///< K, points per node: 64 to 16,777,216
    /** Bound on the whole process's peak resident memory in bytes: what the process holds
     *  when the build starts, the readers and the node table are taken off it, the builder's
     *  buffers get the rest. 0: a quarter of the physical memory (logged). Inputs larger than
     *  this go through temporary files. Raised to a floor of a few K-sized buffers when smaller
     *  (logged: the bound then does not hold). */
    std::uint64_t maxMemoryBytes = 0;
    unsigned threads = 0;  ///< worker threads, 0: hardware concurrency; output is the same
    /** Cells of the priority grid that ranks the points for the nodes' samples (4 bytes each).
     *  0: from the memory bound (a 64th of the builder's share, 4096 to 4 Mi cells: 4 Mi from
     *  a bound of about 300 MiB up). The store depends on it and on nothing else of the bound:
     *  builds with the same grid write the same bytes, in memory or out of core. */
    std::size_t priorityCells = 0;
    std::filesystem::path tempDir;  ///< temporary files; empty: the output's folder
    /** Build only tile I of N of the inputs (docs/store.md, "Subset builds and merging"): the
     *  tiling comes from the inputs' horizontal bounds (their headers' where every input states
     *  them, else one extra pass over the points), so every job derives the same one. */
    std::optional<Subset> subset;
    /** Build only the points of one layer (cloud/store/StoreLayers.h, buildLayeredStore's
     *  parts): every input point is still read (value ranges and priority hashes over all of
     *  them, as for a tile). */
    std::optional<LayerPick> layer;
    PointOrder order = PointOrder::ShuffledMorton;
};

/** Widest span of the points along any axis, in metres, that a build accepts: nodes store float
 *  offsets from a double origin, and wider (or overflowing) extents are BadInput. */
inline constexpr double kMaxBuildExtentM = 1e9;
/** Largest |coordinate|, in metres, that a build accepts (as the LAS reader's offsets). */
inline constexpr double kMaxBuildCoordinateM = 1e15;

/** Where a build is; given to the progress callback. */
struct BuildProgress {
    std::string_view phase;   ///< "reading", "partitioning" (out of core) or "building"
    std::uint64_t done = 0;   ///< points through this phase so far
    std::uint64_t total = 0;  ///< points this phase will handle; 0 if not known yet
};

/** Called now and then from any builder thread, one call at a time. */
using BuildProgressFn = std::function<void(const BuildProgress&)>;

/** What a finished build did. */
struct BuildStats {
    std::uint64_t points = 0;
    std::uint32_t nodes = 0;
    std::uint32_t depth = 0;
    int colorDepth = 0;
    std::uint32_t attributes = 0;
    std::uint64_t fileBytes = 0;
    std::uint64_t memoryBudget = 0;       ///< the bound in effect (after defaults and floors)
    std::uint64_t peakResidentBytes = 0;  ///< the process's peak RSS when the build ended
    std::uint64_t inMemoryCapacity = 0;   ///< points the builder holds in memory at once
    std::size_t priorityCells = 0;        ///< cells of the priority grid used (options' or chosen)
    bool outOfCore = false;               ///< the points did not all fit in memory at once
    std::uint32_t diskLevels = 0;         ///< tree levels split on disk (0: all in memory)
    /// nodes split by reading their partition files again instead of writing new ones
    std::uint32_t rereadSplits = 0;
    std::uint64_t inputPoints = 0;  ///< points read from the inputs (all tiles')
    /// times the inputs were read: 1 in memory; out of core 2 when the headers state the box
    /// and point count (else 3), or 2 more where the root is split by reading them again
    std::uint32_t inputPasses = 0;
    std::optional<Tiling> tiling;  ///< subset builds: the tiling used
    /** One phase of the build, in the order they ran, back to back. */
    struct Phase {
        std::string name;
        double seconds = 0.0;     ///< wall time
        double cpuSeconds = 0.0;  ///< the process's user + system time in it: seconds / this
                                  ///< = cores busy
    };
    std::vector<Phase> phases;
};

/** Opens input `index` (0-based) of a build. Inputs larger than memory are opened up to five
 *  times (bounds, priority grid, root partition or the three reads of a root split) and must
 *  give the same points each time. */
using InputOpener = std::function<Result<std::unique_ptr<PointReader>>(std::size_t index)>;

/** Builds a store at `store` from every point of the inputs 0..inputCount-1, which must share
 *  one coordinate frame. Stores positions, RGB, intensity and classification (the attributes
 *  every input has). The store appears only when complete: it is written to a temporary file
 *  that is renamed into place, and temporary partition files are removed on success and failure
 *  alike. Reader errors come back as they are; BadInput when the inputs hold no point, a
 *  coordinate is not finite or beyond kMaxBuildCoordinateM, the extent exceeds kMaxBuildExtentM
 *  or options are out of range; Other on I/O failures. */
Result<BuildStats> buildStore(std::size_t inputCount, const InputOpener& open,
                              const std::filesystem::path& store, const BuildOptions& options,
                              const BuildProgressFn& progress = {});

/** One input of a build: its name (in errors) and how to open a reader over it, once for its
 *  header and again for each pass over the inputs (each opening must give the same points). */
struct BuildInput {
    std::string name;
    std::function<Result<std::unique_ptr<PointReader>>()> open;
};

/** buildStore over these inputs, one after the other: every input's header is read first (the
 *  progress total; a bad input fails before any work). */
Result<BuildStats> buildStore(std::span<const BuildInput> inputs,
                              const std::filesystem::path& store, const BuildOptions& options,
                              const BuildProgressFn& progress = {});

/** buildStore over files opened as pcvr views them (cloud::openInHorizontalUnits: z in the
 *  horizontal unit where a CRS gives heights in another; the store's units keep the factor),
 *  one after the other. */
Result<BuildStats> buildStore(std::span<const std::filesystem::path> inputs,
                              const std::filesystem::path& store, const BuildOptions& options,
                              const BuildProgressFn& progress = {});

/** A quarter of the physical memory, the default of BuildOptions::maxMemoryBytes. */
std::uint64_t defaultBuildMemory();

/** The peak resident set of this process so far, in bytes (getrusage; 0 if unknown). */
std::uint64_t peakResidentBytes();

}  // namespace pcvr::cloud
