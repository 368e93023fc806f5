// COPC writer. Three passes over the inputs: their box and point count; the count of points in
// each cell of a 64^3 grid over the root cube, which cuts the octree into subtrees that fit the
// memory bound (nodes whose counts fit, found from the root down); the points themselves, as
// LAS records, into one temporary file per subtree (or, when everything fits, into memory). Each
// subtree is then built on its own, from its root down: a node keeps the first point of each
// cell of a 128^3 grid over its cube (the COPC spacing of its level, halving per level) and
// hands the others to its children; a node of at most leafPoints keeps them all. The subtree
// roots' points are held back and the levels above the subtrees are built from them the same
// way, what the upper nodes leave behind staying in the subtree roots: every point is written
// once. Nodes are encoded into LAZ chunks on worker threads and written as they are done.

#include "cloud/io/CopcWriter.h"

#include "cloud/io/Reader.h"
#include "cloud/io/detail/LasFormat.h"
#include "cloud/io/detail/LasWrite.h"
#include "cloud/io/detail/LazCodec.h"
#include "core/AtomicFile.h"
#include "core/Log.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <system_error>
#include <thread>
#include <tuple>
#include <vector>

namespace pcvr::cloud {
namespace {

namespace las = detail::las;
namespace laz = detail::laz;
using las::load;
using las::store;

constexpr std::size_t kReadPoints = std::size_t{1} << 18;
constexpr int kGridBits = 7;    // a node's sampling grid: 128 cells per axis
constexpr int kCountLevel = 6;  // the partition grid: 64 cells per axis over the root cube
constexpr int kMaxDepth = 24;   // a node this deep keeps every point it gets (duplicates)
constexpr std::size_t kInfoSize = 160;
constexpr std::size_t kEntrySize = 32;
constexpr int kPageLevel = 3;  // hierarchies of many nodes: a page per subtree of this level
constexpr char kCopcUserId[] = "copc";
constexpr std::uint16_t kInfoRecordId = 1;
constexpr std::uint16_t kHierarchyRecordId = 1000;

struct Key {
    std::int32_t d = 0, x = 0, y = 0, z = 0;
    bool operator<(const Key& o) const {
        return std::tie(d, x, y, z) < std::tie(o.d, o.x, o.y, o.z);
    }
    Key parent() const { return {d - 1, x >> 1, y >> 1, z >> 1}; }
};

struct Entry {
    std::uint64_t offset = 0;
    std::uint32_t bytes = 0;
    std::uint32_t points = 0;
};

/** The integer frame of the records and the root cube in it. */
struct Frame {
    glm::dvec3 scale{0.001}, offset{0.0};
    glm::dvec3 lo{0.0};  ///< the cube's low corner, in stored integers
    double edge = 1.0;   ///< the cube's edge, in stored integers
    /** Where record r lies in the cube, each axis in [0, 1). */
    glm::dvec3 unit(const unsigned char* r) const {
        return glm::dvec3(load<std::int32_t>(r) - lo.x, load<std::int32_t>(r + 4) - lo.y,
                          load<std::int32_t>(r + 8) - lo.z) /
               edge;
    }
};

std::int32_t cellOf(double u, int level) {
    const double n = std::ldexp(1.0, level);
    return static_cast<std::int32_t>(std::clamp(std::floor(u * n), 0.0, n - 1));
}

Key keyAt(const glm::dvec3& u, int level) {
    return {level, cellOf(u.x, level), cellOf(u.y, level), cellOf(u.z, level)};
}

/** Reads every input in turn, chunk by chunk. */
template <class Fn>
Status forEachChunk(std::span<const std::filesystem::path> inputs, Fn&& fn) {
    PointChunk chunk;
    for (const auto& input : inputs) {
        auto reader = openReader(input);
        if (!reader) return reader.error();
        for (;;) {
            auto n = (*reader)->read(chunk, kReadPoints);
            if (!n) return n.error();
            if (*n == 0) break;
            PCVR_TRY(fn(input, chunk));
        }
    }
    return Ok{};
}

/** The writer's state from the first pass to the last. */
class Writer {
  public:
    Writer(std::span<const std::filesystem::path> inputs, const std::filesystem::path& out,
           const CopcWriteOptions& options)
        : mInputs(inputs),
          mOut(out),
          mOptions(options),
          mStamp(std::size_t{1} << (3 * kGridBits)) {}

