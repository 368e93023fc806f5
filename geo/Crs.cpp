#include "geo/Crs.h"

#include "geo/detail/Proj.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <unordered_map>

namespace pcvr::geo {

const char* kindName(CrsKind kind) {
    switch (kind) {
        case CrsKind::Projected:
            return "projected";
        case CrsKind::Geographic:
            return "geographic";
        case CrsKind::Geocentric:
            return "geocentric";
        case CrsKind::Vertical:
            return "vertical";
        case CrsKind::Engineering:
            return "engineering";
    }
    return "projected";
}

namespace {

using detail::PjPtr;

Error notACrs(std::string what) {
    return badInput("", "", std::move(what));
}

std::string lower(std::string_view s) {
    std::string out(s);
    for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return out;
}

std::string number(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.12g", v);
    return text;
}

/** PROJ's units of one category ("linear", "angular") from its database, read once. */
const std::vector<Unit>& databaseUnits(const char* category) {
    static std::mutex mutex;
    static std::unordered_map<std::string, std::vector<Unit>> units;
    std::lock_guard lock(mutex);
    auto [it, added] = units.try_emplace(category);
    if (added && detail::threadContext()) {
        int count = 0;
        PROJ_UNIT_INFO** list = detail::proj().proj_get_units_from_database(
            detail::threadContext(), "EPSG", category, false, &count);
        for (int i = 0; list && i < count; ++i)
            it->second.push_back({list[i]->name, list[i]->conv_factor});
        detail::proj().proj_unit_list_destroy(list);
    }
    return it->second;
}

/** A unit's size as its name says where PROJ knows the name: writers put wrong factors beside
 *  right names (libLAS wrote UNIT["US survey foot",1.0]); PROJ keeps the factor, so the name is
 *  checked here against PROJ's own unit table and wins, with a warning. */
Unit checkedUnit(Unit u, const char* category, std::vector<std::string>& warnings) {
    if (u.name.empty()) return u;
    const std::string name = lower(u.name);
    for (const Unit& known : databaseUnits(category)) {
        if (lower(known.name) != name) continue;
        if (std::abs(known.toSi - u.toSi) > 1e-6 * known.toSi) {
            warnings.push_back("the unit \"" + u.name + "\" has the factor " + number(u.toSi) +
                               "; using " + number(known.toSi) + " as its name says");
            u.toSi = known.toSi;
        }
        return u;
    }
    return u;
}

/** The unit of a CRS's coordinate system axis, or an empty unit. */
Unit axisUnit(PJ_CONTEXT* ctx, PJ* crs, int axis) {
    PjPtr cs(detail::proj().proj_crs_get_coordinate_system(ctx, crs));
    if (!cs || axis >= detail::proj().proj_cs_get_axis_count(ctx, cs.get())) return {};
    const char* name = nullptr;
    double factor = 0.0;
    if (!detail::proj().proj_cs_get_axis_info(ctx, cs.get(), axis, nullptr, nullptr, nullptr,
                                              &factor, &name, nullptr, nullptr))
        return {};
    return {name ? name : "", factor > 0.0 && std::isfinite(factor) ? factor : 0.0};
}

int axisCount(PJ_CONTEXT* ctx, PJ* crs) {
    PjPtr cs(detail::proj().proj_crs_get_coordinate_system(ctx, crs));
    return cs ? detail::proj().proj_cs_get_axis_count(ctx, cs.get()) : 0;
}

std::optional<int> epsgOf(PJ* obj) {
    const char* auth = detail::proj().proj_get_id_auth_name(obj, 0);
    const char* code = detail::proj().proj_get_id_code(obj, 0);
    if (!auth || !code || std::strcmp(auth, "EPSG") != 0) return std::nullopt;
    char* end = nullptr;
    const long v = std::strtol(code, &end, 10);
    if (end == code || *end != '\0' || v <= 0 || v > 2147483647) return std::nullopt;
    return static_cast<int>(v);
}

/** A BoundCRS (WKT1 with TOWGS84) is its source CRS here: the datum shift does not change
 *  what the coordinates are. */
PjPtr unbound(PJ_CONTEXT* ctx, PjPtr crs) {
    if (crs && detail::proj().proj_get_type(crs.get()) == PJ_TYPE_BOUND_CRS)
        return PjPtr(detail::proj().proj_get_source_crs(ctx, crs.get()));
    return crs;
}

std::optional<CrsKind> kindOf(PJ_CONTEXT* ctx, PJ* crs) {
    switch (detail::proj().proj_get_type(crs)) {
        case PJ_TYPE_PROJECTED_CRS:
            return CrsKind::Projected;
        case PJ_TYPE_GEOGRAPHIC_2D_CRS:
        case PJ_TYPE_GEOGRAPHIC_3D_CRS:
        case PJ_TYPE_GEOGRAPHIC_CRS:
            return CrsKind::Geographic;
        case PJ_TYPE_GEOCENTRIC_CRS:
            return CrsKind::Geocentric;
        case PJ_TYPE_GEODETIC_CRS: {
            PjPtr cs(detail::proj().proj_crs_get_coordinate_system(ctx, crs));
            if (cs && detail::proj().proj_cs_get_type(ctx, cs.get()) == PJ_CS_TYPE_CARTESIAN)
                return CrsKind::Geocentric;
            return CrsKind::Geographic;
        }
        case PJ_TYPE_VERTICAL_CRS:
            return CrsKind::Vertical;
        case PJ_TYPE_ENGINEERING_CRS:
            return CrsKind::Engineering;
        default:
            return std::nullopt;
    }
}

Result<Crs> describe(PJ_CONTEXT* ctx, PjPtr object) {
    PjPtr crs = unbound(ctx, std::move(object));
    if (!crs || !detail::proj().proj_is_crs(crs.get())) return notACrs("the definition is no CRS");
    Crs out;
    out.name =
        detail::proj().proj_get_name(crs.get()) ? detail::proj().proj_get_name(crs.get()) : "";
    out.epsg = epsgOf(crs.get());

    PjPtr horizontal, vertical;
    if (detail::proj().proj_get_type(crs.get()) == PJ_TYPE_COMPOUND_CRS) {
        out.compound = true;
        horizontal = unbound(ctx, PjPtr(detail::proj().proj_crs_get_sub_crs(ctx, crs.get(), 0)));
        vertical = unbound(ctx, PjPtr(detail::proj().proj_crs_get_sub_crs(ctx, crs.get(), 1)));
        if (!horizontal) return notACrs("a compound CRS without its horizontal part");
        if (!out.epsg) out.epsg = epsgOf(horizontal.get());
    } else {
        horizontal = PjPtr(detail::proj().proj_clone(ctx, crs.get()));
    }
    const std::optional<CrsKind> kind = kindOf(ctx, horizontal.get());
    if (!kind)
        return notACrs(
            "a CRS of a kind pcvr cannot view (neither projected, geographic, "
            "geocentric, vertical nor engineering)");
    out.kind = *kind;
    if (vertical) {
        out.verticalName = detail::proj().proj_get_name(vertical.get())
                               ? detail::proj().proj_get_name(vertical.get())
                               : "";
        out.verticalEpsg = epsgOf(vertical.get());
        if (kindOf(ctx, vertical.get()) != CrsKind::Vertical)
            return notACrs("a compound CRS whose second part is not vertical");
    }

    const char* horizontalCategory = out.geographic() ? "angular" : "linear";
    if (out.kind == CrsKind::Vertical) {
        // A vertical CRS alone: z has a unit, x and y none that it states.
        out.vertical = checkedUnit(axisUnit(ctx, horizontal.get(), 0), "linear", out.warnings);
    } else {
        out.horizontal =
            checkedUnit(axisUnit(ctx, horizontal.get(), 0), horizontalCategory, out.warnings);
        if (vertical)
            out.vertical = checkedUnit(axisUnit(ctx, vertical.get(), 0), "linear", out.warnings);
        else if (axisCount(ctx, horizontal.get()) >= 3)  // 3D geographic, geocentric
            out.vertical = checkedUnit(axisUnit(ctx, horizontal.get(), 2), "linear", out.warnings);
        if (out.vertical.toSi <= 0.0) {
            out.verticalAssumed = true;
            out.vertical = out.geographic() ? Unit{"metre", 1.0} : out.horizontal;
        }
    }

    if (PjPtr ellipsoid{detail::proj().proj_get_ellipsoid(ctx, horizontal.get())}) {
        double a = 0.0, b = 0.0, rf = 0.0;
        int computed = 0;
        if (detail::proj().proj_ellipsoid_get_parameters(ctx, ellipsoid.get(), &a, &b, &computed,
                                                         &rf) &&
            a > 0.0)
            out.ellipsoid = Ellipsoid{a, std::isfinite(rf) && rf > 0.0 ? rf : 0.0};
    }
    if (PjPtr pm{detail::proj().proj_get_prime_meridian(ctx, horizontal.get())}) {
        double longitude = 0.0, factor = 0.0;
        if (detail::proj().proj_prime_meridian_get_parameters(ctx, pm.get(), &longitude, &factor,
                                                              nullptr) &&
            factor > 0.0)
            out.primeMeridianDeg = longitude * factor * 180.0 / 3.14159265358979323846;
    }
    detail::proj().proj_errno_reset(horizontal.get());
    return out;
}

bool isWordChar(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
}

/** Where the bracketed node starting at open ('[' or '(') ends (one past its closing bracket),
 *  skipping quoted strings; npos when it does not close. */
std::size_t nodeEnd(std::string_view s, std::size_t open) {
    int depth = 0;
    bool quoted = false;
    for (std::size_t i = open; i < s.size(); ++i) {
        const char c = s[i];
        if (quoted) {
            quoted = c != '"';
            continue;
        }
        if (c == '"') quoted = true;
        if (c == '[' || c == '(') ++depth;
        if ((c == ']' || c == ')') && --depth == 0) return i + 1;
    }
    return std::string_view::npos;
}

/** WKT1 with a VERT_CS nested inside a PROJCS or GEOGCS (as libLAS and some lidar writers put
 *  it, at times as VERTCS) rewritten as the COMPD_CS it means. PROJ's WKT grammar has no place for
 * such a child: it drops it with an error and the heights' unit is lost, so this one repair stays
 * here. Other text comes back as it was. */
std::string withNestedVerticalLifted(std::string_view wkt) {
    std::size_t start = 0;
    while (start < wkt.size() && std::isspace(static_cast<unsigned char>(wkt[start]))) ++start;
    const std::size_t open = wkt.find_first_of("[(", start);
    if (open == std::string_view::npos) return std::string(wkt);
    const std::string keyword = lower(wkt.substr(start, open - start));
    if (keyword != "projcs" && keyword != "geogcs") return std::string(wkt);
    const std::size_t end = nodeEnd(wkt, open);
    if (end == std::string_view::npos) return std::string(wkt);
    // The node's direct children: find VERT_CS / VERTCS at depth 1.
    int depth = 0;
    bool quoted = false;
    for (std::size_t i = open; i < end; ++i) {
        const char c = wkt[i];
        if (quoted) {
            quoted = c != '"';
            continue;
        }
        if (c == '"') quoted = true;
        if (c == '[' || c == '(') ++depth;
        if (c == ']' || c == ')') --depth;
        if (depth != 1 || !isWordChar(c) || isWordChar(wkt[i - 1])) continue;
        std::size_t j = i;
        while (j < end && isWordChar(wkt[j])) ++j;
        const std::string word = lower(wkt.substr(i, j - i));
        if ((word != "vert_cs" && word != "vertcs") || j >= end || (wkt[j] != '[' && wkt[j] != '('))
            continue;
        const std::size_t childEnd = nodeEnd(wkt, j);
        if (childEnd == std::string_view::npos || childEnd > end) return std::string(wkt);
        std::size_t cut = i;  // the comma before the child goes with it
        while (cut > open && std::isspace(static_cast<unsigned char>(wkt[cut - 1]))) --cut;
        if (cut > open && wkt[cut - 1] == ',') --cut;
        const std::string horizontal = std::string(wkt.substr(start, cut - start)) +
                                       std::string(wkt.substr(childEnd, end - childEnd));
        std::string name;
        const std::size_t q = wkt.find('"', open);
        if (q != std::string_view::npos && q < end) {
            const std::size_t qe = wkt.find('"', q + 1);
            if (qe != std::string_view::npos) name = std::string(wkt.substr(q + 1, qe - q - 1));
        }
        // ESRI's VERTCS keyword holds a VDATUM; beside a VERT_DATUM it is OGC's VERT_CS.
        std::string child(wkt.substr(i, childEnd - i));
        if (word == "vertcs" && child.find("VERT_DATUM") != std::string::npos)
            child.replace(0, j - i, "VERT_CS");
        return "COMPD_CS[\"" + name + "\"," + horizontal + "," + child + "]";
    }
    return std::string(wkt);
}

bool looksLikeWkt(std::string_view s) {
    std::size_t i = 0;
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    const std::size_t word = i;
    while (i < s.size() && isWordChar(s[i])) ++i;
    return i > word && i < s.size() && (s[i] == '[' || s[i] == '(');
}

Result<Crs> parseUncached(std::string_view text) {
    PJ_CONTEXT* ctx = detail::threadContext();
    if (!ctx) return notACrs(detail::proj().error);
    if (looksLikeWkt(text)) {
        const std::string wkt = withNestedVerticalLifted(text);
        const char* options[] = {"STRICT=NO", nullptr};
        PROJ_STRING_LIST warnings = nullptr, errors = nullptr;
        PjPtr pj(
            detail::proj().proj_create_from_wkt(ctx, wkt.c_str(), options, &warnings, &errors));
        std::vector<std::string> notes;
        for (PROJ_STRING_LIST w = warnings; w && *w; ++w) notes.push_back(*w);
        std::string firstError = errors && *errors ? *errors : "";
        detail::proj().proj_string_list_destroy(warnings);
        detail::proj().proj_string_list_destroy(errors);
        if (!pj)
            return notACrs("the WKT does not parse (PROJ: " +
                           (firstError.empty() ? detail::lastError(ctx) : firstError) + ")");
        // Lenient parsing reads past what it cannot place; say what was left out.
        if (!firstError.empty()) notes.push_back("PROJ read the WKT past an error: " + firstError);
        auto crs = describe(ctx, std::move(pj));
        if (crs) crs->warnings.insert(crs->warnings.end(), notes.begin(), notes.end());
        return crs;
    }
    const std::string s(text);
    PjPtr pj(detail::proj().proj_create(ctx, s.c_str()));
    if (!pj)
        return notACrs("PROJ cannot read the CRS \"" + s.substr(0, 80) + "\" (" +
                       detail::lastError(ctx) + ")");
    return describe(ctx, std::move(pj));
}

}  // namespace

Result<Crs> parseCrs(std::string_view definition) {
    // Records end in NULs and line breaks; they are no part of the CRS.
    definition = definition.substr(0, definition.find('\0'));
    while (!definition.empty() && std::isspace(static_cast<unsigned char>(definition.back())))
        definition.remove_suffix(1);
    if (definition.empty()) return notACrs("the CRS definition is empty");
    // A file is opened several times by one command (its header, a pass over it, the store
    // cache); PROJ parses each definition once per process.
    static std::mutex mutex;
    static std::unordered_map<std::string, Result<Crs>> cache;
    const std::string key(definition);
    {
        std::lock_guard lock(mutex);
        if (auto it = cache.find(key); it != cache.end()) return it->second;
    }
    Result<Crs> parsed = parseUncached(definition);
    std::lock_guard lock(mutex);
    return cache.try_emplace(key, std::move(parsed)).first->second;
}

Result<Crs> crsFromEpsg(int code) {
    return parseCrs("EPSG:" + std::to_string(code));
}

namespace {

std::optional<Unit> unitOfEpsg(int code, const char* category) {
    const char* name = nullptr;
    const char* type = nullptr;
    double factor = 0.0;
    const std::string text = std::to_string(code);
    if (!detail::threadContext() ||
        !detail::proj().proj_uom_get_info_from_database(detail::threadContext(), "EPSG",
                                                        text.c_str(), &name, &factor, &type) ||
        !type || std::strcmp(type, category) != 0 || !(factor > 0.0))
        return std::nullopt;
    return Unit{name ? name : "", factor};
}

}  // namespace

std::optional<Unit> linearUnitOfEpsg(int code) {
    return unitOfEpsg(code, "linear");
}

std::optional<Unit> angularUnitOfEpsg(int code) {
    return unitOfEpsg(code, "angular");
}

std::string linearUnitName(double metres) {
    for (const char* preferred : {"metre", "foot", "US survey foot"})
        for (const Unit& u : databaseUnits("linear"))
            if (u.name == preferred && std::abs(u.toSi - metres) <= 1e-9 * u.toSi) return u.name;
    for (const Unit& u : databaseUnits("linear"))
        if (std::abs(u.toSi - metres) <= 1e-9 * u.toSi) return u.name;
    return "";
}

}  // namespace pcvr::geo
