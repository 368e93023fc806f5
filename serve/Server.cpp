#include "serve/Server.h"

#include "core/Log.h"
#include "render/GlContext.h"
#include "serve/Http.h"
#include "serve/web/Embedded.h"

#include <nlohmann/json.hpp>

#include <charconv>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <future>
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
      << '|' << r.width << '|' << (q.jpeg ? "jpeg" : "png");
    if (r.stereo) s << "|stereo|" << r.strips << '|' << r.ipdM;
    return s.str();
}

}  // namespace

Result<PanoramaQuery> parsePanoramaQuery(const std::multimap<std::string, std::string>& params,
                                         int maxWidth) {
    static const std::set<std::string> kKeys = {"x",      "y",      "z",   "heading", "width",
                                                "stereo", "strips", "ipd", "format"};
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
    PCVR_TRY(validatePanorama(q.request));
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

struct Job {
    PanoramaQuery query;
    std::promise<Result<Encoded>> done;
};

}  // namespace

struct Server::Impl {
    ServerOptions options;
    session::Scene scene;
    std::unique_ptr<HttpServer> http;
    std::thread listener;
    int port = 0;
    PanoramaCache cache{0};
    glm::dvec3 start{0.0};
    Box3d bounds;
    double unitToMetre = 1.0;

    std::mutex mutex;
    std::condition_variable wake;
    std::deque<std::unique_ptr<Job>> pending;
    int busy = 0;
    bool stopping = false;
    std::vector<std::thread> workers;

    explicit Impl(const ServerOptions& o) : options(o), cache(o.cacheBytes) {}

    /** Queues a job unless every renderer is busy and the queue is full. */
    std::optional<std::future<Result<Encoded>>> submit(const PanoramaQuery& query) {
        std::lock_guard lock(mutex);
        if (stopping ||
            static_cast<int>(pending.size()) + busy >= options.renderers + options.queue)
            return std::nullopt;
        auto job = std::make_unique<Job>();
        job->query = query;
        auto future = job->done.get_future();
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
            job->done.set_value(draw(**renderer, job->query));
            std::lock_guard lock(mutex);
            --busy;
        }
    }

    Result<Encoded> draw(PanoramaRenderer& renderer, const PanoramaQuery& query) {
        try {
            auto pano = renderer.render(query.request);
            if (!pano) return pano.error();
            auto bytes = render::encodeImage(
                pano->image, query.jpeg ? render::ImageFormat::Jpeg : render::ImageFormat::Png);
            if (!bytes) return bytes.error();
            return Encoded{std::make_shared<const std::vector<std::uint8_t>>(std::move(*bytes)),
                           pano->renderMs + pano->stitchMs};
        } catch (const std::exception& e) {
            return Error{ErrorKind::Other, "request", "render", e.what()};
        }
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
        auto query = parsePanoramaQuery(req.params, options.maxWidth);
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
        auto future = submit(*query);
        if (!future) {
            HttpResponse res = text(503, "every renderer is busy and the queue is full; try again");
            res.headers.emplace_back("Retry-After", "1");
            return res;
        }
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
        HttpResponse res;
        res.contentType = "application/json";
        res.body = j.dump();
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
        for (auto& job : dropped)
            job->done.set_value(Error{ErrorKind::Other, "server", "", "stopping"});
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
