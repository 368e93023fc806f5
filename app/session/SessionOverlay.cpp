#include "app/session/SessionOverlay.h"

#include <cmath>
#include <cstdio>

namespace pcvr::session {

std::string lengthLabel(double metres) {
    char text[64];
    std::snprintf(text, sizeof text, "%.3f m", metres);
    return text;
}

std::string areaLabel(double squareMetres) {
    char text[64];
    std::snprintf(text, sizeof text, "%.3f m2", squareMetres);
    return text;
}

namespace {

const glm::vec4 kRayColor(0.3f, 0.9f, 1.0f, 0.8f);
const glm::vec4 kTargetColor(0.2f, 1.0f, 0.3f, 1.0f);
const glm::vec4 kClampedColor(1.0f, 0.6f, 0.1f, 1.0f);
const glm::vec4 kDistanceColor(1.0f, 0.9f, 0.1f, 1.0f);
const glm::vec4 kAreaColor(1.0f, 0.3f, 0.9f, 1.0f);
const glm::vec4 kAreaFill(1.0f, 0.3f, 0.9f, 0.3f);
const glm::vec4 kTapeColor(1.0f, 1.0f, 1.0f, 1.0f);
const glm::vec4 kLabelColor(1.0f, 1.0f, 1.0f, 1.0f);

struct Builder {
    render::OverlayScene scene;
    glm::dvec3 head;
    double metresPerUnit = 1.0;

