// Layered stores: a layer file or the classes present name the layers, each layer is built as
// a store of its own by the ordinary builder (which keeps the layer's points of every input it
// reads), and the layers' stores are joined under point-less nodes (StoreMerge.cpp).

#include "cloud/store/StoreLayers.h"

#include "cloud/store/StoreBuilder.h"
#include "core/Log.h"

#include <unistd.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <fstream>
#include <set>
#include <sstream>

namespace pcvr::cloud {
namespace {

using nlohmann::json;

/** Removes the layers' temporary stores (and their partial files) however the build ends. */
struct PartFiles {
    std::vector<std::filesystem::path> paths;
    ~PartFiles() {
        std::error_code ec;
        for (const std::filesystem::path& p : paths) {
            std::filesystem::remove(p, ec);
            std::filesystem::remove(p.string() + ".partial", ec);
        }
    }
};

Status parseRule(const json& j, const std::string& file, const std::string& key, LayerRule& out) {
    if (!j.is_object()) return badInput(file, key, "must be an object ({} selects every point)");
    for (const auto& [name, value] : j.items()) {
        (void)value;
        if (name != "classes" && name != "intensity")
            return badInput(file, key + "." + name,
                            name == "return" || name == "elevation" || name == "gps_time" ||
                                    name == "cloud" || name == "changed"
                                ? "not a rule pcvr build --layers can use (a store keeps "
                                  "classification and intensity: use classes or intensity)"
                                : "unknown key");
    }
    if (j.contains("classes")) {
        const json& c = j["classes"];
        if (!c.is_array() || c.empty())
            return badInput(file, key + ".classes", "must be a non-empty array of classes 0..255");
        for (const json& v : c) {
            if (!v.is_number_integer() || v.get<long long>() < 0 || v.get<long long>() > 255)
                return badInput(file, key + ".classes",
                                "must be a non-empty array of classes 0..255");
            out.classes.push_back(static_cast<std::uint8_t>(v.get<int>()));
        }
        std::sort(out.classes.begin(), out.classes.end());
        out.classes.erase(std::unique(out.classes.begin(), out.classes.end()), out.classes.end());
    }
    if (j.contains("intensity")) {
        const json& r = j["intensity"];
        const auto inRange = [](const json& v) {
            return v.is_number_integer() && v.get<long long>() >= 0 && v.get<long long>() <= 65535;
        };
        if (!r.is_array() || r.size() != 2 || !inRange(r[0]) || !inRange(r[1]) ||
            r[0].get<int>() > r[1].get<int>())
            return badInput(file, key + ".intensity",
                            "must be [lo, hi], integers 0..65535 with lo <= hi");
        out.intensity = std::array<std::uint16_t, 2>{static_cast<std::uint16_t>(r[0].get<int>()),
                                                     static_cast<std::uint16_t>(r[1].get<int>())};
    }
    return Ok{};
}

bool meets(const LayerRule& rule, int classification, int intensity) {
    if (!rule.classes.empty() &&
        (classification < 0 || !std::binary_search(rule.classes.begin(), rule.classes.end(),
                                                   static_cast<std::uint8_t>(classification))))
        return false;
    if (rule.intensity &&
        (intensity < 0 || intensity < (*rule.intensity)[0] || intensity > (*rule.intensity)[1]))
        return false;
    return true;
}

}  // namespace

std::size_t layerIndexOf(std::span<const LayerRule> rules, int classification, int intensity) {
    for (std::size_t i = 0; i < rules.size(); ++i)
        if (meets(rules[i], classification, intensity)) return i;
    return rules.size();
}

std::string asprsClassName(int c) {
    static const char* const kNames[] = {
        "never classified",  "unclassified",    "ground",         "low vegetation",
        "medium vegetation", "high vegetation", "building",       "low point",
        "model key point",   "water",           "rail",           "road surface",
        "overlap",           "wire guard",      "wire conductor", "transmission tower",
        "wire connector",    "bridge deck",     "high noise"};
    if (c >= 0 && c < static_cast<int>(std::size(kNames))) return kNames[c];
    return "class " + std::to_string(c);
}

Result<std::vector<LayerRule>> parseLayerFile(const std::filesystem::path& path) {
    const std::string file = path.string();
    std::ifstream in(path);
    if (!in) return badInput(file, "", "cannot open the layer file");
    json doc = json::parse(in, nullptr, false);
    if (doc.is_discarded()) return badInput(file, "", "not valid JSON");
    if (!doc.is_array() || doc.empty())
        return badInput(file, "", "must be a non-empty JSON list of layers");
    if (doc.size() > kMaxLayerFileLayers)
        return badInput(
            file, "",
            "at most " + std::to_string(kMaxLayerFileLayers) + " layers (the rest is one more)");
    std::vector<LayerRule> rules;
    std::set<std::string> names;
    for (std::size_t i = 0; i < doc.size(); ++i) {
        const json& j = doc[i];
        const std::string key = "[" + std::to_string(i) + "]";
        if (!j.is_object()) return badInput(file, key, "must be an object");
        for (const auto& [name, value] : j.items()) {
            (void)value;
            if (name != "name" && name != "select" && name != "priority" && name != "style" &&
                name != "visible")
                return badInput(file, key + "." + name, "unknown key");
        }
        LayerRule rule;
        if (!j.contains("name") || !j["name"].is_string() || j["name"].get<std::string>().empty())
            return badInput(file, key + ".name", "must be a non-empty string");
        rule.name = j["name"].get<std::string>();
        if (rule.name == "rest")
            return badInput(file, key + ".name", "\"rest\" names the points in no layer");
        if (!names.insert(rule.name).second)
            return badInput(file, key + ".name", "\"" + rule.name + "\" is given twice");
        if (!j.contains("select")) return badInput(file, key + ".select", "is required");
        PCVR_TRY(parseRule(j["select"], file, key + ".select", rule));
        rules.push_back(std::move(rule));
    }
    return rules;
}

Result<std::vector<LayerRule>> classificationLayers(std::span<const BuildInput> inputs) {
    std::array<std::uint64_t, 256> counts{};
    PointChunk chunk;
    for (const BuildInput& input : inputs) {
        auto opened = input.open();
        if (!opened) return opened.error();
        PointReader& reader = **opened;
        if (!(reader.header().attributes & kClassification))
            return badInput(input.name, "--layers",
                            "classification: the input has no classification");
        for (;;) {
            auto got = reader.read(chunk, 1u << 16);
            if (!got) return got.error();
            if (*got == 0) break;
            for (std::uint8_t c : chunk.classification) ++counts[c];
        }
    }
    std::vector<LayerRule> rules;
    for (int c = 0; c < 256; ++c)
        if (counts[c]) rules.push_back({asprsClassName(c), {static_cast<std::uint8_t>(c)}, {}});
    if (rules.empty()) return badInput(inputs.empty() ? "" : inputs[0].name, "", "no points");
    return rules;
}

std::string layerRuleJson(std::span<const LayerRule> rules, std::size_t index) {
    if (index >= rules.size()) return R"({"rest":true})";
    const LayerRule& r = rules[index];
    json j = json::object();
    if (!r.classes.empty()) j["classes"] = r.classes;
    if (r.intensity) j["intensity"] = {(*r.intensity)[0], (*r.intensity)[1]};
    return j.dump();
}

std::optional<std::array<std::uint64_t, 4>> layerClassSet(std::span<const LayerRule> rules,
                                                          std::size_t index) {
    // Classes decide a layer when it and every layer before it have class rules only: a point
    // is then in it exactly when its class is one of its own and of none before.
    std::array<std::uint64_t, 4> taken{}, mine{};
    const std::size_t last = std::min(index, rules.size() - 1);
    for (std::size_t i = 0; i <= last; ++i) {
        if (rules[i].intensity || rules[i].classes.empty()) return std::nullopt;
        for (std::uint8_t c : rules[i].classes) {
            std::uint64_t& word = (i == index ? mine : taken)[c / 64];
            word |= std::uint64_t{1} << (c % 64);
        }
    }
    for (int w = 0; w < 4; ++w) mine[w] = index >= rules.size() ? ~taken[w] : mine[w] & ~taken[w];
    return mine;
}

Result<BuildStats> buildLayeredStore(std::span<const BuildInput> inputs,
                                     const std::filesystem::path& store,
                                     const BuildOptions& options,
                                     const std::vector<LayerRule>& rules) {
    if (rules.empty() || rules.size() > kMaxLayerFileLayers)
        return badInput(store.string(), "--layers", "1 to 254 layers");
    // One pass counts each layer's points: empty layers are not built, the rest is kept only
    // when it has points.
    std::vector<std::uint64_t> counts(rules.size() + 1, 0);
    PointChunk chunk;
    for (const BuildInput& input : inputs) {
        auto opened = input.open();
        if (!opened) return opened.error();
        for (;;) {
            auto got = (*opened)->read(chunk, 1u << 16);
            if (!got) return got.error();
            if (*got == 0) break;
            const bool cls = chunk.has(kClassification), inten = chunk.has(kIntensity);
            for (std::size_t i = 0; i < chunk.size(); ++i)
                ++counts[layerIndexOf(rules, cls ? chunk.classification[i] : -1,
                                      inten ? chunk.intensity[i] : -1)];
        }
    }
    const std::size_t layerCount = rules.size() + (counts.back() ? 1 : 0);
    std::vector<StoreLayer> layers(layerCount);
    PartFiles parts;
    const std::filesystem::path base =
        options.tempDir.empty() ? store.parent_path() : options.tempDir;
    BuildStats total;
    for (std::size_t i = 0; i < layerCount; ++i) {
        StoreLayer& layer = layers[i];
        layer.name = i < rules.size() ? rules[i].name : "rest";
        layer.rule = layerRuleJson(rules, i);
        layer.classes = layerClassSet(rules, i);
        layer.points = counts[i];
        parts.paths.push_back((base.empty() ? std::filesystem::path(".") : base) /
                              (store.filename().string() + ".layer-" + std::to_string(i) + "-" +
                               std::to_string(::getpid())));
        if (layer.points == 0) {
            logInfo("build: layer " + layer.name + " holds no point");
            continue;
        }
        logInfo("build: layer " + std::to_string(i + 1) + " of " + std::to_string(layerCount) +
                ", " + layer.name + ": " + std::to_string(layer.points) + " points");
        BuildOptions part = options;
        part.layer = LayerPick{rules, i};
        // Every layer ranks its points on the grid the first one chose from the bound: what the
        // process holds grows from layer to layer, and the store must not depend on it.
        if (!part.priorityCells) part.priorityCells = total.priorityCells;
        auto built = buildStore(inputs, parts.paths.back(), part);
        if (!built) return built.error();
        for (BuildStats::Phase phase : built->phases) {
            phase.name = layer.name + ": " + phase.name;
            total.phases.push_back(std::move(phase));
        }
        total.memoryBudget = built->memoryBudget;
        total.priorityCells = built->priorityCells;
        total.inMemoryCapacity = std::max(total.inMemoryCapacity, built->inMemoryCapacity);
        total.outOfCore = total.outOfCore || built->outOfCore;
        total.diskLevels = std::max(total.diskLevels, built->diskLevels);
        total.rereadSplits += built->rereadSplits;
        total.inputPasses += built->inputPasses;
        total.inputPoints = built->inputPoints;
    }
    auto joined = joinLayerStores(parts.paths, std::move(layers), store);
    if (!joined) return joined.error();
    BuildStats stats = std::move(total);
    stats.points = joined->points;
    stats.nodes = joined->nodes;
    stats.depth = joined->depth;
    stats.colorDepth = joined->colorDepth;
    stats.attributes = joined->attributes;
    stats.fileBytes = joined->fileBytes;
    stats.inputPasses += 1;
    stats.peakResidentBytes = peakResidentBytes();
    return stats;
}

}  // namespace pcvr::cloud
