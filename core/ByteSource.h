#pragma once
// Random access to the bytes of a file, a buffer or a remote resource: what the readers of LOD
// sources (stores, COPC, EPT tiles) read through, so that one reader serves local files and URLs.

#include "core/Result.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <istream>
#include <memory>
#include <optional>
#include <streambuf>
#include <string>
#include <vector>

namespace pcvr {

/** A fixed sequence of bytes read at offsets. Implementations are thread-safe: any thread may
 *  read at any time. */
class ByteSource {
  public:
    virtual ~ByteSource() = default;
    /** The path or URL, as errors name it. */
    virtual const std::string& name() const = 0;
    /** Bytes in all. */
    virtual std::uint64_t size() const = 0;
    /** Exactly bytes bytes from offset into dst, or an error: BadInput `name: byte N: ...` for
     *  a range past the end, Other for a failed read (a remote source: after its retries, naming
     *  the URL and the byte range). */
    virtual Status read(std::uint64_t offset, void* dst, std::size_t bytes) const = 0;
    /** Bytes [offset, offset + bytes) as a vector (read()'s errors). */
    Result<std::vector<unsigned char>> readVector(std::uint64_t offset, std::size_t bytes) const;
};

/** pread until bytes bytes of fd from offset are in dst (EINTR retried) or the file ends. Returns
 *  the bytes read (fewer at the end of the file), or -1 when a read fails (errno says why). */
long long preadAll(int fd, void* dst, std::size_t bytes, std::uint64_t offset);

/** A local file, read with pread. BadInput `file: cannot open: why` when it cannot be opened. */
Result<std::shared_ptr<const ByteSource>> openFileBytes(const std::filesystem::path& file);
/** Bytes held in memory, named name. */
std::shared_ptr<const ByteSource> memoryBytes(std::string name, std::vector<unsigned char> bytes);

/** A seekable std::istream over a ByteSource, read in blocks of blockBytes (for parsers written
 *  against streams). A failed read sets failbit; lastError() says why. Not thread-safe (one
 *  stream per thread; the source may be shared). */
class ByteSourceStream : public std::istream {
  public:
    explicit ByteSourceStream(std::shared_ptr<const ByteSource> source,
                              std::size_t blockBytes = 64 * 1024);
    const ByteSource& source() const { return *mBuf.source; }
    /** The error of the last read that failed, if any. */
    const std::optional<Error>& lastError() const { return mBuf.error; }

  private:
    struct Buf : std::streambuf {
        std::shared_ptr<const ByteSource> source;
        std::vector<char> block;
        std::uint64_t blockAt = 0;  ///< source offset of block[0]
        std::optional<Error> error;
        void start(std::shared_ptr<const ByteSource> from, std::size_t blockBytes);
        int_type underflow() override;
        pos_type seekoff(off_type off, std::ios_base::seekdir dir,
                         std::ios_base::openmode which) override;
        pos_type seekpos(pos_type pos, std::ios_base::openmode which) override;
        std::streamsize xsgetn(char* s, std::streamsize n) override;
    };
    Buf mBuf;
};

}  // namespace pcvr
