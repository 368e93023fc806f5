#include "core/Module.h"

#include <dlfcn.h>
#include <unistd.h>

#include <filesystem>
#include <vector>

namespace pcvr {

void* openLibrary(const std::vector<std::string>& candidates, int flags, std::string& tried) {
    for (const std::string& c : candidates) {
        if (void* lib = ::dlopen(c.c_str(), flags | RTLD_LOCAL)) return lib;
        const char* why = ::dlerror();
        tried += c + ": " + (why ? why : "cannot load") + "; ";
    }
    return nullptr;
}

void* openModule(const std::string& fileName, const std::string& buildPath, std::string& error) {
    std::vector<std::string> candidates;
    char exe[4096];
    const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof(exe) - 1);
    if (n > 0) {
        const std::filesystem::path dir = std::filesystem::path(std::string(exe, n)).parent_path();
        candidates.push_back((dir / fileName).string());
        candidates.push_back((dir.parent_path() / fileName).string());
    }
    candidates.push_back(buildPath);
    std::erase_if(candidates, [](const std::string& c) { return !std::filesystem::exists(c); });
    std::string tried;
    if (void* lib = openLibrary(candidates, RTLD_NOW, tried)) return lib;
    error =
        "cannot load the module " + fileName + " (" + (tried.empty() ? "not found" : tried) + ")";
    return nullptr;
}

}  // namespace pcvr
