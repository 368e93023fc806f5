#pragma once
// The passes of the first renderer: clear every target, then draw every cloud as GL_POINTS.

#include "render/RenderPass.h"

namespace pcvr::render::detail {

/** "clear": background colour, depth 0 (reverse-Z: everything drawn is nearer). */
class ClearPass final : public RenderPass {
  public:
    std::string_view name() const override { return "clear"; }
    Status setup() override { return Ok{}; }
    void execute(FrameContext& frame) override;
};

/** "points": every point of every cloud, fixed pixel size, reverse-Z depth test. */
class PointPass final : public RenderPass {
  public:
    std::string_view name() const override { return "points"; }
    Status setup() override;
    void execute(FrameContext& frame) override;

    /** Largest number of points one draw call takes (GLsizei range, with margin). */
    static constexpr std::uint64_t kMaxPointsPerDraw = std::uint64_t{1} << 28;

  private:
    gl::Program mProgram;
};

}  // namespace pcvr::render::detail
