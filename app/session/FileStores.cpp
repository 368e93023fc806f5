#include "app/session/FileStores.h"

#include "app/session/Generated.h"
#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"
#include "core/Log.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>

namespace pcvr::session {
namespace {

/** FNV-1a, 64 bits: a stable name for a key (not a defence against anyone). */
std::uint64_t fnv1a(const std::string& s) {
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (unsigned char c : s) {
        h ^= c;
        h *= 0x100000001b3ull;
    }
    return h;
}

/** Progress on stderr: a line redrawn in place on a terminal, else a log line per phase and
 *  quarter. */
class Progress {
  public:
    explicit Progress(std::string name) : mName(std::move(name)), mTty(::isatty(STDERR_FILENO)) {}
    void update(const cloud::BuildProgress& p) {
        std::lock_guard lock(mMutex);
        const int pct = p.total > 0 ? static_cast<int>(100 * p.done / p.total) : -1;
        if (mTty) {
            const auto now = std::chrono::steady_clock::now();
            if (p.phase == mPhase && now - mLast < std::chrono::milliseconds(200)) return;
            mLast = now;
            mPhase = p.phase;
            std::fprintf(stderr, "\rpcvr: building %s: %.*s %s\033[K", mName.c_str(),
                         static_cast<int>(p.phase.size()), p.phase.data(),
                         pct >= 0 ? (std::to_string(pct) + " %").c_str()
                                  : (std::to_string(p.done) + " points").c_str());
            std::fflush(stderr);
            mDrawn = true;
            return;
        }
        const int quarter = pct >= 0 ? pct / 25 : 0;
        if (p.phase == mPhase && quarter <= mQuarter) return;
        mPhase = p.phase;
        mQuarter = quarter;
        logInfo("building " + mName + ": " + std::string(p.phase) +
                (pct >= 0 ? " " + std::to_string(pct) + " %" : ""));
    }
    void finish() {
        if (mDrawn) std::fputs("\r\033[K", stderr);
    }

  private:
    std::mutex mMutex;
    std::string mName;
    bool mTty;
    bool mDrawn = false;
    std::string mPhase;
    int mQuarter = -1;
    std::chrono::steady_clock::time_point mLast{};
};

}  // namespace

Result<std::filesystem::path> fileStorePath(const std::filesystem::path& file,
                                            const std::filesystem::path& storeDir,
                                            const std::optional<geo::LocalFrame>& frame,
                                            double zScale) {
    std::error_code ec;
    const std::filesystem::path absolute = std::filesystem::absolute(file, ec).lexically_normal();
    const auto size = ec ? 0 : std::filesystem::file_size(absolute, ec);
    const auto mtime =
        ec ? std::filesystem::file_time_type{} : std::filesystem::last_write_time(absolute, ec);
    if (ec) return Error{ErrorKind::Other, file.string(), "", "cannot stat: " + ec.message()};
    // PATH names the file, VERSION what was built of it: a new version replaces the old store.
    std::string version = std::to_string(size) + '\n' +
                          std::to_string(mtime.time_since_epoch().count()) + '\n' +
                          std::to_string(cloud::kStoreVersion);
    if (frame) version += "\nlocal " + frame->key();
    if (zScale != 1.0) {
        char z[64];
        std::snprintf(z, sizeof z, "\nz %.17g", zScale);
        version += z;
    }
    char hash[34];
    std::snprintf(hash, sizeof hash, "%016llx-%016llx",
                  static_cast<unsigned long long>(fnv1a(absolute.string())),
                  static_cast<unsigned long long>(fnv1a(version)));
    const std::filesystem::path dir = storeDir.empty() ? cacheDir() / "stores" : storeDir;
    return dir / (file.stem().string() + "-" + hash + ".pcvr");
}

namespace {

/** Removes the other stores of store's file (the same STEM-PATH, another VERSION) beside it. */
void pruneOlderStores(const std::filesystem::path& store) {
    const std::string name = store.filename().string();
    const std::string prefix =
        name.substr(0, name.size() - std::string("0123456789abcdef.pcvr").size());
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(store.parent_path(), ec)) {
        const std::string other = entry.path().filename().string();
        if (other == name || other.size() != name.size() || other.rfind(prefix, 0) != 0 ||
            entry.path().extension() != ".pcvr")
            continue;
        std::error_code removed;
        if (std::filesystem::remove(entry.path(), removed))
            logInfo("removed the store of an earlier version of the file: " +
                    entry.path().string());
    }
}

}  // namespace

Status ensureFileStore(const std::filesystem::path& file, const std::filesystem::path& store,
                       const std::optional<geo::LocalFrame>& frame, double zScale) {
    if (std::filesystem::exists(store)) {
        logInfo("using the store of " + file.string() + " built earlier: " + store.string());
        return Ok{};
    }
    std::error_code ec;
    std::filesystem::create_directories(store.parent_path(), ec);
    if (ec)
        return Error{ErrorKind::Other, store.parent_path().string(), "",
                     "cannot create: " + ec.message()};
    logInfo(file.string() + " is too large to draw whole: building a LOD store once, at " +
            store.string() + " (later runs reuse it)");
    const auto open = [&](std::size_t) -> Result<std::unique_ptr<cloud::PointReader>> {
        auto reader = cloud::openReader(file);
        if (!reader) return reader;
        if (frame) return cloud::inLocalFrame(std::move(reader).value(), *frame, file.string());
        if (zScale != 1.0) return cloud::withZScaled(std::move(reader).value(), zScale);
        return reader;
    };
    Progress progress(file.filename().string());
    const auto start = std::chrono::steady_clock::now();
    auto built =
        cloud::buildStore(1, open, store, cloud::BuildOptions{},
                          [&progress](const cloud::BuildProgress& p) { progress.update(p); });
    progress.finish();
    if (!built) return built.error();
    pruneOlderStores(store);
    logInfo("built " + store.string() + ": " + std::to_string(built->points) + " points in " +
            std::to_string(built->nodes) + " nodes, " +
            std::to_string(
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()) +
            " s");
    return Ok{};
}

}  // namespace pcvr::session
