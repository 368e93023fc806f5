#pragma once
// What the libFuzzer harnesses share: the input as a file (the readers open paths), a bounded
// read of every point, and quiet logs (a warning per input would drown the fuzzer's own output).

#include "cloud/io/Reader.h"
#include "cloud/store/LodSource.h"
#include "core/Log.h"

#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace pcvr::fuzz {

/** This process's scratch folder (in /dev/shm where there is one), removed at exit. */
inline const std::filesystem::path& scratchDir() {
    static const std::filesystem::path dir = [] {
        const std::filesystem::path base = std::filesystem::exists("/dev/shm")
                                               ? std::filesystem::path("/dev/shm")
                                               : std::filesystem::temp_directory_path();
        auto d = base / ("pcvr-fuzz-" + std::to_string(::getpid()));
        std::filesystem::create_directories(d);
        std::atexit([] {
            std::error_code ec;
            std::filesystem::remove_all(scratchDir(), ec);
        });
        return d;
    }();
    return dir;
}

/** Writes the input to scratchDir()/input<ext> (the same file every call) and returns its path. */
inline std::filesystem::path inputFile(const std::uint8_t* data, std::size_t size,
                                       const std::string& ext) {
    const auto path = scratchDir() / ("input" + ext);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    return path;
}

/** Opens file and reads its points, at most maxPoints (a header may declare billions), in
 *  chunks of a size the input chooses. Errors end the read: they are what bad input gives. */
inline void readPoints(const std::filesystem::path& file, std::size_t chunk = 4096,
                       std::size_t maxPoints = std::size_t{1} << 20) {
    auto reader = cloud::openReader(file);
    if (!reader) return;
    cloud::PointChunk points;
    std::size_t total = 0;
    while (total < maxPoints) {
        auto n = (*reader)->read(points, chunk);
        if (!n || *n == 0) break;
        if (points.size() != *n) std::abort();  // the contract: size() is what read() says
        total += *n;
    }
}

/** Reads the nodes of a source opened in place (at most 256), checking the table's own rules:
 *  breadth first, at most two children, after their parent; a node read has its points. */
inline void readNodes(const cloud::LodSource& source) {
    const auto nodes = source.nodes();
    for (std::uint32_t i = 0; i < std::min<std::size_t>(nodes.size(), 256); ++i) {
        const auto& n = nodes[i];
        if (n.childCount > 2 || (n.childCount > 0 && n.firstChild <= static_cast<std::int32_t>(i)))
            std::abort();
        auto node = source.readNode(i);
        if (node && node->size() != n.points) std::abort();
    }
}

/** Called once by libFuzzer before the first input. */
inline void quiet() {
    setLogLevel(LogLevel::Quiet);
}

}  // namespace pcvr::fuzz
