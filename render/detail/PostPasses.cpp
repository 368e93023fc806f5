#include "render/detail/PostPasses.h"

#include <algorithm>
#include <glm/gtc/type_ptr.hpp>
#include <string>
#include <utility>

namespace pcvr::render::detail {

Result<gl::Program> EffectPass::program(const char* fragment) {
    return gl::Program::fromEmbedded(
        {{GL_VERTEX_SHADER, "fullscreen.vert"}, {GL_FRAGMENT_SHADER, fragment}});
}

void EffectPass::draw(const gl::Program& program, const View& view, const ViewTarget& src,
                      const gl::Framebuffer& dst, int width, int height) const {
    program.use();
    glProgramUniform1f(program.id(), 0, static_cast<float>(view.nearM));
    glBindTextureUnit(0, src.color.id());
    glBindTextureUnit(1, src.depth.id());
    dst.bind();
    glViewport(0, 0, width, height);
    mEmpty.bind();
    glDrawArrays(GL_TRIANGLES, 0, 3);
}

void EffectPass::execute(FrameContext& frame) {
    // Depth is written through gl_FragDepth, which needs the depth test on (it always passes).
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_ALWAYS);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    glDisable(GL_SCISSOR_TEST);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    for (std::size_t v = 0; v < frame.targets.size() && v < frame.scratch.size(); ++v) {
        ViewTarget& target = frame.targets[v];
        ViewTarget& scratch = frame.scratch[v];
        if (!target.valid() || scratch.width != target.width || scratch.height != target.height)
            continue;
        if (run(v, frame.views[v], target, scratch)) std::swap(target, scratch);
    }
    for (GLuint unit = 0; unit < 3; ++unit) glBindTextureUnit(unit, 0);
    glBindVertexArray(0);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

namespace {

/** An effect of one program: one full-screen pass from target into scratch, or (separable) two
 *  one-dimensional passes, rows into scratch and columns back into target. */
class OneProgramPass : public EffectPass {
  public:
    OneProgramPass(const EffectSettings& settings, const char* fragment, bool separable)
        : EffectPass(settings), mFragment(fragment), mSeparable(separable) {}
    Status setup() override {
        auto p = program(mFragment);
        if (!p) return p.error();
        mProgram = std::move(p).value();
        mEmpty = gl::VertexArray::create();
        setUniforms(mProgram.id());
        return Ok{};
    }

  protected:
    virtual void setUniforms(GLuint program) const = 0;
    bool run(std::size_t, const View& view, ViewTarget& target, ViewTarget& scratch) override {
        if (!mSeparable) {
            draw(mProgram, view, target, scratch.framebuffer, target.width, target.height);
            return true;
        }
        constexpr GLint kStep = 1;
        glProgramUniform2i(mProgram.id(), kStep, 1, 0);
        draw(mProgram, view, target, scratch.framebuffer, target.width, target.height);
        glProgramUniform2i(mProgram.id(), kStep, 0, 1);
        draw(mProgram, view, scratch, target.framebuffer, target.width, target.height);
        return false;
    }

  private:
    const char* mFragment;
    bool mSeparable;
    gl::Program mProgram;
};

class FillPass final : public OneProgramPass {
  public:
    explicit FillPass(const EffectSettings& s) : OneProgramPass(s, "fill.frag", true) {}

  protected:
    void setUniforms(GLuint p) const override {
        const FillEffect& f = mSettings.fill;
        glProgramUniform1i(p, 2, f.radiusPx);
        glProgramUniform1f(p, 3, static_cast<float>(f.depthThreshold));
        glProgramUniform1i(p, 4, f.minNeighbors);
    }
};

class BlurPass final : public OneProgramPass {
  public:
    explicit BlurPass(const EffectSettings& s) : OneProgramPass(s, "blur.frag", true) {}

  protected:
    void setUniforms(GLuint p) const override {
        glProgramUniform1i(p, 2, mSettings.blur.radiusPx);
        glProgramUniform1f(p, 3, static_cast<float>(mSettings.blur.depthSigma));
    }
};

class EdlPass final : public OneProgramPass {
  public:
    explicit EdlPass(const EffectSettings& s) : OneProgramPass(s, "edl.frag", false) {}

  protected:
    void setUniforms(GLuint p) const override {
        const EdlEffect& e = mSettings.edl;
        glProgramUniform1f(p, 1, static_cast<float>(300.0 * e.strength));
        glProgramUniform1f(p, 2, static_cast<float>(e.radiusPx));
        glProgramUniform1i(p, 3, e.neighbors);
    }
};

class EdgesPass final : public OneProgramPass {
  public:
    explicit EdgesPass(const EffectSettings& s) : OneProgramPass(s, "edges.frag", false) {}

