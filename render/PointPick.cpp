#include "render/PointPick.h"

#include "render/detail/PointPacking.h"

#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace pcvr::render {

namespace {
/** Points per draw call (GLsizei range, with margin), as the point pass draws them. */
constexpr std::uint64_t kMaxPointsPerDraw = std::uint64_t{1} << 28;
}  // namespace

Result<std::unique_ptr<PointPick>> PointPick::create(int sizePx) {
    assert(sizePx >= 3 && sizePx % 2 == 1);
    std::unique_ptr<PointPick> p(new PointPick());
    p->mSizePx = sizePx;
    auto program = gl::Program::fromEmbedded(
        {{GL_VERTEX_SHADER, "pick.vert"}, {GL_FRAGMENT_SHADER, "pick.frag"}});
    if (!program) return program.error();
    p->mProgram = std::move(program).value();
    p->mDepth = gl::Texture::create2D(GL_DEPTH_COMPONENT32F, sizePx, sizePx);
    p->mFramebuffer = gl::Framebuffer::create();
    p->mFramebuffer.attach(GL_DEPTH_ATTACHMENT, p->mDepth);
    p->mFramebuffer.drawBuffers({});
    glNamedFramebufferReadBuffer(p->mFramebuffer.id(), GL_NONE);
    PCVR_TRY(p->mFramebuffer.checkComplete("pick"));
    p->mReadback.resize(static_cast<std::size_t>(sizePx) * sizePx);
    return p;
}

PointPick::~PointPick() = default;

