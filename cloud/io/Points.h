#pragma once
// Points as they come out of a reader: structure of arrays, double positions, raw attributes.

#include "core/Math.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pcvr::cloud {

/** Attributes a cloud may carry besides its position; a bit set in PointChunk::attributes. */
enum Attribute : std::uint32_t {
    kIntensity = 1u << 0,
    kReturnNumber = 1u << 1,
    kNumberOfReturns = 1u << 2,
    kClassification = 1u << 3,
    kGpsTime = 1u << 4,
    kRgb = 1u << 5,
    kNir = 1u << 6,
    kNormal = 1u << 7,
};

/** Names of the attributes set in mask, in bit order ("intensity", "return_number",
 *  "number_of_returns", "classification", "gps_time", "rgb", "nir", "normal"). */
std::vector<std::string> attributeNames(std::uint32_t mask);

/** A run of points. position always has size() entries; every other vector has size() entries when
 *  its bit is set in attributes and is empty otherwise. */
struct PointChunk {
    std::uint32_t attributes = 0;
    std::vector<glm::dvec3> position;  ///< world coordinates (scale and offset applied)
    std::vector<std::uint16_t> intensity;
    std::vector<std::uint8_t> returnNumber;
    std::vector<std::uint8_t> numberOfReturns;
    std::vector<std::uint8_t> classification;
    std::vector<double> gpsTime;
    std::vector<glm::u16vec3> rgb;  ///< as stored in the file: 0..255 or 0..65535, see colour depth
    std::vector<std::uint16_t> nir;
    std::vector<glm::vec3> normal;

    std::size_t size() const { return position.size(); }
    bool has(Attribute a) const { return (attributes & a) != 0; }
    /** Empties every vector and sets attributes to mask. */
    void reset(std::uint32_t mask);
    /** Appends point i of other; other's attributes must equal this chunk's. */
    void appendFrom(const PointChunk& other, std::size_t i);
    /** Appends every point of other; other's attributes must equal this chunk's. */
    void append(const PointChunk& other) { appendRange(other, 0, other.size()); }
    /** Appends points from .. from + count - 1 of other; other's attributes must equal this
     *  chunk's. */
    void appendRange(const PointChunk& other, std::size_t from, std::size_t count);
};

/** 8 when every colour value fits 0..255 (8-bit values stored in 16-bit fields), 16 otherwise,
 *  0 when the chunk has no colour. Used to detect colour depth over a whole file. */
int colorDepthOf(const PointChunk& chunk);

}  // namespace pcvr::cloud
