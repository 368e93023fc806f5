#include "serve/Server.h"

#include "core/Log.h"
#include "render/GlContext.h"
#include "serve/Http.h"
#include "serve/web/Embedded.h"

#include <nlohmann/json.hpp>

#include <charconv>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <future>
#include <numbers>
#include <set>
#include <sstream>
#include <string_view>
#include <thread>

namespace pcvr::serve {

namespace {

Error badParam(const std::string& name, const std::string& what) {
    return badInput("request", name, what);
}

/** text as a T, all of it; BadInput naming the parameter otherwise. */
template <typename T>
Result<T> parsed(const std::string& name, const std::string& text, const char* kind) {
    T value{};
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, value);
    if (ec != std::errc() || ptr != end || text.empty())
        return badParam(name, "'" + text + "' is not " + kind);
    return value;
}

Result<double> number(const std::string& name, const std::string& text) {
    return parsed<double>(name, text, "a number");
}

Result<int> integer(const std::string& name, const std::string& text) {
    return parsed<int>(name, text, "an integer");
}

/** The canonical text of a request, for the cache (every field that changes the image). */
std::string cacheKey(const PanoramaQuery& q) {
    std::ostringstream s;
    s.precision(17);
    const PanoramaRequest& r = q.request;
    s << r.centreWorld.x << ',' << r.centreWorld.y << ',' << r.centreWorld.z << '|' << r.headingDeg
      << '|' << r.width << '|' << (q.jpeg ? "jpeg" : "png") << '|' << r.style;
    if (r.stereo) s << "|stereo|" << r.strips << '|' << r.ipdM;
    return s.str();
}

}  // namespace

Result<PanoramaQuery> parsePanoramaQuery(const std::multimap<std::string, std::string>& params,
                                         int maxWidth, const std::vector<std::string>& styleNames) {
    static const std::set<std::string> kKeys = {"x",      "y",      "z",   "heading", "width",
                                                "stereo", "strips", "ipd", "format",  "style"};
    PanoramaQuery q;
    int coordinates = 0;
    for (const auto& entry : params) {
        const std::string& key = entry.first;
        const std::string& value = entry.second;
        if (!kKeys.count(key)) return badParam(key, "unknown parameter");
        if (params.count(key) > 1) return badParam(key, "given more than once");
        if (key == "x" || key == "y" || key == "z") {
            auto v = number(key, value);
            if (!v) return v.error();
            q.request.centreWorld[key[0] - 'x'] = *v;
            ++coordinates;
        } else if (key == "heading") {
            auto v = number(key, value);
            if (!v) return v.error();
            q.request.headingDeg = *v;
        } else if (key == "ipd") {
            auto v = number(key, value);
            if (!v) return v.error();
            q.request.ipdM = *v;
        } else if (key == "width" || key == "strips") {
            auto v = integer(key, value);
            if (!v) return v.error();
            (key == "width" ? q.request.width : q.request.strips) = *v;
        } else if (key == "stereo") {
            if (value != "0" && value != "1" && value != "true" && value != "false")
                return badParam(key, "'" + value + "' is not 0, 1, true or false");
            q.request.stereo = value == "1" || value == "true";
        } else if (key == "style") {
            q.request.style = value;
        } else {
            if (value != "png" && value != "jpeg")
                return badParam(key, "'" + value + "' is not png or jpeg");
            q.jpeg = value == "jpeg";
        }
    }
    if (coordinates != 0 && coordinates != 3)
        return badParam("x", "give all of x, y and z, or none (the scene's start)");
    q.centreGiven = coordinates == 3;
    if (q.request.width > maxWidth)
        return badParam("width", std::to_string(q.request.width) + " is above this server's " +
                                     std::to_string(maxWidth));
    PCVR_TRY(validatePanorama(q.request, styleNames));
    return q;
}

std::optional<std::shared_ptr<const std::vector<std::uint8_t>>> PanoramaCache::find(
    const std::string& key) {
    std::lock_guard lock(mMutex);
    auto it = mIndex.find(key);
    if (it == mIndex.end()) return std::nullopt;
    mEntries.splice(mEntries.begin(), mEntries, it->second);
    return it->second->bytes;
}

void PanoramaCache::put(const std::string& key,
                        std::shared_ptr<const std::vector<std::uint8_t>> bytes) {
    std::lock_guard lock(mMutex);
    if (auto it = mIndex.find(key); it != mIndex.end()) {
        mBytes -= it->second->bytes->size();
        mEntries.erase(it->second);
        mIndex.erase(it);
    }
    if (bytes->size() > mMaxBytes) return;
    mBytes += bytes->size();
    mEntries.push_front(Entry{key, std::move(bytes)});
    mIndex[key] = mEntries.begin();
    while (mBytes > mMaxBytes) {
        mBytes -= mEntries.back().bytes->size();
        mIndex.erase(mEntries.back().key);
        mEntries.pop_back();
    }
}