    double near(const glm::dvec3& p) const { return std::max(glm::length(p - head), 1e-3); }
    void line(const glm::dvec3& a, const glm::dvec3& b, const glm::vec4& c) {
        scene.lines.push_back({a, b, c});
    }
    /** A small cross at p, 2 % of its distance from the head. */
    void mark(const glm::dvec3& p, const glm::vec4& c) {
        const double s = 0.01 * near(p);
        line(p - glm::dvec3(s, 0, 0), p + glm::dvec3(s, 0, 0), c);
        line(p - glm::dvec3(0, s, 0), p + glm::dvec3(0, s, 0), c);
        line(p - glm::dvec3(0, 0, s), p + glm::dvec3(0, 0, s), c);
    }
    /** A label above p. */
    void label(const glm::dvec3& p, std::string text) {
        const double h = 0.03 * near(p);
        scene.labels.push_back({p + glm::dvec3(0, 0, 0.5 * h), std::move(text), h, kLabelColor});
    }
    void measurement(const interaction::Measurement& m) {
        using interaction::MeasureKind;
        if (m.kind == MeasureKind::Area) {
            const auto& poly = m.polygon;
            for (std::size_t i = 0; i < poly.size(); ++i) {
                mark(poly[i], kAreaColor);
                if (poly.size() >= 2) line(poly[i], poly[(i + 1) % poly.size()], kAreaColor);
            }
            for (const interaction::Triangle& t : m.triangles)
                scene.triangles.push_back({{poly[t[0]], poly[t[1]], poly[t[2]]}, kAreaFill});
            if (poly.size() >= 3) {
                glm::dvec3 centre(0.0);
                for (const glm::dvec3& p : poly) centre += p - poly[0];
                centre = poly[0] + centre / static_cast<double>(poly.size());
                const double area = m.areaM2 * metresPerUnit * metresPerUnit;
                label(centre, m.message.empty() ? areaLabel(area)
                                                : areaLabel(area) + " (" + m.message + ")");
            }
            return;
        }
        const glm::vec4 c = m.kind == MeasureKind::Tape ? kTapeColor : kDistanceColor;
        for (const glm::dvec3& p : m.points) mark(p, c);
        if (m.points.size() == 2) {
            line(m.points[0], m.points[1], c);
            label((m.points[0] + m.points[1]) * 0.5, lengthLabel(m.lengthM * metresPerUnit));
        }
    }
    /** The tape: the line, a tick at every marking across it, its length above the middle. */
    void tape(const interaction::Measurement& m) {
        const glm::dvec3 a = m.points[0];
        const glm::dvec3 b = m.points[1];
        line(a, b, kTapeColor);
        const double spacing = interaction::tapeMarkSpacingM(m.lengthM);
        if (spacing > 0.0) {
            const glm::dvec3 dir = (b - a) / m.lengthM;
            glm::dvec3 across = glm::cross(dir, glm::dvec3(0, 0, 1));
            if (glm::length(across) < 1e-6) across = glm::dvec3(1, 0, 0);
            across = glm::normalize(across) * (0.15 * spacing);
            const auto ticks = static_cast<int>(std::floor(m.lengthM / spacing + 1e-6));
            for (int i = 0; i <= ticks; ++i) {
                const glm::dvec3 p = a + dir * (i * spacing);
                line(p - across, p + across, kTapeColor);
            }
        }
        label((a + b) * 0.5, lengthLabel(m.lengthM * metresPerUnit));
    }
};

}  // namespace

std::optional<render::OverlayScene::Panel> menuPanel(const interaction::Menu& menu,
                                                     const hmd::FrameInput& input, const Rig& rig) {
    if (!menu.isOpen()) return std::nullopt;
    constexpr double kWidthM = 0.2;
    constexpr double kRowM = 0.018;
    const Pose head = input.head.pose;
    const hmd::TrackedPose& hand = input.controllers[menu.settings().hand];
    // Tracking space: y up. The panel's bottom centre.
    const glm::dvec3 anchor = hand.valid ? hand.pose.position + glm::dvec3(0.0, 0.11, 0.0)
                                         : head.position + head.forward() * 0.5;
    const Pose headWorld = rig.worldPose(head);
    render::OverlayScene::Panel p;
    p.right = glm::normalize(headWorld.orientation * glm::dvec3(1, 0, 0));
    p.down = glm::normalize(headWorld.orientation * glm::dvec3(0, -1, 0));
    p.widthM = kWidthM * rig.scale;
    p.rowHeightM = kRowM * rig.scale;
    for (const interaction::MenuRow& row : menu.rows()) {
        const std::string value =
            row.current >= 0 && row.current < static_cast<int>(row.values.size())
                ? row.values[static_cast<std::size_t>(row.current)]
                : std::string("?");
        p.rows.push_back(row.label + ": " + value);
    }
    p.highlighted = menu.highlighted();
    const double heightM = p.rowHeightM * (static_cast<double>(p.rows.size()) + 0.5);
    p.topLeft = rig.worldPoint(anchor) - p.right * (0.5 * p.widthM) - p.down * heightM;
    return p;
}

render::OverlayScene overlayFor(const interaction::Tools& tools,
                                const locomotion::Locomotion& locomotion, const Rig& rig,
                                const Pose& headWorld, double metresPerUnit) {
    Builder b;
    b.head = headWorld.position;
    b.metresPerUnit = metresPerUnit;
    if (const auto& ray = tools.ray()) {
        b.line(ray->origin, ray->origin + ray->direction * (2.0 * rig.scale), kRayColor);
    }
    if (const auto& target = locomotion.target()) {
        const glm::vec4 c = target->clamped ? kClampedColor : kTargetColor;
        const double s = 0.25 * rig.scale;
        const glm::dvec3 f = target->feetWorld;
        b.line(f - glm::dvec3(s, 0, 0), f + glm::dvec3(s, 0, 0), c);
        b.line(f - glm::dvec3(0, s, 0), f + glm::dvec3(0, s, 0), c);
        b.line(target->rayWorld.origin, f, kRayColor);
    }
    b.scene.vignette = locomotion.vignette();
    for (const interaction::Measurement& m : tools.ended()) b.measurement(m);
    if (tools.current()) b.measurement(*tools.current());
    if (tools.tape()) b.tape(*tools.tape());
    return std::move(b.scene);
}

}  // namespace pcvr::session
