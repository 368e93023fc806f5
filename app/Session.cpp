#include "app/Session.h"

#include "cloud/Reader.h"
#include "core/Log.h"
#include "locomotion/Locomotion.h"
#include "locomotion/SurfacePick.h"
#include "render/GlContext.h"
#include "render/Image.h"
#include "render/StereoRenderer.h"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace pcvr::app {
namespace {

/** Clouds are held whole in memory until the LOD store replaces this path. */
constexpr std::size_t kMaxReplayPoints = std::size_t{200} << 20;

/** A CSV written under a temporary name and renamed into place by commit(). */
class CsvFile {
  public:
    explicit CsvFile(std::filesystem::path path)
        : mPath(std::move(path)), mTmp(mPath.string() + ".partial"), mOut(mTmp, std::ios::trunc) {
        mOut << std::setprecision(17);
    }
    bool ok() const { return bool(mOut); }
    std::ostream& out() { return mOut; }
    Status commit() {
        mOut.close();
        if (!mOut) return Error{ErrorKind::Other, mPath.string(), "", "write failed"};
        std::error_code ec;
        std::filesystem::rename(mTmp, mPath, ec);
        if (ec)
            return Error{ErrorKind::Other, mPath.string(), "", "rename failed: " + ec.message()};
        return Ok{};
    }

  private:
    std::filesystem::path mPath;
    std::filesystem::path mTmp;
    std::ofstream mOut;
};

void writeVec(std::ostream& o, const glm::dvec3& v) {
    o << ',' << v.x << ',' << v.y << ',' << v.z;
}

std::string frameName(std::int64_t frame, const char* eye) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%06lld_%s.png", static_cast<long long>(frame), eye);
    return buf;
}

}  // namespace

Rig startRig(const Scene& scene, const Box3d& bounds) {
    Rig rig = scene.start;
    if (!scene.startGiven && !bounds.empty()) {
        const glm::dvec3 c = bounds.center();
        rig.positionWorld = glm::dvec3(c.x, c.y, bounds.min.z);
    }
    return rig;
}

Result<ReplaySummary> runReplay(const Scene& scene, hmd::Hmd& hmd, const ReplayOptions& options) {
    auto context = render::GlContext::createHeadless();
    if (!context) return context.error();
    logInfo("GL renderer: " + (*context)->rendererName());

    render::RenderSettings settings;
    settings.pointSizePx = scene.pointSizePx;
    settings.background = scene.background;
    // Replays report each frame's own GPU time; they need not hold a frame rate.
    settings.syncGpuTimes = true;
    auto renderer = render::StereoRenderer::create(settings);
    if (!renderer) return renderer.error();

    ReplaySummary summary;
    Box3d bounds;
    locomotion::Config loco = scene.locomotion;
    std::vector<glm::dvec3> pickPoints;  // only when the scene snaps targets to the surface
    for (const std::filesystem::path& file : scene.clouds) {
        auto info = cloud::scanCloud(file);
        if (!info) return info.error();
        auto points = cloud::readAll(file, kMaxReplayPoints);
        if (!points) return points.error();
        if (loco.settings.snapToSurface)
            pickPoints.insert(pickPoints.end(), points->position.begin(), points->position.end());
        (*renderer)->addCloud(*points, info->colorDepth);
        bounds.extend(info->bounds);
        summary.pointsLoaded += points->size();
    }

    std::error_code ec;
    const std::filesystem::path framesDir = options.outDir / "frames";
    std::filesystem::create_directories(framesDir, ec);
    if (ec)
        return Error{ErrorKind::Other, framesDir.string(), "", "cannot create: " + ec.message()};
    CsvFile frames(options.outDir / "frames.csv");
    CsvFile poses(options.outDir / "poses.csv");
    if (!frames.ok() || !poses.ok())
        return Error{ErrorKind::Other, options.outDir.string(), "", "cannot write CSV files"};
    frames.out() << "frame,t_ns,cpu_ms,gpu_ms,points\n";
    poses.out() << "frame,t_ns,head_x,head_y,head_z,head_qw,head_qx,head_qy,head_qz,"
                   "rig_x,rig_y,rig_z,rig_heading_deg,rig_scale,"
                   "left_valid,left_x,left_y,left_z,right_valid,right_x,right_y,right_z\n";

    // Teleports and dashes stay inside the clouds unless the scene gives its own box.
    if (!loco.boundsGiven) loco.settings.bounds = bounds;
    locomotion::Locomotion locomotion(loco.settings, loco.technique);
    std::optional<locomotion::PointSetPick> pick;
    if (loco.settings.snapToSurface) {
        pick.emplace(pickPoints, loco.pickRadiusM);
        pickPoints = {};
        locomotion.setSurfacePick(&*pick);
    }
    Rig rig = startRig(scene, bounds);
    hmd::FrameInput input;
    double cpuSum = 0.0;
    double gpuSum = 0.0;
    while (hmd.waitFrame(input)) {
        if (options.frameLimit > 0 && summary.frames >= options.frameLimit) break;
        const auto cpuStart = std::chrono::steady_clock::now();
        locomotion.update(input, rig);
        const std::array<View, 2> views = hmd::eyeViews(hmd, rig, input.head.pose);
        const render::FrameTimes times = (*renderer)->render(views);
        PCVR_TRY(hmd.submit((*renderer)->colorTexture(0), (*renderer)->colorTexture(1)));
        const double cpuMs =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - cpuStart)
                .count();

        if (options.writeImages && input.frameIndex % std::max(1, options.imageEvery) == 0) {
            const char* eyes[2] = {"left", "right"};
            for (int e = 0; e < 2; ++e)
                PCVR_TRY(render::writePng(framesDir / frameName(input.frameIndex, eyes[e]),
                                          (*renderer)->readColor(e)));
        }
        frames.out() << input.frameIndex << ',' << input.displayTimeNs << ',' << cpuMs << ','
                     << times.gpuMs << ',' << times.pointsDrawn << '\n';

        const Pose head = rig.worldPose(input.head.pose);
        std::ostream& p = poses.out();
        p << input.frameIndex << ',' << input.displayTimeNs;
        writeVec(p, head.position);
        p << ',' << head.orientation.w << ',' << head.orientation.x << ',' << head.orientation.y
          << ',' << head.orientation.z;
        writeVec(p, rig.positionWorld);
        p << ',' << rig.headingDeg << ',' << rig.scale;
        for (const hmd::TrackedPose& c : input.controllers) {
            p << ',' << (c.valid ? 1 : 0);
            writeVec(p, c.valid ? rig.worldPoint(c.pose.position) : glm::dvec3(0.0));
        }
        p << '\n';
        cpuSum += cpuMs;
        gpuSum += times.gpuMs;
        ++summary.frames;
    }
    PCVR_TRY(frames.commit());
    PCVR_TRY(poses.commit());
    if (summary.frames > 0) {
        summary.meanCpuMs = cpuSum / static_cast<double>(summary.frames);
        summary.meanGpuMs = gpuSum / static_cast<double>(summary.frames);
    }
    return summary;
}

}  // namespace pcvr::app