std::size_t PanoramaCache::bytes() const {
    std::lock_guard lock(mMutex);
    return mBytes;
}

std::size_t PanoramaCache::entries() const {
    std::lock_guard lock(mMutex);
    return mEntries.size();
}

namespace {

/** An encoded panorama and what drawing it cost. */
struct Encoded {
    std::shared_ptr<const std::vector<std::uint8_t>> bytes;
    double renderMs = 0.0;
};

/** Work for a render thread: run with its renderer, or with nullptr when the server stops
 *  before it ran. */
struct Job {
    std::function<void(PanoramaRenderer*)> run;
};

}  // namespace

struct Server::Impl {
    ServerOptions options;
    session::Scene scene;
    std::vector<std::string> styleNames;  ///< the scene's named styles
    std::unique_ptr<HttpServer> http;
    std::thread listener;
    int port = 0;
    PanoramaCache cache{0};
    glm::dvec3 start{0.0};
    Box3d bounds;
    double unitToMetre = 1.0;
    interaction::PointMap toCloud;  ///< world to the first cloud's coordinates, for the file

    std::mutex mutex;
    std::condition_variable wake;
    std::deque<std::unique_ptr<Job>> pending;
    int busy = 0;
    bool stopping = false;
    std::vector<std::thread> workers;

    std::mutex measureMutex;
    std::vector<interaction::Measurement> measurements;
    std::uint64_t revision = 0;

    explicit Impl(const ServerOptions& o) : options(o), cache(o.cacheBytes) {}

    /** Queues task(renderer) unless every renderer is busy and the queue is full; its
     *  future, which holds a "stopping" error when the server stops before it ran. */
    template <typename T>
    std::optional<std::future<Result<T>>> submit(std::function<Result<T>(PanoramaRenderer&)> task) {
        auto promise = std::make_shared<std::promise<Result<T>>>();
        auto future = promise->get_future();
        auto job = std::make_unique<Job>();
        job->run = [promise, task](PanoramaRenderer* renderer) {
            if (!renderer) {
                promise->set_value(Error{ErrorKind::Other, "server", "", "stopping"});
                return;
            }
            try {
                promise->set_value(task(*renderer));
            } catch (const std::exception& e) {
                promise->set_value(Error{ErrorKind::Other, "request", "render", e.what()});
            }
        };
        std::lock_guard lock(mutex);
        if (stopping ||
            static_cast<int>(pending.size()) + busy >= options.renderers + options.queue)
            return std::nullopt;
        pending.push_back(std::move(job));
        wake.notify_one();
        return future;
    }

    /** One render thread: its own context and scene, then jobs until stopping. */
    void work(std::promise<Status>& ready) {
        auto context = render::GlContext::createHeadless();
        if (!context) {
            ready.set_value(context.error());
            return;
        }
        auto renderer = PanoramaRenderer::create(scene);
        if (!renderer) {
            ready.set_value(renderer.error());
            return;
        }
        {
            std::lock_guard lock(mutex);
            start = (*renderer)->startCentre();
            bounds = (*renderer)->bounds();
            unitToMetre = (*renderer)->unitToMetre();
            toCloud = (*renderer)->toFirstCloud();
        }
        ready.set_value(Ok{});
        for (;;) {
            std::unique_ptr<Job> job;
            {
                std::unique_lock lock(mutex);
                wake.wait(lock, [&] { return stopping || !pending.empty(); });
                if (pending.empty()) break;
                job = std::move(pending.front());
                pending.pop_front();
                ++busy;
            }
            job->run(renderer->get());
            std::lock_guard lock(mutex);
            --busy;
        }
    }

    static Result<Encoded> draw(PanoramaRenderer& renderer, const PanoramaQuery& query) {
        auto pano = renderer.render(query.request);
        if (!pano) return pano.error();
        auto bytes = render::encodeImage(
            pano->image, query.jpeg ? render::ImageFormat::Jpeg : render::ImageFormat::Png);
        if (!bytes) return bytes.error();
        return Encoded{std::make_shared<const std::vector<std::uint8_t>>(std::move(*bytes)),
                       pano->renderMs + pano->stitchMs};
    }

