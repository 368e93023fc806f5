// PLY reader: ascii, binary_little_endian and binary_big_endian; points from the "vertex" element.
//
// Attribute mapping (the PLY format fixes no units, so these are this reader's conventions):
// - colour (red/green/blue, r/g/b or diffuse_red/...; all three needed): 1-byte integer types are
//   kept as 0..255 (declared depth 8), wider integer types as 0..65535 (declared depth 16), float
//   and double are taken as normalised 0..1 and scaled to 0..255 (declared depth 8). Out-of-range
//   values are clamped.
// - intensity (intensity or scalar_intensity): integer types are kept, clamped to 0..65535; float
//   and double are taken as normalised 0..1 and scaled to 0..65535 (so 0.5 becomes 32768), clamped.
// - classification (classification or scalar_classification): rounded, clamped to 0..255.
// - normals (nx/ny/nz or normal_x/...; all three needed): cast to float.
// Elements before the vertex element are skipped, elements after it are never read. ASCII records
// are one line each.

#include "cloud/io/detail/Readers.h"
#include "cloud/io/detail/TextParse.h"

#include <array>
#include <bit>
#include <optional>

namespace pcvr::cloud::detail {
namespace {

// A header larger than this without end_header is taken as not a PLY header at all.
constexpr std::uint64_t kMaxHeaderBytes = 1u << 20;

enum class PlyType : std::uint8_t { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

std::optional<PlyType> parseType(std::string_view s) {
    struct Name {
        std::string_view name;
        PlyType type;
    };
    static constexpr std::array<Name, 16> kNames{{
        {"char", PlyType::Int8},
        {"int8", PlyType::Int8},
        {"uchar", PlyType::UInt8},
        {"uint8", PlyType::UInt8},
        {"short", PlyType::Int16},
        {"int16", PlyType::Int16},
        {"ushort", PlyType::UInt16},
        {"uint16", PlyType::UInt16},
        {"int", PlyType::Int32},
        {"int32", PlyType::Int32},
        {"uint", PlyType::UInt32},
        {"uint32", PlyType::UInt32},
        {"float", PlyType::Float32},
        {"float32", PlyType::Float32},
        {"double", PlyType::Float64},
        {"float64", PlyType::Float64},
    }};
    for (const Name& n : kNames)
        if (n.name == s) return n.type;
    return std::nullopt;
}

std::size_t sizeOf(PlyType t) {
    switch (t) {
        case PlyType::Int8:
        case PlyType::UInt8:
            return 1;
        case PlyType::Int16:
        case PlyType::UInt16:
            return 2;
        case PlyType::Int32:
        case PlyType::UInt32:
        case PlyType::Float32:
            return 4;
        case PlyType::Float64:
            return 8;
    }
    return 0;
}

bool isFloat(PlyType t) {
    return t == PlyType::Float32 || t == PlyType::Float64;
}

enum class Encoding { Ascii, BinaryLittle, BinaryBig };

// What a vertex property means to the reader.
enum class Role : std::uint8_t { None, X, Y, Z, R, G, B, Intensity, Classification, Nx, Ny, Nz };

Role roleOf(const std::string& name) {
    struct Name {
        std::string_view name;
        Role role;
    };
    static constexpr std::array<Name, 22> kNames{{
        {"x", Role::X},
        {"y", Role::Y},
        {"z", Role::Z},
        {"red", Role::R},
        {"green", Role::G},
        {"blue", Role::B},
        {"r", Role::R},
        {"g", Role::G},
        {"b", Role::B},
        {"diffuse_red", Role::R},
        {"diffuse_green", Role::G},
        {"diffuse_blue", Role::B},
        {"intensity", Role::Intensity},
        {"scalar_intensity", Role::Intensity},
        {"classification", Role::Classification},
        {"scalar_classification", Role::Classification},
        {"nx", Role::Nx},
        {"ny", Role::Ny},
        {"nz", Role::Nz},
        {"normal_x", Role::Nx},
        {"normal_y", Role::Ny},
        {"normal_z", Role::Nz},
    }};
    for (const Name& n : kNames)
        if (n.name == name) return n.role;
    return Role::None;
}

struct Property {
    std::string name;
    PlyType type = PlyType::Float32;
    bool list = false;
    PlyType countType = PlyType::UInt8;  // lists only
    Role role = Role::None;
};

struct Element {
    std::string name;
    std::uint64_t count = 0;
    std::uint64_t headerLine = 0;
    std::vector<Property> properties;

