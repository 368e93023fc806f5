#include "serve/Panorama.h"

#include "app/session/Session.h"
#include "app/session/SessionClouds.h"
#include "app/session/SessionMeshes.h"
#include "app/session/SessionPick.h"
#include "render/StereoRenderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

namespace pcvr::serve {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

double msSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
        .count();
}

/** A perspective view of the panorama and its basis, for projecting directions into it. */
struct PanoView {
    View view;
    glm::dvec3 right{1.0, 0.0, 0.0};
    glm::dvec3 up{0.0, 0.0, 1.0};
    glm::dvec3 forward{0.0, 1.0, 0.0};
};

/** A view at eye looking along forward, width x height pixels of pixelsPerTan pixels per unit
 *  of tangent (square pixels, axis in the middle). */
PanoView panoView(const glm::dvec3& eye, const glm::dvec3& forward, const glm::dvec3& up, int width,
                  int height, double pixelsPerTan, double nearM) {
    PanoView p;
    p.view.eyeInWorld = lookPose(eye, forward, up);
    p.forward = glm::normalize(forward);
    p.right = glm::normalize(glm::cross(p.forward, up));
    p.up = glm::cross(p.right, p.forward);
    const double halfX = 0.5 * width / pixelsPerTan;
    const double halfY = 0.5 * height / pixelsPerTan;
    p.view.fov = FovTangents{-halfX, halfX, halfY, -halfY};
    p.view.width = width;
    p.view.height = height;
    p.view.nearM = nearM;
    return p;
}

/** The pixel of view p's image that direction d (d . forward > 0) falls on, clamped to it. */
glm::ivec2 viewPixel(const PanoView& p, const glm::dvec3& d) {
    const double z = glm::dot(d, p.forward);
    const double tx = glm::dot(d, p.right) / z;
    const double ty = glm::dot(d, p.up) / z;
    const FovTangents& f = p.view.fov;
    const int px = static_cast<int>(std::floor((tx - f.left) / (f.right - f.left) * p.view.width));
    const int py = static_cast<int>(std::floor((f.up - ty) / (f.up - f.down) * p.view.height));
    return {std::clamp(px, 0, p.view.width - 1), std::clamp(py, 0, p.view.height - 1)};
}

/** Cube faces: four around the horizon, then up and down. */
std::vector<PanoView> cubeFaces(const glm::dvec3& centre, int size, double nearM, bool polesOnly) {
    const glm::dvec3 z(0.0, 0.0, 1.0);
    const glm::dvec3 north(0.0, 1.0, 0.0);
    const double perTan = 0.5 * size;
    std::vector<PanoView> faces;
    if (!polesOnly)
        for (const glm::dvec3& f :
             {glm::dvec3(1, 0, 0), glm::dvec3(-1, 0, 0), glm::dvec3(0, 1, 0), glm::dvec3(0, -1, 0)})
            faces.push_back(panoView(centre, f, z, size, size, perTan, nearM));
    faces.push_back(panoView(centre, z, north, size, size, perTan, nearM));
    faces.push_back(panoView(centre, -z, north, size, size, perTan, nearM));
    return faces;
}

/** Of the first count faces, the one d points into most squarely. */
std::size_t faceOf(const std::vector<PanoView>& faces, std::size_t count, const glm::dvec3& d) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < count; ++i)
        if (glm::dot(d, faces[i].forward) > glm::dot(d, faces[best].forward)) best = i;
    return best;
}

void copyPixel(const render::Image& from, glm::ivec2 at, render::Image& to, int x, int y) {
    const std::size_t src = (static_cast<std::size_t>(at.y) * from.width + at.x) * from.channels;
    const std::size_t dst = (static_cast<std::size_t>(y) * to.width + x) * 3;
    for (int c = 0; c < 3; ++c) to.pixels[dst + c] = from.pixels[src + c];
}

Error badParameter(const std::string& name, const std::string& what) {
    return badInput("request", name, what);
}

}  // namespace

