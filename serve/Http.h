#pragma once
// The HTTP layer of `pcvr serve`: cpp-httplib (libcpp-httplib-dev) in a module of its own
// (serve/http/HttpModule.cpp) loaded by the first server, so that the TLS and compression
// libraries it links never load into the other commands (about 4 MB of resident memory at start).

#include "core/Result.h"

#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace pcvr::serve {

/** One request as the handler sees it. */
struct HttpRequest {
    std::string method;                              ///< "GET", "POST"
    std::string path;                                ///< without the query
    std::string target;                              ///< path and query as sent
    std::multimap<std::string, std::string> params;  ///< the query's, decoded
    std::string body;
};

/** What a handler answers. */
struct HttpResponse {
    int status = 200;
    std::string contentType = "text/plain";
    std::string body;
    std::vector<std::pair<std::string, std::string>> headers;
};

/** A handler; it may throw, which the server answers with a 500. Called on the server's
 *  threads, several at once. */
using HttpHandler = std::function<HttpResponse(const HttpRequest&)>;

/** Request bodies larger than this are refused (413) before a handler sees them. */
constexpr std::size_t kMaxRequestBodyBytes = std::size_t{4} << 20;

/** A listening HTTP/1.1 server of routes (exact paths). Requests to other paths are 404. Each
 *  answered request is passed to the logger with its wall time in ms. */
class HttpServer {
  public:
    virtual ~HttpServer() = default;
    /** Adds a route; before listen(). method: "GET" or "POST". */
    virtual void route(const std::string& method, const std::string& path, HttpHandler handler) = 0;
    /** Called after each request with the request, its status, body bytes and wall ms. */
    virtual void setLogger(
        std::function<void(const HttpRequest&, int status, std::size_t bytes, double ms)>
            logger) = 0;
    /** Binds host:port (0: a port the OS chooses); the port bound, or -1 when it cannot. */
    virtual int bind(const std::string& host, int port) = 0;
    /** Answers requests on `threads` threads until stop(); blocks. */
    virtual void listen() = 0;
    /** Makes listen() return; from any thread. */
    virtual void stop() = 0;
};

/** A server answering on up to threads connections at once. Error when the module does not
 *  load. */
Result<std::unique_ptr<HttpServer>> createHttpServer(int threads);

}  // namespace pcvr::serve
