#include "cloud/io/detail/E57Xml.h"

#include <pugixml.hpp>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>

namespace pcvr::cloud::detail::e57 {
namespace {

std::string_view trimmed(const char* s) {
    std::string_view v(s);
    const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
    while (!v.empty() && space(v.front())) v.remove_prefix(1);
    while (!v.empty() && space(v.back())) v.remove_suffix(1);
    if (!v.empty() && v.front() == '+') v.remove_prefix(1);
    return v;
}

template <typename T>
std::optional<T> parseNumber(const char* text) {
    const std::string_view v = trimmed(text);
    T out{};
    const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), out);
    if (ec != std::errc{} || end != v.data() + v.size()) return std::nullopt;
    if constexpr (std::is_floating_point_v<T>)
        if (!std::isfinite(out)) return std::nullopt;
    return out;
}

/** Turns pugixml offsets into lines of the XML section and builds errors that name them. */
class Context {
  public:
    Context(const std::string& name, const char* xml, std::size_t bytes)
        : mName(name), mXml(xml), mBytes(bytes) {}

    int lineAt(std::ptrdiff_t offset) const {
        const std::size_t end = std::min<std::size_t>(static_cast<std::size_t>(offset), mBytes);
        return 1 + static_cast<int>(std::count(mXml, mXml + end, '\n'));
    }
    int lineOf(const pugi::xml_node& node) const { return lineAt(node.offset_debug()); }
    Error error(const pugi::xml_node& node, const std::string& what) const {
        return badInput(mName, "XML line " + std::to_string(lineOf(node)), what);
    }
    Error errorAt(std::ptrdiff_t offset, const std::string& what) const {
        return badInput(mName, "XML line " + std::to_string(lineAt(offset)), what);
    }

  private:
    const std::string& mName;
    const char* mXml;
    std::size_t mBytes;
};

// Element values are written as text; an empty element holds 0 (libE57 writes zeros that way).
Result<double> numberValue(const Context& cx, const pugi::xml_node& node) {
    const std::string type = node.attribute("type").value();
    const char* text = node.child_value();
    if (trimmed(text).empty()) return 0.0;
    if (type == "Float") {
        if (auto v = parseNumber<double>(text)) return *v;
        return cx.error(node, std::string(node.name()) + ": '" + text + "' is not a number");
    }
    if (type == "Integer" || type == "ScaledInteger") {
        auto v = parseNumber<std::int64_t>(text);
        if (!v)
            return cx.error(node, std::string(node.name()) + ": '" + text + "' is not an integer");
        if (type == "Integer") return static_cast<double>(*v);
        const auto scale = parseNumber<double>(node.attribute("scale").as_string("1"));
        const auto offset = parseNumber<double>(node.attribute("offset").as_string("0"));
        if (!scale || !offset)
            return cx.error(node, std::string(node.name()) + ": scale or offset is not a number");
        return static_cast<double>(*v) * *scale + *offset;
    }
    return cx.error(node, std::string(node.name()) + ": type '" + type + "' is not a number type");
}

/** The value of child name of parent; fallback where there is no such child. */
Result<double> childNumber(const Context& cx, const pugi::xml_node& parent, const char* name,
                           double fallback) {
    const pugi::xml_node c = parent.child(name);
    if (!c) return fallback;
    return numberValue(cx, c);
}

Result<std::optional<Limits>> limits(const Context& cx, const pugi::xml_node& parent,
                                     const char* minName, const char* maxName) {
    if (!parent || (!parent.child(minName) && !parent.child(maxName)))
        return std::optional<Limits>{};
    auto lo = childNumber(cx, parent, minName, 0.0);
    if (!lo) return lo.error();
    auto hi = childNumber(cx, parent, maxName, 0.0);
    if (!hi) return hi.error();
    return std::optional<Limits>(Limits{*lo, *hi});
}

Result<Pose> parsePose(const Context& cx, const pugi::xml_node& pose) {
    Pose p;
    if (!pose) return p;
    if (const pugi::xml_node r = pose.child("rotation")) {
        double q[4];
        const char* names[4] = {"w", "x", "y", "z"};
        for (int i = 0; i < 4; ++i) {
            auto v = childNumber(cx, r, names[i], 0.0);
            if (!v) return v.error();
            q[i] = *v;
        }
        const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        if (!(norm > 1e-12))
            return cx.error(r, "pose rotation (" + std::to_string(q[0]) + ", " +
                                   std::to_string(q[1]) + ", " + std::to_string(q[2]) + ", " +
                                   std::to_string(q[3]) + ") is not a rotation quaternion");
        // Writers round the unit quaternion to the digits they print; renormalised in double.
        p.orientation = glm::dquat(q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm);
    }
    if (const pugi::xml_node t = pose.child("translation")) {
        const char* names[3] = {"x", "y", "z"};
        for (int i = 0; i < 3; ++i) {
            auto v = childNumber(cx, t, names[i], 0.0);
            if (!v) return v.error();
            p.position[i] = *v;
        }
    }
    return p;
}

