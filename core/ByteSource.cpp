#include "core/ByteSource.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace pcvr {

long long preadAll(int fd, void* dst, std::size_t bytes, std::uint64_t offset) {
    auto* p = static_cast<unsigned char*>(dst);
    std::size_t got = 0;
    while (got < bytes) {
        const ssize_t n = ::pread(fd, p + got, bytes - got, static_cast<off_t>(offset + got));
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) return -1;
        if (n == 0) break;
        got += static_cast<std::size_t>(n);
    }
    return static_cast<long long>(got);
}

namespace {

Error pastTheEnd(const ByteSource& s, std::uint64_t offset, std::size_t bytes) {
    return badInputAt(s.name(), offset,
                      "a read of " + std::to_string(bytes) + " bytes runs past the end (" +
                          std::to_string(s.size()) + " bytes)");
}

class FileBytes final : public ByteSource {
  public:
    FileBytes(std::string name, int fd, std::uint64_t size)
        : mName(std::move(name)), mFd(fd), mSize(size) {}
    ~FileBytes() override { ::close(mFd); }
    const std::string& name() const override { return mName; }
    std::uint64_t size() const override { return mSize; }
    Status read(std::uint64_t offset, void* dst, std::size_t bytes) const override {
        if (offset > mSize || bytes > mSize - offset) return pastTheEnd(*this, offset, bytes);
        auto* p = static_cast<unsigned char*>(dst);
        std::size_t got = 0;
        while (got < bytes) {
            const ssize_t n = ::pread(mFd, p + got, bytes - got, static_cast<off_t>(offset + got));
            if (n < 0 && errno == EINTR) continue;
            if (n < 0)
                return Error{ErrorKind::Other, mName, "byte " + std::to_string(offset + got),
                             std::strerror(errno)};
            if (n == 0)
                return badInputAt(mName, offset + got,
                                  "the file ends early (truncated meanwhile?)");
            got += static_cast<std::size_t>(n);
        }
        return Ok{};
    }

  private:
    std::string mName;
    int mFd;
    std::uint64_t mSize;
};

class MemoryBytes final : public ByteSource {
  public:
    MemoryBytes(std::string name, std::vector<unsigned char> bytes)
        : mName(std::move(name)), mBytes(std::move(bytes)) {}
    const std::string& name() const override { return mName; }
    std::uint64_t size() const override { return mBytes.size(); }
    Status read(std::uint64_t offset, void* dst, std::size_t bytes) const override {
        if (offset > mBytes.size() || bytes > mBytes.size() - offset)
            return pastTheEnd(*this, offset, bytes);
        if (bytes) std::memcpy(dst, mBytes.data() + offset, bytes);
        return Ok{};
    }

  private:
    std::string mName;
    std::vector<unsigned char> mBytes;
};

}  // namespace

Result<std::vector<unsigned char>> ByteSource::readVector(std::uint64_t offset,
                                                          std::size_t bytes) const {
    // The range is checked before the buffer exists: a damaged length must not allocate.
    if (offset > size() || bytes > size() - offset) return pastTheEnd(*this, offset, bytes);
    std::vector<unsigned char> out(bytes);
    PCVR_TRY(read(offset, out.data(), bytes));
    return out;
}

Result<std::shared_ptr<const ByteSource>> openFileBytes(const std::filesystem::path& file) {
    const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return Error{ErrorKind::BadInput, file.string(), "",
                     std::string("cannot open: ") + std::strerror(errno)};
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
        const int e = errno;
        ::close(fd);
        return Error{ErrorKind::Other, file.string(), "",
                     std::string("cannot stat: ") + std::strerror(e)};
    }
    return std::shared_ptr<const ByteSource>(
        std::make_shared<FileBytes>(file.string(), fd, static_cast<std::uint64_t>(st.st_size)));
}

std::shared_ptr<const ByteSource> memoryBytes(std::string name, std::vector<unsigned char> bytes) {
    return std::make_shared<MemoryBytes>(std::move(name), std::move(bytes));
}

