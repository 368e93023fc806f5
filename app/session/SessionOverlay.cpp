#include "app/session/SessionOverlay.h"

#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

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
const glm::vec4 kTapeColor(1.0f, 0.82f, 0.1f, 0.95f);
const glm::vec4 kTapeMarkColor(0.02f, 0.02f, 0.02f, 1.0f);
const glm::vec4 kLabelColor(1.0f, 1.0f, 1.0f, 1.0f);
const glm::vec4 kNoticeColor(0.5f, 1.0f, 0.55f, 1.0f);
const glm::vec4 kBodyColor(0.16f, 0.16f, 0.18f, 1.0f);
const glm::vec4 kTipColor(0.95f, 0.95f, 0.95f, 1.0f);
/** Each hand's accent (the model's head): left blue, right orange. */
const std::array<glm::vec4, 2> kHandColor{glm::vec4(0.15f, 0.45f, 1.0f, 1.0f),
                                          glm::vec4(1.0f, 0.5f, 0.1f, 1.0f)};
/** A stand-in hand, head frame (x right, y up, z back), for the right hand (x mirrored for the
 *  left): below the view, on its side, ahead of the eyes. */
const glm::dvec3 kStandInOffsetM(0.12, -0.3, -0.4);
/** The tape's band width, tracking metres. */
constexpr double kTapeWidthM = 0.03;

struct Builder {
    render::OverlayScene scene;
    glm::dvec3 head;
    double metresPerUnit = 1.0;
    double scale = 1.0;  ///< the rig's: world units per tracking metre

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
        if (m.kind == MeasureKind::Tape && m.points.size() == 2) {
            tape(m);
            return;
        }
        for (const glm::dvec3& p : m.points) mark(p, kDistanceColor);
        if (m.points.size() == 2) {
            line(m.points[0], m.points[1], kDistanceColor);
            label((m.points[0] + m.points[1]) * 0.5, lengthLabel(m.lengthM * metresPerUnit));
        }
    }
    /** The tape: a yellow band between its ends, facing the head, kTapeWidthM * scale wide,
     *  ruled with a mark across it at every marking and half across at every half marking,
     *  its length above the middle. */
    void tape(const interaction::Measurement& m) {
        const glm::dvec3 a = m.points[0];
        const glm::dvec3 b = m.points[1];
        label((a + b) * 0.5, lengthLabel(m.lengthM * metresPerUnit));
        if (!(m.lengthM > 0.0)) return;
        const glm::dvec3 dir = (b - a) / m.lengthM;
        glm::dvec3 across = glm::cross(dir, head - (a + b) * 0.5);
        if (!(glm::length(across) > 1e-9 * m.lengthM))
            across = glm::cross(dir, glm::dvec3(0, 0, 1));
        if (!(glm::length(across) > 0.0)) across = glm::dvec3(1, 0, 0);
        across = glm::normalize(across) * (0.5 * kTapeWidthM * scale);
        scene.triangles.push_back({{a - across, b - across, b + across}, kTapeColor});
        scene.triangles.push_back({{a - across, b + across, a + across}, kTapeColor});
        const double spacing = interaction::tapeMarkSpacingM(m.lengthM);
        if (!(spacing > 0.0)) return;
        // Marks a tenth of the spacing wide (ruled, not hairlines), half marks half across.
        const glm::dvec3 along = dir * (0.05 * spacing);
        const auto halves = static_cast<int>(std::floor(2.0 * m.lengthM / spacing + 1e-6));
        for (int i = 0; i <= halves; ++i) {
            const glm::dvec3 p = a + dir * (0.5 * i * spacing);
            const glm::dvec3 lo = p - across;
            const glm::dvec3 hi = i % 2 == 0 ? p + across : p;
            scene.triangles.push_back({{lo - along, lo + along, hi + along}, kTapeMarkColor});
            scene.triangles.push_back({{lo - along, hi + along, hi - along}, kTapeMarkColor});
        }
    }
    /** A box of the controller model: centre and half sizes in the controller's frame (metres,
     *  -z along the ray), shaded by how squarely each face looks at the head. */
    void box(const Pose& hand, double size, const glm::dvec3& centre, const glm::dvec3& half,
             const glm::vec4& color) {
        for (int axis = 0; axis < 3; ++axis)
            for (const double sign : {-1.0, 1.0}) {
                glm::dvec3 n(0.0);
                n[axis] = sign;
                const glm::dvec3 u(axis == 0 ? 0.0 : 1.0, axis == 0 ? 1.0 : 0.0, 0.0);
                const glm::dvec3 v = glm::cross(n, u);
                glm::dvec3 corner[4];
                const double su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
                for (int k = 0; k < 4; ++k)
                    corner[k] =
                        hand.transformPoint((centre + half * (n + u * su[k] + v * sv[k])) * size);
                const glm::dvec3 faceCentre =
                    0.25 * (corner[0] + corner[1] + corner[2] + corner[3]);
                const glm::dvec3 normal = glm::normalize(hand.orientation * n);
                const double lit =
                    std::max(0.0, glm::dot(normal, glm::normalize(head - faceCentre)));
                const glm::vec4 c(glm::vec3(color) * static_cast<float>(0.35 + 0.65 * lit), 1.0f);
                scene.solids.push_back({{corner[0], corner[1], corner[2]}, c});
                scene.solids.push_back({{corner[0], corner[2], corner[3]}, c});
            }
    }
    /** A controller: a grip behind the pose, a head in the hand's colour, a white tip where
     *  the ray starts; size is the rig's scale (world units per tracking metre). */
    void controller(const Pose& hand, double size, int which) {
        box(hand, size, {0.0, -0.025, 0.07}, {0.016, 0.02, 0.065}, kBodyColor);
        box(hand, size, {0.0, 0.0, -0.01}, {0.03, 0.012, 0.03}, kHandColor[which]);
        box(hand, size, {0.0, 0.0, -0.045}, {0.006, 0.006, 0.006}, kTipColor);
    }
};

}  // namespace

