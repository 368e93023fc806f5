#include "cloud/store/Change.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace pcvr::cloud {
namespace {

/** A point's grid cell and its index. */
struct Cell {
    std::int32_t x, y, z;
    std::uint32_t index;
};

bool cellLess(const Cell& a, const Cell& b) {
    if (a.x != b.x) return a.x < b.x;
    if (a.y != b.y) return a.y < b.y;
    return a.z < b.z;
}

bool sameCell(const Cell& a, const Cell& b) {
    return a.x == b.x && a.y == b.y && a.z == b.z;
}

bool finite(const glm::dvec3& p) {
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

bool lexicographicLess(const glm::dvec3& a, const glm::dvec3& b) {
    if (a.x != b.x) return a.x < b.x;
    if (a.y != b.y) return a.y < b.y;
    return a.z < b.z;
}

/** The finite points' cells, sorted. */
std::vector<Cell> cellsOf(std::span<const glm::dvec3> points, const glm::dvec3& lo, double cell) {
    std::vector<Cell> out;
    out.reserve(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        const glm::dvec3& p = points[i];
        if (!finite(p)) continue;
        const glm::dvec3 c = glm::floor((p - lo) / cell);
        out.push_back({static_cast<std::int32_t>(c.x), static_cast<std::int32_t>(c.y),
                       static_cast<std::int32_t>(c.z), static_cast<std::uint32_t>(i)});
    }
    std::sort(out.begin(), out.end(), [](const Cell& a, const Cell& b) {
        return cellLess(a, b) || (sameCell(a, b) && a.index < b.index);
    });
    return out;
}

}  // namespace

Result<std::vector<std::uint8_t>> changedAgainst(std::span<const glm::dvec3> points,
                                                 std::span<const glm::dvec3> other,
                                                 double distance) {
    if (!(std::isfinite(distance) && distance >= 0.0))
        return badInput("", "change distance", "must be finite and not negative");
    if (points.size() > std::numeric_limits<std::uint32_t>::max() ||
        other.size() > std::numeric_limits<std::uint32_t>::max())
        return badInput("", "change", "at most 2^32 points an epoch");
    std::vector<std::uint8_t> changed(points.size(), 1);
    if (points.empty() || other.empty()) return changed;

    if (distance == 0.0) {
        // Only the very same point is a neighbour at distance 0.
        std::vector<glm::dvec3> sorted;
        sorted.reserve(other.size());
        for (const glm::dvec3& q : other)
            if (finite(q)) sorted.push_back(q);
        std::sort(sorted.begin(), sorted.end(), lexicographicLess);
        for (std::size_t i = 0; i < points.size(); ++i)
            if (finite(points[i]) &&
                std::binary_search(sorted.begin(), sorted.end(), points[i], lexicographicLess))
                changed[i] = 0;
        return changed;
    }

    Box3d bounds;
    double largest = 0.0;  // the largest coordinate's magnitude, for the rounding bound below
    for (const std::span<const glm::dvec3> side : {points, other})
        for (const glm::dvec3& p : side)
            if (finite(p)) {
                bounds.extend(p);
                largest = std::max({largest, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
            }
    if (bounds.empty()) return changed;
    // Two coordinates at most distance apart fall in cells at most one apart when a cell is
    // wider than distance by more than twice the rounding of (p - lo) / cell: its error is a
    // few units of 2^-52 of (largest / distance) and of the cell index itself.
    const glm::dvec3 extent = bounds.size();
    const double maxExtent = std::max({extent.x, extent.y, extent.z});
    constexpr double kMaxCells = double(1 << 30);
    const double rounding = 8.0 * std::ldexp(1.0, -52) * (2.0 * largest / distance + kMaxCells);
    const double margin = std::max(1e-9, 4.0 * rounding);
    if (margin > 0.25)
        return badInput("", "change distance",
                        std::to_string(distance) + " is too small for coordinates of " +
                            std::to_string(largest));
    const double cell = distance * (1.0 + margin);
    if (maxExtent / cell >= kMaxCells - 2.0)
        return badInput("", "change distance",
                        std::to_string(distance) + " makes more than 2^30 cells across the " +
                            "epochs' extent of " + std::to_string(maxExtent));

    const std::vector<Cell> theirs = cellsOf(other, bounds.min, cell);
    const std::vector<Cell> ours = cellsOf(points, bounds.min, cell);
    const double d2 = distance * distance;
    struct Range {
        std::size_t begin, end;
    };
    std::vector<Range> near;
    for (std::size_t g = 0; g < ours.size();) {
        // The points of one cell share the neighbouring cells of theirs: nine runs, each a
        // column of three cells (z - 1 .. z + 1 are consecutive in this order).
        std::size_t end = g + 1;
        while (end < ours.size() && sameCell(ours[end], ours[g])) ++end;
        const Cell& c = ours[g];
        near.clear();
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy) {
                const Cell from{c.x + dx, c.y + dy, c.z - 1, 0};
                const Cell to{c.x + dx, c.y + dy, c.z + 1, 0};
                const auto b = std::lower_bound(theirs.begin(), theirs.end(), from, cellLess);
                const auto e = std::upper_bound(b, theirs.end(), to, cellLess);
                if (b != e)
                    near.push_back({static_cast<std::size_t>(b - theirs.begin()),
                                    static_cast<std::size_t>(e - theirs.begin())});
            }
        for (std::size_t k = g; k < end; ++k) {
            const glm::dvec3& p = points[ours[k].index];
            bool found = false;
            for (const Range& r : near) {
                for (std::size_t j = r.begin; j < r.end && !found; ++j) {
                    const glm::dvec3 v = other[theirs[j].index] - p;
                    found = glm::dot(v, v) <= d2;
                }
                if (found) break;
            }
            if (found) changed[ours[k].index] = 0;
        }
        g = end;
    }
    return changed;
}

}  // namespace pcvr::cloud
