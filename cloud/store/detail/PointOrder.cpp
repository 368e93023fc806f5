#include "cloud/store/detail/PointOrder.h"

#include "cloud/store/detail/StoreFormat.h"

#include <algorithm>
#include <cassert>
#include <numeric>
#include <utility>

namespace pcvr::cloud::detail {
namespace {

/** The 21 low bits of v, each moved to every third bit. */
std::uint64_t spread3(std::uint32_t v) {
    std::uint64_t x = v & 0x1FFFFFu;
    x = (x | x << 32) & 0x1F00000000FFFFull;
    x = (x | x << 16) & 0x1F0000FF0000FFull;
    x = (x | x << 8) & 0x100F00F00F00F00Full;
    x = (x | x << 4) & 0x10C30C30C30C30C3ull;
    x = (x | x << 2) & 0x1249249249249249ull;
    return x;
}

/** splitmix64: a small generator whose output does not depend on the standard library. */
std::uint64_t nextRandom(std::uint64_t& state) {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

}  // namespace

std::uint64_t mortonCode(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
    return spread3(x) | spread3(y) << 1 | spread3(z) << 2;
}

std::span<const BuildPoint> orderPoints(std::span<const BuildPoint> points, PointOrder order,
                                        std::uint64_t seed, std::vector<BuildPoint>& out) {
    if (order == PointOrder::Build) return points;
    const std::size_t n = points.size();
    assert(n <= kMaxNodePoints);
    Box3d box;
    for (const BuildPoint& p : points) box.extend(glm::dvec3(p.pos[0], p.pos[1], p.pos[2]));
    constexpr double kCells = double(1u << kOrderCellBits);
    const glm::dvec3 size = box.empty() ? glm::dvec3(0.0) : box.max - box.min;
    glm::dvec3 scale(0.0);
    for (int a = 0; a < 3; ++a)
        if (size[a] > 0.0) scale[a] = (kCells - 1.0) / size[a];

    // Each entry: the point's Morton code above its index. An LSD radix sort on the code's
    // digits keeps equal codes in index order; those runs (points sharing a cell) are then put
    // in key order, so the result does not depend on the input's order.
    constexpr int kIndexBits = 24;
    static_assert(kMaxNodePoints <= std::uint64_t{1} << kIndexBits);
    constexpr int kDigitBits = kOrderCellBits;
    constexpr std::size_t kDigits = std::size_t{1} << kDigitBits;
    thread_local std::vector<std::uint64_t> entries, scratch;
    entries.resize(n);
    scratch.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        std::uint32_t cell[3];
        for (int a = 0; a < 3; ++a)
            cell[a] = static_cast<std::uint32_t>(
                std::clamp((points[i].pos[a] - box.min[a]) * scale[a], 0.0, kCells - 1.0));
        entries[i] = mortonCode(cell[0], cell[1], cell[2]) << kIndexBits | i;
    }
    std::size_t count[kDigits];
    for (int pass = 0; pass < 3; ++pass) {
        const int shift = kIndexBits + pass * kDigitBits;
        std::fill(count, count + kDigits, std::size_t{0});
        for (const std::uint64_t e : entries) ++count[(e >> shift) & (kDigits - 1)];
        std::size_t at = 0;
        for (std::size_t& c : count) at += std::exchange(c, at);
        for (const std::uint64_t e : entries) scratch[count[(e >> shift) & (kDigits - 1)]++] = e;
        entries.swap(scratch);
    }
    constexpr std::uint64_t kIndexMask = (std::uint64_t{1} << kIndexBits) - 1;
    for (std::size_t b = 0; b < n;) {
        std::size_t e = b + 1;
        while (e < n && (entries[e] >> kIndexBits) == (entries[b] >> kIndexBits)) ++e;
        if (e - b > 1)
            std::sort(entries.begin() + static_cast<std::ptrdiff_t>(b),
                      entries.begin() + static_cast<std::ptrdiff_t>(e),
                      [&](std::uint64_t x, std::uint64_t y) {
                          return points[x & kIndexMask].meta < points[y & kIndexMask].meta;
                      });
        b = e;
    }

    // The batches in the order they are written: as sorted, or the full ones shuffled.
    const std::size_t batches = n / kOrderBatchPoints;
    std::vector<std::size_t> batchOrder(batches);
    std::iota(batchOrder.begin(), batchOrder.end(), std::size_t{0});
    if (order == PointOrder::ShuffledMorton) {
        std::uint64_t state = seed;
        for (std::size_t i = batches; i > 1; --i)
            std::swap(batchOrder[i - 1], batchOrder[nextRandom(state) % i]);
    }
    out.resize(n);
    std::size_t at = 0;
    for (const std::size_t b : batchOrder)
        for (std::size_t i = b * kOrderBatchPoints; i < (b + 1) * kOrderBatchPoints; ++i)
            out[at++] = points[entries[i] & kIndexMask];
    for (std::size_t i = batches * kOrderBatchPoints; i < n; ++i)
        out[at++] = points[entries[i] & kIndexMask];
    return out;
}

}  // namespace pcvr::cloud::detail
