#pragma once
// PROJ's C API behind small owners: a context per thread, objects destroyed with their owner.

#include <proj.h>

#include <memory>
#include <string>

namespace pcvr::geo::detail {

struct PjDelete {
    void operator()(PJ* p) const { proj_destroy(p); }
};
/** A PROJ object, destroyed with its owner; use it only on the context that made it. */
using PjPtr = std::unique_ptr<PJ, PjDelete>;

struct ContextDelete {
    void operator()(PJ_CONTEXT* c) const { proj_context_destroy(c); }
};
/** A PROJ context of one thread, with PROJ's own logging off (its errors are read through
 *  lastError instead, so nothing reaches stderr unasked). */
using ContextPtr = std::unique_ptr<PJ_CONTEXT, ContextDelete>;
ContextPtr newContext();

/** This thread's context for parsing (PROJ contexts are not thread-safe; each thread has one,
 *  made on first use). */
PJ_CONTEXT* threadContext();

/** The message of ctx's last error ("unknown error" when PROJ gave none). */
std::string lastError(PJ_CONTEXT* ctx);

}  // namespace pcvr::geo::detail
