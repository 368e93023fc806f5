#pragma once
// How a renderer draws: primitive, point size, colour, anti-aliasing and the VR speed-ups. A scene
// chooses each (docs/scene.md); what it does not turn on is neither allocated nor run.

#include "cloud/store/Spacing.h"
#include "core/Math.h"
#include "render/PostEffects.h"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pcvr::render {

/** The shape each point covers. */
enum class Primitive {
    Square,      ///< the whole GL point sprite
    Round,       ///< a disc: fragments outside the inscribed circle are discarded
    Paraboloid,  ///< a disc whose depth bulges toward the eye (writes gl_FragDepth)
};

/** How big a point is drawn. */
enum class SizeMode {
    Fixed,       ///< PointSize::px pixels
    Attenuated,  ///< PointSize::sizeM world metres, so nearer points are larger
    Adaptive,    ///< PointSize::scale times the point spacing of the node's deepest drawn
                 ///< descendant (per node, each frame; plain clouds: their own spacing)
};

struct PointSize {
    SizeMode mode = SizeMode::Fixed;
    float px = 2.0f;      ///< Fixed: pixels (> 0)
    double sizeM = 0.05;  ///< Attenuated: world metres (> 0)
    double scale = 1.0;   ///< Adaptive: multiple of the spacing (> 0)
    /** Attenuated and Adaptive sizes are clamped to [minPx, maxPxOf()] (0 < minPx <= maxPxOf()).
     *  maxPx 0: the mode's own, kAttenuatedMaxPx or kAdaptiveMaxPx (adaptive points near the eye
     *  are as large as the spacing they close, up to the largest point a GPU draws). */
    float minPx = 1.0f;
    float maxPx = 0.0f;
    static constexpr float kAttenuatedMaxPx = 32.0f;
    static constexpr float kAdaptiveMaxPx = 256.0f;
};

/** The largest size, pixels, of size's points: maxPx, or the mode's own where it is 0. */
float maxPxOf(const PointSize& size);

/** Which attribute becomes a point's colour (packed on the CPU when a cloud or node is uploaded).
 */
enum class ColorMode {
    Auto,            ///< rgb when present, else intensity, else elevation
    Rgb,             ///< the file's colour (elevation where a cloud has none)
    Intensity,       ///< grey from intensity (elevation where a cloud has none)
    Classification,  ///< the ASPRS class palette (elevation where a cloud has none)
    Elevation,       ///< blue to red over the cloud's or store's height range
    Return,          ///< return number: 1 green ... (elevation where a cloud has none)
    Constant,        ///< ColorSettings::constant for every point
};

struct ColorSettings {
    ColorMode mode = ColorMode::Auto;
    glm::vec3 constant{1.0f};  ///< Constant: linear RGB 0..1
    /** Intensity: the values shown black and white (lo < hi, within 0..65535); nullopt: the
     *  data's own range (cloud::ValueRanges, 1st to 99th percentile). */
    std::optional<std::array<double, 2>> intensityRange;
    /** Intensity: greys are t^(1 / gamma) of their place t in the range (> 0; 1 linear). */
    double intensityGamma = 1.0;
    /** Elevation: the heights (world z) shown blue and red (lo < hi); nullopt: the data's own
     *  range (1st to 99th percentile). */
    std::optional<std::array<double, 2>> elevationRange;
};

/** How both eyes are drawn. */
enum class StereoMode {
    TwoPass,     ///< one pass over the points per view (the reference)
    SinglePass,  ///< both eyes in one instanced pass into a double-wide target
};

/** The order in which a frame draws store nodes. */
enum class NodeOrder {
    FrontToBack,  ///< nearest first (reverse painter's): the depth test rejects hidden points early
    Unordered,    ///< the selection's priority order, ignoring distance
};

/** How positions reach the GPU. */
enum class Coordinates {
    CameraRelative,  ///< pcvr's: (origin - eye) formed in double, only the small result cast
    /** What a naive renderer does, for measuring what the above buys (profiling): every point's
     *  world position and the world-to-clip matrix in float (GL_POINTS only). */
    WorldFloat,
};

/** How the points of a frame are drawn (docs/scene.md, render.method). */
enum class RenderMethod {
    Points,   ///< the hardware point pipeline: GL_POINTS with the depth test
    Compute,  ///< the compute rasterizer: atomic depth per pixel, then a resolve (no MSAA)
    Auto,     ///< StereoRenderer::create picks one for the device (resolveMethod) and logs it
};

/** What the compute rasterizer writes where several points meet. */
enum class ComputeQuality {
    Basic,  ///< the nearest point's colour
    High,   ///< the mean colour of the points within 1% of the nearest one's distance
};

