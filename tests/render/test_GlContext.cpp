#include "render/GlContext.h"
#include "tests/render/GlTest.h"

#include <cstdlib>
#include <optional>

namespace pcvr::render::test {
namespace {

using GlContextTest = GlTest;

TEST_F(GlContextTest, HeadlessGivesGl45Core) {
    EXPECT_GE(epoxy_gl_version(), 45);
    GLint profile = 0;
    glGetIntegerv(GL_CONTEXT_PROFILE_MASK, &profile);
    EXPECT_TRUE(profile & GL_CONTEXT_CORE_PROFILE_BIT);
    EXPECT_FALSE(context().rendererName().empty());
    EXPECT_EQ(context().platformName().rfind("egl-", 0), 0u) << context().platformName();
    EXPECT_EQ(context().window(), nullptr);
    context().swapBuffers();  // headless: does nothing, must not fail
}

TEST_F(GlContextTest, DebugCallbackReportsErrors) {
    // Binding a name that glGenBuffers never returned is GL_INVALID_OPERATION in core profile.
    glBindBuffer(GL_ARRAY_BUFFER, 987654);
    const std::vector<std::string> errors = context().takeDebugErrors();
    ASSERT_EQ(errors.size(), 1u);
    EXPECT_GE(context().debugErrorCount(), 1u);
    EXPECT_TRUE(context().takeDebugErrors().empty());
    while (glGetError() != GL_NO_ERROR) {
    }
}

TEST_F(GlContextTest, SecondContextLeavesFirstUsable) {
    {
        auto second = GlContext::createHeadless();
        ASSERT_TRUE(second.ok()) << second.error().message();
        GLuint buffer = 0;
        glCreateBuffers(1, &buffer);
        glDeleteBuffers(1, &buffer);
    }
    // Destroying the second context must not have terminated the display under the first.
    ASSERT_TRUE(context().makeCurrent().ok());
    GLuint buffer = 0;
    glCreateBuffers(1, &buffer);
    EXPECT_NE(buffer, 0u);
    glDeleteBuffers(1, &buffer);
}

// With a display (e.g. under xvfb-run) a window must open with GL 4.5; without one the error must
// be MissingRuntime (the app exits 3), never a crash.
TEST(GlWindow, OpensWithDisplayOrFailsAsMissingRuntime) {
    const char* display = std::getenv("DISPLAY");
    const char* wayland = std::getenv("WAYLAND_DISPLAY");
    auto window = GlContext::createWindow(64, 48, "pcvr test");
    if ((display && *display) || (wayland && *wayland)) {
        ASSERT_TRUE(window.ok()) << window.error().message();
        EXPECT_NE((*window)->window(), nullptr);
        EXPECT_EQ((*window)->platformName(), "glfw");
        EXPECT_GE(epoxy_gl_version(), 45);
        (*window)->swapBuffers();
    } else {
        ASSERT_FALSE(window.ok());
        EXPECT_EQ(window.error().kind, ErrorKind::MissingRuntime);
        EXPECT_EQ(window.error().exitCode(), 3);
        EXPECT_NE(window.error().message().find("GLFW"), std::string::npos)
            << window.error().message();
    }
}

TEST(GlWindow, RejectsEmptySize) {
    auto window = GlContext::createWindow(0, 10, "empty");
    ASSERT_FALSE(window.ok());
}

}  // namespace
}  // namespace pcvr::render::test
