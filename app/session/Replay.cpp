#include "app/session/Replay.h"

#include "app/session/Profile.h"

#include "core/AtomicFile.h"
#include "core/Log.h"
#include "render/GlContext.h"
#include "render/Image.h"

#include <algorithm>
#include <cstdio>
#include <iomanip>
#include <sstream>
#include <string>
#include <string_view>

namespace pcvr::session {
namespace {

void writeVec(std::ostream& o, const glm::dvec3& v) {
    o << ',' << v.x << ',' << v.y << ',' << v.z;
}

std::string frameName(std::int64_t frame, const char* eye) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%06lld_%s.png", static_cast<long long>(frame), eye);
    return buf;
}

}  // namespace

struct ReplayFiles::Files {
    AtomicFile frames;
    AtomicFile poses;
    // frames.csv's rows until commit() knows the header (every pass that ran in some frame):
    // one line per frame, "FIXED|PASS:MS;PASS:MS...|ACCURACY", PASS an index into mPassNames.
    // On disk, not in RAM, so an hour-long replay (324,000 frames) does not grow with its rows.
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> rows{nullptr, &std::fclose};
};

namespace {

/** The next line of f without its '\n'; false at the end. */
bool readLine(std::FILE* f, std::string& line) {
    line.clear();
    char buf[4096];
    while (std::fgets(buf, sizeof buf, f)) {
        line += buf;
        if (!line.empty() && line.back() == '\n') {
            line.pop_back();
            return true;
        }
    }
    return !line.empty();
}

}  // namespace

ReplayFiles::ReplayFiles(const ReplayOptions& options) : mOptions(options) {}
ReplayFiles::~ReplayFiles() = default;

Result<std::unique_ptr<ReplayFiles>> ReplayFiles::create(const ReplayOptions& options,
                                                         std::vector<std::string> passNames,
                                                         bool accuracy) {
    std::error_code ec;
    const std::filesystem::path framesDir = options.outDir / "frames";
    std::filesystem::create_directories(framesDir, ec);
    if (ec)
        return Error{ErrorKind::Other, framesDir.string(), "", "cannot create: " + ec.message()};
    auto frames = AtomicFile::create(options.outDir / "frames.csv");
    if (!frames) return frames.error();
    auto poses = AtomicFile::create(options.outDir / "poses.csv");
    if (!poses) return poses.error();
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> rows(std::tmpfile(), &std::fclose);
    if (!rows)
        return Error{ErrorKind::Other, (options.outDir / "frames.csv").string(), "",
                     "cannot create a temporary file for its rows"};
    std::unique_ptr<ReplayFiles> r(new ReplayFiles(options));
    r->mFiles.reset(
        new Files{std::move(frames).value(), std::move(poses).value(), std::move(rows)});
    r->mPassNames = std::move(passNames);
    r->mAccuracy = accuracy;
    r->mFiles->poses.stream()
        << std::setprecision(17)
        << "frame,t_ns,head_x,head_y,head_z,head_qw,head_qx,head_qy,head_qz,"
           "rig_x,rig_y,rig_z,rig_heading_deg,rig_scale,"
           "left_valid,left_x,left_y,left_z,right_valid,right_x,right_y,right_z\n";
    return r;
}

Status ReplayFiles::add(const hmd::FrameInput& input, const FrameResult& frame,
                        const render::StereoRenderer& renderer) {
    if (mOptions.writeImages && input.frameIndex % std::max(1, mOptions.imageEvery) == 0) {
        const char* eyes[2] = {"left", "right"};
        for (int e = 0; e < 2; ++e)
            PCVR_TRY(
                render::writePng(mOptions.outDir / "frames" / frameName(input.frameIndex, eyes[e]),
                                 renderer.readColor(e)));
    }
    // Rows wait for commit(): the header names every pass that ran in some frame (effects and
    // overlays switched on at run time included), known only at the end.
    std::ostringstream f;
    f << std::setprecision(17) << input.frameIndex << ',' << input.displayTimeNs << ','
      << frame.cpuMs << ',' << frame.times.gpuMs << ',' << frame.times.pointsDrawn << ','
      << frame.budget << ',' << frame.nodes << ',' << frame.targetMs << ','
      << (frame.missed ? 1 : 0) << '|';
    const auto addPass = [&](const render::PassTime& t) {
        auto at = std::find(mPassNames.begin(), mPassNames.end(), t.name);
        if (at == mPassNames.end()) at = mPassNames.insert(mPassNames.end(), t.name);
        f << (at - mPassNames.begin()) << ':' << t.gpuMs << ';';
    };
    for (const render::PassTime& t : frame.times.passes) addPass(t);
    for (const render::PassTime& t : frame.overlayTimes) addPass(t);
    f << '|';
    if (mAccuracy) {
        // Identical images have an infinite PSNR: written "inf".
        const render::Accuracy a = frame.accuracy.value_or(render::Accuracy{});
        f << ',' << a.holes << ',' << a.psnrDb << ',' << a.ssim;
    }
    f << '\n';
    const std::string row = f.str();
    if (std::fwrite(row.data(), 1, row.size(), mFiles->rows.get()) != row.size())
        return Error{ErrorKind::Other, (mOptions.outDir / "frames.csv").string(), "",
                     "cannot write its rows to a temporary file"};

    const Rig& rig = frame.rig;
    const Pose& head = frame.headWorld;
    std::ostream& p = mFiles->poses.stream();
    p << input.frameIndex << ',' << input.displayTimeNs;
    writeVec(p, head.position);
    p << ',' << head.orientation.w << ',' << head.orientation.x << ',' << head.orientation.y << ','
      << head.orientation.z;
    writeVec(p, rig.positionWorld);
    p << ',' << rig.headingDeg << ',' << rig.scale;
    for (const hmd::TrackedPose& c : input.controllers) {
        p << ',' << (c.valid ? 1 : 0);
        writeVec(p, c.valid ? rig.worldPoint(c.pose.position) : glm::dvec3(0.0));
    }
    p << '\n';
    return Ok{};
}

