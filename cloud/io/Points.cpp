#include "cloud/io/Points.h"

#include <algorithm>
#include <cassert>

namespace pcvr::cloud {

std::vector<std::string> attributeNames(std::uint32_t mask) {
    static const char* kNames[] = {
        "intensity", "return_number", "number_of_returns", "classification", "gps_time", "rgb",
        "nir",       "normal"};
    std::vector<std::string> out;
    for (int bit = 0; bit < 8; ++bit)
        if (mask & (1u << bit)) out.emplace_back(kNames[bit]);
    return out;
}

void PointChunk::reset(std::uint32_t mask) {
    attributes = mask;
    position.clear();
    intensity.clear();
    returnNumber.clear();
    numberOfReturns.clear();
    classification.clear();
    gpsTime.clear();
    rgb.clear();
    nir.clear();
    normal.clear();
}

namespace {
template <typename V>
void copyOne(V& dst, const V& src, std::size_t i) {
    if (!src.empty()) dst.push_back(src[i]);
}
template <typename V>
void copyRange(V& dst, const V& src, std::size_t from, std::size_t count) {
    if (src.empty()) return;
    const auto begin = src.begin() + static_cast<std::ptrdiff_t>(from);
    dst.insert(dst.end(), begin, begin + static_cast<std::ptrdiff_t>(count));
}
}  // namespace

void PointChunk::appendFrom(const PointChunk& o, std::size_t i) {
    assert(o.attributes == attributes);
    position.push_back(o.position[i]);
    copyOne(intensity, o.intensity, i);
    copyOne(returnNumber, o.returnNumber, i);
    copyOne(numberOfReturns, o.numberOfReturns, i);
    copyOne(classification, o.classification, i);
    copyOne(gpsTime, o.gpsTime, i);
    copyOne(rgb, o.rgb, i);
    copyOne(nir, o.nir, i);
    copyOne(normal, o.normal, i);
}

void PointChunk::appendRange(const PointChunk& o, std::size_t from, std::size_t count) {
    assert(o.attributes == attributes);
    copyRange(position, o.position, from, count);
    copyRange(intensity, o.intensity, from, count);
    copyRange(returnNumber, o.returnNumber, from, count);
    copyRange(numberOfReturns, o.numberOfReturns, from, count);
    copyRange(classification, o.classification, from, count);
    copyRange(gpsTime, o.gpsTime, from, count);
    copyRange(rgb, o.rgb, from, count);
    copyRange(nir, o.nir, from, count);
    copyRange(normal, o.normal, from, count);
}

int colorDepthOf(const PointChunk& chunk) {
    if (!chunk.has(kRgb)) return 0;
    std::uint16_t maxValue = 0;
    for (const glm::u16vec3& c : chunk.rgb) maxValue = std::max({maxValue, c.x, c.y, c.z});
    return maxValue <= 255 ? 8 : 16;
}

}  // namespace pcvr::cloud
