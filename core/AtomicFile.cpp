#include "core/AtomicFile.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <streambuf>
#include <string>
#include <vector>

namespace pcvr {

namespace {

Error ioError(const std::filesystem::path& file, const std::string& what, int err) {
    return Error{ErrorKind::Other, file.string(), "", what + ": " + std::strerror(err)};
}

/** All of bytes at the descriptor's offset; errno of the failure, or 0. */
int writeAll(int fd, const char* data, std::size_t bytes) {
    while (bytes > 0) {
        const ssize_t w = ::write(fd, data, bytes);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return w < 0 ? errno : EIO;
        data += w;
        bytes -= static_cast<std::size_t>(w);
    }
    return 0;
}

bool sameFile(const struct stat& a, const struct stat& b) {
    return a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

/** A stream buffer over a descriptor; large writes bypass the buffer. Remembers the first
 *  error. */
class FdBuffer : public std::streambuf {
  public:
    static constexpr std::size_t kBytes = std::size_t{64} << 10;

    explicit FdBuffer(int fd) : mFd(fd), mBuffer(kBytes) {
        setp(mBuffer.data(), mBuffer.data() + mBuffer.size());
    }
    int error() const { return mError; }
    /** Writes out what is buffered; errno of a failure (now or before), or 0. */
    int drain() {
        if (mError == 0 && pptr() != pbase()) mError = writeAll(mFd, pbase(), pptr() - pbase());
        setp(mBuffer.data(), mBuffer.data() + mBuffer.size());
        return mError;
    }

  protected:
    int_type overflow(int_type c) override {
        if (drain() != 0) return traits_type::eof();
        if (!traits_type::eq_int_type(c, traits_type::eof())) {
            *pptr() = traits_type::to_char_type(c);
            pbump(1);
        }
        return traits_type::not_eof(c);
    }
    std::streamsize xsputn(const char* s, std::streamsize n) override {
        const auto bytes = static_cast<std::size_t>(n);
        if (bytes > static_cast<std::size_t>(epptr() - pptr())) {
            if (drain() != 0) return 0;
            if (bytes >= mBuffer.size()) {
                mError = writeAll(mFd, s, bytes);
                return mError == 0 ? n : 0;
            }
        }
        std::memcpy(pptr(), s, bytes);
        pbump(static_cast<int>(bytes));
        return n;
    }
    int sync() override { return drain() == 0 ? 0 : -1; }

  private:
    int mFd;
    int mError = 0;
    std::vector<char> mBuffer;
};

/** Opens and locks the partial file. The name is fixed, with no process id in it: the trace
 *  recorder documents FILE.partial as where an interrupted recording is found, and a crashed
 *  write leaves one stale file that the next write reuses instead of one more per process. An
 *  exclusive lock keeps concurrent writers (processes or threads) from writing into one file
 *  and renaming a mix into place: the second gets an error. The lock is checked to be on the
 *  file that still has the name, as a writer that held it may just have renamed or removed it. */
Result<int> openLocked(const std::filesystem::path& partial) {
    for (int attempt = 0; attempt < 16; ++attempt) {
        const int fd = ::open(partial.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
        if (fd < 0) return ioError(partial, "cannot create", errno);
        if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
            const int err = errno;
            if (err == EWOULDBLOCK || err == EINTR) {
                ::close(fd);
                return Error{ErrorKind::Other, partial.string(), "",
                             "another writer is writing this file"};
            }
            // A file system without locks (ENOLCK, EOPNOTSUPP): written unguarded, as before.
        }
        struct stat opened {};
        struct stat named {};
        if (::fstat(fd, &opened) == 0 && ::stat(partial.c_str(), &named) == 0 &&
            sameFile(opened, named)) {
            if (::ftruncate(fd, 0) != 0) {
                const int err = errno;
                ::close(fd);
                return ioError(partial, "cannot empty", err);
            }
            return fd;
        }
        ::close(fd);
    }
    return Error{ErrorKind::Other, partial.string(), "", "the file keeps being replaced"};
}

/** Syncs the folder that holds file, so that a rename in it survives a power loss. */
int syncFolder(const std::filesystem::path& file) {
    const std::filesystem::path folder = file.has_parent_path() ? file.parent_path() : ".";
    const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return errno;
    int err = ::fsync(fd) == 0 ? 0 : errno;
    ::close(fd);
    // Some file systems cannot sync a folder; they order the rename themselves.
    if (err == EINVAL) err = 0;
    return err;
}

}  // namespace

struct AtomicFile::State {
    std::filesystem::path file;
    std::filesystem::path partial;
    Uncommitted uncommitted;
    int fd;
    FdBuffer buffer;
    std::ostream out;
    bool finished = false;  ///< committed, discarded, or a commit failed

