#include "cloud/store/Selector.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcvr::cloud {
namespace {

constexpr double kInsidePriority = std::numeric_limits<double>::max();
constexpr double kPi = 3.14159265358979323846;

bool finite(const glm::dvec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

/** Euclidean length without overflow or underflow, like std::hypot but without its cost (it
 *  is several times slower than this and ran three times per node). */
double length(const glm::dvec3& v) {
    const double m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
    if (m > 1e150 || (m < 1e-150 && m > 0.0)) {
        const glm::dvec3 u = v / m;
        return m * std::sqrt(glm::dot(u, u));
    }
    return std::sqrt(glm::dot(v, v));
}

/** Heap order: a below b when a is less important; equal priorities go by cloud, then node, so
 *  the pop order never depends on the heap's internal layout. */
template <typename C>
bool lessImportant(const C& a, const C& b) {
    if (a.priority != b.priority) return a.priority < b.priority;
    if (a.cloud != b.cloud) return a.cloud > b.cloud;
    return a.node > b.node;
}

}  // namespace

double Selector::priorityOf(const StoreNode& node) const {
    const Box3d& box = node.bounds;
    if (box.empty() || !finite(box.min) || !finite(box.max)) return -1.0;
    // Half sizes and centre are formed before any eye is subtracted, then each eye is subtracted
    // in double: at 1e7 m coordinates that keeps nanometre resolution.
    const glm::dvec3 half = (box.max - box.min) * 0.5;
    const glm::dvec3 centre = box.min + half;
    const double radius = length(half);
    double best = -1.0;
    for (const Frustum& f : mFrusta) {
        const glm::dvec3 c = centre - f.eye;
        bool inside = true;
        for (int p = 0; p < 5 && inside; ++p) {
            const glm::dvec3& n = f.normal[p];
            const double reach =
                std::abs(n.x) * half.x + std::abs(n.y) * half.y + std::abs(n.z) * half.z;
            inside = glm::dot(n, c) + f.offset[p] + reach >= 0.0;
        }
        if (!inside) continue;
        const double distance = length(c);
        if (distance <= radius) return kInsidePriority;
        // Tangent of the sphere's angular radius, written so that a huge distance-to-radius
        // ratio goes to 0 instead of overflowing.
        const double ratio = distance / radius;  // > 1; +inf for a zero radius
        const double tangent = 1.0 / std::sqrt((ratio - 1.0) * (ratio + 1.0));
        best = std::max(best, tangent * f.pixelsPerTangent);
    }
    return best;
}

void Selector::select(std::span<const std::span<const StoreNode>> clouds,
                      std::span<const View> views, Selection& out) {
    out.nodes.clear();
    out.frontToBack.clear();
    out.points = 0;
    out.visited = 0;
    out.budgetReached = false;
    mHeap.clear();
    mFrusta.clear();

    glm::dvec3 middle(0.0);
    for (const View& v : views) {
        const FovTangents& t = v.fov;
        if (v.width <= 0 || v.height <= 0 || !(t.right > t.left) || !(t.up > t.down) ||
            !std::isfinite(t.right - t.left) || !std::isfinite(t.up - t.down) ||
            !finite(v.eyeInWorld.position))
            continue;
        Frustum f;
        f.eye = v.eyeInWorld.position;
        const glm::dquat q = glm::normalize(v.eyeInWorld.orientation);
        // Eye space looks along -Z; a point (x, y, z) is inside when x / -z lies in
        // [left, right], y / -z in [down, up] and -z >= near. Each side plane passes through the
        // eye; only the near plane is offset.
        const glm::dvec3 eyeNormals[5] = {{1.0, 0.0, t.left},
                                          {-1.0, 0.0, -t.right},
                                          {0.0, 1.0, t.down},
                                          {0.0, -1.0, -t.up},
                                          {0.0, 0.0, -1.0}};
        for (int p = 0; p < 5; ++p) {
            f.normal[p] = q * glm::normalize(eyeNormals[p]);
            f.offset[p] = 0.0;
        }
        f.offset[4] = std::isfinite(v.nearM) ? -std::max(0.0, v.nearM) : 0.0;
        f.pixelsPerTangent = std::max(v.width / (t.right - t.left), v.height / (t.up - t.down));
        mFrusta.push_back(f);
        middle += f.eye;
    }
    if (mFrusta.empty()) return;
    middle /= static_cast<double>(mFrusta.size());

    const double minRadiusPx = mSettings.minNodePixels * 0.5;
    const double density = mSettings.pointsPerPixel > 0.0 ? mSettings.pointsPerPixel : 1.0;
    const auto consider = [&](std::uint32_t cloud, std::uint32_t node) {
        if (cloud < mHidden.size() && node < mHidden[cloud].size() && mHidden[cloud][node]) return;
        ++out.visited;
        const double priority = priorityOf(clouds[cloud][node]);
        if (priority < 0.0 || priority < minRadiusPx) return;
        mHeap.push_back({priority, cloud, node});
        std::push_heap(mHeap.begin(), mHeap.end(), lessImportant<Candidate>);
    };
    for (std::uint32_t c = 0; c < clouds.size(); ++c)
        if (!clouds[c].empty()) consider(c, 0);

    std::uint64_t remaining = mSettings.pointBudget;
    while (!mHeap.empty()) {
        std::pop_heap(mHeap.begin(), mHeap.end(), lessImportant<Candidate>);
        const Candidate top = mHeap.back();
        mHeap.pop_back();
        const std::span<const StoreNode> nodes = clouds[top.cloud];
        const StoreNode& node = nodes[top.node];
        if (node.points > remaining) {
            out.budgetReached = true;
            continue;
        }
        remaining -= node.points;
        out.points += node.points;
        SelectedNode& s = out.nodes.emplace_back();
        s.cloud = top.cloud;
        s.node = top.node;
        s.points = node.points;
        s.priority = top.priority;
        s.distanceM = length(node.bounds.center() - middle);

        // Refine while the node's points are sparser than the pixels of its disc; the area is
        // +inf for an eye inside the node, so those always refine.
        const double areaPx = kPi * top.priority * top.priority;
        if (!(static_cast<double>(node.points) < density * areaPx)) continue;
        // Children come after their parent in breadth-first order; a table that says otherwise
        // is not followed, so a malformed one cannot loop.
        if (node.childCount == 0 || node.firstChild <= static_cast<std::int32_t>(top.node) ||
            static_cast<std::size_t>(node.firstChild) + node.childCount > nodes.size())
            continue;
        for (std::uint32_t k = 0; k < node.childCount; ++k)
            consider(top.cloud, static_cast<std::uint32_t>(node.firstChild) + k);
    }

    out.frontToBack.resize(out.nodes.size());
    for (std::uint32_t i = 0; i < out.frontToBack.size(); ++i) out.frontToBack[i] = i;
    std::sort(out.frontToBack.begin(), out.frontToBack.end(),
              [&](std::uint32_t i, std::uint32_t j) {
                  const SelectedNode& a = out.nodes[i];
                  const SelectedNode& b = out.nodes[j];
                  if (a.distanceM != b.distanceM) return a.distanceM < b.distanceM;
                  if (a.cloud != b.cloud) return a.cloud < b.cloud;
                  return a.node < b.node;
              });
}

}  // namespace pcvr::cloud