/** Data layers (docs/layers.md): sets of points chosen by an attribute rule, each with its own
 *  style, visibility and priority. A point belongs to the first layer in list order whose rule
 *  it meets; points in no layer keep the scene's render settings. render/Layers.h evaluates
 *  the rules. */
/** Which return of its pulse a point must be (LAS return number r of n returns). */
enum class ReturnRule {
    Any,           ///< no rule
    First,         ///< r == 1
    Last,          ///< r == n
    Single,        ///< n == 1
    Intermediate,  ///< 1 < r < n
    Number,        ///< r == LayerSelect::returnNumber
};

/** A layer's rule: every criterion given must hold (none given: every point, "the whole
 *  cloud"). A point without the attribute a criterion reads does not meet it (stores keep
 *  classification and intensity, no returns or GPS time: those rules select none of a store's
 *  points). Ranges are closed [lo, hi]. */
struct LayerSelect {
    std::vector<std::uint8_t> classes;  ///< ASPRS classes; empty: any
    ReturnRule returns = ReturnRule::Any;
    int returnNumber = 0;                            ///< ReturnRule::Number: 1..15
    std::optional<std::array<double, 2>> intensity;  ///< raw 16-bit values
    std::optional<std::array<double, 2>> elevation;  ///< world z, the scene's units
    std::optional<std::array<double, 2>> gpsTime;    ///< the file's GPS time, seconds
    /** Index into the scene's clouds list: only that cloud's (or store's) points. */
    std::optional<int> cloud;
    /** Change between epochs (the scene's change block): true, the points without a
     *  neighbour in the other epoch within its distance; false, those with one. */
    std::optional<bool> changed;
};

/** How the focus and context layers compose where a context point occludes a focus point. */
enum class LayerPriority {
    Neutral,  ///< resolved by depth like every point
    Focus,    ///< what the user looks for
    Context,  ///< masked out or blended where it hides a focus point (FocusTechnique)
};

/** One layer of a scene. Unset style fields take the scene's. */
struct LayerSettings {
    std::string name;
    LayerSelect select;
    LayerPriority priority = LayerPriority::Neutral;
    /** Colour mode and colour of the layer's points (packed at upload, like the scene's). */
    std::optional<ColorSettings> color;
    std::optional<PointSize> pointSize;
    std::optional<Primitive> primitive;
    bool visible = true;
};

/** What is done to context points in front of focus points; each is a pass of that name. */
enum class FocusTechnique {
    None,   ///< plain depth order
    Mask,   ///< "mask": such context points are left out, the focus points behind them show
    Blend,  ///< "blend": such context points are mixed over the focus colour by LayerFocus::blend
    /** "halo": context points in front of a focus point within LayerFocus::haloPx pixels of it
     *  are left out, a cut-away disc around each focus point */
    Halo,
    /** "blueprint": such context points are left out as by mask, and "blueprint_outline" draws
     *  the outlines of the merged areas they cover (LayerFocus::blueprintPx wide, in
     *  LayerFocus::blueprintColor) */
    Blueprint,
};

struct LayerFocus {
    FocusTechnique technique = FocusTechnique::None;
    /** Blend: the context colour's weight, 0..1 (0: the focus point alone, like mask). */
    double blend = 0.5;
    /** Halo: the cut-away radius around each focus point, pixels, 1..16. */
    int haloPx = 4;
    /** Blueprint: the outline's width, pixels, 1..16, and its colour (linear 0..1). */
    int blueprintPx = 2;
    glm::vec3 blueprintColor{0.2f, 0.6f, 1.0f};
};

/** The shape of a see-through lens (docs/layers.md, "Lens"). */
enum class LensShape {
    Sphere,  ///< a ball of Lens::radiusM about Lens::centre
    Box,     ///< a cube of half-edge Lens::radiusM about Lens::centre, turned by Lens::orientation
    /** Per eye, the cone from that eye through the disc of Lens::radiusM about Lens::centre
     *  (facing the eye), on to infinity: view-dependent, so each eye looks down its own. */
    Cone,
};

/** A see-through lens in the world this frame: context points inside it draw no fragment.
 *  World coordinates in double, like the eyes'. */
struct Lens {
    LensShape shape = LensShape::Sphere;
    glm::dvec3 centre{0.0};
    glm::dquat orientation{1.0, 0.0, 0.0, 0.0};  ///< world <- box (Box only)
    double radiusM = 0.5;                        ///< world metres, > 0
};