    Result<CopcWriteStats> run() {
        PCVR_TRY(survey());
        PCVR_TRY(partition());
        auto file = AtomicFile::create(mOut);
        if (!file) return file.error();
        mFile.emplace(std::move(file).value());
        PCVR_TRY(writeHead());
        PCVR_TRY(distribute());
        PCVR_TRY(buildSubtrees());
        PCVR_TRY(writeTail());
        PCVR_TRY(mFile->commit());
        removeTemp();
        mStats.points = mCount;
        mStats.pointFormat = mFormat;
        mStats.fileBytes = mWritten;
        return mStats;
    }
    ~Writer() { removeTemp(); }

  private:
    // Pass 1: box, count, attributes, CRS; the record format and the frame.
    Status survey() {
        bool first = true;
        bool rgb = true, nir = true;
        PCVR_TRY(forEachChunk(
            mInputs, [&](const std::filesystem::path& input, const PointChunk& c) -> Status {
                rgb = rgb && c.has(kRgb);
                nir = nir && c.has(kNir);
                for (std::size_t i = 0; i < c.size(); ++i) {
                    const glm::dvec3 p = c.position[i];
                    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
                        return badInput(input.string(), "point " + std::to_string(mCount + i),
                                        "a coordinate is not finite");
                    mMin = first ? p : glm::min(mMin, p);
                    mMax = first ? p : glm::max(mMax, p);
                    first = false;
                }
                mCount += c.size();
                return Ok{};
            }));
        if (mCount == 0)
            return badInput(mInputs.empty() ? mOut.string() : mInputs[0].string(), "",
                            "no points to write");
        std::string unstated;  // an input with a CRS no WKT states
        for (const auto& input : mInputs) {
            auto reader = openReader(input);
            if (!reader || !(*reader)->header().crs) continue;
            if (!(*reader)->header().crsWkt.empty()) {
                mWkt = (*reader)->header().crsWkt;
                break;
            }
            if (unstated.empty()) unstated = input.string();
        }
        if (mWkt.empty() && !unstated.empty())
            logWarn(unstated + ": CRS: no WKT states it (GeoTIFF keys of a projection PROJ " +
                    "cannot write), so " + mOut.string() + " carries none");
        mFormat = rgb && nir ? 8 : rgb ? 7 : 6;
        mRecordLength = static_cast<std::size_t>(las::kLayouts[mFormat].minRecordLength);
        mLaszip = laz::layeredFor(mFormat, mRecordLength, laz::kVariableChunkSize);
        // The frame: millimetres, coarser by tens where the extent would not fit int32.
        const glm::dvec3 centre = (mMin + mMax) / 2.0;
        const double reach = std::max({mMax.x - mMin.x, mMax.y - mMin.y, mMax.z - mMin.z}) / 2 + 1;
        double scale = 0.001;
        while (reach / scale > 1.0e9) scale *= 10;
        mFrame.scale = glm::dvec3(scale);
        mFrame.offset = glm::round(centre);
        glm::dvec3 lo, hi;
        for (int a = 0; a < 3; ++a) {
            std::int32_t l = 0, h = 0;
            las::quantize(mMin[a], mFrame.offset[a], scale, l);
            las::quantize(mMax[a], mFrame.offset[a], scale, h);
            lo[a] = l;
            hi[a] = h;
        }
        // The cube holds every stored integer with a step to spare on each side.
        mFrame.edge = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z}) + 2;
        mFrame.lo = (lo + hi) / 2.0 - mFrame.edge / 2;
        return Ok{};
    }

