#pragma once
#include <cstdlib>
#include <optional>
#include <string>

namespace pcvr::test {

/** Sets (or, with value null, unsets) an environment variable for a scope and restores what was
 *  there before. Nested ones for the same name restore in reverse order. */
class ScopedEnv {
  public:
    ScopedEnv(const std::string& name, const char* value) : mName(name) {
        if (const char* old = std::getenv(name.c_str())) mOld = old;
        if (value)
            ::setenv(name.c_str(), value, 1);
        else
            ::unsetenv(name.c_str());
    }
    ~ScopedEnv() {
        if (mOld)
            ::setenv(mName.c_str(), mOld->c_str(), 1);
        else
            ::unsetenv(mName.c_str());
    }
    ScopedEnv(const ScopedEnv&) = delete;
    ScopedEnv& operator=(const ScopedEnv&) = delete;

  private:
    std::string mName;
    std::optional<std::string> mOld;
};

}  // namespace pcvr::test