    static HttpResponse text(int status, const std::string& message) {
        HttpResponse res;
        res.status = status;
        res.body = message + "\n";
        return res;
    }

    static HttpResponse image(const std::vector<std::uint8_t>& bytes, bool jpeg) {
        HttpResponse res;
        res.contentType = jpeg ? "image/jpeg" : "image/png";
        res.body.assign(reinterpret_cast<const char*>(bytes.data()), bytes.size());
        return res;
    }

    HttpResponse panorama(const HttpRequest& req) {
        auto query = parsePanoramaQuery(req.params, options.maxWidth, styleNames);
        if (!query) return text(400, query.error().message());
        if (!query->centreGiven) {
            std::lock_guard lock(mutex);
            query->request.centreWorld = start;
        }
        const std::string key = cacheKey(*query);
        if (auto hit = cache.find(key)) {
            HttpResponse res = image(**hit, query->jpeg);
            res.headers.emplace_back("X-Pcvr-Cache", "hit");
            return res;
        }
        const PanoramaQuery q = *query;
        auto future =
            submit<Encoded>([q](PanoramaRenderer& renderer) { return draw(renderer, q); });
        if (!future) return busyResponse();
        Result<Encoded> drawn = future->get();
        if (!drawn)
            return text(drawn.error().kind == ErrorKind::BadInput ? 400 : 500,
                        drawn.error().message());
        cache.put(key, drawn->bytes);
        HttpResponse res = image(*drawn->bytes, query->jpeg);
        res.headers.emplace_back("X-Pcvr-Cache", "miss");
        res.headers.emplace_back("X-Pcvr-Render-Ms", std::to_string(drawn->renderMs));
        return res;
    }

    HttpResponse sceneInfo() {
        nlohmann::json j;
        {
            std::lock_guard lock(mutex);
            j["start"] = {start.x, start.y, start.z};
            j["bounds"] = {{"min", {bounds.min.x, bounds.min.y, bounds.min.z}},
                           {"max", {bounds.max.x, bounds.max.y, bounds.max.z}}};
            j["unit_to_metre"] = unitToMetre;
        }
        j["ipd_m"] = scene.ipdM;
        j["max_width"] = options.maxWidth;
        j["styles"] = styleNames;
        HttpResponse res;
        res.contentType = "application/json";
        res.body = j.dump();
        return res;
    }

    /** The list as measurements.json; measureMutex held. */
    HttpResponse measurementList() {
        HttpResponse res;
        res.contentType = "application/json";
        res.body = interaction::measurementsJson(measurements, unitToMetre).dump();
        res.headers.emplace_back("X-Pcvr-Revision", std::to_string(revision));
        return res;
    }

    HttpResponse addMeasurements(const HttpRequest& req) {
        auto added = interaction::parseMeasurements(req.body, "request");
        if (!added) return text(400, added.error().message());
        std::lock_guard lock(measureMutex);
        if (measurements.size() + added->size() > kMaxMeasurements)
            return text(400, "request: measurements: the list holds at most " +
                                 std::to_string(kMaxMeasurements));
        measurements.insert(measurements.end(), added->begin(), added->end());
        ++revision;
        if (!options.measurementsFile.empty()) {
            const Status written = interaction::writeMeasurements(
                options.measurementsFile, measurements, unitToMetre, toCloud);
            if (!written) logWarn("measurements not saved: " + written.error().message());
        }
        HttpResponse res = measurementList();
        res.status = 201;
        return res;
    }

    HttpResponse pick(const HttpRequest& req) {
        static const std::set<std::string> kKeys = {"x", "y", "z", "azimuth", "elevation"};
        std::map<std::string, double> v;
        for (const auto& entry : req.params) {
            if (!kKeys.count(entry.first))
                return text(400, badParam(entry.first, "unknown parameter").message());
            auto n = number(entry.first, entry.second);
            if (!n || !std::isfinite(*n))
                return text(400, (n ? badParam(entry.first, "not finite") : n.error()).message());
            v[entry.first] = *n;
        }
        for (const std::string& k : kKeys)
            if (!v.count(k)) return text(400, badParam(k, "missing").message());
        const glm::dvec3 origin(v["x"], v["y"], v["z"]);
        const double a = v["azimuth"] * std::numbers::pi / 180.0;
        const double e = v["elevation"] * std::numbers::pi / 180.0;
        const glm::dvec3 direction(-std::sin(a) * std::cos(e), std::cos(a) * std::cos(e),
                                   std::sin(e));
        auto future =
            submit<std::optional<glm::dvec3>>([origin, direction](PanoramaRenderer& renderer) {
                return renderer.pick(origin, direction);
            });
        if (!future) return busyResponse();
        auto hit = future->get();
        if (!hit) return text(500, hit.error().message());
        nlohmann::json j;
        j["hit"] = hit->has_value();
        if (*hit) {
            const glm::dvec3 p = **hit;
            j["point"] = {p.x, p.y, p.z};
            j["distance"] = glm::length(p - origin);
        }
        HttpResponse res;
        res.contentType = "application/json";
        res.body = j.dump();
        return res;
    }

