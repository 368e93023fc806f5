#pragma once
// The browser client's files (serve/web/*.html, *.js), embedded at build time.

#include <string_view>

namespace pcvr::serve::web {

/** The text of an embedded file (its name in serve/web/, e.g. "viewer.js"), or nullptr when no
 *  such file was embedded. The text lives for the whole program. */
const char* find(std::string_view name);

}  // namespace pcvr::serve::web
