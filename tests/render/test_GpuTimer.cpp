#include "render/GpuTimer.h"
#include "tests/render/GlTest.h"

namespace pcvr::render::test {
namespace {

using GpuTimerTest = GlTest;

// Some GPU work to time: clears of a small target.
void clearSome(const gl::Framebuffer& fb, int times) {
    const float color[4] = {0.2f, 0.3f, 0.4f, 1.0f};
    for (int i = 0; i < times; ++i) glClearNamedFramebufferfv(fb.id(), GL_COLOR, 0, color);
}

TEST_F(GpuTimerTest, NamesPassesAndDeliversEveryFrame) {
    gl::Texture color = gl::Texture::create2D(GL_RGBA8, 64, 64);
    gl::Framebuffer fb = gl::Framebuffer::create();
    fb.attach(GL_COLOR_ATTACHMENT0, color);
    GpuTimer timer(3);
    EXPECT_FALSE(timer.latest().has_value());
    for (int frame = 0; frame < 7; ++frame) {
        timer.beginFrame();
        {
            PassScope scope(&timer, "first");
            clearSome(fb, 2);
        }
        {
            PassScope scope(&timer, "second");
            clearSome(fb, 1);
        }
        timer.endFrame();
        // Results, when there are any, are for a frame already ended and never go backwards.
        if (timer.latest()) {
            EXPECT_LE(timer.latest()->frame, static_cast<std::uint64_t>(frame));
        }
    }
    // With a ring of 3, frame 6 cannot begin before frame 3's results were read.
    ASSERT_TRUE(timer.latest().has_value());
    EXPECT_GE(timer.latest()->frame, 3u);
    const auto& last = timer.waitAll();
    ASSERT_TRUE(last.has_value());
    EXPECT_EQ(last->frame, 6u);
    ASSERT_EQ(last->passes.size(), 2u);
    EXPECT_EQ(last->passes[0].name, "first");
    EXPECT_EQ(last->passes[1].name, "second");
    // A few clears of 64 x 64 pixels take well under a second even on llvmpipe; a first
    // GL_TIME_ELAPSED query there once reported the context's uptime instead.
    for (const PassTime& p : last->passes) {
        EXPECT_GE(p.gpuMs, 0.0);
        EXPECT_LT(p.gpuMs, 1000.0);
    }
    EXPECT_DOUBLE_EQ(last->totalMs(), last->passes[0].gpuMs + last->passes[1].gpuMs);
    EXPECT_DOUBLE_EQ(last->ms("second"), last->passes[1].gpuMs);
    EXPECT_DOUBLE_EQ(last->ms("absent"), 0.0);
    EXPECT_EQ(timer.nextFrame(), 7u);
}

// Parts break a pass down: they come apart from the passes, each inside its pass's time, and
// the frame's total counts the passes alone.
TEST_F(GpuTimerTest, PartsLieInsideTheirPassAndStayOutOfTheTotal) {
    gl::Texture color = gl::Texture::create2D(GL_RGBA8, 256, 256);
    gl::Framebuffer fb = gl::Framebuffer::create();
    fb.attach(GL_COLOR_ATTACHMENT0, color);
    GpuTimer timer(2);
    for (int frame = 0; frame < 3; ++frame) {
        timer.beginFrame();
        {
            PassScope scope(&timer, "pass");
            {
                PartScope part(&timer, "pass.a");
                clearSome(fb, 20);
            }
            clearSome(fb, 5);
            {
                PartScope part(&timer, "pass.b");
                clearSome(fb, 20);
            }
        }
        {
            PassScope scope(&timer, "other");
            PartScope none(nullptr, "other.none");  // no timer: nothing recorded
            clearSome(fb, 1);
        }
        timer.endFrame();
    }
    const auto& last = timer.waitAll();
    ASSERT_TRUE(last.has_value());
    ASSERT_EQ(last->passes.size(), 2u);
    EXPECT_EQ(last->passes[0].name, "pass");
    EXPECT_EQ(last->passes[1].name, "other");
    ASSERT_EQ(last->parts.size(), 2u);
    EXPECT_EQ(last->parts[0].name, "pass.a");
    EXPECT_EQ(last->parts[1].name, "pass.b");
    EXPECT_LE(last->parts[0].gpuMs + last->parts[1].gpuMs, last->passes[0].gpuMs);
    EXPECT_DOUBLE_EQ(last->totalMs(), last->passes[0].gpuMs + last->passes[1].gpuMs);
}

TEST_F(GpuTimerTest, ScopeWithoutTimerStillBalancesDebugGroups) {
    {
        PassScope outer(nullptr, "outer");
        PassScope inner(nullptr, "inner");
    }
    GLint depth = -1;
    glGetIntegerv(GL_DEBUG_GROUP_STACK_DEPTH, &depth);
    EXPECT_EQ(depth, 1);  // only the default group remains
}

}  // namespace
}  // namespace pcvr::render::test
