#pragma once
// A crafted scene for the panorama and server tests: small cubes of coloured points (markers) at
// known directions and distances from a centre, written as a LAS file.

#include "app/session/Scene.h"
#include "cloud/io/LasWriter.h"
#include "render/Image.h"
#include "serve/Panorama.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <optional>
#include <vector>

namespace pcvr::serve::test {

/** A marker: a cube of 5x5x5 points, sizeM across, at a direction and distance from the centre. */
struct Marker {
    double azimuthDeg = 0.0;  ///< counter-clockwise from +Y, as PanoramaRequest
    double elevationDeg = 0.0;
    double distanceM = 10.0;
    glm::u8vec3 rgb{255, 0, 0};
    double sizeM = 0.1;
};

inline glm::dvec3 markerDirection(const Marker& m) {
    const double a = m.azimuthDeg * std::numbers::pi / 180.0;
    const double e = m.elevationDeg * std::numbers::pi / 180.0;
    return {-std::sin(a) * std::cos(e), std::cos(a) * std::cos(e), std::sin(e)};
}

/** Writes the markers about centre to path as LAS (0.1 mm steps, 8-bit colours scaled to 16). */
inline void writeMarkers(const std::filesystem::path& path, const glm::dvec3& centre,
                         const std::vector<Marker>& markers) {
    cloud::PointChunk chunk;
    chunk.reset(cloud::kRgb);
    for (const Marker& m : markers) {
        const glm::dvec3 at = centre + m.distanceM * markerDirection(m);
        for (int i = -2; i <= 2; ++i)
            for (int j = -2; j <= 2; ++j)
                for (int k = -2; k <= 2; ++k) {
                    chunk.position.push_back(at + 0.25 * m.sizeM * glm::dvec3(i, j, k));
                    chunk.rgb.push_back(glm::u16vec3(m.rgb) * std::uint16_t{257});
                }
    }
    cloud::LasWriteOptions o;
    o.scale = glm::dvec3(1e-4);
    o.offset = centre;
    auto writer = cloud::LasWriter::create(path, o);
    ASSERT_TRUE(writer.ok()) << writer.error().message();
    ASSERT_TRUE((*writer)->write(chunk).ok());
    ASSERT_TRUE((*writer)->close().ok());
}

/** A scene of that file: fixed 3 px squares, no effects, a black background. */
inline session::Scene markerScene(const std::filesystem::path& file) {
    session::Scene scene;
    scene.file = "markers";
    scene.clouds = {file};
    scene.render.effects.clear();
    scene.render.primitive = render::Primitive::Square;
    scene.render.pointSize = render::PointSize{};
    scene.render.pointSize.px = 3.0f;
    scene.render.background = glm::vec3(0.0f);
    return scene;
}

/** The centroid of the pixels of image rows [top, top + rows) within tolerance of rgb, x taken
 *  about columns near nearX so that a marker across the left/right seam stays whole; nullopt
 *  when none. */
inline std::optional<glm::dvec2> centroidOf(const render::Image& image, glm::u8vec3 rgb, int top,
                                            int rows, double nearX, int tolerance = 40) {
    glm::dvec2 sum(0.0);
    int count = 0;
    for (int y = top; y < top + rows; ++y)
        for (int x = 0; x < image.width; ++x) {
            bool match = true;
            for (int c = 0; c < 3; ++c)
                match = match && std::abs(int(image.at(x, y, c)) - int(rgb[c])) <= tolerance;
            if (!match) continue;
            double fx = x + 0.5;
            if (fx - nearX > 0.5 * image.width) fx -= image.width;
            if (nearX - fx > 0.5 * image.width) fx += image.width;
            sum += glm::dvec2(fx, y + 0.5 - top);
            ++count;
        }
    if (count == 0) return std::nullopt;
    return sum / double(count);
}

}  // namespace pcvr::serve::test
