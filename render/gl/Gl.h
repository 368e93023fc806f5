#pragma once
// Thin RAII wrappers over GL 4.5 objects, made with direct state access. Each owns one GL name,
// is move-only, and must be destroyed while the context that made it is current.

#include "core/Result.h"

#include <epoxy/gl.h>

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace pcvr::gl {

/** Owns one GL name; Deleter is a function that deletes it. Default-constructed holds 0. */
template <void (*Deleter)(GLuint)>
class GlName {
  public:
    GlName() = default;
    explicit GlName(GLuint id) : mId(id) {}
    ~GlName() { reset(); }
    GlName(GlName&& o) noexcept : mId(std::exchange(o.mId, 0)) {}
    GlName& operator=(GlName&& o) noexcept {
        if (this != &o) {
            reset();
            mId = std::exchange(o.mId, 0);
        }
        return *this;
    }
    GlName(const GlName&) = delete;
    GlName& operator=(const GlName&) = delete;

    GLuint id() const { return mId; }
    explicit operator bool() const { return mId != 0; }
    void reset() {
        if (mId) Deleter(mId);
        mId = 0;
    }
    /** Gives up ownership without deleting (the context is gone or not current); returns the
     *  name, now held by no one. */
    GLuint release() { return std::exchange(mId, 0); }

  private:
    GLuint mId = 0;
};

namespace detail {
void deleteBuffer(GLuint id);
void deleteVertexArray(GLuint id);
void deleteTexture(GLuint id);
void deleteFramebuffer(GLuint id);
void deleteProgram(GLuint id);
void deleteQuery(GLuint id);
}  // namespace detail

/** Immutable-storage buffer (glNamedBufferStorage). */
class Buffer {
  public:
    Buffer() = default;
    /** bytes > 0; data may be null (contents undefined); flags as for glNamedBufferStorage
     *  (GL_DYNAMIC_STORAGE_BIT to allow update()). */
    static Buffer create(std::size_t bytes, const void* data, GLbitfield flags = 0);
    /** Writes bytes at offset; needs GL_DYNAMIC_STORAGE_BIT and offset + bytes <= size(). */
    void update(std::size_t offset, std::size_t bytes, const void* data);

    GLuint id() const { return mName.id(); }
    std::size_t size() const { return mBytes; }
    explicit operator bool() const { return bool(mName); }

  private:
    GlName<detail::deleteBuffer> mName;
    std::size_t mBytes = 0;
};

/** A vertex array object with attribute formats set through DSA. */
class VertexArray {
  public:
    VertexArray() = default;
    static VertexArray create();
    /** Binds buffer to binding point `binding` with the given byte offset and stride. */
    void bindBuffer(GLuint binding, const Buffer& buffer, std::size_t offset, GLsizei stride);
    /** Float attribute: `size` components of `type` at relativeOffset bytes in binding's element;
     *  integer types are normalised to [0,1] (unsigned) when normalized is true. */
    void attribute(GLuint index, GLuint binding, GLint size, GLenum type, bool normalized,
                   GLuint relativeOffset);
    void bind() const { glBindVertexArray(mName.id()); }

    GLuint id() const { return mName.id(); }

  private:
    GlName<detail::deleteVertexArray> mName;
};

/** An immutable 2D texture with one mip level (glTextureStorage2D). */
class Texture {
  public:
    Texture() = default;
    /** width, height > 0; internalFormat sized (GL_RGBA8, GL_DEPTH_COMPONENT32F, ...). Nearest
     *  filtering, clamped to edge. */
    static Texture create2D(GLenum internalFormat, int width, int height);
    /** A texture that models sample: every mip level down to 1 x 1 (fill level 0, then
     *  glGenerateTextureMipmap), trilinear filtering, repeating (glTF's default wrap). */
    static Texture createMipmapped2D(GLenum internalFormat, int width, int height);
    /** A GL_TEXTURE_2D_MULTISAMPLE of samples (>= 2) per pixel, fixed sample locations; a
     *  framebuffer target to draw into and blit (resolve) from. */
    static Texture create2DMultisample(GLenum internalFormat, int width, int height, int samples);

    GLuint id() const { return mName.id(); }
    int width() const { return mWidth; }
    int height() const { return mHeight; }
    GLenum format() const { return mFormat; }
    explicit operator bool() const { return bool(mName); }
    /** Lets go of the texture without deleting it (GlName::release()). */
    void release() {
        mName.release();
        *this = Texture();
    }

  private:
    static Texture adopt(GLuint id, GLenum internalFormat, int width, int height);

    GlName<detail::deleteTexture> mName;
    int mWidth = 0;
    int mHeight = 0;
    GLenum mFormat = 0;
};

/** A framebuffer object; textures attached through DSA. */
class Framebuffer {
  public:
    Framebuffer() = default;
    static Framebuffer create();
    /** Attaches level 0 of texture at attachment (GL_COLOR_ATTACHMENT0, GL_DEPTH_ATTACHMENT...). */
    void attach(GLenum attachment, const Texture& texture);
    /** Attaches level 0 of a texture owned elsewhere (GL name; 0 detaches). */
    void attach(GLenum attachment, GLuint texture);
    /** Draw buffers for colour attachments, in fragment output order. */
    void drawBuffers(const std::vector<GLenum>& attachments);
    /** Error unless glCheckNamedFramebufferStatus says complete; `name` labels the error. */
    Status checkComplete(const std::string& name) const;
    void bind() const { glBindFramebuffer(GL_FRAMEBUFFER, mName.id()); }

    GLuint id() const { return mName.id(); }
    explicit operator bool() const { return bool(mName); }
    /** Lets go of the framebuffer without deleting it (GlName::release()). */
    void release() { mName.release(); }

  private:
    GlName<detail::deleteFramebuffer> mName;
};

/** One stage of a program: its GL type, a name for messages (the file name) and GLSL text that
 *  starts with a `#version` line. */
struct ShaderSource {
    GLenum stage = GL_VERTEX_SHADER;
    std::string name;
    std::string text;
};

/** `#define NAME VALUE` lines inserted after `#version`; VALUE may be empty. */
using ShaderDefines = std::vector<std::pair<std::string, std::string>>;

/** text with one `#define` line per entry inserted after its `#version` line, followed by a
 *  `#line` directive so that compiler messages keep the file's own line numbers. BadInput error
 *  (file = name) when text has no `#version` line. */
Result<std::string> injectDefines(const std::string& name, const std::string& text,
                                  const ShaderDefines& defines);

/** A linked GLSL program. */
/** The text of embedded shader file name with each line `#include "OTHER"` replaced by OTHER's
 *  text (one level) and a #line directive after it, so compile messages keep the file's own
 *  line numbers. Error naming the file when it, or a file it includes, was not embedded. */
Result<std::string> embeddedText(const std::string& name);

class Program {
  public:
    Program() = default;
    /** Compiles every stage (defines injected), links. On failure the Error names the shader
     *  (file) and the step ("compile", "link") and carries the full info log (what). */
    static Result<Program> build(const std::vector<ShaderSource>& stages,
                                 const ShaderDefines& defines = {});
    /** build() from shader files embedded from shaders/ (e.g. {GL_VERTEX_SHADER, "points.vert"}),
     *  each line `#include "NAME"` replaced by embedded file NAME (embeddedText). Error when a
     *  file was not embedded. */
    static Result<Program> fromEmbedded(const std::vector<std::pair<GLenum, std::string>>& files,
                                        const ShaderDefines& defines = {});

    void use() const { glUseProgram(mName.id()); }
    GLuint id() const { return mName.id(); }
    /** glGetUniformLocation; -1 when the uniform is absent or optimised out. */
    GLint uniformLocation(const char* name) const;
    explicit operator bool() const { return bool(mName); }

  private:
    GlName<detail::deleteProgram> mName;
};

/** One query object of a target (GL_TIME_ELAPSED, GL_SAMPLES_PASSED, ...). */
class Query {
  public:
    Query() = default;
    static Query create(GLenum target);

    GLuint id() const { return mName.id(); }
    GLenum target() const { return mTarget; }
    /** True when the result can be read without waiting. */
    bool available() const;
    /** The result, waiting for the GPU if need be. */
    GLuint64 result() const;

  private:
    GlName<detail::deleteQuery> mName;
    GLenum mTarget = 0;
};

}  // namespace pcvr::gl
