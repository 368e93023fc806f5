#pragma once
// The order of a node's points in its payload (BuildOptions::order). Renderers draw a node's
// points in payload order: a locality-preserving order keeps the pixels that consecutive points
// touch close together, and shuffling it in small batches spreads each batch's neighbours apart
// again so that equal-depth races and hardware point queues do not pile up on one spot
// (Schuetz, Kerbl and Wimmer 2021, "Rendering Point Clouds with Compute Shaders and Vertex Order
// Optimization").

#include "cloud/store/StoreBuilder.h"
#include "cloud/store/detail/StoreBuild.h"

#include <cstdint>
#include <span>
#include <vector>

namespace pcvr::cloud::detail {

/** Points per shuffled batch: the compute rasterizer's workgroup (ComputePointPass). */
inline constexpr std::uint32_t kOrderBatchPoints = 128;
/** Morton cells per axis of a node's bounds, as bits: 2^33 cells, far more than a node's
 *  points, so cells shared by several points are rare. */
inline constexpr int kOrderCellBits = 11;

/** The 63-bit 3D Morton code of cell (x, y, z), 21 bits each (higher bits ignored): x in bit 0,
 *  y in bit 1, z in bit 2, then the next bit of each. */
std::uint64_t mortonCode(std::uint32_t x, std::uint32_t y, std::uint32_t z);

/** points in `order`, in out (resized; its old content is lost), as a span of out; for
 *  PointOrder::Build, points itself. Morton codes are taken over the points' own bounds
 *  (2^kOrderCellBits cells per axis), ties broken by priority key, so the result depends only on
 * the set of points, never on the order they come in. ShuffledMorton then shuffles the whole
 * batches of kOrderBatchPoints (a partial last batch stays last) with a generator seeded by seed.
 */
std::span<const BuildPoint> orderPoints(std::span<const BuildPoint> points, PointOrder order,
                                        std::uint64_t seed, std::vector<BuildPoint>& out);

}  // namespace pcvr::cloud::detail
