// The in-process half of tools/mutate_check.py (local, not CI): reads file names from stdin and,
// for each, in a forked child with a 20 s alarm, reads the file as `pcvr info` does (scanCloud)
// and, for names holding ".build.", also builds a store from it and reads every node back. Prints
// one line per file: `<status> <name>`, status one of
//   ok        read (and built) without error
//   rejected  a BadInput error whose message starts with the file's name
//   unnamed   a BadInput error that does not name the file
//   other     an error of another kind (I/O, ...), with its message
//   signal-N  the child died of signal N (14: the alarm, a hang)
//   partial   a failed build left a store or a .partial file behind
// Build (from the repository root, after building the libraries in build/):
//   g++ -std=c++20 -O2 -I. tools/mutate_harness.cpp build/libpcvr_cloud_store.a \
//       build/libpcvr_cloud_io.a build/libpcvr_core.a -lpugixml -pthread -o build/mutate_harness

#include "cloud/io/Reader.h"
#include "cloud/store/Store.h"
#include "cloud/store/StoreBuilder.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

namespace {

using namespace pcvr;

int classify(const Error& e, const std::string& file) {
    if (e.kind != ErrorKind::BadInput) {
        std::fprintf(stderr, "%s\n", e.message().c_str());
        return 3;
    }
    return e.message().rfind(file, 0) == 0 ? 2 : 4;
}

// Runs in the child: 0 ok, 2 rejected, 4 unnamed, 3 other, 5 partial store left.
int check(const std::string& file) {
    auto info = cloud::scanCloud(file);
    if (!info) return classify(info.error(), file);
    if (std::filesystem::path(file).filename().string().find(".build.") == std::string::npos)
        return 0;
    const std::filesystem::path store = file + ".pcvr";
    const std::filesystem::path inputs[1] = {file};
    cloud::BuildOptions options;
    options.maxMemoryBytes = 64u << 20;
    options.threads = 2;
    auto built = cloud::buildStore(inputs, store, options);
    if (!built) {
        std::error_code ec;
        if (std::filesystem::exists(store, ec) ||
            std::filesystem::exists(store.string() + ".partial", ec))
            return 5;
        return classify(built.error(), file);
    }
    auto opened = cloud::Store::open(store);
    if (!opened) return classify(opened.error(), store.string());
    for (std::uint32_t i = 0; i < (*opened)->nodes().size(); ++i)
        if (auto node = (*opened)->readNode(i); !node)
            return classify(node.error(), store.string());
    return 0;
}

}  // namespace

int main() {
    for (std::string file; std::getline(std::cin, file);) {
        std::fflush(stdout);
        const pid_t pid = ::fork();
        if (pid == 0) {
            ::alarm(20);
            ::_exit(check(file));
        }
        int status = 0;
        ::waitpid(pid, &status, 0);
        std::string what;
        if (WIFSIGNALED(status)) {
            what = "signal-" + std::to_string(WTERMSIG(status));
        } else {
            switch (WEXITSTATUS(status)) {
                case 0:
                    what = "ok";
                    break;
                case 2:
                    what = "rejected";
                    break;
                case 4:
                    what = "unnamed";
                    break;
                case 5:
                    what = "partial";
                    break;
                default:
                    what = "other";
                    break;
            }
        }
        std::error_code ec;
        std::filesystem::remove(file + ".pcvr", ec);
        std::printf("%s %s\n", what.c_str(), file.c_str());
    }
    return 0;
}
