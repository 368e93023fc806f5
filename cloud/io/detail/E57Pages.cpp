#include "cloud/io/detail/E57Pages.h"

#include "core/Crc32c.h"
#include "core/Log.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <system_error>

namespace pcvr::cloud::detail::e57 {
namespace {

// Pages verified and kept per read from disk: 256 KiB, large enough that system calls vanish
// from the profile, small enough to stay in cache while the packets are decoded.
constexpr std::uint64_t kBlockPages = 256;

// The standard writes 1024; anything from 64 bytes to 1 MiB in steps of 4 is read.
constexpr std::uint64_t kMinPageSize = 64;
constexpr std::uint64_t kMaxPageSize = std::uint64_t{1} << 20;

template <typename T>
T load(const unsigned char* p) {
    T v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

std::string hex32(std::uint32_t v) {
    char b[16];
    std::snprintf(b, sizeof b, "0x%08X", v);
    return b;
}

}  // namespace

Result<PagedFile> PagedFile::open(const std::filesystem::path& file) {
    PagedFile f;
    f.mName = file.string();
    const std::string& name = f.mName;
    std::error_code ec;
    const std::uint64_t fileSize = std::filesystem::file_size(file, ec);
    if (ec) return Error{ErrorKind::BadInput, name, "", "cannot read file: " + ec.message()};
    f.mIn.open(file, std::ios::binary);
    if (!f.mIn) return Error{ErrorKind::BadInput, name, "", "cannot open file"};

    std::array<unsigned char, kFileHeaderSize> h{};
    f.mIn.read(reinterpret_cast<char*>(h.data()), h.size());
    if (static_cast<std::size_t>(f.mIn.gcount()) != h.size())
        return badInputAt(name, fileSize,
                          "file ends inside the E57 header (48 bytes needed, " +
                              std::to_string(fileSize) + " present)");
    if (std::memcmp(h.data(), "ASTM-E57", 8) != 0)
        return badInputAt(name, 0, "not an E57 file (no ASTM-E57 signature)");

    FileHeader& hd = f.mHeader;
    hd.versionMajor = load<std::uint32_t>(&h[kVersionAt]);
    hd.versionMinor = load<std::uint32_t>(&h[kVersionAt + 4]);
    hd.physicalLength = load<std::uint64_t>(&h[kLengthAt]);
    hd.xmlOffset = load<std::uint64_t>(&h[kXmlOffsetAt]);
    hd.xmlLength = load<std::uint64_t>(&h[kXmlLengthAt]);
    hd.pageSize = load<std::uint64_t>(&h[kPageSizeAt]);
    if (hd.versionMajor != 1)
        return badInputAt(name, kVersionAt,
                          "E57 version " + std::to_string(hd.versionMajor) + "." +
                              std::to_string(hd.versionMinor) + " is not supported (1.x is)");
    if (hd.pageSize < kMinPageSize || hd.pageSize > kMaxPageSize || hd.pageSize % 4 != 0)
        return badInputAt(name, kPageSizeAt,
                          "page size " + std::to_string(hd.pageSize) +
                              " is not usable (a multiple of 4 from 64 to 1048576; 1024 is usual)");
    if (hd.physicalLength > fileSize)
        return badInputAt(name, kLengthAt,
                          "header declares " + std::to_string(hd.physicalLength) +
                              " bytes, the file has " + std::to_string(fileSize) + " (truncated?)");
    if (hd.physicalLength == 0 || hd.physicalLength % hd.pageSize != 0)
        return badInputAt(name, kLengthAt,
                          "file length " + std::to_string(hd.physicalLength) +
                              " is not a whole number of " + std::to_string(hd.pageSize) +
                              "-byte pages");
    if (hd.physicalLength < fileSize)
        logWarn(name + ": " + std::to_string(fileSize - hd.physicalLength) +
                " bytes after the E57 file's declared end are ignored");
    f.mPageSize = hd.pageSize;
    f.mPayload = hd.pageSize - 4;
    f.mPages = hd.physicalLength / hd.pageSize;
    // The header lives in page 0: its checksum vouches for what was just read.
    std::array<unsigned char, kFileHeaderSize> verified{};
    PCVR_TRY(f.read(0, verified.data(), verified.size()));
    return f;
}

std::optional<std::uint64_t> PagedFile::toLogical(std::uint64_t physical) const {
    const std::uint64_t page = physical / mPageSize;
    const std::uint64_t at = physical % mPageSize;
    if (page >= mPages || at >= mPayload) return std::nullopt;
    return page * mPayload + at;
}

std::uint64_t PagedFile::toPhysical(std::uint64_t logical) const {
    return logical / mPayload * mPageSize + logical % mPayload;
}

Status PagedFile::loadBlock(std::uint64_t firstPage) {
    const std::uint64_t count = std::min(kBlockPages, mPages - firstPage);
    mRaw.resize(static_cast<std::size_t>(count * mPageSize));
    mBlock.resize(static_cast<std::size_t>(count * mPayload));
    mCount = 0;
    mIn.clear();
    mIn.seekg(static_cast<std::streamoff>(firstPage * mPageSize));
    mIn.read(reinterpret_cast<char*>(mRaw.data()), static_cast<std::streamsize>(mRaw.size()));
    if (static_cast<std::size_t>(mIn.gcount()) != mRaw.size())
        return Error{ErrorKind::Other, mName, "byte " + std::to_string(firstPage * mPageSize),
                     "read error"};
    for (std::uint64_t i = 0; i < count; ++i) {
        const unsigned char* page = mRaw.data() + i * mPageSize;
        // The checksum is stored most significant byte first, unlike every other number.
        const unsigned char* c = page + mPayload;
        const std::uint32_t stored = std::uint32_t{c[0]} << 24 | std::uint32_t{c[1]} << 16 |
                                     std::uint32_t{c[2]} << 8 | std::uint32_t{c[3]};
        const std::uint32_t actual = crc32c(page, static_cast<std::size_t>(mPayload));
        if (stored != actual) {
            const std::uint64_t index = firstPage + i;
            return badInput(mName, "page " + std::to_string(index),
                            "checksum mismatch (CRC-32C stored " + hex32(stored) + ", computed " +
                                hex32(actual) + ") in bytes " + std::to_string(index * mPageSize) +
                                "-" + std::to_string((index + 1) * mPageSize - 1) +
                                ": the file is damaged");
        }
        std::memcpy(mBlock.data() + i * mPayload, page, static_cast<std::size_t>(mPayload));
    }
    mFirst = firstPage;
    mCount = count;
    return Ok{};
}

Status PagedFile::read(std::uint64_t logical, void* dst, std::size_t bytes) {
    if (logical > logicalSize() || bytes > logicalSize() - logical)
        return badInputAt(mName, toPhysical(std::min(logical, logicalSize())),
                          std::to_string(bytes) + " bytes to read run past the end of the file (" +
                              std::to_string(mHeader.physicalLength) + " bytes)");
    auto* out = static_cast<unsigned char*>(dst);
    while (bytes > 0) {
        const std::uint64_t page = logical / mPayload;
        if (page < mFirst || page >= mFirst + mCount) PCVR_TRY(loadBlock(page));
        const std::uint64_t at = logical - mFirst * mPayload;
        const std::size_t n =
            static_cast<std::size_t>(std::min<std::uint64_t>(bytes, mCount * mPayload - at));
        std::memcpy(out, mBlock.data() + at, n);
        out += n;
        logical += n;
        bytes -= n;
    }
    return Ok{};
}

}  // namespace pcvr::cloud::detail::e57