    bool hasLists() const {
        for (const Property& p : properties)
            if (p.list) return true;
        return false;
    }
    // Bytes of a binary record with every list empty; the exact size when there are no lists.
    std::uint64_t minBinaryBytes() const {
        std::uint64_t n = 0;
        for (const Property& p : properties) n += sizeOf(p.list ? p.countType : p.type);
        return n;
    }
    // Every ascii record is a line, and every line but a last one without "\n" has one: a bound
    // that rejects absurd counts but that no file with short or malformed lines trips early.
    static std::uint64_t minAsciiBytes() { return 1; }
};

// Fixed-size loads, so that the compiler emits one move (and one byte swap) per value.
template <typename T>
T load(const char* p, bool swap) {
    std::array<char, sizeof(T)> b;
    std::memcpy(b.data(), p, sizeof(T));
    if (swap) std::reverse(b.begin(), b.end());
    return std::bit_cast<T>(b);
}

double decode(const char* p, PlyType t, bool swap) {
    switch (t) {
        case PlyType::Int8:
            return load<std::int8_t>(p, swap);
        case PlyType::UInt8:
            return load<std::uint8_t>(p, swap);
        case PlyType::Int16:
            return load<std::int16_t>(p, swap);
        case PlyType::UInt16:
            return load<std::uint16_t>(p, swap);
        case PlyType::Int32:
            return load<std::int32_t>(p, swap);
        case PlyType::UInt32:
            return load<std::uint32_t>(p, swap);
        case PlyType::Float32:
            return load<float>(p, swap);
        case PlyType::Float64:
            return load<double>(p, swap);
    }
    return 0.0;
}

class PlyReader final : public PointReader {
  public:
    const CloudHeader& header() const override { return mHeader; }

    Status open(const std::filesystem::path& file) {
        PCVR_TRY(mIn.open(file));
        PCVR_TRY(parseHeader());
        PCVR_TRY(checkSizes());
        PCVR_TRY(skipElementsBeforeVertex());
        return Ok{};
    }

    Result<std::size_t> read(PointChunk& out, std::size_t maxPoints) override {
        out.reset(mHeader.attributes);
        if (mError) return *mError;
        const std::uint64_t want = std::min<std::uint64_t>(maxPoints, mVertex.count - mDone);
        // A caller may ask for more points than it means to hold; reserve no more than a chunk.
        out.position.reserve(
            static_cast<std::size_t>(std::min<std::uint64_t>(want, kDefaultChunkPoints)));
        for (std::uint64_t i = 0; i < want; ++i) {
            Status s = mEncoding == Encoding::Ascii ? readAsciiVertex() : readBinaryVertex();
            if (!s) {
                mError = s.error();
                out.reset(mHeader.attributes);
                return *mError;
            }
            if (!appendVertex(out)) {
                mError =
                    mEncoding == Encoding::Ascii
                        ? badInputLine(mIn.name(), mIn.line(), "coordinate is NaN or infinite")
                        : badInputAt(mIn.name(), mRecordStart, "coordinate is NaN or infinite");
                out.reset(mHeader.attributes);
                return *mError;
            }
            ++mDone;
        }
        return out.size();
    }

  private:
    Error headerError(std::string what) const {
        return badInputLine(mIn.name(), mIn.line(), std::move(what));
    }