ByteSourceStream::ByteSourceStream(std::shared_ptr<const ByteSource> source, std::size_t blockBytes)
    : std::istream(nullptr) {
    mBuf.start(std::move(source), blockBytes);
    rdbuf(&mBuf);
}

void ByteSourceStream::Buf::start(std::shared_ptr<const ByteSource> from, std::size_t blockBytes) {
    source = std::move(from);
    block.resize(std::max<std::size_t>(blockBytes, 1));
    setg(block.data(), block.data(), block.data());
}

ByteSourceStream::Buf::int_type ByteSourceStream::Buf::underflow() {
    if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
    const std::uint64_t at = blockAt + static_cast<std::uint64_t>(egptr() - eback());
    const std::uint64_t size = source->size();
    if (at >= size) return traits_type::eof();
    const std::size_t n =
        static_cast<std::size_t>(std::min<std::uint64_t>(block.size(), size - at));
    if (Status s = source->read(at, block.data(), n); !s) {
        error = s.error();
        return traits_type::eof();
    }
    blockAt = at;
    setg(block.data(), block.data(), block.data() + n);
    return traits_type::to_int_type(*gptr());
}

std::streamsize ByteSourceStream::Buf::xsgetn(char* s, std::streamsize n) {
    // Large reads (LAZ chunks) go straight to the source rather than through the block.
    std::streamsize done = 0;
    const std::streamsize buffered = std::min<std::streamsize>(n, egptr() - gptr());
    if (buffered > 0) std::memcpy(s, gptr(), static_cast<std::size_t>(buffered));
    gbump(static_cast<int>(buffered));
    done += buffered;
    if (done == n) return done;
    const std::uint64_t at = blockAt + static_cast<std::uint64_t>(gptr() - eback());
    const std::uint64_t size = source->size();
    const std::size_t want = static_cast<std::size_t>(
        std::min<std::uint64_t>(static_cast<std::uint64_t>(n - done), at < size ? size - at : 0));
    if (want >= block.size()) {
        if (Status st = source->read(at, s + done, want); !st) {
            error = st.error();
            return done;
        }
        blockAt = at + want;
        setg(block.data(), block.data(), block.data());
        return done + static_cast<std::streamsize>(want);
    }
    while (done < n) {
        if (traits_type::eq_int_type(underflow(), traits_type::eof())) break;
        const std::streamsize k = std::min<std::streamsize>(n - done, egptr() - gptr());
        std::memcpy(s + done, gptr(), static_cast<std::size_t>(k));
        gbump(static_cast<int>(k));
        done += k;
    }
    return done;
}

ByteSourceStream::Buf::pos_type ByteSourceStream::Buf::seekoff(off_type off,
                                                               std::ios_base::seekdir dir,
                                                               std::ios_base::openmode which) {
    const auto here = static_cast<off_type>(blockAt + static_cast<std::uint64_t>(gptr() - eback()));
    const off_type base = dir == std::ios_base::beg   ? 0
                          : dir == std::ios_base::cur ? here
                                                      : static_cast<off_type>(source->size());
    return seekpos(pos_type(base + off), which);
}

ByteSourceStream::Buf::pos_type ByteSourceStream::Buf::seekpos(pos_type pos,
                                                               std::ios_base::openmode) {
    const off_type p = off_type(pos);
    if (p < 0 || static_cast<std::uint64_t>(p) > source->size()) return pos_type(off_type(-1));
    const auto at = static_cast<std::uint64_t>(p);
    const std::uint64_t end = blockAt + static_cast<std::uint64_t>(egptr() - eback());
    if (at >= blockAt && at < end) {
        setg(eback(), eback() + (at - blockAt), egptr());
    } else {
        blockAt = at;
        setg(block.data(), block.data(), block.data());
    }
    return pos;
}

}  // namespace pcvr
