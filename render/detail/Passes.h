#pragma once
// The passes of the hardware-points renderer, in frame order: "clear", "hidden_area" (when the
// scene asks for the mask), "points" (GL_POINTS: the render method), "resolve" (when points were
// drawn into an MSAA or double-wide target). Each is allocated only when the settings use it.

#include "render/RenderPass.h"

namespace pcvr::render::detail {

/** "clear": background colour, depth 0 (reverse-Z: everything drawn is nearer), in every
 *  framebuffer points are drawn into. */
class ClearPass final : public RenderPass {
  public:
    std::string_view name() const override { return "clear"; }
    Status setup() override { return Ok{}; }
    void execute(FrameContext& frame) override;
};

/** "hidden_area": each view's hidden-area mesh into depth at the nearest value (1), colour
 *  untouched, so the depth test rejects every point there. */
class HiddenAreaPass final : public RenderPass {
  public:
    std::string_view name() const override { return "hidden_area"; }
    Status setup() override;
    void execute(FrameContext& frame) override;

  private:
    gl::Program mProgram;
    gl::VertexArray mVertexArray;
    gl::Buffer mBuffer;
    std::size_t mCapacity = 0;  ///< vertices mBuffer holds
};

/** "points": every cloud and store node as GL_POINTS with the settings' primitive and size,
 *  reverse-Z depth test; two-pass (one loop per view) or single-pass (both eyes instanced).
 *  With layers (RenderSettings::layers) each point takes its layer's primitive and size, hidden
 *  layers' points draw no fragment, and under a focus technique context fragments in front of
 *  the focus pass's depth are masked or blended (FrameContext::focus).
 *
 *  Focus pass (focusPass true, named after the technique: "mask", "blend", "halo" or
 *  "blueprint"; blueprint draws the context layers' points into a second target too): only the
 *  focus layers' points, into its own colour and depth target per framebuffer drawn into (with
 *  RenderSettings::msaa samples, like that framebuffer), which it publishes as
 *  FrameContext::focus for the "points" pass after it; with MSAA the "points" pass tests each
 *  sample of a context fragment against the same sample of the focus. */
class PointPass final : public RenderPass {
  public:
    explicit PointPass(const RenderSettings& settings, bool focusPass = false)
        : mSettings(settings), mFocusPass(focusPass) {}
    std::string_view name() const override;
    Status setup() override;
    void execute(FrameContext& frame) override;
    std::size_t targetBytes() const override;

    /** Largest number of points one draw call takes (GLsizei range, with margin). */
    static constexpr std::uint64_t kMaxPointsPerDraw = std::uint64_t{1} << 28;

  private:
    /** The layer uniforms of the frame's settings (visibility and priority change at run time). */
    void setLayerUniforms(const RenderSettings& frameSettings);

    RenderSettings mSettings;
    bool mFocusPass = false;
    gl::Program mProgram;
    /** Focus pass: one target per distinct framebuffer of the frame's views, and per view the
     *  one it draws into. */
    std::vector<ViewTarget> mFocus;
    std::vector<const ViewTarget*> mFocusOfView;
    /** Blueprint's focus pass: the context layers' points likewise (FrameContext::context). */
    std::vector<ViewTarget> mContext;
    std::vector<const ViewTarget*> mContextOfView;
};

/** "blueprint_outline" (focus technique blueprint), after the points: per view, over its draw
 *  rectangle, the pixels of the areas where the context's depth is nearer than the focus's
 *  (FrameContext::focus and ::context) that lie within LayerFocus::blueprintPx of a pixel
 *  outside such an area take LayerFocus::blueprintColor; no other pixel changes. samples >= 2
 *  (MSAA): the targets are multisampled with that many samples, and each sample is outlined on
 *  its own against the same sample of its neighbours. */
class BlueprintOutlinePass final : public RenderPass {
  public:
    BlueprintOutlinePass(const LayerFocus& focus, int samples) : mFocus(focus), mSamples(samples) {}
    std::string_view name() const override { return "blueprint_outline"; }
    Status setup() override;
    void execute(FrameContext& frame) override;

  private:
    LayerFocus mFocus;
    int mSamples = 0;
    gl::Program mProgram;
    gl::VertexArray mVertexArray;
};

/** "lens" (RenderSettings::lens): per framebuffer drawn into, an RG32F target of the depths
 *  FrameContext::lens covers at each pixel (per view, in its own eye space: a cone is each eye's
 *  own), cleared to "none" where there is no lens this frame; published as
 *  FrameContext::lensRange for the "points" pass, which leaves the context fragments within out. */
class LensPass final : public RenderPass {
  public:
    std::string_view name() const override { return "lens"; }
    Status setup() override;
    void execute(FrameContext& frame) override;
    std::size_t targetBytes() const override;

  private:
    struct Target {
        int width = 0;
        int height = 0;
        gl::Texture range;
        gl::Framebuffer framebuffer;
    };
    gl::Program mProgram;
    gl::VertexArray mVertexArray;  ///< none bound: the triangle comes from gl_VertexID
    std::vector<Target> mTargets;
    std::vector<GLuint> mOfView;
};

/** The distinct framebuffers a frame's views draw into, each with the extent its views cover
 *  (single-pass: the double-wide target), and per view its slot (npos for a skipped view). */
struct FramebufferSlots {
    std::vector<const gl::Framebuffer*> framebuffers;
    std::vector<glm::ivec2> extent;
    std::vector<std::size_t> slotOf;
    static constexpr std::size_t npos = static_cast<std::size_t>(-1);
};
FramebufferSlots framebufferSlots(const FrameContext& frame);

/** "resolve": copies each view's draw rectangle into its target (MSAA samples averaged, the
 *  halves of the double-wide single-pass target split), colour and depth. */
class ResolvePass final : public RenderPass {
  public:
    std::string_view name() const override { return "resolve"; }
    Status setup() override { return Ok{}; }
    void execute(FrameContext& frame) override;
};

}  // namespace pcvr::render::detail