    Status parseHeader() {
        std::string line;
        std::vector<std::string_view> tok;
        bool haveFormat = false;
        for (;;) {
            if (mIn.offset() >= kMaxHeaderBytes)
                return headerError("no end_header within the first " +
                                   std::to_string(kMaxHeaderBytes) + " bytes");
            auto got = mIn.readLine(line, kMaxHeaderBytes);
            if (!got) return got.error();
            if (!*got) return headerError("the file ends before end_header");
            splitWhitespace(line, tok);
            if (mIn.line() == 1) {
                if (tok.size() != 1 || tok[0] != "ply") return headerError("not a PLY file");
                continue;
            }
            if (tok.empty()) continue;
            const std::string_view key = tok[0];
            if (key == "comment" || key == "obj_info") continue;
            if (key == "end_header") break;
            if (key == "format") {
                if (tok.size() != 3) return headerError("expected 'format <encoding> <version>'");
                if (tok[1] == "ascii")
                    mEncoding = Encoding::Ascii;
                else if (tok[1] == "binary_little_endian")
                    mEncoding = Encoding::BinaryLittle;
                else if (tok[1] == "binary_big_endian")
                    mEncoding = Encoding::BinaryBig;
                else
                    return headerError("unknown format " + quote(tok[1]));
                mHeader.version = std::string(tok[1]) + " " + std::string(tok[2]);
                haveFormat = true;
            } else if (key == "element") {
                Element e;
                if (tok.size() != 3) return headerError("expected 'element <name> <count>'");
                if (!parseUint(tok[2], e.count))
                    return headerError("element " + quote(tok[1]) + " count " + quote(tok[2]) +
                                       " is not a whole number from 0 to " +
                                       std::to_string(~std::uint64_t{0}));
                e.name = std::string(tok[1]);
                e.headerLine = mIn.line();
                mElements.push_back(std::move(e));
            } else if (key == "property") {
                if (mElements.empty()) return headerError("property before any element");
                Property p;
                if (tok.size() == 5 && tok[1] == "list") {
                    auto ct = parseType(tok[2]);
                    auto it = parseType(tok[3]);
                    if (!ct) return headerError("unknown property type " + quote(tok[2]));
                    if (!it) return headerError("unknown property type " + quote(tok[3]));
                    if (isFloat(*ct)) return headerError("list count type must be an integer");
                    p.list = true;
                    p.countType = *ct;
                    p.type = *it;
                    p.name = std::string(tok[4]);
                } else if (tok.size() == 3) {
                    auto t = parseType(tok[1]);
                    if (!t) return headerError("unknown property type " + quote(tok[1]));
                    p.type = *t;
                    p.name = std::string(tok[2]);
                } else {
                    return headerError(
                        "expected 'property <type> <name>' or "
                        "'property list <count type> <type> <name>'");
                }
                mElements.back().properties.push_back(std::move(p));
            } else {
                return headerError("unknown header keyword " + quote(key));
            }
        }
        if (!haveFormat) return headerError("no format line before end_header");
        mEndHeaderLine = mIn.line();
        return resolveVertex();
    }

    Status resolveVertex() {
        mVertexIndex = mElements.size();
        for (std::size_t i = 0; i < mElements.size(); ++i)
            if (mElements[i].name == "vertex") {
                mVertexIndex = i;
                break;
            }
        if (mVertexIndex == mElements.size())
            return badInputLine(mIn.name(), mEndHeaderLine, "no vertex element");
        Element& v = mElements[mVertexIndex];
        std::array<int, 12> seen{};
        for (Property& p : v.properties) {
            const Role r = roleOf(p.name);
            // The first property of a name wins; later duplicates are carried but not read.
            if (r == Role::None || seen[static_cast<int>(r)]++) continue;
            if (p.list) {
                if (r == Role::X || r == Role::Y || r == Role::Z)
                    return badInputLine(mIn.name(), v.headerLine,
                                        "vertex property " + quote(p.name) + " is a list");
                continue;
            }
            p.role = r;
        }
        for (auto [role, name] : {std::pair{Role::X, "x"}, {Role::Y, "y"}, {Role::Z, "z"}})
            if (!seen[static_cast<int>(role)])
                return badInputLine(mIn.name(), v.headerLine,
                                    std::string("vertex element has no ") + name + " property");
        auto has = [&](Role r) {
            for (const Property& p : v.properties)
                if (p.role == r) return true;
            return false;
        };
        mHeader.format = "PLY";
        mHeader.declaredPoints = v.count;
        if (has(Role::R) && has(Role::G) && has(Role::B)) {
            mHeader.attributes |= kRgb;
            mHeader.declaredColorDepth = 8;
            for (const Property& p : v.properties)
                if ((p.role == Role::R || p.role == Role::G || p.role == Role::B) &&
                    !isFloat(p.type) && sizeOf(p.type) > 1)
                    mHeader.declaredColorDepth = 16;
        }
        if (has(Role::Intensity)) mHeader.attributes |= kIntensity;
        if (has(Role::Classification)) mHeader.attributes |= kClassification;
        if (has(Role::Nx) && has(Role::Ny) && has(Role::Nz)) mHeader.attributes |= kNormal;
        mVertex = v;
        return Ok{};
    }