  protected:
    void setUniforms(GLuint p) const override {
        const EdgesEffect& e = mSettings.edges;
        glProgramUniform1f(p, 1, static_cast<float>(e.threshold));
        glProgramUniform1f(p, 2, static_cast<float>(e.strength));
        glProgramUniform1i(p, 3, e.widthPx);
        glProgramUniform3fv(p, 4, 1, glm::value_ptr(e.color));
    }
};

/** Occlusion into a one-channel target per view, blurred there (rows, then columns with the
 *  composite), the composite written into scratch. */
class SsaoPass final : public EffectPass {
  public:
    explicit SsaoPass(const EffectSettings& s) : EffectPass(s) {}
    Status setup() override {
        auto occlusion = program("ssao.frag");
        if (!occlusion) return occlusion.error();
        mOcclusion = std::move(occlusion).value();
        auto blur = program("ssao_blur.frag");
        if (!blur) return blur.error();
        mBlur = std::move(blur).value();
        mEmpty = gl::VertexArray::create();
        const SsaoEffect& s = mSettings.ssao;
        glProgramUniform1i(mOcclusion.id(), 2, s.samples);
        glProgramUniform1f(mOcclusion.id(), 3, static_cast<float>(s.radiusM));
        glProgramUniform1i(mBlur.id(), 2, s.blurPx);
        glProgramUniform1f(mBlur.id(), 3, static_cast<float>(s.strength));
        return Ok{};
    }
    std::size_t targetBytes() const override {
        std::size_t bytes = 0;
        for (const Buffers& b : mBuffers)
            bytes += 2 * static_cast<std::size_t>(b.width) * b.height;  // two R8 textures
        return bytes;
    }

  protected:
    bool run(std::size_t viewIndex, const View& view, ViewTarget& target,
             ViewTarget& scratch) override {
        Buffers& b = buffersFor(viewIndex, target);
        const FovTangents& f = view.fov;
        glProgramUniform4f(mOcclusion.id(), 1, static_cast<float>(f.left),
                           static_cast<float>(f.right), static_cast<float>(f.down),
                           static_cast<float>(f.up));
        draw(mOcclusion, view, target, b.framebuffer[0], target.width, target.height);
        int source = 0;
        glProgramUniform1i(mBlur.id(), 4, 0);
        if (mSettings.ssao.blurPx > 0) {
            glProgramUniform2i(mBlur.id(), 1, 1, 0);
            glBindTextureUnit(2, b.occlusion[0].id());
            draw(mBlur, view, target, b.framebuffer[1], target.width, target.height);
            source = 1;
        }
        glProgramUniform1i(mBlur.id(), 4, 1);
        glProgramUniform2i(mBlur.id(), 1, 0, 1);
        glBindTextureUnit(2, b.occlusion[source].id());
        draw(mBlur, view, target, scratch.framebuffer, target.width, target.height);
        return true;
    }

  private:
    struct Buffers {
        int width = 0;
        int height = 0;
        gl::Texture occlusion[2];
        gl::Framebuffer framebuffer[2];
    };

    /** View index's occlusion textures, (re)made when its size changed. */
    Buffers& buffersFor(std::size_t index, const ViewTarget& target) {
        if (mBuffers.size() <= index) mBuffers.resize(index + 1);
        Buffers& b = mBuffers[index];
        if (b.width != target.width || b.height != target.height) {
            b.width = target.width;
            b.height = target.height;
            for (int i = 0; i < 2; ++i) {
                b.occlusion[i] = gl::Texture::create2D(GL_R8, b.width, b.height);
                b.framebuffer[i] = gl::Framebuffer::create();
                b.framebuffer[i].attach(GL_COLOR_ATTACHMENT0, b.occlusion[i]);
                b.framebuffer[i].drawBuffers({GL_COLOR_ATTACHMENT0});
            }
        }
        return b;
    }

    gl::Program mOcclusion;
    gl::Program mBlur;
    std::vector<Buffers> mBuffers;
};

}  // namespace

std::unique_ptr<EffectPass> makeEffectPass(const EffectSettings& settings) {
    switch (settings.kind) {
        case EffectKind::Fill:
            return std::make_unique<FillPass>(settings);
        case EffectKind::Edl:
            return std::make_unique<EdlPass>(settings);
        case EffectKind::Ssao:
            return std::make_unique<SsaoPass>(settings);
        case EffectKind::Blur:
            return std::make_unique<BlurPass>(settings);
        case EffectKind::Edges:
            return std::make_unique<EdgesPass>(settings);
    }
    return nullptr;
}

}  // namespace pcvr::render::detail