    State(std::filesystem::path f, std::filesystem::path p, Uncommitted u, int d)
        : file(std::move(f)),
          partial(std::move(p)),
          uncommitted(u),
          fd(d),
          buffer(d),
          out(&buffer) {}
    State(const State&) = delete;
    State& operator=(const State&) = delete;
    ~State() {
        if (!finished) {
            if (uncommitted == Uncommitted::Keep)
                buffer.drain();
            else
                removePartial();
        }
        closeFd();
    }
    void removePartial() {
        // Removed while still locked, so that no other writer takes a file about to vanish.
        ::unlink(partial.c_str());
    }
    void closeFd() {
        if (fd >= 0) ::close(fd);
        fd = -1;
    }
    /** Ends a failed commit: FILE.partial as Uncommitted says, the descriptor closed. */
    Error fail(Error e) {
        finished = true;
        if (uncommitted == Uncommitted::Remove) removePartial();
        closeFd();
        return e;
    }
};

AtomicFile::AtomicFile(std::unique_ptr<State> state) : mState(std::move(state)) {}
AtomicFile::AtomicFile(AtomicFile&&) noexcept = default;
AtomicFile& AtomicFile::operator=(AtomicFile&&) noexcept = default;
AtomicFile::~AtomicFile() = default;

Result<AtomicFile> AtomicFile::create(const std::filesystem::path& file, Uncommitted uncommitted) {
    std::filesystem::path partial = file;
    partial += ".partial";
    Result<int> fd = openLocked(partial);
    if (!fd) return fd.error();
    return AtomicFile(std::make_unique<State>(file, std::move(partial), uncommitted, *fd));
}

const std::filesystem::path& AtomicFile::path() const {
    return mState->file;
}

const std::filesystem::path& AtomicFile::partialPath() const {
    return mState->partial;
}

std::ostream& AtomicFile::stream() {
    return mState->out;
}

int AtomicFile::fd() const {
    return mState->fd;
}

Status AtomicFile::write(std::string_view bytes) {
    State& s = *mState;
    if (s.finished) return Error{ErrorKind::Other, s.file.string(), "", "written after commit"};
    s.out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (s.buffer.error() != 0) return ioError(s.partial, "cannot write", s.buffer.error());
    return Ok{};
}

Status AtomicFile::flush() {
    State& s = *mState;
    if (s.finished) return Error{ErrorKind::Other, s.file.string(), "", "written after commit"};
    if (s.buffer.drain() != 0) return ioError(s.partial, "cannot write", s.buffer.error());
    return Ok{};
}

Status AtomicFile::writeAt(const void* data, std::size_t bytes, std::uint64_t offset) {
    PCVR_TRY(flush());
    const State& s = *mState;
    const auto* p = static_cast<const unsigned char*>(data);
    while (bytes > 0) {
        const ssize_t w = ::pwrite(s.fd, p, bytes, static_cast<off_t>(offset));
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return ioError(s.partial, "cannot write", w < 0 ? errno : EIO);
        p += w;
        offset += static_cast<std::uint64_t>(w);
        bytes -= static_cast<std::size_t>(w);
    }
    return Ok{};
}

Status AtomicFile::commit() {
    State& s = *mState;
    if (s.finished) return Error{ErrorKind::Other, s.file.string(), "", "committed twice"};
    s.out.flush();
    if (s.buffer.error() != 0 || !s.out)
        return s.fail(
            ioError(s.partial, "cannot write", s.buffer.error() ? s.buffer.error() : EIO));
    // A library handed partialPath() may have replaced the file rather than written into it:
    // then the file under the name is the one to sync.
    int syncFd = s.fd;
    struct stat opened {};
    struct stat named {};
    if (::stat(s.partial.c_str(), &named) != 0)
        return s.fail(ioError(s.partial, "cannot find the written file", errno));
    if (::fstat(s.fd, &opened) == 0 && !sameFile(opened, named))
        syncFd = ::open(s.partial.c_str(), O_RDONLY | O_CLOEXEC);
    const int syncErr = syncFd >= 0 && ::fsync(syncFd) == 0 ? 0 : errno;
    if (syncFd != s.fd && syncFd >= 0) ::close(syncFd);
    if (syncErr != 0) return s.fail(ioError(s.partial, "cannot sync", syncErr));
    if (::rename(s.partial.c_str(), s.file.c_str()) != 0)
        return s.fail(ioError(
            s.file, "cannot rename " + s.partial.filename().string() + " into place", errno));
    s.finished = true;
    s.closeFd();
    if (const int err = syncFolder(s.file); err != 0)
        return ioError(s.file, "written, but its folder cannot be synced", err);
    return Ok{};
}

void AtomicFile::discard() {
    State& s = *mState;
    if (s.finished) return;
    s.finished = true;
    s.removePartial();
    s.closeFd();
}

}  // namespace pcvr
