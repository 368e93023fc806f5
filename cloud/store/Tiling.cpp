#include "cloud/store/Tiling.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>

namespace pcvr::cloud {
namespace {

std::uint32_t cellOf(double v, double lo, double hi, std::uint32_t cells) {
    if (cells <= 1 || !(hi > lo) || !(v > lo)) return 0;  // NaN and v <= lo: the first cell
    const double f = (v - lo) / (hi - lo) * static_cast<double>(cells);
    if (!(f < static_cast<double>(cells))) return cells - 1;
    return std::min(cells - 1, static_cast<std::uint32_t>(f));
}

}  // namespace

Result<Subset> parseSubset(std::string_view text, std::string_view what) {
    const auto bad = [&] {
        return badInput(std::string(what), "",
                        "'" + std::string(text) + "' is not a subset I/N with 0 <= I < N <= " +
                            std::to_string(kMaxTiles));
    };
    const std::size_t slash = text.find('/');
    if (slash == std::string_view::npos) return bad();
    Subset s;
    const std::string_view a = text.substr(0, slash), b = text.substr(slash + 1);
    const auto ra = std::from_chars(a.data(), a.data() + a.size(), s.index);
    const auto rb = std::from_chars(b.data(), b.data() + b.size(), s.count);
    if (a.empty() || b.empty() || ra.ec != std::errc{} || ra.ptr != a.data() + a.size() ||
        rb.ec != std::errc{} || rb.ptr != b.data() + b.size())
        return bad();
    if (s.count < 1 || s.count > kMaxTiles || s.index >= s.count) return bad();
    return s;
}

std::uint32_t Tiling::tileOf(double x, double y) const {
    return cellOf(y, minY, maxY, gridY) * gridX + cellOf(x, minX, maxX, gridX);
}

void Tiling::tileBox(std::uint32_t tile, double& x0, double& y0, double& x1, double& y1) const {
    const std::uint32_t cx = tile % gridX, cy = tile / gridX;
    const double w = (maxX - minX) / gridX, h = (maxY - minY) / gridY;
    x0 = minX + w * cx;
    x1 = cx + 1 == gridX ? maxX : minX + w * (cx + 1);
    y0 = minY + h * cy;
    y1 = cy + 1 == gridY ? maxY : minY + h * (cy + 1);
}

Tiling makeTiling(std::uint32_t count, const Box3d& bounds) {
    Tiling t;
    if (!bounds.empty()) {
        t.minX = bounds.min.x;
        t.minY = bounds.min.y;
        t.maxX = bounds.max.x;
        t.maxY = bounds.max.y;
    }
    count = std::clamp<std::uint32_t>(count, 1, kMaxTiles);
    // A zero extent counts as a tiny one, so a line of points is cut across its length.
    const double ex = std::max(t.maxX - t.minX, 1e-9), ey = std::max(t.maxY - t.minY, 1e-9);
    double best = INFINITY;
    for (std::uint32_t gx = 1; gx <= count; ++gx) {
        if (count % gx) continue;
        const std::uint32_t gy = count / gx;
        const double misfit = std::abs(std::log((ex / gx) / (ey / gy)));
        if (misfit < best - 1e-12) {
            best = misfit;
            t.gridX = gx;
            t.gridY = gy;
        }
    }
    return t;
}

}  // namespace pcvr::cloud
