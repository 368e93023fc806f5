#include "geo/GeoKeys.h"

#include "geo/detail/Proj.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace pcvr::geo {
namespace {

// GeoTIFF 1.1 key ids (OGC 19-008r4, "GeoKey Reference").
constexpr int kModelType = 1024;
constexpr int kGtCitation = 1026;
constexpr int kGeographicType = 2048;
constexpr int kGeogCitation = 2049;
constexpr int kGeogLinearUnits = 2052;
constexpr int kGeogAngularUnits = 2054;
constexpr int kGeogEllipsoid = 2056;
constexpr int kGeogSemiMajorAxis = 2057;
constexpr int kGeogInvFlattening = 2059;
constexpr int kGeogPrimeMeridianLong = 2061;
constexpr int kProjectedCsType = 3072;
constexpr int kPcsCitation = 3073;
constexpr int kProjCoordTrans = 3075;
constexpr int kProjLinearUnits = 3076;
constexpr int kProjLinearUnitSize = 3077;
constexpr int kProjStdParallel1 = 3078;
constexpr int kProjStdParallel2 = 3079;
constexpr int kProjNatOriginLong = 3080;
constexpr int kProjNatOriginLat = 3081;
constexpr int kProjFalseEasting = 3082;
constexpr int kProjFalseNorthing = 3083;
constexpr int kProjFalseOriginLong = 3084;
constexpr int kProjFalseOriginLat = 3085;
constexpr int kProjFalseOriginEasting = 3086;
constexpr int kProjFalseOriginNorthing = 3087;
constexpr int kProjCenterLong = 3088;
constexpr int kProjCenterLat = 3089;
constexpr int kProjScaleAtNatOrigin = 3092;
constexpr int kVerticalCsType = 4096;
constexpr int kVerticalCitation = 4097;
constexpr int kVerticalUnits = 4099;
constexpr int kUserDefined = 32767;
constexpr std::uint16_t kDoubleParamsTag = 34736;
constexpr std::uint16_t kAsciiParamsTag = 34737;

// GTModelTypeGeoKey values.
constexpr int kModelProjected = 1;
constexpr int kModelGeographic = 2;
constexpr int kModelGeocentric = 3;

// ProjCoordTransGeoKey values of the methods decoded into PROJ strings.
constexpr int kTransverseMercator = 1;
constexpr int kMercator = 7;
constexpr int kLambertConic2Sp = 8;
constexpr int kLambertConic1Sp = 9;
constexpr int kAlbers = 11;
constexpr int kObliqueStereographic = 16;

struct GeoKey {
    std::uint16_t location = 0;
    std::uint16_t count = 0;
    std::uint16_t value = 0;
};

std::uint16_t u16(std::span<const unsigned char> b, std::size_t i) {
    return static_cast<std::uint16_t>(b[2 * i] | b[2 * i + 1] << 8);
}

std::string number(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.17g", v);
    return text;
}

class Keys {
  public:
    Keys(std::span<const unsigned char> keys, std::span<const unsigned char> doubles,
         std::string_view ascii)
        : mDoubles(doubles), mAscii(ascii) {
        const std::size_t words = keys.size() / 2;
        if (words < 4) return;
        // A count past the directory's end reads what is there.
        const std::size_t count = std::min<std::size_t>(u16(keys, 3), (words - 4) / 4);
        for (std::size_t i = 0; i < count; ++i) {
            const std::size_t at = 4 + 4 * i;
            mKeys.push_back(
                {u16(keys, at), GeoKey{u16(keys, at + 1), u16(keys, at + 2), u16(keys, at + 3)}});
        }
    }