Result<std::vector<render::EffectSettings>> styleEffects(
    const std::string& style, const std::vector<render::EffectSettings>& sceneEffects) {
    if (style == "scene") return sceneEffects;
    std::vector<render::EffectSettings> effects;
    if (style == "none") return effects;
    std::size_t begin = 0;
    while (begin <= style.size()) {
        const std::size_t end = std::min(style.find('+', begin), style.size());
        const std::string name = style.substr(begin, end - begin);
        render::EffectKind kind;
        if (!render::parse(name, kind))
            return badParameter("style", "'" + name +
                                             "' is not scene, none or an effect (fill, edl, "
                                             "ssao, blur, edges)");
        effects.push_back(render::effectOf(kind));
        begin = end + 1;
    }
    const std::string why = render::validate(effects);
    if (!why.empty()) return badParameter("style", why);
    return effects;
}

Status validatePanorama(const PanoramaRequest& r, const std::vector<std::string>& styleNames) {
    for (int i = 0; i < 3; ++i)
        if (!std::isfinite(r.centreWorld[i]))
            return badParameter(std::string(1, static_cast<char>('x' + i)), "not a finite number");
    if (!std::isfinite(r.headingDeg)) return badParameter("heading", "not a finite number");
    if (r.width < kMinPanoramaWidth || r.width > kMaxPanoramaWidth || r.width % 2 != 0)
        return badParameter("width", std::to_string(r.width) + " is not an even number in " +
                                         std::to_string(kMinPanoramaWidth) + ".." +
                                         std::to_string(kMaxPanoramaWidth));
    if (std::find(styleNames.begin(), styleNames.end(), r.style) == styleNames.end()) {
        auto style = styleEffects(r.style, {});
        if (!style && !styleNames.empty()) {
            std::string names;
            for (const std::string& n : styleNames) names += (names.empty() ? "" : ", ") + n;
            return badParameter("style",
                                style.error().what + ", or a style of the scene (" + names + ")");
        }
        if (!style) return style.error();
    }
    if (!r.stereo) return Ok{};
    if (r.strips < kMinStrips || r.strips > r.width || r.width % r.strips != 0)
        return badParameter("strips", std::to_string(r.strips) + " strips must be at least " +
                                          std::to_string(kMinStrips) + " and divide the width " +
                                          std::to_string(r.width));
    if (!std::isfinite(r.ipdM) || r.ipdM < 0.0 || r.ipdM > kMaxIpdM)
        return badParameter("ipd", "not in 0.." + std::to_string(kMaxIpdM) + " m");
    return Ok{};
}

glm::dvec3 equirectDirection(double headingDeg, int width, int height, double x, double y) {
    const double azimuth = (headingDeg + 180.0 - 360.0 * x / width) * kDeg;
    const double elevation = (90.0 - 180.0 * y / height) * kDeg;
    return {-std::sin(azimuth) * std::cos(elevation), std::cos(azimuth) * std::cos(elevation),
            std::sin(elevation)};
}

glm::dvec2 equirectPixel(double headingDeg, int width, int height, const glm::dvec3& d) {
    const double azimuth = std::atan2(-d.x, d.y) / kDeg;
    const double elevation = std::atan2(d.z, std::hypot(d.x, d.y)) / kDeg;
    double turns = (headingDeg + 180.0 - azimuth) / 360.0;
    turns -= std::floor(turns);
    return {turns * width, (90.0 - elevation) / 180.0 * height};
}

Pose lookPose(const glm::dvec3& eyeWorld, const glm::dvec3& forward, const glm::dvec3& up) {
    const glm::dvec3 f = glm::normalize(forward);
    const glm::dvec3 r = glm::normalize(glm::cross(f, up));
    const glm::dvec3 u = glm::cross(r, f);
    return Pose{eyeWorld, glm::normalize(glm::quat_cast(glm::dmat3(r, u, -f)))};
}

