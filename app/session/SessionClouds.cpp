#include "app/session/SessionClouds.h"

#include "app/session/FileStores.h"
#include "app/session/Generated.h"
#include "cloud/io/Reader.h"
#include "cloud/io/Transformed.h"
#include "cloud/source/Sources.h"
#include "cloud/store/Change.h"
#include "cloud/store/Store.h"
#include "core/LogOnce.h"
#include "render/Layers.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace pcvr::session {
namespace {

/** Tracking metres from the floor to the eyes of someone standing, for the default start. */
constexpr double kStartEyeHeightM = 1.7;

/** Points of a store's top levels given to the surface pick (the whole store would not fit). */
constexpr std::uint64_t kStorePickPoints = 1'000'000;

/** The points of a store's first nodes (its coarsest levels), up to kStorePickPoints; with
 *  layers, each point's layer into tags (sceneCloud: the store's index in the scene). */
Status addTopLevels(const cloud::LodSource& store, std::vector<glm::dvec3>& out,
                    const std::vector<render::LayerSettings>& layers, int sceneCloud,
                    std::vector<std::uint8_t>& tags) {
    std::uint64_t taken = 0;
    for (std::uint32_t i = 0; i < store.nodes().size(); ++i) {
        if (taken + store.nodes()[i].points > kStorePickPoints && taken > 0) break;
        auto node = store.readNode(i);
        // A node whose bytes never came (a URL after its retries) leaves a hole in the pick
        // only; damaged bytes are bad input.
        if (!node && node.error().kind != ErrorKind::BadInput) {
            logWarn(node.error().message() + " (left out of the surface pick)");
            continue;
        }
        if (!node) return node.error();
        for (std::size_t j = 0; j < node->size(); ++j) out.push_back(node->position(j));
        if (!layers.empty()) {
            const std::vector<std::uint8_t> of = render::layersOf(layers, sceneCloud, *node);
            tags.insert(tags.end(), of.begin(), of.end());
        }
        taken += node->size();
    }
    return Ok{};
}

/** A plain cloud of one epoch, read and waiting for its change flags. */
struct EpochCloud {
    cloud::PointChunk points;
    int colorDepth = 0;
    std::size_t sceneCloud = 0;
    double epoch = 0.0;
};

/** Tags the change between the two epochs of clouds (each point without a point of the other
 *  epoch within distance, world units) and hands each cloud with its flags to add, in order. */
template <typename Add>
Status tagChange(const Scene& scene, double distance, std::vector<EpochCloud>& clouds,
                 const Add& add) {
    const auto start = std::chrono::steady_clock::now();
    std::vector<double> epochs;
    for (const EpochCloud& c : clouds)
        if (std::find(epochs.begin(), epochs.end(), c.epoch) == epochs.end())
            epochs.push_back(c.epoch);
    if (epochs.size() != 2)
        return badInput(scene.file.string(), "change",
                        "needs plain clouds of exactly two epochs (clouds[].epoch), not " +
                            std::to_string(epochs.size()));
    // Each epoch's points together (a copy while tagging: an epoch may be several clouds).
    std::array<std::vector<glm::dvec3>, 2> of;
    for (const EpochCloud& c : clouds) {
        std::vector<glm::dvec3>& to = of[c.epoch == epochs[0] ? 0 : 1];
        to.insert(to.end(), c.points.position.begin(), c.points.position.end());
    }
    std::array<std::vector<std::uint8_t>, 2> flags;
    for (int e = 0; e < 2; ++e) {
        auto tagged = cloud::changedAgainst(of[e], of[1 - e], distance);
        if (!tagged) return badInput(scene.file.string(), "change.distance", tagged.error().what);
        flags[e] = std::move(tagged).value();
    }
    std::size_t changed = 0;
    for (const auto& f : flags)
        changed += static_cast<std::size_t>(std::count(f.begin(), f.end(), 1));
    logInfo("change between epochs " + std::to_string(epochs[0]) + " and " +
            std::to_string(epochs[1]) + ": " + std::to_string(changed) + " of " +
            std::to_string(of[0].size() + of[1].size()) + " points changed at " +
            std::to_string(distance) + ", " +
            std::to_string(
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                    .count()) +
            " ms");
    of = {};
    std::array<std::size_t, 2> at{0, 0};
    for (EpochCloud& c : clouds) {
        const int e = c.epoch == epochs[0] ? 0 : 1;
        const std::size_t n = c.points.size();
        add(c.points, c.colorDepth, c.sceneCloud,
            std::span<const std::uint8_t>(flags[e]).subspan(at[e], n));
        at[e] += n;
    }
    return Ok{};
}

/** Whether the session opens this cloud as a LOD source where it lies: a URL (a store, COPC
 *  file or EPT dataset), a local EPT dataset, or a store. */
bool isLodSource(const std::filesystem::path& file) {
    return cloud::isUrl(file.string()) || cloud::isEptPath(file.string()) ||
           cloud::isStoreFile(file);
}

/** The LOD source at a URL (a store, COPC or EPT) or a local EPT dataset, z moved into its
 *  horizontal unit where its CRS gives heights in another: the source finds the factor as it
 *  opens, so it is opened once. */
Result<std::unique_ptr<cloud::LodSource>> openInPlace(const std::string& path, const Scene& scene) {
    cloud::SourceOptions options;
    options.http = scene.http;
    options.zIntoHorizontalUnit = true;
    return cloud::openSource(std::filesystem::path(path), options);
}

Result<std::unique_ptr<cloud::LodSource>> openStore(const std::filesystem::path& file) {
    auto store = cloud::Store::open(file);
    if (!store) return store.error();
    return std::unique_ptr<cloud::LodSource>(std::move(store).value());
}

}  // namespace

