#pragma once
#include <string_view>

namespace pcvr::shaders {

/** The text of an embedded shader file (its name in shaders/, e.g. "points.vert"), or nullptr if no
 *  such file was embedded at build time. The text lives for the whole program. */
const char* find(std::string_view name);

}  // namespace pcvr::shaders
