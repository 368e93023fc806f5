#pragma once
// The pcvr command line: each command lives in its own app/Cmd*.cpp and registers itself here.

#include "cloud/source/Http.h"
#include "core/Result.h"

#include <CLI/CLI.hpp>

#include <cstdint>
#include <functional>
#include <string>

namespace pcvr::app {

/** Runs the command line; returns the process exit code (0, 1, 2 bad input, 3 missing runtime). */
int run(int argc, char** argv);

/** Prints the error as "pcvr: file: where: what" on stderr and returns its exit code. */
int reportError(const Error& error);

/** --store DIR and --store-above POINTS, for the commands that open point cloud files (view,
 *  replay): where stores of large files go, and from what size a file is built into one. */
void addStoreOptions(CLI::App& cmd, std::string& storeDir, std::uint64_t& storeAbove,
                     bool& storeAboveGiven);

/** --cache-dir DIR and --cache-size SIZE, for the commands that open URLs (info, view, replay,
 *  build): the disk cache of the ranges fetched (none without --cache-dir) and its bound. The
 *  size is checked when the command runs (httpSettings). */
struct HttpOptions {
    std::string cacheDir;
    std::string cacheSize = "1G";
    std::string caFile;  ///< --ca-file, else $PCVR_CA_FILE
};
void addHttpOptions(CLI::App& cmd, HttpOptions& options);
/** The settings the options ask for; BadInput naming --cache-size when it does not parse. */
Result<cloud::HttpSettings> httpSettings(const HttpOptions& options);

/** Each command adds a CLI11 subcommand whose callback stores its exit code in exitCode. */
void addInfoCommand(CLI::App& app, int& exitCode);
void addReplayCommand(CLI::App& app, int& exitCode);
void addDemoCommand(CLI::App& app, int& exitCode);
void addGenCommand(CLI::App& app, int& exitCode);
void addViewCommand(CLI::App& app, int& exitCode);
void addBuildCommand(CLI::App& app, int& exitCode);
void addMergeCommand(CLI::App& app, int& exitCode);
void addProfileCommand(CLI::App& app, int& exitCode);
void addPanoramaCommand(CLI::App& app, int& exitCode);
void addServeCommand(CLI::App& app, int& exitCode);

}  // namespace pcvr::app
