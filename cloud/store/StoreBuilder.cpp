// The store builder's driver: reads the inputs once, builds in memory when the points fit and
// otherwise partitions them on disk (docs/store.md, "Building") until each part fits.

#include "cloud/store/StoreBuilder.h"

#include "cloud/io/Transformed.h"
#include "cloud/store/detail/StoreBuild.h"
#include "cloud/store/detail/StoreFormat.h"
#include "core/AtomicFile.h"
#include "core/Log.h"

#include <fcntl.h>
#include <malloc.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

namespace pcvr::cloud {
namespace {

using namespace detail;

constexpr std::uint32_t kSlabs = 64;  // partitions per on-disk split
// A node split by reading its partition files again: the histogram's bins along the split axis
// and the block its files are read through.
constexpr std::uint32_t kRereadBins = 1u << 16;
constexpr std::size_t kRereadBlockPoints = std::size_t{1} << 14;
// What the readers hold besides the builder's buffers: a chunk of points and the builder's copy
// of it (about 3 MiB each), the LAS/LAZ readers' byte buffers and decoding threads.
constexpr std::uint64_t kReaderAllowance = 24u << 20;
// The node table in memory: the tree's shape, the nodes as decoded and as encoded.
constexpr std::uint64_t kTableBytesPerNode = 400;

std::string mebibytes(std::uint64_t bytes) {
    std::ostringstream s;
    s.setf(std::ios::fixed);
    s.precision(1);
    s << static_cast<double>(bytes) / 1048576.0 << " MiB";
    return s.str();
}

/** The resident set of this process now (0 where /proc cannot say). */
std::uint64_t residentBytes() {
    std::ifstream statm("/proc/self/statm");
    std::uint64_t size = 0, resident = 0;
    if (!(statm >> size >> resident)) return 0;
    return resident * static_cast<std::uint64_t>(::sysconf(_SC_PAGE_SIZE));
}

Error ioError(const std::filesystem::path& file, const std::string& what) {
    return Error{ErrorKind::Other, file.string(), "", what + ": " + std::strerror(errno)};
}

/** Anonymous memory for the point buffer: pages count only once written, and transparent huge
 *  pages (where the kernel offers them) cut the page faults of first touch 512-fold. */
class PointBuffer {
  public:
    bool allocate(std::size_t points) {
        release();
        mBytes = points * sizeof(BuildPoint);
        void* p =
            ::mmap(nullptr, mBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        if (p == MAP_FAILED) return false;
        ::madvise(p, mBytes, MADV_HUGEPAGE);
        mData = static_cast<BuildPoint*>(p);
        return true;
    }
    void release() {
        join();
        if (mData) ::munmap(mData, mBytes);
        mData = nullptr;
    }
    ~PointBuffer() { release(); }
    BuildPoint* get() const { return mData; }
    BuildPoint& operator[](std::size_t i) const { return mData[i]; }
    /** Faults in the pages of the first `points` records from `threads` other threads, so that
     *  the kernel's zeroing of fresh pages (on a virtual machine the first touch of its memory:
     *  most of an in-memory build's read pass) runs beside the read pass instead of inside it.
     *  The threads take turns over 32 MiB steps from the start, staying ahead of the writer
     *  together. MADV_POPULATE_WRITE never changes what a page holds, so it may run ahead of the
     *  writer; kernels without it (before 5.14) fault on first write as before. */
    void populateAhead(std::size_t points, unsigned threads) {
        join();
        const std::size_t bytes =
            std::min(points, mBytes / sizeof(BuildPoint)) * sizeof(BuildPoint);
        if (bytes < (std::size_t{64} << 20)) return;
        threads = std::max(1u, threads);
        for (unsigned t = 0; t < threads; ++t) {
            mPopulate.emplace_back([this, bytes, t, threads] {
#ifdef MADV_POPULATE_WRITE
                constexpr std::size_t kStep = std::size_t{32} << 20;
                auto* base = reinterpret_cast<unsigned char*>(mData);
                for (std::size_t at = t * kStep; at < bytes && !mStop.load();
                     at += std::size_t{threads} * kStep)
                    if (::madvise(base + at, std::min(kStep, bytes - at), MADV_POPULATE_WRITE) != 0)
                        break;
#endif
            });
        }
    }
    void join() {
        mStop = true;
        for (std::thread& t : mPopulate) t.join();
        mPopulate.clear();
        mStop = false;
    }

  private:
    BuildPoint* mData = nullptr;
    std::size_t mBytes = 0;
    std::vector<std::thread> mPopulate;
    std::atomic<bool> mStop{false};
};

/** A temporary file of BuildPoint records and what is known about them. */
struct TempFile {
    std::filesystem::path path;
    std::uint64_t count = 0;
    Box3d bounds;
};

void extend(Box3d& b, const BuildPoint& p) {
    b.extend(glm::dvec3(p.pos[0], p.pos[1], p.pos[2]));
}

/** Appends records to a temporary file through a buffer. */
class RecordWriter {
  public:
    RecordWriter(std::filesystem::path path, std::size_t bufferRecords)
        : mFile{std::move(path), 0, {}}, mCapacity(std::max<std::size_t>(bufferRecords, 64)) {}
    ~RecordWriter() {
        if (mFd >= 0) ::close(mFd);
    }
    RecordWriter(const RecordWriter&) = delete;
    RecordWriter& operator=(const RecordWriter&) = delete;

    Status append(const BuildPoint& p) {
        if (mBuffer.empty()) mBuffer.reserve(mCapacity);
        mBuffer.push_back(p);
        extend(mFile.bounds, p);
        ++mFile.count;
        if (mBuffer.size() == mCapacity) return flush();
        return Ok{};
    }
    Status append(std::span<const BuildPoint> pts) {
        PCVR_TRY(flush());
        for (const BuildPoint& p : pts) extend(mFile.bounds, p);
        mFile.count += pts.size();
        return writeBytes(pts.data(), pts.size_bytes());
    }
    Status flush() {
        if (mBuffer.empty()) return Ok{};
        PCVR_TRY(writeBytes(mBuffer.data(), mBuffer.size() * sizeof(BuildPoint)));
        mBuffer.clear();
        return Ok{};
    }
    /** Flushes, closes and gives the file's description; the buffer is released. */
    Result<TempFile> finish() {
        PCVR_TRY(flush());
        if (mFd >= 0 && ::close(mFd) != 0) {
            mFd = -1;
            return ioError(mFile.path, "cannot close temporary file");
        }
        mFd = -1;
        std::vector<BuildPoint>().swap(mBuffer);
        return mFile;
    }
    std::uint64_t count() const { return mFile.count; }

