#pragma once
// Small EPT datasets written by the tests themselves into a scratch folder: binary tiles of
// generated points over three levels (one level-1 node's subtree on its own hierarchy page), and
// a laszip dataset whose one tile is a real LAZ file copied in.

#include "cloud/io/Reader.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace pcvr::test {

/** One generated point, as the binary tile stores it. */
struct EptPoint {
    glm::dvec3 position{0.0};  ///< on the schema's 0.001 grid
    std::uint16_t intensity = 0;
    std::uint8_t classification = 0;
    glm::u16vec3 rgb{0};
};

/** The binary dataset: its points per node key ("D-X-Y-Z"), tile order. */
struct EptDataset {
    std::filesystem::path json;  ///< DIR/ept.json
    std::map<std::string, std::vector<EptPoint>> nodes;
    std::size_t points = 0;
    std::uintmax_t bytes = 0;  ///< of every file in the dataset
};

inline constexpr double kEptCube = 64.0;  ///< the root cube [0, 64]^3
inline constexpr double kEptScale = 0.001, kEptOffset = 32.0;
inline constexpr int kEptSpan = 16;
/** Bytes of a record: X, Y, Z int32, Intensity uint16, Classification uint8, Red, Green, Blue
 *  uint16 and a GpsTime double the source reads past. */
inline constexpr std::size_t kEptRecord = 12 + 2 + 1 + 6 + 8;

inline void writeText(const std::filesystem::path& file, const std::string& text) {
    std::ofstream(file, std::ios::binary) << text;
}

inline void writeEptJson(const std::filesystem::path& dir, const std::string& dataType,
                         const glm::dvec3& lo, double size, const Box3d& conforming,
                         std::uint64_t points, const nlohmann::json& schema) {
    nlohmann::json j = {{"version", "1.0.0"},
                        {"bounds", {lo.x, lo.y, lo.z, lo.x + size, lo.y + size, lo.z + size}},
                        {"boundsConforming",
                         {conforming.min.x, conforming.min.y, conforming.min.z, conforming.max.x,
                          conforming.max.y, conforming.max.z}},
                        {"dataType", dataType},
                        {"hierarchyType", "json"},
                        {"points", points},
                        {"schema", schema},
                        {"span", kEptSpan}};
    writeText(dir / "ept.json", j.dump(1));
}

/** count points in [0.5, 63.5] x [0.5, 63.5] x [0.5, 31.5], every third one on level 0, 1 and 2
 *  in turn, each in the node whose cube holds it. Node 1-0-0-0's subtree is on its own page. */
