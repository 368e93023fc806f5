// Points of the visible layers drawn at a fixed budget with vegetation hidden, a layered store
// (pcvr build --layers) against the layerless store of the same scan (docs/layers.md, "Layered
// stores"). Both eyes of a VR headset (1440 x 1600 px each) 60 m above the scan's middle, looking
// 45 degrees down, at 8 headings; the selection under one budget, then every selected node read
// and its points counted by class. The layerless store's vegetation is selected and uploaded
// though the scene hides it (its vertices draw no fragment); the layered store's is not selected.
//
//   build/bench/bench_layers PLAIN.pcvr LAYERED.pcvr [BUDGET]   (default budget 2,000,000)

#include "bench/BenchEyes.h"
#include "cloud/store/Selector.h"
#include "cloud/store/Store.h"
#include "render/Layers.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

using namespace pcvr;

struct Drawn {
    double visible = 0.0, hidden = 0.0;
};

int run(const std::string& plainPath, const std::string& layeredPath, std::uint64_t budget) {
    const std::vector<render::LayerSettings> layers = [] {
        render::LayerSettings vegetation;
        vegetation.name = "vegetation";
        vegetation.select.classes = {3, 4, 5};
        vegetation.visible = false;
        return std::vector<render::LayerSettings>{vegetation};
    }();
    const auto isHidden = [](int c) { return c >= 3 && c <= 5; };
    for (const std::string& path : {plainPath, layeredPath}) {
        auto opened = cloud::Store::open(path);
        if (!opened) {
            std::fprintf(stderr, "%s\n", opened.error().message().c_str());
            return 2;
        }
        const cloud::Store& store = **opened;
        cloud::SelectorSettings settings;
        settings.pointBudget = budget;
        cloud::Selector selector(settings);
        const std::vector<bool> off = render::hiddenStoreLayers(layers, 0, store.header().layers);
        const std::vector<std::uint8_t> of = cloud::storeNodeLayers(store.header(), store.nodes());
        std::vector<std::vector<std::uint8_t>> hidden(1, std::vector<std::uint8_t>(of.size(), 0));
        for (std::size_t i = 0; i < of.size(); ++i)
            hidden[0][i] = of[i] != cloud::kNoStoreLayer && off[of[i]];
        selector.setHidden(hidden);
        const std::span<const cloud::StoreNode> table = store.nodes();
        const std::span<const cloud::StoreNode> clouds[1] = {table};
        const glm::dvec3 head = store.header().bounds.center() +
                                glm::dvec3(0.0, 0.0, store.header().bounds.size().z / 2 + 60.0);
        Drawn sum;
        cloud::Selection selection;
        constexpr int kHeadings = 8;
        for (int h = 0; h < kHeadings; ++h) {
            selector.select(clouds,
                            bench::vrEyes(head, h * 2.0 * 3.14159265358979 / kHeadings, -0.785398),
                            selection);
            for (const cloud::SelectedNode& n : selection.nodes) {
                auto points = store.readNode(n.node);
                if (!points) {
                    std::fprintf(stderr, "%s\n", points.error().message().c_str());
                    return 1;
                }
                for (std::uint8_t c : points->classification)
                    (isHidden(c) ? sum.hidden : sum.visible) += 1.0;
            }
        }
        std::printf(
            "%-40s %s, budget %llu: visible layers' points %.0f, vegetation's %.0f "
            "(per frame, mean of %d headings)\n",
            path.c_str(), store.header().layers.empty() ? "layerless" : "layered",
            static_cast<unsigned long long>(budget), sum.visible / kHeadings,
            sum.hidden / kHeadings, kHeadings);
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: bench_layers PLAIN.pcvr LAYERED.pcvr [BUDGET]\n");
        return 2;
    }
    return run(argv[1], argv[2], argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 2'000'000);
}
