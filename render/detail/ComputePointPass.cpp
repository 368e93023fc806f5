#include "render/detail/ComputePointPass.h"

#include "render/detail/PointPacking.h"

#include <algorithm>
#include <cassert>
#include <cstring>
#include <glm/gtc/type_ptr.hpp>
#include <string>

namespace pcvr::render::detail {
namespace {

constexpr GLuint kPointsBinding = 0;
constexpr GLuint kBatchesBinding = 1;
constexpr GLuint kDrawsBinding = 2;
constexpr GLuint kDepthBinding = 3;
constexpr GLuint kColorBinding = 4;

// compute_points.comp's uniforms.
constexpr GLint kBatchBaseLocation = 0;
constexpr GLint kPassLocation = 1;
constexpr GLint kViewCountLocation = 2;
constexpr GLint kSizePxLocation = 3;
constexpr GLint kViewLocation = 8;
constexpr GLint kPixelsPerTanLocation = 16;
constexpr GLint kNearLocation = 24;
// compute_init.comp's and compute_resolve.frag's.
constexpr GLint kInitViewLocation = 0;
constexpr GLint kInitColorWordsLocation = 1;
constexpr GLint kResolveViewLocation = 0;

constexpr int kDepthPass = 0;
constexpr int kColorPass = 1;
constexpr int kAccumulatePass = 2;

/** One draw as the scatter shader reads it (std430). */
struct DrawEntry {
    float mvp[ComputePointPass::kMaxViews][16];
    float sizeM[4];
};
static_assert(sizeof(DrawEntry) == 16 * 4 * ComputePointPass::kMaxViews + 16);

float pixelsPerTan(const View& view) {
    const double h = view.fov.up - view.fov.down;
    return h > 0.0 ? static_cast<float>(view.height / h) : 1.0f;
}

}  // namespace

Status ComputePointPass::setup() {
    gl::ShaderDefines defines{{"MAX_VIEWS", std::to_string(kMaxViews)},
                              {"BLEND_EPSILON", std::to_string(kBlendEpsilon)}};
    if (mSettings.primitive == Primitive::Round) defines.push_back({"ROUND", "1"});
    if (mSettings.primitive == Primitive::Paraboloid) defines.push_back({"PARABOLOID", "1"});
    auto scatter = gl::Program::fromEmbedded({{GL_COMPUTE_SHADER, "compute_points.comp"}}, defines);
    if (!scatter) return scatter.error();
    mScatter = std::move(scatter).value();
    auto init = gl::Program::fromEmbedded({{GL_COMPUTE_SHADER, "compute_init.comp"}});
    if (!init) return init.error();
    mInit = std::move(init).value();
    gl::ShaderDefines resolveDefines;
    if (mSettings.computeQuality == ComputeQuality::High)
        resolveDefines.push_back({"HIGH_QUALITY", "1"});
    auto resolve = gl::Program::fromEmbedded(
        {{GL_VERTEX_SHADER, "fullscreen.vert"}, {GL_FRAGMENT_SHADER, "compute_resolve.frag"}},
        resolveDefines);
    if (!resolve) return resolve.error();
    mResolve = std::move(resolve).value();
    mEmpty = gl::VertexArray::create();

    GLint maxBlock = 0, align = 1;
    glGetIntegerv(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &maxBlock);
    glGetIntegerv(GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT, &align);
    glGetIntegeri_v(GL_MAX_COMPUTE_WORK_GROUP_COUNT, 0, &mMaxGroups);
    mAlignPoints =
        std::max<std::uint64_t>(1, static_cast<std::uint64_t>(align) / sizeof(PackedPoint));
    // A binding starts up to mAlignPoints - 1 points before its first batch.
    mMaxRangePoints = static_cast<std::uint64_t>(maxBlock) / sizeof(PackedPoint);
    if (mMaxRangePoints < kBatchPoints + mAlignPoints || mMaxGroups < 1)
        return Error{ErrorKind::MissingRuntime, "OpenGL", "compute",
                     "shader storage blocks of " + std::to_string(maxBlock) +
                         " bytes are too small for the compute rasterizer"};
    return Ok{};
}

float ComputePointPass::sizeM(double spacingM) const {
    switch (mSettings.pointSize.mode) {
        case SizeMode::Fixed:
            return 0.0f;
        case SizeMode::Attenuated:
            return static_cast<float>(mSettings.pointSize.sizeM);
        case SizeMode::Adaptive:
            return spacingM > 0.0 ? static_cast<float>(mSettings.pointSize.scale * spacingM) : 0.0f;
    }
    return 0.0f;
}

void ComputePointPass::upload(gl::Buffer& buffer, const void* data, std::size_t bytes) {
    if (bytes == 0) return;
    if (buffer.size() < bytes)
        buffer =
            gl::Buffer::create(std::max(bytes, 2 * buffer.size()), nullptr, GL_DYNAMIC_STORAGE_BIT);
    buffer.update(0, bytes, data);
}

void ComputePointPass::addPoints(GLuint buffer, std::uint64_t bufferPoints, std::uint64_t first,
                                 std::uint64_t count, std::uint32_t draw) {
    for (std::uint64_t at = first; at < first + count; at += kBatchPoints) {
        const std::uint32_t n =
            static_cast<std::uint32_t>(std::min<std::uint64_t>(kBatchPoints, first + count - at));
        Window* w = mWindows.empty() ? nullptr : &mWindows.back();
        // A new binding when the buffer changes or the batch would end past what one binding
        // may hold (clouds larger than GL_MAX_SHADER_STORAGE_BLOCK_SIZE).
        if (!w || w->buffer != buffer || at < w->firstPoint ||
            at + n - w->firstPoint > mMaxRangePoints) {
            Window next;
            next.buffer = buffer;
            next.firstPoint = at / mAlignPoints * mAlignPoints;
            next.points = std::min(mMaxRangePoints, bufferPoints - next.firstPoint);
            next.firstBatch = static_cast<std::uint32_t>(mBatches.size());
            mWindows.push_back(next);
            w = &mWindows.back();
        }
        mBatches.push_back(Batch{draw, static_cast<std::uint32_t>(at - w->firstPoint), n, 0});
        ++w->batches;
    }
}

void ComputePointPass::scatter(int pass) {
    glProgramUniform1i(mScatter.id(), kPassLocation, pass);
    for (const Window& w : mWindows) {
        glBindBufferRange(GL_SHADER_STORAGE_BUFFER, kPointsBinding, w.buffer,
                          static_cast<GLintptr>(w.firstPoint * sizeof(PackedPoint)),
                          static_cast<GLsizeiptr>(w.points * sizeof(PackedPoint)));
        for (std::uint32_t done = 0; done < w.batches;) {
            const std::uint32_t groups =
                std::min<std::uint32_t>(w.batches - done, static_cast<std::uint32_t>(mMaxGroups));
            glProgramUniform1ui(mScatter.id(), kBatchBaseLocation, w.firstBatch + done);
            glDispatchCompute(groups, 1, 1);
            done += groups;
        }
    }
}

void ComputePointPass::execute(FrameContext& frame) {
    const bool high = mSettings.computeQuality == ComputeQuality::High;
    const std::size_t colorWords = high ? 4 : 1;

    // The views this pass draws, each with its pixels at an offset of the shared buffers.
    std::vector<std::size_t> views;
    std::vector<std::uint32_t> base;
    std::uint64_t pixels = 0;
    for (std::size_t v = 0; v < frame.views.size(); ++v) {
        if (!frame.draw[v].valid() || !frame.targets[v].valid()) continue;
        assert(frame.draw[v].framebuffer == &frame.targets[v].framebuffer);
        views.push_back(v);
        base.push_back(static_cast<std::uint32_t>(pixels));
        pixels += static_cast<std::uint64_t>(frame.targets[v].width) * frame.targets[v].height;
    }
    if (views.empty()) return;
    const std::size_t depthBytes = pixels * sizeof(std::uint32_t);
    if (mDepthBytes < depthBytes) {
        mDepth = gl::Buffer::create(depthBytes, nullptr);
        mDepthBytes = depthBytes;
    }
    if (mColorBytes < depthBytes * colorWords) {
        mColor = gl::Buffer::create(depthBytes * colorWords, nullptr);
        mColorBytes = depthBytes * colorWords;
    }
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kDepthBinding, mDepth.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kColorBinding, mColor.id());