Rig startRig(const Scene& scene, const Box3d& bounds, double unitToMetre) {
    Rig rig = scene.start;
    rig.scale = scene.start.scale / unitToMetre;
    if (scene.startFraction && !bounds.empty()) {
        rig.positionWorld = bounds.min + *scene.startFraction * bounds.size();
    } else if (!scene.startGiven && !bounds.empty()) {
        // As the demo stands: the whole cloud ahead and below, seen across rather than from
        // inside (where a city scan is a scatter of nearby points).
        // The eyes go there (at least half a metre back, beyond the near plane, for small
        // objects); the floor is a standing eye height below them.
        const glm::dvec3 c = bounds.center();
        const double width = std::max(bounds.size().x, bounds.size().y);
        const double back = std::max(0.2 * width, 0.5 / unitToMetre);
        const glm::dvec3 eye(c.x, bounds.min.y - back, bounds.max.z + 0.1 * width);
        rig.positionWorld = eye - glm::dvec3(0.0, 0.0, kStartEyeHeightM * rig.scale);
        rig.headingDeg = 0.0;
    }
    return rig;
}

glm::dvec3 startEye(const Scene& scene, const Box3d& bounds, double unitToMetre) {
    const Rig rig = startRig(scene, bounds, unitToMetre);
    return rig.positionWorld + glm::dvec3(0.0, 0.0, kStartEyeHeightM * rig.scale);
}

locomotion::Config locomotionForSize(const Box3d& bounds, double unitToMetre) {
    locomotion::Config c;
    const double widthM = std::max(bounds.size().x, bounds.size().y) * unitToMetre;
    if (widthM <= 30.0) {
        c.technique = locomotion::Technique::PointTeleport;
        return c;
    }
    c.technique = locomotion::Technique::JoystickFlying;
    locomotion::Settings& s = c.settings;
    s.flySpeedMps = std::clamp(widthM / 15.0, s.flySpeedMps, 2000.0);
    s.flyPadSpeedMps = s.flySpeedMps / 2.0;
    s.walkSpeedMps = std::clamp(widthM / 30.0, s.walkSpeedMps, 1000.0);
    s.verticalSpeedMps = std::clamp(widthM / 40.0, s.verticalSpeedMps, 750.0);
    s.dashSpeedMps = std::clamp(widthM / 10.0, s.dashSpeedMps, 3000.0);
    s.maxTargetDistanceM = std::clamp(widthM, s.maxTargetDistanceM, 20000.0);
    s.targetDistanceRateMps = std::clamp(widthM / 15.0, s.targetDistanceRateMps, 2000.0);
    return c;
}

namespace {

/** Points a file holds as its header declares, else a guess from its size (a text line of a
 *  point is rarely under 16 bytes, so the guess is high rather than low). */
std::uint64_t estimatedPoints(const cloud::CloudHeader& header, const std::filesystem::path& file) {
    if (header.declaredPoints) return *header.declaredPoints;
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(file, ec);
    return ec ? 0 : bytes / 16;
}

std::string metres(double m) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", m);
    return text;
}

std::optional<UnitsOverride> overrideOf(const Scene& scene, std::size_t i) {
    return i < scene.cloudUnits.size() ? scene.cloudUnits[i] : std::nullopt;
}

}  // namespace

