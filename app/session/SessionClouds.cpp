#include "app/session/SessionClouds.h"

#include "app/session/Generated.h"
#include "cloud/io/Reader.h"
#include "cloud/store/Store.h"
#include "core/Log.h"

#include <chrono>
#include <string>
#include <vector>

namespace pcvr::session {
namespace {

/** Points of a store's top levels given to the surface pick (the whole store would not fit). */
constexpr std::uint64_t kStorePickPoints = 1'000'000;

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

}  // namespace

Rig startRig(const Scene& scene, const Box3d& bounds) {
    Rig rig = scene.start;
    if (scene.startFraction && !bounds.empty()) {
        rig.positionWorld = bounds.min + *scene.startFraction * bounds.size();
    } else if (!scene.startGiven && !bounds.empty()) {
        const glm::dvec3 c = bounds.center();
        rig.positionWorld = glm::dvec3(c.x, c.y, bounds.min.z);
    }
    return rig;
}

Result<SessionClouds> SessionClouds::load(const Scene& scene, const locomotion::Config& loco,
                                          render::StereoRenderer& renderer,
                                          const render::StoreCloudsSettings& streaming) {
    const auto loadStart = std::chrono::steady_clock::now();
    const bool snap = loco.settings.snapToSurface;
    SessionClouds s;
    std::vector<glm::dvec3> pickPoints;  // only when the scene snaps targets to the surface
    std::vector<std::unique_ptr<cloud::Store>> stores;
    for (const cloud::ScanOptions& scan : scene.generated) PCVR_TRY(ensureGenerated(scan));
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
        const bool synchronous = streaming.synchronous;
        auto created = render::StoreClouds::create(std::move(stores), streaming);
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

}  // namespace pcvr::session
