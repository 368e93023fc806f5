#pragma once
// The layered multi-resolution kd-tree (docs/layers.md, "Layered stores"; the thesis's Figure
// 3.10): `pcvr build --layers` builds one balanced subtree per layer in one store, each point
// stored once, joined under nodes of no points.

#include "cloud/io/Points.h"
#include "cloud/store/LodSource.h"
#include "core/Result.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace pcvr::cloud {

struct BuildInput;
struct BuildOptions;
struct BuildStats;

/** Layers a layer file may list (the rest layer makes one more, up to the store's 255). */
inline constexpr std::size_t kMaxLayerFileLayers = 254;

/** A layer's rule at build time: the scene's `select` rule (docs/layers.md) over what a store
 *  keeps, ASPRS classes and raw intensity; every criterion given must hold. A point without the
 *  attribute a criterion reads does not meet it. */
struct LayerRule {
    std::string name;
    std::vector<std::uint8_t> classes;                      ///< empty: any class
    std::optional<std::array<std::uint16_t, 2>> intensity;  ///< closed [lo, hi]
};

/** The index of the first of rules that a point meets, rules.size() (the rest) for none.
 *  classification and intensity are -1 where the point has none. */
std::size_t layerIndexOf(std::span<const LayerRule> rules, int classification, int intensity);

/** The points of one layer of rules: those whose layerIndexOf is index (rules.size(): the
 *  rest). */
struct LayerPick {
    std::vector<LayerRule> rules;
    std::size_t index = 0;
};

/** The ASPRS name of class c (LAS 1.4 table 17: "ground", "low vegetation", "building"...),
 *  "class c" for the reserved and user classes. */
std::string asprsClassName(int c);

/** Reads a layer file: a JSON list of at most 254 layers `{"name": ..., "select": {...}}` with
 *  unique, non-empty names other than "rest", whose select holds only `classes` (0..255) and
 *  `intensity` ([lo, hi], 0..65535); `priority`, `style` and `visible` are the scene's and
 *  allowed. BadInput `file: [i].key: what` for anything else. */
Result<std::vector<LayerRule>> parseLayerFile(const std::filesystem::path& file);

/** One layer per classification the inputs' points have, in class order, named by
 *  asprsClassName (one pass over the inputs). BadInput when the inputs have no classification. */
Result<std::vector<LayerRule>> classificationLayers(std::span<const BuildInput> inputs);

/** The rule a store records for rules[i] (i == rules.size(): the rest) as JSON text, and the
 *  classes its points have when classes alone decide it (StoreLayer::classes). */
std::string layerRuleJson(std::span<const LayerRule> rules, std::size_t index);
std::optional<std::array<std::uint64_t, 4>> layerClassSet(std::span<const LayerRule> rules,
                                                          std::size_t index);

/** Builds a layered store at `store`: one pass counts each layer's points, then each layer with
 *  points is built by buildStore (options.layer set: the builder keeps that layer's points, all
 *  inputs read, under options' memory bound, out of core as any build) into a temporary store
 *  beside the output (options.tempDir), all on the priority grid the first layer's build chose
 *  (or options.priorityCells), and the temporaries are joined (joinLayerStores). The
 *  rest layer (points in none of rules) is kept when it has points. Temporary stores are
 *  removed on success and failure; the store appears only when complete. */
Result<BuildStats> buildLayeredStore(std::span<const BuildInput> inputs,
                                     const std::filesystem::path& store,
                                     const BuildOptions& options,
                                     const std::vector<LayerRule>& rules);

/** Joins one store per layer (layers[i].points > 0: parts[i] is its store; else parts[i] is
 *  ignored) into `store`: the parts' nodes and payloads copied as they are (checksums
 *  verified), above their roots a balanced binary tree of nodes without points. layers give
 *  the names and rules; root, nodes and points are filled in. The parts must share K,
 *  attributes and colour depth. */
Result<BuildStats> joinLayerStores(std::span<const std::filesystem::path> parts,
                                   std::vector<StoreLayer> layers,
                                   const std::filesystem::path& store);

}  // namespace pcvr::cloud
