#pragma once
// Server-side panoramas (the thesis's Chapter 5): a scene seen from one centre in every direction,
// as a 2D equirectangular image or an omni-directional stereo (ODS) pair, drawn through the
// session's renderer headlessly and stitched on the CPU.

#include "app/session/Scene.h"
#include "core/Math.h"
#include "core/Result.h"
#include "interaction/Measurement.h"
#include "render/Image.h"
#include "render/PostEffects.h"

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pcvr::serve {

/** What a panorama shows and how finely. Angles follow the rig (core/Rig.h): azimuths in degrees
 *  counter-clockwise about world +Z from +Y (north), elevations up from the horizon. */
struct PanoramaRequest {
    glm::dvec3 centreWorld{0.0};  ///< the viewing circle's centre, world units
    double headingDeg = 0.0;      ///< the azimuth at the image's centre column
    int width = 1024;             ///< pixels of each eye's image; its height is width / 2
    bool stereo = false;          ///< ODS: the left eye's image on top of the right's
    /** Stereo: the image strips along the viewing circle, each width / strips columns wide and
     *  drawn from its own point of the circle (the thesis's quality knob). */
    int strips = 32;
    double ipdM = 0.064;  ///< stereo: the viewing circle's diameter, metres of the data
    /** How the views are drawn: a named style of the scene (session::Scene::styles: its
     *  colour, point size, primitive and effects), or effects on the scene's look: "scene" (the
     *  scene's list), "none", or effect names joined by '+' in the order they run
     *  ("fill+edl"), each with its defaults. */
    std::string style = "scene";
};

/** The effects an effect style names (PanoramaRequest::style, not a named one), given the
 *  scene's own. BadInput (file "request", where "style") for an unknown effect name or one
 *  named twice. */
Result<std::vector<render::EffectSettings>> styleEffects(
    const std::string& style, const std::vector<render::EffectSettings>& sceneEffects);

/** Limits validatePanorama holds requests to. */
constexpr int kMinPanoramaWidth = 16;
constexpr int kMaxPanoramaWidth = 8192;
constexpr int kMinStrips = 4;  ///< a strip must see less than half the circle
constexpr double kMaxIpdM = 10.0;
/** Stereo rows farther than this from the horizon come from the centre without parallax (two
 *  cube faces), as the strips' perspective views cannot reach the poles; ODS's parallax fades
 *  there anyway, since every eye of the circle sees the pole along the same axis. */
constexpr double kStereoMaxElevationDeg = 60.0;

/** BadInput (file "request", where: the parameter's name: width, strips, ipd, heading, x/y/z,
 *  style) for a width that is odd or out of kMinPanoramaWidth..kMaxPanoramaWidth, strips below
 *  kMinStrips or not dividing the width (stereo only), an ipd outside 0..kMaxIpdM, a value
 *  that is not finite, or a style that is none of styleNames (the scene's named styles) and
 *  that styleEffects rejects (the message lists the named styles). */
Status validatePanorama(const PanoramaRequest& request,
                        const std::vector<std::string>& styleNames = {});

/** The unit world direction through point (x, y) of an equirectangular image of width x height
 *  pixels (x to the right, y down, pixel centres at +0.5) centred on headingDeg: column x turns
 *  clockwise from the left edge at headingDeg + 180 to the right edge at headingDeg - 180, row
 *  y from the zenith at the top to the nadir at the bottom. */
glm::dvec3 equirectDirection(double headingDeg, int width, int height, double x, double y);
/** The inverse of equirectDirection: where direction (need not be unit length, not zero) falls,
 *  x in [0, width), y in [0, height]. */
glm::dvec2 equirectPixel(double headingDeg, int width, int height, const glm::dvec3& direction);
/** The pose of an eye at eyeWorld looking along forward with up as its up (both world
 *  directions, not parallel): eye X right, Y up, -Z forward, as View expects. */
Pose lookPose(const glm::dvec3& eyeWorld, const glm::dvec3& forward, const glm::dvec3& up);

/** A rendered panorama and what it cost. */
struct Panorama {
    /** RGB; mono width x width / 2, stereo width x width (left eye's rows first). */
    render::Image image;
    int views = 0;          ///< perspective views drawn (cube faces and strips)
    double renderMs = 0.0;  ///< wall time of drawing and reading back the views
    double stitchMs = 0.0;  ///< wall time of resampling them into the image
};

/** One scene loaded on one renderer, drawing panoramas. Mono panoramas are resampled from six
 *  cube faces, stereo ones from kMinStrips or more strips per eye along the viewing circle (each
 *  drawn from the circle's point left or right of its own azimuth, half the ipd from the centre)
 *  and the two polar faces (kStereoMaxElevationDeg). Nearest-neighbour resampling, so a point's
 *  colour is never blended with the background. Uses the GL context current at create(),
 *  which must be current at every call and outlive this object; not thread-safe. */
class PanoramaRenderer {
  public:
    /** Loads the scene's clouds (stores streaming synchronously under the scene's fixed budget,
     *  as a replay) and meshes onto a renderer with the scene's render settings (no hidden-area
     *  mask: the views are no headset's). A named style's first request loads them once more
     *  onto a renderer of its own, with the style's settings (colours are packed at upload), kept
     *  for the next. Errors: those of opening the scene's files, or of the renderer
     *  (MissingRuntime without GL 4.5). */
    static Result<std::unique_ptr<PanoramaRenderer>> create(const session::Scene& scene);
    ~PanoramaRenderer();
    PanoramaRenderer(const PanoramaRenderer&) = delete;
    PanoramaRenderer& operator=(const PanoramaRenderer&) = delete;

    /** Draws the panorama request asks for: a named style exactly as a scene with the style's
     *  render settings would be drawn. BadInput as validatePanorama; errors of the stores. */
    Result<Panorama> render(const PanoramaRequest& request);

    /** What a ray from origin (world units) in direction (world, not zero) picks, as a
     *  session's tools pick (session::SessionPicker in the scene's interaction.pick mode; by
     *  default a scan point at its exact coordinates: the real point nearest the ray within
     *  max(kPickRadiusM, the points' spacing) of its axis, nearest along it first); a mesh in
     *  front answers with its triangle's point; no point of a hidden layer; nullopt when the
     *  ray meets nothing. Stores' read errors are logged and miss. */
    Result<std::optional<glm::dvec3>> pick(const glm::dvec3& origin, const glm::dvec3& direction);
    /** The pick window's half-width, metres (the tools' ToolSettings::pickRadiusM). */
    static constexpr double kPickRadiusM = 0.01;

    /** The scene's clouds' bounds, world units. */
    const Box3d& bounds() const;
    /** Metres per world unit (SessionClouds::unitToMetre). */
    double unitToMetre() const;
    /** World point to the first cloud's own coordinates (SessionClouds::toFirstCloud): where
     *  measurements are written in the file's CRS. */
    interaction::PointMap toFirstCloud() const;
    /** The scene's start eye (session::startEye): a centre to begin at. */
    glm::dvec3 startCentre() const;
    /** The scene's named styles (session::Scene::styles), in name order. */
    std::vector<std::string> styleNames() const;

  private:
    struct State;
    PanoramaRenderer(const session::Scene& scene, std::unique_ptr<State> state);
    static Result<std::unique_ptr<State>> load(const session::Scene& scene);
    session::Scene mScene;
    std::unique_ptr<State> mState;
    std::map<std::string, std::unique_ptr<State>> mStyled;  ///< named styles drawn so far
};

}  // namespace pcvr::serve
