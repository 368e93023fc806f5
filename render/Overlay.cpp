#include "render/Overlay.h"

#include "core/Log.h"
#include "render/detail/SdfFont.h"

#include <glm/gtc/type_ptr.hpp>

#include <optional>

namespace pcvr::render {

namespace {

struct Vertex {
    glm::vec3 position;  ///< eye-relative, in the eye's frame
    glm::vec4 color;
    glm::vec2 uv;
};

constexpr GLint kProjectionLocation = 0;
constexpr GLint kModeLocation = 1;
constexpr GLint kVignetteLocation = 2;
constexpr double kTowardEye = 0.99;
/** Lines are drawn at least this many pixels wide. */
constexpr double kMinLinePx = 1.5;

}  // namespace

struct OverlayRenderer::Impl {
    gl::Program program;
    gl::VertexArray vertexArray;
    gl::Buffer buffer;
    std::size_t capacity = 0;  ///< vertices buffer holds
    gl::Framebuffer framebuffer;
    std::optional<detail::SdfFont> font;
    gl::Texture atlas;
    bool fontFailed = false;
    GpuTimer timer;
    std::vector<PassTime> times;

    void upload(const std::vector<Vertex>& vertices) {
        if (vertices.size() > capacity) {
            capacity = std::max<std::size_t>(vertices.size(), 2 * capacity);
            buffer = gl::Buffer::create(capacity * sizeof(Vertex), nullptr, GL_DYNAMIC_STORAGE_BIT);
            vertexArray.bindBuffer(0, buffer, 0, sizeof(Vertex));
            vertexArray.attribute(0, 0, 3, GL_FLOAT, false, offsetof(Vertex, position));
            vertexArray.attribute(1, 0, 4, GL_FLOAT, false, offsetof(Vertex, color));
            vertexArray.attribute(2, 0, 2, GL_FLOAT, false, offsetof(Vertex, uv));
        }
        if (!vertices.empty()) buffer.update(0, vertices.size() * sizeof(Vertex), vertices.data());
    }

