#include "render/PointPick.h"

#include "core/Log.h"
#include "render/Lens.h"
#include "render/detail/PointPacking.h"

#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

namespace pcvr::render {

namespace {
/** pick_lens.glsl's uniforms for a draw whose offsets are relative to origin (world): the
 *  lens's centre and eye formed in double, only the small differences cast; shape -1 for none. */
void setLensUniforms(GLuint program, const std::optional<PickLens>& lens,
                     const glm::dvec3& origin) {
    constexpr GLint kShapeLocation = 8;
    constexpr GLint kCentreLocation = 9;
    constexpr GLint kEyeLocation = 10;
    constexpr GLint kToBoxLocation = 11;
    constexpr GLint kRadiusLocation = 14;
    constexpr GLint kLayersLocation = 15;
    if (!lens) {
        glProgramUniform1i(program, kShapeLocation, -1);
        return;
    }
    const glm::vec3 centre(lens->lens.centre - origin);
    const glm::vec3 eye(lens->eyeWorld - origin);
    const glm::mat3 toBox(glm::mat3_cast(glm::normalize(glm::conjugate(lens->lens.orientation))));
    glProgramUniform1i(program, kShapeLocation, static_cast<GLint>(lens->lens.shape));
    glProgramUniform3fv(program, kCentreLocation, 1, glm::value_ptr(centre));
    glProgramUniform3fv(program, kEyeLocation, 1, glm::value_ptr(eye));
    glProgramUniformMatrix3fv(program, kToBoxLocation, 1, GL_FALSE, glm::value_ptr(toBox));
    glProgramUniform1f(program, kRadiusLocation, static_cast<float>(lens->lens.radiusM));
    glProgramUniform1ui(program, kLayersLocation, lens->layers);
}

/** Points per draw call (GLsizei range, with margin), as the point pass draws them. */
constexpr std::uint64_t kMaxPointsPerDraw = std::uint64_t{1} << 28;
/** The hit buffer's header: the count and the nearest depth's bits, padded to a uvec2 pair. */
constexpr std::size_t kHitsHeaderBytes = 16;

/** The ray's frame: unit x and y across it, so that (x, y, -depth) is a right-handed view
 *  looking down the ray, as the pick pass's look-at. */
struct RayFrame {
    glm::dvec3 origin;
    glm::dvec3 dir;
    glm::dquat toRay;  ///< world directions into the frame (the ray along -z)
};

RayFrame rayFrame(const Ray& ray) {
    const glm::dvec3 dir = glm::normalize(ray.direction);
    const glm::dvec3 up = std::abs(dir.z) < 0.99 ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
    return {ray.origin, dir, glm::conjugate(glm::quatLookAtRH(dir, up))};
}

bool lexicographicLess(const glm::dvec3& a, const glm::dvec3& b) {
    if (a.x != b.x) return a.x < b.x;
    if (a.y != b.y) return a.y < b.y;
    return a.z < b.z;
}

}  // namespace

bool lensSkips(const PickLens& lens, std::uint8_t layer, const glm::dvec3& pointWorld) {
    const std::uint32_t bit = layer < kMaxLayers ? 1u << layer : 1u << 31;
    return (lens.layers & bit) != 0u && lensContains(lens.lens, lens.eyeWorld, pointWorld);
}

std::optional<PickPoint> nearestScanPoint(const PickQuery& query,
                                          std::span<const PickPoint> candidates) {
    const RayFrame frame = rayFrame(query.rayWorld);
    // Each candidate in the ray's frame: depth t along the ray, (x, y) across it, a = |(x, y)|.
    struct Seen {
        double t, x, y, a, spacing;
        std::size_t index;
    };
    std::vector<Seen> seen;
    for (std::size_t i = 0; i < candidates.size(); ++i) {
        const PickPoint& c = candidates[i];
        // Formed relative to the ray's origin in double: both may be 1e7 from the world's origin.
        const glm::dvec3 local = frame.toRay * (c.position - frame.origin);
        const double t = -local.z;
        const double a = std::hypot(local.x, local.y);
        if (!(t > 0.0) || t > query.maxDistanceM) continue;
        if (!(a <= std::max(query.radiusM, c.spacingM))) continue;
        seen.push_back({t, local.x, local.y, a, c.spacingM, i});
    }
    if (seen.empty()) return std::nullopt;
    const auto before = [&](const Seen& p, const Seen& q) {
        if (p.t != q.t) return p.t < q.t;
        return lexicographicLess(candidates[p.index].position, candidates[q.index].position);
    };
    std::sort(seen.begin(), seen.end(), before);

    // The front surface: the points chained to the nearest one by gaps along the ray of at
    // most kSurfaceGapSpacings spacings; a larger gap is the next surface, hidden behind it.
    std::size_t front = 1;
    while (front < seen.size() &&
           seen[front].t - seen[front - 1].t <=
               kSurfaceGapSpacings * std::max(seen[front].spacing, seen[front - 1].spacing))
        ++front;
    const std::span<const Seen> surface(seen.data(), front);

    // Where the axis meets it: the least-squares plane t = c + gx x + gy y at (0, 0), from
    // sums about the means (conditioning at any distance).
    const Seen* nearestAxis = &surface.front();
    for (const Seen& p : surface)
        if (p.a < nearestAxis->a) nearestAxis = &p;
    double tHit = nearestAxis->t;
    if (surface.size() >= 3) {
        double mx = 0.0, my = 0.0, mt = 0.0;
        for (const Seen& p : surface) {
            mx += p.x;
            my += p.y;
            mt += p.t;
        }
        const double n = static_cast<double>(surface.size());
        mx /= n;
        my /= n;
        mt /= n;
        double sxx = 0.0, sxy = 0.0, syy = 0.0, sxt = 0.0, syt = 0.0;
        for (const Seen& p : surface) {
            const double dx = p.x - mx, dy = p.y - my, dt = p.t - mt;
            sxx += dx * dx;
            sxy += dx * dy;
            syy += dy * dy;
            sxt += dx * dt;
            syt += dy * dt;
        }
        const double det = sxx * syy - sxy * sxy;
        // Points (nearly) on one line across the axis leave the plane's tilt undetermined.
        if (det > 1e-9 * (sxx + syy) * (sxx + syy) && det > 0.0) {
            const double gx = (sxt * syy - syt * sxy) / det;
            const double gy = (syt * sxx - sxt * sxy) / det;
            tHit = std::clamp(mt - gx * mx - gy * my, surface.front().t, surface.back().t);
        }
    }

    // The band about that depth, then the nearest to the axis (ties: the order along the ray).
    const Seen* best = nullptr;
    for (const Seen& p : surface) {
        if (!(std::abs(p.t - tHit) <= kBandSpacings * p.spacing)) continue;
        if (!best || p.a < best->a) best = &p;
    }
    if (!best) {
        const auto toHit = [&](const Seen& p) { return std::hypot(p.a, p.t - tHit); };
        for (const Seen& p : surface)
            if (!best || toHit(p) < toHit(*best)) best = &p;
    }
    return candidates[best->index];
}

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

bool PointPick::listPoints(const PickQuery& query, std::span<const GpuCloud* const> clouds,
                           std::span<const std::span<const glm::dvec3>> positions,
                           std::vector<glm::uvec2>& out) {
    if (mIndexFailed) return false;
    if (!mIndexProgram) {
        auto program = gl::Program::fromEmbedded(
            {{GL_VERTEX_SHADER, "pick_index.vert"}, {GL_FRAGMENT_SHADER, "pick_index.frag"}});
        if (!program) {
            logWarn("the point pick's index pass failed, picks answer with the surface: " +
                    program.error().message());
            mIndexFailed = true;
            return false;
        }
        mIndexProgram = std::move(program).value();
        mHits = gl::Buffer::create(kHitsHeaderBytes + std::size_t{kIndexCapacity} * 8, nullptr,
                                   GL_DYNAMIC_STORAGE_BIT);
    }
    const RayFrame frame = rayFrame(query.rayWorld);
    // The window of nearestScanPoint, a box about the ray: as wide as the query's radius or the
    // sparsest cloud's spacing, widened by the float error of the test (the offsets from the
    // ray's origin are at most the cloud's reach and the depth long).
    double halfWidth = query.radiusM;
    for (std::size_t c = 0; c < clouds.size(); ++c)
        if (clouds[c]->pointCount > 0 && !positions[c].empty())
            halfWidth = std::max(halfWidth, clouds[c]->spacingM);
    const GLuint program = mIndexProgram.id();
    constexpr GLint kToRayLocation = 0;
    constexpr GLint kHalfWidthLocation = 1;
    constexpr GLint kDepthLocation = 2;
    constexpr GLint kRangeLocation = 3;
    constexpr GLint kHiddenLocation = 4;
    glPushDebugGroup(GL_DEBUG_SOURCE_APPLICATION, 0, -1, "pick.index");
    glEnable(GL_RASTERIZER_DISCARD);
    mFramebuffer.bind();  // a draw needs a complete framebuffer, though nothing reaches it
    mIndexProgram.use();
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, mHits.id());
    glProgramUniform1ui(program, kHiddenLocation, query.hiddenLayers);
    double nearM = 0.0;
    double farM = query.maxDistanceM;
    std::uint32_t count = 0;
    // A window with more points than the buffer holds is narrowed to the depths nearest the
    // ray's origin (the front surface is there) until it fits.
    for (int attempt = 0;; ++attempt) {
        const std::uint32_t header[4] = {0u, 0x7F800000u, 0u, 0u};  // count 0, nearest +inf
        mHits.update(0, sizeof header, header);
        for (std::size_t c = 0; c < clouds.size(); ++c) {
            const GpuCloud& cloud = *clouds[c];
            if (cloud.pointCount == 0 || positions[c].empty()) continue;
            assert(positions[c].size() == cloud.pointCount);
            const glm::dvec3 offset = frame.toRay * (cloud.origin - frame.origin);
            glm::dmat4 toRay = glm::mat4_cast(frame.toRay);
            toRay[3] = glm::dvec4(offset, 1.0);
            const glm::mat4 m(toRay);
            const double errorM = 1e-6 * (glm::length(offset) + farM + halfWidth) + 1e-9;
            glProgramUniformMatrix4fv(program, kToRayLocation, 1, GL_FALSE, glm::value_ptr(m));
            setLensUniforms(program, query.lens, cloud.origin);
            glProgramUniform1f(program, kHalfWidthLocation, static_cast<float>(halfWidth + errorM));
            glProgramUniform2f(program, kDepthLocation, static_cast<float>(nearM - errorM),
                               static_cast<float>(farM + errorM));
            cloud.vertexArray.bind();
            for (std::uint64_t at = 0; at < cloud.pointCount; at += kMaxPointsPerDraw) {
                const std::uint64_t n = std::min(kMaxPointsPerDraw, cloud.pointCount - at);
                glVertexArrayVertexBuffer(cloud.vertexArray.id(), 0, cloud.vertices.id(),
                                          static_cast<GLintptr>(at * sizeof(detail::PackedPoint)),
                                          sizeof(detail::PackedPoint));
                glProgramUniform3ui(program, kRangeLocation, static_cast<GLuint>(c),
                                    static_cast<GLuint>(at), kIndexCapacity);
                glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(n));
            }
            glVertexArrayVertexBuffer(cloud.vertexArray.id(), 0, cloud.vertices.id(), 0,
                                      sizeof(detail::PackedPoint));
        }
        glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
        std::uint32_t result[2] = {0u, 0u};
        glGetNamedBufferSubData(mHits.id(), 0, sizeof result, result);
        count = result[0];
        if (count <= kIndexCapacity) break;
        float nearest = 0.0f;
        std::memcpy(&nearest, &result[1], sizeof nearest);
        const double next = std::max(0.0, static_cast<double>(nearest)) + (farM - nearM) / 16.0;
        if (attempt >= 32 || !(next < farM)) {
            logWarn("a pick's window holds more than " + std::to_string(kIndexCapacity) +
                    " points at its nearest depths; some do not answer");
            count = kIndexCapacity;
            break;
        }
        nearM = std::max(0.0, static_cast<double>(nearest));
        farM = next;
    }
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, 0);
    glBindVertexArray(0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glUseProgram(0);
    glDisable(GL_RASTERIZER_DISCARD);
    glPopDebugGroup();
    const std::size_t first = out.size();
    out.resize(first + count);
    if (count > 0)
        glGetNamedBufferSubData(mHits.id(), kHitsHeaderBytes,
                                static_cast<GLsizeiptr>(std::size_t{count} * sizeof(glm::uvec2)),
                                out.data() + first);
    return true;
}

