#pragma once
// Helpers shared by the PLY and text readers: a buffered sequential file reader that hands out
// bytes and lines with their position, field splitting and number parsing, and the clamped
// conversions of attribute values to the integer types of PointChunk.

#include "cloud/io/detail/FileCheck.h"
#include "core/Result.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace pcvr::cloud::detail {

/** Longest line the text readers accept; a longer one is bad input rather than a reason to buffer
 *  an arbitrarily large part of the file. */
inline constexpr std::size_t kMaxLineBytes = 1u << 20;

/** Reads one file front to back through a fixed buffer. Tracks the absolute byte offset of the next
 *  unread byte and the number of lines returned so far, for error messages. */
class InputFile {
  public:
    /** Opens file for reading; the error says why it cannot. */
    Status open(const std::filesystem::path& file) {
        mName = file.string();
        mFile.reset(std::fopen(mName.c_str(), "rb"));
        if (!mFile) return openError(mName);
        std::error_code ec;
        mSize = std::filesystem::file_size(file, ec);
        if (ec) return Error{ErrorKind::BadInput, mName, "", "cannot read file size"};
        mBuffer.resize(kBufferBytes);
        return Ok{};
    }

    const std::string& name() const { return mName; }
    std::uint64_t size() const { return mSize; }
    /** Absolute offset of the next unread byte. */
    std::uint64_t offset() const { return mConsumed + mBegin; }
    /** Bytes between offset() and the end of the file (as its size was at open). */
    std::uint64_t remaining() const { return mSize > offset() ? mSize - offset() : 0; }
    /** 1-based number of the line readLine() returned last; 0 before the first. */
    std::uint64_t line() const { return mLine; }

    /** Reads the next line without its "\n" or "\r\n". Returns false at the end of the file. A line
     *  longer than maxBytes is bad input. */
    Result<bool> readLine(std::string& out, std::size_t maxBytes = kMaxLineBytes) {
        out.clear();
        bool any = false;
        for (;;) {
            if (mBegin == mEnd && !refill()) break;
            any = true;
            const char* start = mBuffer.data() + mBegin;
            const char* nl = static_cast<const char*>(std::memchr(start, '\n', mEnd - mBegin));
            const std::size_t take = nl ? static_cast<std::size_t>(nl - start) : mEnd - mBegin;
            if (out.size() + take > maxBytes)
                return badInputLine(mName, mLine + 1,
                                    "line longer than " + std::to_string(maxBytes) + " bytes");
            out.append(start, take);
            mBegin += take;
            if (nl) {
                ++mBegin;
                break;
            }
        }
        if (!any) return false;
        if (!out.empty() && out.back() == '\r') out.pop_back();
        ++mLine;
        return true;
    }

    /** Makes up to n (<= buffer size) bytes available at data(); returns how many are, fewer than
     *  n only at the end of the file. */
    std::size_t fill(std::size_t n) {
        if (mEnd - mBegin >= n) return n;
        refill();
        return std::min(n, mEnd - mBegin);
    }
    const char* data() const { return mBuffer.data() + mBegin; }
    /** Drops n bytes of those fill() made available. */
    void consume(std::size_t n) { mBegin += n; }

    /** Skips n bytes; false if the file ends first. */
    bool skip(std::uint64_t n) {
        const std::uint64_t buffered = mEnd - mBegin;
        if (n <= buffered) {
            mBegin += static_cast<std::size_t>(n);
            return true;
        }
        n -= buffered;
        mConsumed += mEnd;
        mBegin = mEnd = 0;
        if (n > remaining()) return false;
        if (std::fseek(mFile.get(), static_cast<long>(offset() + n), SEEK_SET) != 0) return false;
        mConsumed += n;
        return true;
    }

    /** The largest n fill() can satisfy. */
    static constexpr std::size_t kBufferBytes = 1u << 20;

