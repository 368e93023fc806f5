// Seeds for fuzz_store: LOD stores built from shared scans (make_fuzz_seeds DATA_DIR OUT_DIR),
// small enough to mutate quickly, with several nodes and with and without colour.

#include "cloud/store/StoreBuilder.h"
#include "core/Log.h"

#include <cstdio>
#include <filesystem>

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: make_fuzz_seeds DATA_DIR OUT_DIR\n");
        return 2;
    }
    pcvr::setLogLevel(pcvr::LogLevel::Error);
    const std::filesystem::path data = argv[1], out = argv[2];
    std::filesystem::create_directories(out);
    struct Seed {
        const char* input;
        const char* name;
        std::uint32_t nodePoints;
    };
    for (const Seed& s : {Seed{"las/1.2-with-color.las", "color_k64.pcvr", 64},
                          Seed{"las/1.2-with-color.las", "color_k512.pcvr", 512},
                          Seed{"ascii/pdal_autzen.pts", "pts_k64.pcvr", 64}}) {
        pcvr::cloud::BuildOptions options;
        options.nodePoints = s.nodePoints;
        options.threads = 1;
        const std::filesystem::path inputs[1] = {data / s.input};
        auto built = pcvr::cloud::buildStore(inputs, out / s.name, options);
        if (!built) {
            std::fprintf(stderr, "make_fuzz_seeds: %s\n", built.error().message().c_str());
            return 1;
        }
    }
    return 0;
}
