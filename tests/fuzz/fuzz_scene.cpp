// libFuzzer: scene files (session::parseScene on the JSON, as loadScene reads it). Seeds: the
// bundled scenes (scenes/*.json) and tests/fuzz/seeds/scene.

#include "app/session/Scene.h"
#include "tests/fuzz/FuzzSupport.h"

#include <string>

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    pcvr::fuzz::quiet();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const nlohmann::json doc =
        nlohmann::json::parse(reinterpret_cast<const char*>(data),
                              reinterpret_cast<const char*>(data) + size, nullptr, false);
    if (!doc.is_discarded()) (void)pcvr::session::parseScene(doc, "fuzz.json", "/nonexistent");
    return 0;
}
