#pragma once
// Scene files (JSON, docs/scene.md): the clouds, the start pose, the headset and how to draw.

#include "app/session/CloudUnits.h"
#include "app/session/Look.h"
#include "cloud/scan/SyntheticScan.h"
#include "cloud/source/Http.h"
#include "core/Result.h"
#include "core/Rig.h"
#include "interaction/Config.h"
#include "locomotion/Config.h"
#include "mesh/Model.h"
#include "mesh/Placement.h"
#include "render/BudgetController.h"
#include "render/RenderSettings.h"

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace pcvr::session {

/** budget.mode: a fixed point budget, or one a controller sets from measured frame times. */
enum class BudgetMode { Fixed, Dynamic };
/** render.quality: the scene's effects always on, or switched by a render::QualityController
 *  from measured frame times. */
enum class QualityMode { Fixed, Dynamic };

/** meshes[]: a model beside the points (docs/meshes.md). */
struct SceneMesh {
    std::filesystem::path path;  ///< resolved against the scene file's folder
    /** origin (world units), rotation_deg, opacity, visible; scale as the scene gives it (the
     *  session multiplies in units and the world's unit). */
    mesh::Placement placement;
    /** units: metres per model unit (glTF's are metres; nullopt: metres). */
    std::optional<double> unitToMetre;
    mesh::UpAxis up = mesh::UpAxis::Y;  ///< up: "y" (glTF's, and most OBJ exporters') or "z"
};

struct Scene {
    static constexpr int kVersion = 1;
    /** Largest "budget.points" a scene may ask for (the GPU chunk pool holds about twice it). */
    static constexpr std::uint64_t kMaxBudgetPoints = 200'000'000;
    std::filesystem::path file;  ///< where it was read from
    /** Point cloud files or LOD stores (cloud::isStoreFile), resolved against the scene file's
     *  folder. */
    std::vector<std::filesystem::path> clouds;
    /** Clouds generated on first use (clouds[].generate): their stores are in clouds too, at
     *  generatedStorePath(); SessionClouds::load makes them when missing. */
    std::vector<cloud::ScanOptions> generated;
    /** clouds[].units, one entry per cloud (nullopt: the file's CRS says, else metres). */
    std::vector<std::optional<UnitsOverride>> cloudUnits;
    /** clouds[].epoch, one entry per cloud (nullopt: none): which of two scans of the same
     *  place the cloud is (any number: a year, a GPS time; only equality counts). */
    std::vector<std::optional<double>> cloudEpochs;
    /** change.distance (docs/layers.md, "Change between epochs"), world units: a point of one
     *  epoch without a point of the other within it is changed. nullopt: no change block. */
    std::optional<double> changeDistance;
    /** Mesh models drawn with the clouds, in the scene's world frame. */
    std::vector<SceneMesh> meshes;
    /** A plain file estimated to hold more points than this is built into a LOD store (once,
     *  cached; FileStores.h) rather than drawn whole. */
    std::uint64_t storeAbovePoints = 4'000'000;
    /** Where those stores go; empty: cacheDir()/stores. */
    std::filesystem::path storeDir;
    /** How clouds named by http(s) URLs are fetched (docs/sources.md); set by the command line. */
    cloud::HttpSettings http;
    Rig start;  ///< the rig at the first frame
    /** false: stand above and outside the clouds' bounds, south of them, looking north across
     *  them (startRig). */
    bool startGiven = false;
    /** start.bounds_fraction: the start position as fractions of the clouds' bounds (0: min,
     *  1: max per axis), for scenes whose data is generated; wins over start.position. */
    std::optional<glm::dvec3> startFraction;
    std::string hmdProfile = "vive";
    double ipdM = 0.064;
    nlohmann::json hmdEffects;  ///< simulated-hardware effects; null when none
    /** Eye size as a fraction of the profile's (hmd.resolution_scale, 0.05..2). */
    double resolutionScale = 1.0;
    /** Primitive, sizes, colour, MSAA, hidden area, stereo mode, background (render.*); its
     *  syncGpuTimes is the session's to set. Keys a scene leaves out keep the shipped look's. */
    render::RenderSettings render = shippedRender();
    /** Named render styles (the top-level "styles"; docs/scene.md): the scene's render settings
     *  with a style's colour, point size, primitive and effects in place of the scene's; what
     *  `pcvr panorama --style NAME` and `/panorama?style=NAME` draw. Lengths in metres of the
     *  data, as render's. */
    std::map<std::string, render::RenderSettings> styles;
    static constexpr std::size_t kMaxStyles = 16;
    /** render.quality; unset: dynamic for live sessions, fixed for replays (deterministic). */
    std::optional<QualityMode> quality;
    /** render.accuracy: replays render a reference view beside each frame and report holes,
     *  PSNR and SSIM of the left eye against it (session::ReferenceView). */
    bool accuracy = false;
    render::NodeOrder nodeOrder = render::NodeOrder::FrontToBack;
    locomotion::Config locomotion;    ///< technique and settings; default: real walking
    interaction::Config interaction;  ///< the tools (interaction.*): default measure, distance
    /** Files opened without a scene: the session sets the speeds (and the technique, unless the
     *  command line named one) for the clouds' size (locomotionForSize). */
    enum class BySize { Off, Speeds, TechniqueAndSpeeds };
    BySize locomotionBySize = BySize::Off;
    /** Points drawn per frame from all the scene's stores together (both eyes see the same
     *  selection); plain files are drawn whole and not counted. With a dynamic budget, the
     *  first frame's. */
    std::uint64_t budgetPoints = 2'000'000;
    /** budget.points_per_pixel: how far stores refine (cloud::SelectorSettings::pointsPerPixel);
     *  1 stops at about a point per pixel, larger values draw more detail. */
    double pointsPerPixel = 1.0;
    /** budget.mode; unset: dynamic for live sessions, fixed for replays (deterministic). */
    std::optional<BudgetMode> budgetMode;
    /** budget.target_ms (unset: the headset's refresh period), min_points, max_points. */
    std::optional<double> budgetTargetMs;
    render::BudgetSettings budget;
};

/** A scene with defaults for point cloud files or stores opened without a scene file: the start
 *  above them, the locomotion by their size, the shipped look. */
Scene sceneForClouds(std::vector<std::filesystem::path> clouds);
/** clouds[].units: a name ("metre", "m", "foot", "ft", "us_survey_foot", "us_ft", "degree") or
 *  metres per unit (a positive number). */
Result<UnitsOverride> parseUnits(const nlohmann::json& j, const std::string& file,
                                 const std::string& key);

/** What `pcvr view` and `pcvr replay` open: one scene file (.json), or point cloud files and
 *  stores (sceneForClouds) with any model files (mesh::isModelFile: drawn where their own
 *  coordinates put them, Y up), a missing one BadInput `file: no such file`. storeDir and
 *  storeAbovePoints (when given) go into the scene. */
Result<Scene> openInputs(const std::vector<std::string>& inputs,
                         const std::filesystem::path& storeDir = {},
                         std::optional<std::uint64_t> storeAbovePoints = std::nullopt);

/** Reads a scene file. Errors say `file: key: what`. */
Result<Scene> loadScene(const std::filesystem::path& file);

/** Why name cannot name a style of Scene::styles ("" when it can): 1 to 64 letters, digits, '_'
 *  and '-', and not an effect style's name (scene, none, an effect: serve/Panorama.h). */
std::string styleNameProblem(const std::string& name);
/** Parses a scene document; relative cloud paths are resolved against baseDir. */
Result<Scene> parseScene(const nlohmann::json& doc, const std::string& fileName,
                         const std::filesystem::path& baseDir);

}  // namespace pcvr::session