std::optional<PickPoint> PointPick::pickPoint(
    const PickQuery& query, std::span<const GpuCloud* const> clouds,
    std::span<const std::span<const glm::dvec3>> positions, std::span<const PickPoint> points) {
    assert(positions.size() == clouds.size());
    const auto start = std::chrono::steady_clock::now();
    std::vector<PickPoint> candidates(points.begin(), points.end());
    std::vector<glm::uvec2> listed;
    const bool anyPlain = std::any_of(clouds.begin(), clouds.end(),
                                      [](const GpuCloud* c) { return c->pointCount > 0; });
    if (anyPlain && !listPoints(query, clouds, positions, listed)) {
        // Without the index pass (a driver without vertex-stage storage buffers) the surface
        // answers instead.
        const std::optional<glm::dvec3> surface = pick(query, clouds, points);
        if (!surface) return std::nullopt;
        return PickPoint{*surface, 0.0};
    }
    if (anyPlain) {
        // Listed in no order (atomics): sorted, so that equal candidates come in one order.
        std::sort(listed.begin(), listed.end(), [](const glm::uvec2& a, const glm::uvec2& b) {
            return a.x < b.x || (a.x == b.x && a.y < b.y);
        });
        for (const glm::uvec2& hit : listed) {
            if (hit.x >= clouds.size() || hit.y >= positions[hit.x].size()) continue;
            candidates.push_back({positions[hit.x][hit.y], clouds[hit.x]->spacingM});
        }
    }
    std::optional<PickPoint> chosen = nearestScanPoint(query, candidates);
    mLastMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    return chosen;
}

