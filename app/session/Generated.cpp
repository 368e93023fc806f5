#include "app/session/Generated.h"

#include "cloud/store/StoreBuilder.h"
#include "core/Log.h"

#include <cstdio>
#include <cstdlib>

namespace pcvr::session {

std::filesystem::path cacheDir() {
    if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
        return std::filesystem::path(xdg) / "pcvr";
    if (const char* home = std::getenv("HOME"); home && *home)
        return std::filesystem::path(home) / ".cache" / "pcvr";
    return std::filesystem::temp_directory_path() / "pcvr-cache";
}

std::filesystem::path generatedStorePath(const cloud::ScanOptions& scan) {
    char name[256];
    // Non-default attributes are named too (older names stay valid for default scans).
    const std::string extra =
        (scan.intensityBits != 16 ? "_i" + std::to_string(scan.intensityBits) : std::string()) +
        (scan.rgb ? "" : "_norgb");
    std::snprintf(name, sizeof name, "%s_%llu_s%llu_%.3f_%.3f_%.3f%s.pcvr",
                  cloud::scanKindName(scan.kind), static_cast<unsigned long long>(scan.points),
                  static_cast<unsigned long long>(scan.seed), scan.origin.x, scan.origin.y,
                  scan.origin.z, extra.c_str());
    return cacheDir() / "generated" / name;
}

Status ensureGenerated(const cloud::ScanOptions& scan) {
    const std::filesystem::path store = generatedStorePath(scan);
    if (std::filesystem::exists(store)) return Ok{};
    std::error_code ec;
    std::filesystem::create_directories(store.parent_path(), ec);
    if (ec)
        return Error{ErrorKind::Other, store.parent_path().string(), "",
                     "cannot create: " + ec.message()};
    std::filesystem::path las = store;
    las.replace_extension(".las");
    if (!std::filesystem::exists(las)) {
        logInfo("generating " + las.string() + " (first use; later runs reuse it)");
        PCVR_TRY(cloud::writeSyntheticScan(scan, las));
    }
    logInfo("building " + store.string());
    const std::filesystem::path inputs[1] = {las};
    auto built = cloud::buildStore(inputs, store, cloud::BuildOptions{});
    if (!built) return built.error();
    return Ok{};
}

}  // namespace pcvr::session
