#include "render/detail/Passes.h"

#include "render/detail/PointPacking.h"

#include <algorithm>
#include <glm/gtc/type_ptr.hpp>

namespace pcvr::render {

namespace detail {

void ClearPass::execute(FrameContext& frame) {
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    glDepthMask(GL_TRUE);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glDisable(GL_SCISSOR_TEST);
    const glm::vec4 background(frame.settings.background, 1.0f);
    const float farDepth = 0.0f;
    for (const ViewTarget& target : frame.targets) {
        if (!target.valid()) continue;
        glClearNamedFramebufferfv(target.framebuffer.id(), GL_COLOR, 0, glm::value_ptr(background));
        glClearNamedFramebufferfv(target.framebuffer.id(), GL_DEPTH, 0, &farDepth);
    }
}

Status PointPass::setup() {
    Result<gl::Program> program = gl::Program::fromEmbedded(
        {{GL_VERTEX_SHADER, "points.vert"}, {GL_FRAGMENT_SHADER, "points.frag"}});
    if (!program) return program.error();
    mProgram = std::move(program).value();
    return Ok{};
}

void PointPass::execute(FrameContext& frame) {
    constexpr GLint kMvpLocation = 0;
    constexpr GLint kPointSizeLocation = 1;
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_GREATER);
    glEnable(GL_PROGRAM_POINT_SIZE);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    mProgram.use();
    glProgramUniform1f(mProgram.id(), kPointSizeLocation, frame.settings.pointSizePx);
    for (std::size_t v = 0; v < frame.views.size(); ++v) {
        const ViewTarget& target = frame.targets[v];
        if (!target.valid()) continue;
        target.framebuffer.bind();
        glViewport(0, 0, target.width, target.height);
        for (const GpuCloud* cloud : frame.clouds) {
            if (cloud->pointCount == 0) continue;
            const glm::mat4 mvp = cameraRelativeMvp(frame.views[v], cloud->origin);
            glProgramUniformMatrix4fv(mProgram.id(), kMvpLocation, 1, GL_FALSE,
                                      glm::value_ptr(mvp));
            cloud->vertexArray.bind();
            // Huge clouds are drawn in batches by moving the buffer binding, so neither the first
            // index nor the count has to fit a GLint.
            for (std::uint64_t first = 0; first < cloud->pointCount; first += kMaxPointsPerDraw) {
                const std::uint64_t count = std::min(kMaxPointsPerDraw, cloud->pointCount - first);
                if (first > 0)
                    glVertexArrayVertexBuffer(cloud->vertexArray.id(), 0, cloud->vertices.id(),
                                              static_cast<GLintptr>(first * sizeof(PackedPoint)),
                                              sizeof(PackedPoint));
                glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(count));
            }
            if (cloud->pointCount > kMaxPointsPerDraw)
                glVertexArrayVertexBuffer(cloud->vertexArray.id(), 0, cloud->vertices.id(), 0,
                                          sizeof(PackedPoint));
            frame.pointsDrawn += cloud->pointCount;
        }
        if (frame.pool && !frame.nodes.empty()) {
            const ChunkPool& pool = *frame.pool;
            pool.vertexArray().bind();
            for (const DrawNode& node : frame.nodes) {
                if (node.points == 0 || node.chunk >= pool.chunkCount() ||
                    node.points > pool.chunkPoints())
                    continue;
                // One uniform per node: its origin is subtracted from the eye in double, so
                // nodes of a store at 1e7 m draw as steadily as clouds near the origin.
                const glm::mat4 mvp = cameraRelativeMvp(frame.views[v], node.origin);
                glProgramUniformMatrix4fv(mProgram.id(), kMvpLocation, 1, GL_FALSE,
                                          glm::value_ptr(mvp));
                // create() keeps chunkCount * chunkPoints below 2^31, so the first vertex fits.
                glDrawArrays(GL_POINTS, static_cast<GLint>(node.chunk * pool.chunkPoints()),
                             static_cast<GLsizei>(node.points));
                frame.pointsDrawn += node.points;
            }
        }
    }
    glBindVertexArray(0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

}  // namespace detail
}  // namespace pcvr::render
