#pragma once
// A plane of points on a square grid written as a LAS file (0.1 mm steps about its centre), for
// the session tests that pick, measure and look at a known surface.

#include "cloud/io/LasWriter.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <optional>

namespace pcvr::session::test {

/** Writes chunk to path as a LAS file of 0.1 mm steps about centre and returns path. */
inline std::filesystem::path writeLas(const std::filesystem::path& path,
                                      const cloud::PointChunk& chunk, const glm::dvec3& centre) {
    cloud::LasWriteOptions o;
    o.scale = glm::dvec3(1e-4);
    o.offset = centre;
    auto writer = cloud::LasWriter::create(path, o);
    EXPECT_TRUE(writer.ok()) << (writer.ok() ? "" : writer.error().message());
    if (!writer) return path;
    EXPECT_TRUE((*writer)->write(chunk).ok());
    EXPECT_TRUE((*writer)->close().ok());
    return path;
}

/** Writes (2 * halfCells + 1)^2 points, spacingM apart in x and y about centre (z constant),
 *  to path, with colour rgb when given (8-bit values), and returns path. */
inline std::filesystem::path writePlaneLas(const std::filesystem::path& path,
                                           const glm::dvec3& centre, int halfCells, double spacingM,
                                           std::optional<glm::u16vec3> rgb = std::nullopt) {
    cloud::PointChunk chunk;
    chunk.reset(rgb ? cloud::kRgb : 0u);
    for (int i = -halfCells; i <= halfCells; ++i)
        for (int j = -halfCells; j <= halfCells; ++j) {
            chunk.position.push_back(centre + glm::dvec3(i * spacingM, j * spacingM, 0.0));
            if (rgb) chunk.rgb.push_back(*rgb);
        }
    return writeLas(path, chunk, centre);
}

}  // namespace pcvr::session::test
