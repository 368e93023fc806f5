// The in-memory half of the store builder: tree shape, priority levels, node encoding and the
// histogram-split kd-tree over a buffer of points.

#include "cloud/store/detail/PointOrder.h"
#include "cloud/store/detail/StoreBuild.h"
#include "cloud/store/detail/StoreFormat.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <thread>

namespace pcvr::cloud::detail {

std::uint64_t hash50(std::uint64_t x) {
    // Each step is invertible on 50-bit values, so distinct sequence numbers give distinct keys.
    x &= kHashMask;
    x ^= x >> 23;
    x = (x * 0x2545F4914F6CDD1Dull) & kHashMask;
    x ^= x >> 29;
    x = (x * 0x9E3779B97F4A7C15ull) & kHashMask;
    x ^= x >> 21;
    return x;
}

std::vector<ShapeNode> computeShape(std::uint64_t points, std::uint32_t k) {
    std::vector<ShapeNode> nodes;
    nodes.reserve(static_cast<std::size_t>((points + k - 1) / k));
    nodes.push_back(ShapeNode{points, 0, -1, 0, -1, 0});
    // nodes doubles as the breadth-first queue: children are appended after every node of the
    // current and earlier levels, so indices come out in breadth-first order.
    for (std::size_t i = 0; i < nodes.size(); ++i) {
        ShapeNode& n = nodes[i];
        n.points = static_cast<std::uint32_t>(std::min<std::uint64_t>(n.subtree, k));
        const std::uint64_t rest = n.subtree - n.points;
        if (rest == 0) continue;
        const std::uint64_t units = (rest + k - 1) / k;
        const std::uint64_t left = (units / 2) * k;
        const auto self = static_cast<std::int32_t>(i);
        const std::uint32_t depth = n.depth + 1;
        n.firstChild = static_cast<std::int32_t>(nodes.size());
        if (left == 0) {
            n.childCount = 1;
            nodes.push_back(ShapeNode{rest, 0, -1, 0, self, depth});
        } else {
            n.childCount = 2;
            nodes.push_back(ShapeNode{left, 0, -1, 0, self, depth});
            nodes.push_back(ShapeNode{rest - left, 0, -1, 0, self, depth});
        }
    }
    return nodes;
}

PriorityGrid::PriorityGrid(const Box3d& bounds, std::size_t maxCells) {
    const glm::dvec3 ext = bounds.size();
    double edge = std::max({ext.x, ext.y, ext.z});
    if (!(edge > 0.0)) edge = 1.0;
    mMin = bounds.empty() ? glm::dvec3(0.0) : bounds.min;
    std::uint32_t best[3] = {1, 1, 1};
    unsigned finest = 0;
    for (unsigned f = 1; f < 24; ++f) {
        std::uint32_t d[3];
        const double cells = std::ldexp(1.0, static_cast<int>(f));
        for (int a = 0; a < 3; ++a)
            d[a] = static_cast<std::uint32_t>(
                std::clamp(std::ceil(ext[a] / edge * cells), 1.0, cells));
        std::size_t total = 0;
        for (unsigned l = 0; l <= f; ++l) {
            std::size_t c = 1;
            for (int a = 0; a < 3; ++a) c *= ((d[a] - 1) >> (f - l)) + 1;
            total += c;
        }
        if (total > maxCells) break;
        finest = f;
        std::copy(d, d + 3, best);
    }
    mFinest = finest;
    mInvCell = std::ldexp(1.0, static_cast<int>(finest)) / edge;
    std::size_t offset = 0;
    for (unsigned l = 0; l <= finest; ++l) {
        for (int a = 0; a < 3; ++a) mDims[l][a] = ((best[a] - 1) >> (finest - l)) + 1;
        mOffset[l] = offset;
        offset += std::size_t{mDims[l][0]} * mDims[l][1] * mDims[l][2];
    }
    mMinHash.assign(offset, 0xFFFFFFFFu);
}

void PriorityGrid::finestCell(const double* pos, std::uint32_t* cell) const {
    for (int a = 0; a < 3; ++a) {
        const double t = (pos[a] - mMin[a]) * mInvCell;
        const std::uint32_t last = mDims[mFinest][a] - 1;
        cell[a] = !(t > 0.0) ? 0 : t >= last ? last : static_cast<std::uint32_t>(t);
    }
}

void PriorityGrid::add(const double* pos, std::uint64_t hash) {
    const auto h = static_cast<std::uint32_t>(hash >> (kHashBits - 32));
    std::uint32_t c[3];
    finestCell(pos, c);
    // A coarse cell's minimum never exceeds its subcells' minima, so the first level where the
    // point is not the new minimum ends the walk.
    for (int l = static_cast<int>(mFinest); l >= 0; --l) {
        const unsigned s = mFinest - static_cast<unsigned>(l);
        const std::uint32_t* d = mDims[l];
        const std::size_t i = mOffset[l] + (c[0] >> s) +
                              std::size_t{d[0]} * ((c[1] >> s) + std::size_t{d[1]} * (c[2] >> s));
        // A lock-free minimum: threads may add at once. Stopping where another thread holds a
        // smaller hash is right even before it has written the coarser levels: it will, and
        // this point is then no minimum there either.
        std::atomic_ref<std::uint32_t> cell(mMinHash[i]);
        std::uint32_t seen = cell.load(std::memory_order_relaxed);
        while (h < seen && !cell.compare_exchange_weak(seen, h, std::memory_order_relaxed)) {
        }
        if (h >= seen) break;
    }
}

unsigned PriorityGrid::level(const double* pos, std::uint64_t hash) const {
    const auto h = static_cast<std::uint32_t>(hash >> (kHashBits - 32));
    std::uint32_t c[3];
    finestCell(pos, c);
    unsigned level = mFinest + 1;
    for (int l = static_cast<int>(mFinest); l >= 0; --l) {
        const unsigned s = mFinest - static_cast<unsigned>(l);
        const std::uint32_t* d = mDims[l];
        const std::size_t i = mOffset[l] + (c[0] >> s) +
                              std::size_t{d[0]} * ((c[1] >> s) + std::size_t{d[1]} * (c[2] >> s));
        if (mMinHash[i] != h) break;
        level = static_cast<unsigned>(l);
    }
    return level;
}

AxisBinner::AxisBinner(const Box3d& box, int a, std::uint32_t n) : axis(a), bins(n) {
    min = box.min[a];
    const double extent = box.max[a] - box.min[a];
    scale = extent > 0.0 ? n / extent : 0.0;
}

int longestAxis(const Box3d& box) {
    const glm::dvec3 s = box.size();
    if (s.y > s.x && s.y >= s.z) return 1;
    if (s.z > s.x && s.z > s.y) return 2;
    return 0;
}

NodeSink::NodeSink(int fd, std::string fileName, const std::vector<ShapeNode>& shape,
                   std::uint32_t attributes, int colorDepth, std::uint64_t payloadOffset)
    : mFd(fd),
      mFileName(std::move(fileName)),
      mShape(shape),
      mAttributes(attributes),
      mColorDepth(colorDepth),
      mBytesPerPoint(storeBytesPerPoint(attributes, colorDepth)) {
    mNodes.resize(shape.size());
    std::uint64_t offset = payloadOffset;
    for (std::size_t i = 0; i < shape.size(); ++i) {
        const ShapeNode& s = shape[i];
        StoreNode& n = mNodes[i];
        n.points = s.points;
        n.firstChild = s.firstChild;
        n.childCount = s.childCount;
        n.parent = s.parent;
        n.depth = s.depth;
        n.offset = offset;
        n.byteSize = std::uint64_t{s.points} * mBytesPerPoint;
        offset += n.byteSize;
    }
    mFileSize = offset;
}

void encodePayload(std::span<const BuildPoint> pts, const glm::dvec3& origin,
                   std::uint32_t attributes, int colorDepth, std::vector<unsigned char>& buffer) {
    const std::size_t n = pts.size();
    buffer.resize(n * storeBytesPerPoint(attributes, colorDepth));
    unsigned char* out = buffer.data();
    auto* xyz = reinterpret_cast<float*>(out);
    for (std::size_t i = 0; i < n; ++i) {
        xyz[3 * i + 0] = static_cast<float>(pts[i].pos[0] - origin.x);
        xyz[3 * i + 1] = static_cast<float>(pts[i].pos[1] - origin.y);
        xyz[3 * i + 2] = static_cast<float>(pts[i].pos[2] - origin.z);
    }
    out += n * 12;
    if (attributes & kRgb) {
        if (colorDepth == 16) {
            auto* c = reinterpret_cast<std::uint16_t*>(out);
            for (std::size_t i = 0; i < n; ++i) {
                c[4 * i + 0] = pts[i].rgb[0];
                c[4 * i + 1] = pts[i].rgb[1];
                c[4 * i + 2] = pts[i].rgb[2];
                c[4 * i + 3] = 0xFFFF;
            }
            out += n * 8;
        } else {
            for (std::size_t i = 0; i < n; ++i) {
                out[4 * i + 0] = static_cast<unsigned char>(pts[i].rgb[0]);
                out[4 * i + 1] = static_cast<unsigned char>(pts[i].rgb[1]);
                out[4 * i + 2] = static_cast<unsigned char>(pts[i].rgb[2]);
                out[4 * i + 3] = 0xFF;
            }
            out += n * 4;
        }
    }
    if (attributes & kIntensity) {
        auto* v = reinterpret_cast<std::uint16_t*>(out);
        for (std::size_t i = 0; i < n; ++i) v[i] = pts[i].intensity;
        out += n * 2;
    }
    if (attributes & kClassification) {
        for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<unsigned char>(pts[i].meta & 0xFF);
        out += n;
    }
}

void NodeSink::emit(std::uint32_t index, std::span<const BuildPoint> pts,
                    const Box3d& subtreeBounds) {
    assert(pts.size() == mShape[index].points);
    thread_local std::vector<BuildPoint> ordered;
    pts = orderPoints(pts, order, index, ordered);
    StoreNode& node = mNodes[index];
    Box3d own;
    for (const BuildPoint& p : pts) own.extend(glm::dvec3(p.pos[0], p.pos[1], p.pos[2]));
    const glm::dvec3 origin = own.center();
    node.bounds = subtreeBounds;
    node.origin = origin;

    thread_local std::vector<unsigned char> buffer;
    encodePayload(pts, origin, mAttributes, mColorDepth, buffer);
    node.checksum = crc32c(buffer.data(), buffer.size());

    std::size_t done = 0;
    while (done < buffer.size()) {
        const ssize_t w = ::pwrite(mFd, buffer.data() + done, buffer.size() - done,
                                   static_cast<off_t>(node.offset + done));
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) {
            std::lock_guard lock(mErrorMutex);
            if (!mError)
                mError = Error{ErrorKind::Other, mFileName, "byte " + std::to_string(node.offset),
                               std::string("cannot write: ") + std::strerror(errno)};
            return;
        }
        done += static_cast<std::size_t>(w);
    }
    // Start writing the payload back now: the one fsync at the end then has little left to
    // wait for, and the disk works while the tree is built. (Only a hint: errors surface there.)
    ::sync_file_range(mFd, static_cast<off_t>(node.offset), static_cast<off_t>(buffer.size()),
                      SYNC_FILE_RANGE_WRITE);
    const std::uint64_t total = mEmitted.fetch_add(pts.size()) + pts.size();
    if (onEmitted) onEmitted(total);
}

