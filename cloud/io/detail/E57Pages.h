#pragma once
// The paged layer of an E57 file (ASTM E2807, section 6): the file is a run of pages, each ending
// in the CRC-32C of the rest of the page. "Logical" bytes are the pages' payloads joined without
// their checksums; "physical" offsets count every byte of the file.

#include "core/Result.h"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

namespace pcvr::cloud::detail::e57 {

/** The 48-byte file header at the start of page 0 (Table 1 of the standard). */
struct FileHeader {
    std::uint32_t versionMajor = 0;
    std::uint32_t versionMinor = 0;
    std::uint64_t physicalLength = 0;  ///< bytes of the file, checksums included
    std::uint64_t xmlOffset = 0;       ///< physical offset of the XML section
    std::uint64_t xmlLength = 0;       ///< logical bytes of the XML section
    std::uint64_t pageSize = 0;        ///< 1024 in every file seen so far
};

inline constexpr std::size_t kFileHeaderSize = 48;
/** Byte offsets of the header's fields (for errors that name them). */
inline constexpr std::size_t kVersionAt = 8;
inline constexpr std::size_t kLengthAt = 16;
inline constexpr std::size_t kXmlOffsetAt = 24;
inline constexpr std::size_t kXmlLengthAt = 32;
inline constexpr std::size_t kPageSizeAt = 40;

/** Reads logical bytes of one E57 file, verifying each page's checksum before any byte of it is
 *  used. Errors: `file: page N: checksum mismatch ...` for a damaged page, `file: byte P: ...`
 *  for reads past the end. Not thread-safe. */
class PagedFile {
  public:
    /** Opens the file and checks its header (signature, version, page size, length against the
     *  file's size) and the checksum of page 0. */
    static Result<PagedFile> open(const std::filesystem::path& file);

    const FileHeader& header() const { return mHeader; }
    const std::string& name() const { return mName; }
    /** Logical bytes in the file (payloads of all its pages). */
    std::uint64_t logicalSize() const { return mPages * mPayload; }
    /** The logical offset of a physical one; nullopt when it lies in a checksum or past the end. */
    std::optional<std::uint64_t> toLogical(std::uint64_t physical) const;
    /** The physical offset of a logical one (for error messages). */
    std::uint64_t toPhysical(std::uint64_t logical) const;
    /** Copies bytes logical bytes starting at logical into dst. */
    Status read(std::uint64_t logical, void* dst, std::size_t bytes);

  private:
    PagedFile() = default;
    Status loadBlock(std::uint64_t firstPage);

    std::string mName;
    std::ifstream mIn;
    FileHeader mHeader;
    std::uint64_t mPageSize = 0;
    std::uint64_t mPayload = 0;  ///< page size less its 4-byte checksum
    std::uint64_t mPages = 0;
    // Verified payloads of pages [mFirst, mFirst + mCount).
    std::vector<unsigned char> mBlock;
    std::vector<unsigned char> mRaw;
    std::uint64_t mFirst = 0;
    std::uint64_t mCount = 0;
};

}  // namespace pcvr::cloud::detail::e57