Result<std::optional<Box3d>> parseBounds(const Context& cx, const pugi::xml_node& b) {
    if (!b) return std::optional<Box3d>{};
    const char* names[6] = {"xMinimum", "yMinimum", "zMinimum", "xMaximum", "yMaximum", "zMaximum"};
    double v[6];
    for (int i = 0; i < 6; ++i) {
        if (!b.child(names[i])) return std::optional<Box3d>{};  // partial bounds say nothing
        auto n = numberValue(cx, b.child(names[i]));
        if (!n) return n.error();
        v[i] = *n;
    }
    Box3d box;
    box.min = {v[0], v[1], v[2]};
    box.max = {v[3], v[4], v[5]};
    if (box.empty()) return std::optional<Box3d>{};
    return std::optional<Box3d>(box);
}

Result<std::int64_t> integerAttribute(const Context& cx, const pugi::xml_node& node,
                                      const char* attr, std::int64_t fallback) {
    const pugi::xml_attribute a = node.attribute(attr);
    if (!a) return fallback;
    if (auto v = parseNumber<std::int64_t>(a.value())) return *v;
    return cx.error(node, std::string(node.name()) + ": " + attr + " '" + a.value() +
                              "' is not a 64-bit integer");
}

Result<std::optional<double>> floatAttribute(const Context& cx, const pugi::xml_node& node,
                                             const char* attr) {
    const pugi::xml_attribute a = node.attribute(attr);
    if (!a) return std::optional<double>{};
    if (auto v = parseNumber<double>(a.value())) return std::optional<double>(*v);
    return cx.error(node, std::string(node.name()) + ": " + attr + " '" + a.value() +
                              "' is not a finite number");
}

Result<Field> parseField(const Context& cx, const pugi::xml_node& node, const std::string& type) {
    Field f;
    f.name = node.name();
    f.line = cx.lineOf(node);
    if (type == "Float") {
        f.type = FieldType::Float;
        const std::string precision = node.attribute("precision").as_string("double");
        if (precision != "single" && precision != "double")
            return cx.error(
                node, f.name + ": precision '" + precision + "' is neither single nor double");
        f.bits = precision == "single" ? 32 : 64;
        auto lo = floatAttribute(cx, node, "minimum");
        if (!lo) return lo.error();
        auto hi = floatAttribute(cx, node, "maximum");
        if (!hi) return hi.error();
        f.floatMinimum = *lo;
        f.floatMaximum = *hi;
        return f;
    }
    f.type = type == "Integer" ? FieldType::Integer : FieldType::ScaledInteger;
    auto lo = integerAttribute(cx, node, "minimum", std::numeric_limits<std::int64_t>::min());
    if (!lo) return lo.error();
    auto hi = integerAttribute(cx, node, "maximum", std::numeric_limits<std::int64_t>::max());
    if (!hi) return hi.error();
    if (*lo > *hi)
        return cx.error(node, f.name + ": minimum " + std::to_string(*lo) +
                                  " is greater than maximum " + std::to_string(*hi));
    f.minimum = *lo;
    f.maximum = *hi;
    f.bits = static_cast<unsigned>(
        std::bit_width(static_cast<std::uint64_t>(*hi) - static_cast<std::uint64_t>(*lo)));
    if (f.type == FieldType::ScaledInteger) {
        auto scale = floatAttribute(cx, node, "scale");
        if (!scale) return scale.error();
        auto offset = floatAttribute(cx, node, "offset");
        if (!offset) return offset.error();
        f.scale = scale->value_or(1.0);
        f.offset = offset->value_or(0.0);
        if (f.scale == 0.0) return cx.error(node, f.name + ": scale is 0");
    }
    return f;
}

// Prototypes nest a level or two in practice; the bound keeps hostile files off the stack.
constexpr int kMaxPrototypeDepth = 32;

// Bytestreams follow the prototype's terminals depth first, in document order.
Status flatten(const Context& cx, const pugi::xml_node& node, std::vector<Field>& out,
               int depth = 0) {
    if (depth > kMaxPrototypeDepth)
        return cx.error(node, "the prototype nests deeper than " +
                                  std::to_string(kMaxPrototypeDepth) + " levels");
    for (const pugi::xml_node& c : node.children()) {
        if (c.type() != pugi::node_element) continue;
        const std::string type = c.attribute("type").value();
        if (type == "Structure" || type == "Vector") {
            PCVR_TRY(flatten(cx, c, out, depth + 1));
        } else if (type == "Float" || type == "Integer" || type == "ScaledInteger") {
            auto f = parseField(cx, c, type);
            if (!f) return f.error();
            out.push_back(std::move(*f));
        } else if (type == "String") {
            return cx.error(c, std::string(c.name()) +
                                   ": String fields in a compressed vector are not supported");
        } else {
            return cx.error(c, std::string(c.name()) + ": unknown element type '" + type + "'");
        }
    }
    return Ok{};
}

