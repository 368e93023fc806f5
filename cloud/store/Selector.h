#pragma once
// Per-frame node selection over LOD stores: the nodes the views can see, refined by projected
// size until their points are about as dense as the pixels, under one point budget shared by
// every store of the scene, ordered front to back.

#include "cloud/store/Store.h"
#include "core/Math.h"

#include <cstdint>
#include <span>
#include <vector>

namespace pcvr::cloud {

/** How a selection is cut. */
struct SelectorSettings {
    /** Points of every store together that one selection may hold. */
    std::uint64_t pointBudget = 2'000'000;
    /** Screen-space detail: a node's children are considered only while the node's own points
     *  are sparser than this many points per pixel of its bounding sphere's projected disc
     *  (largest over the views). 1 stops refining at about one point per pixel; larger values
     *  refine further. Must be > 0. */
    double pointsPerPixel = 1.0;
    /** Nodes whose bounding sphere projects to a diameter below this many pixels in every view
     *  are left out with their subtrees (roots included); 0 keeps every visible node. */
    double minNodePixels = 0.0;
};

/** One chosen node. */
struct SelectedNode {
    std::uint32_t cloud = 0;   ///< index into the clouds given to select()
    std::uint32_t node = 0;    ///< index into that cloud's node table
    std::uint32_t points = 0;  ///< the node's point count
    /** Projected radius of the node's bounding sphere in pixels, largest over the views; the
     *  largest finite double when an eye is inside the sphere. */
    double priority = 0.0;
    double distanceM = 0.0;  ///< from the eyes' midpoint to the node's box centre, world metres

    NodeKey key() const { return {cloud, node}; }
};

/** What select() produced. */
struct Selection {
    /** Priority order: the order in which nodes were taken, most important first, a parent
     *  always before its children. Streaming loads in this order. */
    std::vector<SelectedNode> nodes;
    /** Draw order: indices into nodes, front to back (ascending distanceM, ties by cloud, then
     *  node). */
    std::vector<std::uint32_t> frontToBack;
    std::uint64_t points = 0;    ///< sum of the nodes' points (<= the budget)
    std::uint32_t visited = 0;   ///< nodes tested against the views
    bool budgetReached = false;  ///< a visible node that met the detail test did not fit
};

/** Chooses nodes of several stores for a set of views (both eyes, or any number), keeping a
 *  node when its box intersects any view's frustum (eye pose, tangents, near plane, infinite
 *  far). Traversal is a priority queue over every store's roots at once, largest projected size
 *  first; a node is taken when its points fit the remaining budget, and only then are its
 *  children queued (a node that does not fit is skipped with its subtree, smaller nodes may
 *  still fit). Views with a non-positive size or an empty field of view are ignored. Empty or
 *  non-finite boxes are never taken. Same input, same output, order included.
 *  Not thread-safe; reuses its buffers from call to call. */
class Selector {
  public:
    explicit Selector(const SelectorSettings& settings = {}) : mSettings(settings) {}

    const SelectorSettings& settings() const { return mSettings; }
    void setSettings(const SelectorSettings& settings) { mSettings = settings; }
    /** Nodes never taken, with their subtrees: node i of cloud c when hidden[c][i] != 0 (the
     *  subtrees of a layered store's hidden layers, docs/layers.md "Layered stores"), so their
     *  share of the budget goes to the other nodes. A cloud without an entry, or with an empty
     *  one, hides nothing. Kept for later select() calls. */
    void setHidden(std::vector<std::vector<std::uint8_t>> hidden) { mHidden = std::move(hidden); }

    /** Fills out (its previous contents are replaced). clouds[i] is store i's node table in
     *  breadth-first order with world-metre boxes (Store::nodes()); node 0 is its root. */
    void select(std::span<const std::span<const StoreNode>> clouds, std::span<const View> views,
                Selection& out);

  private:
    struct Candidate {
        double priority;
        std::uint32_t cloud;
        std::uint32_t node;
    };
    /** A view's frustum planes in world space, relative to its eye. */
    struct Frustum {
        glm::dvec3 eye{0.0};
        glm::dvec3 normal[5];
        double offset[5];
        double pixelsPerTangent = 0.0;
    };

    /** Projected radius in pixels (largest over the views whose frustum the box meets), -1 when
     *  no view sees it. */
    double priorityOf(const StoreNode& node) const;

    SelectorSettings mSettings;
    std::vector<Frustum> mFrusta;
    std::vector<Candidate> mHeap;
    std::vector<std::vector<std::uint8_t>> mHidden;
};

}  // namespace pcvr::cloud
