#include "core/Result.h"

namespace pcvr {

std::string Error::message() const {
    std::string out;
    for (const std::string* part : {&file, &where, &what}) {
        if (part->empty()) continue;
        if (!out.empty()) out += ": ";
        out += *part;
    }
    return out;
}

int Error::exitCode() const {
    switch (kind) {
        case ErrorKind::BadInput:
            return 2;
        case ErrorKind::MissingRuntime:
            return 3;
        case ErrorKind::Other:
            return 1;
    }
    return 1;
}

Error badInputAt(const std::string& file, unsigned long long byteOffset, std::string what) {
    return Error{ErrorKind::BadInput, file, "byte " + std::to_string(byteOffset), std::move(what)};
}

Error badInputLine(const std::string& file, unsigned long long line, std::string what) {
    return Error{ErrorKind::BadInput, file, "line " + std::to_string(line), std::move(what)};
}

Error badInput(const std::string& file, std::string where, std::string what) {
    return Error{ErrorKind::BadInput, file, std::move(where), std::move(what)};
}

}  // namespace pcvr
