#pragma once
// Bytes over HTTP(S) through libcurl (docs/sources.md): range requests on reused connections,
// several in flight (one per calling thread), timeouts, retries with backoff on 5xx, 429 and
// dropped or short responses, and a bounded on-disk cache of the ranges fetched.

#include "core/ByteSource.h"
#include "core/Result.h"

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

namespace pcvr::cloud {

/** How URLs are fetched. */
struct HttpSettings {
    /** Folder of the cache of fetched ranges; empty: no disk cache. Made when missing. */
    std::filesystem::path cacheDir;
    /** Bound on the cache's bytes on disk: the least recently used ranges go first. */
    std::uint64_t cacheBytes = std::uint64_t{1} << 30;
    /** Connections kept open for reuse (a request beyond them opens and closes its own). */
    unsigned connections = 8;
    double connectTimeoutS = 10.0;
    /** A response that sends nothing for this long is dropped and retried. */
    double stallTimeoutS = 15.0;
    /** Tries of one range after the first; 5xx, 429, dropped connections, timeouts and short or
     *  wrong responses are retried, other 4xx are not. */
    int retries = 4;
    /** The wait before the first retry, doubled for each next one (at most 8 s). */
    double backoffS = 0.25;
    /** PEM file of the certificate authorities an https:// server's certificate is checked
     *  against (libcurl's CURLOPT_CAINFO) instead of the system's; empty: the system's. The
     *  certificate is always checked. */
    std::filesystem::path caFile;
};

/** Counters of every URL opened in this process (for logs, tests and benchmarks). */
struct HttpStats {
    std::uint64_t requests = 0;      ///< HTTP requests sent, retries included
    std::uint64_t bytesFetched = 0;  ///< body bytes received in good responses
    std::uint64_t retries = 0;
    std::uint64_t cacheHits = 0;  ///< ranges read from the disk cache
    std::uint64_t failures = 0;   ///< ranges given up on
};
HttpStats httpStats();

/** True for a string that starts with http:// or https://. */
bool isUrl(const std::string& path);

/** The resource at url as a ByteSource (its size from the server, a HEAD or a 1-byte range).
 *  Reads check that the server answered the range asked for with exactly its bytes. Errors:
 *  `URL: bytes A-B: what (after N tries)`, Other for the network and 5xx, BadInput for 4xx
 *  (a missing file). */
Result<std::shared_ptr<const ByteSource>> openUrl(const std::string& url,
                                                  const HttpSettings& settings = {});

}  // namespace pcvr::cloud
