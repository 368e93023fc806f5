#pragma once
// Expected failures as values: Result<T> holds a T or an Error that says file, place and reason.

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace pcvr {

/** What went wrong, and which exit code the command line gives for it. */
enum class ErrorKind {
    BadInput,        ///< malformed or unsupported input: exit code 2
    MissingRuntime,  ///< no GL 4.5, no OpenXR runtime, no device: exit code 3
    Other,           ///< I/O failures and everything else: exit code 1
};

/** An expected failure: `file: where: what`. `where` is a byte offset ("byte 227"), a line
 *  ("line 12"), a sample ("sample 3") or empty when the whole file is meant. */
struct Error {
    ErrorKind kind = ErrorKind::Other;
    std::string file;
    std::string where;
    std::string what;

    /** "file: where: what", leaving out empty parts. */
    std::string message() const;
    /** 2, 3 or 1 after kind. */
    int exitCode() const;
};

/** A bad-input error at a byte offset of a file. */
Error badInputAt(const std::string& file, unsigned long long byteOffset, std::string what);
/** A bad-input error at a 1-based line of a text file. */
Error badInputLine(const std::string& file, unsigned long long line, std::string what);
/** A bad-input error with a free-form place (may be empty). */
Error badInput(const std::string& file, std::string where, std::string what);

/** Either a value or an Error. Accessing the wrong alternative is a programming error (assert). */
template <typename T>
class [[nodiscard]] Result {
  public:
    Result(T value) : mState(std::move(value)) {}
    Result(Error error) : mState(std::move(error)) {}

    bool ok() const { return mState.index() == 0; }
    explicit operator bool() const { return ok(); }

    T& value() & {
        assert(ok());
        return std::get<0>(mState);
    }
    const T& value() const& {
        assert(ok());
        return std::get<0>(mState);
    }
    T&& value() && {
        assert(ok());
        return std::get<0>(std::move(mState));
    }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }

    const Error& error() const {
        assert(!ok());
        return std::get<1>(mState);
    }

  private:
    std::variant<T, Error> mState;
};

/** Result for operations that give nothing back on success. */
struct Ok {};
using Status = Result<Ok>;

}  // namespace pcvr

/** Returns the error of a failed Result expression from the enclosing function. */
#define PCVR_TRY(expr)                                           \
    do {                                                         \
        auto&& pcvrTryResult_ = (expr);                          \
        if (!pcvrTryResult_.ok()) return pcvrTryResult_.error(); \
    } while (false)