    // Records of a chunk, in mChunkRecords.
    void recordsOf(const PointChunk& c) {
        mChunkRecords.resize(c.size() * mRecordLength);
        las::fillRecords(c, 0, c.size(), mFormat, mRecordLength, mFrame.scale, mFrame.offset,
                         mChunkRecords.data());
    }

    // Pass 2 (only when the records do not fit): counts on the partition grid, then the
    // subtrees: nodes from the root down whose counts fit.
    Status partition() {
        const std::uint64_t perPoint = mRecordLength + 3 * sizeof(std::uint32_t);
        mCap = std::max<std::uint64_t>(mOptions.maxMemoryBytes / perPoint / 3,
                                       4 * mOptions.leafPoints);
        if (mCount <= mCap) {
            mSubtrees.push_back({});
            return Ok{};
        }
        const std::size_t cells = std::size_t{1} << (3 * kCountLevel);
        std::vector<std::uint32_t> counts(cells, 0);
        PCVR_TRY(
            forEachChunk(mInputs, [&](const std::filesystem::path&, const PointChunk& c) -> Status {
                recordsOf(c);
                for (std::size_t i = 0; i < c.size(); ++i)
                    ++counts[gridIndex(
                        keyAt(mFrame.unit(mChunkRecords.data() + i * mRecordLength), kCountLevel))];
                return Ok{};
            }));
        // Counts of every level from the grid up.
        std::vector<std::vector<std::uint64_t>> levels(kCountLevel + 1);
        levels[kCountLevel].assign(counts.begin(), counts.end());
        for (int d = kCountLevel - 1; d >= 0; --d) {
            levels[d].assign(std::size_t{1} << (3 * d), 0);
            const std::int32_t n = 1 << (d + 1);
            for (std::int32_t x = 0; x < n; ++x)
                for (std::int32_t y = 0; y < n; ++y)
                    for (std::int32_t z = 0; z < n; ++z)
                        levels[d][index({d, x >> 1, y >> 1, z >> 1})] +=
                            levels[d + 1][index({d + 1, x, y, z})];
        }
        mCellSubtree.assign(cells, 0);
        split({0, 0, 0, 0}, levels);
        return Ok{};
    }
    static std::size_t index(const Key& k) {
        return (static_cast<std::size_t>(k.x) << (2 * k.d)) |
               (static_cast<std::size_t>(k.y) << k.d) | static_cast<std::size_t>(k.z);
    }
    static std::size_t gridIndex(const Key& k) { return index(k); }
    void split(const Key& k, const std::vector<std::vector<std::uint64_t>>& levels) {
        const std::uint64_t n = levels[k.d][index(k)];
        if (n == 0) return;
        if (n <= mCap || k.d == kCountLevel) {
            const auto id = static_cast<std::uint32_t>(mSubtrees.size());
            mSubtrees.push_back(k);
            mSubtreeKeys.insert(k);
            const int shift = kCountLevel - k.d;
            for (std::int32_t x = k.x << shift; x < (k.x + 1) << shift; ++x)
                for (std::int32_t y = k.y << shift; y < (k.y + 1) << shift; ++y)
                    for (std::int32_t z = k.z << shift; z < (k.z + 1) << shift; ++z)
                        mCellSubtree[index({kCountLevel, x, y, z})] = id;
            return;
        }
        for (int c = 0; c < 8; ++c)
            split({k.d + 1, 2 * k.x + (c >> 2), 2 * k.y + ((c >> 1) & 1), 2 * k.z + (c & 1)},
                  levels);
    }

    Status writeHead() {
        std::ostream& s = mFile->stream();
        const std::vector<unsigned char> header = headerBytes();
        put(header);
        put(las::vlrBytes(kCopcUserId, kInfoRecordId, "COPC info",
                          std::vector<unsigned char>(kInfoSize, 0)));
        put(las::vlrBytes(laz::kLaszipUserId, laz::kLaszipRecordId, "by laszip of pcvr",
                          laz::laszipBytes(mLaszip)));
        if (!mWkt.empty())
            put(las::vlrBytes(las::kProjectionUserId, las::kWktId, "OGC WKT coordinate system",
                              las::wktPayload(mWkt)));
        mPointOffset = static_cast<std::uint32_t>(mWritten);
        put(std::vector<unsigned char>(8, 0));  // the chunk table's offset, known at the end
        if (!s) return ioError("cannot write the header");
        return Ok{};
    }