struct PanoramaRenderer::State {
    // Destroyed in reverse: the scene's GPU objects before the renderer that made them.
    std::unique_ptr<render::StereoRenderer> renderer;
    session::SessionClouds clouds;
    session::SessionMeshes meshes;
    glm::dvec3 start{0.0};
    std::vector<render::EffectSettings> sceneEffects;
    std::string style = "scene";                     ///< the one the renderer's effects are now
    std::unique_ptr<session::SessionPicker> picker;  ///< made at the first pick
};

PanoramaRenderer::PanoramaRenderer(const session::Scene& scene, std::unique_ptr<State> state)
    : mScene(scene), mState(std::move(state)) {}
PanoramaRenderer::~PanoramaRenderer() = default;

Result<std::unique_ptr<PanoramaRenderer::State>> PanoramaRenderer::load(
    const session::Scene& scene) {
    session::SessionOptions options;
    options.replay = true;
    auto unitToMetre = session::sceneUnitToMetre(scene);
    if (!unitToMetre) return unitToMetre.error();
    const session::Scene world = session::renderInWorldUnits(scene, *unitToMetre);
    render::RenderSettings settings = session::renderSettingsFor(world, options);
    settings.hiddenArea = false;
    auto state = std::make_unique<State>();
    auto renderer = render::StereoRenderer::create(settings);
    if (!renderer) return renderer.error();
    state->renderer = std::move(renderer).value();
    auto clouds = session::SessionClouds::load(scene, scene.locomotion, *state->renderer,
                                               session::storeSettingsFor(scene, options));
    if (!clouds) return clouds.error();
    state->clouds = std::move(clouds).value();
    auto meshes = session::SessionMeshes::load(scene, *unitToMetre, *state->renderer);
    if (!meshes) return meshes.error();
    state->meshes = std::move(meshes).value();
    state->sceneEffects = settings.effects;
    state->start = session::startEye(scene, state->clouds.bounds, state->clouds.unitToMetre);
    return state;
}

Result<std::unique_ptr<PanoramaRenderer>> PanoramaRenderer::create(const session::Scene& scene) {
    auto state = load(scene);
    if (!state) return state.error();
    return std::unique_ptr<PanoramaRenderer>(new PanoramaRenderer(scene, std::move(state).value()));
}

std::vector<std::string> PanoramaRenderer::styleNames() const {
    std::vector<std::string> names;
    for (const auto& entry : mScene.styles) names.push_back(entry.first);
    return names;
}

Result<std::optional<glm::dvec3>> PanoramaRenderer::pick(const glm::dvec3& origin,
                                                         const glm::dvec3& direction) {
    if (!mState->picker)
        mState->picker = std::make_unique<session::SessionPicker>(*mState->renderer, mState->clouds,
                                                                  &mState->meshes);
    interaction::PickRequest request;
    request.rayWorld = Ray{origin, glm::normalize(direction)};
    request.radiusM = kPickRadiusM / unitToMetre();
    request.maxDistanceM = std::numeric_limits<double>::infinity();
    request.mode = mScene.interaction.pick;
    return mState->picker->pick(request);
}

const Box3d& PanoramaRenderer::bounds() const {
    return mState->clouds.bounds;
}
double PanoramaRenderer::unitToMetre() const {
    return mState->clouds.unitToMetre;
}
interaction::PointMap PanoramaRenderer::toFirstCloud() const {
    return mState->clouds.toFirstCloud();
}
glm::dvec3 PanoramaRenderer::startCentre() const {
    return mState->start;
}