Status ReplayFiles::commit() {
    std::ostream& f = mFiles->frames.stream();
    f << std::setprecision(17) << "frame,t_ns,cpu_ms,gpu_ms,points,budget,nodes,target_ms,missed";
    for (const std::string& pass : mPassNames) f << ",gpu_ms_" << pass;
    if (mAccuracy) f << ",holes,psnr_db,ssim";
    f << '\n';
    std::FILE* rows = mFiles->rows.get();
    if (!rows || std::fflush(rows) != 0 || std::fseek(rows, 0, SEEK_SET) != 0)
        return Error{ErrorKind::Other, (mOptions.outDir / "frames.csv").string(), "",
                     "cannot read its rows back from a temporary file"};
    std::string line;
    std::vector<double> ms(mPassNames.size());
    while (readLine(rows, line)) {
        const std::size_t bar = line.find('|');
        const std::size_t bar2 = line.find('|', bar + 1);
        f << std::string_view(line).substr(0, bar);
        // A pass may run more than once in a frame: its column sums them (0: did not run).
        std::fill(ms.begin(), ms.end(), 0.0);
        std::istringstream passes(line.substr(bar + 1, bar2 - bar - 1));
        std::size_t pass = 0;
        char colon = 0;
        char semicolon = 0;
        double t = 0.0;
        while (passes >> pass >> colon >> t >> semicolon) ms.at(pass) += t;
        for (const double m : ms) f << ',' << m;
        f << std::string_view(line).substr(bar2 + 1) << '\n';
    }
    mFiles->rows.reset();
    PCVR_TRY(mFiles->frames.commit());
    return mFiles->poses.commit();
}

Result<ReplaySummary> runReplay(const Scene& scene, hmd::Hmd& hmd, const ReplayOptions& options) {
    auto context = render::GlContext::createHeadless();
    if (!context) return context.error();
    logInfo("GL renderer: " + (*context)->rendererName());

    SessionOptions sessionOptions;
    sessionOptions.server = options.server;
    auto session = Session::create(scene, hmd, sessionOptions);
    if (!session) return session.error();
    auto files = ReplayFiles::create(options, (*session)->renderer().passNames(), scene.accuracy);
    if (!files) return files.error();

    ReplaySummary summary;
    summary.pointsLoaded = (*session)->clouds().pointsLoaded;
    double cpuSum = 0.0;
    double gpuSum = 0.0;
    std::vector<double> cpu, holes, psnr, ssim;
    render::StereoRenderer& renderer = (*session)->renderer();
    auto frames = (*session)->run([&](const hmd::FrameInput& input, const FrameResult& frame) {
        cpuSum += frame.cpuMs;
        gpuSum += frame.times.gpuMs;
        cpu.push_back(frame.cpuMs);
        if (frame.accuracy) {
            holes.push_back(frame.accuracy->holes);
            psnr.push_back(frame.accuracy->psnrDb);
            ssim.push_back(frame.accuracy->ssim);
        }
        summary.missedFrames += frame.missed ? 1 : 0;
        return (*files)->add(input, frame, renderer);
    });
    if (!frames) return frames.error();
    PCVR_TRY((*files)->commit());
    PCVR_TRY((*session)->saveMeasurements(options.outDir / "measurements.json"));
    summary.frames = *frames;
    summary.firstFrameMs = (*session)->firstFrameMs();
    summary.machineDependent = (*session)->budgetMode() == BudgetMode::Dynamic ||
                               (*session)->qualityMode() == QualityMode::Dynamic;
    const Spread cpuSpread = spreadOf(cpu);
    summary.medianCpuMs = cpuSpread.median;
    summary.p95CpuMs = cpuSpread.p95;
    summary.medianHoles = spreadOf(holes).median;
    summary.medianPsnrDb = spreadOf(psnr).median;
    summary.medianSsim = spreadOf(ssim).median;
    if (summary.frames > 0) {
        summary.meanCpuMs = cpuSum / static_cast<double>(summary.frames);
        summary.meanGpuMs = gpuSum / static_cast<double>(summary.frames);
    }
    return summary;
}

}  // namespace pcvr::session
