#pragma once
// las/autzen_trim.las (110,000 points, US State Plane feet), read once per test binary, and the
// oblique look across it that the render tests' golden images are taken from.

#include "cloud/io/Reader.h"
#include "tests/render/GlTest.h"
#include "tests/support/TestData.h"

#include <glm/gtc/matrix_transform.hpp>

namespace pcvr::render::test {

inline const cloud::PointChunk& autzen() {
    static const cloud::PointChunk points = [] {
        auto read = cloud::readAll(pcvr::test::sharedData("las/autzen_trim.las"), 1u << 20);
        EXPECT_TRUE(read.ok()) << read.error().message();
        return read ? std::move(read).value() : cloud::PointChunk{};
    }();
    return points;
}

/** An oblique look across the scan from its south-west, 250 ft up. */
inline View autzenOblique(int width, int height) {
    const glm::dvec3 eye{636200.0, 848700.0, 650.0};
    const glm::dmat4 lookAt =
        glm::lookAt(eye, glm::dvec3(636700.0, 849300.0, 420.0), glm::dvec3(0, 0, 1));
    return makeView(width, height, Pose{eye, glm::quat_cast(glm::inverse(glm::dmat3(lookAt)))},
                    FovTangents{-0.7, 0.7, 0.5, -0.5});
}

}  // namespace pcvr::render::test