std::optional<render::OverlayScene::Panel> menuPanel(const interaction::Menu& menu,
                                                     const hmd::FrameInput& input, const Rig& rig) {
    if (!menu.isOpen()) return std::nullopt;
    constexpr double kWidthM = 0.2;
    constexpr double kRowM = 0.018;
    const Pose head = input.head.pose;
    const int menuHand = menu.settings().hand;
    const hmd::TrackedPose& hand = input.controllers[menuHand];
    // Tracking space: y up. The panel's bottom centre; a stand-in hand (at the eyes) holds it
    // where an untracked one would, ahead of the head.
    const glm::dvec3 anchor = hand.valid && !standIn(input, menuHand)
                                  ? hand.pose.position + glm::dvec3(0.0, 0.11, 0.0)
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

bool standIn(const hmd::FrameInput& input, int hand) {
    const hmd::TrackedPose& c = input.controllers[hand];
    return c.valid && glm::length(c.pose.position - input.head.pose.position) <= kStandInM;
}

std::optional<Pose> drawnHand(const hmd::FrameInput& input, int hand) {
    const hmd::TrackedPose& c = input.controllers[hand];
    if (!c.valid) return std::nullopt;
    const Pose& head = input.head.pose;
    if (!standIn(input, hand)) return c.pose;
    const glm::dvec3 offset(hand == hmd::kLeftHand ? -kStandInOffsetM.x : kStandInOffsetM.x,
                            kStandInOffsetM.y, kStandInOffsetM.z);
    const glm::dvec3 at = head.transformPoint(offset);
    const glm::dvec3 aim = c.pose.position + c.pose.forward() * kStandInAimM - at;
    const glm::dvec3 up = head.orientation * glm::dvec3(0, 1, 0);
    if (!(glm::length(glm::cross(aim, up)) > 1e-9)) return Pose{at, c.pose.orientation};
    return Pose{at, glm::quatLookAtRH(glm::normalize(aim), up)};
}

render::OverlayScene::Label noticeLabel(const std::string& text, const hmd::FrameInput& input,
                                        const Rig& rig) {
    const glm::dvec3 at = input.head.pose.transformPoint(glm::dvec3(0.0, -0.1, -0.6));
    return {rig.worldPoint(at), text, 0.025 * rig.scale, kNoticeColor};
}

std::optional<PanelPoint> pointAtPanel(const render::OverlayScene::Panel& panel,
                                       const Ray& rayWorld) {
    const glm::dvec3 normal = glm::cross(panel.right, panel.down);
    const double facing = glm::dot(rayWorld.direction, normal);
    if (!(std::abs(facing) > 1e-9)) return std::nullopt;
    const double t = glm::dot(panel.topLeft - rayWorld.origin, normal) / facing;
    if (!(t > 0.0)) return std::nullopt;
    const glm::dvec3 hit = rayWorld.origin + rayWorld.direction * t;
    // The rows start a quarter row below the panel's top edge (render::OverlayRenderer).
    const double u = glm::dot(hit - panel.topLeft, panel.right);
    const double v = glm::dot(hit - panel.topLeft, panel.down) - 0.25 * panel.rowHeightM;
    if (!(u >= 0.0 && u <= panel.widthM && v >= 0.0)) return std::nullopt;
    const auto row = static_cast<int>(std::floor(v / panel.rowHeightM));
    if (row >= static_cast<int>(panel.rows.size())) return std::nullopt;
    return PanelPoint{row, hit};
}

render::OverlayScene overlayFor(const interaction::Tools& tools,
                                const locomotion::Locomotion& locomotion, const Rig& rig,
                                const hmd::FrameInput& input, double metresPerUnit,
                                bool controllerModels, std::optional<glm::dvec3> menuPoint,
                                std::span<const interaction::Measurement> shared) {
    Builder b;
    b.head = rig.worldPose(input.head.pose).position;
    b.metresPerUnit = metresPerUnit;
    b.scale = rig.scale;
    std::array<std::optional<Pose>, 2> hands;
    for (int h = 0; h < 2; ++h)
        if (const auto drawn = drawnHand(input, h)) hands[h] = rig.worldPose(*drawn);
    // A ray starts at its hand as drawn: from a stand-in below the view to where the
    // controller's ray is kStandInAimM ahead, which is under the desk's cursor.
    const auto distanceTo = [&](int h, const glm::dvec3& p) {
        return input.controllers[h].valid
                   ? glm::length(rig.worldPoint(input.controllers[h].pose.position) - p)
                   : std::numeric_limits<double>::infinity();
    };
    const auto nearestHand = [&](const Ray& ray) {
        return distanceTo(hmd::kRightHand, ray.origin) < distanceTo(hmd::kLeftHand, ray.origin)
                   ? hmd::kRightHand
                   : hmd::kLeftHand;
    };
    const auto drawnOrigin = [&](const Ray& ray) {
        const int h = nearestHand(ray);
        return hands[h] ? hands[h]->position : ray.origin;
    };
    std::array<bool, 2> casting{false, false};
    if (tools.aiming())
        if (const auto& ray = tools.ray()) {
            b.line(drawnOrigin(*ray), ray->origin + ray->direction * (kStandInAimM * rig.scale),
                   kRayColor);
            casting[tools.settings().hand] = true;
        }
    if (menuPoint) {
        // The pointer on the menu: from the tool hand as drawn to the row it meets.
        const int h = tools.settings().hand;
        if (hands[h]) {
            b.line(hands[h]->position, *menuPoint, kRayColor);
            casting[h] = true;
        }
    }
    if (const auto& target = locomotion.target()) {
        const glm::vec4 c = target->clamped ? kClampedColor : kTargetColor;
        const double s = 0.25 * rig.scale;
        const glm::dvec3 f = target->feetWorld;
        b.line(f - glm::dvec3(s, 0, 0), f + glm::dvec3(s, 0, 0), c);
        b.line(f - glm::dvec3(0, s, 0), f + glm::dvec3(0, s, 0), c);
        b.line(drawnOrigin(target->rayWorld), f, kRayColor);
        casting[nearestHand(target->rayWorld)] = true;
    }
    // A stand-in's model only holds its ray (the desk's view stays clear otherwise).
    for (int h = 0; h < 2; ++h)
        if (controllerModels && hands[h] && (casting[h] || !standIn(input, h)))
            b.controller(*hands[h], rig.scale, h);
    b.scene.vignette = locomotion.vignette();
    for (const interaction::Measurement& m : shared) b.measurement(m);
    for (const interaction::Measurement& m : tools.ended()) b.measurement(m);
    if (tools.current()) b.measurement(*tools.current());
    if (tools.tape()) b.tape(*tools.tape());
    return std::move(b.scene);
}

}  // namespace pcvr::session
