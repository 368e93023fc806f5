#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pcvr::test {

struct RunResult {
    int exitCode = -1;
    std::string out;  ///< stdout
    std::string err;  ///< stderr
};

/** Runs the built pcvr binary with args (no shell), capturing stdout and stderr; with
 *  stdinClosed, its standard input is closed (as `pcvr ... <&-` would start it). */
RunResult runPcvr(const std::vector<std::string>& args, bool stdinClosed = false);

/** Writes dir/name: a scene with one cloud, standing on the south edge of the Autzen data
 *  (637200, 848900, 420) looking north, 3 px squares without effects; `budget` (if not null) as
 *  its "budget". */
std::filesystem::path writeAutzenScene(const std::filesystem::path& dir, const std::string& name,
                                       const std::filesystem::path& cloud,
                                       const nlohmann::json& budget = nullptr);

/** Writes dir/trace.json: 30 ms of a head stepping 0.3 m right and 0.5 m forward (3 frames at
 *  90 Hz). */
std::filesystem::path writeShortTrace(const std::filesystem::path& dir);

}  // namespace pcvr::test
