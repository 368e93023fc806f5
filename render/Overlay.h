#pragma once
// Overlays drawn over each eye's finished image: controller models, controller rays, the
// teleport cross, tapes, measurement polylines and polygons, signed-distance-field labels and the
// comfort vignette.
// Fed each frame by the session from the tools' and locomotion's state, never by a headset.

#include "core/Math.h"
#include "core/Result.h"
#include "render/GpuTimer.h"
#include "render/StereoRenderer.h"

#include <array>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace pcvr::render {

/** What one frame overlays, in world coordinates (double: positions of 1e7 keep their
 *  millimetres); colours linear RGBA, alpha blended. */
struct OverlayScene {
    /** A line drawn as a strip facing each eye, lineWidthPerM wide per metre from the eye at
     *  each end, and at least 1.5 pixels (so it keeps its width in pixels along its length, a
     *  thin line in perspective; seen end-on it is not drawn). */
    struct Line {
        glm::dvec3 a{0.0};
        glm::dvec3 b{0.0};
        glm::vec4 color{1.0f};
    };
    struct Triangle {
        std::array<glm::dvec3, 3> p{};
        glm::vec4 color{1.0f, 1.0f, 1.0f, 0.35f};
    };
    /** Text centred above anchor, parallel to each eye's image plane, heightM tall (the font's
     *  em), drawn over everything. Printable ASCII; other characters draw as spaces. */
    struct Label {
        glm::dvec3 anchor{0.0};
        std::string text;
        double heightM = 0.05;
        glm::vec4 color{1.0f};
    };
    /** A menu panel: rows of text in a plane (the same quad for both eyes, so it reads in
     *  stereo), top row first, one highlighted; drawn over everything. */
    struct Panel {
        glm::dvec3 topLeft{0.0};
        glm::dvec3 right{1.0, 0.0, 0.0};  ///< unit, along the rows
        glm::dvec3 down{0.0, 0.0, -1.0};  ///< unit, from row to row
        double widthM = 0.2;
        double rowHeightM = 0.02;  ///< text is 70 % of it tall
        std::vector<std::string> rows;
        int highlighted = -1;  ///< -1: none
        glm::vec4 background{0.05f, 0.05f, 0.08f, 0.85f};
        glm::vec4 highlight{0.15f, 0.4f, 0.85f, 0.95f};
        glm::vec4 text{1.0f};
    };
    std::vector<Line> lines;
    std::vector<Triangle> triangles;
    /** Opaque triangles in the points' depth (tested and written, not moved toward the eye):
     *  the controller models. Their alpha is ignored. */
    std::vector<Triangle> solids;
    std::vector<Label> labels;
    std::optional<Panel> panel;  ///< the open menu
    double lineWidthPerM = 0.003;
    /** Comfort vignette strength 0..1 (Locomotion::vignette()); 0: none. */
    double vignette = 0.0;

    bool empty() const {
        return lines.empty() && triangles.empty() && solids.empty() && labels.empty() && !panel &&
               !(vignette > 0.0);
    }
};

/** Draws OverlayScenes into a StereoRenderer's view targets after its render(). Passes:
 *  "controllers" (the solids, opaque, in the points' depth, writing it), "overlay" (lines and
 *  triangles, depth-tested against the points so the points hide what is
 *  behind them; drawn 1 % of their distance nearer the eye, so what lies on the points shows),
 * "labels", "vignette" and "menu" (the panel, over everything), each run only when the scene has
 * something for it, in a debug group and timed under its name. The font is loaded
 * at the first label or panel. Needs the GL context current that was current at create(); must
 * be destroyed before it. */
class OverlayRenderer {
  public:
    /** Error with the info log when a shader fails. */
    static Result<std::unique_ptr<OverlayRenderer>> create();
    ~OverlayRenderer();
    OverlayRenderer(const OverlayRenderer&) = delete;
    OverlayRenderer& operator=(const OverlayRenderer&) = delete;

    /** Draws scene into the targets of renderer's last render() for views (the same views).
     *  Labels and the panel's text are left out (logged once) when the font cannot be loaded. */
    void draw(std::span<const View> views, const StereoRenderer& renderer,
              const OverlayScene& scene);
    /** GPU times of the passes drawn: the last draw()'s when the renderer's settings ask for
     *  synchronous times, else the newest measured. */
    std::vector<PassTime> lastTimes() const;
    /** Whether the label font is loaded. */
    bool hasFont() const;

  private:
    struct Impl;
    OverlayRenderer();
    std::unique_ptr<Impl> mImpl;
};

}  // namespace pcvr::render
