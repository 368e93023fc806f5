#pragma once
// Files that never look complete before they are: written as FILE.partial beside FILE, then
// synced and renamed over FILE in one step.

#include "core/Result.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <ostream>
#include <string_view>

namespace pcvr {

/** A file written under FILE.partial in FILE's folder and moved to FILE by commit(), so FILE is
 *  either as it was or complete, after a crash or a power loss too. One writer per FILE at a
 *  time (a second gets an Error). Writes go through stream()/write(), writeAt(), fd() (write,
 *  pwrite, a shared mapping), or a library handed partialPath(). Move-only; not thread-safe,
 *  except pwrite on fd() and writeAt() at distinct offsets. */
class AtomicFile {
  public:
    /** What becomes of FILE.partial when the writer goes without commit(). */
    enum class Uncommitted {
        Remove,  ///< removed: nothing is left of an abandoned write
        Keep,    ///< kept with everything written (recoverable, e.g. a recording)
    };

    /** Creates FILE.partial (emptied when a stale one exists). Error (kind Other, file =
     *  FILE.partial) when the folder is missing or not writable, or when another AtomicFile is
     *  writing FILE now. FILE itself is not touched. */
    static Result<AtomicFile> create(const std::filesystem::path& file,
                                     Uncommitted uncommitted = Uncommitted::Remove);

    AtomicFile(AtomicFile&&) noexcept;
    AtomicFile& operator=(AtomicFile&&) noexcept;
    /** Without commit(): FILE.partial removed or kept (Uncommitted); FILE stays as it was. */
    ~AtomicFile();

    const std::filesystem::path& path() const;         ///< FILE
    const std::filesystem::path& partialPath() const;  ///< FILE.partial

    /** Buffered, appending at the descriptor's offset; a failed write makes commit() fail. */
    std::ostream& stream();
    /** Appends bytes through stream(). Error (file = FILE.partial) when the write fails. */
    Status write(std::string_view bytes);
    /** Writes bytes at a byte offset (pwrite) after flushing stream(); leaves the offset. */
    Status writeAt(const void* data, std::size_t bytes, std::uint64_t offset);
    /** Hands what stream() buffers to the file, without syncing (it outlives a crash of this
     *  process, not of the machine). */
    Status flush();
    /** The descriptor of FILE.partial, open for reading and writing; -1 after commit(). */
    int fd() const;

    /** Flushes, syncs the file, renames it to FILE, syncs the folder; once only. On an error
     *  FILE stays as it was (unless only the folder sync failed: then FILE is complete but may
     *  not survive a power loss) and FILE.partial is removed or kept as Uncommitted says. */
    Status commit();
    /** Removes FILE.partial now, whatever Uncommitted says; commit() is then an error. */
    void discard();

  private:
    struct State;
    explicit AtomicFile(std::unique_ptr<State> state);

    std::unique_ptr<State> mState;
};

}  // namespace pcvr
