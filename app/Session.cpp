#include "app/Session.h"

#include "cloud/Reader.h"
#include "cloud/Selector.h"
#include "cloud/Store.h"
#include "cloud/Streamer.h"
#include "core/Log.h"
#include "locomotion/Locomotion.h"
#include "locomotion/SurfacePick.h"
#include "render/ChunkPool.h"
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

/** Points of a store's top levels given to the surface pick (the whole store would not fit). */
constexpr std::uint64_t kStorePickPoints = 1'000'000;
/** Largest GPU chunk pool, in points (16 bytes each): 4 GiB. */
constexpr std::uint64_t kMaxPoolPoints = std::uint64_t{1} << 28;
/** Decoded RAM bytes per store point at most: float offsets, RGBA16, intensity, class. */
constexpr std::uint64_t kDecodedBytesPerPoint = 12 + 8 + 2 + 1;
/** Chunk uploads per live frame (replays upload all): 32 nodes of 16 Ki points are 8 MiB. */
constexpr std::uint32_t kLiveUploadsPerFrame = 32;

/** The points of a store's first nodes (its coarsest levels), up to kStorePickPoints. */
Status addTopLevels(const cloud::Store& store, std::vector<glm::dvec3>& out) {
    std::uint64_t taken = 0;
    for (std::uint32_t i = 0; i < store.nodes().size(); ++i) {
        if (taken + store.nodes()[i].points > kStorePickPoints && taken > 0) break;
        auto node = store.readNode(i);
        if (!node) return node.error();
        for (std::size_t j = 0; j < node->size(); ++j) out.push_back(node->position(j));
        taken += node->size();
    }
    return Ok{};
}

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

Result<std::unique_ptr<StoreClouds>> StoreClouds::create(
    std::vector<std::unique_ptr<cloud::Store>> stores, std::uint64_t budgetPoints,
    bool synchronous) {
    std::unique_ptr<StoreClouds> s(new StoreClouds());
    s->mStores = std::move(stores);
    s->mSynchronous = synchronous;
    std::uint32_t minK = ~0u, maxK = 1;
    std::vector<const cloud::Store*> raw;
    for (const auto& store : s->mStores) {
        raw.push_back(store.get());
        s->mTables.push_back(store->nodes());
        minK = std::min(minK, std::max(1u, store->header().nodePoints));
        maxK = std::max(maxK, store->header().nodePoints);
        // The root samples the whole cloud: it fixes the intensity scale for every node.
        auto root = store->readNode(0);
        if (!root) return root.error();
        s->mColoring.push_back(render::coloringFor(store->header(), *root));
    }
    cloud::SelectorSettings select;
    select.pointBudget = budgetPoints;
    s->mSelector.setSettings(select);

    // A frame takes at most budget / K nodes plus one partial leaf per store; twice that keeps
    // the last frames' nodes on the GPU while the view moves.
    const std::uint64_t frameNodes = budgetPoints / minK + s->mStores.size();
    std::uint64_t chunks = 2 * frameNodes + 16;
    if (chunks * maxK > kMaxPoolPoints) {
        chunks = std::max<std::uint64_t>(1, kMaxPoolPoints / maxK);
        logWarn("stores of " + std::to_string(minK) + " to " + std::to_string(maxK) +
                " points per node: the GPU pool holds " + std::to_string(chunks) +
                " nodes, fewer than a frame may select");
    }
    auto pool = render::ChunkPool::create(maxK, static_cast<std::uint32_t>(chunks));
    if (!pool) return pool.error();
    s->mPool = std::move(pool).value();

    cloud::StreamerSettings stream;
    stream.synchronous = synchronous;
    stream.cacheBytes = std::max<std::uint64_t>(
        std::uint64_t{64} << 20,
        3 * (budgetPoints + s->mStores.size() * maxK) * kDecodedBytesPerPoint);
    s->mStreamer = std::make_unique<cloud::Streamer>(std::move(raw), stream);
    return s;
}

StoreClouds::~StoreClouds() = default;

Result<render::FrameTimes> StoreClouds::render(render::StereoRenderer& renderer,
                                               std::span<const View> views) {
    using Clock = std::chrono::steady_clock;
    const auto ms = [](Clock::time_point a, Clock::time_point b) {
        return std::chrono::duration<double, std::milli>(b - a).count();
    };
    const auto t0 = Clock::now();
    mSelector.select(mTables, views, mSelection);
    mKeys.resize(mSelection.nodes.size());
    for (const cloud::SelectedNode& n : mSelection.nodes) mKeys[n.rank] = {n.cloud, n.node};
    const auto t1 = Clock::now();
    mStreamer->request(mKeys);
    const auto t2 = Clock::now();
    if (std::vector<Error> errors = mStreamer->takeErrors(); !errors.empty()) return errors.front();
    mPool->beginFrame();
    mDraw.clear();
    // Pin the resident nodes first so that no upload of this frame evicts one of them. Live
    // sessions then upload the most important missing nodes, a few per frame, so that one frame
    // never stalls on a burst of uploads; replays upload all of them.
    for (const cloud::NodeKey& key : mKeys) mPool->use(key.packed());
    std::uint32_t uploads = 0;
    for (const cloud::NodeKey& key : mKeys) {
        if (mPool->contains(key.packed())) continue;
        if (!mSynchronous && uploads >= kLiveUploadsPerFrame) break;
        const std::shared_ptr<const cloud::NodePoints> points = mStreamer->find(key);
        if (!points) continue;
        if (mPool->upload(key.packed(), *points, mColoring[key.store])) ++uploads;
    }
    mTimes = Times{ms(t0, t1), ms(t1, t2), ms(t2, Clock::now()), uploads};
    for (const cloud::SelectedNode& n : mSelection.nodes)
        if (std::optional<std::uint32_t> chunk =
                mPool->use(cloud::NodeKey{n.cloud, n.node}.packed()))
            mDraw.push_back(mPool->drawNode(*chunk));
    return renderer.render(views, *mPool, mDraw);
}