    // Rejects counts whose records cannot fit in the file before anything is read or reserved.
    Status checkSizes() {
        std::uint64_t left = mIn.remaining();
        for (std::size_t i = 0; i <= mVertexIndex; ++i) {
            const Element& e = mElements[i];
            const std::uint64_t minBytes =
                mEncoding == Encoding::Ascii ? e.minAsciiBytes() : e.minBinaryBytes();
            if (minBytes == 0) continue;
            if (e.count > left / minBytes)
                return badInputLine(mIn.name(), e.headerLine,
                                    "element " + e.name + " declares " + std::to_string(e.count) +
                                        " records of at least " + std::to_string(minBytes) +
                                        " bytes, but only " + std::to_string(left) +
                                        " bytes of data follow");
            left -= e.count * minBytes;
        }
        return Ok{};
    }

    Status skipElementsBeforeVertex() {
        std::string line;
        for (std::size_t i = 0; i < mVertexIndex; ++i) {
            const Element& e = mElements[i];
            if (mEncoding == Encoding::Ascii) {
                for (std::uint64_t r = 0; r < e.count; ++r) {
                    auto got = mIn.readLine(line);
                    if (!got) return got.error();
                    if (!*got)
                        return badInputLine(mIn.name(), mIn.line(),
                                            "the file ends inside element " + e.name);
                }
            } else if (!e.hasLists()) {
                if (!mIn.skip(e.count * e.minBinaryBytes()))
                    return badInputAt(mIn.name(), mIn.size(),
                                      "the file ends inside element " + e.name);
            } else {
                for (std::uint64_t r = 0; r < e.count; ++r) {
                    const std::uint64_t start = mIn.offset();
                    for (const Property& p : e.properties)
                        PCVR_TRY(readBinaryProperty(p, e, r, start));
                }
            }
        }
        return Ok{};
    }

    // Record index (0-based) of element e, which starts at byte start, is cut off by the file's
    // end.
    Error truncated(const Element& e, std::uint64_t index, std::uint64_t start) const {
        return badInputAt(mIn.name(), start,
                          "the file ends inside " + e.name + " " + std::to_string(index) + " of " +
                              std::to_string(e.count) + " (truncated)");
    }

    // Reads one binary property of record index of e (starting at byte start); a scalar's value
    // lands in mValue, a list is skipped.
    Status readBinaryProperty(const Property& p, const Element& e, std::uint64_t index,
                              std::uint64_t start) {
        if (!p.list) {
            const std::size_t n = sizeOf(p.type);
            if (mIn.fill(n) < n) return truncated(e, index, start);
            mValue = decode(mIn.data(), p.type, swapBytes());
            mIn.consume(n);
            return Ok{};
        }
        const std::size_t cn = sizeOf(p.countType);
        if (mIn.fill(cn) < cn) return truncated(e, index, start);
        const double count = decode(mIn.data(), p.countType, swapBytes());
        if (count < 0)
            return badInputAt(mIn.name(), mIn.offset(), "negative list count in " + e.name);
        mIn.consume(cn);
        if (!mIn.skip(static_cast<std::uint64_t>(count) * sizeOf(p.type)))
            return truncated(e, index, start);
        return Ok{};
    }

    bool swapBytes() const {
        return (mEncoding == Encoding::BinaryBig) != (std::endian::native == std::endian::big);
    }

    Status readBinaryVertex() {
        mRecordStart = mIn.offset();
        const Element& v = mVertex;
        if (!v.hasLists()) {
            const std::size_t n = static_cast<std::size_t>(v.minBinaryBytes());
            if (n > InputFile::kBufferBytes)
                return badInputAt(mIn.name(), mRecordStart, "vertex record too large");
            if (mIn.fill(n) < n) return truncated(v, mDone, mRecordStart);
            const char* rec = mIn.data();
            const bool swap = swapBytes();
            std::size_t at = 0;
            for (const Property& p : v.properties) {
                if (p.role != Role::None)
                    mValues[static_cast<int>(p.role)] = {decode(rec + at, p.type, swap), p.type};
                at += sizeOf(p.type);
            }
            mIn.consume(n);
            return Ok{};
        }
        for (const Property& p : v.properties) {
            PCVR_TRY(readBinaryProperty(p, v, mDone, mRecordStart));
            if (p.role != Role::None) mValues[static_cast<int>(p.role)] = {mValue, p.type};
        }
        return Ok{};
    }

