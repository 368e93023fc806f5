#include "cloud/io/Transformed.h"

#include "core/LogOnce.h"

#include <cmath>
#include <cstdio>
#include <span>
#include <string>

namespace pcvr::cloud {
namespace {

class LocalFrameReader final : public PointReader {
  public:
    LocalFrameReader(std::unique_ptr<PointReader> reader, const geo::LocalFrame& frame,
                     std::string file)
        : mReader(std::move(reader)),
          mFrame(frame),
          mFile(std::move(file)),
          mHeader(mReader->header()) {
        if (mHeader.headerBounds) mHeader.headerBounds = mFrame.toLocal(*mHeader.headerBounds);
        // Its points are metres now, and so is a store built from it.
        LinearUnits metres;
        metres.horizontalM = metres.verticalM = 1.0;
        metres.horizontalName = metres.verticalName = "metre";
        mHeader.units = metres;
    }
    const CloudHeader& header() const override { return mHeader; }
    Result<std::size_t> read(PointChunk& out, std::size_t maxPoints) override {
        auto n = mReader->read(out, maxPoints);
        if (!n) return n;
        if (const std::size_t failed = mFrame.toLocal(std::span<glm::dvec3>(out.position)))
            return badInput(mFile, "point " + std::to_string(mRead + firstFailed(out)),
                            std::to_string(failed) + " points of this chunk have no place in " +
                                "the local frame (PROJ cannot transform them: a latitude " +
                                "beyond 90 degrees?)");
        mRead += *n;
        return n;
    }
    std::uint64_t invalidPoints() const override { return mReader->invalidPoints(); }

  private:
    static std::size_t firstFailed(const PointChunk& c) {
        for (std::size_t i = 0; i < c.position.size(); ++i)
            if (!std::isfinite(c.position[i].x)) return i;
        return 0;
    }

    std::unique_ptr<PointReader> mReader;
    geo::LocalFrame mFrame;
    std::string mFile;
    CloudHeader mHeader;
    std::uint64_t mRead = 0;
};

class ZScaledReader final : public PointReader {
  public:
    ZScaledReader(std::unique_ptr<PointReader> reader, double zScale)
        : mReader(std::move(reader)), mZScale(zScale), mHeader(mReader->header()) {
        if (mHeader.headerBounds) {
            mHeader.headerBounds->min.z *= zScale;
            mHeader.headerBounds->max.z *= zScale;
        }
        if (mHeader.units && mHeader.units->horizontalM) {
            mHeader.units->verticalM = mHeader.units->horizontalM;
            mHeader.units->verticalName = mHeader.units->horizontalName;
            mHeader.units->zScaled *= zScale;
        }
    }
    const CloudHeader& header() const override { return mHeader; }
    Result<std::size_t> read(PointChunk& out, std::size_t maxPoints) override {
        auto n = mReader->read(out, maxPoints);
        if (!n) return n;
        for (glm::dvec3& p : out.position) p.z *= mZScale;
        return n;
    }
    std::uint64_t invalidPoints() const override { return mReader->invalidPoints(); }

  private:
    std::unique_ptr<PointReader> mReader;
    double mZScale;
    CloudHeader mHeader;
};

}  // namespace

void logZScaled(const std::string& name, double horizontalM, double verticalM, double zScale) {
    char text[160];
    std::snprintf(text, sizeof text,
                  ": heights are in %.10g m units, x and y in %.10g m; z is scaled by %.10g into "
                  "the horizontal unit",
                  verticalM, horizontalM, zScale);
    logOnce(LogLevel::Info, name + text);
}

double zScaleFor(double horizontalM, double verticalM) {
    if (!(horizontalM > 0.0) || !(verticalM > 0.0)) return 1.0;
    return std::abs(horizontalM - verticalM) > 1e-4 * horizontalM ? verticalM / horizontalM : 1.0;
}

namespace {

/** reader with z moved into the horizontal unit where its CRS's units differ; name in the log. */
Result<std::unique_ptr<PointReader>> inHorizontalUnits(Result<std::unique_ptr<PointReader>> reader,
                                                       const std::string& name) {
    if (!reader) return reader;
    const std::optional<LinearUnits>& u = (*reader)->header().units;
    if (!u || u->geographic || u->geocentric || !u->horizontalM || !u->verticalM) return reader;
    const double zScale = zScaleFor(*u->horizontalM, *u->verticalM);
    if (zScale == 1.0) return reader;
    logZScaled(name, *u->horizontalM, *u->verticalM, zScale);
    return withZScaled(std::move(reader).value(), zScale);
}

}  // namespace

Result<std::unique_ptr<PointReader>> openInHorizontalUnits(const std::filesystem::path& file) {
    return inHorizontalUnits(openReader(file), file.string());
}

Result<std::unique_ptr<PointReader>> openInHorizontalUnits(
    std::shared_ptr<const ByteSource> bytes) {
    const std::string name = bytes->name();
    return inHorizontalUnits(openReader(std::move(bytes)), name);
}

std::unique_ptr<PointReader> withZScaled(std::unique_ptr<PointReader> reader, double zScale) {
    return std::make_unique<ZScaledReader>(std::move(reader), zScale);
}

std::unique_ptr<PointReader> inLocalFrame(std::unique_ptr<PointReader> reader,
                                          const geo::LocalFrame& frame, const std::string& file) {
    return std::make_unique<LocalFrameReader>(std::move(reader), frame, file);
}

}  // namespace pcvr::cloud
