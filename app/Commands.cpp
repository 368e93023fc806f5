#include "app/Commands.h"

#include "core/Log.h"

#include <iostream>

namespace pcvr::app {

int reportError(const Error& error) {
    std::cerr << "pcvr: " << error.message() << "\n";
    return error.exitCode();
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
