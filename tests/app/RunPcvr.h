#pragma once
#include <string>
#include <vector>

namespace pcvr::test {

struct RunResult {
    int exitCode = -1;
    std::string out;  ///< stdout
    std::string err;  ///< stderr
};

/** Runs the built pcvr binary with args (no shell), capturing stdout and stderr. */
RunResult runPcvr(const std::vector<std::string>& args);

}  // namespace pcvr::test