    const GeoKey* key(int id) const {
        for (const auto& [k, v] : mKeys)
            if (k == id) return &v;
        return nullptr;
    }
    std::optional<int> shortValue(int id) const {
        const GeoKey* k = key(id);
        if (!k || k->location != 0) return std::nullopt;
        return k->value;
    }
    /** An EPSG code a key names: nullopt when absent, user-defined or 0 (undefined). */
    std::optional<int> code(int id) const {
        const std::optional<int> v = shortValue(id);
        return v && *v != kUserDefined && *v != 0 ? v : std::nullopt;
    }
    std::optional<double> doubleValue(int id) const {
        const GeoKey* k = key(id);
        if (!k || k->location != kDoubleParamsTag || k->count < 1) return std::nullopt;
        const std::size_t at = std::size_t{k->value} * 8;
        if (at + 8 > mDoubles.size()) return std::nullopt;
        double v;
        std::memcpy(&v, mDoubles.data() + at, 8);
        return std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
    }
    /** A citation as GeoTIFF stores it: '|'-terminated; ESRI's "GCS Name = X|..." gives X. */
    std::string citation(int id) const {
        const GeoKey* k = key(id);
        if (!k || k->location != kAsciiParamsTag || k->value >= mAscii.size()) return "";
        std::string_view s = mAscii.substr(k->value, k->count);
        s = s.substr(0, s.find_first_of("|\0", 0, 2));
        constexpr std::string_view kGcsName = "GCS Name = ";
        if (s.substr(0, kGcsName.size()) == kGcsName) s.remove_prefix(kGcsName.size());
        return std::string(s);
    }
    bool empty() const { return mKeys.empty(); }

