#include "render/gl/Gl.h"

#include "shaders/Embedded.h"

#include <algorithm>
#include <cassert>

namespace pcvr::gl {

namespace detail {
void deleteBuffer(GLuint id) {
    glDeleteBuffers(1, &id);
}
void deleteVertexArray(GLuint id) {
    glDeleteVertexArrays(1, &id);
}
void deleteTexture(GLuint id) {
    glDeleteTextures(1, &id);
}
void deleteFramebuffer(GLuint id) {
    glDeleteFramebuffers(1, &id);
}
void deleteProgram(GLuint id) {
    glDeleteProgram(id);
}
void deleteQuery(GLuint id) {
    glDeleteQueries(1, &id);
}
}  // namespace detail

Buffer Buffer::create(std::size_t bytes, const void* data, GLbitfield flags) {
    assert(bytes > 0);
    GLuint id = 0;
    glCreateBuffers(1, &id);
    glNamedBufferStorage(id, static_cast<GLsizeiptr>(bytes), data, flags);
    Buffer b;
    b.mName = GlName<detail::deleteBuffer>(id);
    b.mBytes = bytes;
    return b;
}

void Buffer::update(std::size_t offset, std::size_t bytes, const void* data) {
    assert(offset + bytes <= mBytes);
    glNamedBufferSubData(mName.id(), static_cast<GLintptr>(offset), static_cast<GLsizeiptr>(bytes),
                         data);
}

VertexArray VertexArray::create() {
    GLuint id = 0;
    glCreateVertexArrays(1, &id);
    VertexArray v;
    v.mName = GlName<detail::deleteVertexArray>(id);
    return v;
}

void VertexArray::bindBuffer(GLuint binding, const Buffer& buffer, std::size_t offset,
                             GLsizei stride) {
    glVertexArrayVertexBuffer(mName.id(), binding, buffer.id(), static_cast<GLintptr>(offset),
                              stride);
}

void VertexArray::attribute(GLuint index, GLuint binding, GLint size, GLenum type, bool normalized,
                            GLuint relativeOffset) {
    glEnableVertexArrayAttrib(mName.id(), index);
    glVertexArrayAttribFormat(mName.id(), index, size, type, normalized ? GL_TRUE : GL_FALSE,
                              relativeOffset);
    glVertexArrayAttribBinding(mName.id(), index, binding);
}

Texture Texture::create2DMultisample(GLenum internalFormat, int width, int height, int samples) {
    assert(width > 0 && height > 0 && samples >= 2);
    GLuint id = 0;
    glCreateTextures(GL_TEXTURE_2D_MULTISAMPLE, 1, &id);
    glTextureStorage2DMultisample(id, samples, internalFormat, width, height, GL_TRUE);
    return adopt(id, internalFormat, width, height);
}

Texture Texture::adopt(GLuint id, GLenum internalFormat, int width, int height) {
    Texture t;
    t.mName = GlName<detail::deleteTexture>(id);
    t.mWidth = width;
    t.mHeight = height;
    t.mFormat = internalFormat;
    return t;
}

Texture Texture::create2D(GLenum internalFormat, int width, int height) {
    assert(width > 0 && height > 0);
    GLuint id = 0;
    glCreateTextures(GL_TEXTURE_2D, 1, &id);
    glTextureStorage2D(id, 1, internalFormat, width, height);
    glTextureParameteri(id, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(id, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTextureParameteri(id, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTextureParameteri(id, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    return adopt(id, internalFormat, width, height);
}

Texture Texture::createMipmapped2D(GLenum internalFormat, int width, int height) {
    assert(width > 0 && height > 0);
    int levels = 1;
    while ((std::max(width, height) >> levels) > 0) ++levels;
    GLuint id = 0;
    glCreateTextures(GL_TEXTURE_2D, 1, &id);
    glTextureStorage2D(id, levels, internalFormat, width, height);
    glTextureParameteri(id, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTextureParameteri(id, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(id, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTextureParameteri(id, GL_TEXTURE_WRAP_T, GL_REPEAT);
    return adopt(id, internalFormat, width, height);
}

Framebuffer Framebuffer::create() {
    GLuint id = 0;
    glCreateFramebuffers(1, &id);
    Framebuffer f;
    f.mName = GlName<detail::deleteFramebuffer>(id);
    return f;
}

void Framebuffer::attach(GLenum attachment, const Texture& texture) {
    attach(attachment, texture.id());
}

void Framebuffer::attach(GLenum attachment, GLuint texture) {
    glNamedFramebufferTexture(mName.id(), attachment, texture, 0);
}

void Framebuffer::drawBuffers(const std::vector<GLenum>& attachments) {
    glNamedFramebufferDrawBuffers(mName.id(), static_cast<GLsizei>(attachments.size()),
                                  attachments.data());
}

Status Framebuffer::checkComplete(const std::string& name) const {
    const GLenum status = glCheckNamedFramebufferStatus(mName.id(), GL_FRAMEBUFFER);
    if (status == GL_FRAMEBUFFER_COMPLETE) return Ok{};
    return Error{ErrorKind::Other, name, "framebuffer",
                 "incomplete (status " + std::to_string(status) + ")"};
}

Result<std::string> injectDefines(const std::string& name, const std::string& text,
                                  const ShaderDefines& defines) {
    // #version must come before anything but comments and whitespace, so the block goes right
    // after that line; #line then restores the numbering of the file as written.
    std::size_t pos = 0;
    int line = 1;
    while (pos < text.size()) {
        const std::size_t end = text.find('\n', pos);
        const std::size_t lineEnd = end == std::string::npos ? text.size() : end;
        const std::string_view current(text.data() + pos, lineEnd - pos);
        const std::size_t first = current.find_first_not_of(" \t");
        if (first != std::string_view::npos && current.substr(first).starts_with("#version")) {
            std::string block;
            for (const auto& [key, value] : defines)
                block += "#define " + key + (value.empty() ? "" : " " + value) + "\n";
            block += "#line " + std::to_string(line + 1) + "\n";
            std::string out = text.substr(0, lineEnd);
            out += "\n" + block;
            if (end != std::string::npos) out += text.substr(end + 1);
            return out;
        }
        if (end == std::string::npos) break;
        pos = end + 1;
        ++line;
    }
    return badInput(name, "", "no #version line");
}

namespace {

/** A shader's or program's info log (getIv and getLog: glGetShaderiv and glGetShaderInfoLog,
 *  or the program ones), without trailing NULs and newlines. */
template <class GetIv, class GetLog>
std::string infoLog(GLuint object, GetIv getIv, GetLog getLog) {
    GLint length = 0;
    getIv(object, GL_INFO_LOG_LENGTH, &length);
    std::string log(static_cast<std::size_t>(length > 0 ? length : 0), '\0');
    if (length > 0) getLog(object, length, nullptr, log.data());
    while (!log.empty() && (log.back() == '\0' || log.back() == '\n')) log.pop_back();
    return log;
}

std::string shaderInfoLog(GLuint shader) {
    return infoLog(shader, glGetShaderiv, glGetShaderInfoLog);
}

std::string programInfoLog(GLuint program) {
    return infoLog(program, glGetProgramiv, glGetProgramInfoLog);
}

}  // namespace

Result<Program> Program::build(const std::vector<ShaderSource>& stages,
                               const ShaderDefines& defines) {
    Program p;
    p.mName = GlName<detail::deleteProgram>(glCreateProgram());
    std::vector<GLuint> shaders;
    auto cleanup = [&shaders] {
        for (GLuint s : shaders) glDeleteShader(s);
    };
    std::string names;
    for (const ShaderSource& stage : stages) {
        Result<std::string> text = injectDefines(stage.name, stage.text, defines);
        if (!text) {
            cleanup();
            return text.error();
        }
        const GLuint shader = glCreateShader(stage.stage);
        shaders.push_back(shader);
        const char* source = text->c_str();
        glShaderSource(shader, 1, &source, nullptr);
        glCompileShader(shader);
        GLint compiled = GL_FALSE;
        glGetShaderiv(shader, GL_COMPILE_STATUS, &compiled);
        if (!compiled) {
            Error e{ErrorKind::Other, stage.name, "compile", shaderInfoLog(shader)};
            cleanup();
            return e;
        }
        glAttachShader(p.mName.id(), shader);
        names += (names.empty() ? "" : "+") + stage.name;
    }
    glLinkProgram(p.mName.id());
    for (GLuint s : shaders) glDetachShader(p.mName.id(), s);
    cleanup();
    GLint linked = GL_FALSE;
    glGetProgramiv(p.mName.id(), GL_LINK_STATUS, &linked);
    if (!linked) return Error{ErrorKind::Other, names, "link", programInfoLog(p.mName.id())};
    return p;
}

Result<std::string> embeddedText(const std::string& name) {
    const char* text = shaders::find(name);
    if (!text) return Error{ErrorKind::Other, name, "", "shader not embedded in this build"};
    std::string out;
    std::string_view rest = text;
    int line = 0;
    while (!rest.empty()) {
        const std::size_t end = rest.find('\n');
        const std::string_view l = rest.substr(0, end);
        rest = end == std::string_view::npos ? std::string_view() : rest.substr(end + 1);
        ++line;
        constexpr std::string_view kInclude = "#include \"";
        if (l.starts_with(kInclude) && l.size() > kInclude.size() + 1 && l.back() == '"') {
            const std::string other(l.substr(kInclude.size(), l.size() - kInclude.size() - 1));
            const char* included = shaders::find(other);
            if (!included)
                return Error{ErrorKind::Other, name, "line " + std::to_string(line),
                             "includes " + other + ", which is not embedded in this build"};
            out += included;
            out += "\n#line " + std::to_string(line + 1) + "\n";
            continue;
        }
        out += l;
        out += '\n';
    }
    return out;
}

Result<Program> Program::fromEmbedded(const std::vector<std::pair<GLenum, std::string>>& files,
                                      const ShaderDefines& defines) {
    std::vector<ShaderSource> stages;
    for (const auto& [stage, name] : files) {
        auto text = embeddedText(name);
        if (!text) return text.error();
        stages.push_back(ShaderSource{stage, name, std::move(text).value()});
    }
    return build(stages, defines);
}

GLint Program::uniformLocation(const char* name) const {
    return glGetUniformLocation(mName.id(), name);
}

Query Query::create(GLenum target) {
    GLuint id = 0;
    glCreateQueries(target, 1, &id);
    Query q;
    q.mName = GlName<detail::deleteQuery>(id);
    q.mTarget = target;
    return q;
}

bool Query::available() const {
    GLuint ready = GL_FALSE;
    glGetQueryObjectuiv(mName.id(), GL_QUERY_RESULT_AVAILABLE, &ready);
    return ready == GL_TRUE;
}

GLuint64 Query::result() const {
    GLuint64 value = 0;
    glGetQueryObjectui64v(mName.id(), GL_QUERY_RESULT, &value);
    return value;
}

}  // namespace pcvr::gl
