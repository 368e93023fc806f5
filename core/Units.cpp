#include "core/Units.h"

#include <cctype>
#include <string>

namespace pcvr {

Result<std::uint64_t> parseMemorySize(std::string_view text, std::string_view option) {
    const std::string s(text);
    const auto bad = [&] {
        return badInput(std::string(option), "",
                        "'" + s + "' is not a memory size (e.g. 512M, 1G)");
    };
    std::size_t i = 0;
    while (i < s.size() && (std::isdigit(static_cast<unsigned char>(s[i])) || s[i] == '.')) ++i;
    if (i == 0) return bad();
    double value = 0.0;
    try {
        std::size_t used = 0;
        value = std::stod(s.substr(0, i), &used);
        if (used != i) return bad();
    } catch (...) {
        return bad();
    }
    std::string suffix = s.substr(i);
    for (char& c : suffix) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    if (suffix.size() >= 2 && suffix.substr(suffix.size() - 2) == "IB")
        suffix.resize(suffix.size() - 2);
    else if (!suffix.empty() && suffix.back() == 'B')
        suffix.pop_back();
    double scale = 1.0;
    if (suffix == "K")
        scale = 1024.0;
    else if (suffix == "M")
        scale = 1024.0 * 1024;
    else if (suffix == "G")
        scale = 1024.0 * 1024 * 1024;
    else if (suffix == "T")
        scale = 1024.0 * 1024 * 1024 * 1024;
    else if (!suffix.empty())
        return bad();
    const double bytes = value * scale;
    if (!(bytes >= 1.0) || bytes > 1.8e19) return bad();
    return static_cast<std::uint64_t>(bytes);
}

}  // namespace pcvr