std::optional<glm::dvec3> PointPick::pick(const PickQuery& query,
                                          std::span<const GpuCloud* const> clouds,
                                          std::span<const PickPoint> points) {
    const auto start = std::chrono::steady_clock::now();
    const glm::dvec3 eye = query.rayWorld.origin;
    const glm::dvec3 dir = glm::normalize(query.rayWorld.direction);
    const glm::dvec3 up = std::abs(dir.z) < 0.99 ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
    const glm::dquat toEye = glm::conjugate(glm::quatLookAtRH(dir, up));
    GLfloat sizeRange[2] = {1.0f, 1.0f};
    glGetFloatv(GL_POINT_SIZE_RANGE, sizeRange);
    // The window is drawn wider than the query's radius by the largest splat's radius, since
    // GL drops a point whose centre is outside the viewport however far its splat reaches, and
    // wider still where the sparsest splats would be larger than the driver's largest point
    // (sparse scans seen through a 2 cm window); only pixels within the radius answer.
    double sparsest = 0.0;
    for (const GpuCloud* cloud : clouds)
        if (cloud->pointCount > 0) sparsest = std::max(sparsest, cloud->spacingM);
    for (const PickPoint& p : points) sparsest = std::max(sparsest, p.spacingM);
    const double halfWidthM =
        std::max(query.radiusM + 0.75 * sparsest,
                 0.5 * mSizePx * 1.5 * sparsest / std::max(1.0f, sizeRange[1]));
    // Orthographic: x and y over [-halfWidth, halfWidth]; depth = distance / maxDistance in
    // [0, 1] (glClipControl's zero-to-one depth), so nothing behind the controller is drawn.
    glm::dmat4 projection(1.0);
    projection[0][0] = 1.0 / halfWidthM;
    projection[1][1] = 1.0 / halfWidthM;
    projection[2][2] = -1.0 / query.maxDistanceM;
    const auto mvp = [&](const glm::dvec3& origin) {
        glm::dmat4 modelView = glm::mat4_cast(toEye);
        // Formed in double: both origin and eye may be 1e7 from the world's origin.
        modelView[3] = glm::dvec4(toEye * (origin - eye), 1.0);
        return glm::mat4(projection * modelView);
    };
    const double pxPerM = mSizePx / (2.0 * halfWidthM);
    const auto splatPx = [&](double spacingM) {
        return static_cast<float>(
            std::clamp(1.5 * spacingM * pxPerM, 1.0, static_cast<double>(sizeRange[1])));
    };

    GLint viewport[4];
    glGetIntegerv(GL_VIEWPORT, viewport);
    GLint depthFunc = GL_LESS;
    glGetIntegerv(GL_DEPTH_FUNC, &depthFunc);
    glPushDebugGroup(GL_DEBUG_SOURCE_APPLICATION, 0, -1, "pick");
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    glDisable(GL_SCISSOR_TEST);
    glDepthMask(GL_TRUE);
    const float cleared = 1.0f;
    glClearNamedFramebufferfv(mFramebuffer.id(), GL_DEPTH, 0, &cleared);
    mFramebuffer.bind();
    glViewport(0, 0, mSizePx, mSizePx);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glEnable(GL_PROGRAM_POINT_SIZE);
    mProgram.use();
    constexpr GLint kMvpLocation = 0;
    constexpr GLint kSizeLocation = 1;
    const GLuint program = mProgram.id();
    for (const GpuCloud* cloud : clouds) {
        if (cloud->pointCount == 0) continue;
        const glm::mat4 m = mvp(cloud->origin);
        glProgramUniformMatrix4fv(program, kMvpLocation, 1, GL_FALSE, glm::value_ptr(m));
        glProgramUniform1f(program, kSizeLocation, splatPx(cloud->spacingM));
        cloud->vertexArray.bind();
        for (std::uint64_t at = 0; at < cloud->pointCount; at += kMaxPointsPerDraw) {
            const std::uint64_t n = std::min(kMaxPointsPerDraw, cloud->pointCount - at);
            glVertexArrayVertexBuffer(cloud->vertexArray.id(), 0, cloud->vertices.id(),
                                      static_cast<GLintptr>(at * sizeof(detail::PackedPoint)),
                                      sizeof(detail::PackedPoint));
            glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(n));
        }
        glVertexArrayVertexBuffer(cloud->vertexArray.id(), 0, cloud->vertices.id(), 0,
                                  sizeof(detail::PackedPoint));
    }
    if (!points.empty()) {
        // Offsets from the ray's origin (formed in double; at most maxDistanceM and the window
        // long, so float keeps them to a few hundredths of a millimetre), one draw per run of
        // equal spacing.
        std::vector<std::size_t> order(points.size());
        for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
        std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
            return points[a].spacingM < points[b].spacingM;
        });
        std::vector<glm::vec3> offsets;
        offsets.reserve(points.size());
        for (const std::size_t i : order) offsets.emplace_back(points[i].position - eye);
        if (offsets.size() > mPointsCapacity) {
            mPointsCapacity = std::max(offsets.size(), 2 * mPointsCapacity);
            mPoints = gl::Buffer::create(mPointsCapacity * sizeof(glm::vec3), nullptr,
                                         GL_DYNAMIC_STORAGE_BIT);
            mPointsArray = gl::VertexArray::create();
            mPointsArray.bindBuffer(0, mPoints, 0, sizeof(glm::vec3));
            mPointsArray.attribute(0, 0, 3, GL_FLOAT, false, 0);
        }
        mPoints.update(0, offsets.size() * sizeof(glm::vec3), offsets.data());
        mPointsArray.bind();
        const glm::mat4 m = mvp(eye);
        glProgramUniformMatrix4fv(program, kMvpLocation, 1, GL_FALSE, glm::value_ptr(m));
        for (std::size_t first = 0; first < order.size();) {
            const double spacing = points[order[first]].spacingM;
            std::size_t end = first;
            while (end < order.size() && points[order[end]].spacingM == spacing) ++end;
            glProgramUniform1f(program, kSizeLocation, splatPx(spacing));
            glDrawArrays(GL_POINTS, static_cast<GLint>(first), static_cast<GLsizei>(end - first));
            first = end;
        }
    }
    glBindVertexArray(0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDepthFunc(static_cast<GLenum>(depthFunc));
    glViewport(viewport[0], viewport[1], viewport[2], viewport[3]);
    glGetTextureImage(mDepth.id(), 0, GL_DEPTH_COMPONENT, GL_FLOAT,
                      static_cast<GLsizei>(mReadback.size() * sizeof(float)), mReadback.data());
    glPopDebugGroup();

    // The covered pixel nearest the centre, within the query's radius (the whole window unless
    // it was widened); among equally near ones the nearest surface.
    const int c = mSizePx / 2;
    const double pixelM = 2.0 * halfWidthM / mSizePx;
    const int reach = std::min(c, static_cast<int>(std::floor(query.radiusM / pixelM + 0.5)));
    int best = -1;
    int bestR2 = std::numeric_limits<int>::max();
    for (int y = c - reach; y <= c + reach; ++y) {
        for (int x = c - reach; x <= c + reach; ++x) {
            const int i = y * mSizePx + x;
            const float d = mReadback[static_cast<std::size_t>(i)];
            if (!(d < 1.0f)) continue;
            const int r2 = (x - c) * (x - c) + (y - c) * (y - c);
            if (r2 < bestR2 || (r2 == bestR2 && d < mReadback[static_cast<std::size_t>(best)])) {
                bestR2 = r2;
                best = i;
            }
        }
    }
    mLastMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (best < 0) return std::nullopt;
    const double distanceM = mReadback[static_cast<std::size_t>(best)] * query.maxDistanceM;
    return eye + dir * distanceM;
}

}  // namespace pcvr::render
