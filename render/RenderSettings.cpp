#include "render/RenderSettings.h"

#include "render/Layers.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <utility>

namespace pcvr::render {
namespace {

template <typename E, std::size_t N>
using Names = std::array<std::pair<E, std::string_view>, N>;

constexpr Names<Primitive, 3> kPrimitives{{{Primitive::Square, "square"},
                                           {Primitive::Round, "round"},
                                           {Primitive::Paraboloid, "paraboloid"}}};
constexpr Names<SizeMode, 3> kSizeModes{{{SizeMode::Fixed, "fixed"},
                                         {SizeMode::Attenuated, "attenuated"},
                                         {SizeMode::Adaptive, "adaptive"}}};
constexpr Names<ColorMode, 7> kColorModes{{{ColorMode::Auto, "auto"},
                                           {ColorMode::Rgb, "rgb"},
                                           {ColorMode::Intensity, "intensity"},
                                           {ColorMode::Classification, "classification"},
                                           {ColorMode::Elevation, "elevation"},
                                           {ColorMode::Return, "return"},
                                           {ColorMode::Constant, "constant"}}};
constexpr Names<StereoMode, 2> kStereoModes{
    {{StereoMode::TwoPass, "two_pass"}, {StereoMode::SinglePass, "single_pass"}}};
constexpr Names<NodeOrder, 2> kNodeOrders{
    {{NodeOrder::FrontToBack, "front_to_back"}, {NodeOrder::Unordered, "unordered"}}};
constexpr Names<RenderMethod, 3> kMethods{{{RenderMethod::Points, "points"},
                                           {RenderMethod::Compute, "compute"},
                                           {RenderMethod::Auto, "auto"}}};
constexpr Names<ComputeQuality, 2> kQualities{
    {{ComputeQuality::Basic, "basic"}, {ComputeQuality::High, "high"}}};

constexpr Names<ReturnRule, 6> kReturnRules{{{ReturnRule::Any, "any"},
                                             {ReturnRule::First, "first"},
                                             {ReturnRule::Last, "last"},
                                             {ReturnRule::Single, "single"},
                                             {ReturnRule::Intermediate, "intermediate"},
                                             {ReturnRule::Number, "number"}}};
constexpr Names<LayerPriority, 3> kPriorities{{{LayerPriority::Neutral, "neutral"},
                                               {LayerPriority::Focus, "focus"},
                                               {LayerPriority::Context, "context"}}};
constexpr Names<FocusTechnique, 5> kTechniques{{{FocusTechnique::None, "none"},
                                                {FocusTechnique::Mask, "mask"},
                                                {FocusTechnique::Blend, "blend"},
                                                {FocusTechnique::Halo, "halo"},
                                                {FocusTechnique::Blueprint, "blueprint"}}};
constexpr Names<LensShape, 3> kLensShapes{
    {{LensShape::Sphere, "sphere"}, {LensShape::Box, "box"}, {LensShape::Cone, "cone"}}};

template <typename E, std::size_t N>
std::string_view nameIn(const Names<E, N>& names, E value) {
    for (const auto& [e, name] : names)
        if (e == value) return name;
    return "?";
}

template <typename E, std::size_t N>
bool parseIn(const Names<E, N>& names, std::string_view name, E& out) {
    for (const auto& [e, n] : names)
        if (n == name) {
            out = e;
            return true;
        }
    return false;
}

bool positive(double v) {
    return std::isfinite(v) && v > 0.0;
}

}  // namespace

std::string_view nameOf(Primitive p) {
    return nameIn(kPrimitives, p);
}
std::string_view nameOf(SizeMode m) {
    return nameIn(kSizeModes, m);
}
std::string_view nameOf(ColorMode m) {
    return nameIn(kColorModes, m);
}
std::string_view nameOf(StereoMode m) {
    return nameIn(kStereoModes, m);
}
std::string_view nameOf(NodeOrder o) {
    return nameIn(kNodeOrders, o);
}
bool parse(std::string_view name, NodeOrder& out) {
    return parseIn(kNodeOrders, name, out);
}
std::string_view nameOf(RenderMethod m) {
    return nameIn(kMethods, m);
}
std::string_view nameOf(ComputeQuality q) {
    return nameIn(kQualities, q);
}
bool parse(std::string_view name, RenderMethod& out) {
    return parseIn(kMethods, name, out);
}
bool parse(std::string_view name, ComputeQuality& out) {
    return parseIn(kQualities, name, out);
}
bool parse(std::string_view name, Primitive& out) {
    return parseIn(kPrimitives, name, out);
}
bool parse(std::string_view name, SizeMode& out) {
    return parseIn(kSizeModes, name, out);
}
bool parse(std::string_view name, ColorMode& out) {
    return parseIn(kColorModes, name, out);
}
bool parse(std::string_view name, StereoMode& out) {
    return parseIn(kStereoModes, name, out);
}

float maxPxOf(const PointSize& size) {
    if (size.maxPx > 0.0f) return size.maxPx;
    return size.mode == SizeMode::Adaptive ? PointSize::kAdaptiveMaxPx
                                           : PointSize::kAttenuatedMaxPx;
}

std::string_view nameOf(ReturnRule r) {
    return nameIn(kReturnRules, r);
}
std::string_view nameOf(LayerPriority p) {
    return nameIn(kPriorities, p);
}
std::string_view nameOf(FocusTechnique t) {
    return nameIn(kTechniques, t);
}
bool parse(std::string_view name, ReturnRule& out) {
    return parseIn(kReturnRules, name, out);
}
bool parse(std::string_view name, LayerPriority& out) {
    return parseIn(kPriorities, name, out);
}
bool parse(std::string_view name, FocusTechnique& out) {
    return parseIn(kTechniques, name, out);
}
std::string_view nameOf(LensShape s) {
    return nameIn(kLensShapes, s);
}
bool parse(std::string_view name, LensShape& out) {
    return parseIn(kLensShapes, name, out);
}

float worldPointSizeM(const PointSize& size, double spacingM) {
    switch (size.mode) {
        case SizeMode::Fixed:
            return 0.0f;
        case SizeMode::Attenuated:
            return static_cast<float>(size.sizeM);
        case SizeMode::Adaptive:
            return spacingM > 0.0 ? static_cast<float>(size.scale * spacingM) : 0.0f;
    }
    return 0.0f;
}

std::string validate(const RenderSettings& s) {
    const PointSize& p = s.pointSize;
    if (!positive(p.px)) return "pointSize.px: must be positive";
    if (!positive(p.sizeM)) return "pointSize.sizeM: must be positive";
    if (!positive(p.scale)) return "pointSize.scale: must be positive";
    if (!positive(p.minPx) || !(p.maxPx == 0.0f || positive(p.maxPx)) || p.minPx > maxPxOf(p))
        return "pointSize.minPx, maxPx: need 0 < minPx <= maxPx (or maxPx 0)";
    if (s.msaa != 0 && s.msaa != 2 && s.msaa != 4 && s.msaa != 8)
        return "msaa: must be 0, 2, 4 or 8";
    if (s.method == RenderMethod::Compute && s.msaa != 0)
        return "msaa: the compute method draws without MSAA (compute quality high blends instead)";
    const ColorSettings& c = s.color;
    if (c.intensityRange) {
        const auto [lo, hi] = *c.intensityRange;
        if (!(lo >= 0.0 && lo < hi && hi <= 65535.0))
            return "color.intensityRange: need 0 <= lo < hi <= 65535";
    }
    if (!(std::isfinite(c.intensityGamma) && c.intensityGamma > 0.0))
        return "color.intensityGamma: must be positive";
    if (c.elevationRange) {
        const auto [lo, hi] = *c.elevationRange;
        if (!(std::isfinite(lo) && std::isfinite(hi) && lo < hi))
            return "color.elevationRange: need finite lo < hi";
    }
    if (std::string wrong = validate(s.effects); !wrong.empty()) return "effects: " + wrong;
    if (std::string wrong = validate(s.layers, s.focus); !wrong.empty()) return wrong;
    if (!s.layers.empty() && s.method == RenderMethod::Compute)
        return "layers: drawn by the point pipeline only (render.method points or auto)";
    if (s.lens && s.method == RenderMethod::Compute)
        return "lens: drawn by the point pipeline only (render.method points or auto)";
    for (std::size_t l = 0; l < s.layers.size(); ++l) {
        const LayerSettings& layer = s.layers[l];
        const std::string key = "layers[" + std::to_string(l) + "]";
        if (layer.pointSize) {
            RenderSettings one;
            one.pointSize = *layer.pointSize;
            if (std::string wrong = validate(one); !wrong.empty()) return key + "." + wrong;
        }
        if (layer.color) {
            RenderSettings one;
            one.color = *layer.color;
            if (std::string wrong = validate(one); !wrong.empty()) return key + "." + wrong;
        }
    }
    return {};
}

}  // namespace pcvr::render
