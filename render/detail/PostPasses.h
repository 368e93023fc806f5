#pragma once
// The post effects as render passes ("fill", "edl", "ssao", "blur", "edges"), run after the
// points and the resolve, per view, over the view's target (the G-buffer). Each reads the view's
// target and writes the view's scratch target (same shape), then the two swap, so the next
// effect reads this one's output; two-step effects write scratch and then back. Created only for
// the effects a scene lists (StereoRenderer::setEffects).

#include "render/PostEffects.h"
#include "render/RenderPass.h"

#include <memory>
#include <vector>

namespace pcvr::render::detail {

/** What the effects share: the full-screen triangle and the G-buffer bindings. */
class EffectPass : public RenderPass {
  public:
    explicit EffectPass(const EffectSettings& settings) : mSettings(settings) {}
    std::string_view name() const override { return nameOf(mSettings.kind); }
    void execute(FrameContext& frame) override;

  protected:
    /** Runs the effect for view viewIndex: reads target, writes scratch; returns true when the
     *  result is in scratch (the two are then swapped), false when it is back in target. */
    virtual bool run(std::size_t viewIndex, const View& view, ViewTarget& target,
                     ViewTarget& scratch) = 0;
    /** A program of fullscreen.vert and the effect's fragment shader (post_common.glsl
     *  included). */
    static Result<gl::Program> program(const char* fragment);
    /** Draws the triangle with program into dst, reading colour and depth of src (units 0, 1);
     *  the near plane of view set at uniform 0. */
    void draw(const gl::Program& program, const View& view, const ViewTarget& src,
              const gl::Framebuffer& dst, int width, int height) const;

    EffectSettings mSettings;
    gl::VertexArray mEmpty;  ///< core profile draws need a vertex array, even without attributes
};

/** Makes the pass of one effect (not yet set up). */
std::unique_ptr<EffectPass> makeEffectPass(const EffectSettings& settings);

}  // namespace pcvr::render::detail