/** The most layers a scene may list (the layer index is a byte of each GPU vertex). */
inline constexpr std::size_t kMaxLayers = 16;
/** The layer byte of a point in no layer (the vertex alpha every unlayered cloud has). */
inline constexpr std::uint8_t kNoLayer = 255;

/** Renderer-wide settings. */
struct RenderSettings {
    RenderMethod method = RenderMethod::Points;
    ComputeQuality computeQuality = ComputeQuality::Basic;  ///< Compute only
    Primitive primitive = Primitive::Square;
    PointSize pointSize;
    ColorSettings color;
    /** Samples per pixel: 0 (off), 2, 4 or 8; resolved into the view targets before any post
     *  effect. */
    int msaa = 0;
    /** Draws each view's hidden-area mesh (StereoRenderer::setHiddenArea) into depth first, so
     *  that no point lands where the lens never shows. */
    bool hiddenArea = false;
    StereoMode stereo = StereoMode::TwoPass;
    glm::vec3 background{0.0f};  ///< clear colour, linear 0..1
    /** Post effects in the order they run, after the points (and any resolve); none: no post
     *  pass, no post target. */
    std::vector<EffectSettings> effects;
    Coordinates coordinates = Coordinates::CameraRelative;
    /** Added to every drawn position and every eye, metres: the same view of a scene moved far
     *  from the origin (profiling numerical accuracy at 1e7 m). */
    glm::dvec3 worldShift{0.0};
    /** When true, render() waits for this frame's GPU timer results (replay, benchmarks); when
     *  false it reports the newest frame whose results have arrived, without stalling. */
    bool syncGpuTimes = false;
    /** method Auto only: time both methods on the first frames and keep the faster
     *  (StereoRenderer::kAutoTrialFrames). For live sessions; replays leave it false and take
     *  StereoRenderer::resolveMethod's fixed rule, so that they stay deterministic. Two-pass
     *  stereo without MSAA only; otherwise the rule. */
    bool measureAuto = false;
    /** Compute only: the most bytes of a point buffer one dispatch binds, and the most
     *  workgroups one dispatch runs (0: the driver's GL_MAX_SHADER_STORAGE_BLOCK_SIZE and
     *  GL_MAX_COMPUTE_WORK_GROUP_COUNT, which a larger value does not raise); longer draws are
     *  split into several dispatches. Tests lower them to split small clouds. */
    std::uint64_t computeMaxBlockBytes = 0;
    std::uint32_t computeMaxGroups = 0;
    /** The scene's data layers, at most kMaxLayers; none: no layer shader, no layer pass. */
    std::vector<LayerSettings> layers;
    LayerFocus focus;
    /** The "lens" pass exists (StereoRenderer::setLens draws a lens): per view the depth range
     *  the lens covers at each pixel, in which the "points" pass leaves context points out (every
     *  point without layers). False: no lens pass, no lens target, no lens code in the shader. */
    bool lens = false;
};

// The mean spacing of a box's points and the area it divides (cloud/store/Spacing.h); adaptive
// sizes use them per node.
using cloud::coveredArea;
using cloud::pointSpacingM;
/** The world size of a draw's points under size, metres: sizeM (attenuated), scale times
 *  spacingM (adaptive, the draw's point spacing), 0 for fixed pixel sizes and for an adaptive
 *  draw without a spacing. */
float worldPointSizeM(const PointSize& size, double spacingM);

/** Empty when settings are usable, else which field is wrong and why ("pointSize.px: must be
 *  positive"). */
std::string validate(const RenderSettings& settings);

// Names as scene files spell them (docs/scene.md); parse* return false for an unknown name.
std::string_view nameOf(Primitive p);
std::string_view nameOf(SizeMode m);
std::string_view nameOf(ColorMode m);
std::string_view nameOf(StereoMode m);
std::string_view nameOf(NodeOrder o);
std::string_view nameOf(RenderMethod m);
std::string_view nameOf(ComputeQuality q);
bool parse(std::string_view name, Primitive& out);
bool parse(std::string_view name, SizeMode& out);
bool parse(std::string_view name, ColorMode& out);
bool parse(std::string_view name, StereoMode& out);
bool parse(std::string_view name, NodeOrder& out);
bool parse(std::string_view name, RenderMethod& out);
bool parse(std::string_view name, ComputeQuality& out);
std::string_view nameOf(ReturnRule r);
std::string_view nameOf(LayerPriority p);
std::string_view nameOf(FocusTechnique t);
bool parse(std::string_view name, ReturnRule& out);
bool parse(std::string_view name, LayerPriority& out);
bool parse(std::string_view name, FocusTechnique& out);
std::string_view nameOf(LensShape s);
bool parse(std::string_view name, LensShape& out);

}  // namespace pcvr::render