    // Pass 3: the records into memory, or into each subtree's temporary file.
    Status distribute() {
        if (mSubtrees.size() == 1) {
            mMemory.reserve(mCount * mRecordLength);
            return forEachChunk(
                mInputs, [&](const std::filesystem::path&, const PointChunk& c) -> Status {
                    recordsOf(c);
                    mMemory.insert(mMemory.end(), mChunkRecords.begin(), mChunkRecords.end());
                    return Ok{};
                });
        }
        const std::filesystem::path dir =
            mOptions.tempDir.empty() ? mOut.parent_path() : mOptions.tempDir;
        mTempDir = (dir.empty() ? std::filesystem::path(".") : dir) /
                   (mOut.filename().string() + ".copc-tmp-" + std::to_string(::getpid()));
        std::error_code ec;
        std::filesystem::create_directories(mTempDir, ec);
        if (ec)
            return Error{ErrorKind::Other, mTempDir.string(), "",
                         "cannot create the folder for temporary files: " + ec.message()};
        const std::size_t n = mSubtrees.size();
        const std::size_t buffer =
            std::clamp<std::uint64_t>(mOptions.maxMemoryBytes / 4 / n, 4096, 1 << 20);
        std::vector<std::vector<unsigned char>> buffers(n);
        auto flush = [&](std::size_t b) -> Status {
            std::ofstream f(tempFile(b), std::ios::binary | std::ios::app);
            f.write(reinterpret_cast<const char*>(buffers[b].data()),
                    static_cast<std::streamsize>(buffers[b].size()));
            if (!f)
                return Error{ErrorKind::Other, tempFile(b).string(), "",
                             "cannot write a temporary file (disk full?)"};
            buffers[b].clear();
            return Ok{};
        };
        PCVR_TRY(
            forEachChunk(mInputs, [&](const std::filesystem::path&, const PointChunk& c) -> Status {
                recordsOf(c);
                for (std::size_t i = 0; i < c.size(); ++i) {
                    const unsigned char* r = mChunkRecords.data() + i * mRecordLength;
                    const std::uint32_t b =
                        mCellSubtree[gridIndex(keyAt(mFrame.unit(r), kCountLevel))];
                    buffers[b].insert(buffers[b].end(), r, r + mRecordLength);
                    if (buffers[b].size() >= buffer) PCVR_TRY(flush(b));
                }
                return Ok{};
            }));
        for (std::size_t b = 0; b < n; ++b)
            if (!buffers[b].empty()) PCVR_TRY(flush(b));
        return Ok{};
    }
    std::filesystem::path tempFile(std::size_t b) const {
        return mTempDir / ("subtree-" + std::to_string(b));
    }
    void removeTemp() {
        if (mTempDir.empty()) return;
        std::error_code ec;
        std::filesystem::remove_all(mTempDir, ec);
        mTempDir.clear();
    }

    Status buildSubtrees() {
        if (mSubtrees.size() == 1) {
            PCVR_TRY(buildFrom({0, 0, 0, 0}, mMemory, false));
            mMemory = {};
        } else {
            mStats.subtrees = static_cast<std::uint32_t>(mSubtrees.size());
            for (std::size_t b = 0; b < mSubtrees.size(); ++b) {
                std::vector<unsigned char> records;
                std::error_code ec;
                const auto size = std::filesystem::file_size(tempFile(b), ec);
                if (ec)
                    return Error{ErrorKind::Other, tempFile(b).string(), "",
                                 "cannot read a temporary file back"};
                records.resize(size);
                std::ifstream f(tempFile(b), std::ios::binary);
                f.read(reinterpret_cast<char*>(records.data()), static_cast<std::streamsize>(size));
                if (!f)
                    return Error{ErrorKind::Other, tempFile(b).string(), "",
                                 "cannot read a temporary file back"};
                std::filesystem::remove(tempFile(b), ec);
                PCVR_TRY(buildFrom(mSubtrees[b], records, true));
            }
            // The levels above the subtrees, from what their roots held.
            std::vector<unsigned char> upper = std::move(mUpper);
            mUpperPhase = true;
            PCVR_TRY(buildFrom({0, 0, 0, 0}, upper, false));
        }
        return flushJobs();
    }