Result<Scan> parseScan(const Context& cx, const pugi::xml_node& v) {
    Scan s;
    s.name = v.child("name").child_value();
    auto pose = parsePose(cx, v.child("pose"));
    if (!pose) return pose.error();
    s.pose = *pose;
    auto bounds = parseBounds(cx, v.child("cartesianBounds"));
    if (!bounds) return bounds.error();
    s.cartesianBounds = *bounds;
    auto intensity = limits(cx, v.child("intensityLimits"), "intensityMinimum", "intensityMaximum");
    if (!intensity) return intensity.error();
    s.intensityLimits = *intensity;
    const pugi::xml_node colors = v.child("colorLimits");
    const char* channels[3][2] = {{"colorRedMinimum", "colorRedMaximum"},
                                  {"colorGreenMinimum", "colorGreenMaximum"},
                                  {"colorBlueMinimum", "colorBlueMaximum"}};
    for (int c = 0; c < 3; ++c) {
        auto l = limits(cx, colors, channels[c][0], channels[c][1]);
        if (!l) return l.error();
        s.colorLimits[c] = *l;
    }

    const pugi::xml_node points = v.child("points");
    if (!points) return cx.error(v, "data3D entry '" + s.name + "' has no points element");
    s.line = cx.lineOf(points);
    if (std::string(points.attribute("type").value()) != "CompressedVector")
        return cx.error(points, "points of '" + s.name + "' are of type '" +
                                    points.attribute("type").value() + "', not CompressedVector");
    auto offset = integerAttribute(cx, points, "fileOffset", -1);
    if (!offset) return offset.error();
    auto records = integerAttribute(cx, points, "recordCount", -1);
    if (!records) return records.error();
    if (*offset < 0) return cx.error(points, "points of '" + s.name + "' have no fileOffset");
    if (*records < 0) return cx.error(points, "points of '" + s.name + "' have no recordCount");
    s.sectionOffset = static_cast<std::uint64_t>(*offset);
    s.records = static_cast<std::uint64_t>(*records);

    const pugi::xml_node prototype = points.child("prototype");
    if (!prototype) return cx.error(points, "points of '" + s.name + "' have no prototype");
    PCVR_TRY(flatten(cx, prototype, s.fields));
    if (s.fields.empty())
        return cx.error(prototype, "the prototype of '" + s.name + "' has no fields");
    // An empty codecs vector means bitPackCodec for every field, the only codec the standard
    // defines; anything else names a codec this reader does not know.
    for (const pugi::xml_node& codec : points.child("codecs").children()) {
        if (codec.type() != pugi::node_element) continue;
        bool bitPack = false;
        std::string other;
        for (const pugi::xml_node& c : codec.children()) {
            if (c.type() != pugi::node_element || std::strcmp(c.name(), "inputs") == 0) continue;
            if (std::strcmp(c.name(), "bitPackCodec") == 0)
                bitPack = true;
            else
                other = c.name();
        }
        if (!bitPack)
            return cx.error(
                codec, "codec '" + other + "' is not supported (bitPackCodec is the only one)");
    }
    return s;
}

}  // namespace

std::optional<std::pair<double, double>> Field::range() const {
    if (type == FieldType::Float) {
        if (floatMinimum && floatMaximum) return std::pair{*floatMinimum, *floatMaximum};
        return std::nullopt;
    }
    const double lo = static_cast<double>(minimum);
    const double hi = static_cast<double>(maximum);
    if (type == FieldType::Integer) return std::pair{lo, hi};
    const double a = lo * scale + offset;
    const double b = hi * scale + offset;
    return std::pair{std::min(a, b), std::max(a, b)};
}

int Scan::find(const char* fieldName) const {
    for (std::size_t i = 0; i < fields.size(); ++i)
        if (fields[i].name == fieldName) return static_cast<int>(i);
    return -1;
}

Result<Layout> parseXml(const std::string& name, const char* xml, std::size_t bytes) {
    const Context cx(name, xml, bytes);
    pugi::xml_document doc;
    const pugi::xml_parse_result parsed =
        doc.load_buffer(xml, bytes, pugi::parse_default, pugi::encoding_utf8);
    if (!parsed)
        return cx.errorAt(parsed.offset,
                          std::string("XML section does not parse: ") + parsed.description());
    const pugi::xml_node root = doc.document_element();
    if (std::strcmp(root.name(), "e57Root") != 0)
        return cx.error(root, std::string("root element is <") + root.name() + ">, not <e57Root>");
    Layout layout;
    layout.coordinateMetadata = trimmed(root.child("coordinateMetadata").child_value());
    for (const pugi::xml_node& v : root.child("data3D").children()) {
        if (v.type() != pugi::node_element) continue;
        auto scan = parseScan(cx, v);
        if (!scan) return scan.error();
        layout.scans.push_back(std::move(*scan));
    }
    return layout;
}

}  // namespace pcvr::cloud::detail::e57
