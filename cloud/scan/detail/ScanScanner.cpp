// SyntheticScanner: plans a scene for the requested size, then hands out the points of pulse
// blocks in order. Blocks are pure functions of (seed, pulse index), computed by worker threads
// ahead of the consumer within a bounded window and taken strictly in block order, so the output
// is the same for any thread count and memory does not grow with the point count.

#include "cloud/io/LasWriter.h"
#include "cloud/io/Reader.h"
#include "cloud/scan/SyntheticScan.h"
#include "cloud/scan/detail/ScanCommon.h"

#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>

namespace pcvr::cloud {

Result<ScanKind> parseScanKind(std::string_view word) {
    if (word == "aerial") return ScanKind::Aerial;
    if (word == "mobile") return ScanKind::Mobile;
    if (word == "indoor") return ScanKind::Indoor;
    return badInput(
        "", "kind",
        "unknown scan kind '" + std::string(word) + "' (expected aerial, mobile or indoor)");
}

const char* scanKindName(ScanKind kind) {
    switch (kind) {
        case ScanKind::Aerial:
            return "aerial";
        case ScanKind::Mobile:
            return "mobile";
        case ScanKind::Indoor:
            return "indoor";
    }
    return "aerial";
}

namespace {

constexpr std::uint64_t kBlockPulses = 1u << 14;

std::unique_ptr<detail::ScanSource> makeSource(ScanKind kind, std::uint64_t seed,
                                               std::uint64_t points, double pointsPerPulse) {
    switch (kind) {
        case ScanKind::Aerial:
            return detail::makeAerialSource(seed, points, pointsPerPulse);
        case ScanKind::Mobile:
            return detail::makeMobileSource(seed, points, pointsPerPulse);
        case ScanKind::Indoor:
            return detail::makeIndoorSource(seed, points, pointsPerPulse);
    }
    return nullptr;
}

/** Points per pulse over one pass, from short runs of pulses spread over the whole plan (the
 *  whole pass when it is small). */
double pilotPointsPerPulse(const detail::ScanSource& source, std::uint64_t seed) {
    constexpr std::uint64_t kRuns = 4096, kRun = 4;
    const std::uint64_t perPass = source.pulsesPerPass();
    PointChunk chunk;
    chunk.reset(kScanAttributes);
    if (perPass <= 4 * kRuns * kRun) {
        source.scan(0, perPass, chunk);
        return static_cast<double>(chunk.size()) / static_cast<double>(perPass);
    }
    const std::uint64_t stride = perPass / kRuns;
    for (std::uint64_t r = 0; r < kRuns; ++r) {
        // A random start inside each stride, so the runs do not alias with scan lines.
        const std::uint64_t first = r * stride + detail::hashOf(seed, r, 0x9117) % (stride - kRun);
        source.scan(first, kRun, chunk);
    }
    return static_cast<double>(chunk.size()) / static_cast<double>(kRuns * kRun);
}

void appendShifted(PointChunk& out, const PointChunk& in, std::size_t from, std::size_t count,
                   const glm::dvec3& origin) {
    const std::size_t at = out.size();
    out.appendRange(in, from, count);
    for (std::size_t i = at; i < out.size(); ++i) out.position[i] += origin;
}

}  // namespace

struct SyntheticScanner::Impl {
    ScanOptions options;
    std::unique_ptr<detail::ScanSource> source;
    ScanLayout layout;
    std::uint64_t produced = 0;

    PointChunk current;
    std::size_t currentPos = 0;
    std::uint64_t nextConsume = 0;
    std::uint64_t emptyPulses = 0;

    unsigned threads = 1;
    std::uint64_t window = 0;
    std::mutex mutex;
    std::condition_variable workCv;
    std::condition_variable doneCv;
    std::uint64_t nextClaim = 0;
    std::map<std::uint64_t, PointChunk> done;
    std::vector<PointChunk> spare;
    bool stopping = false;
    std::vector<std::thread> workers;

    ~Impl() {
        {
            std::lock_guard<std::mutex> lock(mutex);
            stopping = true;
        }
        workCv.notify_all();
        for (std::thread& w : workers) w.join();
    }

    void work() {
        for (;;) {
            std::unique_lock<std::mutex> lock(mutex);
            workCv.wait(lock, [&] { return stopping || nextClaim < nextConsume + window; });
            if (stopping) return;
            const std::uint64_t block = nextClaim++;
            PointChunk chunk;
            if (!spare.empty()) {
                chunk = std::move(spare.back());
                spare.pop_back();
            }
            lock.unlock();
            chunk.reset(kScanAttributes);
            source->scan(block * kBlockPulses, kBlockPulses, chunk);
            lock.lock();
            done.emplace(block, std::move(chunk));
            doneCv.notify_all();
        }
    }

