#pragma once
// "meshes": the scene's mesh models into the same targets as the points, after them, with the
// same reverse-Z depth test, so that each hides what is behind it whichever method drew the
// points (the compute rasterizer leaves its depth in the view's depth texture). Opaque chunks
// first, then translucent ones (opacity < 1 or a blended material) far to near without writing
// depth. Each chunk draws the coarsest level whose error projects to at most kMaxErrorPx pixels
// in the view that sees it largest, so both eyes draw the same triangles.

#include "render/RenderPass.h"

namespace pcvr::render::detail {

class MeshPass final : public RenderPass {
  public:
    std::string_view name() const override { return "meshes"; }
    Status setup() override;
    void execute(FrameContext& frame) override;

    /** The screen error a chunk's level may have, pixels. */
    static constexpr double kMaxErrorPx = 1.0;

  private:
    gl::Program mProgram;
    std::vector<std::vector<std::uint8_t>> mLevels;  ///< per mesh, per chunk: this frame's level
};

}  // namespace pcvr::render::detail