std::optional<glm::dvec3> PointPick::pick(const PickQuery& query,
                                          std::span<const GpuCloud* const> clouds,
                                          std::span<const PickPoint> points) {
    const auto start = std::chrono::steady_clock::now();
    const RayFrame frame = rayFrame(query.rayWorld);
    const glm::dvec3 eye = frame.origin;
    const glm::dvec3 dir = frame.dir;
    const glm::dquat toEye = frame.toRay;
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
    constexpr GLint kHiddenLocation = 2;
    const GLuint program = mProgram.id();
    glProgramUniform1ui(program, kHiddenLocation, query.hiddenLayers);
    for (const GpuCloud* cloud : clouds) {
        if (cloud->pointCount == 0) continue;
        const glm::mat4 m = mvp(cloud->origin);
        glProgramUniformMatrix4fv(program, kMvpLocation, 1, GL_FALSE, glm::value_ptr(m));
        setLensUniforms(program, query.lens, cloud->origin);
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
        // Pick points have no layer attribute (its default alpha 1 reads as no layer): the
        // caller left out those of hidden layers and those the lens masks.
        const glm::mat4 m = mvp(eye);
        glProgramUniformMatrix4fv(program, kMvpLocation, 1, GL_FALSE, glm::value_ptr(m));
        setLensUniforms(program, std::nullopt, eye);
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
