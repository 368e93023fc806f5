#include "render/detail/MeshPass.h"

#include <algorithm>
#include <cmath>
#include <glm/gtc/type_ptr.hpp>
#include <numeric>

namespace pcvr::render::detail {
namespace {

// mesh.vert's and mesh.frag's uniforms.
constexpr GLint kModelViewLocation = 0;   // two
constexpr GLint kProjectionLocation = 2;  // two
constexpr GLint kSinglePassLocation = 4;
constexpr GLint kBaseColorLocation = 5;
constexpr GLint kTexturedLocation = 6;
constexpr GLint kFlatLocation = 7;
constexpr GLint kAlphaCutoffLocation = 8;
constexpr GLint kOpaqueLocation = 9;

/** Eye <- chunk space, camera-relative: the model's world origin less the eye, formed in double,
 *  then the eye's rotation; only the result is cast. */
glm::mat4 modelView(const View& view, const mesh::ModelFrame& frame) {
    const glm::dmat3 toEye =
        glm::mat3_cast(glm::normalize(glm::conjugate(view.eyeInWorld.orientation)));
    glm::dmat4 m(toEye * frame.linear);
    m[3] = glm::dvec4(toEye * (frame.origin - view.eyeInWorld.position), 1.0);
    return glm::mat4(m);
}

double pixelsPerTan(const View& view) {
    const double h = view.fov.up - view.fov.down;
    return h > 0.0 ? view.height / h : 1.0;
}

/** Distance from p to box (0 inside). */
double distanceTo(const Box3d& box, const glm::dvec3& p) {
    const glm::dvec3 d = glm::max(glm::max(box.min - p, p - box.max), glm::dvec3(0.0));
    return glm::length(d);
}

bool translucent(const GpuMesh& m, const mesh::Chunk& c) {
    return m.placement.opacity < 1.0f ||
           m.model->materials[c.material].alpha == mesh::AlphaMode::Blend;
}

}  // namespace

Status MeshPass::setup() {
    auto program = gl::Program::fromEmbedded(
        {{GL_VERTEX_SHADER, "mesh.vert"}, {GL_FRAGMENT_SHADER, "mesh.frag"}});
    if (!program) return program.error();
    mProgram = std::move(program).value();
    return Ok{};
}

void MeshPass::execute(FrameContext& frame) {
    // Levels, once for the frame: the finest any view needs, so both eyes see one surface.
    mLevels.resize(frame.meshes.size());
    std::vector<mesh::ModelFrame> frames(frame.meshes.size());
    std::vector<double> farthest(frame.meshes.size(), 0.0);  // translucent order
    bool anyTranslucent = false;
    for (std::size_t i = 0; i < frame.meshes.size(); ++i) {
        const GpuMesh& m = *frame.meshes[i];
        frames[i] = mesh::frameOf(*m.model, m.placement);
        mLevels[i].assign(m.model->chunks.size(), 0);
        if (!m.placement.visible || m.placement.opacity <= 0.0f) continue;
        for (std::size_t c = 0; c < m.model->chunks.size(); ++c) {
            const mesh::Chunk& chunk = m.model->chunks[c];
            anyTranslucent = anyTranslucent || translucent(m, chunk);
            if (chunk.lods.size() < 2) continue;
            const Box3d box = mesh::worldBounds(chunk, frames[i]);
            double allowed = std::numeric_limits<double>::infinity();
            for (const View& v : frame.views) {
                const double d = std::max(distanceTo(box, v.eyeInWorld.position), v.nearM);
                allowed =
                    std::min(allowed, kMaxErrorPx * d / (pixelsPerTan(v) * m.placement.scale));
            }
            mLevels[i][c] = static_cast<std::uint8_t>(mesh::lodFor(chunk, allowed));
        }
    }

    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_GREATER);
    glDisable(GL_CULL_FACE);
    mProgram.use();
    const GLuint program = mProgram.id();
    const std::size_t passes = frame.singlePass ? 1 : frame.views.size();
    const GLsizei instances = frame.singlePass ? 2 : 1;
    glProgramUniform1i(program, kSinglePassLocation, frame.singlePass ? 1 : 0);
    if (frame.singlePass) glEnable(GL_CLIP_DISTANCE0);
    for (std::size_t pass = 0; pass < passes; ++pass) {
        const DrawTarget& d = frame.draw[pass];
        if (!d.valid()) continue;
        const std::size_t count = frame.singlePass ? 2 : 1;
        d.framebuffer->bind();
        if (frame.singlePass)
            glViewport(0, 0, 2 * d.width, d.height);
        else
            glViewport(d.x, d.y, d.width, d.height);
        glm::mat4 projection[2];
        for (std::size_t e = 0; e < count; ++e)
            projection[e] =
                reverseZProjection(frame.views[pass + e].fov, frame.views[pass + e].nearM);
        glProgramUniformMatrix4fv(program, kProjectionLocation, static_cast<GLsizei>(count),
                                  GL_FALSE, glm::value_ptr(projection[0]));
        // Translucent meshes far to near (their chunks in model order), after every opaque one.
        std::vector<std::size_t> order(frame.meshes.size());
        std::iota(order.begin(), order.end(), 0);
        const glm::dvec3 eye = frame.views[pass].eyeInWorld.position;
        for (std::size_t i = 0; i < frame.meshes.size(); ++i)
            farthest[i] = glm::length(frames[i].origin - eye);
        std::stable_sort(order.begin(), order.end(),
                         [&](std::size_t a, std::size_t b) { return farthest[a] > farthest[b]; });
        for (int phase = 0; phase < (anyTranslucent ? 2 : 1); ++phase) {
            const bool blend = phase == 1;
            if (blend) {
                glEnable(GL_BLEND);
                // Colour over what is behind; the target's alpha stays what the points left.
                glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ZERO, GL_ONE);
                glDepthMask(GL_FALSE);
            } else {
                glDisable(GL_BLEND);
                glDepthMask(GL_TRUE);
            }
            for (std::size_t k = 0; k < frame.meshes.size(); ++k) {
                const std::size_t i = blend ? order[k] : k;
                const GpuMesh& m = *frame.meshes[i];
                if (!m.placement.visible || m.placement.opacity <= 0.0f) continue;
                glm::mat4 mv[2];
                for (std::size_t e = 0; e < count; ++e)
                    mv[e] = modelView(frame.views[pass + e], frames[i]);
                glProgramUniformMatrix4fv(program, kModelViewLocation, static_cast<GLsizei>(count),
                                          GL_FALSE, glm::value_ptr(mv[0]));
                glProgramUniform1i(program, kFlatLocation, m.model->hasNormals ? 0 : 1);
                m.vertexArray.bind();
                int boundMaterial = -1;
                for (std::size_t c = 0; c < m.model->chunks.size(); ++c) {
                    const mesh::Chunk& chunk = m.model->chunks[c];
                    if (translucent(m, chunk) != blend) continue;
                    if (static_cast<int>(chunk.material) != boundMaterial) {
                        boundMaterial = static_cast<int>(chunk.material);
                        const mesh::Material& mat = m.model->materials[chunk.material];
                        glm::vec4 color = mat.baseColor;
                        color.a *= m.placement.opacity;
                        glProgramUniform4fv(program, kBaseColorLocation, 1, glm::value_ptr(color));
                        const bool textured = mat.texture >= 0 &&
                                              mat.texture < static_cast<int>(m.textures.size()) &&
                                              m.textures[mat.texture];
                        glProgramUniform1i(program, kTexturedLocation, textured ? 1 : 0);
                        if (textured) glBindTextureUnit(0, m.textures[mat.texture].id());
                        glProgramUniform1f(
                            program, kAlphaCutoffLocation,
                            mat.alpha == mesh::AlphaMode::Mask ? mat.alphaCutoff : -1.0f);
                        glProgramUniform1i(program, kOpaqueLocation, blend ? 0 : 1);
                    }
                    const mesh::Lod& lod = chunk.lods[mLevels[i][c]];
                    glDrawElementsInstancedBaseVertex(
                        GL_TRIANGLES, static_cast<GLsizei>(lod.indexCount), GL_UNSIGNED_INT,
                        reinterpret_cast<const void*>(std::uintptr_t{lod.firstIndex} * 4),
                        instances, static_cast<GLint>(chunk.baseVertex));
                    frame.trianglesDrawn += std::uint64_t{lod.indexCount / 3} * count;
                }
            }
        }
    }
    glDisable(GL_BLEND);
    glDepthMask(GL_TRUE);
    glDisable(GL_CLIP_DISTANCE0);
    glBindTextureUnit(0, 0);
    glBindVertexArray(0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

}  // namespace pcvr::render::detail