inline EptDataset writeBinaryEpt(const std::filesystem::path& dir, std::size_t count = 6000) {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir / "ept-data");
    std::filesystem::create_directories(dir / "ept-hierarchy");
    EptDataset d;
    d.json = dir / "ept.json";
    d.points = count;
    std::uint64_t seed = 12345;
    const auto next = [&] {
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        return static_cast<double>(seed >> 11) / 9007199254740992.0;
    };
    Box3d conforming;
    for (std::size_t i = 0; i < count; ++i) {
        EptPoint p;
        glm::dvec3 v(0.5 + 63.0 * next(), 0.5 + 63.0 * next(), 0.5 + 31.0 * next());
        for (int a = 0; a < 3; ++a)
            v[a] = std::round((v[a] - kEptOffset) / kEptScale) * kEptScale + kEptOffset;
        p.position = v;
        p.intensity = static_cast<std::uint16_t>(i * 7 % 65536);
        p.classification = static_cast<std::uint8_t>(i % 7);
        p.rgb = glm::u16vec3(static_cast<std::uint16_t>(v.x * 1000),
                             static_cast<std::uint16_t>(v.y * 1000),
                             static_cast<std::uint16_t>(v.z * 2000));
        conforming.extend(v);
        const int level = static_cast<int>(i % 3);
        const double cell = kEptCube / std::ldexp(1.0, level);
        const std::string key = std::to_string(level) + "-" + std::to_string(int(v.x / cell)) +
                                "-" + std::to_string(int(v.y / cell)) + "-" +
                                std::to_string(int(v.z / cell));
        d.nodes[key].push_back(p);
    }
    nlohmann::json root = nlohmann::json::object(), sub = nlohmann::json::object();
    for (const auto& [key, pts] : d.nodes) {
        std::vector<unsigned char> tile(pts.size() * kEptRecord);
        for (std::size_t i = 0; i < pts.size(); ++i) {
            unsigned char* r = tile.data() + i * kEptRecord;
            for (int a = 0; a < 3; ++a) {
                const auto raw = static_cast<std::int32_t>(
                    std::llround((pts[i].position[a] - kEptOffset) / kEptScale));
                std::memcpy(r + 4 * a, &raw, 4);
            }
            std::memcpy(r + 12, &pts[i].intensity, 2);
            std::memcpy(r + 14, &pts[i].classification, 1);
            for (int c = 0; c < 3; ++c) std::memcpy(r + 15 + 2 * c, &pts[i].rgb[c], 2);
            const double gps = 1000.0 + static_cast<double>(i);
            std::memcpy(r + 21, &gps, 8);
        }
        std::ofstream(dir / "ept-data" / (key + ".bin"), std::ios::binary)
            .write(reinterpret_cast<const char*>(tile.data()),
                   static_cast<std::streamsize>(tile.size()));
        // Level 2 under 1-0-0-0 (x, y, z cells 0 or 1) and 1-0-0-0 itself go on its page.
        const bool underFirst =
            key == "1-0-0-0" || (key.rfind("2-", 0) == 0 && key[2] <= '1' && key[4] <= '1' &&
                                 key[6] <= '1' && key.size() == 7);
        (underFirst ? sub : root)[key] = pts.size();
    }
    root["1-0-0-0"] = -1;
    writeText(dir / "ept-hierarchy" / "0-0-0-0.json", root.dump());
    writeText(dir / "ept-hierarchy" / "1-0-0-0.json", sub.dump());
    const nlohmann::json xyz = {
        {"type", "signed"}, {"size", 4}, {"scale", kEptScale}, {"offset", kEptOffset}};
    nlohmann::json schema = nlohmann::json::array();
    for (const char* n : {"X", "Y", "Z"}) {
        nlohmann::json dim = xyz;
        dim["name"] = n;
        schema.push_back(dim);
    }
    schema.push_back({{"name", "Intensity"}, {"type", "unsigned"}, {"size", 2}});
    schema.push_back({{"name", "Classification"}, {"type", "unsigned"}, {"size", 1}});
    for (const char* n : {"Red", "Green", "Blue"})
        schema.push_back({{"name", n}, {"type", "unsigned"}, {"size", 2}});
    schema.push_back({{"name", "GpsTime"}, {"type", "float"}, {"size", 8}});
    writeEptJson(dir, "binary", glm::dvec3(0.0), kEptCube, conforming, count, schema);
    for (const auto& f : std::filesystem::recursive_directory_iterator(dir))
        if (f.is_regular_file()) d.bytes += f.file_size();
    return d;
}

/** A laszip dataset of one node, 0-0-0-0, whose tile is a copy of laz; returns its point
 *  count. */
inline std::uint64_t writeLazEpt(const std::filesystem::path& dir,
                                 const std::filesystem::path& laz) {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir / "ept-data");
    std::filesystem::create_directories(dir / "ept-hierarchy");
    auto reader = cloud::openReader(laz);
    EXPECT_TRUE(reader.ok());
    if (!reader) return 0;
    const cloud::CloudHeader& h = (*reader)->header();
    const Box3d b = h.headerBounds.value();
    const std::uint64_t points = h.declaredPoints.value();
    const double size = 1.01 * std::max({b.size().x, b.size().y, b.size().z});
    const glm::dvec3 lo = b.center() - glm::dvec3(0.5 * size);
    std::filesystem::copy_file(laz, dir / "ept-data" / "0-0-0-0.laz");
    writeText(dir / "ept-hierarchy" / "0-0-0-0.json", nlohmann::json{{"0-0-0-0", points}}.dump());
    nlohmann::json schema = nlohmann::json::array();
    for (const char* n : {"X", "Y", "Z"})
        schema.push_back(
            {{"name", n}, {"type", "signed"}, {"size", 4}, {"scale", 0.01}, {"offset", 0.0}});
    schema.push_back({{"name", "Intensity"}, {"type", "unsigned"}, {"size", 2}});
    schema.push_back({{"name", "Classification"}, {"type", "unsigned"}, {"size", 1}});
    for (const char* n : {"Red", "Green", "Blue"})
        schema.push_back({{"name", n}, {"type", "unsigned"}, {"size", 2}});
    writeEptJson(dir, "laszip", lo, size, b, points, schema);
    return points;
}

}  // namespace pcvr::test