  private:
    Status writeBytes(const void* data, std::size_t bytes) {
        if (mFd < 0) {
            mFd = ::open(mFile.path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
            if (mFd < 0) return ioError(mFile.path, "cannot create temporary file");
        }
        const auto* p = static_cast<const unsigned char*>(data);
        while (bytes > 0) {
            const ssize_t w = ::write(mFd, p, bytes);
            if (w < 0 && errno == EINTR) continue;
            if (w <= 0) return ioError(mFile.path, "cannot write temporary file");
            p += w;
            bytes -= static_cast<std::size_t>(w);
        }
        return Ok{};
    }

    TempFile mFile;
    std::size_t mCapacity;
    std::vector<BuildPoint> mBuffer;
    int mFd = -1;
};

/** Reads `count` records from fd into out; false when the file ends first or cannot be read. */
bool readRecords(int fd, BuildPoint* out, std::size_t count) {
    auto* p = reinterpret_cast<unsigned char*>(out);
    const std::size_t bytes = count * sizeof(BuildPoint);
    std::size_t got = 0;
    while (got < bytes) {
        const ssize_t r = ::read(fd, p + got, bytes - got);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) return false;
        got += static_cast<std::size_t>(r);
    }
    return true;
}

/** Calls fn(span) for each block of a temporary file's records, then removes the file. */
template <typename Fn>
Status forEachBlock(const TempFile& file, std::span<BuildPoint> buffer, Fn&& fn) {
    const int fd = ::open(file.path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return ioError(file.path, "cannot open temporary file");
    std::uint64_t left = file.count;
    Status status = Ok{};
    while (left > 0 && status.ok()) {
        const std::size_t want =
            static_cast<std::size_t>(std::min<std::uint64_t>(left, buffer.size()));
        if (!readRecords(fd, buffer.data(), want)) {
            status = ioError(file.path, "temporary file is short");
            break;
        }
        status = fn(std::span<BuildPoint>(buffer.data(), want));
        left -= want;
    }
    ::close(fd);
    std::error_code ec;
    std::filesystem::remove(file.path, ec);
    return status;
}

/** The k points with the smallest keys of a stream, kept in a buffer of 2k that is trimmed back
 *  to k whenever it fills: offer() each point, then finish(). A point not kept, or dropped at
 *  a trim, is handed to `rest`. */
class SmallestKeys {
  public:
    explicit SmallestKeys(std::size_t k) : mK(k) { mKept.reserve(2 * k); }
    template <typename Rest>
    Status offer(const BuildPoint& p, Rest&& rest) {
        if (p.meta >= mThreshold) return rest(p);
        mKept.push_back(p);
        if (mKept.size() == 2 * mK) return trim(rest);
        return Ok{};
    }
    template <typename Rest>
    Status finish(Rest&& rest) {
        return trim(rest);
    }
    /** The kept points (after finish: the k smallest keys, or all if fewer came). */
    std::span<const BuildPoint> kept() const { return mKept; }
    /** The largest kept key (after finish): keys are unique, so a point is kept exactly when
     *  its key is at most this. */
    std::uint64_t largest() const { return mThreshold; }
    void release() { std::vector<BuildPoint>().swap(mKept); }

  private:
    template <typename Rest>
    Status trim(Rest&& rest) {
        if (mKept.size() > mK) {
            std::nth_element(mKept.begin(), mKept.begin() + static_cast<std::ptrdiff_t>(mK),
                             mKept.end(), keyLess);
            for (std::size_t i = mK; i < mKept.size(); ++i) PCVR_TRY(rest(mKept[i]));
            mKept.resize(mK);
        }
        mThreshold = 0;
        for (const BuildPoint& p : mKept) mThreshold = std::max(mThreshold, p.meta);
        return Ok{};
    }

    std::size_t mK;
    std::vector<BuildPoint> mKept;
    std::uint64_t mThreshold = ~std::uint64_t{0};
};

/** Calls fn(span) for each block of the files' records in order, while another thread reads the
 *  next block (the kernel's copy out of the page cache then runs beside fn); with `remove`, each
 *  file is removed once read. */
template <typename Fn>
Status forEachBlockAhead(const std::vector<TempFile>& files, std::size_t blockPoints, bool remove,
                         Fn&& fn) {
    struct Slot {
        std::vector<BuildPoint> points;
        std::size_t count = 0;
        bool full = false;
    };
    Slot slots[2];
    for (Slot& slot : slots) slot.points.resize(blockPoints);
    std::mutex mutex;
    std::condition_variable changed;
    bool stop = false, done = false;
    Status readStatus = Ok{};
    std::thread reader([&] {
        int at = 0;
        const auto finish = [&](Status status) {
            std::lock_guard lock(mutex);
            readStatus = std::move(status);
            done = true;
            changed.notify_all();
        };
        for (const TempFile& file : files) {
            const int fd = ::open(file.path.c_str(), O_RDONLY | O_CLOEXEC);
            if (fd < 0) return finish(ioError(file.path, "cannot open temporary file"));
            std::uint64_t left = file.count;
            while (left > 0) {
                Slot& slot = slots[at];
                {
                    std::unique_lock lock(mutex);
                    changed.wait(lock, [&] { return stop || !slot.full; });
                    if (stop) {
                        ::close(fd);
                        return finish(Ok{});
                    }
                }
                const auto want =
                    static_cast<std::size_t>(std::min<std::uint64_t>(left, blockPoints));
                if (!readRecords(fd, slot.points.data(), want)) {
                    ::close(fd);
                    return finish(ioError(file.path, "temporary file is short"));
                }
                {
                    std::lock_guard lock(mutex);
                    slot.count = want;
                    slot.full = true;
                    changed.notify_all();
                }
                at ^= 1;
                left -= want;
            }
            ::close(fd);
            if (remove) {
                std::error_code ec;
                std::filesystem::remove(file.path, ec);
            }
        }
        finish(Ok{});
    });
    // Blocks come in the order they were read: slots alternate on both sides.
    Status status = Ok{};
    for (int at = 0;; at ^= 1) {
        Slot& slot = slots[at];
        {
            std::unique_lock lock(mutex);
            changed.wait(lock, [&] { return slot.full || done; });
            if (!slot.full) break;
        }
        status = fn(std::span<BuildPoint>(slot.points.data(), slot.count));
        std::lock_guard lock(mutex);
        slot.full = false;
        changed.notify_all();
        if (!status.ok()) break;
    }
    {
        std::lock_guard lock(mutex);
        stop = true;
        changed.notify_all();
    }
    reader.join();
    if (!status.ok()) return status;
    return readStatus;
}

/** Reads a reader's next chunk on another thread while the caller works on the one before, so
 *  that parsing (LAS decoding, LAZ and E57 decompression) and the builder's conversion share the
 *  cores. Chunks come in the reader's order. */
class ReadAhead {
  public:
    explicit ReadAhead(PointReader& reader) : mReader(reader), mThread([this] { loop(); }) {}
    ~ReadAhead() {
        {
            std::lock_guard lock(mMutex);
            mStop = true;
        }
        mChanged.notify_all();
        mThread.join();
    }
    ReadAhead(const ReadAhead&) = delete;
    ReadAhead& operator=(const ReadAhead&) = delete;

    /** The next chunk (size 0 at the end) or the reader's error; the chunk stays valid until
     *  the next call. */
    Result<const PointChunk*> next() {
        std::unique_lock lock(mMutex);
        if (mTaken >= 0) {
            mSlots[mTaken].filled = false;  // the caller is done with it: the reader may refill
            mTaken = -1;
            mChanged.notify_all();
        }
        Slot& slot = mSlots[mNext];
        mChanged.wait(lock, [&] { return slot.filled; });
        if (!slot.status.ok()) return slot.status.error();
        mTaken = mNext;
        mNext ^= 1;
        return &slot.chunk;
    }

  private:
    struct Slot {
        PointChunk chunk;
        Status status = Ok{};
        bool filled = false;
    };
    void loop() {
        for (int at = 0;; at ^= 1) {
            Slot& slot = mSlots[at];
            {
                std::unique_lock lock(mMutex);
                mChanged.wait(lock, [&] { return mStop || !slot.filled; });
                if (mStop) return;
            }
            auto got = mReader.read(slot.chunk, kDefaultChunkPoints);
            std::unique_lock lock(mMutex);
            slot.status = got ? Status(Ok{}) : Status(got.error());
            if (!got) slot.chunk.position.clear();
            slot.filled = true;
            mChanged.notify_all();
            // After the end or an error there is nothing more to read.
            if (!got || *got == 0) {
                mChanged.wait(lock, [&] { return mStop; });
                return;
            }
        }
    }

    PointReader& mReader;
    Slot mSlots[2];
    int mNext = 0, mTaken = -1;
    bool mStop = false;
    std::mutex mMutex;
    std::condition_variable mChanged;
    std::thread mThread;
};

/** How long each phase of a build took, in wall and process CPU time (cores busy = CPU / wall:
 *  what shows a phase that leaves a core idle). */
class PhaseTimes {
  public:
    PhaseTimes() : mStart(std::chrono::steady_clock::now()), mCpuStart(processCpuSeconds()) {}
    /** Ends the phase `name` now; phases run back to back from construction. */
    void add(const char* name) {
        const double at =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - mStart).count();
        const double cpu = processCpuSeconds() - mCpuStart;
        mPhases.push_back({name, at - mLast, cpu - mLastCpu});
        mLast = at;
        mLastCpu = cpu;
    }
    const std::vector<BuildStats::Phase>& phases() const { return mPhases; }
    std::string text() const {
        std::ostringstream s;
        s.setf(std::ios::fixed);
        s.precision(2);
        for (const BuildStats::Phase& p : mPhases) {
            s << (&p == mPhases.data() ? "" : ", ") << p.name << " " << p.seconds << " s";
            if (p.seconds > 0.01) s << " (" << p.cpuSeconds / p.seconds << " cores)";
        }
        return s.str();
    }

  private:
    static double processCpuSeconds() {
        rusage u{};
        ::getrusage(RUSAGE_SELF, &u);
        const auto sec = [](const timeval& t) { return double(t.tv_sec) + t.tv_usec * 1e-6; };
        return sec(u.ru_utime) + sec(u.ru_stime);
    }
    std::chrono::steady_clock::time_point mStart;
    double mCpuStart = 0.0;
    std::vector<BuildStats::Phase> mPhases;
    double mLast = 0.0, mLastCpu = 0.0;
};

/** Removes a folder and everything in it when it goes out of scope. */
struct TempDirGuard {
    std::filesystem::path dir;
    ~TempDirGuard() {
        std::error_code ec;
        if (!dir.empty()) std::filesystem::remove_all(dir, ec);
    }
};

/** Serialises progress callbacks from the builder's threads. */
class Progress {
  public:
    explicit Progress(const BuildProgressFn& fn) : mFn(fn) {}
    void report(std::string_view phase, std::uint64_t done, std::uint64_t total) {
        if (!mFn) return;
        std::lock_guard lock(mMutex);
        mFn(BuildProgress{phase, done, total});
    }

