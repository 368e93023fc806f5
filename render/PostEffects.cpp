#include "render/PostEffects.h"

#include <array>
#include <cmath>
#include <utility>

namespace pcvr::render {
namespace {

constexpr std::array<std::pair<EffectKind, std::string_view>, 5> kNames{{
    {EffectKind::Fill, "fill"},
    {EffectKind::Edl, "edl"},
    {EffectKind::Ssao, "ssao"},
    {EffectKind::Blur, "blur"},
    {EffectKind::Edges, "edges"},
}};

bool finite(double v) {
    return std::isfinite(v);
}

bool inRange(double v, double lo, double hi) {
    return finite(v) && v >= lo && v <= hi;
}

}  // namespace

EffectSettings effectOf(EffectKind kind) {
    EffectSettings e;
    e.kind = kind;
    return e;
}

std::string_view nameOf(EffectKind kind) {
    for (const auto& [k, name] : kNames)
        if (k == kind) return name;
    return "?";
}

bool parse(std::string_view name, EffectKind& out) {
    for (const auto& [k, n] : kNames)
        if (n == name) {
            out = k;
            return true;
        }
    return false;
}

std::string validate(const EffectSettings& e) {
    switch (e.kind) {
        case EffectKind::Fill:
            if (e.fill.radiusPx < 1 || e.fill.radiusPx > 8) return "fill.radius_px: must be 1..8";
            if (!(finite(e.fill.depthThreshold) && e.fill.depthThreshold > 0.0 &&
                  e.fill.depthThreshold < 1.0))
                return "fill.depth_threshold: must be between 0 and 1 (exclusive)";
            if (e.fill.minNeighbors < 1 || e.fill.minNeighbors > 2 * e.fill.radiusPx)
                return "fill.min_neighbors: must be 1..2 * radius_px";
            return {};
        case EffectKind::Edl:
            if (!inRange(e.edl.strength, 0.0, 1e6)) return "edl.strength: must be >= 0";
            if (!(finite(e.edl.radiusPx) && e.edl.radiusPx > 0.0 && e.edl.radiusPx <= 16.0))
                return "edl.radius_px: must be in (0, 16]";
            if (e.edl.neighbors != 4 && e.edl.neighbors != 8)
                return "edl.neighbors: must be 4 or 8";
            return {};
        case EffectKind::Ssao:
            if (e.ssao.samples < 1 || e.ssao.samples > 64) return "ssao.samples: must be 1..64";
            if (!(finite(e.ssao.radiusM) && e.ssao.radiusM > 0.0))
                return "ssao.radius_m: must be positive";
            if (!inRange(e.ssao.strength, 0.0, 1.0)) return "ssao.strength: must be 0..1";
            if (e.ssao.blurPx < 0 || e.ssao.blurPx > 8) return "ssao.blur_px: must be 0..8";
            return {};
        case EffectKind::Blur:
            if (e.blur.radiusPx < 1 || e.blur.radiusPx > 8) return "blur.radius_px: must be 1..8";
            if (!(finite(e.blur.depthSigma) && e.blur.depthSigma > 0.0))
                return "blur.depth_sigma: must be positive";
            return {};
        case EffectKind::Edges:
            if (!(finite(e.edges.threshold) && e.edges.threshold > 0.0))
                return "edges.threshold: must be positive";
            if (!inRange(e.edges.strength, 0.0, 1.0)) return "edges.strength: must be 0..1";
            if (e.edges.widthPx < 1 || e.edges.widthPx > 4) return "edges.width_px: must be 1..4";
            for (int i = 0; i < 3; ++i)
                if (!inRange(e.edges.color[i], 0.0, 1.0))
                    return "edges.color: components must be 0..1";
            return {};
    }
    return "unknown effect";
}

std::string validate(const std::vector<EffectSettings>& effects) {
    for (std::size_t i = 0; i < effects.size(); ++i) {
        if (std::string wrong = validate(effects[i]); !wrong.empty()) return wrong;
        for (std::size_t j = 0; j < i; ++j)
            if (effects[j].kind == effects[i].kind)
                return std::string(nameOf(effects[i].kind)) + ": listed twice";
    }
    return {};
}

}  // namespace pcvr::render
