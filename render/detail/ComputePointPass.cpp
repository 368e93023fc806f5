#include "render/detail/ComputePointPass.h"

#include "render/detail/PointPacking.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <glm/gtc/type_ptr.hpp>
#include <string>

namespace pcvr::render::detail {
namespace {

constexpr GLuint kPointsBinding = 0;
constexpr GLuint kDepthBinding = 3;
constexpr GLuint kColorBinding = 4;
constexpr GLuint kBatchesBinding = 5;

// compute_points.comp's uniforms.
constexpr GLint kFirstLocation = 0;
constexpr GLint kSizePxLocation = 3;
constexpr GLint kCountLocation = 4;
constexpr GLint kSizeMLocation = 5;
constexpr GLint kBatchLocation = 6;
constexpr GLint kViewLocation = 8;
constexpr GLint kPixelsPerTanLocation = 16;
constexpr GLint kNearLocation = 24;
constexpr GLint kMvpLocation = 32;
// compute_init.comp's and compute_resolve.frag's.
constexpr GLint kInitViewLocation = 0;
constexpr GLint kInitColorWordsLocation = 1;
constexpr GLint kResolveViewLocation = 0;

// compute_points.comp's PASS.
constexpr int kDepthPass = 0;
constexpr int kColorPass = 1;
constexpr int kAccumulatePass = 2;

float pixelsPerTan(const View& view) {
    const double h = view.fov.up - view.fov.down;
    return h > 0.0 ? static_cast<float>(view.height / h) : 1.0f;
}

}  // namespace

Status ComputePointPass::setup() {
    const bool high = mSettings.computeQuality == ComputeQuality::High;
    gl::ShaderDefines defines{{"MAX_VIEWS", std::to_string(kMaxViews)},
                              {"POINTS_PER_GROUP", std::to_string(kGroupPoints) + "u"},
                              {"BLEND_EPSILON", high ? std::to_string(kBlendEpsilon) : "0.0"}};
    const PointSize& size = mSettings.pointSize;
    if (mSettings.primitive == Primitive::Square && size.mode == SizeMode::Fixed &&
        size.px == std::floor(size.px) && size.px <= 8.0f)
        defines.push_back({"FIXED_PX", std::to_string(static_cast<int>(size.px))});
    if (mSettings.primitive == Primitive::Round) defines.push_back({"ROUND", "1"});
    if (mSettings.primitive == Primitive::Paraboloid) defines.push_back({"PARABOLOID", "1"});
    for (int views = 1; views <= kMaxViews; ++views) {
        for (const int pass : {kDepthPass, high ? kAccumulatePass : kColorPass}) {
            gl::ShaderDefines passDefines = defines;
            passDefines.push_back({"PASS", std::to_string(pass)});
            passDefines.push_back({"VIEWS", std::to_string(views)});
            auto program = gl::Program::fromEmbedded({{GL_COMPUTE_SHADER, "compute_points.comp"}},
                                                     passDefines);
            if (!program) return program.error();
            (pass == kDepthPass ? mDepthPass : mColorPass)[views - 1] = std::move(program).value();
        }
    }
    auto init = gl::Program::fromEmbedded({{GL_COMPUTE_SHADER, "compute_init.comp"}});
    if (!init) return init.error();
    mInit = std::move(init).value();
    gl::ShaderDefines resolveDefines;
    if (high) resolveDefines.push_back({"HIGH_QUALITY", "1"});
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
    // A binding starts up to mAlignPoints - 1 points before its draw's first point.
    mMaxRangePoints = static_cast<std::uint64_t>(maxBlock) / sizeof(PackedPoint);
    if (mMaxRangePoints < kGroupPoints + mAlignPoints || mMaxGroups < 1)
        return Error{ErrorKind::MissingRuntime, "OpenGL", "compute",
                     "shader storage blocks of " + std::to_string(maxBlock) +
                         " bytes are too small for the compute rasterizer"};
    return Ok{};
}

void ComputePointPass::plan() {
    mDispatches.clear();
    std::uint32_t batch = 0;
    GLuint bound = 0;
    std::uint64_t rangeFirst = 0, rangePoints = 0;
    for (std::uint32_t c = 0; c < mCalls.size(); ++c) {
        const DrawCall& call = mCalls[c];
        // Each draw is cut into dispatches of at most mMaxGroups groups, each in a bound range
        // of the buffer no longer than one storage block may be (clouds above 128 MiB on
        // llvmpipe).
        for (std::uint64_t at = call.first; at < call.first + call.count;) {
            if (bound != call.buffer || at < rangeFirst ||
                at + kGroupPoints > rangeFirst + rangePoints) {
                bound = call.buffer;
                rangeFirst = at / mAlignPoints * mAlignPoints;
                rangePoints = std::min(mMaxRangePoints, call.bufferPoints - rangeFirst);
            }
            const std::uint64_t end = std::min({call.first + call.count, rangeFirst + rangePoints,
                                                at + std::uint64_t{kGroupPoints} * mMaxGroups});
            const auto n = static_cast<std::uint32_t>(end - at);
            const std::uint32_t groups = (n + kGroupPoints - 1) / kGroupPoints;
            mDispatches.push_back({c, rangeFirst, rangePoints,
                                   static_cast<std::uint32_t>(at - rangeFirst), n, batch, groups});
            batch += groups;
            at = end;
        }
    }
    mBatchCount = batch;
}

void ComputePointPass::scatter(const gl::Program& scatterProgram) {
    scatterProgram.use();
    const GLuint program = scatterProgram.id();
    GLuint bound = 0;
    std::uint64_t boundFirst = 0, boundPoints = 0;
    std::uint32_t callIndex = ~0u;
    for (const Dispatch& d : mDispatches) {
        const DrawCall& call = mCalls[d.call];
        if (d.call != callIndex) {
            callIndex = d.call;
            glProgramUniformMatrix4fv(program, kMvpLocation, kMaxViews, GL_FALSE, call.mvp[0]);
            glProgramUniform1f(program, kSizeMLocation, call.sizeM);
        }
        if (bound != call.buffer || boundFirst != d.rangeFirst || boundPoints != d.rangePoints) {
            bound = call.buffer;
            boundFirst = d.rangeFirst;
            boundPoints = d.rangePoints;
            glBindBufferRange(GL_SHADER_STORAGE_BUFFER, kPointsBinding, call.buffer,
                              static_cast<GLintptr>(d.rangeFirst * sizeof(PackedPoint)),
                              static_cast<GLsizeiptr>(d.rangePoints * sizeof(PackedPoint)));
        }
        glProgramUniform1ui(program, kFirstLocation, d.first);
        glProgramUniform1ui(program, kCountLocation, d.count);
        glProgramUniform1ui(program, kBatchLocation, d.batch);
        glDispatchCompute(d.groups, 1, 1);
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

    // Each pixel starts at the depth the earlier passes left: 0 after "clear", or the
    // hidden-area mask, which the init shader reads from the depth texture.
    if (mSettings.hiddenArea) {
        mInit.use();
        glProgramUniform1ui(mInit.id(), kInitColorWordsLocation, static_cast<GLuint>(colorWords));
        for (std::size_t i = 0; i < views.size(); ++i) {
            const ViewTarget& t = frame.targets[views[i]];
            glBindTextureUnit(0, t.depth.id());
            glProgramUniform3ui(mInit.id(), kInitViewLocation, t.width, t.height, base[i]);
            glDispatchCompute((t.width + 15) / 16, (t.height + 7) / 8, 1);
        }
        glBindTextureUnit(0, 0);
    } else {
        const GLuint zero = 0;
        glClearNamedBufferSubData(mDepth.id(), GL_R32UI, 0, depthBytes, GL_RED_INTEGER,
                                  GL_UNSIGNED_INT, &zero);
        glClearNamedBufferSubData(mColor.id(), GL_R32UI, 0, depthBytes * colorWords, GL_RED_INTEGER,
                                  GL_UNSIGNED_INT, &zero);
    }
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);

    const PointSize& size = mSettings.pointSize;
    for (std::size_t group = 0; group < views.size(); group += kMaxViews) {
        const std::size_t count = std::min<std::size_t>(kMaxViews, views.size() - group);
        const gl::Program& depthPass = mDepthPass[count - 1];
        const gl::Program& colorPass = mColorPass[count - 1];
        const GLuint programs[2] = {depthPass.id(), colorPass.id()};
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
        for (const GLuint program : programs) {
            glProgramUniform3f(program, kSizePxLocation, size.px, size.minPx, size.maxPx);
            glProgramUniform3uiv(program, kViewLocation, kMaxViews, viewInfo);
            glProgramUniform1fv(program, kPixelsPerTanLocation, kMaxViews, perTan);
            glProgramUniform1fv(program, kNearLocation, kMaxViews, nearM);
        }

        mCalls.clear();
        const auto addCall = [&](const gl::Buffer& buffer, std::uint64_t bufferPoints,
                                 std::uint64_t first, std::uint64_t n, const glm::dvec3& origin,
                                 double spacingM) {
            DrawCall call;
            call.buffer = buffer.id();
            call.bufferPoints = bufferPoints;
            call.first = first;
            call.count = static_cast<std::uint32_t>(n);
            call.sizeM = worldPointSizeM(mSettings.pointSize, spacingM);
            // The origin is subtracted from each eye in double (cameraRelativeMvp), so points
            // at 1e7 m project as steadily as points near the origin.
            for (std::size_t e = 0; e < count; ++e) {
                const glm::mat4 mvp = cameraRelativeMvp(frame.views[views[group + e]], origin);
                std::memcpy(call.mvp[e], glm::value_ptr(mvp), sizeof call.mvp[e]);
            }
            mCalls.push_back(call);
            frame.pointsDrawn += n * count;
        };
        for (const GpuCloud* cloud : frame.clouds) {
            // Each call's count fits the shader's 32-bit uCount.
            constexpr std::uint64_t kMaxCall = std::uint64_t{1} << 31;
            for (std::uint64_t at = 0; at < cloud->pointCount; at += kMaxCall)
                addCall(cloud->vertices, cloud->pointCount, at,
                        std::min(kMaxCall, cloud->pointCount - at), cloud->origin, cloud->spacingM);
        }
        if (frame.pool) {
            const ChunkPool& pool = *frame.pool;
            const std::uint64_t poolPoints = std::uint64_t{pool.chunkPoints()} * pool.chunkCount();
            for (const DrawNode& node : frame.nodes) {
                if (node.points == 0 || node.chunk >= pool.chunkCount() ||
                    node.points > pool.chunkPoints())
                    continue;
                addCall(pool.buffer(), poolPoints, std::uint64_t{node.chunk} * pool.chunkPoints(),
                        node.points, node.origin, node.spacingM);
            }
        }
        if (mCalls.empty()) continue;
        plan();
        const std::size_t batchBytes = std::size_t{mBatchCount} * sizeof(std::uint32_t);
        if (mBatchBytes < batchBytes) {
            mBatches = gl::Buffer::create(batchBytes, nullptr);
            mBatchBytes = batchBytes;
        }
        const GLuint zero = 0;
        glClearNamedBufferSubData(mBatches.id(), GL_R32UI, 0, batchBytes, GL_RED_INTEGER,
                                  GL_UNSIGNED_INT, &zero);
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kBatchesBinding, mBatches.id());
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
        scatter(depthPass);
        // The colour pass reads every view's final depth: all of this group's points, and
        // nothing of a later group (whose views are other pixels).
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
        scatter(colorPass);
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