    static HttpResponse busyResponse() {
        HttpResponse res = text(503, "every renderer is busy and the queue is full; try again");
        res.headers.emplace_back("Retry-After", "1");
        return res;
    }

    void routes() {
        http->setLogger([](const HttpRequest& req, int status, std::size_t bytes, double ms) {
            logInfo(req.method + " " + req.target + " " + std::to_string(status) + " " +
                    std::to_string(bytes) + " bytes " + std::to_string(ms) + " ms");
        });
        for (const char* file : {"index.html", "viewer.js"}) {
            const bool page = std::string_view(file) == "index.html";
            HttpResponse res;
            res.contentType = page ? "text/html; charset=utf-8" : "text/javascript; charset=utf-8";
            const char* content = web::find(file);
            res.body = content ? content : "";
            http->route("GET", page ? "/" : std::string("/") + file,
                        [res](const HttpRequest&) { return res; });
        }
        http->route("GET", "/scene", [this](const HttpRequest&) { return sceneInfo(); });
        http->route("GET", "/measurements", [this](const HttpRequest& req) {
            std::lock_guard lock(measureMutex);
            // A poller that holds this revision already is told so in a header (joined
            // sessions and pages poll every second or two).
            if (req.header("X-Pcvr-Revision") == std::to_string(revision)) {
                HttpResponse res;
                res.status = 304;
                res.headers.emplace_back("X-Pcvr-Revision", std::to_string(revision));
                return res;
            }
            return measurementList();
        });
        http->route("POST", "/measurements",
                    [this](const HttpRequest& req) { return addMeasurements(req); });
        http->route("GET", "/pick", [this](const HttpRequest& req) { return pick(req); });
        http->route("GET", "/panorama", [this](const HttpRequest& req) { return panorama(req); });
    }

    void shutDown() {
        if (http) http->stop();
        if (listener.joinable()) listener.join();
        std::deque<std::unique_ptr<Job>> dropped;
        {
            std::lock_guard lock(mutex);
            stopping = true;
            dropped.swap(pending);
        }
        wake.notify_all();
        for (auto& job : dropped) job->run(nullptr);
        for (std::thread& t : workers)
            if (t.joinable()) t.join();
    }
};

Server::Server(std::unique_ptr<Impl> impl) : mImpl(std::move(impl)) {}

Server::~Server() {
    mImpl->shutDown();
}

Result<std::unique_ptr<Server>> Server::start(const session::Scene& scene,
                                              const ServerOptions& options) {
    if (options.renderers < 1) return badInput("options", "renderers", "at least one");
    if (options.queue < 0) return badInput("options", "queue", "not negative");
    auto impl = std::make_unique<Impl>(options);
    impl->scene = scene;
    for (const auto& style : scene.styles) impl->styleNames.push_back(style.first);
    std::unique_ptr<Server> server(new Server(std::move(impl)));
    Impl& s = *server->mImpl;
    // Renderers one after the other: the first error is the scene's, and contexts are not
    // made concurrently.
    for (int i = 0; i < options.renderers; ++i) {
        std::promise<Status> ready;
        auto readyFuture = ready.get_future();
        s.workers.emplace_back([&s, p = std::move(ready)]() mutable { s.work(p); });
        Status status = readyFuture.get();
        if (!status) return status.error();
    }
    // Enough threads that a full queue answers 503 rather than stalls.
    auto http = createHttpServer(options.renderers + options.queue + 4);
    if (!http) return http.error();
    s.http = std::move(http).value();
    s.routes();
    s.port = s.http->bind(options.bind, options.port);
    if (s.port <= 0)
        return Error{ErrorKind::Other, options.bind + ":" + std::to_string(options.port), "",
                     "cannot listen there (in use, or not an address of this machine)"};
    s.listener = std::thread([&s] { s.http->listen(); });
    return server;
}

int Server::port() const {
    return mImpl->port;
}

void Server::wait() {
    if (mImpl->listener.joinable()) mImpl->listener.join();
}

void Server::stop() {
    if (mImpl->http) mImpl->http->stop();
}

}  // namespace pcvr::serve
