#pragma once
// The rules of data layers (RenderSettings::layers, docs/layers.md): which layer a point is in.

#include "cloud/io/Points.h"
#include "cloud/store/LodSource.h"
#include "render/RenderSettings.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace pcvr::render {

/** One point's attributes as layer rules read them; negative: the point has none. */
struct LayerPoint {
    double z = 0.0;
    int classification = -1;
    int returnNumber = -1;
    int numberOfReturns = -1;
    int intensity = -1;
    std::optional<double> gpsTime;
    int changed = -1;  ///< 1: changed between epochs, 0: not; -1: not compared
};

/** True when point p of the scene's cloud sceneCloud (-1: unknown) meets rule. */
bool matches(const LayerSelect& rule, int sceneCloud, const LayerPoint& p);
/** The index of the first layer whose rule p meets, kNoLayer for none. */
std::uint8_t layerOf(const std::vector<LayerSettings>& layers, int sceneCloud, const LayerPoint& p);

/** The layer of each point of a plain cloud / a store node (kNoLayer: none), in point order.
 *  changed: empty (not compared between epochs), or each point's change flag (1: changed). */
std::vector<std::uint8_t> layersOf(const std::vector<LayerSettings>& layers, int sceneCloud,
                                   const cloud::PointChunk& points,
                                   std::span<const std::uint8_t> changed = {});
std::vector<std::uint8_t> layersOf(const std::vector<LayerSettings>& layers, int sceneCloud,
                                   const cloud::NodePoints& points);

/** Which of a layered store's layers (StoreHeader::layers) the scene's layers hide wholly, so
 *  that the selector skips their subtrees (docs/layers.md, "Layered stores"): a store layer is
 *  governed by the scene layer of its name (whose select.cloud, if any, is sceneCloud), hidden
 *  when that one is; failing a name, by the rules, when the store layer's points are those of a
 *  class set (StoreLayer::classes) and every point of each of its classes falls, by the
 *  first-match rule, in a hidden scene layer. Return, GPS time and change rules select none of
 *  a store's points; a hidden layer with an intensity or elevation rule hides only some of a
 *  class, so the walk goes on past it, a visible one ends it (not hidden). */
std::vector<bool> hiddenStoreLayers(const std::vector<LayerSettings>& layers, int sceneCloud,
                                    std::span<const cloud::StoreLayer> storeLayers);

/** Bit l set for each hidden layer l (visible false), as PickQuery::hiddenLayers takes it. */
std::uint32_t hiddenLayerMask(const std::vector<LayerSettings>& layers);
/** The points a lens masks, as PickLens::layers takes them: bit l for each context layer l;
 *  without layers bit 31 (points in no layer), every point being the lens's context then. */
std::uint32_t lensLayerMask(const std::vector<LayerSettings>& layers);
/** False for a point of a layer whose bit hiddenLayers sets; true for a point in no layer. */
inline bool pickable(std::uint8_t layer, std::uint32_t hiddenLayers) {
    return layer >= kMaxLayers || (hiddenLayers >> layer & 1u) == 0u;
}

/** Empty when layers and focus are usable, else which field is wrong and why. */
std::string validate(const std::vector<LayerSettings>& layers, const LayerFocus& focus);

}  // namespace pcvr::render
