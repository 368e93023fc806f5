#pragma once
// Scene files (JSON, docs/scene.md): the clouds, the start pose, the headset and how to draw.

#include "core/Result.h"
#include "core/Rig.h"
#include "locomotion/Config.h"

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace pcvr::session {

struct Scene {
    static constexpr int kVersion = 1;
    /** Largest "budget.points" a scene may ask for (the GPU chunk pool holds about twice it). */
    static constexpr std::uint64_t kMaxBudgetPoints = 200'000'000;
    std::filesystem::path file;  ///< where it was read from
    /** Point cloud files or LOD stores (cloud::isStoreFile), resolved against the scene file's
     *  folder. */
    std::vector<std::filesystem::path> clouds;
    Rig start;                ///< the rig at the first frame
    bool startGiven = false;  ///< false: start at the clouds' centre, on the ground
    std::string hmdProfile = "vive";
    double ipdM = 0.064;
    nlohmann::json hmdEffects;  ///< simulated-hardware effects; null when none
    float pointSizePx = 2.0f;
    glm::vec3 background{0.0f};
    locomotion::Config locomotion;  ///< technique and settings; default: real walking
    /** Points drawn per frame from all the scene's stores together (both eyes see the same
     *  selection); plain files are drawn whole and not counted. */
    std::uint64_t budgetPoints = 2'000'000;
};

/** Reads a scene file. Errors say `file: key: what`. */
Result<Scene> loadScene(const std::filesystem::path& file);
/** Parses a scene document; relative cloud paths are resolved against baseDir. */
Result<Scene> parseScene(const nlohmann::json& doc, const std::string& fileName,
                         const std::filesystem::path& baseDir);

}  // namespace pcvr::session
