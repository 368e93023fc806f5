// The cpp-httplib side of serve/Http.h, built as a module that Http.cpp loads for the first
// server: cpp-httplib's library links OpenSSL, zlib and Brotli, which every other command would
// otherwise load at start. Both sides are built by the same compiler against the same standard
// library, so the C++ interface crosses the boundary.

#include "serve/Http.h"

#include <httplib.h>

#include <chrono>
#include <exception>

namespace pcvr::serve {
namespace {

class HttplibServer final : public HttpServer {
  public:
    explicit HttplibServer(int threads) {
        mHttp.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
        mHttp.set_payload_max_length(kMaxRequestBodyBytes);
        mHttp.set_pre_routing_handler([](const httplib::Request&, httplib::Response&) {
            started() = std::chrono::steady_clock::now();
            return httplib::Server::HandlerResponse::Unhandled;
        });
        mHttp.set_exception_handler(
            [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
                res.status = 500;
                res.set_content("internal error: " + describe(ep) + "\n", "text/plain");
            });
        mHttp.set_logger([this](const httplib::Request& req, const httplib::Response& res) {
            if (!mLogger) return;
            const double ms = std::chrono::duration<double, std::milli>(
                                  std::chrono::steady_clock::now() - started())
                                  .count();
            mLogger(convert(req), res.status, res.body.size(), ms);
        });
    }

    void route(const std::string& method, const std::string& path, HttpHandler handler) override {
        auto serve = [handler](const httplib::Request& req, httplib::Response& res) {
            HttpResponse r;
            try {
                r = handler(convert(req));
            } catch (...) {
                r.status = 500;
                r.contentType = "text/plain";
                r.body = "internal error: " + describe(std::current_exception()) + "\n";
            }
            res.status = r.status;
            for (const auto& header : r.headers) res.set_header(header.first, header.second);
            res.set_content(r.body, r.contentType);
        };
        if (method == "POST")
            mHttp.Post(path, serve);
        else
            mHttp.Get(path, serve);
    }

    void setLogger(
        std::function<void(const HttpRequest&, int, std::size_t, double)> logger) override {
        mLogger = std::move(logger);
    }

    int bind(const std::string& host, int port) override {
        if (port == 0) return mHttp.bind_to_any_port(host);
        return mHttp.bind_to_port(host, port) ? port : -1;
    }

    void listen() override { mHttp.listen_after_bind(); }
    void stop() override { mHttp.stop(); }

  private:
    // The request's start, per server thread (each handles one request at a time).
    static std::chrono::steady_clock::time_point& started() {
        thread_local std::chrono::steady_clock::time_point t;
        return t;
    }

    static std::string describe(std::exception_ptr ep) {
        try {
            std::rethrow_exception(ep);
        } catch (const std::exception& e) {
            return e.what();
        } catch (...) {
            return "unknown exception";
        }
    }

    static HttpRequest convert(const httplib::Request& req) {
        HttpRequest r;
        r.method = req.method;
        r.path = req.path;
        r.target = req.target;
        r.params.insert(req.params.begin(), req.params.end());
        r.headers.insert(req.headers.begin(), req.headers.end());
        r.body = req.body;
        return r;
    }

    httplib::Server mHttp;
    std::function<void(const HttpRequest&, int, std::size_t, double)> mLogger;
};

class HttplibClient final : public HttpClient {
  public:
    HttplibClient(const std::string& host, int port, int timeoutMs) : mHttp(host, port) {
        const auto s = std::chrono::milliseconds(timeoutMs);
        mHttp.set_connection_timeout(s);
        mHttp.set_read_timeout(s);
        mHttp.set_write_timeout(s);
        mHttp.set_keep_alive(true);
    }

    Result<HttpResponse> get(
        const std::string& target,
        const std::vector<std::pair<std::string, std::string>>& headers) override {
        httplib::Headers h(headers.begin(), headers.end());
        return answer(mHttp.Get(target, h), "GET " + target);
    }

    Result<HttpResponse> post(const std::string& target, const std::string& body,
                              const std::string& contentType) override {
        return answer(mHttp.Post(target, body, contentType), "POST " + target);
    }

  private:
    static Result<HttpResponse> answer(const httplib::Result& res, const std::string& what) {
        if (!res)
            return Error{ErrorKind::Other, what, "",
                         "no answer (" + httplib::to_string(res.error()) + ")"};
        HttpResponse r;
        r.status = res->status;
        r.contentType = res->get_header_value("Content-Type");
        r.body = res->body;
        r.headers.assign(res->headers.begin(), res->headers.end());
        return r;
    }

    httplib::Client mHttp;
};

}  // namespace
}  // namespace pcvr::serve

extern "C" __attribute__((visibility("default"))) pcvr::serve::HttpServer* pcvr_http_create(
    int threads) {
    return new pcvr::serve::HttplibServer(threads);
}

extern "C" __attribute__((visibility("default"))) pcvr::serve::HttpClient* pcvr_http_client_create(
    const char* host, int port, int timeoutMs) {
    return new pcvr::serve::HttplibClient(host, port, timeoutMs);
}
