#pragma once
// "points" as the compute rasterizer (RenderMethod::Compute): every view of the frame in one
// dispatch per cloud or node, atomic depth into a storage buffer of every view's pixels, then
// the winners' colours as RGBA8 words into a second buffer (high quality: blended there, then
// resolved into each view's colour texture), and both buffers' words copied into each view's
// own textures as they are, so that the post effects and the hidden-area mask see what
// GL_POINTS would have left there (and no "resolve" pass is needed). Its parts are timed as
// "points.init" (the buffers cleared, or the depth copied from the depth texture under a
// hidden-area mask), "points.depth", "points.colour" or "points.blend", and "points.resolve"
// (high quality's means, the copies).

#include "render/RenderPass.h"

#include <cstdint>
#include <vector>

namespace pcvr::render::detail {

class ComputePointPass final : public RenderPass {
  public:
    explicit ComputePointPass(const RenderSettings& settings) : mSettings(settings) {}
    std::string_view name() const override { return "points"; }
    /** Builds the programs; Error (with the info log) when the driver cannot. */
    Status setup() override;
    /** Draws frame.clouds, then frame.nodes from frame.pool, into frame.targets; needs every valid
     *  view's draw rectangle to be its whole target (no MSAA, no double-wide target). */
    void execute(FrameContext& frame) override;
    /** The per-pixel depth and colour storage buffers, bytes. */
    std::size_t targetBytes() const override {
        return mDepthBytes + mColorBytes + mBatchBytes + mListBytes + mArgBytes;
    }

    /** Views projected by one dispatch; more views take more dispatches. */
    static constexpr int kMaxViews = 4;
    /** Points one workgroup draws, one per invocation: a batch (the second pass skips
     *  batches of which no point can win). */
    static constexpr std::uint32_t kGroupPoints = 128;
    /** High quality: points within this relative distance of a pixel's nearest are blended. */
    static constexpr float kBlendEpsilon = 0.01f;

  private:
    /** One cloud or node: points [first, first + count) of buffer (bufferPoints long). */
    struct DrawCall {
        GLuint buffer = 0;
        std::uint64_t bufferPoints = 0;
        std::uint64_t first = 0;
        std::uint32_t count = 0;
        float sizeM = 0.0f;
        float mvp[kMaxViews][16] = {};
        std::int32_t sizeNode = -1;  ///< adaptive sizes: the draw's SizeTree entry
        float nodeToTree[3] = {0.0f, 0.0f, 0.0f};
    };
    /** One dispatch: points [first, first + count) of call's buffer range [rangeFirst,
     *  rangeFirst + rangePoints), as groups batches from batch on. */
    struct Dispatch {
        std::uint32_t call = 0;
        std::uint64_t rangeFirst = 0;
        std::uint64_t rangePoints = 0;
        std::uint32_t first = 0;
        std::uint32_t count = 0;
        std::uint32_t batch = 0;
        std::uint32_t groups = 0;
    };
    /** mDispatches and mBatchCount for mCalls. */
    void plan();
    /** Runs one scatter program over every dispatch: the depth pass over all its batches, the
     *  second (colour or accumulate; listed) over those the depth pass listed. */
    void scatter(const gl::Program& program, bool listed);

    RenderSettings mSettings;
    /** Per view count (1 to kMaxViews), the scatter's first pass (nearest depth per pixel) and
     *  its second (the winner's colour, or the blend in high quality). */
    gl::Program mDepthPass[kMaxViews];
    gl::Program mColorPass[kMaxViews];
    gl::Program mResolve;  ///< high quality only
    gl::Buffer mDepth;
    gl::Buffer mColor;    ///< basic: RGBA8 words; high quality: r, g, b sums and counts
    gl::Buffer mBatches;  ///< one word per batch: the depth pass listed it
    gl::Buffer mList;     ///< per dispatch from its first batch: the batches listed
    gl::Buffer mArgs;     ///< per dispatch: the second pass's workgroup counts (x, 1, 1)
    std::vector<std::uint32_t> mArgWords;
    std::size_t mListBytes = 0;
    std::size_t mArgBytes = 0;
    std::size_t mDepthBytes = 0;
    std::size_t mColorBytes = 0;
    std::size_t mBatchBytes = 0;
    std::vector<DrawCall> mCalls;
    std::vector<Dispatch> mDispatches;
    std::uint32_t mBatchCount = 0;
    std::uint64_t mMaxRangePoints = 0;  ///< points one storage-buffer binding may hold
    std::uint64_t mAlignPoints = 1;     ///< binding offsets are multiples of this, points
    GLint mMaxGroups = 65535;
};

}  // namespace pcvr::render::detail
