#include "interaction/Geometry.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

namespace pcvr::interaction {

glm::dvec2 PlaneFit::project(const glm::dvec3& p) const {
    const glm::dvec3 d = p - origin;
    return {glm::dot(d, u), glm::dot(d, v)};
}

glm::dvec3 PlaneFit::unproject(const glm::dvec2& q) const {
    return origin + u * q.x + v * q.y;
}

namespace {

/** Eigen decomposition of a symmetric 3x3 matrix by cyclic Jacobi rotations: eigenvalues in
 *  values, eigenvectors in the columns of vectors. Accurate for the small, well-scaled
 *  covariances of picked points; converges in a handful of sweeps. */
void symmetricEigen(glm::dmat3 a, glm::dvec3& values, glm::dmat3& vectors) {
    vectors = glm::dmat3(1.0);
    for (int sweep = 0; sweep < 50; ++sweep) {
        const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        const double diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
        if (off <= 1e-30 * diag || off == 0.0) break;
        for (int p = 0; p < 2; ++p) {
            for (int q = p + 1; q < 3; ++q) {
                const double apq = a[q][p];
                if (apq == 0.0) continue;
                const double theta = (a[q][q] - a[p][p]) / (2.0 * apq);
                const double t = (theta >= 0.0 ? 1.0 : -1.0) /
                                 (std::abs(theta) + std::sqrt(theta * theta + 1.0));
                const double c = 1.0 / std::sqrt(t * t + 1.0);
                const double s = t * c;
                glm::dmat3 j(1.0);  // column-major: j[col][row]
                j[p][p] = c;
                j[q][q] = c;
                j[q][p] = s;
                j[p][q] = -s;
                a = glm::transpose(j) * a * j;
                a[q][p] = a[p][q] = 0.0;
                vectors = vectors * j;
            }
        }
    }
    values = {a[0][0], a[1][1], a[2][2]};
}

}  // namespace

std::optional<PlaneFit> fitPlane(std::span<const glm::dvec3> points) {
    if (points.size() < 3) return std::nullopt;
    // Relative to the first point: differences of georeferenced coordinates are exact to their
    // last bit, sums of squares of 5e6 are not.
    const glm::dvec3 base = points[0];
    glm::dvec3 mean(0.0);
    for (const glm::dvec3& p : points) mean += p - base;
    mean /= static_cast<double>(points.size());
    glm::dmat3 cov(0.0);
    for (const glm::dvec3& p : points) {
        const glm::dvec3 d = p - base - mean;
        cov += glm::outerProduct(d, d);
    }
    cov /= static_cast<double>(points.size());
    glm::dvec3 values;
    glm::dmat3 vectors;
    symmetricEigen(cov, values, vectors);
    int order[3] = {0, 1, 2};  // largest eigenvalue first
    std::sort(order, order + 3, [&](int x, int y) { return values[x] > values[y]; });
    const double largest = values[order[0]];
    const double middle = values[order[1]];
    // On one line (or one point): no spread across the widest direction.
    if (!(largest > 0.0) || !(middle > 1e-18 * largest)) return std::nullopt;
    PlaneFit fit;
    fit.origin = base + mean;
    fit.u = glm::normalize(vectors[order[0]]);
    fit.normal = glm::normalize(vectors[order[2]]);
    // Re-orthogonalised so that (u, v, normal) is a right-handed orthonormal frame.
    fit.u = glm::normalize(fit.u - fit.normal * glm::dot(fit.u, fit.normal));
    fit.v = glm::cross(fit.normal, fit.u);
    double sum = 0.0;
    for (const glm::dvec3& p : points) {
        const double d = glm::dot(p - fit.origin, fit.normal);
        sum += d * d;
    }
    fit.rmsM = std::sqrt(sum / static_cast<double>(points.size()));
    return fit;
}

double signedArea2(std::span<const glm::dvec2> polygon) {
    if (polygon.size() < 3) return 0.0;
    // Relative to the first vertex, so large coordinates do not cancel.
    const glm::dvec2 o = polygon[0];
    double sum = 0.0;
    for (std::size_t i = 1; i + 1 < polygon.size(); ++i) {
        const glm::dvec2 a = polygon[i] - o;
        const glm::dvec2 b = polygon[i + 1] - o;
        sum += a.x * b.y - a.y * b.x;
    }
    return sum;
}

namespace {

constexpr double kSameEps = 1e-9;     ///< normalised distance under which points are the same
constexpr double kOrientEps = 1e-13;  ///< normalised doubled area under which a turn is straight

double orient(const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c) {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

double pointSegmentDistance(const glm::dvec2& p, const glm::dvec2& a, const glm::dvec2& b) {
    const glm::dvec2 ab = b - a;
    const double len2 = glm::dot(ab, ab);
    double t = len2 > 0.0 ? glm::dot(p - a, ab) / len2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    return glm::length(p - (a + ab * t));
}

/** Closed segments ab and cd cross or touch (within kSameEps). */
bool segmentsMeet(const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c,
                  const glm::dvec2& d) {
    const double o1 = orient(a, b, c);
    const double o2 = orient(a, b, d);
    const double o3 = orient(c, d, a);
    const double o4 = orient(c, d, b);
    if (((o1 > 0.0 && o2 < 0.0) || (o1 < 0.0 && o2 > 0.0)) &&
        ((o3 > 0.0 && o4 < 0.0) || (o3 < 0.0 && o4 > 0.0)))
        return true;
    return pointSegmentDistance(c, a, b) <= kSameEps || pointSegmentDistance(d, a, b) <= kSameEps ||
           pointSegmentDistance(a, c, d) <= kSameEps || pointSegmentDistance(b, c, d) <= kSameEps;
}

/** The polygon scaled into the unit square (its bounding box's longer side becomes 1), so the
 *  predicates' tolerances are relative to its extent. Empty for a polygon of no extent. */
std::vector<glm::dvec2> normalised(std::span<const glm::dvec2> polygon) {
    glm::dvec2 lo(std::numeric_limits<double>::infinity());
    glm::dvec2 hi(-std::numeric_limits<double>::infinity());
    for (const glm::dvec2& p : polygon) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    const double extent = std::max(hi.x - lo.x, hi.y - lo.y);
    if (!(extent > 0.0) || !std::isfinite(extent)) return {};
    std::vector<glm::dvec2> q;
    q.reserve(polygon.size());
    for (const glm::dvec2& p : polygon) q.push_back((p - lo) / extent);
    return q;
}

bool selfIntersectingNormalised(std::span<const glm::dvec2> q) {
    const std::size_t n = q.size();
    for (std::size_t i = 0; i < n; ++i) {
        const glm::dvec2& a = q[i];
        const glm::dvec2& b = q[(i + 1) % n];
        const glm::dvec2& c = q[(i + 2) % n];
        // Neighbouring edges a-b and b-c fold back over each other: a straight turn backwards.
        const glm::dvec2 ab = b - a;
        const glm::dvec2 bc = c - b;
        if (std::abs(orient(a, b, c)) <= kSameEps * glm::length(ab) * glm::length(bc) &&
            glm::dot(ab, bc) < 0.0)
            return true;
        for (std::size_t j = i + 2; j < n; ++j) {
            if ((j + 1) % n == i) continue;  // the edge before i is its neighbour
            if (segmentsMeet(a, b, q[j], q[(j + 1) % n])) return true;
        }
    }
    return false;
}

bool hasDuplicates(std::span<const glm::dvec2> q) {
    for (std::size_t i = 0; i < q.size(); ++i)
        for (std::size_t j = i + 1; j < q.size(); ++j)
            if (glm::length(q[i] - q[j]) <= kSameEps) return true;
    return false;
}

/** Point strictly inside the polygon by the even-odd rule. */
bool insidePolygon(std::span<const glm::dvec2> q, const glm::dvec2& p) {
    bool inside = false;
    for (std::size_t i = 0, j = q.size() - 1; i < q.size(); j = i++) {
        const glm::dvec2& a = q[i];
        const glm::dvec2& b = q[j];
        if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x)
            inside = !inside;
    }
    return inside;
}

/** p strictly inside the circumcircle of the counter-clockwise triangle abc. */
bool inCircumcircle(const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c,
                    const glm::dvec2& p) {
    const double adx = a.x - p.x, ady = a.y - p.y;
    const double bdx = b.x - p.x, bdy = b.y - p.y;
    const double cdx = c.x - p.x, cdy = c.y - p.y;
    const double det = (adx * adx + ady * ady) * (bdx * cdy - cdx * bdy) -
                       (bdx * bdx + bdy * bdy) * (adx * cdy - cdx * ady) +
                       (cdx * cdx + cdy * cdy) * (adx * bdy - bdx * ady);
    return det > 0.0;
}

std::vector<Triangle> bowyerWatson(std::span<const glm::dvec2> q) {
    const int n = static_cast<int>(q.size());
    // Points on one circle (a regular polygon, a rectangle) make the in-circle test zero up to
    // rounding, and decisions that rounding takes both ways fold triangles over. The test runs
    // on the points moved by a fixed pseudo-random 1e-8 of the extent each, which puts them in
    // general position; the triangles are those of the points as given.
    std::vector<glm::dvec2> pts;
    std::uint64_t state = 0x9E3779B97F4A7C15ull;
    const auto jitter = [&state] {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return (static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5) * 2e-8;
    };
    for (const glm::dvec2& p : q) {
        const double dx = jitter();
        pts.push_back(p + glm::dvec2(dx, jitter()));
    }
    constexpr double kSuper = 1e3;
    pts.push_back({0.5 - 2.0 * kSuper, 0.5 - kSuper});
    pts.push_back({0.5 + 2.0 * kSuper, 0.5 - kSuper});
    pts.push_back({0.5, 0.5 + 2.0 * kSuper});
    std::vector<Triangle> tris{{n, n + 1, n + 2}};
    for (int i = 0; i < n; ++i) {
        const glm::dvec2& p = pts[i];
        std::vector<Triangle> keep;
        std::vector<std::pair<int, int>> edges;  // the cavity's edges, each with its count
        for (const Triangle& t : tris) {
            if (inCircumcircle(pts[t[0]], pts[t[1]], pts[t[2]], p)) {
                for (int e = 0; e < 3; ++e) edges.emplace_back(t[e], t[(e + 1) % 3]);
            } else {
                keep.push_back(t);
            }
        }
        // The cavity's boundary: edges of exactly one bad triangle (a shared one appears once in
        // each direction).
        for (const auto& [a, b] : edges) {
            // a and b by value: clang before 16 cannot capture structured bindings.
            const bool shared = std::any_of(
                edges.begin(), edges.end(),
                [a = a, b = b](const auto& e) { return e.first == b && e.second == a; });
            if (shared) continue;
            // A cavity that rounding made not star-shaped would fold a triangle over.
            if (orient(pts[a], pts[b], p) > 0.0) keep.push_back({a, b, i});
        }
        tris = std::move(keep);
    }
    std::vector<Triangle> out;
    for (const Triangle& t : tris) {
        if (t[0] >= n || t[1] >= n || t[2] >= n) continue;
        if (orient(q[t[0]], q[t[1]], q[t[2]]) <= kOrientEps) continue;
        const glm::dvec2 centroid = (q[t[0]] + q[t[1]] + q[t[2]]) / 3.0;
        if (insidePolygon(q, centroid)) out.push_back(t);
    }
    std::sort(out.begin(), out.end());
    return out;
}

/** Whether triangle (a, b, c) of loop may be closed on the loop's edge a-b (a, b, c are
 *  positions in loop). */
bool validTriangle(std::span<const glm::dvec2> q, const std::vector<int>& loop, std::size_t a,
                   std::size_t b, std::size_t c) {
    const glm::dvec2& pa = q[loop[a]];
    const glm::dvec2& pb = q[loop[b]];
    const glm::dvec2& pc = q[loop[c]];
    if (orient(pa, pb, pc) <= kOrientEps) return false;
    const std::size_t n = loop.size();
    for (std::size_t k = 0; k < n; ++k) {
        if (k == a || k == b || k == c) continue;
        const glm::dvec2& v = q[loop[k]];
        // Inside or on the sides of the triangle.
        if (orient(pa, pb, v) >= -kOrientEps && orient(pb, pc, v) >= -kOrientEps &&
            orient(pc, pa, v) >= -kOrientEps)
            return false;
        if (pointSegmentDistance(v, pa, pc) <= kSameEps ||
            pointSegmentDistance(v, pc, pb) <= kSameEps)
            return false;
    }
    // The new sides a-c and c-b must not meet an edge of the loop that does not end in them.
    for (std::size_t k = 0; k < n; ++k) {
        const std::size_t k1 = (k + 1) % n;
        for (const auto& [s, t] : {std::pair{a, c}, std::pair{c, b}}) {
            if (k == s || k == t || k1 == s || k1 == t) continue;
            if (segmentsMeet(q[loop[s]], q[loop[t]], q[loop[k]], q[loop[k1]])) return false;
        }
    }
    return true;
}

/** Empty when no loop edge admits a triangle (the polygon is not simple). */
std::vector<Triangle> advancingFront(std::span<const glm::dvec2> q) {
    std::vector<Triangle> out;
    std::vector<std::vector<int>> fronts(1);
    for (int i = 0; i < static_cast<int>(q.size()); ++i) fronts[0].push_back(i);
    while (!fronts.empty()) {
        std::vector<int> loop = std::move(fronts.back());
        fronts.pop_back();
        const std::size_t n = loop.size();
        if (n < 3) continue;
        if (n == 3) {
            if (orient(q[loop[0]], q[loop[1]], q[loop[2]]) > kOrientEps)
                out.push_back({loop[0], loop[1], loop[2]});
            continue;
        }
        // The front's edges, shortest first: the shortest closes the best-shaped triangle.
        std::vector<std::size_t> edges(n);
        for (std::size_t i = 0; i < n; ++i) edges[i] = i;
        auto length = [&](std::size_t i) { return glm::length(q[loop[(i + 1) % n]] - q[loop[i]]); };
        std::stable_sort(edges.begin(), edges.end(),
                         [&](std::size_t x, std::size_t y) { return length(x) < length(y); });
        bool advanced = false;
        for (std::size_t a : edges) {
            const std::size_t b = (a + 1) % n;
            std::size_t best = n;
            double bestAngle = -1.0;
            for (std::size_t c = 0; c < n; ++c) {
                if (c == a || c == b || !validTriangle(q, loop, a, b, c)) continue;
                const glm::dvec2 ca = q[loop[a]] - q[loop[c]];
                const glm::dvec2 cb = q[loop[b]] - q[loop[c]];
                const double angle = std::acos(
                    std::clamp(glm::dot(ca, cb) / (glm::length(ca) * glm::length(cb)), -1.0, 1.0));
                if (angle > bestAngle) {
                    bestAngle = angle;
                    best = c;
                }
            }
            if (best == n) continue;
            out.push_back({loop[a], loop[b], loop[best]});
            // Loop b..best closed by best-b, and best..a closed by a-best.
            std::vector<int> first;
            for (std::size_t k = b;; k = (k + 1) % n) {
                first.push_back(loop[k]);
                if (k == best) break;
            }
            std::vector<int> second;
            for (std::size_t k = best;; k = (k + 1) % n) {
                second.push_back(loop[k]);
                if (k == a) break;
            }
            fronts.push_back(std::move(first));
            fronts.push_back(std::move(second));
            advanced = true;
            break;
        }
        // Only a loop that is not simple has no edge to advance from; zero-area loops (every
        // vertex on one line) end here too, and enclose nothing.
        if (!advanced) {
            std::vector<glm::dvec2> pts;
            for (int i : loop) pts.push_back(q[i]);
            if (std::abs(signedArea2(pts)) > kOrientEps) return {};
        }
    }
    std::sort(out.begin(), out.end());
    return out;
}

}  // namespace

bool selfIntersecting(std::span<const glm::dvec2> polygon) {
    if (polygon.size() < 3) return false;
    const std::vector<glm::dvec2> q = normalised(polygon);
    if (q.empty()) return true;  // every vertex in one place
    return selfIntersectingNormalised(q);
}

std::string_view triangulationName(Triangulation t) {
    return t == Triangulation::BowyerWatson ? "bowyer_watson" : "advancing_front";
}

std::optional<Triangulation> triangulationFromName(std::string_view name) {
    if (name == "bowyer_watson") return Triangulation::BowyerWatson;
    if (name == "advancing_front") return Triangulation::AdvancingFront;
    return std::nullopt;
}

std::vector<Triangle> triangulate(std::span<const glm::dvec2> polygon, Triangulation method) {
    if (polygon.size() < 3) return {};
    std::vector<glm::dvec2> q = normalised(polygon);
    if (q.empty() || hasDuplicates(q) || selfIntersectingNormalised(q)) return {};
    if (std::abs(signedArea2(q)) <= kOrientEps) return {};
    // Work counter-clockwise; map indices back at the end.
    const bool reversed = signedArea2(q) < 0.0;
    const int n = static_cast<int>(q.size());
    if (reversed) std::reverse(q.begin(), q.end());
    std::vector<Triangle> tris =
        method == Triangulation::BowyerWatson ? bowyerWatson(q) : advancingFront(q);
    if (reversed) {
        // The same points, so the same (counter-clockwise) turn; only the indices change.
        for (Triangle& t : tris)
            for (int& i : t) i = n - 1 - i;
        std::sort(tris.begin(), tris.end());
    }
    return tris;
}

double trianglesArea(std::span<const glm::dvec2> polygon, std::span<const Triangle> triangles) {
    double sum = 0.0;
    for (const Triangle& t : triangles) {
        const glm::dvec2 a = polygon[t[0]];
        sum += std::abs(orient(a, polygon[t[1]], polygon[t[2]]));
    }
    return 0.5 * sum;
}

}  // namespace pcvr::interaction
