#pragma once
// What a render pass is and what it sees of a frame: passes are named objects with setup and
// execute, run in order by the StereoRenderer, each in a debug group and timed under its name.

#include "core/Math.h"
#include "mesh/Model.h"
#include "mesh/Placement.h"
#include "render/AdaptiveSizes.h"
#include "render/ChunkPool.h"
#include "render/GpuTimer.h"
#include "render/RenderSettings.h"
#include "render/gl/Gl.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

namespace pcvr::render {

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

/** (Re)allocates target at width x height: single-sample textures, or samples >= 2 multisample
 *  ones; nothing when it already has that shape. Needs a current GL context. */
void shapeTarget(ViewTarget& target, int width, int height, int samples);

/** Where a view's points are drawn: a rectangle of a framebuffer. It is the view's own target,
 *  or (MSAA, single-pass stereo) an intermediate one that the "resolve" pass copies into it. */
struct DrawTarget {
    const gl::Framebuffer* framebuffer = nullptr;  ///< null for a skipped view
    int x = 0;                                     ///< viewport within the framebuffer, pixels
    int y = 0;
    int width = 0;
    int height = 0;
    bool valid() const { return framebuffer != nullptr; }
};

/** A cloud on the GPU: pointCount vertices of PackedPoint (float offsets from origin, RGBA8). */
struct GpuCloud {
    glm::dvec3 origin{0.0};  ///< world position (metres) that offsets are relative to
    std::uint64_t pointCount = 0;
    /** The adaptive size of a plain cloud, metres: the larger of its points' mean spacing and
     *  their closing spacing (cloud::closingSpacingM, the gap between scan lines). */
    double spacingM = 0.0;
    gl::Buffer vertices;
    gl::VertexArray vertexArray;
};

/** A mesh model on the GPU: its vertices and every level's indices (mesh::Model's, as they
 *  are), one mipmapped RGBA8 texture per model texture, and where it stands. */
struct GpuMesh {
    std::shared_ptr<const mesh::Model> model;  ///< never null
    mesh::Placement placement;
    gl::Buffer vertices;
    gl::Buffer indices;
    gl::VertexArray vertexArray;
    std::vector<gl::Texture> textures;  ///< one per model->textures
};

/** Everything a pass may read or draw into during one frame. */
struct FrameContext {
    std::span<const View> views;
    std::span<ViewTarget> targets;     ///< one per view, same order: what the frame ends in
    std::span<const DrawTarget> draw;  ///< one per view: where points are drawn
    /** One per view shaped like its target when the settings list post effects (empty without):
     *  what an effect writes before the two swap. */
    std::span<ViewTarget> scratch;
    /** Both views draw into one double-wide framebuffer in one instanced pass (views 0 and 1,
     *  equal sizes). */
    bool singlePass = false;
    /** Hidden-area triangles per view (normalised viewport coordinates), empty spans for none. */
    std::span<const std::span<const glm::vec2>> hiddenArea;
    std::span<const GpuCloud* const> clouds;
    const RenderSettings& settings;
    std::uint64_t pointsDrawn = 0;  ///< passes that draw points add to it
    /** The meshes, drawn by "meshes" after the points; empty without. */
    std::span<const GpuMesh* const> meshes;
    std::uint64_t trianglesDrawn = 0;  ///< "meshes" adds the triangles it drew, over all views
    /** The compute rasterizer's batches (of ComputePointPass::kGroupPoints points) and those its
     *  second pass drew, the rest skipped; counted when RenderSettings::syncGpuTimes. */
    std::uint64_t batches = 0;
    std::uint64_t batchesDrawn = 0;
    /** Store nodes resident in pool to draw after the clouds, in the order given; none without a
     *  pool. */
    const ChunkPool* pool = nullptr;
    std::span<const DrawNode> nodes;
    /** Adaptive sizes per point over nodes (DrawNode::sizeNode), bound as storage buffer 9 for
     *  the points pass; null: each node's own spacing. */
    const SizeTree* sizeTree = nullptr;
    /** Focus techniques (RenderSettings::focus): per view, the focus pass's colour and depth
     *  of the focus layers' points, shaped like the view's draw framebuffer; empty before that
     *  pass and without one. */
    std::span<const ViewTarget* const> focus;
    /** Blueprint: per view, the focus pass's depth of the context layers' points, shaped like
     *  focus; empty before that pass and without one. */
    std::span<const ViewTarget* const> context;
    /** The lens drawn this frame (StereoRenderer::setLens); null: none. */
    const Lens* lens = nullptr;
    /** RenderSettings::lens: per view, the GL name of the "lens" pass's RG32F texture of the
     *  depths the lens covers (lens.frag), shaped like the view's draw framebuffer; empty before
     *  that pass and without one. */
    std::span<const GLuint> lensRange;
    /** Times parts of a pass (PartScope) while it executes; null: untimed. */
    GpuTimer* timer = nullptr;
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
    /** Bytes of GPU textures the pass holds itself (intermediate targets); 0 for most. */
    virtual std::size_t targetBytes() const { return 0; }
};

/** The camera-relative model-view-projection of a cloud with the given origin as seen by view:
 *  (origin - eye position) is formed in double, rotated by the inverse eye orientation, and only
 *  the product with the reverse-Z projection is cast to float. */
glm::mat4 cameraRelativeMvp(const View& view, const glm::dvec3& origin);

}  // namespace pcvr::render
