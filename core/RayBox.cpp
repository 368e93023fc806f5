#include "core/RayBox.h"

#include <algorithm>
#include <utility>

namespace pcvr {

std::optional<double> rayBoxEntry(const Ray& ray, const Box3d& box, double maxT) {
    double enter = 0.0, exit = maxT;
    for (int a = 0; a < 3; ++a) {
        const double o = ray.origin[a], d = ray.direction[a];
        if (d == 0.0) {
            if (o < box.min[a] || o > box.max[a]) return std::nullopt;
            continue;
        }
        double t0 = (box.min[a] - o) / d, t1 = (box.max[a] - o) / d;
        if (t0 > t1) std::swap(t0, t1);
        enter = std::max(enter, t0);
        exit = std::min(exit, t1);
        if (enter > exit) return std::nullopt;
    }
    return enter;
}

}  // namespace pcvr