  private:
    std::vector<std::pair<int, GeoKey>> mKeys;
    std::span<const unsigned char> mDoubles;
    std::string_view mAscii;
};

/** The length unit the keys state (an EPSG code, or user-defined with its size in metres). */
std::optional<Unit> linearUnitKey(const Keys& k, int codeKey, int sizeKey) {
    const std::optional<int> code = k.shortValue(codeKey);
    if (!code) return std::nullopt;
    if (*code == kUserDefined) {
        const std::optional<double> size = sizeKey ? k.doubleValue(sizeKey) : std::nullopt;
        if (size && *size > 0.0)
            return Unit{
                linearUnitName(*size).empty() ? std::string("user-defined") : linearUnitName(*size),
                *size};
        return std::nullopt;
    }
    return linearUnitOfEpsg(*code);
}

/** The ellipsoid the keys give (an EPSG ellipsoid, its parameters, or that of the named
 *  geographic CRS), as PROJ string parameters; WGS 84's when they give none. */
std::string ellipsoidParameters(const Keys& k) {
    std::optional<double> a = k.doubleValue(kGeogSemiMajorAxis);
    std::optional<double> rf = k.doubleValue(kGeogInvFlattening);
    if (a && *a > 0.0) return " +a=" + number(*a) + (rf && *rf > 0.0 ? " +rf=" + number(*rf) : "");
    if (const std::optional<int> code = k.code(kGeogEllipsoid))
        return " +ellps=EPSG:" + std::to_string(*code);
    if (const std::optional<int> code = k.code(kGeographicType))
        if (auto base = crsFromEpsg(*code); base && base->ellipsoid)
            return " +a=" + number(base->ellipsoid->semiMajorM) +
                   (base->ellipsoid->inverseFlattening > 0.0
                        ? " +rf=" + number(base->ellipsoid->inverseFlattening)
                        : "");
    return " +ellps=WGS84";
}

/** A user-defined projection as a PROJ string, for the methods below; "" for others. Angles of
 *  the keys are in GeogAngularUnits, lengths in ProjLinearUnits (GeoTIFF's rule); PROJ's x_0
 *  and y_0 are metres. */
std::string projectionString(const Keys& k, const Unit& length) {
    const double toDeg = angularUnitOfEpsg(k.shortValue(kGeogAngularUnits).value_or(9102))
                             .value_or(Unit{"", 0.0})
                             .toSi *
                         180.0 / std::numbers::pi;
    if (!(toDeg > 0.0) || !(length.toSi > 0.0)) return "";
    const auto angle = [&](int id) { return number(k.doubleValue(id).value_or(0.0) * toDeg); };
    const auto metres = [&](int id) {
        return number(k.doubleValue(id).value_or(0.0) * length.toSi);
    };
    const auto scale = [&](int id) { return number(k.doubleValue(id).value_or(1.0)); };
    // Some writers give a false origin through the natural-origin keys and back.
    const auto either = [&](int first, int second) {
        return k.doubleValue(first) ? first : second;
    };
    std::string s;
    switch (k.shortValue(kProjCoordTrans).value_or(0)) {
        case kTransverseMercator:
            s = "+proj=tmerc +lat_0=" + angle(kProjNatOriginLat) +
                " +lon_0=" + angle(kProjNatOriginLong) + " +k_0=" + scale(kProjScaleAtNatOrigin) +
                " +x_0=" + metres(kProjFalseEasting) + " +y_0=" + metres(kProjFalseNorthing);
            break;
        case kMercator:
            s = "+proj=merc +lon_0=" + angle(kProjNatOriginLong) +
                " +k_0=" + scale(kProjScaleAtNatOrigin) + " +x_0=" + metres(kProjFalseEasting) +
                " +y_0=" + metres(kProjFalseNorthing);
            break;
        case kLambertConic2Sp:
            s = "+proj=lcc +lat_1=" + angle(kProjStdParallel1) +
                " +lat_2=" + angle(kProjStdParallel2) +
                " +lat_0=" + angle(either(kProjFalseOriginLat, kProjNatOriginLat)) +
                " +lon_0=" + angle(either(kProjFalseOriginLong, kProjNatOriginLong)) +
                " +x_0=" + metres(either(kProjFalseOriginEasting, kProjFalseEasting)) +
                " +y_0=" + metres(either(kProjFalseOriginNorthing, kProjFalseNorthing));
            break;
        case kLambertConic1Sp:
            s = "+proj=lcc +lat_1=" + angle(kProjNatOriginLat) +
                " +lat_0=" + angle(kProjNatOriginLat) + " +lon_0=" + angle(kProjNatOriginLong) +
                " +k_0=" + scale(kProjScaleAtNatOrigin) + " +x_0=" + metres(kProjFalseEasting) +
                " +y_0=" + metres(kProjFalseNorthing);
            break;
        case kAlbers:
            s = "+proj=aea +lat_1=" + angle(kProjStdParallel1) +
                " +lat_2=" + angle(kProjStdParallel2) +
                " +lat_0=" + angle(either(kProjNatOriginLat, kProjFalseOriginLat)) +
                " +lon_0=" + angle(either(kProjNatOriginLong, kProjFalseOriginLong)) +
                " +x_0=" + metres(either(kProjFalseEasting, kProjFalseOriginEasting)) +
                " +y_0=" + metres(either(kProjFalseNorthing, kProjFalseOriginNorthing));
            break;
        case kObliqueStereographic:
            s = "+proj=sterea +lat_0=" + angle(either(kProjNatOriginLat, kProjCenterLat)) +
                " +lon_0=" + angle(either(kProjNatOriginLong, kProjCenterLong)) +
                " +k_0=" + scale(kProjScaleAtNatOrigin) + " +x_0=" + metres(kProjFalseEasting) +
                " +y_0=" + metres(kProjFalseNorthing);
            break;
        default:
            return "";
    }
    return s + ellipsoidParameters(k) + " +to_meter=" + number(length.toSi) + " +no_defs +type=crs";
}

/** The horizontal CRS the keys name, and in definition what PROJ built it of ("EPSG:n" or a
 *  PROJ string; empty where the method is not decoded). */
Result<Crs> horizontalOf(const Keys& k, int model, std::string& definition) {
    if (model == kModelGeocentric) {
        if (const std::optional<int> code = k.code(kGeographicType))
            if (auto crs = crsFromEpsg(*code); crs && crs->geocentric()) {
                definition = "EPSG:" + std::to_string(*code);
                return crs;
            }
        const Unit length = linearUnitKey(k, kGeogLinearUnits, 0).value_or(Unit{"metre", 1.0});
        definition = "+proj=geocent" + ellipsoidParameters(k) +
                     " +to_meter=" + number(length.toSi) + " +no_defs +type=crs";
        return parseCrs(definition);
    }
    if (model == kModelGeographic) {
        if (const std::optional<int> code = k.code(kGeographicType)) {
            definition = "EPSG:" + std::to_string(*code);
            return crsFromEpsg(*code);
        }
        const double pm = k.doubleValue(kGeogPrimeMeridianLong).value_or(0.0);
        definition =
            "+proj=longlat" + ellipsoidParameters(k) + " +pm=" + number(pm) + " +no_defs +type=crs";
        return parseCrs(definition);
    }
    if (const std::optional<int> code = k.code(kProjectedCsType)) {
        definition = "EPSG:" + std::to_string(*code);
        return crsFromEpsg(*code);
    }
    const std::optional<Unit> length = linearUnitKey(k, kProjLinearUnits, kProjLinearUnitSize);
    if (length)
        if (const std::string s = projectionString(k, *length); !s.empty()) {
            definition = s;
            return parseCrs(s);
        }
    // A projection the keys do not name by code, of a method not decoded here: a projected CRS
    // is viewed in its own coordinates, so its unit is all pcvr needs of it.
    Crs crs;
    crs.kind = CrsKind::Projected;
    if (length) {
        crs.horizontal = *length;
        crs.vertical = *length;
        crs.verticalAssumed = true;
    }
    return crs;
}

bool sameSize(double a, double b) {
    return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b));
}

