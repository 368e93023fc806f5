#pragma once
// PROJ's C API, loaded on first use, behind small owners: a context per thread, objects destroyed
// with their owner.
//
// libproj is opened with dlopen when a CRS is first read, not linked: it brings 35 shared
// libraries (sqlite, curl, tiff...) that would cost every pcvr process about 16 ms and 9 MB at
// start, files without a CRS and `pcvr --help` included. Its header still gives the types.

#include <proj.h>
#include <proj_experimental.h>

#include <memory>
#include <string>

namespace pcvr::geo::detail {

// The PROJ functions geo/ calls, each a member of ProjApi of the same name.
#define PCVR_PROJ_FUNCTIONS(X)                                                                     \
    X(proj_alter_name)                                                                             \
    X(proj_as_wkt)                                                                                 \
    X(proj_clone)                                                                                  \
    X(proj_create_compound_crs) X(proj_create_vertical_crs) X(proj_crs_alter_cs_linear_unit)       \
        X(proj_context_create) X(proj_context_destroy) X(proj_context_errno)                       \
            X(proj_context_errno_string) X(proj_coord) X(proj_create) X(proj_create_from_wkt)      \
                X(proj_crs_get_coordinate_system) X(proj_crs_get_sub_crs)                          \
                    X(proj_cs_get_axis_count) X(proj_cs_get_axis_info) X(proj_cs_get_type)         \
                        X(proj_destroy) X(proj_ellipsoid_get_parameters) X(proj_errno_reset)       \
                            X(proj_get_ellipsoid) X(proj_get_id_auth_name) X(proj_get_id_code)     \
                                X(proj_get_name) X(proj_get_prime_meridian) X(proj_get_source_crs) \
                                    X(proj_get_type) X(proj_get_units_from_database)               \
                                        X(proj_is_crs) X(proj_log_level)                           \
                                            X(proj_prime_meridian_get_parameters)                  \
                                                X(proj_string_list_destroy) X(proj_trans)          \
                                                    X(proj_trans_generic)                          \
                                                        X(proj_unit_list_destroy)                  \
                                                            X(proj_uom_get_info_from_database)

/** PROJ's functions, resolved from libproj; all null and error set when it cannot be loaded. */
struct ProjApi {
#define PCVR_PROJ_MEMBER(name) decltype(&::name) name = nullptr;
    PCVR_PROJ_FUNCTIONS(PCVR_PROJ_MEMBER)
#undef PCVR_PROJ_MEMBER
    std::string error;  ///< why libproj could not be loaded; empty when it was
};

/** The API, loading libproj on the first call (thread-safe). */
const ProjApi& proj();

struct PjDelete {
    void operator()(PJ* p) const { proj().proj_destroy(p); }
};
/** A PROJ object, destroyed with its owner; use it only on the context that made it. */
using PjPtr = std::unique_ptr<PJ, PjDelete>;

struct ContextDelete {
    void operator()(PJ_CONTEXT* c) const { proj().proj_context_destroy(c); }
};
/** A PROJ context of one thread, with PROJ's own logging off (its errors are read through
 *  lastError instead, so nothing reaches stderr unasked). Null when libproj is not loaded. */
using ContextPtr = std::unique_ptr<PJ_CONTEXT, ContextDelete>;
ContextPtr newContext();

/** This thread's context for parsing (PROJ contexts are not thread-safe; each thread has one,
 *  made on first use). Null when libproj is not loaded. */
PJ_CONTEXT* threadContext();

/** The message of ctx's last error ("unknown error" when PROJ gave none). */
std::string lastError(PJ_CONTEXT* ctx);

}  // namespace pcvr::geo::detail