  private:
    const BuildProgressFn& mFn;
    std::mutex mMutex;
};

class Builder {
  public:
    Builder(const BuildOptions& options, const std::filesystem::path& store,
            const BuildProgressFn& progress)
        : mOptions(options), mStore(store), mProgress(progress) {}

    Result<BuildStats> run(std::size_t inputCount, const InputOpener& open,
                           std::uint64_t expectedPoints);
    /** Names the inputs in error messages; without names they are "input 1", "input 2"... */
    void setInputNames(std::vector<std::string> names) { mInputNames = std::move(names); }

  private:
    using BlockFn = std::function<Status(std::span<BuildPoint>)>;
    Status setUpMemory(std::uint64_t expectedPoints);
    Status setUpTiling();
    /** The union of the boxes the inputs' headers state; none unless every input states one. */
    Result<std::optional<Box3d>> statedBounds() const;
    /** The chunk's points in this build's tile and layer (null: every point, no subset and
     *  no layer). */
    const std::vector<std::uint32_t>* tilePoints(const PointChunk& chunk);
    /** Only some of the input points are built: a tile or a layer. */
    bool filtered() const { return mTiling || mOptions.layer; }
    Status ensureTempDir();
    Status readInputs(std::uint64_t expectedPoints);
    Status checkExtent() const;
    std::string inputName(std::size_t input) const {
        return input < mInputNames.size() ? mInputNames[input]
                                          : "input " + std::to_string(input + 1);
    }
    Status streamInputs(bool computeKeys, const BlockFn& fn);
    /** fn(span, part) gets each block of the inputs cut into `parts` parts, on as many threads
     *  at once (a small block: one part, 0). */
    using PartFn = std::function<Status(std::span<BuildPoint>, unsigned)>;
    Status streamInputs(bool computeKeys, unsigned parts, const PartFn& fn);
    Status processDisk(std::vector<TempFile> files, std::uint32_t index);
    using Stream = std::function<Status(const BlockFn&)>;
    Result<bool> splitByRereading(std::uint32_t index, const Box3d& bounds, std::size_t capacity,
                                  const Stream& stream);
    /** The work a build of node `index`'s subtree will do, in points read or emitted, by the
     *  rules processRoot and processDisk follow (for the progress total); without `reread`, as
     *  if the node were partitioned on disk. */
    std::uint64_t plannedWork(std::uint32_t index, bool reread = true) const;
    /** Counts points read by a partition or a split, and reports the build's progress. */
    void addReadWork(std::uint64_t points);
    void reportWork();
    Status processRoot();
    /** Splits node `index` on disk in one pass over `stream`, whose blocks come in `parts`
     *  parts at once (PartFn), then builds its children. */
    Status partition(std::uint32_t index, const Box3d& bounds, unsigned parts,
                     const std::function<Status(const PartFn&)>& stream);
    /** The files' points split at `rank` in axisLess order: the first `rank` and the rest.
     *  keyShift: where the key bits that bin points of one coordinate start (see the body). */
    Result<std::pair<std::vector<TempFile>, std::vector<TempFile>>> splitAtRank(
        const std::vector<TempFile>& files, int axis, std::uint64_t rank, int keyShift = 64 - 6);
    Result<std::uint64_t> load(const std::vector<TempFile>& files);
    std::filesystem::path tempName();
    void setTileFields(StoreHeader& h) const;
    /** fn(begin, end) over [0, n) split into a part per thread (one part below 1 M points). */
    template <typename Fn>
    void forEachPart(std::size_t n, Fn&& fn) const {
        const unsigned parts = n >= (std::size_t{1} << 20) ? mThreads : 1u;
        std::vector<std::thread> workers;
        for (unsigned t = 1; t < parts; ++t)
            workers.emplace_back([&, t] { fn(n * t / parts, n * (t + 1) / parts); });
        fn(0, n / parts);
        for (std::thread& w : workers) w.join();
    }
    Result<BuildStats> writeEmptyTile();

    const BuildOptions& mOptions;
    std::filesystem::path mStore;
    Progress mProgress;

    std::uint64_t mBudget = 0;      // the builder's own buffers
    std::uint64_t mOverhead = 0;    // what the rest of the process takes of the bound
    std::size_t mCapacity = 0;      // points in memory beside the priority grid and slab buffers
    std::size_t mLoadCapacity = 0;  // points in memory once those are gone (after the root)
    std::size_t mSlabBufferRecords = 0;
    std::size_t mGridCells = 0;
    unsigned mThreads = 1;
    PointBuffer mBuffer;
    std::size_t mBuffered = 0;

    std::size_t mInputCount = 0;
    const InputOpener* mOpen = nullptr;
    std::vector<std::string> mInputNames;
    bool mOverflow = false;  // the points do not fit in memory: out of core

    std::filesystem::path mTempDir;
    TempDirGuard mTempGuard;
    std::uint64_t mTempCounter = 0;

    std::uint64_t mPoints = 0;       // points of this build (its tile's, for a subset)
    std::uint64_t mInputPoints = 0;  // points of the inputs
    std::optional<Tiling> mTiling;   // subset builds
    std::vector<std::uint32_t> mKeep;
    Box3d mBounds;
    std::uint32_t mAttributes = kStoreAttributes;
    int mColorDepth = 0;
    bool mCrs = false;
    std::vector<std::optional<LinearUnits>> mInputUnits;  // per input, for the header
    RangeAccumulator mRanges;                             // of every input point