Result<double> sceneUnitToMetre(const Scene& scene, OpenedCloud* opened) {
    if (scene.clouds.empty()) return 1.0;
    if (const std::optional<UnitsOverride> o = overrideOf(scene, 0))
        return o->geographic ? 1.0 : o->unitToMetre;
    const std::filesystem::path& file = scene.clouds.front();
    std::optional<cloud::LinearUnits> units;
    if (isLodSource(file)) {
        Result<std::unique_ptr<cloud::LodSource>> source =
            cloud::isStoreFile(file) ? openStore(file) : openInPlace(file.string(), scene);
        if (!source) return source.error();
        units = (*source)->header().units;
        if (opened) *opened = OpenedCloud{file, std::move(source).value()};
    } else if (std::filesystem::exists(file)) {
        auto reader = cloud::openReader(file);
        if (!reader) return reader.error();
        units = (*reader)->header().units;
    }
    // Geographic and geocentric clouds are viewed in a local frame of metres (or, implausible,
    // as metres).
    if (!units || units->geographic || units->geocentric || !units->horizontalM) return 1.0;
    return *units->horizontalM;
}

Result<SessionClouds> SessionClouds::load(const Scene& scene, const locomotion::Config& loco,
                                          render::StereoRenderer& renderer,
                                          const render::StoreCloudsSettings& streaming,
                                          OpenedCloud opened) {
    const auto loadStart = std::chrono::steady_clock::now();
    const bool snap = loco.settings.snapToSurface;
    SessionClouds s;
    std::vector<glm::dvec3> pickPoints;  // only when the scene snaps targets to the surface
    // With layers, each pick point's layer, so that a hidden layer is no surface to snap to.
    const std::vector<render::LayerSettings>& layers = renderer.settings().layers;
    std::vector<std::uint8_t> pickTags;
    // A plain cloud to the renderer, the snap's points and the picks' positions (changed: each
    // point's change between epochs, or empty).
    const auto addPlain = [&](cloud::PointChunk& points, int colorDepth, std::size_t i,
                              std::span<const std::uint8_t> changed) {
        if (snap) {
            pickPoints.insert(pickPoints.end(), points.position.begin(), points.position.end());
            if (!layers.empty()) {
                const std::vector<std::uint8_t> of =
                    render::layersOf(layers, static_cast<int>(i), points, changed);
                pickTags.insert(pickTags.end(), of.begin(), of.end());
            }
        }
        renderer.addCloud(points, colorDepth, static_cast<int>(i), changed);
        s.plainPositions.push_back(std::move(points.position));
    };
    std::vector<EpochCloud> compared;  // plain clouds with an epoch, while change is tagged
    std::vector<std::unique_ptr<cloud::LodSource>> stores;
    std::vector<int> storeClouds;  // each store's index in scene.clouds, as layers name it
    for (const cloud::ScanOptions& scan : scene.generated) PCVR_TRY(ensureGenerated(scan));
    std::size_t sceneCloud = 0;
    const auto epochOf = [&](std::size_t i) {
        return scene.changeDistance && i < scene.cloudEpochs.size() ? scene.cloudEpochs[i]
                                                                    : std::nullopt;
    };
    const auto addSource = [&](Result<std::unique_ptr<cloud::LodSource>> source) -> Status {
        if (!source) return source.error();
        if (epochOf(sceneCloud))
            return badInput(scene.clouds[sceneCloud].string(), "epoch",
                            "change between epochs compares plain point files loaded whole; "
                            "this cloud is drawn as a LOD source (a store, COPC, a URL, or a "
                            "file of more points than a plain file is drawn with), which keeps "
                            "no change flags");
        if (snap)
            PCVR_TRY(
                addTopLevels(**source, pickPoints, layers, static_cast<int>(sceneCloud), pickTags));
        s.bounds.extend((*source)->header().bounds);
        s.pointsLoaded += (*source)->header().points;
        stores.push_back(std::move(source).value());
        storeClouds.push_back(static_cast<int>(sceneCloud));
        return Ok{};
    };
    // The source opened before load for this cloud (once: a scene may name a file twice), else
    // a new one.
    const auto openedOr = [&](const std::filesystem::path& file,
                              const auto& open) -> Result<std::unique_ptr<cloud::LodSource>> {
        if (opened.source && opened.path == file) return std::move(opened.source);
        return open();
    };
    const auto addStore = [&](const std::filesystem::path& file) -> Status {
        return addSource(openedOr(file, [&] { return openStore(file); }));
    };
    for (std::size_t i = 0; i < scene.clouds.size(); ++i) {
        sceneCloud = i;
        const std::filesystem::path& file = scene.clouds[i];
        if (isLodSource(file)) {
            // A URL's source or an EPT dataset is drawn where it lies, like a store; its units
            // come with it.
            if (cloud::isStoreFile(file)) {
                PCVR_TRY(addStore(file));
            } else {
                PCVR_TRY(
                    addSource(openedOr(file, [&] { return openInPlace(file.string(), scene); })));
                logInfo(
                    file.string() + ": " + stores.back()->kind() +
                    (cloud::isUrl(file.string()) ? " opened over HTTP, " : " opened in place, ") +
                    std::to_string(stores.back()->header().points) + " points in " +
                    std::to_string(stores.back()->header().nodeCount) + " nodes");
            }
            // A store keeps its inputs' units (docs/store.md); clouds[].units overrides them.
            cloud::CloudHeader header;
            header.units = stores.back()->header().units;
            if (header.units && header.units->geographic && !overrideOf(scene, i)) {
                logWarnOnce(file.string() + ": the store holds longitude and latitude " +
                            "(degrees), viewed as metres; open the point cloud file itself to " +
                            "view it in a local metric frame");
                header.units.reset();
            } else if (header.units && header.units->geocentric && !overrideOf(scene, i)) {
                // A store's points cannot be moved after the build; its metres are viewed as
                // they are (Z is not up).
                logWarnOnce(file.string() + ": the store holds geocentric coordinates (ECEF), " +
                            "viewed as they are, Z not up; open the point cloud file itself " +
                            "to view it in a local metric frame");
                header.units->geocentric = false;
            }
            s.units.push_back(resolveUnits(header, overrideOf(scene, i), Box3d{}, file.string()));
            CloudUnits& u = s.units.back();
            if (u.zScale == 1.0 && header.units && !overrideOf(scene, i)) {
                // Built with z in the horizontal unit (cloud::openInHorizontalUnits): the
                // store's z is already the CRS's times this, and goes back by it.
                u.zScale = header.units->zScaled;
            } else if (u.zScale != 1.0) {
                // A store holds the file's z as it was; only a rebuilt one could change it.
                // A store built before z was scaled at build time: only a rebuild changes it.
                logWarnOnce(file.string() + ": this store's heights are in its vertical unit, " +
                            "so they look " + metres(u.zScale) + " times as large; rebuild it " +
                            "with pcvr build to have z scaled into the horizontal unit");
                u.verticalUnitToMetre = u.unitToMetre * u.zScale;
                u.zScale = 1.0;
            }
            continue;
        }
        cloud::CloudHeader header;
        {
            auto reader = cloud::openReader(file);
            if (!reader) return reader.error();
            header = (*reader)->header();
        }
        const std::optional<UnitsOverride> override = overrideOf(scene, i);
        const bool framed =
            override ? override->geographic
                     : header.units && (header.units->geographic || header.units->geocentric);
        // A geographic or geocentric cloud's local frame is about its centre: the header's box,
        // else a pass.
        Box3d centreBounds = header.headerBounds.value_or(Box3d{});
        std::optional<cloud::CloudInfo> info;
        if (framed && centreBounds.empty()) {
            auto scanned = cloud::scanCloud(file);
            if (!scanned) return scanned.error();
            info = std::move(scanned).value();
            centreBounds = info->bounds;
        }
        s.units.push_back(resolveUnits(header, override, centreBounds, file.string()));
        const std::optional<geo::LocalFrame>& frame = s.units.back().localFrame;
        const double zScale = s.units.back().zScale;

        // A COPC file already is a level-of-detail tree: drawn where it lies, no store built
        // (docs/sources.md). One in a local frame (geographic, geocentric) is built into a
        // store, whose points can be moved into the frame once.
        if (header.copc && !frame) {
            cloud::SourceOptions options;
            options.zScale = zScale;
            PCVR_TRY(addSource(cloud::openSource(file, options)));
            const cloud::StoreHeader& h = stores.back()->header();
            logInfo(file.string() + ": COPC opened in place, " + std::to_string(h.points) +
                    " points in " + std::to_string(h.nodeCount) + " nodes (no store built)");
            continue;
        }

        if (estimatedPoints(header, file) > scene.storeAbovePoints) {
            auto store = fileStorePath(file, scene.storeDir, frame, zScale);
            if (!store) return store.error();
            PCVR_TRY(ensureFileStore(file, *store, frame, zScale));
            PCVR_TRY(addStore(*store));
            continue;
        }
        if (!info) {
            auto scanned = cloud::scanCloud(file);
            if (!scanned) return scanned.error();
            info = std::move(scanned).value();
        }
        if (info->points > kMaxPlainPoints)
            return badInput(file.string(), "",
                            std::to_string(info->points) + " points are more than a plain file " +
                                "may hold here (" + std::to_string(kMaxPlainPoints) +
                                "); build a LOD store with `pcvr build " + file.string() +
                                " -o STORE` and name the store in the scene");
        auto points = cloud::readAll(file, kMaxPlainPoints);
        if (!points) return points.error();
        Box3d bounds = info->bounds;
        if (frame) {
            if (const std::size_t failed = frame->toLocal(std::span<glm::dvec3>(points->position)))
                return badInput(file.string(), "",
                                std::to_string(failed) + " points have no place in the local " +
                                    "frame (PROJ cannot transform them)");
            bounds = Box3d{};
            for (const glm::dvec3& p : points->position) bounds.extend(p);
        } else if (zScale != 1.0) {
            for (glm::dvec3& p : points->position) p.z *= zScale;
            bounds.min.z *= zScale;
            bounds.max.z *= zScale;
        }
        s.bounds.extend(bounds);
        s.pointsLoaded += points->size();
        if (const std::optional<double> epoch = epochOf(i)) {
            // Tagged and uploaded once both epochs are read.
            compared.push_back({std::move(points).value(), info->colorDepth, i, *epoch});
            continue;
        }
        addPlain(*points, info->colorDepth, i, {});
    }
    if (scene.changeDistance) PCVR_TRY(tagChange(scene, *scene.changeDistance, compared, addPlain));
    if (!s.units.empty()) s.unitToMetre = s.units.front().unitToMetre;
    for (std::size_t i = 1; i < s.units.size(); ++i)
        if (s.units[i].unitToMetre != s.unitToMetre ||
            s.units[i].localFrame.has_value() != s.units.front().localFrame.has_value())
            logWarn(scene.clouds[i].string() + ": its units (" + s.units[i].name +
                    ") are not those of " + scene.clouds.front().string() + " (" +
                    s.units.front().name + "); the scene is viewed in the latter's");

    if (!stores.empty()) {
        const bool synchronous = streaming.synchronous;
        render::StoreCloudsSettings settings = streaming;
        settings.sceneClouds = storeClouds;
        auto created = render::StoreClouds::create(std::move(stores), settings);
        if (!created) return created.error();
        s.stores = std::move(created).value();
        logInfo(std::string("stores open (") + (synchronous ? "synchronous" : "streaming") +
                "), GPU pool ready: " +
                std::to_string(std::chrono::duration<double, std::milli>(
                                   std::chrono::steady_clock::now() - loadStart)
                                   .count()) +
                " ms");
    }

    locomotion::Config config = loco;
    if (scene.locomotionBySize != Scene::BySize::Off) {
        const locomotion::Config sized = locomotionForSize(s.bounds, s.unitToMetre);
        config.settings = sized.settings;
        if (scene.locomotionBySize == Scene::BySize::TechniqueAndSpeeds)
            config.technique = sized.technique;
        logInfo(std::string("locomotion: ") +
                std::string(locomotion::techniqueName(config.technique)) + " (for data " +
                metres(std::max(s.bounds.size().x, s.bounds.size().y) * s.unitToMetre) +
                " m across; --locomotion chooses another)");
    }
    // Teleports and dashes stay inside the clouds unless the scene gives its own box.
    locomotion::Settings settings = config.settings;
    if (!config.boundsGiven) settings.bounds = s.bounds;
    s.locomotion = std::make_unique<locomotion::Locomotion>(settings, config.technique);
    if (snap) {
        // pick_radius_m is metres of the data; the pick measures in world units.
        s.pick = std::make_unique<locomotion::PointSetPick>(
            pickPoints, config.pickRadiusM / s.unitToMetre, std::numeric_limits<double>::infinity(),
            pickTags);
        s.pick->setHiddenTags(render::hiddenLayerMask(layers));
        s.locomotion->setSurfacePick(s.pick.get());
    }
    return s;
}

interaction::PointMap SessionClouds::toFirstCloud() const {
    if (units.empty()) return {};
    if (units.front().localFrame) {
        auto frame = std::make_shared<const geo::LocalFrame>(*units.front().localFrame);
        return [frame](const glm::dvec3& p) { return frame->toCrs(p); };
    }
    if (units.front().zScale != 1.0) {
        const double zScale = units.front().zScale;
        return [zScale](const glm::dvec3& p) { return glm::dvec3(p.x, p.y, p.z / zScale); };
    }
    return {};
}

Result<render::FrameTimes> SessionClouds::render(render::StereoRenderer& renderer,
                                                 std::span<const View> views) {
    if (stores) return stores->render(renderer, views);
    return renderer.render(views);
}

}  // namespace pcvr::session