    bool loadFont() {
        if (font) return true;
        if (fontFailed) return false;
        auto f = detail::loadSdfFont(detail::defaultFontPath());
        if (!f) {
            logWarn("labels are not drawn: " + f.error().message());
            fontFailed = true;
            return false;
        }
        font = std::move(f).value();
        atlas = gl::Texture::create2D(GL_R8, font->width, font->height);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glTextureSubImage2D(atlas.id(), 0, 0, 0, font->width, font->height, GL_RED,
                            GL_UNSIGNED_BYTE, font->atlas.data());
        glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
        glTextureParameteri(atlas.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTextureParameteri(atlas.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        return true;
    }
};

OverlayRenderer::OverlayRenderer() : mImpl(std::make_unique<Impl>()) {}
OverlayRenderer::~OverlayRenderer() = default;

Result<std::unique_ptr<OverlayRenderer>> OverlayRenderer::create() {
    std::unique_ptr<OverlayRenderer> r(new OverlayRenderer());
    auto program = gl::Program::fromEmbedded(
        {{GL_VERTEX_SHADER, "overlay.vert"}, {GL_FRAGMENT_SHADER, "overlay.frag"}});
    if (!program) return program.error();
    r->mImpl->program = std::move(program).value();
    r->mImpl->vertexArray = gl::VertexArray::create();
    r->mImpl->framebuffer = gl::Framebuffer::create();
    return r;
}

bool OverlayRenderer::hasFont() const {
    return mImpl->font.has_value();
}

std::vector<PassTime> OverlayRenderer::lastTimes() const {
    return mImpl->times;
}

void OverlayRenderer::draw(std::span<const View> views, const StereoRenderer& renderer,
                           const OverlayScene& scene) {
    Impl& m = *mImpl;
    const bool labels = !scene.labels.empty() && m.loadFont();
    const bool geometry = !scene.lines.empty() || !scene.triangles.empty();
    const bool solids = !scene.solids.empty();
    const bool vignette = scene.vignette > 0.0;
    const bool panel = scene.panel.has_value();
    const bool panelText = panel && m.loadFont();
    if (!labels && !geometry && !solids && !vignette && !panel) return;

    // Per view: the geometry relative to the eye, in the eye's frame (formed in double), then
    // the labels' glyph quads facing that eye, then the vignette's triangle.
    struct Ranges {
        GLint solidFirst = 0, solidCount = 0, geometryFirst = 0, geometryCount = 0, labelFirst = 0,
              labelCount = 0, vignetteFirst = 0, panelFirst = 0, panelCount = 0, panelTextFirst = 0,
              panelTextCount = 0;
    };
    std::vector<Vertex> vertices;
    std::vector<Ranges> ranges(views.size());
    for (std::size_t v = 0; v < views.size(); ++v) {
        const View& view = views[v];
        const glm::dvec3 eye = view.eyeInWorld.position;
        const glm::dquat toEye = glm::conjugate(view.eyeInWorld.orientation);
        // Drawn 1 % nearer the eye than they are, which projects them onto the same pixels but
        // in front of the points they lie on (a polygon picked on a wall is on its points).
        const auto local = [&](const glm::dvec3& p) {
            return glm::vec3(toEye * (p - eye) * kTowardEye);
        };
        const auto push = [&](const glm::dvec3& p, const glm::vec4& c, glm::vec2 uv = {}) {
            vertices.push_back({local(p), c, uv});
        };
        Ranges& r = ranges[v];
        // The solids where they are (their depth is the points'): not moved toward the eye.
        r.solidFirst = static_cast<GLint>(vertices.size());
        for (const OverlayScene::Triangle& t : scene.solids)
            for (const glm::dvec3& p : t.p)
                vertices.push_back({glm::vec3(toEye * (p - eye)), t.color, {}});
        r.solidCount = static_cast<GLint>(vertices.size()) - r.solidFirst;
        r.geometryFirst = static_cast<GLint>(vertices.size());
        for (const OverlayScene::Triangle& t : scene.triangles)
            for (const glm::dvec3& p : t.p) push(p, t.color);
        // At least kMinLinePx wide, so that a thin line never falls between pixel centres.
        const double perM =
            std::max(scene.lineWidthPerM,
                     kMinLinePx * (view.fov.right - view.fov.left) / std::max(1, view.width));
        for (const OverlayScene::Line& l : scene.lines) {
            // Across the line and the sight line at each end, as wide as that end is far.
            const auto across = [&](const glm::dvec3& p) {
                const glm::dvec3 side = glm::cross(l.b - l.a, p - eye);
                const double len = glm::length(side);
                return len > 0.0 ? side / len * (0.5 * perM * glm::length(p - eye))
                                 : glm::dvec3(0.0);
            };
            const glm::dvec3 sa = across(l.a);
            const glm::dvec3 sb = across(l.b);
            if (sa == glm::dvec3(0.0) && sb == glm::dvec3(0.0)) continue;
            push(l.a - sa, l.color);
            push(l.b - sb, l.color);
            push(l.b + sb, l.color);
            push(l.a - sa, l.color);
            push(l.b + sb, l.color);
            push(l.a + sa, l.color);
        }
        r.geometryCount = static_cast<GLint>(vertices.size()) - r.geometryFirst;
        // Glyph quads of text from the pen (on the baseline), heightM tall, along right and up.
        const auto text = [&](glm::dvec3 pen, const glm::dvec3& right, const glm::dvec3& up,
                              double heightM, const std::string& chars, const glm::vec4& color) {
            const detail::SdfFont& f = *m.font;
            const glm::vec2 texel(1.0f / f.width, 1.0f / f.height);
            const double s = heightM / f.pixelSize;  // metres per font pixel
            for (char c : chars) {
                const detail::SdfFont::Glyph& g = f.glyph(c);
                if (g.size.x > 0) {
                    const glm::dvec3 tl = pen + right * (g.bearing.x * s) + up * (g.bearing.y * s);
                    const glm::dvec3 w = right * (g.size.x * s);
                    const glm::dvec3 h = -up * (g.size.y * s);
                    const glm::vec2 uv0 = glm::vec2(g.atlasPos) * texel;
                    const glm::vec2 uv1 = glm::vec2(g.atlasPos + g.size) * texel;
                    push(tl, color, uv0);
                    push(tl + h, color, {uv0.x, uv1.y});
                    push(tl + h + w, color, uv1);
                    push(tl, color, uv0);
                    push(tl + h + w, color, uv1);
                    push(tl + w, color, {uv1.x, uv0.y});
                }
                pen += right * (g.advance * s);
            }
        };
        r.labelFirst = static_cast<GLint>(vertices.size());
        if (labels) {
            const glm::dvec3 right = view.eyeInWorld.orientation * glm::dvec3(1, 0, 0);
            const glm::dvec3 up = view.eyeInWorld.orientation * glm::dvec3(0, 1, 0);
            for (const OverlayScene::Label& l : scene.labels) {
                const double s = l.heightM / m.font->pixelSize;
                text(l.anchor - right * (0.5 * m.font->advance(l.text) * s), right, up, l.heightM,
                     l.text, l.color);
            }
        }
        r.labelCount = static_cast<GLint>(vertices.size()) - r.labelFirst;
        r.vignetteFirst = static_cast<GLint>(vertices.size());
        for (const glm::vec2 p : {glm::vec2(-1, -1), glm::vec2(3, -1), glm::vec2(-1, 3)})
            vertices.push_back({glm::vec3(p, 0.0f), glm::vec4(0.0f), p});
        // The panel in its own plane (not facing each eye), so both eyes see one quad: its
        // background, the highlighted row's bar, then the rows' text.
        r.panelFirst = static_cast<GLint>(vertices.size());
        if (panel) {
            const OverlayScene::Panel& p = *scene.panel;
            const auto quad = [&](const glm::dvec3& tl, double w, double h, const glm::vec4& c) {
                const glm::dvec3 x = p.right * w;
                const glm::dvec3 y = p.down * h;
                for (const glm::dvec3& q : {tl, tl + y, tl + x + y, tl, tl + x + y, tl + x})
                    push(q, c);
            };
            const double rowsM = p.rowHeightM * static_cast<double>(p.rows.size());
            const double padM = 0.25 * p.rowHeightM;
            quad(p.topLeft, p.widthM, rowsM + 2.0 * padM, p.background);
            if (p.highlighted >= 0 && p.highlighted < static_cast<int>(p.rows.size()))
                quad(p.topLeft + p.down * (padM + p.highlighted * p.rowHeightM), p.widthM,
                     p.rowHeightM, p.highlight);
            r.panelCount = static_cast<GLint>(vertices.size()) - r.panelFirst;
            r.panelTextFirst = static_cast<GLint>(vertices.size());
            if (panelText) {
                const glm::dvec3 up = -p.down;
                for (std::size_t i = 0; i < p.rows.size(); ++i) {
                    // The baseline a fifth of the row above its bottom; text 70 % of the row.
                    const glm::dvec3 pen = p.topLeft + p.right * (2.0 * padM) +
                                           p.down * (padM + (i + 0.8) * p.rowHeightM);
                    text(pen, p.right, up, 0.7 * p.rowHeightM, p.rows[i], p.text);
                }
            }
            r.panelTextCount = static_cast<GLint>(vertices.size()) - r.panelTextFirst;
        }
    }
    m.upload(vertices);

    const GLuint program = m.program.id();
    m.timer.beginFrame();
    m.program.use();
    m.vertexArray.bind();
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
    glDisable(GL_CULL_FACE);
    glProgramUniform1f(program, kVignetteLocation, static_cast<float>(scene.vignette));
    const auto eachView = [&](const char* pass, auto&& body) {
        m.timer.begin(pass);
        glPushDebugGroup(GL_DEBUG_SOURCE_APPLICATION, 0, -1, pass);
        for (std::size_t v = 0; v < views.size(); ++v) {
            const GLuint color = renderer.colorTexture(static_cast<int>(v));
            const GLuint depth = renderer.depthTexture(static_cast<int>(v));
            if (color == 0 || depth == 0) continue;
            m.framebuffer.attach(GL_COLOR_ATTACHMENT0, color);
            m.framebuffer.attach(GL_DEPTH_ATTACHMENT, depth);
            m.framebuffer.bind();
            glViewport(0, 0, views[v].width, views[v].height);
            const glm::mat4 projection = reverseZProjection(views[v].fov, views[v].nearM);
            glProgramUniformMatrix4fv(program, kProjectionLocation, 1, GL_FALSE,
                                      glm::value_ptr(projection));
            body(ranges[v]);
        }
        glPopDebugGroup();
        m.timer.end();
    };
    if (solids) {
        glDisable(GL_BLEND);
        glDepthMask(GL_TRUE);
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_GREATER);  // reverse-Z: in front of the points and of itself
        glProgramUniform1i(program, kModeLocation, 0);
        eachView("controllers",
                 [](const Ranges& r) { glDrawArrays(GL_TRIANGLES, r.solidFirst, r.solidCount); });
        glEnable(GL_BLEND);
        glDepthMask(GL_FALSE);
    }
    if (geometry) {
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_GREATER);  // reverse-Z: nearer than the points
        glProgramUniform1i(program, kModeLocation, 0);
        eachView("overlay", [](const Ranges& r) {
            glDrawArrays(GL_TRIANGLES, r.geometryFirst, r.geometryCount);
        });
    }
    glDisable(GL_DEPTH_TEST);
    if (labels) {
        glProgramUniform1i(program, kModeLocation, 1);
        glBindTextureUnit(0, m.atlas.id());
        eachView("labels",
                 [](const Ranges& r) { glDrawArrays(GL_TRIANGLES, r.labelFirst, r.labelCount); });
    }
    if (vignette) {
        glProgramUniform1i(program, kModeLocation, 2);
        eachView("vignette",
                 [](const Ranges& r) { glDrawArrays(GL_TRIANGLES, r.vignetteFirst, 3); });
    }
    if (panel) {
        eachView("menu", [&](const Ranges& r) {
            glProgramUniform1i(program, kModeLocation, 0);
            glDrawArrays(GL_TRIANGLES, r.panelFirst, r.panelCount);
            if (r.panelTextCount == 0) return;
            glProgramUniform1i(program, kModeLocation, 1);
            glBindTextureUnit(0, m.atlas.id());
            glDrawArrays(GL_TRIANGLES, r.panelTextFirst, r.panelTextCount);
        });
    }
    glDisable(GL_BLEND);
    glDepthMask(GL_TRUE);
    glBindVertexArray(0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    m.framebuffer.attach(GL_COLOR_ATTACHMENT0, 0u);
    m.framebuffer.attach(GL_DEPTH_ATTACHMENT, 0u);
    m.timer.endFrame();
    const auto& timed = renderer.settings().syncGpuTimes ? m.timer.waitAll() : m.timer.latest();
    m.times = timed ? timed->passes : std::vector<PassTime>{};
}

}  // namespace pcvr::render
