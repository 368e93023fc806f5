#include "cloud/io/detail/LasCrs.h"

#include "cloud/io/detail/LasFormat.h"
#include "core/Log.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <vector>

namespace pcvr::cloud::detail {
namespace {

constexpr double kUsSurveyFoot = 1200.0 / 3937.0;

struct NamedUnit {
    const char* name;
    double metres;
};

// EPSG unit codes as GeoTIFF's ProjLinearUnitsGeoKey and VerticalUnitsGeoKey give them.
struct UnitCode {
    int code;
    const char* name;
    double metres;
};
constexpr UnitCode kLinearCodes[] = {
    {9001, "metre", 1.0},
    {9002, "foot", 0.3048},
    {9003, "US survey foot", kUsSurveyFoot},
    {9005, "Clarke's foot", 0.3047972654},
    {9030, "nautical mile", 1852.0},
    {9036, "kilometre", 1000.0},
    {9093, "statute mile", 1609.344},
    {9096, "yard", 0.9144},
};
constexpr UnitCode kAngularCodes[] = {
    {9101, "radian", 0.0}, {9102, "degree", 0.0}, {9105, "grad", 0.0}, {9122, "degree", 0.0}};

const UnitCode* findCode(std::span<const UnitCode> table, int code) {
    for (const UnitCode& u : table)
        if (u.code == code) return &u;
    return nullptr;
}

}  // namespace

std::string linearUnitName(double metres) {
    for (const UnitCode& u : kLinearCodes)
        if (std::abs(u.metres - metres) <= 1e-9 * u.metres) return u.name;
    return "";
}

namespace {

/** Lower case, '_' as space, spaces collapsed and trimmed. */
std::string normalized(std::string_view s) {
    std::string out;
    for (char c : s) {
        c = c == '_' ? ' ' : static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        if (c == ' ' && (out.empty() || out.back() == ' ')) continue;
        out.push_back(c);
    }
    while (!out.empty() && out.back() == ' ') out.pop_back();
    return out;
}

std::optional<double> number(std::string_view s) {
    double v = 0.0;
    while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc{} || end == s.data() || !std::isfinite(v)) return std::nullopt;
    return v;
}

// --- GeoTIFF ---------------------------------------------------------------------------------

constexpr int kModelType = 1024;
constexpr int kGtCitation = 1026;
constexpr int kGeographicType = 2048;
constexpr int kGeogCitation = 2049;
constexpr int kGeogAngularUnits = 2054;
constexpr int kProjectedCsType = 3072;
constexpr int kPcsCitation = 3073;
constexpr int kProjLinearUnits = 3076;
constexpr int kProjLinearUnitSize = 3077;
constexpr int kVerticalUnits = 4099;
constexpr int kUserDefined = 32767;
constexpr std::uint16_t kDoubleParamsTag = 34736;
constexpr std::uint16_t kAsciiParamsTag = 34737;

struct GeoKey {
    std::uint16_t location = 0;
    std::uint16_t count = 0;
    std::uint16_t value = 0;
};

std::uint16_t u16(std::span<const unsigned char> b, std::size_t i) {
    return static_cast<std::uint16_t>(b[2 * i] | b[2 * i + 1] << 8);
}

/** A citation as GeoTIFF stores it: '|'-terminated; ESRI's "GCS Name = X|..." gives X. */
std::string citation(std::string_view ascii, const GeoKey& k) {
    if (k.location != kAsciiParamsTag || k.value >= ascii.size()) return "";
    std::string_view s = ascii.substr(k.value, k.count);
    s = s.substr(0, s.find_first_of("|\0", 0, 2));
    constexpr std::string_view kGcsName = "GCS Name = ";
    if (s.substr(0, kGcsName.size()) == kGcsName) s.remove_prefix(kGcsName.size());
    return std::string(s);
}

// UTM zones, whose EPSG codes say metres without a database: WGS 84 (326xx, 327xx), NAD83
// (269xx), ETRS89 (258xx).
bool utmInMetres(int code) {
    return (code >= 32601 && code <= 32660) || (code >= 32701 && code <= 32760) ||
           (code >= 26901 && code <= 26923) || (code >= 25828 && code <= 25838);
}

// --- WKT -------------------------------------------------------------------------------------

struct WktNode {
    std::string keyword;
    std::vector<std::string> args;  // quoted strings and bare values, in order
    std::vector<WktNode> children;

