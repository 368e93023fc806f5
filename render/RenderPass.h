#pragma once
// What a render pass is and what it sees of a frame: passes are named objects with setup and
// execute, run in order by the StereoRenderer, each in a debug group and timed under its name.

#include "core/Math.h"
#include "render/ChunkPool.h"
#include "render/gl/Gl.h"

#include <cstdint>
#include <span>
#include <string_view>

namespace pcvr::render {

/** Renderer-wide settings. */
struct RenderSettings {
    float pointSizePx = 2.0f;    ///< GL_POINTS size in pixels (> 0)
    glm::vec3 background{0.0f};  ///< clear colour, linear 0..1
    /** When true, render() waits for this frame's GPU timer results (replay, benchmarks); when
     *  false it reports the newest frame whose results have arrived, without stalling. */
    bool syncGpuTimes = false;
};

/** One view's off-screen target: RGBA8 colour and 32-bit float depth (reverse-Z). */
struct ViewTarget {
    int width = 0;
    int height = 0;
    gl::Texture color;
    gl::Texture depth;
    gl::Framebuffer framebuffer;
    /** False for a view that was skipped (non-positive or too large size). */
    bool valid() const { return width > 0 && height > 0; }
};

/** A cloud on the GPU: pointCount vertices of PackedPoint (float offsets from origin, RGBA8). */
struct GpuCloud {
    glm::dvec3 origin{0.0};  ///< world position (metres) that offsets are relative to
    std::uint64_t pointCount = 0;
    gl::Buffer vertices;
    gl::VertexArray vertexArray;
};

/** Everything a pass may read or draw into during one frame. */
struct FrameContext {
    std::span<const View> views;
    std::span<ViewTarget> targets;  ///< one per view, same order
    std::span<const GpuCloud* const> clouds;
    const RenderSettings& settings;
    std::uint64_t pointsDrawn = 0;  ///< passes that draw points add to it
    /** Store nodes resident in pool to draw after the clouds, front to back; none without a
     *  pool. */
    const ChunkPool* pool = nullptr;
    std::span<const DrawNode> nodes;
};

/** A named step of a frame. setup() runs once, before the first execute(), with the context
 *  current; execute() records GL commands for every view of the frame. */
class RenderPass {
  public:
    virtual ~RenderPass() = default;
    /** Labels the pass's debug group and its timer row; stable for the pass's life. */
    virtual std::string_view name() const = 0;
    /** Allocates what the pass needs (programs, buffers); Error when that fails. */
    virtual Status setup() = 0;
    virtual void execute(FrameContext& frame) = 0;
};

/** The camera-relative model-view-projection of a cloud with the given origin as seen by view:
 *  (origin - eye position) is formed in double, rotated by the inverse eye orientation, and only
 *  the product with the reverse-Z projection is cast to float. */
glm::mat4 cameraRelativeMvp(const View& view, const glm::dvec3& origin);

}  // namespace pcvr::render