Result<Panorama> PanoramaRenderer::render(const PanoramaRequest& r) {
    PCVR_TRY(validatePanorama(r, styleNames()));
    State* state = mState.get();
    if (const auto named = mScene.styles.find(r.style); named != mScene.styles.end()) {
        // A scene of the style's settings, loaded once: the start eye and the bounds stay
        // the scene's, as the clouds are the same.
        auto& styled = mStyled[r.style];
        if (!styled) {
            session::Scene scene = mScene;
            scene.render = named->second;
            auto loaded = load(scene);
            if (!loaded) {
                mStyled.erase(r.style);
                return loaded.error();
            }
            styled = std::move(loaded).value();
        }
        state = styled.get();
    } else if (r.style != mState->style) {
        auto effects = styleEffects(r.style, mState->sceneEffects);
        if (!effects) return effects.error();
        PCVR_TRY(mState->renderer->setEffects(std::move(*effects)));
        mState->style = r.style;
    }
    const int width = r.width;
    const int height = width / 2;
    // Views as fine as the panorama at their axes: width / 2 pi pixels per radian.
    const double perRadian = width / (2.0 * std::numbers::pi);
    const int faceSize = 2 * static_cast<int>(std::ceil(perRadian));
    const double nearWorld = 0.05 / unitToMetre();
    const double halfIpdWorld = 0.5 * r.ipdM / unitToMetre();

    std::vector<PanoView> views = cubeFaces(r.centreWorld, faceSize, nearWorld, r.stereo);
    const std::size_t firstStrip = views.size();
    const int stripWidth = r.stereo ? width / r.strips : 0;
    if (r.stereo) {
        const double halfStrip = std::numbers::pi / r.strips;
        // Tangents the strip's columns and its rows up to the stereo limit reach, plus a pixel.
        const int w = 2 * static_cast<int>(std::ceil(std::tan(halfStrip) * perRadian)) + 2;
        const int h = 2 * static_cast<int>(std::ceil(std::tan(kStereoMaxElevationDeg * kDeg) /
                                                     std::cos(halfStrip) * perRadian)) +
                      2;
        for (int eye = 0; eye < 2; ++eye)
            for (int s = 0; s < r.strips; ++s) {
                const glm::dvec3 forward = equirectDirection(r.headingDeg, width, height,
                                                             (s + 0.5) * stripWidth, 0.5 * height);
                const glm::dvec3 right = glm::cross(forward, glm::dvec3(0.0, 0.0, 1.0));
                const glm::dvec3 eyeWorld =
                    r.centreWorld + (eye == 0 ? -halfIpdWorld : halfIpdWorld) * right;
                views.push_back(
                    panoView(eyeWorld, forward, {0.0, 0.0, 1.0}, w, h, perRadian, nearWorld));
            }
    }

    const auto drawStart = std::chrono::steady_clock::now();
    std::vector<View> plain;
    plain.reserve(views.size());
    for (const PanoView& v : views) plain.push_back(v.view);
    auto drawn = state->clouds.render(*state->renderer, plain);
    if (!drawn) return drawn.error();
    std::vector<render::Image> images;
    images.reserve(views.size());
    for (std::size_t i = 0; i < views.size(); ++i)
        images.push_back(state->renderer->readColor(static_cast<int>(i)));
    Panorama out;
    out.views = static_cast<int>(views.size());
    out.renderMs = msSince(drawStart);

    const auto stitchStart = std::chrono::steady_clock::now();
    const int eyes = r.stereo ? 2 : 1;
    out.image = render::Image{width, height * eyes, 3,
                              std::vector<std::uint8_t>(std::size_t{3} * width * height * eyes)};
    for (int eye = 0; eye < eyes; ++eye)
        for (int y = 0; y < height; ++y) {
            const double elevationDeg = 90.0 - 180.0 * (y + 0.5) / height;
            const bool polar = !r.stereo || std::abs(elevationDeg) > kStereoMaxElevationDeg;
            for (int x = 0; x < width; ++x) {
                const glm::dvec3 d =
                    equirectDirection(r.headingDeg, width, height, x + 0.5, y + 0.5);
                const std::size_t v =
                    polar ? faceOf(views, firstStrip, d)
                          : firstStrip + static_cast<std::size_t>(eye * r.strips + x / stripWidth);
                if (!images[v].valid()) continue;
                copyPixel(images[v], viewPixel(views[v], d), out.image, x, eye * height + y);
            }
        }
    out.stitchMs = msSince(stitchStart);
    return out;
}

}  // namespace pcvr::serve