    /** Builds the tree below key from records; holdRoot keeps key's own points for the upper
     *  levels instead of writing them. */
    Status buildFrom(const Key& key, const std::vector<unsigned char>& records, bool holdRoot) {
        const std::size_t n = records.size() / mRecordLength;
        std::vector<std::uint32_t> idx(n);
        for (std::size_t i = 0; i < n; ++i) idx[i] = static_cast<std::uint32_t>(i);
        std::vector<std::uint32_t> scratch(n);
        return node(key, records, idx.data(), n, scratch.data(), holdRoot);
    }

    Status node(const Key& key, const std::vector<unsigned char>& records, std::uint32_t* idx,
                std::size_t n, std::uint32_t* scratch, bool holdRoot) {
        if (n == 0) return Ok{};
        std::size_t keep = n;
        const bool subtreeRoot = mUpperPhase && mSubtreeKeys.count(key) != 0;
        if (!subtreeRoot && (mUpperPhase || (n > mOptions.leafPoints && key.d < kMaxDepth)))
            keep = sample(key, records, idx, n, scratch);
        if (holdRoot) {
            for (std::size_t i = 0; i < keep; ++i) {
                const unsigned char* r = records.data() + std::size_t{idx[i]} * mRecordLength;
                mUpper.insert(mUpper.end(), r, r + mRecordLength);
            }
        } else {
            PCVR_TRY(emit(key, records, idx, keep));
        }
        if (keep == n) return Ok{};
        // The rest to the children, grouped by octant (counting sort into scratch).
        std::array<std::size_t, 9> start{};
        std::vector<std::uint8_t> octant(n - keep);
        for (std::size_t i = keep; i < n; ++i) {
            const Key c =
                keyAt(mFrame.unit(records.data() + std::size_t{idx[i]} * mRecordLength), key.d + 1);
            octant[i - keep] =
                static_cast<std::uint8_t>(((c.x & 1) << 2) | ((c.y & 1) << 1) | (c.z & 1));
            ++start[octant[i - keep] + 1];
        }
        for (int c = 0; c < 8; ++c) start[c + 1] += start[c];
        std::array<std::size_t, 8> at{};
        for (int c = 0; c < 8; ++c) at[c] = start[c];
        for (std::size_t i = keep; i < n; ++i) scratch[at[octant[i - keep]]++] = idx[i];
        std::memcpy(idx + keep, scratch, (n - keep) * sizeof *idx);
        for (int c = 0; c < 8; ++c) {
            const Key child{key.d + 1, 2 * key.x + (c >> 2), 2 * key.y + ((c >> 1) & 1),
                            2 * key.z + (c & 1)};
            PCVR_TRY(node(child, records, idx + keep + start[c], start[c + 1] - start[c], scratch,
                          false));
        }
        return Ok{};
    }

