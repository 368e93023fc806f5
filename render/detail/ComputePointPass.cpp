#include "render/detail/ComputePointPass.h"

#include "render/detail/PointPacking.h"

#include <algorithm>
#include <array>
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
constexpr GLuint kArgsBinding = 6;
constexpr GLuint kListBinding = 7;

// compute_points.comp's uniforms.
constexpr GLint kFirstLocation = 0;
constexpr GLint kSizePxLocation = 3;
constexpr GLint kCountLocation = 4;
constexpr GLint kSizeMLocation = 5;
constexpr GLint kBatchLocation = 6;
constexpr GLint kDispatchLocation = 7;
constexpr GLint kViewLocation = 8;
constexpr GLint kPixelsPerTanLocation = 16;
constexpr GLint kNearLocation = 24;
constexpr GLint kMvpLocation = 32;
constexpr GLint kSizeNodeLocation = 40;
constexpr GLint kNodeToTreeLocation = 41;
constexpr GLint kAdaptiveScaleLocation = 42;
constexpr GLint kNdcToTanLocation = 44;  // kMaxViews
constexpr GLint kBackgroundLocation = 1;
// compute_resolve.comp's.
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
    if (mSettings.hiddenArea) defines.push_back({"HIDDEN_AREA", "1"});
    const PointSize& size = mSettings.pointSize;
    if (mSettings.primitive == Primitive::Square && size.mode == SizeMode::Fixed &&
        size.px == std::floor(size.px) && size.px <= 8.0f)
        defines.push_back({"FIXED_PX", std::to_string(static_cast<int>(size.px))});
    if (size.mode == SizeMode::Adaptive) defines.push_back({"ADAPTIVE_TREE", "1"});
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
    if (high) {
        auto resolve = gl::Program::fromEmbedded({{GL_COMPUTE_SHADER, "compute_resolve.comp"}});
        if (!resolve) return resolve.error();
        mResolve = std::move(resolve).value();
    }

    GLint maxBlock = 0, align = 1;
    glGetIntegerv(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &maxBlock);
    glGetIntegerv(GL_SHADER_STORAGE_BUFFER_OFFSET_ALIGNMENT, &align);
    glGetIntegeri_v(GL_MAX_COMPUTE_WORK_GROUP_COUNT, 0, &mMaxGroups);
    if (mSettings.computeMaxGroups > 0)
        mMaxGroups = std::min<GLint>(mMaxGroups, static_cast<GLint>(std::min<std::uint32_t>(
                                                     mSettings.computeMaxGroups, 1u << 30)));
    mAlignPoints =
        std::max<std::uint64_t>(1, static_cast<std::uint64_t>(align) / sizeof(PackedPoint));
    // A binding starts up to mAlignPoints - 1 points before its draw's first point.
    std::uint64_t blockBytes = static_cast<std::uint64_t>(maxBlock);
    if (mSettings.computeMaxBlockBytes > 0)
        blockBytes = std::min(blockBytes, mSettings.computeMaxBlockBytes);
    mMaxRangePoints = blockBytes / sizeof(PackedPoint);
    if (mMaxRangePoints < kGroupPoints + mAlignPoints || mMaxGroups < 1)
        return Error{ErrorKind::MissingRuntime, "OpenGL", "compute",
                     "shader storage blocks of " + std::to_string(blockBytes) +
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

void ComputePointPass::scatter(const gl::Program& scatterProgram, bool listed) {
    scatterProgram.use();
    const GLuint program = scatterProgram.id();
    GLuint bound = 0;
    std::uint64_t boundFirst = 0, boundPoints = 0;
    std::uint32_t callIndex = ~0u;
    if (listed) glBindBuffer(GL_DISPATCH_INDIRECT_BUFFER, mArgs.id());
    for (std::size_t i = 0; i < mDispatches.size(); ++i) {
        const Dispatch& d = mDispatches[i];
        const DrawCall& call = mCalls[d.call];
        if (d.call != callIndex) {
            callIndex = d.call;
            glProgramUniformMatrix4fv(program, kMvpLocation, kMaxViews, GL_FALSE, call.mvp[0]);
            glProgramUniform1f(program, kSizeMLocation, call.sizeM);
            if (mSettings.pointSize.mode == SizeMode::Adaptive) {
                glProgramUniform1i(program, kSizeNodeLocation, call.sizeNode);
                glProgramUniform3fv(program, kNodeToTreeLocation, 1, call.nodeToTree);
            }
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
        if (listed) {
            glDispatchComputeIndirect(static_cast<GLintptr>(i * 3 * sizeof(std::uint32_t)));
        } else {
            glProgramUniform1ui(program, kDispatchLocation, static_cast<GLuint>(i));
            glDispatchCompute(d.groups, 1, 1);
        }
    }
    if (listed) glBindBuffer(GL_DISPATCH_INDIRECT_BUFFER, 0);
}

void ComputePointPass::execute(FrameContext& frame) {
    const bool high = mSettings.computeQuality == ComputeQuality::High;

    // The views this pass draws, each with its pixels at an offset of the depth buffer.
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
    // Nothing to draw: the targets already hold what the earlier passes wrote, which is what
    // the resolve would write back (an empty frame costs no pass over the pixels).
    const auto drawsPoints = [&] {
        for (const GpuCloud* cloud : frame.clouds)
            if (cloud->pointCount > 0) return true;
        if (frame.pool)
            for (const DrawNode& node : frame.nodes)
                if (node.points > 0 && node.chunk < frame.pool->chunkCount() &&
                    node.points <= frame.pool->chunkPoints())
                    return true;
        return false;
    };
    if (views.empty() || !drawsPoints()) return;
    const std::size_t depthBytes = pixels * sizeof(std::uint32_t);
    if (mDepthBytes < depthBytes) {
        mDepth = gl::Buffer::create(depthBytes, nullptr);
        mDepthBytes = depthBytes;
    }
    const GLuint zero = 0;
    {
        const PartScope part(frame.timer, "points.init");
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kDepthBinding, mDepth.id());
        {
            // Basic: each pixel's RGBA8 word, from the background's on. High: r, g, b sums and
            // a count, from zero.
            const std::size_t colorBytes = depthBytes * (high ? 4 : 1);
            if (mColorBytes < colorBytes) {
                mColor = gl::Buffer::create(colorBytes, nullptr);
                mColorBytes = colorBytes;
            }
            const std::array<std::uint8_t, 4> b = constantColor(mSettings.background);
            std::uint32_t word = 0;
            std::memcpy(&word, b.data(), sizeof word);
            glClearNamedBufferSubData(mColor.id(), GL_R32UI, 0, colorBytes, GL_RED_INTEGER,
                                      GL_UNSIGNED_INT, high ? &zero : &word);
            glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kColorBinding, mColor.id());
        }

        // Each pixel starts at the depth the earlier passes left: 0 after "clear" (the buffer is
        // cleared), or also the hidden-area mask's 1.0 (MASKED), copied from the depth texture.
        // Only copies and clears, no shader: on llvmpipe a pass of any shader over every pixel
        // costs several ms per eye.
        if (mSettings.hiddenArea) {
            glBindBuffer(GL_PIXEL_PACK_BUFFER, mDepth.id());
            glPixelStorei(GL_PACK_ALIGNMENT, 4);
            glPixelStorei(GL_PACK_ROW_LENGTH, 0);
            for (std::size_t i = 0; i < views.size(); ++i) {
                const ViewTarget& t = frame.targets[views[i]];
                const std::size_t bytes = std::size_t{4} * t.width * t.height;
                glGetTextureImage(t.depth.id(), 0, GL_DEPTH_COMPONENT, GL_FLOAT,
                                  static_cast<GLsizei>(bytes),
                                  reinterpret_cast<void*>(std::uintptr_t{base[i]} * 4));
            }
            glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
        } else {
            glClearNamedBufferSubData(mDepth.id(), GL_R32UI, 0, depthBytes, GL_RED_INTEGER,
                                      GL_UNSIGNED_INT, &zero);
        }
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
    }

    const PointSize& size = mSettings.pointSize;
    for (std::size_t group = 0; group < views.size(); group += kMaxViews) {
        const std::size_t count = std::min<std::size_t>(kMaxViews, views.size() - group);
        const gl::Program& depthPass = mDepthPass[count - 1];
        const gl::Program& colorPass = mColorPass[count - 1];
        const GLuint programs[2] = {depthPass.id(), colorPass.id()};
        GLuint viewInfo[kMaxViews * 3] = {};
        float perTan[kMaxViews] = {};
        float nearM[kMaxViews] = {};
        glm::vec4 toTan[kMaxViews] = {};
        for (std::size_t e = 0; e < count; ++e) {
            const std::size_t v = views[group + e];
            viewInfo[3 * e] = static_cast<GLuint>(frame.targets[v].width);
            viewInfo[3 * e + 1] = static_cast<GLuint>(frame.targets[v].height);
            viewInfo[3 * e + 2] = base[group + e];
            perTan[e] = pixelsPerTan(frame.views[v]);
            nearM[e] = static_cast<float>(frame.views[v].nearM);
            toTan[e] = ndcToTangent(frame.views[v].fov);
        }
        for (const GLuint program : programs) {
            glProgramUniform3f(program, kSizePxLocation, size.px, size.minPx, maxPxOf(size));
            glProgramUniform3uiv(program, kViewLocation, kMaxViews, viewInfo);
            glProgramUniform1fv(program, kPixelsPerTanLocation, kMaxViews, perTan);
            glProgramUniform1fv(program, kNearLocation, kMaxViews, nearM);
            if (size.mode == SizeMode::Adaptive) {
                glProgramUniform1f(program, kAdaptiveScaleLocation, static_cast<float>(size.scale));
                glProgramUniform4fv(program, kNdcToTanLocation, kMaxViews,
                                    glm::value_ptr(toTan[0]));
            }
        }
        if (!high) {
            const std::array<std::uint8_t, 4> b = constantColor(mSettings.background);
            std::uint32_t word = 0;
            std::memcpy(&word, b.data(), sizeof word);  // RGBA8 texels read as R32UI words
            glProgramUniform1ui(colorPass.id(), kBackgroundLocation, word);
        }

        mCalls.clear();
        const auto addCall = [&](const gl::Buffer& buffer, std::uint64_t bufferPoints,
                                 std::uint64_t first, std::uint64_t n, const glm::dvec3& origin,
                                 double spacingM, std::int32_t sizeNode) {
            DrawCall call;
            call.buffer = buffer.id();
            call.bufferPoints = bufferPoints;
            call.first = first;
            call.count = static_cast<std::uint32_t>(n);
            call.sizeM = worldPointSizeM(mSettings.pointSize, spacingM);
            if (frame.sizeTree && sizeNode >= 0) {
                call.sizeNode = sizeNode;
                const glm::vec3 toTree(origin - frame.sizeTree->origin);
                for (int a = 0; a < 3; ++a) call.nodeToTree[a] = toTree[a];
            }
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
                        std::min(kMaxCall, cloud->pointCount - at), cloud->origin, cloud->spacingM,
                        -1);
        }
        if (frame.pool) {
            const ChunkPool& pool = *frame.pool;
            const std::uint64_t poolPoints = std::uint64_t{pool.chunkPoints()} * pool.chunkCount();
            for (const DrawNode& node : frame.nodes) {
                if (node.points == 0 || node.chunk >= pool.chunkCount() ||
                    node.points > pool.chunkPoints())
                    continue;
                addCall(pool.buffer(), poolPoints, std::uint64_t{node.chunk} * pool.chunkPoints(),
                        node.points, node.origin, node.spacingM, node.sizeNode);
            }
        }
        if (mCalls.empty()) continue;
        plan();
        const std::size_t batchBytes = std::size_t{mBatchCount} * sizeof(std::uint32_t);
        if (mBatchBytes < batchBytes) {
            mBatches = gl::Buffer::create(batchBytes, nullptr);
            mBatchBytes = batchBytes;
        }
        if (mListBytes < batchBytes) {
            mList = gl::Buffer::create(batchBytes, nullptr);
            mListBytes = batchBytes;
        }
        // Each dispatch's second pass starts at no batch (x), one row of one (y, z).
        mArgWords.assign(3 * mDispatches.size(), 1u);
        for (std::size_t i = 0; i < mDispatches.size(); ++i) mArgWords[3 * i] = 0u;
        const std::size_t argBytes = mArgWords.size() * sizeof(std::uint32_t);
        if (mArgBytes < argBytes) {
            mArgBytes = std::max(argBytes, 2 * mArgBytes);
            mArgs = gl::Buffer::create(mArgBytes, nullptr, GL_DYNAMIC_STORAGE_BIT);
        }
        mArgs.update(0, argBytes, mArgWords.data());
        glClearNamedBufferSubData(mBatches.id(), GL_R32UI, 0, batchBytes, GL_RED_INTEGER,
                                  GL_UNSIGNED_INT, &zero);
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kBatchesBinding, mBatches.id());
        glBindBufferRange(GL_SHADER_STORAGE_BUFFER, kArgsBinding, mArgs.id(), 0,
                          static_cast<GLsizeiptr>(argBytes));
        glBindBufferBase(GL_SHADER_STORAGE_BUFFER, kListBinding, mList.id());
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
        {
            const PartScope part(frame.timer, "points.depth");
            scatter(depthPass, false);
        }
        // The colour pass reads every view's final depth: all of this group's points, and
        // nothing of a later group (whose views are other pixels); its workgroup counts are
        // what the depth pass listed.
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_COMMAND_BARRIER_BIT);
        {
            const PartScope part(frame.timer, high ? "points.blend" : "points.colour");
            scatter(colorPass, true);
        }
        glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
        frame.batches += mBatchCount;
        if (mSettings.syncGpuTimes) {
            // Replays wait for every frame's results anyway; a live frame never stalls here.
            glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
            glGetNamedBufferSubData(mArgs.id(), 0, static_cast<GLsizeiptr>(argBytes),
                                    mArgWords.data());
            for (std::size_t i = 0; i < mDispatches.size(); ++i)
                frame.batchesDrawn += mArgWords[3 * i];
        }
    }

    const PartScope part(frame.timer, "points.resolve");
    if (high) {
        // The blends' means into each view's colour target.
        mResolve.use();
        for (std::size_t i = 0; i < views.size(); ++i) {
            const ViewTarget& t = frame.targets[views[i]];
            glBindImageTexture(0, t.color.id(), 0, GL_FALSE, 0, GL_WRITE_ONLY, GL_RGBA8);
            glProgramUniform3ui(mResolve.id(), kResolveViewLocation, t.width, t.height, base[i]);
            glDispatchCompute((t.width + 63) / 64, t.height, 1);
        }
        glBindImageTexture(0, 0, 0, GL_FALSE, 0, GL_WRITE_ONLY, GL_RGBA8);
    }

    // The depth words are each view's final depth texels (0: background, a point's reverse-Z
    // depth, the mask's 1.0), and in basic the colour words its final RGBA8 texels: copied into
    // its textures as they are (on llvmpipe a copy, where a shader over the pixels cost several
    // ms per eye, and the colour pass's atomics on a storage buffer cost 10-15 % less than image
    // atomics on the texture itself).
    glMemoryBarrier(GL_PIXEL_BUFFER_BARRIER_BIT | GL_TEXTURE_FETCH_BARRIER_BIT |
                    GL_FRAMEBUFFER_BARRIER_BIT | GL_TEXTURE_UPDATE_BARRIER_BIT);
    glBindBuffer(GL_PIXEL_UNPACK_BUFFER, mDepth.id());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    for (std::size_t i = 0; i < views.size(); ++i) {
        const ViewTarget& t = frame.targets[views[i]];
        glTextureSubImage2D(t.depth.id(), 0, 0, 0, t.width, t.height, GL_DEPTH_COMPONENT, GL_FLOAT,
                            reinterpret_cast<const void*>(std::uintptr_t{base[i]} * 4));
    }
    if (!high) {
        glBindBuffer(GL_PIXEL_UNPACK_BUFFER, mColor.id());  // RGBA8 texels as R32UI words
        for (std::size_t i = 0; i < views.size(); ++i) {
            const ViewTarget& t = frame.targets[views[i]];
            glTextureSubImage2D(t.color.id(), 0, 0, 0, t.width, t.height, GL_RGBA, GL_UNSIGNED_BYTE,
                                reinterpret_cast<const void*>(std::uintptr_t{base[i]} * 4));
        }
    }
    glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
}

}  // namespace pcvr::render::detail
