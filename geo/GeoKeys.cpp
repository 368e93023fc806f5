#include "geo/GeoKeys.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <numbers>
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

Result<Crs> horizontalOf(const Keys& k, int model) {
    if (model == kModelGeocentric) {
        if (const std::optional<int> code = k.code(kGeographicType))
            if (auto crs = crsFromEpsg(*code); crs && crs->geocentric()) return crs;
        const Unit length = linearUnitKey(k, kGeogLinearUnits, 0).value_or(Unit{"metre", 1.0});
        return parseCrs("+proj=geocent" + ellipsoidParameters(k) +
                        " +to_meter=" + number(length.toSi) + " +no_defs +type=crs");
    }
    if (model == kModelGeographic) {
        if (const std::optional<int> code = k.code(kGeographicType)) return crsFromEpsg(*code);
        const double pm = k.doubleValue(kGeogPrimeMeridianLong).value_or(0.0);
        return parseCrs("+proj=longlat" + ellipsoidParameters(k) + " +pm=" + number(pm) +
                        " +no_defs +type=crs");
    }
    if (const std::optional<int> code = k.code(kProjectedCsType)) return crsFromEpsg(*code);
    const std::optional<Unit> length = linearUnitKey(k, kProjLinearUnits, kProjLinearUnitSize);
    if (length)
        if (const std::string s = projectionString(k, *length); !s.empty()) return parseCrs(s);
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
    auto horizontal = horizontalOf(k, model);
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
    return crs;
}

}  // namespace pcvr::geo