    // Moves the first point of each occupied grid cell to the front (in order); their count.
    std::size_t sample(const Key& key, const std::vector<unsigned char>& records,
                       std::uint32_t* idx, std::size_t n, std::uint32_t* scratch) {
        if (++mGeneration == 0) {
            std::fill(mStamp.begin(), mStamp.end(), 0);
            mGeneration = 1;
        }
        const double cells = std::ldexp(1.0, key.d + kGridBits);
        const glm::dvec3 base = glm::dvec3(key.x, key.y, key.z) * double(1 << kGridBits);
        std::size_t keep = 0, rest = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const glm::dvec3 u = mFrame.unit(records.data() + std::size_t{idx[i]} * mRecordLength);
            std::size_t g = 0;
            for (int a = 0; a < 3; ++a) {
                const double c = std::clamp(std::floor(u[a] * cells) - base[a], 0.0,
                                            double((1 << kGridBits) - 1));
                g = (g << kGridBits) | static_cast<std::size_t>(c);
            }
            if (mStamp[g] != mGeneration) {
                mStamp[g] = mGeneration;
                idx[keep++] = idx[i];
            } else {
                scratch[rest++] = idx[i];
            }
        }
        std::memcpy(idx + keep, scratch, rest * sizeof *idx);
        return keep;
    }

    struct Job {
        Key key;
        std::vector<unsigned char> records;
        std::vector<unsigned char> chunk;
    };

    Status emit(const Key& key, const std::vector<unsigned char>& records, const std::uint32_t* idx,
                std::size_t n) {
        Job job;
        job.key = key;
        job.records.resize(n * mRecordLength);
        for (std::size_t i = 0; i < n; ++i)
            std::memcpy(job.records.data() + i * mRecordLength,
                        records.data() + std::size_t{idx[i]} * mRecordLength, mRecordLength);
        mJobBytes += job.records.size();
        mJobs.push_back(std::move(job));
        if (mJobBytes > mOptions.maxMemoryBytes / 4) return flushJobs();
        return Ok{};
    }

    // Encodes the nodes waiting on worker threads, then writes them in order.
    Status flushJobs() {
        unsigned threads =
            mOptions.threads ? mOptions.threads : std::thread::hardware_concurrency();
        threads = std::clamp<unsigned>(
            threads, 1, static_cast<unsigned>(std::max<std::size_t>(1, mJobs.size())));
        std::atomic<std::size_t> next{0};
        auto work = [&] {
            for (std::size_t i; (i = next++) < mJobs.size();) {
                Job& j = mJobs[i];
                laz::encodeChunk(mLaszip, mRecordLength, j.records.data(),
                                 j.records.size() / mRecordLength, j.chunk);
            }
        };
        std::vector<std::thread> pool;
        for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work);
        work();
        for (std::thread& t : pool) t.join();
        for (Job& j : mJobs) {
            const std::size_t points = j.records.size() / mRecordLength;
            account(j.records.data(), points);
            mEntries[j.key] = {mWritten, static_cast<std::uint32_t>(j.chunk.size()),
                               static_cast<std::uint32_t>(points)};
            mChunks.push_back(
                {static_cast<std::uint32_t>(points), static_cast<std::uint32_t>(j.chunk.size())});
            mStats.depth =
                std::max<std::uint32_t>(mStats.depth, static_cast<std::uint32_t>(j.key.d));
            put(j.chunk);
        }
        mJobs.clear();
        mJobBytes = 0;
        if (!mFile->stream()) return ioError("cannot write the points");
        return Ok{};
    }

    // Header statistics of records written.
    void account(const unsigned char* records, std::size_t n) {
        for (std::size_t i = 0; i < n; ++i) {
            const unsigned char* r = records + i * mRecordLength;
            const glm::ivec3 raw(load<std::int32_t>(r), load<std::int32_t>(r + 4),
                                 load<std::int32_t>(r + 8));
            const double t = load<double>(r + 22);
            if (mAccounted == 0) {
                mRawMin = mRawMax = raw;
                mGpsMin = mGpsMax = t;
            }
            mRawMin = glm::min(mRawMin, raw);
            mRawMax = glm::max(mRawMax, raw);
            mGpsMin = std::min(mGpsMin, t);
            mGpsMax = std::max(mGpsMax, t);
            const unsigned ret = r[las::kReturnByte] & 15;
            if (ret >= 1) ++mByReturn[ret - 1];
            ++mAccounted;
        }
    }

    Status writeTail() {
        // The chunk table, then the hierarchy EVLR: every node with points and (0 points) every
        // ancestor of one, so that a reader walking down from the root finds them all.
        const std::uint64_t tableAt = mWritten;
        put(laz::chunkTable(mChunks, true));
        std::map<Key, Entry> all = mEntries;
        for (const auto& [key, entry] : mEntries)
            for (Key k = key; k.d > 0;) {
                k = k.parent();
                all.emplace(k, Entry{});
            }
        mStats.nodes = static_cast<std::uint32_t>(mEntries.size());
        mEvlrStart = mWritten;
        const std::uint64_t pageAt = mWritten + las::kEvlrHeaderSize;
        std::vector<unsigned char> pages;
        std::uint64_t rootPage = 0;
        if (all.size() <= mOptions.pageEntries) {
            for (const auto& [key, entry] : all)
                addEntry(pages, key, entry.offset, entry.bytes,
                         static_cast<std::int32_t>(entry.points));
            rootPage = pages.size();
        } else {
            // Pages: the root's holds the levels above kPageLevel and, for each node of that
            // level, a link (-1 points) to the page of its subtree, which follow in key order.
            std::vector<std::pair<Key, Entry>> top;
            std::map<Key, std::vector<std::pair<Key, Entry>>> below;
            for (const auto& [key, entry] : all) {
                if (key.d < kPageLevel) {
                    top.emplace_back(key, entry);
                    continue;
                }
                Key at = key;
                while (at.d > kPageLevel) at = at.parent();
                below[at].emplace_back(key, entry);
            }
            for (const auto& [key, entry] : top)
                addEntry(pages, key, entry.offset, entry.bytes,
                         static_cast<std::int32_t>(entry.points));
            rootPage = (top.size() + below.size()) * kEntrySize;
            std::uint64_t at = pageAt + rootPage;
            for (const auto& [key, list] : below) {
                addEntry(pages, key, at, static_cast<std::uint32_t>(list.size() * kEntrySize), -1);
                at += list.size() * kEntrySize;
            }
            for (const auto& [key, list] : below)
                for (const auto& [k, entry] : list)
                    addEntry(pages, k, entry.offset, entry.bytes,
                             static_cast<std::int32_t>(entry.points));
            mStats.pages = static_cast<std::uint32_t>(1 + below.size());
        }
        put(las::vlrBytes(kCopcUserId, kHierarchyRecordId, "EPT hierarchy", pages, true));
        if (!mFile->stream()) return ioError("cannot write the hierarchy");
        // Now known: the info, the chunk table's offset, the header.
        std::vector<unsigned char> info(kInfoSize, 0);
        const glm::dvec3 centre = (mFrame.lo + mFrame.edge / 2) * mFrame.scale + mFrame.offset;
        store(info.data(), centre.x);
        store(info.data() + 8, centre.y);
        store(info.data() + 16, centre.z);
        store(info.data() + 24, mFrame.edge / 2 * mFrame.scale.x);
        store(info.data() + 32, mFrame.edge * mFrame.scale.x / (1 << kGridBits));
        store(info.data() + 40, pageAt);
        store(info.data() + 48, rootPage);
        store(info.data() + 56, mGpsMin);
        store(info.data() + 64, mGpsMax);
        const std::size_t infoAt = las::kHeaderSize14 + las::kVlrHeaderSize;
        unsigned char at[8];
        store(at, tableAt);
        const std::vector<unsigned char> header = headerBytes();
        PCVR_TRY(mFile->writeAt(info.data(), info.size(), infoAt));
        PCVR_TRY(mFile->writeAt(at, sizeof at, mPointOffset));
        PCVR_TRY(mFile->writeAt(header.data(), header.size(), 0));
        return Ok{};
    }

    static void addEntry(std::vector<unsigned char>& page, const Key& key, std::uint64_t offset,
                         std::uint32_t bytes, std::int32_t points) {
        unsigned char e[kEntrySize];
        store(e, key.d);
        store(e + 4, key.x);
        store(e + 8, key.y);
        store(e + 12, key.z);
        store(e + 16, offset);
        store(e + 24, static_cast<std::int32_t>(bytes));
        store(e + 28, points);
        page.insert(page.end(), e, e + kEntrySize);
    }

    std::vector<unsigned char> headerBytes() const {
        las::WriteHeader h;
        h.minor = 4;
        h.pointFormat = mFormat;
        h.compressed = true;
        h.recordLength = mRecordLength;
        h.pointOffset = mPointOffset;
        h.vlrCount = mWkt.empty() ? 2 : 3;
        h.wktCrs = !mWkt.empty();
        h.count = mAccounted;
        h.byReturn = mByReturn;
        h.scale = mFrame.scale;
        h.offset = mFrame.offset;
        h.rawMin = mRawMin;
        h.rawMax = mRawMax;
        h.evlrStart = mEvlrStart;
        h.evlrCount = mEvlrStart ? 1 : 0;
        return las::headerBytes(h);
    }

    void put(const std::vector<unsigned char>& bytes) {
        mFile->stream().write(reinterpret_cast<const char*>(bytes.data()),
                              static_cast<std::streamsize>(bytes.size()));
        mWritten += bytes.size();
    }
    Status ioError(const std::string& what) const {
        return Error{ErrorKind::Other, mFile->partialPath().string(), "", what};
    }

    std::span<const std::filesystem::path> mInputs;
    std::filesystem::path mOut;
    CopcWriteOptions mOptions;
    CopcWriteStats mStats;
    std::optional<AtomicFile> mFile;
    std::uint64_t mCount = 0;
    glm::dvec3 mMin{0.0}, mMax{0.0};
    std::string mWkt;
    int mFormat = 6;
    std::size_t mRecordLength = 30;
    laz::Laszip mLaszip;
    Frame mFrame;
    std::vector<unsigned char> mChunkRecords;
    std::uint64_t mCap = 0;
    std::vector<Key> mSubtrees;  ///< the roots of the subtrees built one by one
    std::set<Key> mSubtreeKeys;
    std::vector<std::uint32_t> mCellSubtree;  ///< partition grid cell -> subtree
    std::filesystem::path mTempDir;
    std::vector<unsigned char> mMemory;  ///< every record, when they fit
    std::vector<unsigned char> mUpper;   ///< the subtree roots' points
    bool mUpperPhase = false;
    std::vector<std::uint32_t> mStamp;  ///< sampling grid: the generation that took a cell
    std::uint32_t mGeneration = 0;
    std::vector<Job> mJobs;
    std::uint64_t mJobBytes = 0;
    std::map<Key, Entry> mEntries;
    std::vector<laz::ChunkEntry> mChunks;
    std::uint64_t mWritten = 0;
    std::uint32_t mPointOffset = 0;
    std::uint64_t mEvlrStart = 0;
    std::uint64_t mAccounted = 0;
    glm::ivec3 mRawMin{0}, mRawMax{0};
    double mGpsMin = 0, mGpsMax = 0;
    std::array<std::uint64_t, 15> mByReturn{};
};

}  // namespace

Result<CopcWriteStats> writeCopc(std::span<const std::filesystem::path> inputs,
                                 const std::filesystem::path& out,
                                 const CopcWriteOptions& options) {
    if (options.leafPoints < 64 || options.leafPoints > 1000000)
        return badInput(out.string(), "",
                        "COPC leaf nodes of " + std::to_string(options.leafPoints) +
                            " points cannot be written (64 to 1000000)");
    if (options.maxMemoryBytes == 0) return badInput(out.string(), "", "a memory bound of 0 bytes");
    // An output that cannot be written is the caller's input, said before any pass.
    const std::filesystem::path dir = out.parent_path().empty() ? "." : out.parent_path();
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec))
        return badInput(out.string(), "output", "its folder " + dir.string() + " does not exist");
    if (::access(dir.c_str(), W_OK) != 0)
        return badInput(out.string(), "output", "its folder " + dir.string() + " is not writable");
    if (std::filesystem::is_directory(out, ec))
        return badInput(out.string(), "output", "is a folder");
    Writer w(inputs, out, options);
    return w.run();
}

}  // namespace pcvr::cloud
