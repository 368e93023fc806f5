#pragma once
// The HTTP side of a session joining a `pcvr serve` server's shared measurements
// (session::SharedMeasurements; `pcvr view --server URL`, `pcvr replay --server URL`).

#include "app/session/SharedMeasurements.h"
#include "core/Result.h"

#include <memory>
#include <string>

namespace pcvr::serve {

/** How long one request to a joined server may take (connect, each read and write), ms: a
 *  vanished server costs the sharing thread this, never a frame. */
constexpr int kJoinTimeoutMs = 2000;

/** A link to the server at url (http://HOST:PORT): GET /scene, GET /measurements with
 *  X-Pcvr-Revision (304: unchanged), POST /measurements. BadInput (file url, where "url") for a
 *  URL parseHttpUrl rejects; MissingRuntime when the HTTP module does not load. Nothing is
 *  asked of the server until the link is used. */
Result<std::shared_ptr<session::MeasurementLink>> linkToServer(const std::string& url);

}  // namespace pcvr::serve