    void takeBlock() {
        if (workers.empty()) {
            current.reset(kScanAttributes);
            source->scan(nextConsume * kBlockPulses, kBlockPulses, current);
            ++nextConsume;
            return;
        }
        std::unique_lock<std::mutex> lock(mutex);
        doneCv.wait(lock, [&] { return done.count(nextConsume) != 0; });
        spare.push_back(std::move(current));
        auto it = done.find(nextConsume);
        current = std::move(it->second);
        done.erase(it);
        ++nextConsume;
        lock.unlock();
        workCv.notify_all();
    }
};

SyntheticScanner::SyntheticScanner(std::unique_ptr<Impl> impl) : mImpl(std::move(impl)) {}
SyntheticScanner::~SyntheticScanner() = default;

Result<std::unique_ptr<SyntheticScanner>> SyntheticScanner::create(const ScanOptions& options) {
    if (options.points == 0) return badInput("", "--points", "the point count must be at least 1");
    if (options.intensityBits < 1 || options.intensityBits > 16)
        return badInput("", "--intensity-bits", "must be 1 to 16");
    auto impl = std::make_unique<Impl>();
    impl->options = options;
    // The scene is sized for the count; the pulse pattern is refined from pilot runs until one
    // pass yields about the requested number of points.
    double pointsPerPulse = options.kind == ScanKind::Aerial   ? 1.15
                            : options.kind == ScanKind::Mobile ? 0.55
                                                               : 1.0;
    impl->source = makeSource(options.kind, options.seed, options.points, pointsPerPulse);
    if (options.kind != ScanKind::Indoor) {
        for (int round = 0; round < 3; ++round) {
            pointsPerPulse = pilotPointsPerPulse(*impl->source, options.seed);
            impl->source = makeSource(options.kind, options.seed, options.points, pointsPerPulse);
        }
    }
    impl->layout = impl->source->layout();
    impl->layout.bounds.min += options.origin;
    impl->layout.bounds.max += options.origin;
    for (glm::dvec3& s : impl->layout.stations) s += options.origin;
    for (auto* boxes : {&impl->layout.rooms, &impl->layout.doorways}) {
        for (Box3d& b : *boxes) {
            b.min += options.origin;
            b.max += options.origin;
        }
    }
    impl->current.reset(kScanAttributes);

    unsigned threads = options.threads;
    if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
    threads = std::min(threads, 16u);
    // Small scans are not worth the threads.
    if (options.points <= 4 * kBlockPulses) threads = 1;
    impl->threads = threads;
    if (threads > 1) {
        impl->window = 3 * threads;
        Impl* raw = impl.get();
        for (unsigned t = 0; t < threads; ++t) impl->workers.emplace_back([raw] { raw->work(); });
    }
    return std::unique_ptr<SyntheticScanner>(new SyntheticScanner(std::move(impl)));
}

const ScanOptions& SyntheticScanner::options() const {
    return mImpl->options;
}
const ScanLayout& SyntheticScanner::layout() const {
    return mImpl->layout;
}
std::uint64_t SyntheticScanner::produced() const {
    return mImpl->produced;
}

Result<std::size_t> SyntheticScanner::next(PointChunk& out, std::size_t maxPoints) {
    Impl& s = *mImpl;
    out.reset(kScanAttributes);
    while (out.size() < maxPoints && s.produced < s.options.points) {
        if (s.currentPos == s.current.size()) {
            s.takeBlock();
            s.currentPos = 0;
            if (s.current.size() == 0) {
                s.emptyPulses += kBlockPulses;
                if (s.emptyPulses > s.source->pulsesPerPass() + kBlockPulses)
                    return Error{ErrorKind::Other, "", "synthetic scan",
                                 "a whole pass of the scanner hit nothing"};
                continue;
            }
            s.emptyPulses = 0;
        }
        const std::size_t n = static_cast<std::size_t>(
            std::min<std::uint64_t>({s.current.size() - s.currentPos, maxPoints - out.size(),
                                     s.options.points - s.produced}));
        appendShifted(out, s.current, s.currentPos, n, s.options.origin);
        s.currentPos += n;
        s.produced += n;
    }
    if (const int bits = s.options.intensityBits; bits < 16) {
        const std::uint32_t top = (1u << bits) - 1;
        for (std::uint16_t& v : out.intensity)
            v = static_cast<std::uint16_t>((v * top + 32767u) / 65535u);
    }
    if (!s.options.rgb) {
        out.attributes &= ~kRgb;
        out.rgb.clear();
    }
    return out.size();
}

Status writeSyntheticScan(const ScanOptions& options, const std::filesystem::path& file,
                          const ScanProgress& progress) {
    auto scanner = SyntheticScanner::create(options);
    if (!scanner) return scanner.error();
    LasWriteOptions writeOptions;
    writeOptions.version = "1.4";
    writeOptions.pointFormat = options.rgb ? 7 : 6;  // 6: no colour
    writeOptions.scale = glm::dvec3(0.001);
    writeOptions.offset = options.origin;
    auto writer = LasWriter::create(file, writeOptions);
    if (!writer) return writer.error();
    PointChunk chunk;
    for (;;) {
        auto n = (*scanner)->next(chunk, kDefaultChunkPoints);
        if (!n) return n.error();
        if (*n == 0) break;
        PCVR_TRY((*writer)->write(chunk));
        if (progress) progress((*scanner)->produced());
    }
    return (*writer)->close();
}

}  // namespace pcvr::cloud