Rig startRig(const Scene& scene, const Box3d& bounds) {
    Rig rig = scene.start;
    if (!scene.startGiven && !bounds.empty()) {
        const glm::dvec3 c = bounds.center();
        rig.positionWorld = glm::dvec3(c.x, c.y, bounds.min.z);
    }
    return rig;
}

Result<SessionClouds> SessionClouds::load(const Scene& scene, const locomotion::Config& loco,
                                          render::StereoRenderer& renderer, bool synchronous) {
    const auto loadStart = std::chrono::steady_clock::now();
    const bool snap = loco.settings.snapToSurface;
    SessionClouds s;
    std::vector<glm::dvec3> pickPoints;  // only when the scene snaps targets to the surface
    std::vector<std::unique_ptr<cloud::Store>> stores;
    for (const std::filesystem::path& file : scene.clouds) {
        if (cloud::isStoreFile(file)) {
            auto store = cloud::Store::open(file);
            if (!store) return store.error();
            if (snap) PCVR_TRY(addTopLevels(**store, pickPoints));
            s.bounds.extend((*store)->header().bounds);
            s.pointsLoaded += (*store)->header().points;
            stores.push_back(std::move(store).value());
            continue;
        }
        auto info = cloud::scanCloud(file);
        if (!info) return info.error();
        if (info->points > kMaxPlainPoints)
            return badInput(file.string(), "",
                            std::to_string(info->points) + " points are more than a plain file " +
                                "may hold here (" + std::to_string(kMaxPlainPoints) +
                                "); build a LOD store with `pcvr build " + file.string() +
                                " -o STORE` and name the store in the scene");
        auto points = cloud::readAll(file, kMaxPlainPoints);
        if (!points) return points.error();
        if (snap)
            pickPoints.insert(pickPoints.end(), points->position.begin(), points->position.end());
        renderer.addCloud(*points, info->colorDepth);
        s.bounds.extend(info->bounds);
        s.pointsLoaded += points->size();
    }

    if (!stores.empty()) {
        auto created = StoreClouds::create(std::move(stores), scene.budgetPoints, synchronous);
        if (!created) return created.error();
        s.stores = std::move(created).value();
        logInfo(std::string("stores open (") + (synchronous ? "synchronous" : "streaming") +
                "), GPU pool ready: " +
                std::to_string(std::chrono::duration<double, std::milli>(
                                   std::chrono::steady_clock::now() - loadStart)
                                   .count()) +
                " ms");
    }

    // Teleports and dashes stay inside the clouds unless the scene gives its own box.
    locomotion::Settings settings = loco.settings;
    if (!loco.boundsGiven) settings.bounds = s.bounds;
    s.locomotion = std::make_unique<locomotion::Locomotion>(settings, loco.technique);
    if (snap) {
        s.pick = std::make_unique<locomotion::PointSetPick>(pickPoints, loco.pickRadiusM);
        s.locomotion->setSurfacePick(s.pick.get());
    }
    return s;
}

Result<render::FrameTimes> SessionClouds::render(render::StereoRenderer& renderer,
                                                 std::span<const View> views) {
    if (stores) return stores->render(renderer, views);
    return renderer.render(views);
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
    const auto loadStart = std::chrono::steady_clock::now();
    auto loaded = SessionClouds::load(scene, scene.locomotion, **renderer, /*synchronous=*/true);
    if (!loaded) return loaded.error();
    SessionClouds clouds = std::move(loaded).value();
    summary.pointsLoaded = clouds.pointsLoaded;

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

    Rig rig = startRig(scene, clouds.bounds);
    hmd::FrameInput input;
    double cpuSum = 0.0;
    double gpuSum = 0.0;
    while (hmd.waitFrame(input)) {
        if (options.frameLimit > 0 && summary.frames >= options.frameLimit) break;
        const auto cpuStart = std::chrono::steady_clock::now();
        clouds.locomotion->update(input, rig);
        const std::array<View, 2> views = hmd::eyeViews(hmd, rig, input.head.pose);
        auto frame = clouds.render(**renderer, views);
        if (!frame) return frame.error();
        const render::FrameTimes times = std::move(frame).value();
        if (summary.frames == 0) {
            summary.firstFrameMs = std::chrono::duration<double, std::milli>(
                                       std::chrono::steady_clock::now() - loadStart)
                                       .count();
            std::string split;
            if (clouds.stores) {
                const StoreClouds::Times& t = clouds.stores->lastTimes();
                split = " (stores: select " + std::to_string(t.selectMs) + " ms, read " +
                        std::to_string(t.streamMs) + " ms, upload " + std::to_string(t.uploadMs) +
                        " ms for " + std::to_string(t.uploads) + " nodes of " +
                        std::to_string(clouds.stores->selection().points) + " points; draw " +
                        std::to_string(times.cpuMs) + " ms CPU)";
            }
            logInfo("first frame " + std::to_string(summary.firstFrameMs) +
                    " ms after opening the clouds" + split);
        }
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