    std::unique_ptr<PriorityGrid> mGrid;
    std::vector<ShapeNode> mShape;
    std::unique_ptr<NodeSink> mSink;
    std::uint32_t mDiskLevels = 0;
    PhaseTimes* mTimes = nullptr;  // run()'s, so that the root's partition on disk is a phase
    bool mRootPartitioned = false;
    std::uint32_t mRereadSplits = 0;
    std::uint32_t mInputPasses = 0;
    std::atomic<std::uint64_t> mReadWork{0};
    std::atomic<std::uint64_t> mLastReport{0};
    std::atomic<std::uint64_t> mPlannedWork{0};
};

std::filesystem::path Builder::tempName() {
    return mTempDir / ("part-" + std::to_string(mTempCounter++) + ".bin");
}

Status Builder::setUpMemory(std::uint64_t expectedPoints) {
    const std::uint32_t k = mOptions.nodePoints;
    mThreads =
        mOptions.threads ? mOptions.threads : std::max(1u, std::thread::hardware_concurrency());
    const std::uint64_t bound =
        mOptions.maxMemoryBytes ? mOptions.maxMemoryBytes : defaultBuildMemory();
    if (!mOptions.maxMemoryBytes)
        logInfo("build: memory bound " + mebibytes(bound) +
                " (a quarter of the physical memory; --max-memory to choose)");
    // The bound is on the whole process: what it holds already (the program, its libraries,
    // whatever ran before), the readers' buffers and the node table come off the top.
    const std::uint64_t nodes = expectedPoints / k + 1;
    mOverhead = residentBytes() + kReaderAllowance + nodes * kTableBytesPerNode;
    mBudget = bound > mOverhead ? bound - mOverhead : 0;
    // The budget is shared out: up to 1/16 (at most 16 MiB) for the priority grid, up to 1/16
    // (at most 20 MiB) for the write buffers of an on-disk split, the K-sized sample buffers and
    // per-thread payload buffers, and the rest for the points held in memory at once.
    mGridCells =
        mOptions.priorityCells
            ? mOptions.priorityCells
            : static_cast<std::size_t>(std::clamp<std::uint64_t>(mBudget / 16 / 4, 4096, 1u << 22));
    mSlabBufferRecords = static_cast<std::size_t>(
        std::clamp<std::uint64_t>(mBudget / 16 / kSlabs / sizeof(BuildPoint), 256, 8192));
    // What every in-memory build needs beside its points: the sample buffers (2K per thread of
    // a root partition, and K more), per-thread node order and payload buffers, a split's
    // histogram and read block.
    const std::uint64_t perBuild = (std::uint64_t{2} * mThreads + 1) * k * sizeof(BuildPoint) +
                                   std::uint64_t{mThreads} * k * 32 + (8u << 20) +
                                   2 * kRereadBlockPoints * sizeof(BuildPoint) + kRereadBins * 8;
    const std::uint64_t fixed =
        mGridCells * 4 + kSlabs * mSlabBufferRecords * sizeof(BuildPoint) + perBuild;
    const std::uint64_t floorPoints = std::uint64_t{4} * k;
    if (mBudget < fixed + floorPoints * sizeof(BuildPoint)) {
        const std::uint64_t raised = fixed + floorPoints * sizeof(BuildPoint);
        logWarn("build: a memory bound of " + mebibytes(bound) + " leaves " + mebibytes(mBudget) +
                " after the " + mebibytes(mOverhead) +
                " the process holds and its readers need, below the floor for " +
                std::to_string(k) + " points per node; using " + mebibytes(raised) +
                " (the bound will not hold)");
        mBudget = raised;
    }
    mCapacity = static_cast<std::size_t>((mBudget - fixed) / sizeof(BuildPoint));
    // Out of core, the grid is needed only until the root is partitioned, and slab buffers only
    // while a partition runs: the subtrees built in memory after that get their share too.
    mLoadCapacity = static_cast<std::size_t>((mBudget - perBuild) / sizeof(BuildPoint));
    if (!mBuffer.allocate(mLoadCapacity))
        return Error{ErrorKind::Other, mStore.string(), "", "out of memory"};
    return Ok{};
}

/** Whether a priority grid over the box the headers state serves the points as well as one over
 *  their own box: the points lie inside it (give or take 1 % of its size; the grid clamps them)
 *  and fill at least half of it along every axis, so its cells are not much coarser. */
bool gridBoxFits(const Box3d& stated, const Box3d& points) {
    for (int a = 0; a < 3; ++a) {
        const double extent = stated.max[a] - stated.min[a];
        const double slack = 0.01 * extent;
        if (points.min[a] < stated.min[a] - slack || points.max[a] > stated.max[a] + slack)
            return false;
        if (points.max[a] - points.min[a] < 0.5 * extent) return false;
    }
    return true;
}

Status Builder::ensureTempDir() {
    if (!mTempDir.empty()) return Ok{};
    const std::filesystem::path base =
        mOptions.tempDir.empty() ? mStore.parent_path() : mOptions.tempDir;
    mTempDir = (base.empty() ? std::filesystem::path(".") : base) /
               (mStore.filename().string() + ".parts-" + std::to_string(::getpid()));
    std::error_code ec;
    std::filesystem::create_directories(mTempDir, ec);
    if (ec)
        return Error{ErrorKind::Other, mTempDir.string(), "",
                     "cannot create temporary folder: " + ec.message()};
    mTempGuard.dir = mTempDir;
    logInfo("build: the points exceed the memory budget; partitioning on disk in " +
            mTempDir.string());
    return Ok{};
}

/** Converts a reader's chunk to build records; seq numbers the points across all inputs (so a
 *  point's priority hash is the same in a subset build as in a build of everything). keep: the
 *  indices of the chunk's points to convert, all of them when null; [begin, end): the part of
 *  them to convert (out[j] for each j of it), all when end is 0. */
Status convert(const PointChunk& chunk, const std::string& input, std::uint64_t seq,
               BuildPoint* out, const std::vector<std::uint32_t>* keep = nullptr,
               std::size_t begin = 0, std::size_t end = 0) {
    const bool rgb = chunk.has(kRgb), inten = chunk.has(kIntensity),
               cls = chunk.has(kClassification);
    const std::size_t m = end ? end : keep ? keep->size() : chunk.size();
    for (std::size_t j = begin; j < m; ++j) {
        const std::size_t i = keep ? (*keep)[j] : j;
        const glm::dvec3& pos = chunk.position[i];
        if (!std::isfinite(pos.x) || !std::isfinite(pos.y) || !std::isfinite(pos.z))
            return badInput(input, "point " + std::to_string(seq + i),
                            "coordinate is NaN or infinite");
        BuildPoint& p = out[j];
        // + 0.0 turns -0 into +0: the two compare equal, so a box would otherwise keep
        // whichever of them it met first, and the store would depend on the points' order.
        p.pos[0] = pos.x + 0.0;
        p.pos[1] = pos.y + 0.0;
        p.pos[2] = pos.z + 0.0;
        if (rgb) {
            p.rgb[0] = chunk.rgb[i].r;
            p.rgb[1] = chunk.rgb[i].g;
            p.rgb[2] = chunk.rgb[i].b;
        } else {
            p.rgb[0] = p.rgb[1] = p.rgb[2] = 0;
        }
        p.intensity = inten ? chunk.intensity[i] : 0;
        p.meta = (hash50(seq + i) << 8) | (cls ? chunk.classification[i] : 0u);
    }
    return Ok{};
}

Status Builder::setUpTiling() {
    if (!mOptions.subset) return Ok{};
    const Subset subset = *mOptions.subset;
    if (subset.count < 1 || subset.count > kMaxTiles || subset.index >= subset.count)
        return badInput(mStore.string(), "",
                        "subset " + std::to_string(subset.index) + "/" +
                            std::to_string(subset.count) + " out of range");
    // Every job must derive the same tiling: from the headers' boxes when every input states
    // one (points outside them go to the edge tiles), else from one pass over every point.
    auto headers = statedBounds();
    if (!headers) return headers.error();
    const bool stated = headers->has_value();
    Box3d box = stated ? **headers : Box3d{};
    if (!stated) {
        ++mInputPasses;
        PointChunk chunk;
        for (std::size_t input = 0; input < mInputCount; ++input) {
            auto opened = (*mOpen)(input);
            if (!opened) return opened.error();
            for (;;) {
                auto got = (*opened)->read(chunk, kDefaultChunkPoints);
                if (!got) return got.error();
                if (*got == 0) break;
                for (const glm::dvec3& p : chunk.position)
                    if (std::isfinite(p.x) && std::isfinite(p.y)) box.extend(p);
            }
        }
    }
    mTiling = makeTiling(subset.count, box);
    std::ostringstream s;
    s.precision(12);
    s << "build: tile " << subset.index << " of " << subset.count << " (a " << mTiling->gridX
      << " x " << mTiling->gridY << " grid over x " << mTiling->minX << " to " << mTiling->maxX
      << ", y " << mTiling->minY << " to " << mTiling->maxY << ", from the inputs' "
      << (stated ? "headers" : "points") << ")";
    logInfo(s.str());
    return Ok{};
}

Result<std::optional<Box3d>> Builder::statedBounds() const {
    Box3d box;
    for (std::size_t input = 0; input < mInputCount; ++input) {
        auto opened = (*mOpen)(input);
        if (!opened) return opened.error();
        const std::optional<Box3d>& b = (*opened)->header().headerBounds;
        if (!b || b->empty() || !std::isfinite(b->min.x) || !std::isfinite(b->min.y) ||
            !std::isfinite(b->min.z) || !std::isfinite(b->max.x) || !std::isfinite(b->max.y) ||
            !std::isfinite(b->max.z))
            return std::optional<Box3d>{};
        box.extend(*b);
    }
    return std::optional<Box3d>(box);
}

const std::vector<std::uint32_t>* Builder::tilePoints(const PointChunk& chunk) {
    if (!filtered()) return nullptr;
    const LayerPick* layer = mOptions.layer ? &*mOptions.layer : nullptr;
    const bool cls = chunk.has(kClassification), inten = chunk.has(kIntensity);
    mKeep.clear();
    for (std::size_t i = 0; i < chunk.size(); ++i) {
        if (mTiling &&
            mTiling->tileOf(chunk.position[i].x, chunk.position[i].y) != mOptions.subset->index)
            continue;
        if (layer && layerIndexOf(layer->rules, cls ? chunk.classification[i] : -1,
                                  inten ? chunk.intensity[i] : -1) != layer->index)
            continue;
        mKeep.push_back(static_cast<std::uint32_t>(i));
    }
    return &mKeep;
}

Status Builder::readInputs(std::uint64_t expectedPoints) {
    // The inputs' declared points (all of them: a tile's share is not known before reading).
    // (Not when the build is known to run out of core: this pass then keeps no point.)
    if (!filtered() && !mOverflow)
        mBuffer.populateAhead(
            static_cast<std::size_t>(std::min<std::uint64_t>(expectedPoints, mCapacity)), mThreads);
    for (std::size_t input = 0; input < mInputCount; ++input) {
        auto opened = (*mOpen)(input);
        if (!opened) return opened.error();
        std::unique_ptr<PointReader> reader = std::move(*opened);
        const CloudHeader& h = reader->header();
        mAttributes &= h.attributes;
        mCrs = mCrs || h.crs;
        mInputUnits.push_back(h.units);
        int detected = 0;
        ReadAhead ahead(*reader);
        for (;;) {
            auto next = ahead.next();
            if (!next) return next.error();
            const PointChunk& chunk = **next;
            const std::size_t n = chunk.size();
            if (n == 0) break;
            // Colour depth and bad coordinates from every point, so that all tiles of a subset
            // build agree on the one and fail on the other.
            if (chunk.has(kRgb) && !h.declaredColorDepth)
                detected = std::max(detected, colorDepthOf(chunk));
            for (std::size_t i = 0; i < n; ++i) {
                const glm::dvec3& pos = chunk.position[i];
                if (!std::isfinite(pos.x) || !std::isfinite(pos.y) || !std::isfinite(pos.z))
                    return badInput(inputName(input), "point " + std::to_string(mInputPoints + i),
                                    "coordinate is NaN or infinite");
            }
            // Every input point, also in a tile: all tiles of a build share one range.
            mRanges.add(chunk);
            const std::vector<std::uint32_t>* keep = tilePoints(chunk);
            const std::size_t kept = keep ? keep->size() : n;
            if (!mOverflow && mBuffered + kept > mCapacity) mOverflow = true;
            // Out of core the inputs are read again later; this pass only needs the bounds, and
            // the priority grid where it is known beforehand.
            if (!mOverflow) {
                PCVR_TRY(convert(chunk, inputName(input), mInputPoints, mBuffer.get() + mBuffered,
                                 keep));
                mBuffered += kept;
            } else if (mGrid) {
                for (std::size_t i = 0; i < n; ++i)
                    mGrid->add(&chunk.position[i].x, hash50(mInputPoints + i));
            }
            if (keep) {
                for (std::uint32_t i : *keep) mBounds.extend(chunk.position[i]);
            } else {
                for (const glm::dvec3& pos : chunk.position) mBounds.extend(pos);
            }
            mPoints += kept;
            mInputPoints += n;
            mProgress.report("reading", mInputPoints, std::max(expectedPoints, mInputPoints));
        }
        if (h.attributes & kRgb)
            mColorDepth = std::max(mColorDepth, h.declaredColorDepth ? h.declaredColorDepth
                                                                     : (detected ? detected : 8));
    }
    return Ok{};
}

// Nodes keep float offsets from a double origin (the centre of their points' box); a span whose
// extent overflows a double, or is so wide that float offsets lose all meaning, or coordinates so
// large that a centre overflows, would store infinities or garbage.
Status Builder::checkExtent() const {
    const glm::dvec3 extent = mBounds.max - mBounds.min;
    const std::string file = mInputCount == 1 ? inputName(0) : mStore.string();
    for (int axis = 0; axis < 3; ++axis) {
        const double far = std::max(std::abs(mBounds.min[axis]), std::abs(mBounds.max[axis]));
        if (far > kMaxBuildCoordinateM) {
            std::ostringstream what;
            what << "coordinate "
                 << (far == std::abs(mBounds.min[axis]) ? mBounds.min[axis] : mBounds.max[axis])
                 << " along "
                 << "xyz"[axis] << " is beyond the +-" << kMaxBuildCoordinateM
                 << " m a store can hold";
            return badInput(file, "", what.str());
        }
        if (extent[axis] <= kMaxBuildExtentM) continue;
        std::ostringstream what;
        what << "the points span " << extent[axis] << " m along "
             << "xyz"[axis] << " (from " << mBounds.min[axis] << " to " << mBounds.max[axis]
             << "), more than the " << kMaxBuildExtentM << " m a store can hold";
        return badInput(file, "", what.str());
    }
    return Ok{};
}

Status Builder::streamInputs(bool computeKeys, const BlockFn& fn) {
    return streamInputs(computeKeys, 1,
                        [&](std::span<BuildPoint> pts, unsigned) { return fn(pts); });
}

Status Builder::streamInputs(bool computeKeys, unsigned parts, const PartFn& fn) {
    ++mInputPasses;
    std::vector<BuildPoint> block(kDefaultChunkPoints);
    std::uint64_t seq = 0, kept = 0;
    for (std::size_t input = 0; input < mInputCount; ++input) {
        auto opened = (*mOpen)(input);
        if (!opened) return opened.error();
        std::unique_ptr<PointReader> reader = std::move(*opened);
        ReadAhead ahead(*reader);
        for (;;) {
            auto next = ahead.next();
            if (!next) return next.error();
            const PointChunk& chunk = **next;
            const std::size_t n = chunk.size();
            if (n == 0) break;
            if (seq + n > mInputPoints) break;
            const std::vector<std::uint32_t>* keep = tilePoints(chunk);
            const std::size_t m = keep ? keep->size() : n;
            if (block.size() < m) block.resize(m);
            // Part t of the block: conversion, priority levels and fn on its own thread. The
            // first error by part is the one a single part would have met first.
            const std::string name = inputName(input);
            const auto run = [&](unsigned t, unsigned of) -> Status {
                const std::size_t b = m * t / of, e = m * (t + 1) / of;
                if (b == e) return Ok{};
                PCVR_TRY(convert(chunk, name, seq, block.data(), keep, b, e));
                if (computeKeys)
                    for (std::size_t i = b; i < e; ++i)
                        setLevel(block[i], mGrid->level(block[i].pos, hashOf(block[i])));
                return fn(std::span<BuildPoint>(block.data() + b, e - b), t);
            };
            const unsigned of = m >= 4096 ? parts : 1;
            std::vector<Status> done(of, Ok{});
            std::vector<std::thread> workers;
            for (unsigned t = 1; t < of; ++t)
                workers.emplace_back([&, t] { done[t] = run(t, of); });
            done[0] = run(0, of);
            for (std::thread& w : workers) w.join();
            for (const Status& d : done) PCVR_TRY(d);
            seq += n;
            kept += m;
        }
    }
    if (seq != mInputPoints || kept != mPoints)
        return Error{ErrorKind::Other, mStore.string(), "",
                     "the inputs changed during the build (" + std::to_string(mInputPoints) +
                         " points, then " + std::to_string(seq) + ")"};
    return Ok{};
}

Result<std::uint64_t> Builder::load(const std::vector<TempFile>& files) {
    std::uint64_t at = 0;
    for (const TempFile& f : files) {
        assert(at + f.count <= mLoadCapacity);
        const std::span<BuildPoint> dest(mBuffer.get() + at, static_cast<std::size_t>(f.count));
        std::size_t filled = 0;
        PCVR_TRY(forEachBlock(f, dest, [&](std::span<BuildPoint> block) -> Status {
            // forEachBlock reads straight into dest when it is large enough: one block.
            filled += block.size();
            return Ok{};
        }));
        assert(filled == f.count);
        at += f.count;
    }
    return at;
}

Result<std::pair<std::vector<TempFile>, std::vector<TempFile>>> Builder::splitAtRank(
    const std::vector<TempFile>& files, int axis, std::uint64_t rank, int keyShift) {
    using Parts = std::pair<std::vector<TempFile>, std::vector<TempFile>>;
    TempFile all;  // the files' count and box
    for (const TempFile& f : files) {
        all.count += f.count;
        all.bounds.extend(f.bounds);
    }
    if (rank == 0) return Parts{{}, files};
    if (rank == all.count) return Parts{files, {}};
    if (all.count <= mLoadCapacity) {
        auto n = load(files);
        if (!n) return n.error();
        BuildPoint* p = mBuffer.get();
        std::nth_element(p, p + rank, p + *n, [axis](const BuildPoint& a, const BuildPoint& b) {
            return axisLess(a, b, axis);
        });
        RecordWriter low(tempName(), 0), high(tempName(), 0);
        PCVR_TRY(low.append(std::span<const BuildPoint>(p, static_cast<std::size_t>(rank))));
        PCVR_TRY(high.append(
            std::span<const BuildPoint>(p + rank, static_cast<std::size_t>(*n - rank))));
        auto l = low.finish();
        if (!l) return l.error();
        auto h = high.finish();
        if (!h) return h.error();
        return Parts{{*l}, {*h}};
    }
    // A partition larger than memory (heavily clustered data): split it again into slabs in
    // axisLess order and recurse into the one holding the rank: over its own, narrower range
    // of the coordinate, or, when every point shares the coordinate, by the next 6 bits of the
    // key (keys are unique, so the slabs get smaller until one fits).
    static_assert(kSlabs == 64);
    const bool oneCoordinate = !(all.bounds.max[axis] > all.bounds.min[axis]);
    const AxisBinner binner(all.bounds, axis, kSlabs);
    const int shift = std::max(keyShift, 0);
    const auto slabOf = [&](const BuildPoint& p) -> std::uint32_t {
        return oneCoordinate ? static_cast<std::uint32_t>(p.meta >> shift) & (kSlabs - 1)
                             : binner(p);
    };
    const std::span<BuildPoint> block(mBuffer.get(), std::min<std::size_t>(mCapacity, 1u << 16));
    std::vector<std::unique_ptr<RecordWriter>> slabs(kSlabs);
    for (const TempFile& file : files)
        PCVR_TRY(forEachBlock(file, block, [&](std::span<BuildPoint> pts) -> Status {
            for (const BuildPoint& p : pts) {
                auto& w = slabs[slabOf(p)];
                if (!w) w = std::make_unique<RecordWriter>(tempName(), mSlabBufferRecords);
                PCVR_TRY(w->append(p));
            }
            return Ok{};
        }));
    Parts parts;
    std::uint64_t before = 0;
    for (auto& w : slabs) {
        if (!w) continue;
        auto f = w->finish();
        w.reset();
        if (!f) return f.error();
        if (before + f->count <= rank) {
            parts.first.push_back(*f);
        } else if (before >= rank) {
            parts.second.push_back(*f);
        } else {
            auto inner = splitAtRank({*f}, axis, rank - before, oneCoordinate ? shift - 6 : 64 - 6);
            if (!inner) return inner.error();
            for (TempFile& t : inner->first) parts.first.push_back(std::move(t));
            for (TempFile& t : inner->second) parts.second.push_back(std::move(t));
        }
        before += f->count;
    }
    return parts;
}

Status Builder::processDisk(std::vector<TempFile> files, std::uint32_t index) {
    Box3d bounds;
    std::uint64_t count = 0;
    for (const TempFile& f : files) {
        bounds.extend(f.bounds);
        count += f.count;
    }
    assert(count == mShape[index].subtree);
    if (count <= mLoadCapacity) {
        auto n = load(files);
        if (!n) return n.error();
        KeyHistogram keys(kKeyBuckets, 0);
        for (std::uint64_t i = 0; i < *n; ++i) ++keys[keyBucket(mBuffer[i])];
        buildInMemory(std::span<BuildPoint>(mBuffer.get(), static_cast<std::size_t>(*n)), bounds,
                      keys, index, mShape, *mSink, mThreads);
        return mSink->status();
    }
    // Up to twice what fits: each child is read out of the files in turn, and nothing is
    // written back to disk.
    if (count <= 2 * std::uint64_t{mLoadCapacity} + mShape[index].points) {
        auto done =
            splitByRereading(index, bounds, mLoadCapacity, [&](const BlockFn& fn) -> Status {
                return forEachBlockAhead(files, kRereadBlockPoints, false, fn);
            });
        if (!done) return done.error();
        if (*done) {
            for (const TempFile& f : files) {
                std::error_code ec;
                std::filesystem::remove(f.path, ec);
            }
            return Ok{};
        }
    }
    return partition(index, bounds, 1, [&](const PartFn& fn) -> Status {
        return forEachBlockAhead(files, kRereadBlockPoints, true,
                                 [&](std::span<BuildPoint> pts) { return fn(pts, 0); });
    });
}

Result<bool> Builder::splitByRereading(std::uint32_t index, const Box3d& bounds,
                                       std::size_t capacity, const Stream& stream) {
    const ShapeNode& s = mShape[index];
    const std::size_t k = s.points;
    // fn is a template parameter, not a std::function: it runs for every point of every read.
    const auto each = [&](auto&& fn) -> Status {
        return stream([&](std::span<BuildPoint> pts) -> Status {
            for (const BuildPoint& p : pts) fn(p);
            addReadWork(pts.size());
            return Ok{};
        });
    };

    // First read: the node's sample (its k smallest keys) and a histogram of the rest along
    // the split axis.
    const int axis = longestAxis(bounds);
    const AxisBinner binner(bounds, axis, kRereadBins);
    std::vector<std::uint64_t> hist(kRereadBins, 0);
    SmallestKeys sample(k);
    const auto drop = [](const BuildPoint&) -> Status { return Ok{}; };
    PCVR_TRY(each([&](const BuildPoint& p) {
        ++hist[binner(p)];
        (void)sample.offer(p, drop);
    }));
    (void)sample.finish(drop);
    assert(sample.kept().size() == k);
    for (const BuildPoint& p : sample.kept()) --hist[binner(p)];
    const std::uint64_t sampleMax = sample.largest();

    // The children: bins below the boundary bin go left, above it right, and the boundary bin
    // is split by (coordinate, key), a total order, so both reads agree on every point.
    const auto first = static_cast<std::uint32_t>(s.firstChild);
    const std::uint64_t rest = mShape[index].subtree - k;
    const std::uint64_t leftCount = s.childCount == 2 ? mShape[first].subtree : rest;
    std::uint32_t sb = 0;
    std::uint64_t below = 0;
    if (s.childCount == 2) {
        while (below + hist[sb] < leftCount) below += hist[sb++];
    } else {
        sb = kRereadBins;  // one child: every point goes "left"
        below = rest;
    }
    const std::uint64_t boundary = sb < kRereadBins ? hist[sb] : 0;
    // Each child with the whole boundary bin must fit (not so for heavily clustered data).
    if (below + boundary > capacity || rest - below > capacity) {
        // The node is partitioned on disk instead, after this read (unsigned arithmetic: the
        // sum is exact even where the difference is negative).
        mPlannedWork += mShape[index].subtree + plannedWork(index, false) - plannedWork(index);
        return false;
    }

    if (index == 0)
        logInfo(
            "build: at most twice what fits in memory: each half is read out of the inputs "
            "in turn, without temporary files");
    mSink->emit(index, sample.kept(), bounds);
    PCVR_TRY(mSink->status());
    sample.release();
    ++mRereadSplits;

    const auto before = [axis](const BuildPoint& a, const BuildPoint& b) {
        return axisLess(a, b, axis);
    };
    BuildPoint* buf = mBuffer.get();
    std::optional<BuildPoint> pivot;  // the first boundary point that goes right
    // Reads one child into the buffer and builds it.
    const auto buildChild = [&](bool left) -> Status {
        // Where each kind of point goes, and how many of them the first read counted: the
        // reads must agree (inputs read again may have changed: never write past them).
        const auto low = static_cast<std::size_t>(left ? below : rest - leftCount);
        const auto edgeEnd = static_cast<std::size_t>(left ? below + boundary : 0);
        std::size_t n = 0, edge = low;
        bool changed = false;
        PCVR_TRY(each([&](const BuildPoint& p) {
            if (p.meta <= sampleMax) return;
            const std::uint32_t b = binner(p);
            if (b == sb) {
                if (left) {
                    if (edge < edgeEnd)
                        buf[edge++] = p;
                    else
                        changed = true;
                    return;
                }
                if (!pivot || before(p, *pivot)) return;
            } else if ((b < sb) != left) {
                return;
            }
            if (n < low)
                buf[n++] = p;
            else
                changed = true;
        }));
        if (changed || n != low || edge != (left ? edgeEnd : low))
            return Error{ErrorKind::Other, mStore.string(), "",
                         "the points changed between two reads during the build"};
        if (left && boundary > 0) {
            const std::size_t take = static_cast<std::size_t>(leftCount - below);
            std::nth_element(buf + below, buf + take + below, buf + edge, before);
            if (take < boundary) pivot = buf[below + take];
            n = static_cast<std::size_t>(leftCount);
        }
        Box3d childBounds;
        KeyHistogram keys(kKeyBuckets, 0);
        for (std::size_t i = 0; i < n; ++i) {
            extend(childBounds, buf[i]);
            ++keys[keyBucket(buf[i])];
        }
        buildInMemory(std::span<BuildPoint>(buf, n), childBounds, keys, left ? first : first + 1,
                      mShape, *mSink, mThreads);
        return mSink->status();
    };
    PCVR_TRY(buildChild(true));
    if (s.childCount == 2) PCVR_TRY(buildChild(false));
    return true;
}

std::uint64_t Builder::plannedWork(std::uint32_t index, bool reread) const {
    const ShapeNode& s = mShape[index];
    const std::uint64_t count = s.subtree;
    if (index != 0 && count <= mLoadCapacity) return count;
    const std::uint64_t capacity = index == 0 ? mCapacity : mLoadCapacity;
    if (reread && count <= 2 * capacity + s.points)
        return (s.childCount == 2 ? 3 : 2) * count + count;
    std::uint64_t work = count + s.points;
    for (std::uint32_t c = 0; c < s.childCount; ++c)
        work += plannedWork(static_cast<std::uint32_t>(s.firstChild) + c);
    return work;
}

void Builder::addReadWork(std::uint64_t points) {
    mReadWork.fetch_add(points);
    reportWork();
}

void Builder::reportWork() {
    // Points come from several threads: claim each report step with one atomic exchange.
    const std::uint64_t done = mReadWork.load() + mSink->emitted();
    const std::uint64_t total = mPlannedWork.load();
    const std::uint64_t step = done >> 20;
    if (step == mLastReport.exchange(step) && done != total) return;
    mProgress.report("building", done, total);
}

Status Builder::processRoot() {
    // Up to twice what fits: each child is read out of the inputs in turn, and nothing goes to
    // temporary files at all.
    if (mPoints <= 2 * std::uint64_t{mCapacity} + mShape[0].points) {
        auto done = splitByRereading(0, mBounds, mCapacity, [&](const BlockFn& fn) -> Status {
            return streamInputs(true, fn);
        });
        if (!done) return done.error();
        if (*done) return Ok{};
    }
    return partition(0, mBounds, mThreads, [&](const PartFn& fn) -> Status {
        const Status streamed = streamInputs(true, mThreads, fn);
        // Every point's key is known now: the grid's memory goes to the subtrees.
        mGrid.reset();
        return streamed;
    });
}

Status Builder::partition(std::uint32_t index, const Box3d& bounds, unsigned parts,
                          const std::function<Status(const PartFn&)>& stream) {
    PCVR_TRY(ensureTempDir());
    const ShapeNode& s = mShape[index];
    mDiskLevels = std::max(mDiskLevels, s.depth + 1);

    // One streaming pass: the node's sample (its k smallest keys) is kept in memory, every
    // other point goes to one of kSlabs files by its position along the longest axis. Each part
    // of the stream (a thread) keeps its own sample and slab files; the samples are merged at
    // the end, and a slab is then the union of its parts' files (which of them holds a point
    // does not matter: every split orders points by axisLess).
    const std::size_t k = s.points;
    const int axis = longestAxis(bounds);
    const AxisBinner binner(bounds, axis, kSlabs);
    const std::size_t bufferRecords = mSlabBufferRecords / parts;
    std::vector<std::vector<std::unique_ptr<RecordWriter>>> slabs(parts);
    std::vector<SmallestKeys> samples;
    for (unsigned t = 0; t < parts; ++t) {
        slabs[t].resize(kSlabs);
        samples.emplace_back(k);
    }
    // tempName() is not thread-safe: the parts' files are named before the pass.
    std::vector<std::vector<std::filesystem::path>> names(parts);
    for (auto& part : names)
        for (std::uint32_t b = 0; b < kSlabs; ++b) part.push_back(tempName());
    const auto toSlab = [&](unsigned t) {
        return [&, t](const BuildPoint& p) -> Status {
            const std::uint32_t b = binner(p);
            auto& w = slabs[t][b];
            if (!w) w = std::make_unique<RecordWriter>(names[t][b], bufferRecords);
            return w->append(p);
        };
    };
    PCVR_TRY(stream([&](std::span<BuildPoint> pts, unsigned t) -> Status {
        const auto rest = toSlab(t);
        for (const BuildPoint& p : pts) PCVR_TRY(samples[t].offer(p, rest));
        addReadWork(pts.size());
        return Ok{};
    }));
    const auto rest = toSlab(0);
    for (unsigned t = 1; t < parts; ++t) {
        PCVR_TRY(samples[t].finish(toSlab(t)));
        for (const BuildPoint& p : samples[t].kept()) PCVR_TRY(samples[0].offer(p, rest));
        samples[t].release();
    }
    SmallestKeys& sample = samples[0];
    PCVR_TRY(sample.finish(rest));
    assert(sample.kept().size() == k);
    mSink->emit(index, sample.kept(), bounds);
    PCVR_TRY(mSink->status());
    sample.release();

    // The slabs in axis order, each its parts' files.
    std::vector<std::vector<TempFile>> slabFiles;
    for (std::uint32_t b = 0; b < kSlabs; ++b) {
        std::vector<TempFile> files;
        for (unsigned t = 0; t < parts; ++t) {
            auto& w = slabs[t][b];
            if (!w) continue;
            auto f = w->finish();
            w.reset();
            if (!f) return f.error();
            files.push_back(*f);
        }
        if (!files.empty()) slabFiles.push_back(std::move(files));
    }
    slabs.clear();
    // Hand the slab buffers (and the grid, after the root) back to the system: the subtrees
    // built in memory count on that memory.
    ::malloc_trim(0);
    if (index == 0) {
        // One pass over the inputs wrote every point to a slab: the time of reading, sampling
        // and writing them, apart from the subtrees' work after it.
        mTimes->add("root partition");
        mRootPartitioned = true;
        // The subtrees' buffer is first touched now: fault it in on every thread (the kernel
        // zeroing its pages, slow on a virtual machine's fresh memory) instead of inside the
        // first subtree's read on one; the threads stay ahead of the reads that fill it.
        mBuffer.populateAhead(mLoadCapacity, mThreads);
    }
    const auto first = static_cast<std::uint32_t>(s.firstChild);
    std::vector<TempFile> left, right;
    if (s.childCount == 1) {
        for (auto& files : slabFiles)
            for (TempFile& f : files) left.push_back(std::move(f));
        return processDisk(std::move(left), first);
    }
    const std::uint64_t leftCount = mShape[first].subtree;
    std::uint64_t before = 0;
    for (std::vector<TempFile>& files : slabFiles) {
        std::uint64_t count = 0;
        for (const TempFile& f : files) count += f.count;
        if (before + count <= leftCount) {
            for (TempFile& f : files) left.push_back(std::move(f));
        } else if (before >= leftCount) {
            for (TempFile& f : files) right.push_back(std::move(f));
        } else {
            auto split = splitAtRank(files, axis, leftCount - before);
            if (!split) return split.error();
            for (TempFile& t : split->first) left.push_back(std::move(t));
            for (TempFile& t : split->second) right.push_back(std::move(t));
        }
        before += count;
    }
    PCVR_TRY(processDisk(std::move(left), first));
    return processDisk(std::move(right), first + 1);
}

Result<BuildStats> Builder::run(std::size_t inputCount, const InputOpener& open,
                                std::uint64_t expectedPoints) {
    mInputCount = inputCount;
    mOpen = &open;
    const std::uint32_t k = mOptions.nodePoints;
    if (k < kMinNodePoints || k > kMaxNodePoints)
        return badInput(mStore.string(), "",
                        "points per node " + std::to_string(k) + " out of range (" +
                            std::to_string(kMinNodePoints) + " to " +
                            std::to_string(kMaxNodePoints) + ")");
    if (inputCount == 0) return badInput(mStore.string(), "", "no input files");
    PCVR_TRY(setUpMemory(expectedPoints));
    PCVR_TRY(setUpTiling());
    PhaseTimes times;
    mTimes = &times;
    // When the headers say the points cannot fit and state their box, the first pass also
    // fills the priority grid over that box, which saves a pass over the inputs.
    std::optional<Box3d> gridBox;
    if (!filtered() && expectedPoints > mCapacity) {
        auto stated = statedBounds();
        if (!stated) return stated.error();
        gridBox = *stated;
    }
    if (gridBox) {
        mOverflow = true;
        mGrid = std::make_unique<PriorityGrid>(*gridBox, mGridCells);
    }
    ++mInputPasses;
    const Status read = readInputs(expectedPoints);
    mBuffer.join();
    PCVR_TRY(read);
    times.add("read");
    if (mInputPoints == 0) return badInput(mStore.string(), "", "the inputs hold no point");
    if (!(mAttributes & kRgb)) mColorDepth = 0;
    if (mPoints == 0 && !mTiling)
        return badInput(mStore.string(), "", "the layer holds no point of the inputs");
    if (mPoints == 0) return writeEmptyTile();
    PCVR_TRY(checkExtent());
    const bool outOfCore = mOverflow;
    logInfo("build: " + std::to_string(mPoints) + " points, " +
            (outOfCore ? std::string("more than the ") + std::to_string(mCapacity) +
                             " that fit in memory: out of core"
                       : std::string("all in memory")));

    // Priority levels need every point's cell first: one pass over memory, or over the inputs
    // (read again: cheaper than writing every point to disk and reading it back).
    times.add("check");
    if (mGrid && !gridBoxFits(*gridBox, mBounds)) {
        logInfo(
            "build: the points' box differs from the one the headers state; filling the "
            "priority grid again over the points' box");
        mGrid.reset();
    }
    if (!mGrid) {
        mGrid = std::make_unique<PriorityGrid>(mBounds, mGridCells);
        if (outOfCore) {
            PCVR_TRY(streamInputs(false, [&](std::span<BuildPoint> pts) -> Status {
                for (const BuildPoint& p : pts) mGrid->add(p.pos, hashOf(p));
                return Ok{};
            }));
        } else {
            forEachPart(mBuffered, [&](std::size_t b, std::size_t e) {
                for (std::size_t i = b; i < e; ++i) mGrid->add(mBuffer[i].pos, hashOf(mBuffer[i]));
            });
        }
    }

    times.add("priority grid");
    mShape = computeShape(mPoints, k);
    const std::uint64_t payloadOffset = kStoreHeaderSize + mShape.size() * kStoreNodeRecordSize;

    // Payloads are written with pwrite from several threads, the table and header last; the one
    // sync is commit()'s.
    auto created = AtomicFile::create(mStore);
    if (!created) return created.error();
    AtomicFile& out = *created;
    mSink = std::make_unique<NodeSink>(out.fd(), out.partialPath().string(), mShape, mAttributes,
                                       mColorDepth, payloadOffset);
    mSink->order = mOptions.order;
    // One phase from here on: points read by partitions and splits, and points emitted.
    mPlannedWork = outOfCore ? plannedWork(0) : mPoints;
    mSink->onEmitted = [&](std::uint64_t) { reportWork(); };

    if (outOfCore) {
        PCVR_TRY(processRoot());
    } else {
        const std::span<BuildPoint> all(mBuffer.get(), mBuffered);
        KeyHistogram keys(kKeyBuckets, 0);
        // Levels are independent per point: split the pass over the threads.
        forEachPart(all.size(), [&](std::size_t b, std::size_t e) {
            for (std::size_t i = b; i < e; ++i)
                setLevel(all[i], mGrid->level(all[i].pos, hashOf(all[i])));
        });
        for (const BuildPoint& p : all) ++keys[keyBucket(p)];
        buildInMemory(all, mBounds, keys, 0, mShape, *mSink, mThreads);
        PCVR_TRY(mSink->status());
    }
    mBuffer.release();
    times.add(!outOfCore ? "build" : mRootPartitioned ? "subtrees" : "partition and build");

    // Table and header last: until the rename, no file under the store's name exists, and the
    // partial file lacks its magic until every payload is in place.
    std::vector<StoreNode>& nodes = mSink->nodes();
    std::vector<unsigned char> table(nodes.size() * kStoreNodeRecordSize);
    std::uint32_t depth = 0;
    for (std::size_t i = 0; i < nodes.size(); ++i) {
        encodeNode(nodes[i], &table[i * kStoreNodeRecordSize]);
        depth = std::max(depth, nodes[i].depth);
    }
    HeaderFields fields;
    StoreHeader& h = fields.header;
    h.points = mPoints;
    h.nodeCount = static_cast<std::uint32_t>(nodes.size());
    h.nodePoints = k;
    h.depth = depth;
    h.attributes = mAttributes;
    h.colorDepth = mColorDepth;
    h.crs = mCrs;
    h.units = commonUnits(mInputUnits);
    h.ranges = mRanges.ranges();
    h.bounds = mBounds;
    h.fileSize = mSink->fileSize();
    setTileFields(h);
    fields.tableOffset = kStoreHeaderSize;
    fields.payloadOffset = payloadOffset;
    fields.tableChecksum = crc32c(table.data(), table.size());
    const auto header = encodeHeader(fields);
    PCVR_TRY(out.writeAt(table.data(), table.size(), kStoreHeaderSize));
    PCVR_TRY(out.writeAt(header.data(), header.size(), 0));
    PCVR_TRY(out.commit());
    times.add("table and sync");
    logDebug("build: times: " + times.text());

    BuildStats stats;
    stats.points = mPoints;
    stats.nodes = h.nodeCount;
    stats.depth = depth;
    stats.colorDepth = mColorDepth;
    stats.attributes = mAttributes;
    stats.fileBytes = h.fileSize;
    stats.memoryBudget = mBudget + mOverhead;
    stats.inMemoryCapacity = mCapacity;
    stats.peakResidentBytes = peakResidentBytes();
    stats.outOfCore = outOfCore;
    stats.diskLevels = mDiskLevels;
    stats.rereadSplits = mRereadSplits;
    stats.priorityCells = mGridCells;
    stats.inputPasses = mInputPasses;
    stats.phases = times.phases();
    stats.inputPoints = mInputPoints;
    stats.tiling = mTiling;
    return stats;
}

void Builder::setTileFields(StoreHeader& h) const {
    if (!mTiling) return;
    h.subset = *mOptions.subset;
    h.tiling = *mTiling;
    h.inputPoints = mInputPoints;
}

// A tile that no point falls into is still a complete job: a store without nodes that says so,
// which `pcvr merge` accepts and skips.
Result<BuildStats> Builder::writeEmptyTile() {
    logInfo("build: tile " + std::to_string(mOptions.subset->index) +
            " holds no point of the inputs; writing an empty tile");
    auto created = AtomicFile::create(mStore);
    if (!created) return created.error();
    HeaderFields fields;
    StoreHeader& h = fields.header;
    h.nodePoints = mOptions.nodePoints;
    h.attributes = mAttributes;
    h.colorDepth = mColorDepth;
    h.crs = mCrs;
    h.units = commonUnits(mInputUnits);
    h.ranges = mRanges.ranges();
    h.bounds.min = h.bounds.max = glm::dvec3(0.0);
    h.fileSize = kStoreHeaderSize;
    setTileFields(h);
    fields.tableOffset = kStoreHeaderSize;
    fields.payloadOffset = kStoreHeaderSize;
    fields.tableChecksum = crc32c(nullptr, 0);
    const auto header = encodeHeader(fields);
    PCVR_TRY(created->writeAt(header.data(), header.size(), 0));
    PCVR_TRY(created->commit());
    BuildStats stats;
    stats.attributes = mAttributes;
    stats.colorDepth = mColorDepth;
    stats.fileBytes = kStoreHeaderSize;
    stats.memoryBudget = mBudget + mOverhead;
    stats.inMemoryCapacity = mCapacity;
    stats.peakResidentBytes = peakResidentBytes();
    stats.inputPoints = mInputPoints;
    stats.tiling = mTiling;
    return stats;
}

}  // namespace

Result<BuildStats> buildStore(std::size_t inputCount, const InputOpener& open,
                              const std::filesystem::path& store, const BuildOptions& options,
                              const BuildProgressFn& progress) {
    Builder builder(options, store, progress);
    return builder.run(inputCount, open, 0);
}

Result<BuildStats> buildStore(std::span<const BuildInput> inputs,
                              const std::filesystem::path& store, const BuildOptions& options,
                              const BuildProgressFn& progress) {
    // Headers first, for the progress total and to fail on a bad input before any work.
    std::uint64_t expected = 0;
    for (const BuildInput& input : inputs) {
        auto reader = input.open();
        if (!reader) return reader.error();
        expected += (*reader)->header().declaredPoints.value_or(0);
    }
    const InputOpener open = [&](std::size_t i) { return inputs[i].open(); };
    Builder builder(options, store, progress);
    std::vector<std::string> names;
    for (const BuildInput& input : inputs) names.push_back(input.name);
    builder.setInputNames(std::move(names));
    return builder.run(inputs.size(), open, expected);
}

Result<BuildStats> buildStore(std::span<const std::filesystem::path> inputs,
                              const std::filesystem::path& store, const BuildOptions& options,
                              const BuildProgressFn& progress) {
    std::vector<BuildInput> named;
    for (const std::filesystem::path& file : inputs)
        named.push_back({file.string(), [file] { return openInHorizontalUnits(file); }});
    return buildStore(std::span<const BuildInput>(named), store, options, progress);
}

std::uint64_t peakResidentBytes() {
    struct rusage usage {};
    if (::getrusage(RUSAGE_SELF, &usage) != 0) return 0;
    return static_cast<std::uint64_t>(usage.ru_maxrss) * 1024u;
}

std::uint64_t defaultBuildMemory() {
    const long pages = ::sysconf(_SC_PHYS_PAGES);
    const long pageSize = ::sysconf(_SC_PAGE_SIZE);
    if (pages <= 0 || pageSize <= 0) return std::uint64_t{1} << 30;
    return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(pageSize) / 4;
}

}  // namespace pcvr::cloud
