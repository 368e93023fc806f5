#pragma once
// GlTest: a fixture that owns a headless GL 4.5 debug context for each test and fails the test on
// any GL error the KHR_debug callback reports (or glGetError still holds) by the end of it.

#include "cloud/io/Points.h"
#include "core/Math.h"
#include "render/GlContext.h"

#include <epoxy/gl.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

namespace pcvr::render::test {

class GlTest : public ::testing::Test {
  protected:
    void SetUp() override {
        ContextOptions options;
        options.debug = true;
        auto ctx = GlContext::createHeadless(options);
        ASSERT_TRUE(ctx.ok()) << ctx.error().message();
        mContext = std::move(ctx).value();
        ASSERT_TRUE(mContext->debugOutput()) << "no KHR_debug on " << mContext->rendererName();
    }

    void TearDown() override {
        if (!mContext) return;
        expectNoGlErrors();
        mContext.reset();
    }

    /** Adds a test failure for every GL error reported so far, and clears them. */
    void expectNoGlErrors() {
        ASSERT_EQ(mContext->makeCurrent().ok(), true);
        for (const std::string& message : mContext->takeDebugErrors())
            ADD_FAILURE() << "GL error: " << message;
        for (GLenum e = glGetError(); e != GL_NO_ERROR; e = glGetError())
            ADD_FAILURE() << "glGetError: 0x" << std::hex << e;
    }

    GlContext& context() { return *mContext; }

    std::unique_ptr<GlContext> mContext;
};

/** A view of width x height pixels from eyeInWorld. */
inline View makeView(int width, int height, const Pose& eyeInWorld = {},
                     const FovTangents& fov = {}) {
    View v;
    v.eyeInWorld = eyeInWorld;
    v.fov = fov;
    v.width = width;
    v.height = height;
    return v;
}

/** Where a world point lands in view, in pixels from the top-left corner (x right, y down),
 *  derived from the tangents directly rather than from the projection matrix. */
inline glm::dvec2 projectToPixel(const View& view, const glm::dvec3& world) {
    const glm::dvec3 e = view.eyeInWorld.inverse().transformPoint(world);
    const double tx = e.x / -e.z;
    const double ty = e.y / -e.z;
    const FovTangents& f = view.fov;
    const double ndcX = (2.0 * tx - (f.right + f.left)) / (f.right - f.left);
    const double ndcY = (2.0 * ty - (f.up + f.down)) / (f.up - f.down);
    return {(ndcX * 0.5 + 0.5) * view.width, (0.5 - ndcY * 0.5) * view.height};
}

/** The inverse of projectToPixel: the world point at distance depthM along the view axis that
 *  lands on pixel position (x, y) measured from the top-left corner. */
inline glm::dvec3 unprojectPixel(const View& view, glm::dvec2 pixel, double depthM) {
    const FovTangents& f = view.fov;
    const double ndcX = 2.0 * pixel.x / view.width - 1.0;
    const double ndcY = 1.0 - 2.0 * pixel.y / view.height;
    const double tx = (ndcX * (f.right - f.left) + (f.right + f.left)) * 0.5;
    const double ty = (ndcY * (f.up - f.down) + (f.up + f.down)) * 0.5;
    return view.eyeInWorld.transformPoint({tx * depthM, ty * depthM, -depthM});
}

/** A chunk of points with one 8-bit colour. */
inline cloud::PointChunk solidCloud(const std::vector<glm::dvec3>& positions, glm::u16vec3 rgb) {
    cloud::PointChunk chunk;
    chunk.reset(cloud::kRgb);
    chunk.position = positions;
    chunk.rgb.assign(positions.size(), rgb);
    return chunk;
}

}  // namespace pcvr::render::test
