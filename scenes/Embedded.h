#pragma once
#include <string_view>

namespace pcvr::scenes {

/** The text of a bundled scene or trace by its path under scenes/ ("traces/demo_walk.json"), or
 *  nullptr if none was embedded at build time. The text lives for the whole program. */
const char* find(std::string_view name);

}  // namespace pcvr::scenes