    const WktNode* child(std::initializer_list<const char*> names) const {
        for (const WktNode& c : children)
            for (const char* n : names)
                if (c.keyword == n) return &c;
        return nullptr;
    }
    std::string name() const { return args.empty() ? "" : args[0]; }
};

class WktParser {
  public:
    explicit WktParser(std::string_view s) : mS(s) {}

    std::optional<WktNode> parse() {
        WktNode n;
        if (!node(n, 0)) return std::nullopt;
        return n;
    }

  private:
    static constexpr int kMaxDepth = 32;

    void space() {
        while (mAt < mS.size() && std::isspace(static_cast<unsigned char>(mS[mAt]))) ++mAt;
    }
    std::string word() {
        const std::size_t start = mAt;
        while (mAt < mS.size() &&
               (std::isalnum(static_cast<unsigned char>(mS[mAt])) || mS[mAt] == '_' ||
                mS[mAt] == '.' || mS[mAt] == '-' || mS[mAt] == '+'))
            ++mAt;
        return std::string(mS.substr(start, mAt - start));
    }
    bool node(WktNode& n, int depth) {
        if (depth > kMaxDepth) return false;
        space();
        n.keyword = word();
        space();
        if (n.keyword.empty() || mAt >= mS.size() || (mS[mAt] != '[' && mS[mAt] != '('))
            return false;
        ++mAt;
        for (;;) {
            space();
            if (mAt >= mS.size()) return false;
            const char c = mS[mAt];
            if (c == ']' || c == ')') {
                ++mAt;
                return true;
            }
            if (c == ',') {
                ++mAt;
                continue;
            }
            if (c == '"') {
                std::string s;
                for (++mAt;; ++mAt) {
                    if (mAt >= mS.size()) return false;
                    if (mS[mAt] == '"') {
                        if (mAt + 1 < mS.size() && mS[mAt + 1] == '"') {
                            s.push_back('"');
                            ++mAt;
                            continue;
                        }
                        ++mAt;
                        break;
                    }
                    s.push_back(mS[mAt]);
                }
                n.args.push_back(std::move(s));
                continue;
            }
            const std::size_t mark = mAt;
            std::string w = word();
            if (w.empty()) return false;
            space();
            if (mAt < mS.size() && (mS[mAt] == '[' || mS[mAt] == '(')) {
                mAt = mark;
                WktNode child;
                if (!node(child, depth + 1)) return false;
                n.children.push_back(std::move(child));
            } else {
                n.args.push_back(std::move(w));
            }
        }
    }

