#pragma once
// The renderer the app drives: clouds in, one off-screen image per view out.

#include "cloud/io/Points.h"
#include "core/Math.h"
#include "core/Result.h"
#include "mesh/Model.h"
#include "mesh/Placement.h"
#include "render/ChunkPool.h"
#include "render/GpuTimer.h"
#include "render/Image.h"
#include "render/RenderPass.h"
#include "render/RenderSettings.h"

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace pcvr::render {

/** Names a cloud added to a renderer. */
struct CloudId {
    std::uint32_t value = 0;
    friend bool operator==(CloudId, CloudId) = default;
    friend auto operator<=>(CloudId, CloudId) = default;
};

/** Names a mesh added to a renderer. */
struct MeshId {
    std::uint32_t value = 0;
    friend bool operator==(MeshId, MeshId) = default;
    friend auto operator<=>(MeshId, MeshId) = default;
};

/** What one render() call cost. */
struct FrameTimes {
    std::uint64_t frame = 0;           ///< index of this frame, from 0
    double cpuMs = 0.0;                ///< wall time spent recording and submitting this frame
    std::uint64_t pointsDrawn = 0;     ///< points submitted over all views
    std::uint64_t trianglesDrawn = 0;  ///< mesh triangles submitted over all views (their levels)
    /** Compute method with RenderSettings::syncGpuTimes: batches of points drawn by the depth
     *  pass, and those the colour (or blend) pass drew rather than skipped. */
    std::uint64_t batches = 0;
    std::uint64_t batchesDrawn = 0;
    /** GPU results of frame gpuFrame: this frame when RenderSettings::syncGpuTimes, else the
     *  newest earlier frame whose results have arrived; gpuValid is false until there is one. */
    bool gpuValid = false;
    std::uint64_t gpuFrame = 0;
    double gpuMs = 0.0;            ///< sum of the timed passes
    std::vector<PassTime> passes;  ///< per named pass ("clear", "points")
    /** Parts of passes, not in gpuMs: the compute rasterizer's "points.init", "points.depth",
     *  "points.colour" and "points.resolve". */
    std::vector<PassTime> parts;
};

/** Draws point clouds for a span of views (two eyes, a mirror, a test camera) into per-view
 *  targets (the G-buffer: RGBA8 colour and reverse-Z float depth, from which a post effect gets
 *  eye distance = near / depth) with camera-relative coordinates. Passes, in order: "clear",
 *  "hidden_area" (RenderSettings::hiddenArea), "points" (the render method: hardware GL_POINTS
 *  with the settings' primitive and size, or the compute rasterizer, which draws every view in
 *  one dispatch into its own target and so never needs "resolve"), "meshes" (once a mesh is
 *  added: triangles into the same targets, depth-tested against the points), "resolve" (MSAA or
 *  single-pass stereo), then the post
 *  effects in the settings' order under their names ("fill", "edl", "ssao", "blur", "edges");
 *  only those the settings use are created, and each is timed under its name. Single-pass stereo
 * needs exactly two views of equal size; other frames are drawn two-pass. All calls need the GL
 *  context that was current at create() to be current; the renderer must be destroyed before
 *  it. */
class StereoRenderer {
  public:
    /** Builds programs and passes. MissingRuntime error without GL 4.5 core; BadInput for
     *  settings that validate() rejects; Error with the shader info log if a shader fails. */
    static Result<std::unique_ptr<StereoRenderer>> create(const RenderSettings& settings);
    /** The method RenderMethod::Auto stands for with these settings, on any driver (a fixed rule,
     *  so that replays stay deterministic; live sessions measure, RenderSettings::measureAuto):
     *  Points where the settings ask for MSAA (the compute method has none), else Compute (on
     *  llvmpipe 1.0 to 1.8x GL_POINTS at 300k and 3M budgets, bench/bench_compute.cpp). Any
     *  other method is returned as it is. */
    static RenderMethod resolveMethod(const RenderSettings& settings);
    /** With RenderSettings::measureAuto, frames each method's points pass is timed on (wall
     *  time between glFinish calls), alternating, after one untimed frame of each (shader code
     *  is compiled at first use), all drawing within 25% of the same points (else the samples
     *  start over); the smaller median wins, and settings().method says which. After
     *  kAutoTrialMaxFrames the samples there are decide (none of a method: the rule). */
    static constexpr int kAutoTrialFrames = 3;
    static constexpr int kAutoTrialMaxFrames = 40;
    ~StereoRenderer();
    StereoRenderer(const StereoRenderer&) = delete;
    StereoRenderer& operator=(const StereoRenderer&) = delete;

    /** Uploads points as float offsets from the cloud's bounds centre (formed in double) with
     *  RGBA8 colour: rgb scaled by colorDepth (8: 0..255, 16: 0..65535; any other value with rgb
     *  present means "detect", as cloud::colorDepthOf); without rgb, intensity as grey (0..255 if
     *  every value fits, else 0..65535); without either, a height ramp over z. An empty chunk gives
     *  a valid id that draws nothing. With RenderSettings::layers, each point is given its
     *  layer (and that layer's colours) here: sceneCloud is the cloud's index in the scene's
     *  clouds list, which a layer's select.cloud names (-1: none), and changed each point's
     *  change between epochs (cloud::changedAgainst; empty: not compared). */
    CloudId addCloud(const cloud::PointChunk& points, int colorDepth, int sceneCloud = -1,
                     std::span<const std::uint8_t> changed = {});
    /** Frees a cloud's GPU memory; unknown ids are ignored. */
    void removeCloud(CloudId id);
    /** The world position a cloud's offsets are relative to; nullopt for unknown ids. */
    std::optional<glm::dvec3> cloudOrigin(CloudId id) const;
    std::size_t cloudCount() const { return mClouds.size(); }
    /** The clouds on the GPU in id order, for draws outside render() (the pick pass); valid
     *  until the next addCloud() or removeCloud(). */
    std::vector<const GpuCloud*> gpuClouds() const;

    /** Uploads a mesh model (its vertices, every level's indices, its textures mipmapped) to be
     *  drawn where placement puts it, by the "meshes" pass after the points; the first mesh
     *  creates that pass (a renderer without meshes has none). Error when its shader fails. */
    Result<MeshId> addMesh(std::shared_ptr<const mesh::Model> model,
                           const mesh::Placement& placement);
    /** Moves, shows, hides or fades a mesh from the next render() on; unknown ids are ignored. */
    void setMeshPlacement(MeshId id, const mesh::Placement& placement);
    /** Frees a mesh's GPU memory; unknown ids are ignored. */
    void removeMesh(MeshId id);
    std::size_t meshCount() const { return mMeshes.size(); }

    /** The hidden-area mesh of view viewIndex (triangles in normalised viewport coordinates,
     *  hmd::HiddenAreaMesh::vertices), drawn when RenderSettings::hiddenArea; empty: none. */
    void setHiddenArea(int viewIndex, std::vector<glm::vec2> triangles);
    /** The passes this renderer runs, in order (their names head frames.csv's gpu_ms_ columns). */
    std::vector<std::string> passNames() const;
    /** Replaces the post effects (RenderSettings::effects) from the next render() on: the old
     *  effects' passes and targets are freed, the new ones built; no effects, no post pass and
     *  no post target. BadInput for effects validate() rejects (the old ones are kept), Error
     *  when a shader fails. */
    Status setEffects(std::vector<EffectSettings> effects);
    /** Shows or hides layer (an index into RenderSettings::layers) and sets its priority from
     *  the next render() on; nothing is uploaded again. Unknown indices are ignored. */
    void setLayer(std::size_t layer, bool visible, LayerPriority priority);
    /** The see-through lens drawn from the next render() on (docs/layers.md, "Lens"):
     *  context points inside it draw no fragment (without layers, every point); nullopt: none
     *  this frame (the hand is not tracked), the pass kept. The first call creates the "lens"
     *  pass before "points" (RenderSettings::lens; "points" is rebuilt with the lens test), which
     *  a renderer without a lens never has. BadInput for a radius that is not positive and
     *  finite, or with the compute method; Error when a shader fails (nothing changes).
     *  While render.method auto is measured, the trial ends with the points method. */
    Status setLens(std::optional<Lens> lens);
    /** Frees the "lens" pass and its targets ("points" rebuilt without the lens test), as
     *  though no lens had ever been set; nothing without one. Error when a shader fails. */
    Status removeLens();
    /** The lens of the next render(), if any. */
    const std::optional<Lens>& lens() const { return mLens; }
    /** Replaces the point primitive (RenderSettings::primitive) from the next render() on: the
     *  "points" pass is rebuilt with it (either render method), nothing else changes. Error
     *  when its shader fails (the old primitive is kept). */
    Status setPrimitive(Primitive primitive);
    /** Replaces the point size (RenderSettings::pointSize: mode and sizes) from the next
     *  render() on, rebuilding "points" as setPrimitive does. BadInput for a size validate()
     *  rejects, Error when its shader fails (the old size is kept either way). */
    Status setPointSize(const PointSize& size);
    /** Bytes of GPU textures the renderer holds for its targets: the views', MSAA or
     *  single-pass intermediates, the effects' scratch targets and the passes' own. */
    std::size_t targetBytes() const;

    /** Draws every cloud, every point (GL_POINTS), into one target per view, passes in order.
     *  Views with a non-positive size or larger than GL_MAX_TEXTURE_SIZE are skipped (their
     *  target stays empty). */
    FrameTimes render(std::span<const View> views);
    /** Like render(views), then draws the given store nodes from pool (in the order given: front
     *  to back is fastest), each with the camera-relative transform of its own origin; with
     *  adaptive sizes and a sizeTree, each point as large as the tree's spacing where it lies
     *  (render/AdaptiveSizes.h), uploaded for the frame. Nodes
     *  naming a chunk out of range or more points than a chunk holds are skipped. The pool must
     *  belong to this renderer's context. */
    FrameTimes render(std::span<const View> views, const ChunkPool& pool,
                      std::span<const DrawNode> nodes, const SizeTree* sizeTree = nullptr);
    /** Waits for every frame's GPU results; the newest frame's passes, or nullopt before the
     *  first render(). */
    std::optional<TimedFrame> waitGpuTimes();

    /** Colour of view viewIndex of the last render(): RGBA, rows top to bottom. Empty Image for a
     *  skipped view or an index out of range. Waits for the GPU. */
    Image readColor(int viewIndex) const;
    /** Reverse-Z depth of that view, width*height floats, rows top to bottom: near/distance along
     *  the view axis (1 at the near plane), 0 where nothing was drawn. Empty like readColor. */
    std::vector<float> readDepth(int viewIndex) const;
    /** GL name of view viewIndex's RGBA8 colour texture of the last render() (Hmd::submit, a
     *  mirror blit); 0 for a skipped view or an index out of range. Owned by the renderer,
     *  valid until the next render() (post effects swap a view's target and scratch). */
    unsigned colorTexture(int viewIndex) const;
    /** Like colorTexture, for the GL_DEPTH_COMPONENT32F reverse-Z depth texture. */
    unsigned depthTexture(int viewIndex) const;
    /** Number of views of the last render(). */
    int viewCount() const { return static_cast<int>(mTargets.size()); }

    const RenderSettings& settings() const { return mSettings; }

  private:
    /** Builds the "points" pass (and the auto trial's other method) for settings' primitive and
     *  point size, then takes them into mSettings; on an error nothing changes. */
    Status rebuildPoints(const RenderSettings& settings);

    explicit StereoRenderer(const RenderSettings& settings);
    void prepareTargets(std::span<const View> views);
    void prepareDrawTargets(std::span<const View> views);
    FrameTimes renderFrame(std::span<const View> views, const ChunkPool* pool,
                           std::span<const DrawNode> nodes, const SizeTree* sizeTree);
    /** The measured auto trial after a frame whose points pass took pointsMs for points. */
    void advanceTrial(double pointsMs, std::uint64_t points);

    /** render.method auto while it is measured: the method not drawing this frame, where its
     *  pass goes in mPasses, and the ms each method took (index 1: compute). */
    struct AutoTrial {
        std::unique_ptr<RenderPass> other;
        std::size_t slot = 0;
        int frame = 0;
        std::uint64_t points = 0;  ///< the samples' frames drew about this many
        std::vector<double> ms[2];
    };

    RenderSettings mSettings;
    GLint mMaxTextureSize = 0;
    std::vector<std::unique_ptr<RenderPass>> mPasses;
    std::size_t mPointPasses = 0;  ///< mPasses before the first post effect
    std::map<CloudId, GpuCloud> mClouds;
    std::map<MeshId, GpuMesh> mMeshes;
    std::uint32_t mNextMesh = 1;
    gl::Buffer mSizeTree;  ///< the frame's SizeTree nodes (storage buffer 9), grown as needed
    std::size_t mSizeTreeBytes = 0;
    std::uint32_t mNextCloud = 1;
    std::vector<ViewTarget> mTargets;
    /** MSAA per view (two-pass), or one double-wide target for both eyes (single-pass). */
    std::vector<ViewTarget> mIntermediate;
    std::vector<DrawTarget> mDraw;
    std::vector<ViewTarget> mScratch;  ///< per view, only while there are effects
    bool mSinglePass = false;          ///< the current frame's
    std::vector<std::vector<glm::vec2>> mHiddenArea;
    GpuTimer mTimer;
    std::unique_ptr<AutoTrial> mTrial;  ///< null unless auto is being measured
    std::optional<Lens> mLens;          ///< setLens's
};

}  // namespace pcvr::render
