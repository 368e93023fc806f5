#include "tests/support/TestData.h"

#include <unistd.h>

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace pcvr::test {

std::filesystem::path sharedData(const std::string& relative) {
    return std::filesystem::path(PCVR_SHARED_DATA) / relative;
}

std::filesystem::path sourcePath(const std::string& relative) {
    return std::filesystem::path(PCVR_SOURCE_DIR) / relative;
}

std::filesystem::path scratchDir(const std::string& name) {
    // The process id keeps tests that ctest runs in parallel out of each other's folders.
    const std::filesystem::path dir =
        std::filesystem::path(PCVR_TEST_SCRATCH) / (name + "." + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

void writeFile(const std::filesystem::path& file, const std::string& bytes) {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string readFile(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

std::string readOutput(const std::filesystem::path& file) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) {
        ADD_FAILURE() << file << " was not written";
        return {};
    }
    std::string bytes = readFile(file);
    if (bytes.empty()) ADD_FAILURE() << file << " is empty";
    return bytes;
}

}  // namespace pcvr::test
