#include "render/gl/Gl.h"
#include "tests/render/GlTest.h"

namespace pcvr::render::test {
namespace {

using namespace pcvr::gl;

using GlObjects = GlTest;

TEST(InjectDefines, BlockFollowsVersionAndKeepsLineNumbers) {
    const std::string text = "// header\n#version 450\nvoid main() {}\n";
    auto out = injectDefines("a.vert", text, {{"FOO", "1"}, {"BAR", ""}});
    ASSERT_TRUE(out.ok());
    EXPECT_EQ(*out,
              "// header\n#version 450\n#define FOO 1\n#define BAR\n#line 3\nvoid main() {}\n");
}

TEST(InjectDefines, MissingVersionIsBadInput) {
    auto out = injectDefines("b.frag", "void main() {}\n", {});
    ASSERT_FALSE(out.ok());
    EXPECT_EQ(out.error().kind, ErrorKind::BadInput);
    EXPECT_EQ(out.error().file, "b.frag");
}

TEST_F(GlObjects, CompileErrorCarriesInfoLogAndLine) {
    const std::string vert =
        "#version 450\nvoid main() {\n    gl_Position = vec4(0.0);\n"
        "    undeclaredThing = 1.0;\n}\n";
    auto program =
        Program::build({{GL_VERTEX_SHADER, "broken.vert", vert}}, {{"A", "1"}, {"B", "2"}});
    ASSERT_FALSE(program.ok());
    const Error& e = program.error();
    EXPECT_EQ(e.file, "broken.vert");
    EXPECT_EQ(e.where, "compile");
    EXPECT_NE(e.what.find("undeclaredThing"), std::string::npos) << e.what;
    // The error is on line 4 of the file as written, whatever the define block added.
    EXPECT_NE(e.what.find(":4("), std::string::npos) << e.what;
}

TEST_F(GlObjects, LinkErrorCarriesInfoLog) {
    const std::string vert =
        "#version 450\nlayout(location=0) out vec3 v;\n"
        "void main() { v = vec3(1.0); gl_Position = vec4(0.0); }\n";
    const std::string frag =
        "#version 450\nin vec4 w;\nlayout(location=0) out vec4 c;\n"
        "void main() { c = w; }\n";
    auto program =
        Program::build({{GL_VERTEX_SHADER, "a.vert", vert}, {GL_FRAGMENT_SHADER, "a.frag", frag}});
    // A fragment input that no stage writes is a link error in GLSL 4.50 core.
    ASSERT_FALSE(program.ok());
    EXPECT_EQ(program.error().where, "link");
    EXPECT_EQ(program.error().file, "a.vert+a.frag");
    EXPECT_FALSE(program.error().what.empty());
}

TEST_F(GlObjects, DefinesReachTheShader) {
    const std::string vert = "#version 450\nvoid main() { gl_Position = vec4(float(VALUE)); }\n";
    EXPECT_FALSE(Program::build({{GL_VERTEX_SHADER, "d.vert", vert}}).ok());
    auto program = Program::build({{GL_VERTEX_SHADER, "d.vert", vert}}, {{"VALUE", "3"}});
    EXPECT_TRUE(program.ok()) << program.error().message();
}

TEST_F(GlObjects, EmbeddedPointShadersBuild) {
    auto program = Program::fromEmbedded(
        {{GL_VERTEX_SHADER, "points.vert"}, {GL_FRAGMENT_SHADER, "points.frag"}});
    ASSERT_TRUE(program.ok()) << program.error().message();
    EXPECT_GE(program->uniformLocation("uModelViewProjection"), 0);
    auto missing = Program::fromEmbedded({{GL_VERTEX_SHADER, "no_such.vert"}});
    ASSERT_FALSE(missing.ok());
    EXPECT_EQ(missing.error().file, "no_such.vert");
}

TEST_F(GlObjects, BufferRoundTripAndMove) {
    const std::vector<int> data{1, 2, 3, 4};
    Buffer b = Buffer::create(data.size() * sizeof(int), data.data(), GL_DYNAMIC_STORAGE_BIT);
    const int replacement = 9;
    b.update(sizeof(int), sizeof(int), &replacement);
    Buffer moved = std::move(b);
    EXPECT_FALSE(b);
    std::vector<int> back(4);
    glGetNamedBufferSubData(moved.id(), 0, 4 * sizeof(int), back.data());
    EXPECT_EQ(back, (std::vector<int>{1, 9, 3, 4}));
    EXPECT_EQ(moved.size(), 16u);
    const GLuint id = moved.id();
    moved = Buffer();
    EXPECT_EQ(glIsBuffer(id), GL_FALSE);
}

TEST_F(GlObjects, FramebufferCompleteness) {
    Framebuffer empty = Framebuffer::create();
    EXPECT_FALSE(empty.checkComplete("empty").ok());
    Texture color = Texture::create2D(GL_RGBA8, 8, 4);
    Texture depth = Texture::create2D(GL_DEPTH_COMPONENT32F, 8, 4);
    Framebuffer fb = Framebuffer::create();
    fb.attach(GL_COLOR_ATTACHMENT0, color);
    fb.attach(GL_DEPTH_ATTACHMENT, depth);
    EXPECT_TRUE(fb.checkComplete("full").ok());
    EXPECT_EQ(color.width(), 8);
    EXPECT_EQ(color.height(), 4);
}

TEST_F(GlObjects, QueryCountsSamples) {
    Texture color = Texture::create2D(GL_RGBA8, 16, 16);
    Framebuffer fb = Framebuffer::create();
    fb.attach(GL_COLOR_ATTACHMENT0, color);
    fb.bind();
    glViewport(0, 0, 16, 16);
    auto program = Program::fromEmbedded(
        {{GL_VERTEX_SHADER, "points.vert"}, {GL_FRAGMENT_SHADER, "points.frag"}});
    ASSERT_TRUE(program.ok()) << program.error().message();
    const float points[] = {0.0f, 0.0f, 0.0f, 0.5f, 0.5f, 0.0f};
    Buffer vertices = Buffer::create(sizeof points, points);
    VertexArray vao = VertexArray::create();
    vao.bindBuffer(0, vertices, 0, 3 * sizeof(float));
    vao.attribute(0, 0, 3, GL_FLOAT, false, 0);
    vao.bind();
    program->use();
    const glm::mat4 identity(1.0f);
    glProgramUniformMatrix4fv(program->id(), 0, 1, GL_FALSE, &identity[0][0]);
    // points.vert: location 3 is the fixed, smallest and largest size in pixels; uSizeM
    // (location 2) stays 0, so points are the fixed 2 px.
    glProgramUniform3f(program->id(), 3, 2.0f, 1.0f, 32.0f);
    glEnable(GL_PROGRAM_POINT_SIZE);
    Query query = Query::create(GL_SAMPLES_PASSED);
    glBeginQuery(GL_SAMPLES_PASSED, query.id());
    glDrawArrays(GL_POINTS, 0, 2);
    glEndQuery(GL_SAMPLES_PASSED);
    // Two 2x2 points, each centred on a pixel corner: 4 samples each.
    EXPECT_EQ(query.result(), 8u);
    EXPECT_TRUE(query.available());
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glBindVertexArray(0);
}

}  // namespace
}  // namespace pcvr::render::test
