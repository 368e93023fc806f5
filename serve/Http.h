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
    /** The request's headers; names as sent (HTTP names are case-insensitive: header()). */
    std::multimap<std::string, std::string> headers;
    std::string body;

    /** The first header named name (compared without case), or "" when absent. */
    std::string header(const std::string& name) const;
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

/** A client of one HTTP server (keep-alive). Each call blocks until the answer or its timeout.
 *  Not thread-safe: one thread calls it at a time. */
class HttpClient {
  public:
    virtual ~HttpClient() = default;
    /** GET target (path and query) with extra headers; the answer whatever its status (headers
     *  in HttpResponse::headers), or Other when none came (refused, reset, timed out). */
    virtual Result<HttpResponse> get(
        const std::string& target,
        const std::vector<std::pair<std::string, std::string>>& headers = {}) = 0;
    /** POST body of contentType to target; as get. */
    virtual Result<HttpResponse> post(const std::string& target, const std::string& body,
                                      const std::string& contentType) = 0;
};

/** Where an http:// URL points: "http://HOST[:PORT][/]" (port 80 when not given). */
struct HttpAddress {
    std::string host;
    int port = 80;
};
/** BadInput (file url, where "url") for anything but http://HOST[:PORT] with an optional "/":
 *  another scheme (https is not served by pcvr serve), a path, a port outside 1..65535. */
Result<HttpAddress> parseHttpUrl(const std::string& url);

/** A client of address; timeoutMs bounds the connection, each read and each write. Error when
 *  the module does not load. */
Result<std::unique_ptr<HttpClient>> createHttpClient(const HttpAddress& address, int timeoutMs);

}  // namespace pcvr::serve
