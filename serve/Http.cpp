#include "serve/Http.h"

#include "core/Module.h"

#include <dlfcn.h>

#include <mutex>

namespace pcvr::serve {

Result<std::unique_ptr<HttpServer>> createHttpServer(int threads) {
    using Factory = HttpServer* (*)(int);
    static Factory factory = nullptr;
    static std::string error;
    static std::once_flag once;
    std::call_once(once, [] {
        void* lib = openModule(PCVR_HTTP_MODULE_NAME, PCVR_HTTP_MODULE_PATH, error);
        if (!lib) return;
        factory = reinterpret_cast<Factory>(::dlsym(lib, "pcvr_http_create"));
        if (!factory) error = "the HTTP module lacks pcvr_http_create";
    });
    if (!factory) return Error{ErrorKind::MissingRuntime, "http", "", error};
    return std::unique_ptr<HttpServer>(factory(threads));
}

}  // namespace pcvr::serve