    std::string_view mS;
    std::size_t mAt = 0;
};

struct Unit {
    std::string name;
    std::optional<double> metres;
};

/** A WKT UNIT/LENGTHUNIT node: the name where it is known (the factor is checked against it),
 *  else the factor. */
Unit unitOf(const WktNode& u, std::vector<std::string>& warnings) {
    Unit out{u.name(), std::nullopt};
    const std::optional<double> factor = u.args.size() > 1 ? number(u.args[1]) : std::nullopt;
    const std::optional<double> known = metresPerUnitNamed(out.name);
    if (known) {
        out.metres = known;
        if (factor && std::abs(*factor - *known) > 1e-6 * *known) {
            char metres[32];
            std::snprintf(metres, sizeof metres, "%.12g", *known);
            warnings.push_back("WKT unit \"" + out.name + "\" has the factor " + u.args[1] +
                               " to the metre; using " + metres + " as its name says");
        }
    } else if (factor && *factor > 0.0) {
        out.metres = factor;
    }
    return out;
}

/** The length unit of a projected or vertical CRS node (WKT1 UNIT, WKT2 LENGTHUNIT directly or
 *  in its first axis). */
std::optional<Unit> lengthUnit(const WktNode& crs, std::vector<std::string>& warnings) {
    if (const WktNode* u = crs.child({"UNIT", "LENGTHUNIT"})) return unitOf(*u, warnings);
    if (const WktNode* axis = crs.child({"AXIS"}))
        if (const WktNode* u = axis->child({"UNIT", "LENGTHUNIT"})) return unitOf(*u, warnings);
    return std::nullopt;
}

bool isProjected(const std::string& k) {
    return k == "PROJCS" || k == "PROJCRS" || k == "PROJECTEDCRS";
}
bool isGeographic(const std::string& k) {
    return k == "GEOGCS" || k == "GEOGCRS" || k == "GEOGRAPHICCRS" || k == "GEODCRS" ||
           k == "GEODETICCRS";
}
bool isVertical(const std::string& k) {
    return k == "VERT_CS" || k == "VERTCS" || k == "VERTCRS" || k == "VERTICALCRS";
}

template <typename T>
T loadLe(const unsigned char* p) {
    T v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

/** Reads size bytes at offset; false on a short read. */
bool readAt(std::ifstream& in, std::uint64_t offset, unsigned char* dst, std::size_t size) {
    in.clear();
    in.seekg(static_cast<std::streamoff>(offset));
    in.read(reinterpret_cast<char*>(dst), static_cast<std::streamsize>(size));
    return static_cast<std::size_t>(in.gcount()) == size;
}

constexpr std::uint16_t kGeoDoubleParamsId = 34736;
constexpr std::uint16_t kGeoAsciiParamsId = 34737;
// CRS records are short (a WKT string, a few dozen GeoTIFF keys); a longer one is not read.
constexpr std::uint64_t kMaxCrsRecordBytes = std::uint64_t{1} << 20;

/** The CRS records of a file (LASF_Projection VLRs and EVLRs) as far as they could be read. */
struct CrsRecords {
    bool present = false;  // a GeoKeyDirectory or WKT record
    std::string keys, doubles, ascii, wkt;

    static bool wanted(const unsigned char* userId, std::uint16_t id) {
        return std::memcmp(userId, las::kProjectionUserId, sizeof las::kProjectionUserId) == 0 &&
               (id == las::kGeoKeyDirectoryId || id == kGeoDoubleParamsId ||
                id == kGeoAsciiParamsId || id == las::kWktId);
    }
    void keep(std::uint16_t id, std::string body) {
        present = present || id == las::kGeoKeyDirectoryId || id == las::kWktId;
        std::string& slot = id == las::kGeoKeyDirectoryId ? keys
                            : id == kGeoDoubleParamsId    ? doubles
                            : id == kGeoAsciiParamsId     ? ascii
                                                          : wkt;
        if (slot.empty()) slot = std::move(body);  // the first of duplicates counts
    }
};

/** Reads size bytes at offset into a string; false on a short read. */
bool readBody(std::ifstream& in, std::uint64_t offset, std::uint64_t size, std::string& out) {
    out.resize(static_cast<std::size_t>(size));
    return readAt(in, offset, reinterpret_cast<unsigned char*>(out.data()), out.size());
}

// The VLRs and EVLRs are only looked at for CRS records. A malformed record chain does not make
// the points unreadable, so it ends the walk with a warning instead of failing the file.
void findCrsInVlrs(std::ifstream& in, const std::string& name, std::uint64_t headerSize,
                   std::uint32_t vlrCount, std::uint64_t pointOffset, CrsRecords& crs) {
    std::uint64_t at = headerSize;
    for (std::uint32_t i = 0; i < vlrCount; ++i) {
        std::array<unsigned char, las::kVlrHeaderSize> h{};
        if (at + h.size() > pointOffset || !readAt(in, at, h.data(), h.size())) {
            logWarn(name + ": byte " + std::to_string(at) + ": VLR " + std::to_string(i) + " of " +
                    std::to_string(vlrCount) + " runs past the point data; ignoring the rest");
            break;
        }
        const auto id = loadLe<std::uint16_t>(h.data() + las::kVlrRecordId);
        const std::uint64_t length = loadLe<std::uint16_t>(h.data() + las::kVlrLength);
        if (CrsRecords::wanted(h.data() + las::kVlrUserId, id) &&
            at + h.size() + length <= pointOffset) {
            std::string body;
            if (readBody(in, at + h.size(), length, body)) crs.keep(id, std::move(body));
        }
        at += h.size() + length;
    }
}

void findCrsInEvlrs(std::ifstream& in, const std::string& name, std::uint64_t start,
                    std::uint32_t count, std::uint64_t fileSize, CrsRecords& crs) {
    std::uint64_t at = start;
    for (std::uint32_t i = 0; i < count; ++i) {
        std::array<unsigned char, las::kEvlrHeaderSize> h{};
        if (at > fileSize || fileSize - at < h.size() || !readAt(in, at, h.data(), h.size())) {
            logWarn(name + ": byte " + std::to_string(at) + ": EVLR " + std::to_string(i) + " of " +
                    std::to_string(count) + " runs past the end of the file; ignoring the rest");
            return;
        }
        const auto id = loadLe<std::uint16_t>(h.data() + las::kVlrRecordId);
        const auto length = loadLe<std::uint64_t>(h.data() + las::kVlrLength);
        if (CrsRecords::wanted(h.data() + las::kVlrUserId, id) &&
            length <= fileSize - at - h.size()) {
            std::string body;
            if (length > kMaxCrsRecordBytes)
                logWarn(name + ": byte " + std::to_string(at) + ": CRS record of " +
                        std::to_string(length) + " bytes is too long to read; ignored");
            else if (readBody(in, at + h.size(), length, body))
                crs.keep(id, std::move(body));
        }
        if (length > fileSize) break;  // the next check would fail anyway; avoids overflow
        at += h.size() + length;
    }
}

/** The CRS's name and units from the records: WKT where there is one, else the GeoTIFF keys. */
void describeCrs(const std::string& name, const CrsRecords& r, CloudHeader& header) {
    std::optional<CrsSummary> crs;
    if (!r.wkt.empty()) crs = crsFromWkt(r.wkt);
    const auto bytes = [](const std::string& s) {
        return std::span<const unsigned char>(reinterpret_cast<const unsigned char*>(s.data()),
                                              s.size());
    };
    if (!crs && !r.keys.empty()) crs = crsFromGeoTiff(bytes(r.keys), bytes(r.doubles), r.ascii);
    if (!crs) {
        if (!r.wkt.empty() || !r.keys.empty())
            logWarn(name + ": the CRS records do not parse; its units are unknown");
        else if (header.crs)
            logWarn(name + ": a WKT CRS is flagged but no CRS record is there; units unknown");
        return;
    }
    for (const std::string& w : crs->warnings) logWarn(name + ": " + w);
    header.crsName = crs->name;
    header.units = crs->units;
}

}  // namespace

std::optional<double> metresPerUnitNamed(std::string_view name) {
    static const NamedUnit kNames[] = {
        {"metre", 1.0},
        {"meter", 1.0},
        {"metres", 1.0},
        {"meters", 1.0},
        {"m", 1.0},
        {"foot", 0.3048},
        {"feet", 0.3048},
        {"ft", 0.3048},
        {"international foot", 0.3048},
        {"international feet", 0.3048},
        {"foot (international)", 0.3048},
        {"us survey foot", kUsSurveyFoot},
        {"us survey feet", kUsSurveyFoot},
        {"foot us", kUsSurveyFoot},
        {"us foot", kUsSurveyFoot},
        {"us feet", kUsSurveyFoot},
        {"ftus", kUsSurveyFoot},
        {"survey foot", kUsSurveyFoot},
        {"foot (us survey)", kUsSurveyFoot},
        {"kilometre", 1000.0},
        {"kilometer", 1000.0},
        {"km", 1000.0},
        {"yard", 0.9144},
    };
    const std::string n = normalized(name);
    for (const NamedUnit& u : kNames)
        if (n == u.name) return u.metres;
    return std::nullopt;
}

std::optional<CrsSummary> crsFromGeoTiff(std::span<const unsigned char> keys,
                                         std::span<const unsigned char> doubles,
                                         std::string_view ascii) {
    const std::size_t words = keys.size() / 2;
    if (words < 4) return std::nullopt;
    const std::size_t count = std::min<std::size_t>(u16(keys, 3), (words - 4) / 4);
    std::vector<std::pair<int, GeoKey>> found;
    for (std::size_t i = 0; i < count; ++i) {
        const std::size_t at = 4 + 4 * i;
        found.push_back(
            {u16(keys, at), GeoKey{u16(keys, at + 1), u16(keys, at + 2), u16(keys, at + 3)}});
    }
    const auto key = [&](int id) -> const GeoKey* {
        for (const auto& [k, v] : found)
            if (k == id) return &v;
        return nullptr;
    };
    const auto shortValue = [&](int id) -> std::optional<int> {
        const GeoKey* k = key(id);
        if (!k || k->location != 0) return std::nullopt;
        return k->value;
    };
    const auto doubleValue = [&](int id) -> std::optional<double> {
        const GeoKey* k = key(id);
        if (!k || k->location != kDoubleParamsTag || k->count < 1) return std::nullopt;
        const std::size_t at = std::size_t{k->value} * 8;
        if (at + 8 > doubles.size()) return std::nullopt;
        double v;
        std::memcpy(&v, doubles.data() + at, 8);
        return std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
    };
    const std::optional<int> model = shortValue(kModelType);
    const std::optional<int> projected = shortValue(kProjectedCsType);
    const std::optional<int> geographicType = shortValue(kGeographicType);
    if (!model && !projected && !geographicType) return std::nullopt;

    CrsSummary out;
    const bool geographic = model ? *model == 2 : !projected && geographicType;
    LinearUnits& u = out.units;
    u.geographic = geographic;
    if (const GeoKey* k = key(kPcsCitation)) out.name = citation(ascii, *k);
    if (out.name.empty())
        if (const GeoKey* k = key(kGtCitation)) out.name = citation(ascii, *k);
    if (out.name.empty() && geographic)
        if (const GeoKey* k = key(kGeogCitation)) out.name = citation(ascii, *k);
    if (out.name.empty() && projected && *projected != kUserDefined)
        out.name = "EPSG:" + std::to_string(*projected);
    if (out.name.empty() && geographic && geographicType && *geographicType != kUserDefined)
        out.name = "EPSG:" + std::to_string(*geographicType);

    if (geographic) {
        const UnitCode* a = findCode(kAngularCodes, shortValue(kGeogAngularUnits).value_or(9102));
        u.horizontalName = a ? a->name : "degree";
    } else if (const std::optional<int> code = shortValue(kProjLinearUnits)) {
        if (const UnitCode* c = findCode(kLinearCodes, *code)) {
            u.horizontalName = c->name;
            u.horizontalM = c->metres;
        } else if (const std::optional<double> size = doubleValue(kProjLinearUnitSize);
                   size && *size > 0.0) {
            u.horizontalName = "user-defined";
            u.horizontalM = size;
        }
    } else if (projected && utmInMetres(*projected)) {
        u.horizontalName = "metre";
        u.horizontalM = 1.0;
    }

    if (const std::optional<int> code = shortValue(kVerticalUnits);
        code && findCode(kLinearCodes, *code)) {
        const UnitCode* c = findCode(kLinearCodes, *code);
        u.verticalName = c->name;
        u.verticalM = c->metres;
    } else if (geographic) {
        // Heights of geographic CRSs are ellipsoidal or gravity-related metres unless stated.
        u.verticalName = "metre";
        u.verticalM = 1.0;
        u.verticalAssumed = true;
    } else if (u.horizontalM) {
        u.verticalName = u.horizontalName;
        u.verticalM = u.horizontalM;
        u.verticalAssumed = true;
    }
    return out;
}

std::optional<CrsSummary> crsFromWkt(std::string_view wkt) {
    wkt = wkt.substr(0, wkt.find('\0'));
    std::optional<WktNode> root = WktParser(wkt).parse();
    if (!root) return std::nullopt;
    CrsSummary out;
    LinearUnits& u = out.units;
    std::vector<std::string>& warnings = out.warnings;

    const WktNode* horizontal = nullptr;
    const WktNode* vertical = nullptr;
    if (root->keyword == "COMPD_CS" || root->keyword == "COMPOUNDCRS") {
        for (const WktNode& c : root->children) {
            if (!horizontal && (isProjected(c.keyword) || isGeographic(c.keyword))) horizontal = &c;
            if (!vertical && isVertical(c.keyword)) vertical = &c;
        }
    } else if (isProjected(root->keyword) || isGeographic(root->keyword)) {
        horizontal = &*root;
        // Some writers nest the vertical CRS inside the projected one.
        for (const WktNode& c : root->children)
            if (!vertical && isVertical(c.keyword)) vertical = &c;
    } else if (isVertical(root->keyword)) {
        vertical = &*root;
    } else {
        return std::nullopt;
    }
    out.name = root->name();

    if (horizontal && isGeographic(horizontal->keyword)) {
        u.geographic = true;
        const WktNode* a = horizontal->child({"UNIT", "ANGLEUNIT"});
        u.horizontalName = a ? a->name() : "degree";
    } else if (horizontal) {
        if (std::optional<Unit> l = lengthUnit(*horizontal, warnings)) {
            u.horizontalName = l->name;
            u.horizontalM = l->metres;
        }
    }
    if (vertical) {
        if (std::optional<Unit> l = lengthUnit(*vertical, warnings)) {
            u.verticalName = l->name;
            u.verticalM = l->metres;
        }
    } else if (u.geographic) {
        u.verticalName = "metre";
        u.verticalM = 1.0;
        u.verticalAssumed = true;
    } else if (u.horizontalM) {
        u.verticalName = u.horizontalName;
        u.verticalM = u.horizontalM;
        u.verticalAssumed = true;
    }
    return out;
}

void readLasCrs(std::ifstream& in, const std::string& name, std::span<const unsigned char> header,
                std::uint64_t headerSize, std::uint64_t pointOffset, std::uint64_t fileSize,
                CloudHeader& out) {
    if (header.size() < las::kHeaderSize12) return;
    const int minor = header[las::kVersionMinor];
    const std::uint16_t encoding = loadLe<std::uint16_t>(header.data() + las::kGlobalEncoding);
    const std::uint32_t vlrCount = loadLe<std::uint32_t>(header.data() + las::kVlrCount);
    CrsRecords crs;
    findCrsInVlrs(in, name, headerSize, vlrCount, pointOffset, crs);
    if (minor >= 4 && header.size() >= las::kEvlrCount + 4) {
        const auto evlrStart = loadLe<std::uint64_t>(header.data() + las::kEvlrStart);
        const auto evlrCount = loadLe<std::uint32_t>(header.data() + las::kEvlrCount);
        if (evlrCount > 0) findCrsInEvlrs(in, name, evlrStart, evlrCount, fileSize, crs);
    }
    out.crs = (minor >= 4 && (encoding & las::kGlobalEncodingWkt) != 0) || crs.present;
    describeCrs(name, crs, out);
    in.clear();
}

}  // namespace pcvr::cloud::detail
