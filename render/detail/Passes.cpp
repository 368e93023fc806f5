#include "render/detail/Passes.h"

#include "render/Layers.h"
#include "render/Lens.h"
#include "render/detail/PointPacking.h"

#include <algorithm>
#include <array>
#include <glm/gtc/type_ptr.hpp>
#include <set>
#include <string>

namespace pcvr::render {

namespace detail {
namespace {

void setViewport(const DrawTarget& d) {
    glViewport(d.x, d.y, d.width, d.height);
}

/** The world-to-clip matrix as a float pipeline has it: view (with the eye's world position
 *  in its translation) and projection each in float, multiplied in float. */
glm::mat4 worldToClipFloat(const View& view) {
    const glm::dquat toEye = glm::normalize(glm::conjugate(view.eyeInWorld.orientation));
    glm::dmat4 worldToEye = glm::mat4_cast(toEye);
    worldToEye[3] = glm::dvec4(toEye * -view.eyeInWorld.position, 1.0);
    return glm::mat4(reverseZProjection(view.fov, view.nearM)) * glm::mat4(worldToEye);
}

/** A full-screen triangle's program with fragment shader frag (and defines), and the empty
 *  vertex array it draws with (the triangle comes from gl_VertexID). */
Status setupFullscreen(const char* frag, gl::Program& program, gl::VertexArray& vertexArray,
                       const gl::ShaderDefines& defines = {}) {
    auto built = gl::Program::fromEmbedded(
        {{GL_VERTEX_SHADER, "fullscreen.vert"}, {GL_FRAGMENT_SHADER, frag}}, defines);
    if (!built) return built.error();
    program = std::move(built).value();
    vertexArray = gl::VertexArray::create();
    return Ok{};
}

/** points.vert's uFocusOnly: 0 every shown point, 1 the focus layers', 2 the context layers'. */
constexpr GLint kFocusOnlyLocation = 22;

/** Pixels per unit of view-space tangent, vertically. */
float pixelsPerTan(const View& view) {
    const double h = view.fov.up - view.fov.down;
    return h > 0.0 ? static_cast<float>(view.height / h) : 1.0f;
}

}  // namespace

FramebufferSlots framebufferSlots(const FrameContext& frame) {
    FramebufferSlots slots;
    slots.slotOf.assign(frame.draw.size(), FramebufferSlots::npos);
    for (std::size_t v = 0; v < frame.draw.size(); ++v) {
        const DrawTarget& d = frame.draw[v];
        if (!d.valid()) continue;
        const auto known =
            std::find(slots.framebuffers.begin(), slots.framebuffers.end(), d.framebuffer);
        const std::size_t slot = static_cast<std::size_t>(known - slots.framebuffers.begin());
        if (known == slots.framebuffers.end()) {
            slots.framebuffers.push_back(d.framebuffer);
            slots.extent.emplace_back(0, 0);
        }
        const int width = frame.singlePass ? 2 * d.width : d.x + d.width;
        slots.extent[slot] = glm::max(slots.extent[slot], glm::ivec2(width, d.y + d.height));
        slots.slotOf[v] = slot;
    }
    return slots;
}

Status LensPass::setup() {
    return setupFullscreen("lens.frag", mProgram, mVertexArray);
}

std::size_t LensPass::targetBytes() const {
    std::size_t bytes = 0;
    for (const Target& t : mTargets)  // RG32F
        bytes += std::size_t{8} * static_cast<std::size_t>(t.width) * t.height;
    return bytes;
}

void LensPass::execute(FrameContext& frame) {
    // As the focus targets: every slot shaped first, so no view's name goes stale.
    const FramebufferSlots slots = framebufferSlots(frame);
    mTargets.resize(slots.framebuffers.size());
    const float none[4] = {-1.0f, 2.0f, 0.0f, 0.0f};
    for (std::size_t slot = 0; slot < mTargets.size(); ++slot) {
        Target& t = mTargets[slot];
        const glm::ivec2 size = slots.extent[slot];
        if (t.width != size.x || t.height != size.y) {
            t.width = size.x;
            t.height = size.y;
            t.range = gl::Texture::create2D(GL_RG32F, size.x, size.y);
            t.framebuffer = gl::Framebuffer::create();
            t.framebuffer.attach(GL_COLOR_ATTACHMENT0, t.range);
            t.framebuffer.drawBuffers({GL_COLOR_ATTACHMENT0});
        }
        glClearNamedFramebufferfv(t.framebuffer.id(), GL_COLOR, 0, none);
    }
    mOfView.assign(frame.draw.size(), 0);
    for (std::size_t v = 0; v < frame.draw.size(); ++v)
        if (slots.slotOf[v] != FramebufferSlots::npos)
            mOfView[v] = mTargets[slots.slotOf[v]].range.id();
    frame.lensRange = mOfView;
    if (!frame.lens) return;
    constexpr GLint kRectLocation = 0;
    constexpr GLint kFovLocation = 1;
    constexpr GLint kNearLocation = 2;
    constexpr GLint kShapeLocation = 3;
    constexpr GLint kCentreLocation = 4;
    constexpr GLint kEyeToBoxLocation = 5;
    constexpr GLint kRadiusLocation = 8;
    const GLuint program = mProgram.id();
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    mProgram.use();
    mVertexArray.bind();
    for (std::size_t v = 0; v < frame.draw.size() && v < frame.views.size(); ++v) {
        const DrawTarget& d = frame.draw[v];
        if (slots.slotOf[v] == FramebufferSlots::npos) continue;
        const View& view = frame.views[v];
        const EyeLens lens = eyeLens(*frame.lens, view);
        mTargets[slots.slotOf[v]].framebuffer.bind();
        setViewport(d);
        glProgramUniform4f(program, kRectLocation, static_cast<float>(d.x), static_cast<float>(d.y),
                           static_cast<float>(d.width), static_cast<float>(d.height));
        glProgramUniform4f(program, kFovLocation, static_cast<float>(view.fov.left),
                           static_cast<float>(view.fov.right), static_cast<float>(view.fov.down),
                           static_cast<float>(view.fov.up));
        glProgramUniform1f(program, kNearLocation, static_cast<float>(view.nearM));
        glProgramUniform1i(program, kShapeLocation, static_cast<GLint>(lens.shape));
        glProgramUniform3fv(program, kCentreLocation, 1, glm::value_ptr(lens.centre));
        glProgramUniformMatrix3fv(program, kEyeToBoxLocation, 1, GL_FALSE,
                                  glm::value_ptr(lens.eyeToBox));
        glProgramUniform1f(program, kRadiusLocation, lens.radiusM);
        glDrawArrays(GL_TRIANGLES, 0, 3);
    }
    glDepthMask(GL_TRUE);
    glBindVertexArray(0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

void ClearPass::execute(FrameContext& frame) {
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    glDepthMask(GL_TRUE);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glDisable(GL_SCISSOR_TEST);
    // The background's RGBA8 bytes, rounded here rather than by the driver, so that every driver
    // clears to the word the compute rasterizer takes for "no point" (constantColor).
    const std::array<std::uint8_t, 4> bytes = constantColor(frame.settings.background);
    const glm::vec4 background = glm::vec4(bytes[0], bytes[1], bytes[2], bytes[3]) / 255.0f;
    const float farDepth = 0.0f;
    std::set<GLuint> cleared;  // a double-wide target is shared by both views
    for (const DrawTarget& d : frame.draw) {
        if (!d.valid() || !cleared.insert(d.framebuffer->id()).second) continue;
        glClearNamedFramebufferfv(d.framebuffer->id(), GL_COLOR, 0, glm::value_ptr(background));
        glClearNamedFramebufferfv(d.framebuffer->id(), GL_DEPTH, 0, &farDepth);
    }
}

Status HiddenAreaPass::setup() {
    auto program = gl::Program::fromEmbedded(
        {{GL_VERTEX_SHADER, "hidden_area.vert"}, {GL_FRAGMENT_SHADER, "hidden_area.frag"}});
    if (!program) return program.error();
    mProgram = std::move(program).value();
    mVertexArray = gl::VertexArray::create();
    return Ok{};
}

void HiddenAreaPass::execute(FrameContext& frame) {
    // One buffer for every view's triangles, grown when a mask grows (masks rarely change).
    std::vector<glm::vec2> vertices;
    std::vector<std::pair<GLint, GLsizei>> ranges(frame.draw.size(), {0, 0});
    for (std::size_t v = 0; v < frame.draw.size() && v < frame.hiddenArea.size(); ++v) {
        const std::span<const glm::vec2> mesh = frame.hiddenArea[v];
        ranges[v] = {static_cast<GLint>(vertices.size()),
                     static_cast<GLsizei>(mesh.size() / 3 * 3)};
        vertices.insert(vertices.end(), mesh.begin(), mesh.begin() + ranges[v].second);
    }
    if (vertices.empty()) return;
    if (vertices.size() > mCapacity) {
        mCapacity = std::max<std::size_t>(vertices.size(), 2 * mCapacity);
        mBuffer =
            gl::Buffer::create(mCapacity * sizeof(glm::vec2), nullptr, GL_DYNAMIC_STORAGE_BIT);
        mVertexArray.bindBuffer(0, mBuffer, 0, sizeof(glm::vec2));
        mVertexArray.attribute(0, 0, 2, GL_FLOAT, false, 0);
    }
    mBuffer.update(0, vertices.size() * sizeof(glm::vec2), vertices.data());
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_ALWAYS);
    glDepthMask(GL_TRUE);
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glDisable(GL_CULL_FACE);
    mProgram.use();
    mVertexArray.bind();
    for (std::size_t v = 0; v < frame.draw.size(); ++v) {
        const DrawTarget& d = frame.draw[v];
        if (!d.valid() || ranges[v].second == 0) continue;
        d.framebuffer->bind();
        setViewport(d);
        glDrawArrays(GL_TRIANGLES, ranges[v].first, ranges[v].second);
    }
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glBindVertexArray(0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

std::string_view PointPass::name() const {
    if (!mFocusPass) return "points";
    return nameOf(mSettings.focus.technique);
}

std::size_t PointPass::targetBytes() const {
    std::size_t bytes = 0;
    for (const std::vector<ViewTarget>* targets : {&mFocus, &mContext})
        for (const ViewTarget& t : *targets)  // RGBA8 and 32-bit float depth, per sample
            bytes += std::size_t{8} * static_cast<std::size_t>(t.width) * t.height *
                     static_cast<std::size_t>(std::max(1, mSettings.msaa));
    return bytes;
}

void PointPass::setLayerUniforms(const RenderSettings& frameSettings) {
    constexpr GLint kVisibleLocation = 20;
    constexpr GLint kRolesLocation = 21;
    constexpr GLint kScenePrimitiveLocation = 23;
    constexpr GLint kLayerPrimitiveLocation = 25;  // kMaxLayers
    constexpr GLint kLayerSizeLocation = 41;       // kMaxLayers
    constexpr GLint kBlendLocation = 57;
    constexpr GLint kHaloLocation = 58;
    const GLuint program = mProgram.id();
    const auto primitiveIndex = [](Primitive p) {
        return p == Primitive::Square ? 0 : (p == Primitive::Round ? 1 : 2);
    };
    GLuint visible = 0, roles = 0;
    GLint primitives[kMaxLayers];
    glm::vec3 sizes[kMaxLayers];
    for (std::size_t l = 0; l < kMaxLayers; ++l) {
        primitives[l] = -1;
        sizes[l] = glm::vec3(-1.0f, 0.0f, 0.0f);
        if (l >= mSettings.layers.size()) continue;
        const LayerSettings& own = mSettings.layers[l];
        // Visibility and priority as the renderer has them now (StereoRenderer::setLayer).
        const LayerSettings& now = l < frameSettings.layers.size() ? frameSettings.layers[l] : own;
        if (now.visible) visible |= 1u << l;
        if (now.priority == LayerPriority::Context) roles |= 1u << l;
        if (now.priority == LayerPriority::Focus) roles |= 1u << (16 + l);
        if (own.primitive) primitives[l] = primitiveIndex(*own.primitive);
        if (own.pointSize) {
            const PointSize& p = *own.pointSize;
            sizes[l] = p.mode == SizeMode::Fixed        ? glm::vec3(0.0f, p.px, 0.0f)
                       : p.mode == SizeMode::Attenuated ? glm::vec3(1.0f, 0.0f, p.sizeM)
                                                        : glm::vec3(2.0f, 0.0f, p.scale);
        }
    }
    glProgramUniform1ui(program, kVisibleLocation, visible);
    glProgramUniform1ui(program, kRolesLocation, roles);
    glProgramUniform1i(program, kFocusOnlyLocation, mFocusPass ? 1 : 0);
    glProgramUniform1i(program, kScenePrimitiveLocation, primitiveIndex(mSettings.primitive));
    glProgramUniform1iv(program, kLayerPrimitiveLocation, kMaxLayers, primitives);
    glProgramUniform3fv(program, kLayerSizeLocation, kMaxLayers, glm::value_ptr(sizes[0]));
    if (!mFocusPass && mSettings.focus.technique == FocusTechnique::Blend)
        glProgramUniform1f(program, kBlendLocation, static_cast<float>(mSettings.focus.blend));
    if (!mFocusPass && mSettings.focus.technique == FocusTechnique::Halo)
        glProgramUniform1i(program, kHaloLocation, mSettings.focus.haloPx);
}

Status PointPass::setup() {
    gl::ShaderDefines defines;
    const bool layered = !mSettings.layers.empty();
    if (!layered && mSettings.primitive == Primitive::Round) defines.push_back({"ROUND", "1"});
    if (!layered && mSettings.primitive == Primitive::Paraboloid)
        defines.push_back({"PARABOLOID", "1"});
    if (layered) {
        defines.push_back({"LAYERS", "1"});
        bool paraboloid = mSettings.primitive == Primitive::Paraboloid;
        bool discs = mSettings.primitive != Primitive::Square;
        for (const LayerSettings& l : mSettings.layers) {
            paraboloid = paraboloid || l.primitive == Primitive::Paraboloid;
            discs = discs || (l.primitive && *l.primitive != Primitive::Square);
        }
        // Each only where a primitive needs it: a shader that may discard or that writes depth
        // loses early depth tests (on llvmpipe that doubled the points pass).
        if (discs) defines.push_back({"LAYER_DISCS", "1"});
        if (paraboloid) defines.push_back({"LAYER_DEPTH", "1"});
        // Blueprint leaves the occluding context out as mask does; its outline is a pass of
        // its own.
        if (!mFocusPass && (mSettings.focus.technique == FocusTechnique::Mask ||
                            mSettings.focus.technique == FocusTechnique::Blueprint))
            defines.push_back({"FOCUS_MASK", "1"});
        if (!mFocusPass && mSettings.focus.technique == FocusTechnique::Blend)
            defines.push_back({"FOCUS_BLEND", "1"});
        if (!mFocusPass && mSettings.focus.technique == FocusTechnique::Halo)
            defines.push_back({"FOCUS_HALO", "1"});
        // With MSAA the focus targets are multisampled and tested sample by sample.
        if (!mFocusPass && mSettings.focus.technique != FocusTechnique::None && mSettings.msaa >= 2)
            defines.push_back({"FOCUS_SAMPLES", std::to_string(mSettings.msaa)});
    }
    if (mSettings.lens && !mFocusPass) defines.push_back({"LENS", "1"});
    if (mSettings.coordinates == Coordinates::WorldFloat) defines.push_back({"WORLD_FLOAT", "1"});
    if (mSettings.pointSize.mode == SizeMode::Adaptive) defines.push_back({"ADAPTIVE_TREE", "1"});
    Result<gl::Program> program = gl::Program::fromEmbedded(
        {{GL_VERTEX_SHADER, "points.vert"}, {GL_FRAGMENT_SHADER, "points.frag"}}, defines);
    if (!program) return program.error();
    mProgram = std::move(program).value();
    return Ok{};
}

void PointPass::execute(FrameContext& frame) {
    constexpr GLint kMvpLocation = 0;  // two: one per instance in single pass
    constexpr GLint kSizeMLocation = 2;
    constexpr GLint kSizePxLocation = 3;
    constexpr GLint kPixelsPerTanLocation = 4;  // two
    constexpr GLint kNearLocation = 6;
    constexpr GLint kHalfEyeWidthLocation = 7;
    constexpr GLint kSinglePassLocation = 8;
    constexpr GLint kOriginWorldLocation = 9;
    constexpr GLint kWorldToClipLocation = 10;  // two
    constexpr GLint kSizeNodeLocation = 12;
    constexpr GLint kNodeToTreeLocation = 13;
    constexpr GLint kAdaptiveScaleLocation = 14;
    constexpr GLint kNdcToTanLocation = 15;  // two
    constexpr GLint kSpacingLocation = 24;
    const bool layered = !mSettings.layers.empty();
    const bool focusTextures = layered && !mFocusPass &&
                               mSettings.focus.technique != FocusTechnique::None &&
                               frame.focus.size() == frame.draw.size();
    const bool blueprint = mFocusPass && mSettings.focus.technique == FocusTechnique::Blueprint;
    const bool lensTexture =
        mSettings.lens && !mFocusPass && frame.lensRange.size() == frame.draw.size();
    if (mFocusPass) {
        // One target per framebuffer drawn into (a double-wide one serves both eyes), cleared
        // to no focus point (depth 0, the far plane).
        // First the slots and each slot's extent over all its views, then the targets: taking a
        // target's address while mFocus could still grow would leave a dangling pointer, and
        // reshaping a target after its clear would leave it uncleared.
        const FramebufferSlots slots = framebufferSlots(frame);
        const auto make = [&](std::vector<ViewTarget>& targets,
                              std::vector<const ViewTarget*>& ofView) {
            targets.resize(slots.framebuffers.size());
            for (std::size_t slot = 0; slot < targets.size(); ++slot) {
                ViewTarget& t = targets[slot];
                // As many samples as the framebuffer drawn into: each sample of a context
                // fragment is tested against the same sample of the focus.
                shapeTarget(t, slots.extent[slot].x, slots.extent[slot].y, mSettings.msaa);
                const float clearColor[4] = {0.0f, 0.0f, 0.0f, 0.0f};
                const float farDepth = 0.0f;
                glClearNamedFramebufferfv(t.framebuffer.id(), GL_COLOR, 0, clearColor);
                glClearNamedFramebufferfv(t.framebuffer.id(), GL_DEPTH, 0, &farDepth);
            }
            ofView.assign(frame.draw.size(), nullptr);
            for (std::size_t v = 0; v < frame.draw.size(); ++v)
                if (slots.slotOf[v] != FramebufferSlots::npos)
                    ofView[v] = &targets[slots.slotOf[v]];
        };
        make(mFocus, mFocusOfView);
        frame.focus = mFocusOfView;
        if (blueprint) {
            make(mContext, mContextOfView);
            frame.context = mContextOfView;
        }
    }
    const bool adaptive = mSettings.pointSize.mode == SizeMode::Adaptive;
    const bool worldFloat = mSettings.coordinates == Coordinates::WorldFloat;
    const glm::dvec3 shift = mSettings.worldShift;
    const GLuint program = mProgram.id();
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_GREATER);
    glDepthMask(GL_TRUE);
    glEnable(GL_PROGRAM_POINT_SIZE);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    mProgram.use();
    if (layered) setLayerUniforms(frame.settings);
    const PointSize& size = mSettings.pointSize;
    glProgramUniform3f(program, kSizePxLocation, size.px, size.minPx, maxPxOf(size));
    if (adaptive) {
        glProgramUniform1f(program, kAdaptiveScaleLocation, static_cast<float>(size.scale));
        glProgramUniform1i(program, kSizeNodeLocation, -1);
    }

    // Two-pass: one loop per view, each with its own matrices. Single-pass: one loop, both eyes
    // instanced into the double-wide target, both matrices per draw.
    const std::size_t passes = frame.singlePass ? 1 : frame.views.size();
    const GLsizei instances = frame.singlePass ? 2 : 1;
    glProgramUniform1i(program, kSinglePassLocation, frame.singlePass ? 1 : 0);
    if (frame.singlePass) glEnable(GL_CLIP_DISTANCE0);
    // Blueprint's focus pass draws twice: the focus layers' points, then the context layers'.
    for (int round = 0; round < (blueprint ? 2 : 1); ++round)
        for (std::size_t pass = 0; pass < passes; ++pass) {
            const DrawTarget& d = frame.draw[pass];
            if (!d.valid()) continue;
            const std::size_t first = pass;
            const std::size_t count = frame.singlePass ? 2 : 1;
            if (blueprint) glProgramUniform1i(program, kFocusOnlyLocation, round == 0 ? 1 : 2);
            if (mFocusPass)
                (round == 0 ? mFocusOfView : mContextOfView)[pass]->framebuffer.bind();
            else
                d.framebuffer->bind();
            if (focusTextures && frame.focus[pass]) {
                glBindTextureUnit(0, frame.focus[pass]->depth.id());
                glBindTextureUnit(1, frame.focus[pass]->color.id());
            }
            if (lensTexture) glBindTextureUnit(2, frame.lensRange[pass]);
            if (frame.singlePass)
                glViewport(0, 0, 2 * d.width, d.height);
            else
                setViewport(d);
            float perTan[2] = {pixelsPerTan(frame.views[first]),
                               pixelsPerTan(frame.views[first + count - 1])};
            glProgramUniform1fv(program, kPixelsPerTanLocation, 2, perTan);
            if (adaptive) {
                const glm::vec4 toTan[2] = {ndcToTangent(frame.views[first].fov),
                                            ndcToTangent(frame.views[first + count - 1].fov)};
                glProgramUniform4fv(program, kNdcToTanLocation, 2, glm::value_ptr(toTan[0]));
            }
            glProgramUniform1f(program, kNearLocation,
                               static_cast<float>(frame.views[first].nearM));
            glProgramUniform1f(program, kHalfEyeWidthLocation, 0.5f * static_cast<float>(d.width));
            View shifted[2];
            for (std::size_t e = 0; e < count; ++e) {
                shifted[e] = frame.views[first + e];
                shifted[e].eyeInWorld.position += shift;
            }
            if (worldFloat) {
                glm::mat4 worldToClip[2];
                for (std::size_t e = 0; e < count; ++e)
                    worldToClip[e] = worldToClipFloat(shifted[e]);
                glProgramUniformMatrix4fv(program, kWorldToClipLocation,
                                          static_cast<GLsizei>(count), GL_FALSE,
                                          glm::value_ptr(worldToClip[0]));
            }
            const auto setOrigin = [&](const glm::dvec3& unshifted, double spacingM) {
                const glm::dvec3 origin = unshifted + shift;
                if (worldFloat) {
                    glProgramUniform3f(program, kOriginWorldLocation, static_cast<float>(origin.x),
                                       static_cast<float>(origin.y), static_cast<float>(origin.z));
                } else {
                    // The origin is subtracted from each eye in double, so nodes of a store at 1e7
                    // m draw as steadily as clouds near the origin.
                    glm::mat4 mvp[2];
                    for (std::size_t e = 0; e < count; ++e)
                        mvp[e] = cameraRelativeMvp(shifted[e], origin);
                    glProgramUniformMatrix4fv(program, kMvpLocation, static_cast<GLsizei>(count),
                                              GL_FALSE, glm::value_ptr(mvp[0]));
                }
                glProgramUniform1f(program, kSizeMLocation,
                                   worldPointSizeM(mSettings.pointSize, spacingM));
                if (layered)
                    glProgramUniform1f(program, kSpacingLocation, static_cast<float>(spacingM));
            };
            // The focus pass draws points again; the frame's count is the "points" pass's.
            const std::uint64_t countedViews = mFocusPass ? 0 : count;
            for (const GpuCloud* cloud : frame.clouds) {
                if (cloud->pointCount == 0) continue;
                setOrigin(cloud->origin, cloud->spacingM);
                cloud->vertexArray.bind();
                // Huge clouds are drawn in batches by moving the buffer binding, so neither the
                // first index nor the count has to fit a GLint.
                for (std::uint64_t at = 0; at < cloud->pointCount; at += kMaxPointsPerDraw) {
                    const std::uint64_t n = std::min(kMaxPointsPerDraw, cloud->pointCount - at);
                    if (at > 0)
                        glVertexArrayVertexBuffer(cloud->vertexArray.id(), 0, cloud->vertices.id(),
                                                  static_cast<GLintptr>(at * sizeof(PackedPoint)),
                                                  sizeof(PackedPoint));
                    glDrawArraysInstanced(GL_POINTS, 0, static_cast<GLsizei>(n), instances);
                }
                if (cloud->pointCount > kMaxPointsPerDraw)
                    glVertexArrayVertexBuffer(cloud->vertexArray.id(), 0, cloud->vertices.id(), 0,
                                              sizeof(PackedPoint));
                frame.pointsDrawn += cloud->pointCount * countedViews;
            }
            if (frame.pool && !frame.nodes.empty()) {
                const ChunkPool& pool = *frame.pool;
                pool.vertexArray().bind();
                for (const DrawNode& node : frame.nodes) {
                    if (node.points == 0 || node.chunk >= pool.chunkCount() ||
                        node.points > pool.chunkPoints())
                        continue;
                    setOrigin(node.origin, node.spacingM);
                    if (adaptive && frame.sizeTree) {
                        const glm::vec3 toTree(node.origin - frame.sizeTree->origin);
                        glProgramUniform1i(program, kSizeNodeLocation, node.sizeNode);
                        glProgramUniform3f(program, kNodeToTreeLocation, toTree.x, toTree.y,
                                           toTree.z);
                    }
                    // create() keeps chunkCount * chunkPoints below 2^31, so the first vertex fits.
                    glDrawArraysInstanced(GL_POINTS,
                                          static_cast<GLint>(node.chunk * pool.chunkPoints()),
                                          static_cast<GLsizei>(node.points), instances);
                    frame.pointsDrawn += std::uint64_t{node.points} * countedViews;
                }
            }
        }
    glDisable(GL_CLIP_DISTANCE0);
    if (focusTextures) {
        glBindTextureUnit(0, 0);
        glBindTextureUnit(1, 0);
    }
    if (lensTexture) glBindTextureUnit(2, 0);
    glBindVertexArray(0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

Status BlueprintOutlinePass::setup() {
    gl::ShaderDefines defines;
    if (mSamples >= 2) defines.push_back({"SAMPLES", std::to_string(mSamples)});
    return setupFullscreen("blueprint.frag", mProgram, mVertexArray, defines);
}

void BlueprintOutlinePass::execute(FrameContext& frame) {
    if (frame.focus.size() != frame.draw.size() || frame.context.size() != frame.draw.size())
        return;
    constexpr GLint kRectLocation = 0;
    constexpr GLint kWidthLocation = 1;
    constexpr GLint kColorLocation = 2;
    const GLuint program = mProgram.id();
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
    glDisable(GL_BLEND);
    mProgram.use();
    mVertexArray.bind();
    glProgramUniform1i(program, kWidthLocation, mFocus.blueprintPx);
    glProgramUniform3fv(program, kColorLocation, 1, glm::value_ptr(mFocus.blueprintColor));
    for (std::size_t v = 0; v < frame.draw.size(); ++v) {
        const DrawTarget& d = frame.draw[v];
        if (!d.valid() || !frame.focus[v] || !frame.context[v]) continue;
        d.framebuffer->bind();
        setViewport(d);
        glBindTextureUnit(0, frame.focus[v]->depth.id());
        glBindTextureUnit(1, frame.context[v]->depth.id());
        glProgramUniform4i(program, kRectLocation, d.x, d.y, d.width, d.height);
        glDrawArrays(GL_TRIANGLES, 0, 3);
    }
    glBindTextureUnit(0, 0);
    glBindTextureUnit(1, 0);
    glDepthMask(GL_TRUE);
    glBindVertexArray(0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

void ResolvePass::execute(FrameContext& frame) {
    for (std::size_t v = 0; v < frame.draw.size(); ++v) {
        const DrawTarget& d = frame.draw[v];
        const ViewTarget& t = frame.targets[v];
        if (!d.valid() || !t.valid() || d.framebuffer == &t.framebuffer) continue;
        // Depth takes one sample per pixel (GL_NEAREST is the only filter depth allows).
        glBlitNamedFramebuffer(d.framebuffer->id(), t.framebuffer.id(), d.x, d.y, d.x + d.width,
                               d.y + d.height, 0, 0, t.width, t.height,
                               GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT, GL_NEAREST);
    }
}

}  // namespace detail
}  // namespace pcvr::render
