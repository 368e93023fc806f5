// libFuzzer: EPT datasets opened in place (cloud::openEpt: ept.json, its hierarchy pages and its
// tiles), then every node read, at most 256. One input is the whole dataset, written to a
// scratch folder: sections of a 4-byte little-endian length and that many bytes, the first
// ept.json, the second ept-hierarchy/0-0-0-0.json, the third the root's tile (both
// ept-data/0-0-0-0.bin and .laz, whichever dataType names), each further one a line naming a
// file (a key and .json for a hierarchy page, .bin or .laz for a tile) and the file's bytes.
// Seeds: tests/fuzz/seeds/ept/ (the tests' binary dataset, tests/source/EptData.h, and a
// laszip one of a LAZ file of ../shared/data).

#include "cloud/source/Sources.h"
#include "tests/fuzz/FuzzSupport.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

namespace {

void write(const std::filesystem::path& file, const std::uint8_t* data, std::size_t size) {
    std::ofstream(file, std::ios::binary | std::ios::trunc)
        .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

/** Whether name is a file a dataset may hold: D-X-Y-Z and .json, .bin or .laz, nothing else
 *  (no folder, no way out of the scratch folder). */
bool safeName(const std::string& name) {
    const std::size_t dot = name.rfind('.');
    if (dot == std::string::npos || dot == 0 || dot > 40) return false;
    const std::string ext = name.substr(dot);
    if (ext != ".json" && ext != ".bin" && ext != ".laz") return false;
    return std::all_of(name.begin(), name.begin() + static_cast<long>(dot),
                       [](char c) { return (c >= '0' && c <= '9') || c == '-'; });
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    pcvr::fuzz::quiet();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::filesystem::path dir = pcvr::fuzz::scratchDir() / "ept";
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    std::filesystem::create_directories(dir / "ept-hierarchy");
    std::filesystem::create_directories(dir / "ept-data");
    std::size_t at = 0;
    for (int section = 0; at + 4 <= size; ++section) {
        std::uint32_t length = 0;
        std::memcpy(&length, data + at, 4);
        at += 4;
        const std::size_t n = std::min<std::size_t>(length, size - at);
        const std::uint8_t* bytes = data + at;
        at += n;
        if (section == 0) {
            write(dir / "ept.json", bytes, n);
        } else if (section == 1) {
            write(dir / "ept-hierarchy" / "0-0-0-0.json", bytes, n);
        } else if (section == 2) {
            write(dir / "ept-data" / "0-0-0-0.bin", bytes, n);
            write(dir / "ept-data" / "0-0-0-0.laz", bytes, n);
        } else {
            const auto* end = static_cast<const std::uint8_t*>(std::memchr(bytes, '\n', n));
            if (!end) continue;
            const std::string name(reinterpret_cast<const char*>(bytes),
                                   static_cast<std::size_t>(end - bytes));
            if (!safeName(name)) continue;
            const bool page = name.size() > 5 && name.compare(name.size() - 5, 5, ".json") == 0;
            const std::size_t skip = static_cast<std::size_t>(end - bytes) + 1;
            write(dir / (page ? "ept-hierarchy" : "ept-data") / name, bytes + skip, n - skip);
        }
    }
    auto source = pcvr::cloud::openEpt((dir / "ept.json").string());
    if (!source) return 0;
    pcvr::fuzz::readNodes(**source);
    return 0;
}
