#pragma once
// The reference rendering of render.accuracy: the left eye drawn again from every point of the
// full-resolution clouds, with splats large enough to close the surface, and the frame measured
// against it (holes, PSNR, SSIM: render/ImageMetrics.h).

#include "app/session/Scene.h"
#include "app/session/SessionClouds.h"
#include "core/Math.h"
#include "core/Result.h"
#include "render/ImageMetrics.h"
#include "render/StereoRenderer.h"

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace pcvr::session {

/** What the reference draws: round splats of kSplatScale times the adaptive point spacing
 *  (per point, docs/scene.md "Adaptive point sizes": 1.5 closes a surface with discs), at least
 *  1 and at most 64 pixels, the scene's colours, background and
 *  hidden-area mask, no MSAA, and of the scene's effects those that shade (edl, ssao, edges):
 *  the figures then say how far the frame is from the ideal image of the same look, while the
 *  effects that repair (fill, blur) are measured by how much closer they bring it. */
render::RenderSettings referenceSettings(const render::RenderSettings& scene);
/** The effects of list that the reference applies too: edl, ssao and edges, in order. */
std::vector<render::EffectSettings> referenceEffects(
    const std::vector<render::EffectSettings>& effects);

/** Reference renderings by view, for sessions that replay the same scene and trace (a profile's
 *  techniques see the same views, so each view's reference is drawn once). Keyed by everything
 *  the reference image depends on: the view, the shading effects, the colours, background and
 *  mask. Not thread-safe. */
class ReferenceCache {
  public:
    struct Entry {
        render::Image color;
        std::vector<float> depth;
    };
    const Entry* find(const std::string& key) const;
    void put(const std::string& key, Entry entry);
    std::size_t size() const { return mEntries.size(); }

  private:
    std::map<std::string, Entry> mEntries;
};

/** A second renderer over the scene's clouds: plain files whole, stores refined to their leaves
 *  within kMaxPoints. Needs the session's GL context current; destroy it before that context. */
class ReferenceView {
  public:
    static constexpr double kSplatScale = 1.5;
    /** Store points one reference frame may draw (a store larger than this is drawn to the
     *  detail that fits, with a warning). */
    static constexpr std::uint64_t kMaxPoints = 40'000'000;
    /** The stores' detail test for the reference: refine while the budget lasts. */
    static constexpr double kPointsPerPixel = 1e12;

    /** Loads the scene's clouds a second time for the reference; leftHiddenArea is the left
     *  eye's mask (empty: none). Errors are the clouds' and the renderer's. */
    static Result<std::unique_ptr<ReferenceView>> create(
        const Scene& scene, std::vector<glm::vec2> leftHiddenArea,
        std::shared_ptr<ReferenceCache> cache = nullptr);
    ~ReferenceView();
    ReferenceView(const ReferenceView&) = delete;
    ReferenceView& operator=(const ReferenceView&) = delete;

    /** Draws the reference of view and measures eye viewIndex of frame (drawn from the same
     *  view) against it. Errors are the stores' (a damaged node). */
    Result<render::Accuracy> measure(const View& view, const render::StereoRenderer& frame,
                                     int viewIndex = 0);
    /** Follows the frame's effects (Session::setEffects): referenceEffects(effects). */
    Status setEffects(const std::vector<render::EffectSettings>& effects);
    const render::StereoRenderer& renderer() const { return *mRenderer; }

  private:
    ReferenceView() = default;

    /** What the reference of view looks like, as a cache key. */
    std::string keyOf(const View& view) const;

    std::unique_ptr<render::StereoRenderer> mRenderer;
    SessionClouds mClouds;
    std::shared_ptr<ReferenceCache> mCache;  ///< may be null
    bool mLoaded = false;                    ///< mClouds loaded (on the first miss)
    Scene mScene;
};

}  // namespace pcvr::session
