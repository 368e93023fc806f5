#include "app/session/CloudUnits.h"

#include "core/Log.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

namespace pcvr::session {
namespace {

// WGS 84.
constexpr double kSemiMajorM = 6378137.0;
constexpr double kFlattening = 1.0 / 298.257223563;

/** Longitude and latitude that could be degrees (a CRS that says degrees over projected
 *  coordinates is lying, and the frame would be nonsense). */
bool plausibleDegrees(const Box3d& b) {
    return !b.empty() && b.min.x >= -540.0 && b.max.x <= 540.0 && b.min.y >= -90.0 &&
           b.max.y <= 90.0;
}

std::string number(double v) {
    std::ostringstream s;
    s.precision(10);
    s << v;
    return s.str();
}

class LocalFrameReader final : public cloud::PointReader {
  public:
    LocalFrameReader(std::unique_ptr<cloud::PointReader> reader, const LocalFrame& frame)
        : mReader(std::move(reader)), mFrame(frame), mHeader(mReader->header()) {
        if (mHeader.headerBounds) mHeader.headerBounds = mFrame.toLocal(*mHeader.headerBounds);
        // Its points are metres now, and so is a store built from it.
        cloud::LinearUnits metres;
        metres.horizontalM = metres.verticalM = 1.0;
        metres.horizontalName = metres.verticalName = "metre";
        mHeader.units = metres;
    }
    const cloud::CloudHeader& header() const override { return mHeader; }
    Result<std::size_t> read(cloud::PointChunk& out, std::size_t maxPoints) override {
        auto n = mReader->read(out, maxPoints);
        if (!n) return n;
        for (glm::dvec3& p : out.position) p = mFrame.toLocal(p);
        return n;
    }
    std::uint64_t invalidPoints() const override { return mReader->invalidPoints(); }

  private:
    std::unique_ptr<cloud::PointReader> mReader;
    LocalFrame mFrame;
    cloud::CloudHeader mHeader;
};

class ZScaledReader final : public cloud::PointReader {
  public:
    ZScaledReader(std::unique_ptr<cloud::PointReader> reader, double zScale)
        : mReader(std::move(reader)), mZScale(zScale), mHeader(mReader->header()) {
        if (mHeader.headerBounds) {
            mHeader.headerBounds->min.z *= zScale;
            mHeader.headerBounds->max.z *= zScale;
        }
        if (mHeader.units && mHeader.units->horizontalM) {
            mHeader.units->verticalM = mHeader.units->horizontalM;
            mHeader.units->verticalName = mHeader.units->horizontalName;
        }
    }
    const cloud::CloudHeader& header() const override { return mHeader; }
    Result<std::size_t> read(cloud::PointChunk& out, std::size_t maxPoints) override {
        auto n = mReader->read(out, maxPoints);
        if (!n) return n;
        for (glm::dvec3& p : out.position) p.z *= mZScale;
        return n;
    }
    std::uint64_t invalidPoints() const override { return mReader->invalidPoints(); }

  private:
    std::unique_ptr<cloud::PointReader> mReader;
    double mZScale;
    cloud::CloudHeader mHeader;
};

}  // namespace

LocalFrame LocalFrame::about(glm::dvec2 originDeg, double verticalM) {
    LocalFrame f;
    f.originDeg = originDeg;
    f.verticalM = verticalM;
    const double lat = std::clamp(originDeg.y, -89.9, 89.9) * std::numbers::pi / 180.0;
    const double e2 = kFlattening * (2.0 - kFlattening);
    const double w = 1.0 - e2 * std::sin(lat) * std::sin(lat);
    const double meridianM = kSemiMajorM * (1.0 - e2) / (w * std::sqrt(w));
    const double primeVerticalM = kSemiMajorM / std::sqrt(w);
    f.metresPerDegLat = meridianM * std::numbers::pi / 180.0;
    f.metresPerDegLon = primeVerticalM * std::cos(lat) * std::numbers::pi / 180.0;
    return f;
}

glm::dvec3 LocalFrame::toLocal(const glm::dvec3& p) const {
    return {(p.x - originDeg.x) * metresPerDegLon, (p.y - originDeg.y) * metresPerDegLat,
            p.z * verticalM};
}

glm::dvec3 LocalFrame::toGeographic(const glm::dvec3& p) const {
    return {originDeg.x + p.x / metresPerDegLon, originDeg.y + p.y / metresPerDegLat,
            p.z / verticalM};
}

Box3d LocalFrame::toLocal(const Box3d& b) const {
    if (b.empty()) return b;
    Box3d out;
    out.extend(toLocal(b.min));
    out.extend(toLocal(b.max));
    return out;
}

CloudUnits resolveUnits(const cloud::CloudHeader& header,
                        const std::optional<UnitsOverride>& override, const Box3d& centreBounds,
                        const std::string& file) {
    CloudUnits u;
    bool geographic = false;
    double verticalM = 1.0;
    if (override) {
        u.source = "scene";
        u.name = override->name;
        geographic = override->geographic;
        if (!geographic) u.unitToMetre = u.verticalUnitToMetre = override->unitToMetre;
    } else if (header.units) {
        const cloud::LinearUnits& lu = *header.units;
        geographic = lu.geographic;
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
    if (geographic) {
        if (!plausibleDegrees(centreBounds)) {
            logWarn(file + ": the CRS says longitude and latitude, but the coordinates are not " +
                    "degrees; viewed as metres");
            u = CloudUnits{};
            return u;
        }
        const glm::dvec3 c = centreBounds.center();
        u.localFrame = LocalFrame::about({c.x, c.y}, verticalM);
        u.unitToMetre = u.verticalUnitToMetre = 1.0;
        const Box3d local = u.localFrame->toLocal(centreBounds);
        logWarn(file + ": geographic coordinates (longitude and latitude in degrees) are not a " +
                "length unit; viewed in a local metric frame (east, north, up) about longitude " +
                number(c.x) + ", latitude " + number(c.y) + " (" + number(local.size().x) +
                " m by " + number(local.size().y) + " m)");
        return u;
    }
    // A rig scales all axes alike, so z goes into the horizontal unit instead (heights would
    // otherwise look vertical/horizontal times as large, 3.28 for metres over feet).
    if (std::abs(u.unitToMetre - u.verticalUnitToMetre) > 1e-4 * u.unitToMetre) {
        u.zScale = u.verticalUnitToMetre / u.unitToMetre;
        logInfo(file + ": horizontal units (" + number(u.unitToMetre) + " m) and vertical units (" +
                number(u.verticalUnitToMetre) + " m) differ; z is scaled by " + number(u.zScale) +
                " into the horizontal unit");
        u.verticalUnitToMetre = u.unitToMetre;
    }
    return u;
}

std::unique_ptr<cloud::PointReader> withZScaled(std::unique_ptr<cloud::PointReader> reader,
                                                double zScale) {
    return std::make_unique<ZScaledReader>(std::move(reader), zScale);
}

std::unique_ptr<cloud::PointReader> inLocalFrame(std::unique_ptr<cloud::PointReader> reader,
                                                 const LocalFrame& frame) {
    return std::make_unique<LocalFrameReader>(std::move(reader), frame);
}

}  // namespace pcvr::session
