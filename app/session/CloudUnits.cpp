#include "app/session/CloudUnits.h"

#include "core/LogOnce.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <sstream>

namespace pcvr::session {
namespace {

/** Longitude and latitude that could be degrees (a CRS that says degrees over projected
 *  coordinates is lying, and the frame would be nonsense). */
bool plausibleDegrees(const Box3d& b) {
    return !b.empty() && b.min.x >= -540.0 && b.max.x <= 540.0 && b.min.y >= -90.0 &&
           b.max.y <= 90.0;
}

/** Earth-centred coordinates near the Earth's surface: from the deepest mine (6.35e6 m from the
 *  centre at the poles, less the polar flattening) to low orbit. */
bool plausibleGeocentric(const Box3d& b, double metresPerUnit) {
    const double r = glm::length(b.center()) * metresPerUnit;
    return !b.empty() && r > 6.3e6 && r < 6.4e6 + 1e6;
}

std::string number(double v) {
    std::ostringstream s;
    s.precision(10);
    s << v;
    return s.str();
}

/** The CRS a local frame is built of: the file's, the scene's degrees (WGS 84), or WGS 84 where
 *  only the units are known (a store's header). */
std::optional<geo::Crs> frameCrs(const cloud::CloudHeader& header, bool geocentric,
                                 double verticalM) {
    if (header.crsInfo && (header.crsInfo->geographic() || header.crsInfo->geocentric()))
        return header.crsInfo;
    auto wgs84 = geo::crsFromEpsg(geocentric ? 4978 : 4326);
    if (!wgs84) return std::nullopt;
    geo::Crs crs = *wgs84;
    if (!geocentric) crs.vertical = geo::Unit{"", verticalM};
    return crs;
}

}  // namespace

CloudUnits resolveUnits(const cloud::CloudHeader& header,
                        const std::optional<UnitsOverride>& override, const Box3d& centreBounds,
                        const std::string& file) {
    CloudUnits u;
    bool geographic = false;
    bool geocentric = false;
    double verticalM = 1.0;
    if (override) {
        u.source = "scene";
        u.name = override->name;
        geographic = override->geographic;
        if (!geographic) u.unitToMetre = u.verticalUnitToMetre = override->unitToMetre;
    } else if (header.units) {
        const cloud::LinearUnits& lu = *header.units;
        geographic = lu.geographic;
        geocentric = lu.geocentric;
        if (lu.horizontalM) {
            u.source = "crs";
            u.unitToMetre = *lu.horizontalM;
            u.verticalUnitToMetre = lu.verticalM.value_or(*lu.horizontalM);
            u.name = lu.horizontalName.empty() ? number(*lu.horizontalM) + " m" : lu.horizontalName;
        } else if (geographic) {
            u.source = "crs";
            u.name = lu.horizontalName.empty() ? "degree" : lu.horizontalName;
        }
        verticalM = lu.verticalM.value_or(1.0);
    }
    if (geographic || geocentric) {
        const bool plausible = geographic ? plausibleDegrees(centreBounds)
                                          : plausibleGeocentric(centreBounds, u.unitToMetre);
        if (!plausible) {
            logWarnOnce(file + (geographic
                                    ? ": the CRS says longitude and latitude, but the "
                                      "coordinates are not degrees; viewed as metres"
                                    : ": the CRS says geocentric (ECEF), but the coordinates are "
                                      "not near the Earth's surface; viewed as they are"));
            return geocentric ? u : CloudUnits{};
        }
        const std::optional<geo::Crs> crs = frameCrs(header, geocentric, verticalM);
        auto frame = crs ? geo::LocalFrame::about(*crs, centreBounds.center())
                         : Result<geo::LocalFrame>(badInput("", "", "PROJ has no WGS 84"));
        if (!frame) {
            logWarnOnce(file + ": no local frame (" + frame.error().what + "); viewed as metres");
            return geocentric ? u : CloudUnits{};
        }
        const Box3d local = frame->toLocal(centreBounds);
        const glm::dvec2 o = frame->originDeg();
        const std::string angle = u.name == "degree" ? "degrees" : u.name;
        logWarnOnce(file +
                    (geographic ? ": geographic coordinates (longitude and latitude in " + angle +
                                      ") are not a length unit"
                                : std::string(": geocentric coordinates (ECEF) have no "
                                              "up")) +
                    "; viewed in a local metric frame (east, north, up) about longitude " +
                    number(o.x) + ", latitude " + number(o.y) + " (" + number(local.size().x) +
                    " m by " + number(local.size().y) + " m)");
        u.localFrame = std::move(frame).value();
        u.unitToMetre = u.verticalUnitToMetre = 1.0;
        u.zScale = 1.0;
        return u;
    }
    // A rig scales all axes alike, so z goes into the horizontal unit instead (heights would
    // otherwise look vertical/horizontal times as large, 3.28 for metres over feet).
    if (const double zScale = cloud::zScaleFor(u.unitToMetre, u.verticalUnitToMetre);
        zScale != 1.0) {
        u.zScale = zScale;
        logOnce(LogLevel::Info, file + ": horizontal units (" + number(u.unitToMetre) +
                                    " m) and vertical units (" + number(u.verticalUnitToMetre) +
                                    " m) differ; z is scaled by " + number(u.zScale) +
                                    " into the horizontal unit");
        u.verticalUnitToMetre = u.unitToMetre;
    }
    return u;
}

}  // namespace pcvr::session