/** Crs::wkt of the keys' CRS (crs as decoded): the CRS PROJ builds of definition with the
 *  linear unit the keys state put into its coordinate system, compound with the vertical CRS
 *  EPSG verticalCode (its unit, too, as the keys state) where there is one, or with a vertical
 *  CRS of an unknown datum where the keys state only the heights' unit, named as the keys
 *  name it, written as WKT1 (GDAL); "" where PROJ cannot build it or where its WKT, read again,
 *  would give another kind or other units than crs (never a WKT that says other than the keys). */
std::string wktOf(const std::string& definition, std::optional<int> verticalCode, const Crs& crs) {
    const detail::ProjApi& api = detail::proj();
    PJ_CONTEXT* ctx = detail::threadContext();
    if (!ctx || definition.empty()) return "";
    using detail::PjPtr;
    PjPtr horizontal(api.proj_create(ctx, definition.c_str()));
    if (!horizontal) return "";
    if (crs.kind == CrsKind::Projected || crs.kind == CrsKind::Geocentric) {
        PjPtr altered(api.proj_crs_alter_cs_linear_unit(ctx, horizontal.get(),
                                                        crs.horizontal.name.c_str(),
                                                        crs.horizontal.toSi, nullptr, nullptr));
        if (!altered) return "";
        horizontal = std::move(altered);
    }
    PjPtr vertical;
    if (crs.compound && verticalCode) {
        const std::string code = "EPSG:" + std::to_string(*verticalCode);
        PjPtr named(api.proj_create(ctx, code.c_str()));
        if (!named) return "";
        vertical = PjPtr(api.proj_crs_alter_cs_linear_unit(
            ctx, named.get(), crs.vertical.name.c_str(), crs.vertical.toSi, nullptr, nullptr));
        if (!vertical) return "";
    } else if (!crs.verticalAssumed && crs.kind == CrsKind::Projected) {
        // Heights of a stated unit and no vertical CRS named: WKT states their unit only
        // through a vertical CRS, here of a datum the keys do not name.
        const std::string name = crs.verticalName.empty() ? "unknown" : crs.verticalName;
        vertical = PjPtr(api.proj_create_vertical_crs(
            ctx, name.c_str(), "unknown", crs.vertical.name.c_str(), crs.vertical.toSi));
        if (!vertical) return "";
    }
    PjPtr whole = std::move(horizontal);
    if (vertical) {
        whole =
            PjPtr(api.proj_create_compound_crs(ctx, crs.name.c_str(), whole.get(), vertical.get()));
        if (!whole) return "";
    }
    if (!crs.name.empty())
        if (PjPtr named{api.proj_alter_name(ctx, whole.get(), crs.name.c_str())})
            whole = std::move(named);
    const char* text = api.proj_as_wkt(ctx, whole.get(), PJ_WKT1_GDAL, nullptr);
    if (!text) return "";
    const std::string wkt = text;
    auto again = parseCrs(wkt);
    if (!again || again->kind != crs.kind || !sameSize(again->horizontal.toSi, crs.horizontal.toSi))
        return "";
    if (!sameSize(again->vertical.toSi, crs.vertical.toSi)) return "";
    return wkt;
}

}  // namespace

