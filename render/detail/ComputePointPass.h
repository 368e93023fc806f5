#pragma once
// "points" as the compute rasterizer (RenderMethod::Compute): every view of the frame in one
// dispatch per point buffer, atomic depth into per-view storage buffers, then a resolve that writes
// colour and reverse-Z depth into each view's own target, so "resolve"-free frames, the post
// effects and the hidden-area mask see what GL_POINTS would have left there.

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
    std::size_t targetBytes() const override { return mDepthBytes + mColorBytes; }

    /** Views projected by one dispatch; more views take more dispatches. */
    static constexpr int kMaxViews = 4;
    /** Points one workgroup draws (128 invocations, 8 points each). */
    static constexpr std::uint32_t kBatchPoints = 1024;
    /** High quality: points within this relative distance of a pixel's nearest are blended. */
    static constexpr float kBlendEpsilon = 0.01f;

    /** One batch as the scatter shader reads it (std430). */
    struct Batch {
        std::uint32_t draw = 0;
        std::uint32_t first = 0;  ///< point index within the bound range of the point buffer
        std::uint32_t count = 0;
        std::uint32_t pad = 0;
    };

  private:
    /** A contiguous run of batches that read one bound range of one point buffer. */
    struct Window {
        GLuint buffer = 0;
        std::uint64_t firstPoint = 0;  ///< the range's start in the buffer, points
        std::uint64_t points = 0;      ///< the range's length, points
        std::uint32_t firstBatch = 0;
        std::uint32_t batches = 0;
    };
    /** Appends batches for points [first, first + count) of buffer (bufferPoints long), drawn with
     *  draw, to mBatches and mWindows. */
    void addPoints(GLuint buffer, std::uint64_t bufferPoints, std::uint64_t first,
                   std::uint64_t count, std::uint32_t draw);
    /** Runs the scatter pass over every window. */
    void scatter(int pass);
    /** Grows buffer (GL_DYNAMIC_STORAGE_BIT) to hold bytes and writes data into it. */
    static void upload(gl::Buffer& buffer, const void* data, std::size_t bytes);
    float sizeM(double spacingM) const;

    RenderSettings mSettings;
    gl::Program mScatter;
    gl::Program mInit;
    gl::Program mResolve;
    gl::VertexArray mEmpty;  ///< the resolve's fullscreen triangle has no attributes
    gl::Buffer mDepth;
    gl::Buffer mColor;
    std::size_t mDepthBytes = 0;
    std::size_t mColorBytes = 0;
    gl::Buffer mBatchBuffer;
    gl::Buffer mDrawBuffer;
    std::vector<Batch> mBatches;
    std::vector<Window> mWindows;
    std::uint64_t mMaxRangePoints = 0;  ///< points one storage-buffer binding may hold
    std::uint64_t mAlignPoints = 1;     ///< binding offsets are multiples of this, points
    GLint mMaxGroups = 65535;
};

}  // namespace pcvr::render::detail
