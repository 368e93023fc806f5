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
void copyAll(V& dst, const V& src) {
    dst.insert(dst.end(), src.begin(), src.end());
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

void PointChunk::append(const PointChunk& o) {
    assert(o.attributes == attributes);
    copyAll(position, o.position);
    copyAll(intensity, o.intensity);
    copyAll(returnNumber, o.returnNumber);
    copyAll(numberOfReturns, o.numberOfReturns);
    copyAll(classification, o.classification);
    copyAll(gpsTime, o.gpsTime);
    copyAll(rgb, o.rgb);
    copyAll(nir, o.nir);
    copyAll(normal, o.normal);
}

int colorDepthOf(const PointChunk& chunk) {
    if (!chunk.has(kRgb)) return 0;
    std::uint16_t maxValue = 0;
    for (const glm::u16vec3& c : chunk.rgb) maxValue = std::max({maxValue, c.x, c.y, c.z});
    return maxValue <= 255 ? 8 : 16;
}

}  // namespace pcvr::cloud
