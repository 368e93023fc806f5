#include "app/Commands.h"

#include "core/Log.h"
#include "core/Units.h"

#include <cstdlib>
#include <iostream>

namespace pcvr::app {

int reportError(const Error& error) {
    std::cerr << "pcvr: " << error.message() << "\n";
    return error.exitCode();
}

void addStoreOptions(CLI::App& cmd, std::string& storeDir, std::uint64_t& storeAbove,
                     bool& storeAboveGiven) {
    cmd.add_option("--store", storeDir,
                   "folder for the LOD stores of files too large to draw whole (default: "
                   "$XDG_CACHE_HOME/pcvr/stores); built once, reused while the file is unchanged");
    cmd.add_option_function<std::uint64_t>(
           "--store-above",
           [&storeAbove, &storeAboveGiven](const std::uint64_t& n) {
               storeAbove = n;
               storeAboveGiven = true;
           },
           "files of more points than this are built into a LOD store (default 4000000)")
        ->check(CLI::NonNegativeNumber);
}

void addHttpOptions(CLI::App& cmd, HttpOptions& options) {
    cmd.add_option("--cache-dir", options.cacheDir,
                   "folder of a disk cache of the byte ranges fetched from http(s) URLs (none "
                   "without it)");
    cmd.add_option("--cache-size", options.cacheSize,
                   "bound on that cache (default 1G; 512M, 2GiB, plain bytes); the least recently "
                   "used ranges go first");
    cmd.add_option("--ca-file", options.caFile,
                   "PEM file of the certificate authorities https:// servers are checked against "
                   "instead of the system's (default: $PCVR_CA_FILE if set)");
}

Result<cloud::HttpSettings> httpSettings(const HttpOptions& options) {
    cloud::HttpSettings s;
    s.cacheDir = options.cacheDir;
    auto size = parseMemorySize(options.cacheSize, "--cache-size");
    if (!size) return size.error();
    s.cacheBytes = *size;
    s.caFile = options.caFile;
    if (const char* env = std::getenv("PCVR_CA_FILE"); s.caFile.empty() && env && *env)
        s.caFile = env;
    return s;
}

int run(int argc, char** argv) {
    CLI::App app{"pcvr: immersive VR viewer for massive point clouds"};
    app.require_subcommand(1);
    bool quiet = false;
    bool verbose = false;
    app.add_flag("--quiet", quiet, "only print errors");
    app.add_flag("--verbose", verbose, "print debug messages");
    int exitCode = 0;
    addInfoCommand(app, exitCode);
    addReplayCommand(app, exitCode);
    addDemoCommand(app, exitCode);
    addGenCommand(app, exitCode);
    addViewCommand(app, exitCode);
    addBuildCommand(app, exitCode);
    addMergeCommand(app, exitCode);
    addProfileCommand(app, exitCode);
    addPanoramaCommand(app, exitCode);
    addServeCommand(app, exitCode);
    app.parse_complete_callback([&] {
        if (quiet) setLogLevel(LogLevel::Error);
        if (verbose) setLogLevel(LogLevel::Debug);
    });
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        // Usage mistakes are bad input (2); --help and --version are success.
        return code == 0 ? 0 : 2;
    } catch (const std::exception& e) {
        // A bug, not an expected failure: said as one, with exit code 1 rather than an abort.
        std::cerr << "pcvr: internal error: " << e.what() << "\n";
        return 1;
    }
    return exitCode;
}

}  // namespace pcvr::app