    // Each pixel starts at the depth the earlier passes left (background, hidden-area mask).
    mInit.use();
    glProgramUniform1ui(mInit.id(), kInitColorWordsLocation, static_cast<GLuint>(colorWords));
    for (std::size_t i = 0; i < views.size(); ++i) {
        const ViewTarget& t = frame.targets[views[i]];
        glBindTextureUnit(0, t.depth.id());
        glProgramUniform3ui(mInit.id(), kInitViewLocation, t.width, t.height, base[i]);
        glDispatchCompute((t.width + 15) / 16, (t.height + 7) / 8, 1);
    }
    glBindTextureUnit(0, 0);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);

    mScatter.use();
    const PointSize& size = mSettings.pointSize;
    glProgramUniform3f(mScatter.id(), kSizePxLocation, size.px, size.minPx, size.maxPx);
    std::vector<DrawEntry> draws;
    for (std::size_t group = 0; group < views.size(); group += kMaxViews) {
        const std::size_t count = std::min<std::size_t>(kMaxViews, views.size() - group);
        GLuint viewInfo[kMaxViews * 3] = {};
        float perTan[kMaxViews] = {};
        float nearM[kMaxViews] = {};
        for (std::size_t e = 0; e < count; ++e) {
            const std::size_t v = views[group + e];
            viewInfo[3 * e] = static_cast<GLuint>(frame.targets[v].width);
            viewInfo[3 * e + 1] = static_cast<GLuint>(frame.targets[v].height);
            viewInfo[3 * e + 2] = base[group + e];
            perTan[e] = pixelsPerTan(frame.views[v]);
            nearM[e] = static_cast<float>(frame.views[v].nearM);
        }
        glProgramUniform1i(mScatter.id(), kViewCountLocation, static_cast<GLint>(count));
        glProgramUniform3uiv(mScatter.id(), kViewLocation, kMaxViews, viewInfo);
        glProgramUniform1fv(mScatter.id(), kPixelsPerTanLocation, kMaxViews, perTan);
        glProgramUniform1fv(mScatter.id(), kNearLocation, kMaxViews, nearM);

        draws.clear();
        mBatches.clear();
        mWindows.clear();
        const auto addDraw = [&](const glm::dvec3& origin, double spacingM) {
            DrawEntry entry{};
            // The origin is subtracted from each eye in double (cameraRelativeMvp), so points
            // at 1e7 m project as steadily as points near the origin.
            for (std::size_t e = 0; e < count; ++e) {
                const glm::mat4 mvp = cameraRelativeMvp(frame.views[views[group + e]], origin);
                std::memcpy(entry.mvp[e], glm::value_ptr(mvp), sizeof entry.mvp[e]);
            }
            entry.sizeM[0] = sizeM(spacingM);
            draws.push_back(entry);
            return static_cast<std::uint32_t>(draws.size() - 1);
        };
        for (const GpuCloud* cloud : frame.clouds) {
            if (cloud->pointCount == 0) continue;
            addPoints(cloud->vertices.id(), cloud->pointCount, 0, cloud->pointCount,
                      addDraw(cloud->origin, cloud->spacingM));
            frame.pointsDrawn += cloud->pointCount * count;
        }
        if (frame.pool) {
            const ChunkPool& pool = *frame.pool;
            const std::uint64_t poolPoints = std::uint64_t{pool.chunkPoints()} * pool.chunkCount();
            for (const DrawNode& node : frame.nodes) {
                if (node.points == 0 || node.chunk >= pool.chunkCount() ||
                    node.points > pool.chunkPoints())
                    continue;
                addPoints(pool.buffer().id(), poolPoints,
                          std::uint64_t{node.chunk} * pool.chunkPoints(), node.points,
                          addDraw(node.origin, node.spacingM));
                frame.pointsDrawn += std::uint64_t{node.points} * count;
            }
        }
        if (mBatches.empty()) continue;
        upload(mBatchBuffer, mBatches.data(), mBatches.size() * sizeof(Batch));
        upload(mDrawBuffer, draws.data(), draws.size() * sizeof(DrawEntry));
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kBatchesBinding, mBatchBuffer.id());
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kDrawsBinding, mDrawBuffer.id());
        scatter(kDepthPass);
        // The colour pass reads every view's final depth: all of this group's points, and
        // nothing of a later group (whose views are other pixels).
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
        scatter(high ? kAccumulatePass : kColorPass);
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    }

    // Winners into each view's own target, depth test passing always: the storage buffers
    // already hold the nearest point against what the target held.
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_ALWAYS);
    glDepthMask(GL_TRUE);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    mResolve.use();
    mEmpty.bind();
    for (std::size_t i = 0; i < views.size(); ++i) {
        const ViewTarget& t = frame.targets[views[i]];
        t.framebuffer.bind();
        glViewport(0, 0, t.width, t.height);
        glProgramUniform3ui(mResolve.id(), kResolveViewLocation, t.width, t.height, base[i]);
        glDrawArrays(GL_TRIANGLES, 0, 3);
    }
    glDepthFunc(GL_GREATER);
    glBindVertexArray(0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

}  // namespace pcvr::render::detail
