// HTTP(S) ranges through libcurl. One easy handle per request in flight, kept in a pool so that
// its connection is reused; every response is checked against the range asked for (status 206,
// Content-Range, exactly that many body bytes) before a byte of it is used.

#include "cloud/source/Http.h"

#include "core/Crc32c.h"
#include "core/Log.h"
#include "core/Module.h"

// Calls go through CurlApi's pointers, which libcurl's type-checking macros would rewrite.
#define CURL_DISABLE_TYPECHECK
#include <curl/curl.h>
#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <deque>
#include <fstream>
#include <list>
#include <map>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <vector>

namespace pcvr::cloud {
namespace {

std::atomic<std::uint64_t> gRequests{0}, gBytes{0}, gRetries{0}, gHits{0}, gFailures{0};

// The libcurl functions called here, each a member of CurlApi of the same name.
#define PCVR_CURL_FUNCTIONS(X) \
    X(curl_global_init)        \
    X(curl_easy_init)          \
    X(curl_easy_cleanup)       \
    X(curl_easy_reset)         \
    X(curl_easy_setopt) X(curl_easy_perform) X(curl_easy_getinfo) X(curl_easy_strerror)

/** libcurl's functions, resolved on the first URL (dlopen, not linked: CMakeLists.txt says
 *  why); all null and error set when it cannot be loaded. */
struct CurlApi {
#define PCVR_CURL_MEMBER(name) decltype(&::name) name = nullptr;
    PCVR_CURL_FUNCTIONS(PCVR_CURL_MEMBER)
#undef PCVR_CURL_MEMBER
    std::string error;
};

const CurlApi& curl() {
    static CurlApi api;
    static std::once_flag once;
    std::call_once(once, [] {
        // The SONAME, else the path CMake found the library at.
        std::string why;
        void* lib = openLibrary({PCVR_CURL_SONAME, PCVR_CURL_PATH}, RTLD_LAZY, why);
        if (!lib) {
            api.error = "cannot load libcurl (" + why + "install libcurl4)";
            return;
        }
        bool complete = true;
#define PCVR_CURL_RESOLVE(name)                                           \
    api.name = reinterpret_cast<decltype(api.name)>(::dlsym(lib, #name)); \
    complete = complete && api.name != nullptr;
        PCVR_CURL_FUNCTIONS(PCVR_CURL_RESOLVE)
#undef PCVR_CURL_RESOLVE
        if (!complete) {
            api = CurlApi{};
            api.error = "the libcurl library " + std::string(PCVR_CURL_SONAME) +
                        " lacks functions pcvr calls";
            return;
        }
        api.curl_global_init(CURL_GLOBAL_DEFAULT);
    });
    return api;
}

std::string rangeText(std::uint64_t offset, std::size_t bytes) {
    return "bytes " + std::to_string(offset) + "-" + std::to_string(offset + bytes - 1);
}

std::uint64_t fnv1a(const std::string& s) {
    std::uint64_t h = 1469598103934665603ull;
    for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
    return h;
}

/** Fetched ranges on disk, one file each (CRC-32C, length, bytes), least recently used first
 *  out; one per folder for the whole process. */
class DiskCache {
  public:
    static std::shared_ptr<DiskCache> of(const std::filesystem::path& dir, std::uint64_t bound) {
        static std::mutex mutex;
        static std::map<std::filesystem::path, std::weak_ptr<DiskCache>> caches;
        std::lock_guard lock(mutex);
        std::shared_ptr<DiskCache> c = caches[dir].lock();
        if (!c) {
            c = std::make_shared<DiskCache>(dir, bound);
            caches[dir] = c;
        }
        return c;
    }

    DiskCache(std::filesystem::path dir, std::uint64_t bound)
        : mDir(std::move(dir)), mBound(bound) {
        std::error_code ec;
        std::filesystem::create_directories(mDir, ec);
        std::vector<std::pair<std::filesystem::file_time_type, std::filesystem::path>> found;
        for (const auto& e : std::filesystem::directory_iterator(mDir, ec))
            if (e.path().extension() == ".range")
                found.emplace_back(e.last_write_time(ec), e.path());
        std::sort(found.begin(), found.end());
        for (const auto& [time, path] : found) {
            const std::uint64_t size = std::filesystem::file_size(path, ec);
            mLru.push_front(path.filename().string());
            mIndex[mLru.front()] = {size, mLru.begin()};
            mTotal += size;
        }
        std::lock_guard lock(mMutex);
        evictLocked();
    }

    bool get(const std::string& name, unsigned char* dst, std::size_t bytes) {
        std::lock_guard lock(mMutex);
        auto it = mIndex.find(name);
        if (it == mIndex.end()) return false;
        std::ifstream in(mDir / name, std::ios::binary);
        std::uint32_t crc = 0;
        std::uint64_t length = 0;
        in.read(reinterpret_cast<char*>(&crc), 4);
        in.read(reinterpret_cast<char*>(&length), 8);
        if (in && length == bytes)
            in.read(reinterpret_cast<char*>(dst), static_cast<std::streamsize>(bytes));
        if (!in || length != bytes || crc32c(dst, bytes) != crc) {
            // A damaged entry is a miss, and goes.
            dropLocked(it);
            return false;
        }
        mLru.splice(mLru.begin(), mLru, it->second.lru);
        return true;
    }

    void put(const std::string& name, const unsigned char* data, std::size_t bytes) {
        const std::uint64_t size = 12 + bytes;
        if (size > mBound) return;
        std::lock_guard lock(mMutex);
        if (mIndex.count(name)) return;
        const std::filesystem::path tmp = mDir / (name + ".partial");
        {
            std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
            const std::uint32_t crc = crc32c(data, bytes);
            const std::uint64_t length = bytes;
            out.write(reinterpret_cast<const char*>(&crc), 4);
            out.write(reinterpret_cast<const char*>(&length), 8);
            out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(bytes));
            if (!out) {
                std::error_code ec;
                std::filesystem::remove(tmp, ec);
                return;
            }
        }
        std::error_code ec;
        std::filesystem::rename(tmp, mDir / name, ec);
        if (ec) return;
        mLru.push_front(name);
        mIndex[name] = {size, mLru.begin()};
        mTotal += size;
        evictLocked();
    }

  private:
    struct Entry {
        std::uint64_t size;
        std::list<std::string>::iterator lru;
    };
    void dropLocked(std::unordered_map<std::string, Entry>::iterator it) {
        std::error_code ec;
        std::filesystem::remove(mDir / it->first, ec);
        mTotal -= it->second.size;
        mLru.erase(it->second.lru);
        mIndex.erase(it);
    }
    void evictLocked() {
        while (mTotal > mBound && !mLru.empty()) dropLocked(mIndex.find(mLru.back()));
    }

    std::filesystem::path mDir;
    std::uint64_t mBound;
    std::mutex mMutex;
    std::list<std::string> mLru;  ///< most recently used first
    std::unordered_map<std::string, Entry> mIndex;
    std::uint64_t mTotal = 0;
};

/** What one request gave. */
struct Outcome {
    bool ok = false;
    bool retry = false;
    bool untrusted = false;  ///< the server's TLS certificate failed verification
    long status = 0;
    std::string what;
    std::uint64_t total = 0;  ///< from Content-Range
    std::string validator;    ///< ETag or Last-Modified
};

struct Transfer {
    unsigned char* dst = nullptr;
    std::size_t want = 0;
    std::size_t got = 0;
    bool overflow = false;
    std::string contentRange, etag, lastModified;
};

std::size_t onBody(char* data, std::size_t size, std::size_t n, void* user) {
    auto* t = static_cast<Transfer*>(user);
    const std::size_t bytes = size * n;
    if (t->got + bytes > t->want) {
        t->overflow = true;
        return 0;  // more than the range: abort, the response is wrong
    }
    std::memcpy(t->dst + t->got, data, bytes);
    t->got += bytes;
    return bytes;
}

std::size_t onHeader(char* data, std::size_t size, std::size_t n, void* user) {
    auto* t = static_cast<Transfer*>(user);
    std::string line(data, size * n);
    while (!line.empty() && (line.back() == '\r' || line.back() == '\n')) line.pop_back();
    const auto colon = line.find(':');
    if (colon != std::string::npos) {
        std::string key = line.substr(0, colon);
        std::transform(key.begin(), key.end(), key.begin(),
                       [](unsigned char c) { return std::tolower(c); });
        std::string value = line.substr(colon + 1);
        value.erase(0, value.find_first_not_of(' '));
        if (key == "content-range") t->contentRange = value;
        if (key == "etag") t->etag = value;
        if (key == "last-modified") t->lastModified = value;
    }
    return size * n;
}

class HttpBytes final : public ByteSource {
  public:
    HttpBytes(std::string url, const HttpSettings& settings)
        : mUrl(std::move(url)), mSettings(settings) {
        if (!settings.cacheDir.empty())
            mCache = DiskCache::of(settings.cacheDir, settings.cacheBytes);
    }
    ~HttpBytes() override {
        for (CURL* h : mIdle) curl().curl_easy_cleanup(h);
    }

    Status probe() {
        // A one-byte range: the size, and proof that the server answers ranges.
        unsigned char first = 0;
        Outcome o = withRetries(0, 1, &first);
        if (!o.ok) return error(0, 1, o);
        mSize = o.total;
        mKey = mUrl + "|" + std::to_string(mSize) + "|" + o.validator;
        return Ok{};
    }

    const std::string& name() const override { return mUrl; }
    std::uint64_t size() const override { return mSize; }

    Status read(std::uint64_t offset, void* dst, std::size_t bytes) const override {
        if (offset > mSize || bytes > mSize - offset)
            return badInputAt(mUrl, offset,
                              "a read of " + std::to_string(bytes) + " bytes runs past the end (" +
                                  std::to_string(mSize) + " bytes)");
        if (bytes == 0) return Ok{};
        auto* out = static_cast<unsigned char*>(dst);
        if (fromRecent(offset, out, bytes)) return Ok{};
        const std::string entry = cacheName(offset, bytes);
        if (mCache && mCache->get(entry, out, bytes)) {
            ++gHits;
            keepRecent(offset, out, bytes);
            return Ok{};
        }
        Outcome o = withRetries(offset, bytes, out);
        if (!o.ok) return error(offset, bytes, o);
        if (mCache) mCache->put(entry, out, bytes);
        keepRecent(offset, out, bytes);
        return Ok{};
    }

  private:
    /** The last few small ranges stay in RAM: opening reads the header, the VLRs and the root's
     *  chunk more than once (the reader's blocks, the source's ranges, the renderer's root). */
    static constexpr std::size_t kRecentRanges = 8;
    static constexpr std::size_t kRecentRangeBytes = 256 * 1024;

    bool fromRecent(std::uint64_t offset, unsigned char* dst, std::size_t bytes) const {
        std::lock_guard lock(mMutex);
        for (const auto& [at, data] : mRecent)
            if (offset >= at && offset - at + bytes <= data.size()) {
                std::memcpy(dst, data.data() + (offset - at), bytes);
                return true;
            }
        return false;
    }
    void keepRecent(std::uint64_t offset, const unsigned char* data, std::size_t bytes) const {
        if (bytes > kRecentRangeBytes) return;
        std::lock_guard lock(mMutex);
        mRecent.emplace_front(offset, std::vector<unsigned char>(data, data + bytes));
        if (mRecent.size() > kRecentRanges) mRecent.pop_back();
    }

    std::string cacheName(std::uint64_t offset, std::size_t bytes) const {
        char name[64];
        std::snprintf(name, sizeof name, "%016llx-%llu-%zu.range",
                      static_cast<unsigned long long>(fnv1a(mKey)),
                      static_cast<unsigned long long>(offset), bytes);
        return name;
    }

    Error error(std::uint64_t offset, std::size_t bytes, const Outcome& o) const {
        ++gFailures;
        const bool missing = (o.status >= 400 && o.status < 500 && o.status != 429) || o.untrusted;
        return Error{missing ? ErrorKind::BadInput : ErrorKind::Other, mUrl,
                     rangeText(offset, bytes), o.what};
    }

    Outcome withRetries(std::uint64_t offset, std::size_t bytes, unsigned char* dst) const {
        Outcome o;
        const int tries = 1 + std::max(0, mSettings.retries);
        for (int attempt = 0; attempt < tries; ++attempt) {
            if (attempt > 0) {
                ++gRetries;
                const double wait =
                    std::min(8.0, mSettings.backoffS * std::ldexp(1.0, attempt - 1));
                std::this_thread::sleep_for(std::chrono::duration<double>(wait));
            }
            o = fetch(offset, bytes, dst);
            if (o.ok || !o.retry) {
                if (!o.ok) o.what += " (not retried)";
                return o;
            }
        }
        o.what += " (after " + std::to_string(tries) + " tries)";
        return o;
    }

    CURL* take() const {
        {
            std::lock_guard lock(mMutex);
            if (!mIdle.empty()) {
                CURL* h = mIdle.back();
                mIdle.pop_back();
                return h;
            }
        }
        return curl().curl_easy_init();
    }
    void give(CURL* h) const {
        std::lock_guard lock(mMutex);
        if (mIdle.size() < std::max(1u, mSettings.connections)) {
            mIdle.push_back(h);
            return;
        }
        curl().curl_easy_cleanup(h);
    }

    Outcome fetch(std::uint64_t offset, std::size_t bytes, unsigned char* dst) const {
        ++gRequests;
        Outcome o;
        CURL* h = take();
        if (!h) {
            o.what = "cannot start a request (libcurl)";
            return o;
        }
        Transfer t;
        t.dst = dst;
        t.want = bytes;
        const std::string range = std::to_string(offset) + "-" + std::to_string(offset + bytes - 1);
        const CurlApi& c = curl();
        c.curl_easy_reset(h);  // options only: the connection stays open for reuse
        c.curl_easy_setopt(h, CURLOPT_URL, mUrl.c_str());
        c.curl_easy_setopt(h, CURLOPT_RANGE, range.c_str());
        c.curl_easy_setopt(h, CURLOPT_NOSIGNAL, 1L);
        if (!mSettings.caFile.empty())
            c.curl_easy_setopt(h, CURLOPT_CAINFO, mSettings.caFile.c_str());
        c.curl_easy_setopt(h, CURLOPT_FOLLOWLOCATION, 1L);
        c.curl_easy_setopt(h, CURLOPT_WRITEFUNCTION, onBody);
        c.curl_easy_setopt(h, CURLOPT_WRITEDATA, &t);
        c.curl_easy_setopt(h, CURLOPT_HEADERFUNCTION, onHeader);
        c.curl_easy_setopt(h, CURLOPT_HEADERDATA, &t);
        c.curl_easy_setopt(h, CURLOPT_CONNECTTIMEOUT_MS,
                           static_cast<long>(mSettings.connectTimeoutS * 1000));
        // A response that stalls (under a byte per second for the stall time) is dropped.
        c.curl_easy_setopt(h, CURLOPT_LOW_SPEED_LIMIT, 1L);
        c.curl_easy_setopt(h, CURLOPT_LOW_SPEED_TIME,
                           std::max(1L, static_cast<long>(std::ceil(mSettings.stallTimeoutS))));
        const CURLcode res = c.curl_easy_perform(h);
        c.curl_easy_getinfo(h, CURLINFO_RESPONSE_CODE, &o.status);
        give(h);
        o.validator = !t.etag.empty() ? t.etag : t.lastModified;
        if (t.overflow) {
            o.what = o.status == 200 ? "the server sent the whole file, not the range (it does "
                                       "not answer range requests)"
                                     : "the server sent more bytes than the range";
            o.retry = o.status != 200;
            return o;
        }
        if (res == CURLE_PEER_FAILED_VERIFICATION || res == CURLE_SSL_CACERT_BADFILE) {
            // Not the network's fault: another try meets the same certificate.
            o.what = std::string(curl().curl_easy_strerror(res)) +
                     ": the server's TLS certificate is not trusted (give the authority that "
                     "signed it with --ca-file or PCVR_CA_FILE)";
            o.untrusted = true;
            return o;
        }
        if (res != CURLE_OK) {
            o.what = std::string(curl().curl_easy_strerror(res)) + " after " +
                     std::to_string(t.got) + " of " + std::to_string(bytes) + " bytes";
            o.retry = res != CURLE_URL_MALFORMAT && res != CURLE_UNSUPPORTED_PROTOCOL;
            return o;
        }
        if (o.status != 206) {
            o.what = "HTTP " + std::to_string(o.status);
            o.retry = o.status >= 500 || o.status == 429;
            if (o.status == 200) o.what += ": the server does not answer range requests";
            return o;
        }
        unsigned long long a = 0, b = 0, total = 0;
        if (std::sscanf(t.contentRange.c_str(), "bytes %llu-%llu/%llu", &a, &b, &total) != 3 ||
            a != offset || b != offset + bytes - 1) {
            o.what = "the server answered another range (Content-Range: " + t.contentRange + ")";
            o.retry = true;
            return o;
        }
        if (t.got != bytes) {
            o.what = "a short response: " + std::to_string(t.got) + " of " + std::to_string(bytes) +
                     " bytes";
            o.retry = true;
            return o;
        }
        gBytes += bytes;
        o.total = total;
        o.ok = true;
        return o;
    }

    std::string mUrl;
    HttpSettings mSettings;
    std::uint64_t mSize = 0;
    std::string mKey;  ///< URL, size and validator: the cache's name for this resource
    std::shared_ptr<DiskCache> mCache;
    mutable std::mutex mMutex;  ///< guards mIdle and mRecent
    mutable std::vector<CURL*> mIdle;
    mutable std::deque<std::pair<std::uint64_t, std::vector<unsigned char>>> mRecent;
};

}  // namespace

HttpStats httpStats() {
    return HttpStats{gRequests.load(), gBytes.load(), gRetries.load(), gHits.load(),
                     gFailures.load()};
}

bool isUrl(const std::string& path) {
    return path.rfind("http://", 0) == 0 || path.rfind("https://", 0) == 0;
}

Result<std::shared_ptr<const ByteSource>> openUrl(const std::string& url,
                                                  const HttpSettings& settings) {
    if (!curl().error.empty()) return Error{ErrorKind::Other, url, "", curl().error};
    auto bytes = std::make_shared<HttpBytes>(url, settings);
    PCVR_TRY(bytes->probe());
    return std::shared_ptr<const ByteSource>(std::move(bytes));
}

}  // namespace pcvr::cloud
