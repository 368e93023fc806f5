#pragma once
// The XML section of an E57 file, reduced to what the point reader needs: for each scan (data3D
// entry) its pose, limits, where its compressed vector lies and the fields of its records.

#include "core/Math.h"
#include "core/Result.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace pcvr::cloud::detail::e57 {

enum class FieldType { Float, Integer, ScaledInteger };

/** One terminal of a compressed vector's prototype: one bytestream in every data packet. */
struct Field {
    std::string name;  ///< element name as written ("cartesianX", "nor:normalX", ...)
    FieldType type = FieldType::Float;
    unsigned bits = 64;  ///< bits per value in the bytestream: 32/64 (Float), 0-64 (Integer kinds)
    std::int64_t minimum = 0;  ///< Integer and ScaledInteger: raw value = stored bits + minimum
    std::int64_t maximum = 0;
    double scale = 1.0;  ///< ScaledInteger: value = raw * scale + offset
    double offset = 0.0;
    std::optional<double> floatMinimum;  ///< Float: the declared range, where declared
    std::optional<double> floatMaximum;
    int line = 0;  ///< line of the XML section that declares it

    /** The smallest and largest value the field can hold (declared range; Float: its declared
     *  range where both ends are declared, else nullopt). */
    std::optional<std::pair<double, double>> range() const;
};

/** A [minimum, maximum] pair from a limits structure (intensityLimits, colorLimits). */
struct Limits {
    double minimum = 0.0;
    double maximum = 0.0;
};

/** One data3D entry. */
struct Scan {
    std::string name;  ///< its name element, or "" where it has none
    Pose pose;         ///< scan -> file coordinates; identity where the scan has no pose
    std::uint64_t sectionOffset = 0;  ///< physical offset of the compressed vector section
    std::uint64_t records = 0;
    std::vector<Field> fields;             ///< the prototype's terminals in bytestream order
    std::optional<Box3d> cartesianBounds;  ///< in the scan's own coordinates (before the pose)
    std::optional<Limits> intensityLimits;
    std::optional<Limits> colorLimits[3];  ///< red, green, blue
    int line = 0;                          ///< line of its points element

    /** Index into fields of the field named name; -1 if the prototype has none. */
    int find(const char* fieldName) const;
};

struct Layout {
    std::vector<Scan> scans;
    std::string coordinateMetadata;  ///< the root's coordinateMetadata string (a CRS), may be ""
};

/** Parses the XML section (xml, bytes long) of file name. BadInput `file: XML line L: what` for
 *  malformed XML or an element the reader cannot use (a missing prototype, an unknown type,
 *  a codec other than bitPackCodec, ranges that do not parse). */
Result<Layout> parseXml(const std::string& name, const char* xml, std::size_t bytes);

}  // namespace pcvr::cloud::detail::e57
