// libFuzzer: controller traces, JSON (hmd::parseTrace, what --trace and sim: read) or, for input
// that does not start with '{', the script language (hmd::parseScriptText). Seeds:
// scenes/traces and tests/fuzz/seeds/trace.

#include "hmd/Script.h"
#include "hmd/Trace.h"
#include "tests/fuzz/FuzzSupport.h"

#include <string>

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    pcvr::fuzz::quiet();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    if (!text.empty() && text[0] == '{') {
        const nlohmann::json doc = nlohmann::json::parse(text, nullptr, false);
        if (!doc.is_discarded()) (void)pcvr::hmd::parseTrace(doc, "fuzz.json");
    } else {
        (void)pcvr::hmd::parseScriptText(text, "fuzz.pcvrscript", 90.0);
    }
    return 0;
}
