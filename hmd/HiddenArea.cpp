#include "hmd/HiddenArea.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace pcvr::hmd {
namespace {

double cross(glm::dvec2 a, glm::dvec2 b) {
    return a.x * b.y - a.y * b.x;
}

/** Distance from c along unit direction d to the border of the unit square (c inside). */
double toBorder(glm::dvec2 c, glm::dvec2 d) {
    double t = std::numeric_limits<double>::infinity();
    if (d.x > 0) t = std::min(t, (1.0 - c.x) / d.x);
    if (d.x < 0) t = std::min(t, -c.x / d.x);
    if (d.y > 0) t = std::min(t, (1.0 - c.y) / d.y);
    if (d.y < 0) t = std::min(t, -c.y / d.y);
    return t;
}

/** Distance from the ellipse centre to its boundary along unit direction d. */
double toEllipse(glm::dvec2 radius, glm::dvec2 d) {
    const double qx = d.x / radius.x;
    const double qy = d.y / radius.y;
    return 1.0 / std::sqrt(qx * qx + qy * qy);
}

void addTriangle(HiddenAreaMesh& mesh, glm::dvec2 a, glm::dvec2 b, glm::dvec2 c) {
    // Slivers where the ellipse touches the border carry no pixels; leave them out.
    if (std::abs(cross(b - a, c - a)) < 1e-12) return;
    mesh.vertices.emplace_back(a);
    mesh.vertices.emplace_back(b);
    mesh.vertices.emplace_back(c);
}

}  // namespace

HiddenAreaMesh ellipseHiddenArea(glm::dvec2 center, glm::dvec2 radius, int segments) {
    segments = std::max(segments, 8);
    // Inside the viewport, so that every ray from it meets the border once.
    center = glm::clamp(center, glm::dvec2(1e-6), glm::dvec2(1.0 - 1e-6));
    // Directions: evenly spaced, plus the four corners, so that each wedge between two
    // consecutive directions meets exactly one border edge and its outer part is a quad.
    std::vector<double> angles;
    angles.reserve(static_cast<std::size_t>(segments) + 4);
    for (int i = 0; i < segments; ++i) angles.push_back(2.0 * std::numbers::pi * i / segments);
    for (glm::dvec2 corner :
         {glm::dvec2(0, 0), glm::dvec2(1, 0), glm::dvec2(1, 1), glm::dvec2(0, 1)}) {
        double a = std::atan2(corner.y - center.y, corner.x - center.x);
        if (a < 0) a += 2.0 * std::numbers::pi;
        angles.push_back(a);
    }
    std::sort(angles.begin(), angles.end());
    angles.erase(std::unique(angles.begin(), angles.end(),
                             [](double a, double b) { return std::abs(a - b) < 1e-12; }),
                 angles.end());

    HiddenAreaMesh mesh;
    const auto inner = [&](double a, double border) {
        const glm::dvec2 d{std::cos(a), std::sin(a)};
        return center + d * std::min(toEllipse(radius, d), border);
    };
    const auto outer = [&](double a, double& border) {
        const glm::dvec2 d{std::cos(a), std::sin(a)};
        border = toBorder(center, d);
        return center + d * border;
    };
    for (std::size_t i = 0; i < angles.size(); ++i) {
        const double a0 = angles[i];
        const double a1 = angles[(i + 1) % angles.size()];
        double b0 = 0.0;
        double b1 = 0.0;
        const glm::dvec2 o0 = outer(a0, b0);
        const glm::dvec2 o1 = outer(a1, b1);
        const glm::dvec2 i0 = inner(a0, b0);
        const glm::dvec2 i1 = inner(a1, b1);
        addTriangle(mesh, i0, o0, o1);
        addTriangle(mesh, i0, o1, i1);
    }
    return mesh;
}

HiddenAreaMesh lensHiddenArea(const FovTangents& fov, glm::dvec2 radius, int segments) {
    const glm::dvec2 axis{-fov.left / (fov.right - fov.left), -fov.down / (fov.up - fov.down)};
    return ellipseHiddenArea(axis, radius, segments);
}

Result<HiddenAreaMesh> hiddenAreaFromTangentMask(std::span<const glm::vec2> tangentVertices,
                                                 std::span<const std::uint32_t> indices,
                                                 const FovTangents& fov) {
    if (indices.size() % 3 != 0)
        return badInput("", "visibility mask",
                        std::to_string(indices.size()) + " indices are not whole triangles");
    HiddenAreaMesh mesh;
    mesh.vertices.reserve(indices.size());
    const double w = fov.right - fov.left;
    const double h = fov.up - fov.down;
    for (std::size_t i = 0; i < indices.size(); ++i) {
        if (indices[i] >= tangentVertices.size())
            return badInput("", "visibility mask",
                            "index " + std::to_string(i) + " is " + std::to_string(indices[i]) +
                                ", past " + std::to_string(tangentVertices.size()) + " vertices");
        const glm::vec2 t = tangentVertices[indices[i]];
        mesh.vertices.emplace_back(static_cast<float>((t.x - fov.left) / w),
                                   static_cast<float>((t.y - fov.down) / h));
    }
    return mesh;
}

double hiddenAreaFraction(const HiddenAreaMesh& mesh) {
    double area = 0.0;
    for (std::size_t i = 0; i + 2 < mesh.vertices.size(); i += 3)
        area += 0.5 * std::abs(cross(glm::dvec2(mesh.vertices[i + 1] - mesh.vertices[i]),
                                     glm::dvec2(mesh.vertices[i + 2] - mesh.vertices[i])));
    return area;
}

bool hiddenAreaCovers(const HiddenAreaMesh& mesh, glm::dvec2 p) {
    for (std::size_t i = 0; i + 2 < mesh.vertices.size(); i += 3) {
        const glm::dvec2 a = mesh.vertices[i];
        const glm::dvec2 b = mesh.vertices[i + 1];
        const glm::dvec2 c = mesh.vertices[i + 2];
        const double d1 = cross(b - a, p - a);
        const double d2 = cross(c - b, p - b);
        const double d3 = cross(a - c, p - c);
        const bool neg = d1 < 0 || d2 < 0 || d3 < 0;
        const bool pos = d1 > 0 || d2 > 0 || d3 > 0;
        if (!(neg && pos)) return true;
    }
    return false;
}

}  // namespace pcvr::hmd
