#pragma once
// Spatial tiles for builds that a batch scheduler spreads over machines: `pcvr build --subset I/N`
// builds the points of tile I of N, `pcvr merge` joins the N tile stores (docs/store.md,
// "Subset builds and merging"). Every machine derives the same tiling from the inputs alone.

#include "core/Math.h"
#include "core/Result.h"

#include <cstdint>
#include <string_view>

namespace pcvr::cloud {

/** Tile I of N: the part of a build one job does. */
struct Subset {
    std::uint32_t index = 0;  ///< I, 0-based
    std::uint32_t count = 1;  ///< N >= 1
};

/** Parses "I/N" (0 <= I < N, 1 <= N <= kMaxTiles); BadInput naming `what` otherwise. */
Result<Subset> parseSubset(std::string_view text, std::string_view what);

/** At most this many tiles (the merged tree's upper levels stay small). */
inline constexpr std::uint32_t kMaxTiles = 65536;

/** A grid of gridX x gridY tiles over a horizontal box, tile i at column i % gridX and row
 *  i / gridX. Points outside the box belong to the nearest edge tile, so every point of every
 *  input lies in exactly one tile whatever its header said. */
struct Tiling {
    std::uint32_t gridX = 1, gridY = 1;
    double minX = 0.0, minY = 0.0, maxX = 0.0, maxY = 0.0;

    std::uint32_t count() const { return gridX * gridY; }
    /** The tile of the horizontal position (x, y); NaN goes to tile 0. */
    std::uint32_t tileOf(double x, double y) const;
    /** The tile's box (z unbounded is left to the caller). */
    void tileBox(std::uint32_t tile, double& x0, double& y0, double& x1, double& y1) const;
    friend bool operator==(const Tiling&, const Tiling&) = default;
};

/** The tiling of N tiles over the horizontal extent of `bounds`: of the factorisations
 *  gridX x gridY = N, the one whose tiles are closest to square (fewer columns on ties). A
 *  degenerate extent (a single point, a line) still gives N valid tiles. */
Tiling makeTiling(std::uint32_t count, const Box3d& bounds);

}  // namespace pcvr::cloud
