#pragma once
// `pcvr serve`: an HTTP server (cpp-httplib) that draws panoramas of a scene on a pool of headless
// renderers for browser clients that only reproject them (docs/serve.md).

#include "app/session/Scene.h"
#include "core/Result.h"
#include "interaction/Measurement.h"
#include "serve/Panorama.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace pcvr::serve {

/** How a server listens and draws. */
struct ServerOptions {
    std::string bind = "127.0.0.1";  ///< loopback unless asked otherwise
    int port = 8080;                 ///< 0: a port the OS chooses (Server::port says which)
    int renderers = 1;               ///< render threads, each with its own GL context and scene
    int queue = 8;                   ///< requests that may wait for a renderer; more get 503
    std::size_t cacheBytes = std::size_t{256} << 20;  ///< encoded panoramas kept, LRU
    int maxWidth = 4096;                              ///< widest panorama a request may ask for
    /** Where the shared measurements are written (measurements.json, atomically) after each
     *  POST; empty: kept in memory only. */
    std::filesystem::path measurementsFile;
};

/** The query of GET /panorama, parsed: x, y, z (world units; all or none, none: the scene's
 *  start eye), heading (degrees), width, stereo (0/1, true/false), strips, ipd (metres), style
 *  (PanoramaRequest::style), format (png or jpeg). Missing keys keep PanoramaRequest's defaults. */
struct PanoramaQuery {
    PanoramaRequest request;
    bool centreGiven = false;
    bool jpeg = false;
};

/** Parses query parameters (styleNames: the scene's named styles, which style may name);
 *  BadInput (file "request", where: the parameter) for a value that is
 *  not a number (or not 0/1/true/false, png/jpeg), only some of x/y/z, a width above maxWidth,
 *  or an unknown key; then validatePanorama's checks once the centre is known. */
Result<PanoramaQuery> parsePanoramaQuery(const std::multimap<std::string, std::string>& params,
                                         int maxWidth,
                                         const std::vector<std::string>& styleNames = {});

/** Measurements one server keeps (each of at most interaction::kMaxMeasurementPoints). */
constexpr std::size_t kMaxMeasurements = 10000;

/** Encoded panoramas under a byte budget, least recently used out first; thread-safe. */
class PanoramaCache {
  public:
    explicit PanoramaCache(std::size_t maxBytes) : mMaxBytes(maxBytes) {}
    /** The bytes stored under key, now the most recent; nullopt when absent. */
    std::optional<std::shared_ptr<const std::vector<std::uint8_t>>> find(const std::string& key);
    /** Stores bytes under key (replacing), then drops the oldest entries until the total is
     *  within the budget; an entry larger than the whole budget is not kept. */
    void put(const std::string& key, std::shared_ptr<const std::vector<std::uint8_t>> bytes);
    std::size_t bytes() const;
    std::size_t entries() const;

  private:
    struct Entry {
        std::string key;
        std::shared_ptr<const std::vector<std::uint8_t>> bytes;
    };
    mutable std::mutex mMutex;
    std::size_t mMaxBytes;
    std::size_t mBytes = 0;
    std::list<Entry> mEntries;  ///< most recent first
    std::unordered_map<std::string, std::list<Entry>::iterator> mIndex;
};

/** A running server. Routes:
 *  - GET / and GET /viewer.js: the browser client (serve/web/), embedded in the binary;
 *  - GET /scene: JSON {start: [x,y,z], bounds: {min, max}, unit_to_metre, ipd_m, max_width,
 *    styles: the scene's named styles};
 *  - GET /measurements: the shared list as measurements.json (interaction::measurementsJson,
 *    lengths in metres), X-Pcvr-Revision counting the POSTs that changed it; a request whose
 *    X-Pcvr-Revision header is that revision gets 304 and no body;
 *  - POST /measurements: interaction::parseMeasurements; 201 with the whole list, or 400;
 *  - GET /pick?x=&y=&z=&azimuth=&elevation=: the drawn surface along the ray from (x, y, z) at
 *    that azimuth and elevation (degrees, as PanoramaRequest's), PanoramaRenderer::pick: JSON
 *    {"hit": true, "point": [x, y, z], "distance": world units} or {"hit": false}; 503 as a
 *    panorama;
 *  - GET /panorama?...: PanoramaQuery; image/png or image/jpeg of the asked size (stereo:
 *    top-bottom), X-Pcvr-Cache: hit or miss, X-Pcvr-Render-Ms; 400 text/plain naming the
 *    parameter for bad queries; 503 when every renderer is busy and the queue is full;
 *  - anything else: 404.
 *  Every request is logged with its status and wall time. Handlers catch what they throw: a
 *  request never ends the server. */
class Server {
  public:
    /** Opens the scene on options.renderers render threads (the first one's error, such as a
     *  missing GL 4.5 or a bad file, is returned), binds bind:port (Other error when it cannot)
     *  and starts answering on a thread of its own. */
    static Result<std::unique_ptr<Server>> start(const session::Scene& scene,
                                                 const ServerOptions& options);
    /** Stops listening, lets the renderers finish their current job and joins every thread. */
    ~Server();
    Server(const Server&) = delete;
    Server& operator=(const Server&) = delete;

    /** The port listened on (the OS's choice for options.port 0). */
    int port() const;
    /** Blocks until the server stops (stop() from another thread, or a signal's handler). */
    void wait();
    /** Stops listening; wait() returns. Safe from any thread, more than once. */
    void stop();

  private:
    struct Impl;
    explicit Server(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> mImpl;
};

}  // namespace pcvr::serve