    Status readAsciiVertex() {
        auto got = mIn.readLine(mLine);
        if (!got) return got.error();
        if (!*got)
            return badInputLine(mIn.name(), mIn.line(),
                                "the file ends after " + std::to_string(mDone) + " of " +
                                    std::to_string(mVertex.count) + " vertices (truncated)");
        splitWhitespace(mLine, mTokens);
        std::size_t at = 0;
        auto tooFew = [&] {
            return badInputLine(
                mIn.name(), mIn.line(),
                "too few values for a vertex (" + std::to_string(mTokens.size()) + ")");
        };
        for (const Property& p : mVertex.properties) {
            if (at >= mTokens.size()) return tooFew();
            if (p.list) {
                std::uint64_t count = 0;
                if (!parseUint(mTokens[at], count))
                    return badInputLine(mIn.name(), mIn.line(),
                                        "list count " + quote(mTokens[at]) + " is not a count");
                ++at;
                if (count > mTokens.size() - at) return tooFew();
                at += static_cast<std::size_t>(count);
                continue;
            }
            if (p.role != Role::None) {
                double v = 0;
                if (!parseDouble(mTokens[at], v))
                    return badInputLine(
                        mIn.name(), mIn.line(),
                        "value " + quote(mTokens[at]) + " of " + p.name + " is not a number");
                mValues[static_cast<int>(p.role)] = {v, p.type};
            }
            ++at;
        }
        if (at != mTokens.size())
            return badInputLine(mIn.name(), mIn.line(),
                                std::to_string(mTokens.size()) + " values where the header " +
                                    "declares " + std::to_string(at));
        return Ok{};
    }

    static std::uint16_t colorOf(double v, PlyType t) {
        if (isFloat(t)) return unitToU8(v);
        return sizeOf(t) == 1 ? toU8(v) : toU16(v);
    }

    // Converts the decoded values of one vertex; false if a coordinate is not finite.
    bool appendVertex(PointChunk& out) const {
        auto val = [&](Role r) { return mValues[static_cast<int>(r)]; };
        const glm::dvec3 p{val(Role::X).v, val(Role::Y).v, val(Role::Z).v};
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return false;
        out.position.push_back(p);
        if (out.has(kRgb))
            out.rgb.emplace_back(colorOf(val(Role::R).v, val(Role::R).t),
                                 colorOf(val(Role::G).v, val(Role::G).t),
                                 colorOf(val(Role::B).v, val(Role::B).t));
        if (out.has(kIntensity)) {
            const Value i = val(Role::Intensity);
            out.intensity.push_back(isFloat(i.t) ? unitToU16(i.v) : toU16(i.v));
        }
        if (out.has(kClassification))
            out.classification.push_back(toU8(val(Role::Classification).v));
        if (out.has(kNormal))
            out.normal.emplace_back(static_cast<float>(val(Role::Nx).v),
                                    static_cast<float>(val(Role::Ny).v),
                                    static_cast<float>(val(Role::Nz).v));
        return true;
    }

    struct Value {
        double v = 0.0;
        PlyType t = PlyType::Float64;
    };

    InputFile mIn;
    CloudHeader mHeader;
    Encoding mEncoding = Encoding::Ascii;
    std::vector<Element> mElements;
    std::size_t mVertexIndex = 0;
    Element mVertex;
    std::uint64_t mEndHeaderLine = 0;
    std::uint64_t mDone = 0;         // vertices read so far
    std::uint64_t mRecordStart = 0;  // byte offset of the binary vertex being read
    std::optional<Error> mError;
    std::array<Value, 12> mValues{};
    double mValue = 0.0;
    std::string mLine;
    std::vector<std::string_view> mTokens;
};

}  // namespace

Result<std::unique_ptr<PointReader>> openPly(const std::filesystem::path& file) {
    auto reader = std::make_unique<PlyReader>();
    PCVR_TRY(reader->open(file));
    return std::unique_ptr<PointReader>(std::move(reader));
}

}  // namespace pcvr::cloud::detail