Status NodeSink::status() const {
    std::lock_guard lock(mErrorMutex);
    if (mError) return *mError;
    return Ok{};
}

namespace {

constexpr std::uint32_t kAxisBins = 4096;
// Below this many points a subtree is not worth a thread of its own.
constexpr std::size_t kParallelMin = 1u << 17;

struct ChildStats {
    Box3d bounds;
    KeyHistogram keys = KeyHistogram(kKeyBuckets, 0);
    void add(const BuildPoint& p) {
        bounds.extend(glm::dvec3(p.pos[0], p.pos[1], p.pos[2]));
        ++keys[keyBucket(p)];
    }
};

class TreeBuilder {
  public:
    TreeBuilder(const std::vector<ShapeNode>& shape, NodeSink& sink, unsigned threads)
        : mShape(shape), mSink(sink), mThreads(std::max(1u, threads)) {}

    void build(std::span<BuildPoint> pts, const Box3d& bounds, const KeyHistogram& keys,
               std::uint32_t index) {
        const ShapeNode& s = mShape[index];
        assert(pts.size() == s.subtree);
        if (s.childCount == 0) {
            mSink.emit(index, pts, bounds);
            return;
        }
        const std::size_t n = pts.size();
        const std::size_t k = s.points;
        BuildPoint* p = pts.data();

        // The sample: the k smallest keys. The histogram names the bucket holding the k-th key;
        // one three-way pass puts smaller buckets first and that bucket last, leaving the bulk
        // (larger buckets) untouched in the middle; only the last bucket needs an exact select.
        std::uint32_t kb = 0;
        std::size_t below = 0;
        while (below + keys[kb] < k) below += keys[kb++];
        const AxisBinner binner(bounds, longestAxis(bounds), kAxisBins);
        std::vector<std::uint32_t> axisHist(kAxisBins, 0);
        std::size_t lo = 0, mid = 0, hi = n;
        while (mid < hi) {
            const std::uint32_t b = keyBucket(p[mid]);
            if (b < kb) {
                std::swap(p[lo++], p[mid++]);
            } else if (b > kb) {
                ++axisHist[binner(p[mid++])];
            } else {
                std::swap(p[mid], p[--hi]);
            }
        }
        const std::size_t take = k - lo;
        if (take < n - hi) std::nth_element(p + hi, p + hi + take, p + n, keyLess);
        for (std::size_t i = hi + take; i < n; ++i) ++axisHist[binner(p[i])];
        if (hi - lo >= take)
            std::swap_ranges(p + hi, p + hi + take, p + lo);
        else
            std::rotate(p + lo, p + hi, p + hi + take);
        mSink.emit(index, std::span<const BuildPoint>(p, k), bounds);

        BuildPoint* q = p + k;
        const std::size_t m = n - k;
        if (s.childCount == 1) {
            ChildStats only;
            for (std::size_t i = 0; i < m; ++i) only.add(q[i]);
            build(std::span<BuildPoint>(q, m), only.bounds, only.keys,
                  static_cast<std::uint32_t>(s.firstChild));
            return;
        }

        // The split: the histogram names the bin holding the left child's last point; one
        // three-way pass sends lower bins left and higher bins right, and an exact select
        // inside that bin alone places the boundary, so no level sorts.
        const auto leftIndex = static_cast<std::uint32_t>(s.firstChild);
        const std::size_t leftCount = static_cast<std::size_t>(mShape[leftIndex].subtree);
        std::uint32_t sb = 0;
        std::size_t cum = 0;
        while (cum + axisHist[sb] < leftCount) cum += axisHist[sb++];
        ChildStats left, right;
        lo = 0, mid = 0, hi = m;
        while (mid < hi) {
            const std::uint32_t b = binner(q[mid]);
            if (b < sb) {
                left.add(q[mid]);
                std::swap(q[lo++], q[mid++]);
            } else if (b == sb) {
                ++mid;
            } else {
                right.add(q[mid]);
                std::swap(q[mid], q[--hi]);
            }
        }
        assert(lo <= leftCount && leftCount <= hi);
        const int axis = binner.axis;
        std::nth_element(
            q + lo, q + leftCount, q + hi,
            [axis](const BuildPoint& a, const BuildPoint& b) { return axisLess(a, b, axis); });
        for (std::size_t i = lo; i < leftCount; ++i) left.add(q[i]);
        for (std::size_t i = leftCount; i < hi; ++i) right.add(q[i]);

        const std::span<BuildPoint> leftPts(q, leftCount);
        const std::span<BuildPoint> rightPts(q + leftCount, m - leftCount);
        if (leftCount >= kParallelMin && reserveThread()) {
            std::thread worker([&] {
                build(leftPts, left.bounds, left.keys, leftIndex);
                mActive.fetch_sub(1);
            });
            build(rightPts, right.bounds, right.keys, leftIndex + 1);
            worker.join();
        } else {
            build(leftPts, left.bounds, left.keys, leftIndex);
            build(rightPts, right.bounds, right.keys, leftIndex + 1);
        }
    }

  private:
    bool reserveThread() {
        unsigned active = mActive.load();
        while (active < mThreads) {
            if (mActive.compare_exchange_weak(active, active + 1)) return true;
        }
        return false;
    }

    const std::vector<ShapeNode>& mShape;
    NodeSink& mSink;
    const unsigned mThreads;
    std::atomic<unsigned> mActive{1};  // the calling thread
};

}  // namespace

void buildInMemory(std::span<BuildPoint> points, const Box3d& bounds, const KeyHistogram& keys,
                   std::uint32_t index, const std::vector<ShapeNode>& shape, NodeSink& sink,
                   unsigned threads) {
    TreeBuilder builder(shape, sink, threads);
    builder.build(points, bounds, keys, index);
}

}  // namespace pcvr::cloud::detail
