#pragma once
#include <string>

namespace pcvr::test {

/** An X display for window tests: DISPLAY when it is set, else an Xvfb this process starts once
 *  on a display it finds free (ended when the process exits), with DISPLAY set to it. False, with
 * why, when there is neither (Xvfb not installed, or it did not come up). */
bool ensureXDisplay(std::string& why);

}  // namespace pcvr::test