  private:
    // Moves the unread tail to the front and reads after it; false if nothing new arrived.
    bool refill() {
        if (mBegin > 0) {
            std::memmove(mBuffer.data(), mBuffer.data() + mBegin, mEnd - mBegin);
            mConsumed += mBegin;
            mEnd -= mBegin;
            mBegin = 0;
        }
        const std::size_t got =
            std::fread(mBuffer.data() + mEnd, 1, mBuffer.size() - mEnd, mFile.get());
        mEnd += got;
        return got > 0;
    }

    struct Closer {
        void operator()(std::FILE* f) const { std::fclose(f); }
    };
    std::string mName;
    std::unique_ptr<std::FILE, Closer> mFile;
    std::uint64_t mSize = 0;
    std::vector<char> mBuffer;
    std::size_t mBegin = 0;       // first unread byte in mBuffer
    std::size_t mEnd = 0;         // one past the last valid byte in mBuffer
    std::uint64_t mConsumed = 0;  // file offset of mBuffer[0]
    std::uint64_t mLine = 0;
};

inline bool isBlank(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

inline std::string_view trim(std::string_view s) {
    while (!s.empty() && isBlank(s.front())) s.remove_prefix(1);
    while (!s.empty() && isBlank(s.back())) s.remove_suffix(1);
    return s;
}

inline bool isBlankLine(std::string_view s) {
    return trim(s).empty();
}

/** Splits at runs of spaces and tabs; no empty fields. */
inline void splitWhitespace(std::string_view line, std::vector<std::string_view>& out) {
    out.clear();
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && isBlank(line[i])) ++i;
        const std::size_t start = i;
        while (i < line.size() && !isBlank(line[i])) ++i;
        if (i > start) out.push_back(line.substr(start, i - start));
    }
}

/** Splits at every delim outside double quotes; fields are trimmed and lose enclosing quotes. */
inline void splitDelimited(std::string_view line, char delim, std::vector<std::string_view>& out) {
    out.clear();
    std::size_t start = 0;
    bool quoted = false;
    for (std::size_t i = 0; i <= line.size(); ++i) {
        if (i < line.size() && line[i] == '"') quoted = !quoted;
        if (i == line.size() || (line[i] == delim && !quoted)) {
            std::string_view f = trim(line.substr(start, i - start));
            if (f.size() >= 2 && f.front() == '"' && f.back() == '"') f = f.substr(1, f.size() - 2);
            out.push_back(f);
            start = i + 1;
        }
    }
}

/** Parses the whole of s as a decimal or scientific number (a leading '+' is allowed; "nan" and
 *  "inf" parse and are left for the caller to reject). */
inline bool parseDouble(std::string_view s, double& out) {
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    if (s.empty()) return false;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && end == s.data() + s.size();
}

/** Parses the whole of s as a non-negative integer. */
inline bool parseUint(std::string_view s, std::uint64_t& out) {
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    if (s.empty()) return false;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && end == s.data() + s.size();
}

/** Rounds to the nearest integer and clamps to lo..hi; NaN gives lo. */
inline double roundClamped(double v, double lo, double hi) {
    if (!(v >= lo)) return lo;
    if (v >= hi) return hi;
    return std::round(v);
}

inline std::uint16_t toU16(double v) {
    return static_cast<std::uint16_t>(roundClamped(v, 0, 65535));
}
inline std::uint8_t toU8(double v) {
    return static_cast<std::uint8_t>(roundClamped(v, 0, 255));
}
/** A normalised 0..1 value to 0..65535, clamped. */
inline std::uint16_t unitToU16(double v) {
    return toU16(v * 65535.0);
}
/** A normalised 0..1 value to 0..255, clamped. */
inline std::uint16_t unitToU8(double v) {
    return toU8(v * 255.0);
}

inline std::string lowercase(std::string_view s) {
    std::string out(s);
    for (char& c : out)
        if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    return out;
}

/** s quoted for an error message, cut to a readable length. */
inline std::string quote(std::string_view s) {
    constexpr std::size_t kMax = 40;
    std::string out(1, '\'');
    out.append(s.substr(0, kMax));
    out.append(s.size() > kMax ? "...'" : "'");
    return out;
}

}  // namespace pcvr::cloud::detail
