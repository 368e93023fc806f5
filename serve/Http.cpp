#include "serve/Http.h"

#include "core/Module.h"

#include <dlfcn.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <mutex>

namespace pcvr::serve {
namespace {

using ServerFactory = HttpServer* (*)(int);
using ClientFactory = HttpClient* (*)(const char*, int, int);

struct Factories {
    ServerFactory server = nullptr;
    ClientFactory client = nullptr;
    std::string error;
};

const Factories& factories() {
    static Factories f;
    static std::once_flag once;
    std::call_once(once, [] {
        void* lib = openModule(PCVR_HTTP_MODULE_NAME, PCVR_HTTP_MODULE_PATH, f.error);
        if (!lib) return;
        f.server = reinterpret_cast<ServerFactory>(::dlsym(lib, "pcvr_http_create"));
        f.client = reinterpret_cast<ClientFactory>(::dlsym(lib, "pcvr_http_client_create"));
        if (!f.server || !f.client)
            f.error = "the HTTP module lacks pcvr_http_create or pcvr_http_client_create";
    });
    return f;
}

bool sameText(const std::string& a, const std::string& b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
               return std::tolower(static_cast<unsigned char>(x)) ==
                      std::tolower(static_cast<unsigned char>(y));
           });
}

}  // namespace

std::string HttpRequest::header(const std::string& name) const {
    for (const auto& h : headers)
        if (sameText(h.first, name)) return h.second;
    return {};
}

Result<std::unique_ptr<HttpServer>> createHttpServer(int threads) {
    const Factories& f = factories();
    if (!f.server) return Error{ErrorKind::MissingRuntime, "http", "", f.error};
    return std::unique_ptr<HttpServer>(f.server(threads));
}

Result<HttpAddress> parseHttpUrl(const std::string& url) {
    const std::string scheme = "http://";
    if (url.rfind(scheme, 0) != 0)
        return badInput(url, "url", "not an http:// URL (http://HOST:PORT)");
    std::string rest = url.substr(scheme.size());
    if (!rest.empty() && rest.back() == '/') rest.pop_back();
    if (rest.find('/') != std::string::npos)
        return badInput(url, "url", "a server's URL has no path (http://HOST:PORT)");
    HttpAddress a;
    const std::size_t colon = rest.rfind(':');
    a.host = rest.substr(0, colon);
    if (colon != std::string::npos) {
        const std::string port = rest.substr(colon + 1);
        const char* end = port.data() + port.size();
        const auto parsed = std::from_chars(port.data(), end, a.port);
        if (port.empty() || parsed.ec != std::errc() || parsed.ptr != end || a.port < 1 ||
            a.port > 65535)
            return badInput(url, "url", "'" + port + "' is not a port (1..65535)");
    }
    if (a.host.empty()) return badInput(url, "url", "no host");
    return a;
}

Result<std::unique_ptr<HttpClient>> createHttpClient(const HttpAddress& address, int timeoutMs) {
    const Factories& f = factories();
    if (!f.client) return Error{ErrorKind::MissingRuntime, "http", "", f.error};
    return std::unique_ptr<HttpClient>(f.client(address.host.c_str(), address.port, timeoutMs));
}

}  // namespace pcvr::serve
