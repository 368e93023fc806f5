#include "cloud/store/Spacing.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

namespace pcvr::cloud {
namespace {

/** The box's extents, shortest first; nullopt for an empty or non-finite box. */
std::optional<std::array<double, 3>> sortedExtents(const Box3d& box) {
    if (box.empty()) return std::nullopt;
    const glm::dvec3 e = box.max - box.min;
    if (!std::isfinite(e.x) || !std::isfinite(e.y) || !std::isfinite(e.z)) return std::nullopt;
    std::array<double, 3> sorted{e.x, e.y, e.z};
    std::sort(sorted.begin(), sorted.end());
    return sorted;
}

std::uint64_t cellKey(const glm::ivec3& c) {
    // 21 bits per axis (cells are a few spacings wide: a node spans far fewer than 2^21).
    const auto bits = [](int v) { return static_cast<std::uint64_t>(v) & 0x1FFFFFu; };
    return bits(c.x) | bits(c.y) << 21 | bits(c.z) << 42;
}

}  // namespace

double coveredArea(const Box3d& box) {
    const auto e = sortedExtents(box);
    if (!e) return 0.0;
    return (*e)[1] > 0.0 ? (*e)[2] * (*e)[1] : (*e)[2];
}

double pointSpacingM(const Box3d& box, double points) {
    const auto e = sortedExtents(box);
    if (!e || !(points > 0.0)) return 0.0;
    if ((*e)[1] > 0.0) return std::sqrt((*e)[2] * (*e)[1] / points);
    return (*e)[2] / points;
}

double closingSpacingM(std::span<const glm::vec3> points, double meanSpacingM,
                       std::size_t samples) {
    const std::size_t n = points.size();
    if (n < 16 || !(meanSpacingM > 0.0) || !std::isfinite(meanSpacingM) || samples == 0) return 0.0;
    const std::size_t m = std::min(samples, n);
    const double reach = 4.0 * meanSpacingM;
    const auto cellOf = [&](const glm::vec3& p) {
        return glm::ivec3(glm::floor(glm::dvec3(p) / reach));
    };
    // Only the cells around the sampled points are gathered, in one pass over every point: an
    // open-addressing table of those cells (most points miss it after one probe), then each
    // hit's index grouped by cell.
    std::vector<std::uint64_t> keys;
    keys.reserve(m * 27);
    for (std::size_t j = 0; j < m; ++j) {
        const glm::ivec3 c = cellOf(points[j * n / m]);
        for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx)
                    keys.push_back(cellKey(c + glm::ivec3(dx, dy, dz)));
    }
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    std::size_t size = 1;
    while (size < 2 * keys.size()) size *= 2;
    constexpr std::uint32_t kEmpty = ~0u;
    std::vector<std::uint64_t> slotKey(size);
    std::vector<std::uint32_t> slotCell(size, kEmpty);
    const auto slotOf = [&](std::uint64_t key) {
        std::size_t h = static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 20) & (size - 1);
        while (slotCell[h] != kEmpty && slotKey[h] != key) h = (h + 1) & (size - 1);
        return h;
    };
    for (std::size_t k = 0; k < keys.size(); ++k) {
        const std::size_t h = slotOf(keys[k]);
        slotKey[h] = keys[k];
        slotCell[h] = static_cast<std::uint32_t>(k);
    }
    const auto cellIndex = [&](std::uint64_t key) {
        const std::size_t h = slotOf(key);
        return slotCell[h] == kEmpty ? kEmpty : slotCell[h];
    };
    // Each point's cell (or none), then the points grouped by cell (a counting sort).
    std::vector<std::uint32_t> cellOfPoint(n);
    std::vector<std::uint32_t> cellStart(keys.size() + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
        cellOfPoint[i] = cellIndex(cellKey(cellOf(points[i])));
        if (cellOfPoint[i] != kEmpty) ++cellStart[cellOfPoint[i] + 1];
    }
    for (std::size_t k = 0; k < keys.size(); ++k) cellStart[k + 1] += cellStart[k];
    std::vector<std::uint32_t> inCell(cellStart.back());
    std::vector<std::uint32_t> fill(cellStart.begin(), cellStart.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
        if (cellOfPoint[i] != kEmpty)
            inCell[fill[cellOfPoint[i]]++] = static_cast<std::uint32_t>(i);
    std::vector<double> closing;
    closing.reserve(m);
    std::vector<glm::dvec3> near;
    for (std::size_t j = 0; j < m; ++j) {
        const glm::dvec3 p(points[j * n / m]);
        const glm::ivec3 c = cellOf(points[j * n / m]);
        near.clear();
        for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    // Every cell around a sample is in the table (it was put there above).
                    const std::uint32_t k = cellIndex(cellKey(c + glm::ivec3(dx, dy, dz)));
                    for (std::uint32_t h = cellStart[k]; h < cellStart[k + 1]; ++h) {
                        const glm::dvec3 d = glm::dvec3(points[inCell[h]]) - p;
                        const double len2 = glm::dot(d, d);
                        // Duplicates (and the point itself) say nothing about spacing.
                        if (len2 > 1e-18 && len2 <= reach * reach) near.push_back(d);
                    }
                }
        if (near.empty()) continue;
        const glm::dvec3 first = *std::min_element(near.begin(), near.end(),
                                                   [](const glm::dvec3& a, const glm::dvec3& b) {
                                                       return glm::dot(a, a) < glm::dot(b, b);
                                                   });
        const glm::dvec3 along = glm::normalize(first);
        double across = -1.0;
        for (const glm::dvec3& d : near) {
            const double len = std::sqrt(glm::dot(d, d));
            if (std::abs(glm::dot(d, along)) < 0.5 * len && (across < 0.0 || len < across))
                across = len;
        }
        if (across > 0.0) closing.push_back(across);
    }
    if (closing.size() < 8) return 0.0;
    // The third quartile: a node's gaps vary (a scanner's speed, the range to the surface), and
    // a point too large costs a little sharpness where one too small leaves a hole.
    const auto at = closing.begin() + static_cast<std::ptrdiff_t>(closing.size() * 3 / 4);
    std::nth_element(closing.begin(), at, closing.end());
    return *at;
}

double nodeClosingSpacingM(const LodSource& source, std::uint32_t node,
                           std::span<const glm::vec3> offsets) {
    const StoreNode& n = source.nodes()[node];
    const double own = source.nodeSpacingM(node);
    return closingSpacingM(offsets, own > 0.0 ? own : pointSpacingM(n.bounds, n.points));
}

}  // namespace pcvr::cloud
