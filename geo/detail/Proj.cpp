#include "geo/detail/Proj.h"

#include "core/Module.h"

#include <dlfcn.h>

#include <mutex>

namespace pcvr::geo::detail {

const ProjApi& proj() {
    static ProjApi api;
    static std::once_flag once;
    std::call_once(once, [] {
        // The SONAME the build linked against, else the path CMake found it at.
        std::string why;
        void* lib = openLibrary({PCVR_PROJ_SONAME, PCVR_PROJ_PATH}, RTLD_LAZY, why);
        if (!lib) {
            api.error = "cannot load PROJ (" + why + "install libproj25)";
            return;
        }
        bool complete = true;
#define PCVR_PROJ_RESOLVE(name)                                           \
    api.name = reinterpret_cast<decltype(api.name)>(::dlsym(lib, #name)); \
    complete = complete && api.name != nullptr;
        PCVR_PROJ_FUNCTIONS(PCVR_PROJ_RESOLVE)
#undef PCVR_PROJ_RESOLVE
        if (!complete) {
            api = ProjApi{};
            api.error =
                "the PROJ library " + std::string(PCVR_PROJ_SONAME) + " lacks functions pcvr calls";
        }
    });
    return api;
}

ContextPtr newContext() {
    const ProjApi& p = proj();
    if (!p.error.empty()) return nullptr;
    ContextPtr ctx(p.proj_context_create());
    p.proj_log_level(ctx.get(), PJ_LOG_NONE);
    return ctx;
}

PJ_CONTEXT* threadContext() {
    thread_local ContextPtr ctx = newContext();
    return ctx.get();
}

std::string lastError(PJ_CONTEXT* ctx) {
    const ProjApi& p = proj();
    if (!p.error.empty()) return p.error;
    const int code = p.proj_context_errno(ctx);
    const char* text = code ? p.proj_context_errno_string(ctx, code) : nullptr;
    return text ? text : "unknown error";
}

}  // namespace pcvr::geo::detail