Result<Crs> crsFromGeoKeys(std::span<const unsigned char> keyBytes,
                           std::span<const unsigned char> doubles, std::string_view ascii) {
    const Keys k(keyBytes, doubles, ascii);
    const std::optional<int> modelKey = k.shortValue(kModelType);
    const bool projectedKey = k.key(kProjectedCsType) != nullptr;
    const bool geographicKey = k.key(kGeographicType) != nullptr;
    if (k.empty() || (!modelKey && !projectedKey && !geographicKey))
        return badInput("", "", "the GeoTIFF keys name no CRS");
    const int model = modelKey ? *modelKey : projectedKey ? kModelProjected : kModelGeographic;
    if (model != kModelProjected && model != kModelGeographic && model != kModelGeocentric)
        return badInput("", "",
                        "the GeoTIFF model type " + std::to_string(model) +
                            " is neither projected, geographic nor geocentric");
    std::string definition;
    auto horizontal = horizontalOf(k, model, definition);
    if (!horizontal) return horizontal;
    Crs crs = std::move(horizontal).value();

    // Units the keys state win over the EPSG CRS's (GeoTIFF: the keys describe the raster's
    // coordinates; State Plane files name a metre CRS and feet units, with feet in them).
    if (model == kModelProjected) {
        if (const std::optional<Unit> u = linearUnitKey(k, kProjLinearUnits, kProjLinearUnitSize)) {
            if (crs.verticalAssumed) crs.vertical = *u;
            crs.horizontal = *u;
        }
    } else if (model == kModelGeographic) {
        if (const std::optional<int> code = k.shortValue(kGeogAngularUnits))
            if (const std::optional<Unit> u = angularUnitOfEpsg(*code)) crs.horizontal = *u;
    }
    std::string name = k.citation(kPcsCitation);
    if (name.empty()) name = k.citation(kGtCitation);
    if (name.empty() && model != kModelProjected) name = k.citation(kGeogCitation);
    if (!name.empty()) crs.name = name;

    if (const std::optional<int> code = k.code(kVerticalCsType)) {
        if (auto v = crsFromEpsg(*code); v && v->kind == CrsKind::Vertical) {
            crs.compound = true;
            crs.verticalName = v->name;
            crs.verticalEpsg = code;
            crs.vertical = v->vertical;
            crs.verticalAssumed = false;
        }
    }
    if (const std::optional<int> code = k.shortValue(kVerticalUnits)) {
        if (const std::optional<Unit> u = linearUnitOfEpsg(*code)) {
            crs.vertical = *u;
            crs.verticalAssumed = false;
        }
    }
    if (const std::string v = k.citation(kVerticalCitation); !v.empty()) crs.verticalName = v;
    crs.wkt = wktOf(definition, crs.compound ? crs.verticalEpsg : std::nullopt, crs);
    return crs;
}

}  // namespace pcvr::geo
