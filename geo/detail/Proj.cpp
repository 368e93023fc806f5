#include "geo/detail/Proj.h"

namespace pcvr::geo::detail {

ContextPtr newContext() {
    ContextPtr ctx(proj_context_create());
    proj_log_level(ctx.get(), PJ_LOG_NONE);
    return ctx;
}

PJ_CONTEXT* threadContext() {
    thread_local ContextPtr ctx = newContext();
    return ctx.get();
}

std::string lastError(PJ_CONTEXT* ctx) {
    const int code = proj_context_errno(ctx);
    const char* text = code ? proj_context_errno_string(ctx, code) : nullptr;
    return text ? text : "unknown error";
}

}  // namespace pcvr::geo::detail
