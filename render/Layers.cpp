#include "render/Layers.h"

#include <algorithm>
#include <cmath>

namespace pcvr::render {
namespace {

bool within(const std::optional<std::array<double, 2>>& range, double v) {
    return !range || ((*range)[0] <= v && v <= (*range)[1]);
}

bool validRange(const std::optional<std::array<double, 2>>& range) {
    return !range ||
           (std::isfinite((*range)[0]) && std::isfinite((*range)[1]) && (*range)[0] <= (*range)[1]);
}

/** True when every store point of class c of the scene's cloud sceneCloud is in a hidden layer. */
bool classHidden(const std::vector<LayerSettings>& layers, int sceneCloud, int c) {
    for (std::size_t l = 0; l < layers.size() && l < kMaxLayers; ++l) {
        const LayerSelect& r = layers[l].select;
        if (r.cloud && *r.cloud != sceneCloud) continue;
        if (!r.classes.empty() &&
            std::find(r.classes.begin(), r.classes.end(), c) == r.classes.end())
            continue;
        // A store keeps no returns, GPS times or change flags: such rules select none of it.
        if (r.returns != ReturnRule::Any || r.gpsTime || r.changed) continue;
        if (!r.intensity && !r.elevation) return !layers[l].visible;
        if (layers[l].visible) return false;  // it may draw some of them
    }
    return false;  // in no layer: drawn with the scene's settings
}

}  // namespace

std::vector<bool> hiddenStoreLayers(const std::vector<LayerSettings>& layers, int sceneCloud,
                                    std::span<const cloud::StoreLayer> storeLayers) {
    std::vector<bool> hidden(storeLayers.size(), false);
    for (std::size_t i = 0; i < storeLayers.size() && !layers.empty(); ++i) {
        const cloud::StoreLayer& s = storeLayers[i];
        const std::size_t n = std::min(layers.size(), kMaxLayers);
        const auto named = std::find_if(layers.begin(), layers.begin() + n, [&](const auto& l) {
            return l.name == s.name && (!l.select.cloud || *l.select.cloud == sceneCloud);
        });
        if (named != layers.begin() + n) {
            hidden[i] = !named->visible;
            continue;
        }
        if (!s.classes) continue;
        bool any = false, all = true;
        for (int c = 0; c < 256 && all; ++c) {
            if (!((*s.classes)[c / 64] >> (c % 64) & 1u)) continue;
            any = true;
            all = classHidden(layers, sceneCloud, c);
        }
        hidden[i] = any && all;
    }
    return hidden;
}

bool matches(const LayerSelect& rule, int sceneCloud, const LayerPoint& p) {
    if (rule.cloud && *rule.cloud != sceneCloud) return false;
    if (!rule.classes.empty() &&
        (p.classification < 0 || std::find(rule.classes.begin(), rule.classes.end(),
                                           p.classification) == rule.classes.end()))
        return false;
    if (rule.returns != ReturnRule::Any) {
        const int r = p.returnNumber, n = p.numberOfReturns;
        if (r < 0) return false;
        switch (rule.returns) {
            case ReturnRule::Any:
                break;
            case ReturnRule::First:
                if (r != 1) return false;
                break;
            case ReturnRule::Last:
                if (n < 0 || r != n) return false;
                break;
            case ReturnRule::Single:
                if (n != 1) return false;
                break;
            case ReturnRule::Intermediate:
                if (n < 0 || !(1 < r && r < n)) return false;
                break;
            case ReturnRule::Number:
                if (r != rule.returnNumber) return false;
                break;
        }
    }
    if (rule.intensity && (p.intensity < 0 || !within(rule.intensity, p.intensity))) return false;
    if (!within(rule.elevation, p.z)) return false;
    if (rule.gpsTime && (!p.gpsTime || !within(rule.gpsTime, *p.gpsTime))) return false;
    if (rule.changed && (p.changed < 0 || (p.changed == 1) != *rule.changed)) return false;
    return true;
}

std::uint8_t layerOf(const std::vector<LayerSettings>& layers, int sceneCloud,
                     const LayerPoint& p) {
    for (std::size_t l = 0; l < layers.size() && l < kMaxLayers; ++l)
        if (matches(layers[l].select, sceneCloud, p)) return static_cast<std::uint8_t>(l);
    return kNoLayer;
}

std::vector<std::uint8_t> layersOf(const std::vector<LayerSettings>& layers, int sceneCloud,
                                   const cloud::PointChunk& points,
                                   std::span<const std::uint8_t> changed) {
    const std::size_t n = points.size();
    const bool compared = changed.size() == n;
    std::vector<std::uint8_t> out(n, kNoLayer);
    for (std::size_t i = 0; i < n; ++i) {
        LayerPoint p;
        p.z = points.position[i].z;
        if (points.has(cloud::kClassification)) p.classification = points.classification[i];
        if (points.has(cloud::kReturnNumber)) p.returnNumber = points.returnNumber[i];
        if (points.has(cloud::kNumberOfReturns)) p.numberOfReturns = points.numberOfReturns[i];
        if (points.has(cloud::kIntensity)) p.intensity = points.intensity[i];
        if (points.has(cloud::kGpsTime)) p.gpsTime = points.gpsTime[i];
        if (compared) p.changed = changed[i] != 0 ? 1 : 0;
        out[i] = layerOf(layers, sceneCloud, p);
    }
    return out;
}

std::vector<std::uint8_t> layersOf(const std::vector<LayerSettings>& layers, int sceneCloud,
                                   const cloud::NodePoints& points) {
    const std::size_t n = points.size();
    const bool classified = points.classification.size() == n;
    const bool intensity = points.intensity.size() == n;
    std::vector<std::uint8_t> out(n, kNoLayer);
    for (std::size_t i = 0; i < n; ++i) {
        LayerPoint p;
        p.z = points.origin.z + static_cast<double>(points.offsets[i].z);
        if (classified) p.classification = points.classification[i];
        if (intensity) p.intensity = points.intensity[i];
        out[i] = layerOf(layers, sceneCloud, p);
    }
    return out;
}

std::uint32_t hiddenLayerMask(const std::vector<LayerSettings>& layers) {
    std::uint32_t mask = 0;
    for (std::size_t l = 0; l < layers.size() && l < kMaxLayers; ++l)
        if (!layers[l].visible) mask |= 1u << l;
    return mask;
}

std::uint32_t lensLayerMask(const std::vector<LayerSettings>& layers) {
    if (layers.empty()) return 1u << 31;
    std::uint32_t mask = 0;
    for (std::size_t l = 0; l < layers.size() && l < kMaxLayers; ++l)
        if (layers[l].priority == LayerPriority::Context) mask |= 1u << l;
    return mask;
}

std::string validate(const std::vector<LayerSettings>& layers, const LayerFocus& focus) {
    if (layers.size() > kMaxLayers)
        return "layers: at most " + std::to_string(kMaxLayers) + " layers";
    for (std::size_t l = 0; l < layers.size(); ++l) {
        const LayerSettings& layer = layers[l];
        const std::string key = "layers[" + std::to_string(l) + "]";
        if (layer.name.empty()) return key + ".name: must not be empty";
        for (std::size_t k = 0; k < l; ++k)
            if (layers[k].name == layer.name)
                return key + ".name: \"" + layer.name + "\" names an earlier layer too";
        const LayerSelect& s = layer.select;
        if (s.returns == ReturnRule::Number && !(s.returnNumber >= 1 && s.returnNumber <= 15))
            return key + ".select.return: a return number is 1..15";
        if (!validRange(s.intensity) || !validRange(s.elevation) || !validRange(s.gpsTime))
            return key + ".select: ranges need finite lo <= hi";
        if (s.cloud && *s.cloud < 0) return key + ".select.cloud: must not be negative";
    }
    if (!(std::isfinite(focus.blend) && focus.blend >= 0.0 && focus.blend <= 1.0))
        return "focus.blend: must be within 0..1";
    if (!(focus.haloPx >= 1 && focus.haloPx <= 16)) return "focus.halo_px: must be 1..16";
    if (!(focus.blueprintPx >= 1 && focus.blueprintPx <= 16))
        return "focus.blueprint_px: must be 1..16";
    for (int c = 0; c < 3; ++c)
        if (!(focus.blueprintColor[c] >= 0.0f && focus.blueprintColor[c] <= 1.0f))
            return "focus.blueprint_color: each component must be within 0..1";
    if (focus.technique != FocusTechnique::None && layers.empty()) return "focus: needs layers";
    return {};
}

}  // namespace pcvr::render
