// E57 reader (ASTM E2807): the XML section says what each scan (data3D entry) holds; its points lie
// in a compressed vector section as data packets, each carrying one bytestream per prototype field
// with the values bit-packed, least significant bit first. Only the bytestreams of fields the
// reader uses are kept; each scan's records are cut into runs decoded on a few threads (the pose
// applied in double) and handed out in file order.

#include "cloud/io/detail/DecodePool.h"
#include "cloud/io/detail/E57Pages.h"
#include "cloud/io/detail/E57Xml.h"
#include "cloud/io/detail/LasCrs.h"
#include "cloud/io/detail/Readers.h"
#include "core/LogOnce.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <deque>
#include <future>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace pcvr::cloud::detail {
namespace {

using namespace e57;

// Records decoded per step: the per-field value arrays of one batch stay in L1/L2 cache.
constexpr std::size_t kBatch = 4096;
constexpr std::size_t kSectionHeaderSize = 32;
constexpr std::size_t kDataPacketHeaderSize = 6;
constexpr std::uint8_t kCompressedVectorSection = 1;
// XML sections run to kilobytes (a few megabytes with many scans and images); larger is hostile.
constexpr std::uint64_t kMaxXmlBytes = std::uint64_t{256} << 20;
enum PacketType : std::uint8_t { kIndexPacket = 0, kDataPacket = 1, kEmptyPacket = 2 };

/** The prototype fields the reader uses, by role. */
enum Role {
    kX,
    kY,
    kZ,
    kCartesianInvalid,
    kRange,
    kAzimuth,
    kElevation,
    kSphericalInvalid,
    kIntensityValue,
    kIntensityInvalid,
    kRed,
    kGreen,
    kBlue,
    kColorInvalid,
    kReturnIndex,
    kReturnCount,
    kRoleCount
};
constexpr const char* kRoleField[kRoleCount] = {"cartesianX",         "cartesianY",
                                                "cartesianZ",         "cartesianInvalidState",
                                                "sphericalRange",     "sphericalAzimuth",
                                                "sphericalElevation", "sphericalInvalidState",
                                                "intensity",          "intensityInvalidState",
                                                "colorRed",           "colorGreen",
                                                "colorBlue",          "colorInvalidState",
                                                "returnIndex",        "returnCount"};

/** v rounded into 0..255; NaN gives 0. */
std::uint8_t toByte(double v) {
    if (!(v > 0.0)) return 0;
    return static_cast<std::uint8_t>(v >= 255.0 ? 255.0 : v + 0.5);
}

template <typename T>
T load(const unsigned char* p) {
    T v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

/** One field's bytestream: the bytes of consecutive data packets, consumed value by value. */
class BitStream {
  public:
    /** Values of bits bits each that the buffered bytes hold (unbounded for 0-bit fields). */
    std::uint64_t available(unsigned bits) const {
        if (bits == 0) return std::numeric_limits<std::uint64_t>::max();
        return (mSize * 8 - mBit) / bits;
    }

    void append(const unsigned char* p, std::size_t n) {
        // Bytes already consumed go first, so the buffer holds about one job's worth.
        const std::size_t consumed = static_cast<std::size_t>(mBit / 8);
        if (consumed > 0) {
            std::memmove(mBytes.data(), mBytes.data() + consumed, mSize - consumed);
            mSize -= consumed;
            mBit -= consumed * 8;
        }
        mBytes.resize(mSize + n + kPad);
        std::memcpy(mBytes.data() + mSize, p, n);
        mSize += n;
        std::memset(mBytes.data() + mSize, 0, kPad);
    }

    /** The next n (<= available) values of bits bits each as a stream of their own, which a
     *  decoding thread can consume while this one is fed further. */
    BitStream take(unsigned bits, std::uint64_t n) {
        BitStream part;
        if (bits == 0) return part;
        const std::uint64_t end = mBit + std::uint64_t{bits} * n;
        const auto first = static_cast<std::size_t>(mBit / 8);
        const auto last = static_cast<std::size_t>((end + 7) / 8);
        part.mBytes.resize(last - first + kPad);
        std::memcpy(part.mBytes.data(), mBytes.data() + first, last - first);
        std::memset(part.mBytes.data() + (last - first), 0, kPad);
        part.mSize = last - first;
        part.mBit = mBit % 8;
        mBit = end;
        return part;
    }

    /** Decodes n (<= available) values of field f into out, as the numbers they stand for. */
    void decode(const Field& f, std::size_t n, double* out) {
        const unsigned char* base = mBytes.data();
        if (f.type == FieldType::Float) {
            // Float bytestreams hold nothing else, so values stay byte aligned.
            const unsigned char* p = base + mBit / 8;
            if (f.bits == 64)
                for (std::size_t i = 0; i < n; ++i) out[i] = load<double>(p + 8 * i);
            else
                for (std::size_t i = 0; i < n; ++i) out[i] = load<float>(p + 4 * i);
            mBit += std::uint64_t{f.bits} * n;
            return;
        }
        const auto minimum = static_cast<std::uint64_t>(f.minimum);
        const bool scaled = f.type == FieldType::ScaledInteger;
        if (f.bits == 0) {
            const double v = static_cast<double>(f.minimum);
            std::fill(out, out + n, scaled ? v * f.scale + f.offset : v);
            return;
        }
        const unsigned bits = f.bits;
        const std::uint64_t mask = bits == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1;
        std::uint64_t bit = mBit;
        for (std::size_t i = 0; i < n; ++i, bit += bits) {
            const std::size_t byte = static_cast<std::size_t>(bit / 8);
            const unsigned shift = static_cast<unsigned>(bit % 8);
            std::uint64_t v = load<std::uint64_t>(base + byte) >> shift;
            // A value of more than 56 bits may reach into a ninth byte (the padding covers it).
            if (shift + bits > 64) v |= std::uint64_t{base[byte + 8]} << (64 - shift);
            const auto raw = static_cast<std::int64_t>((v & mask) + minimum);
            out[i] =
                scaled ? static_cast<double>(raw) * f.scale + f.offset : static_cast<double>(raw);
        }
        mBit = bit;
    }

  private:
    static constexpr std::size_t kPad = 16;  // zeros after the data: loads of 9 bytes stay inside
    std::vector<unsigned char> mBytes;
    std::size_t mSize = 0;  // bytes of data in mBytes
    std::uint64_t mBit = 0;
};

/** Maps a field's values onto 0..maxOut (intensity, colour channels) through its limits. */
struct Normalizer {
    double lo = 0.0;
    double factor = 0.0;
    double maxOut = 0.0;
    std::uint16_t operator()(double v) const {
        const double t = (v - lo) * factor;
        if (!(t > 0.0)) return 0;  // NaN too
        return static_cast<std::uint16_t>(t >= maxOut ? maxOut : t + 0.5);
    }
};

/** The limits for intensity or one colour channel: the scan's limits structure where it has one,
 *  else the field's declared range, else 0..1 (a Float field without a range). */
Limits limitsFor(const std::optional<Limits>& declared, const Field& f) {
    if (declared && declared->maximum > declared->minimum) return *declared;
    if (auto r = f.range(); r && r->second > r->first) return {r->first, r->second};
    return {0.0, 1.0};
}

Normalizer normalizer(const Limits& l, double maxOut) {
    const double span = l.maximum - l.minimum;
    return {l.minimum, span > 0 ? maxOut / span : 0.0, maxOut};
}

/** What one scan's points need on top of its Scan: roles, streams and where its packets are. */
struct ScanPlan {
    std::string label;  // "scan 0 (bunny)", for errors
    std::array<int, kRoleCount> role{};
    bool spherical = false;
    bool identity = true;
    glm::dmat3 rotation{1.0};
    glm::dvec3 translation{0.0};
    Normalizer intensity;
    std::array<Normalizer, 3> color;
    std::uint64_t sectionStart = 0;  // logical
    std::uint64_t sectionEnd = 0;    // logical, one past
    std::uint64_t dataStart = 0;     // logical
    std::uint32_t attributes = 0;    // what this scan can give
};

std::string scanLabel(std::size_t i, const Scan& s) {
    return "scan " + std::to_string(i) + (s.name.empty() ? "" : " (" + s.name + ")");
}

/** Whether the reader decodes role for scan p, given the file's attributes. */
bool used(const ScanPlan& p, std::uint32_t attributes, int role) {
    if (p.role[role] < 0) return false;
    switch (role) {
        case kX:
        case kY:
        case kZ:
        case kCartesianInvalid:
            return !p.spherical;
        case kRange:
        case kAzimuth:
        case kElevation:
        case kSphericalInvalid:
            return p.spherical;
        case kIntensityValue:
        case kIntensityInvalid:
            return (attributes & kIntensity) != 0;
        case kRed:
        case kGreen:
        case kBlue:
        case kColorInvalid:
            return (attributes & kRgb) != 0;
        case kReturnIndex:
            return (attributes & kReturnNumber) != 0;
        case kReturnCount:
            return (attributes & kNumberOfReturns) != 0;
    }
    return false;
}

/** Records [first, first + records) of one scan: each used field's bits, in a stream of its own
 *  (indexed by field; fields the reader does not use stay empty). */
struct Job {
    std::size_t scan = 0;
    std::uint64_t first = 0;
    std::uint64_t records = 0;
    std::vector<BitStream> streams;
};

/** A job's points (invalid ones left out and counted), or why they could not be had. */
struct Decoded {
    PointChunk points;
    std::uint64_t invalid = 0;
    std::optional<Error> error;
};

/** Decodes a job batch by batch; depends only on the job, so any thread gives the same points. */
Decoded decodeJob(const std::string& file, const ScanPlan& p, const Scan& s,
                  std::uint32_t attributes, Job job) {
    Decoded d;
    PointChunk& out = d.points;
    out.reset(attributes);
    const std::uint32_t a = attributes;
    std::array<std::vector<double>, kRoleCount> values;
    for (int r = 0; r < kRoleCount; ++r)
        if (used(p, a, r)) values[r].resize(kBatch);
    const int invalidRole = p.spherical ? kSphericalInvalid : kCartesianInvalid;
    const double* invalid = used(p, a, invalidRole) ? values[invalidRole].data() : nullptr;
    const double* intensityInvalid =
        used(p, a, kIntensityInvalid) ? values[kIntensityInvalid].data() : nullptr;
    const double* colorInvalid = used(p, a, kColorInvalid) ? values[kColorInvalid].data() : nullptr;

    for (std::uint64_t done = 0; done < job.records;) {
        const auto n =
            static_cast<std::size_t>(std::min<std::uint64_t>(kBatch, job.records - done));
        for (int r = 0; r < kRoleCount; ++r)
            if (used(p, a, r))
                job.streams[p.role[r]].decode(s.fields[p.role[r]], n, values[r].data());

        const std::size_t base = out.size();
        out.position.resize(base + n);
        if (a & kIntensity) out.intensity.resize(base + n);
        if (a & kRgb) out.rgb.resize(base + n);
        if (a & kReturnNumber) out.returnNumber.resize(base + n);
        if (a & kNumberOfReturns) out.numberOfReturns.resize(base + n);
        std::size_t w = base;
        for (std::size_t i = 0; i < n; ++i) {
            // Both 1 (a direction without a length) and 2 (nothing) leave no point to draw.
            if (invalid && invalid[i] != 0.0) {
                ++d.invalid;
                continue;
            }
            glm::dvec3 local;
            if (p.spherical) {
                const double r = values[kRange][i];
                const double az = values[kAzimuth][i];
                const double el = values[kElevation][i];
                local = {r * std::cos(el) * std::cos(az), r * std::cos(el) * std::sin(az),
                         r * std::sin(el)};
            } else {
                local = {values[kX][i], values[kY][i], values[kZ][i]};
            }
            const glm::dvec3 world = p.identity ? local : p.rotation * local + p.translation;
            if (!std::isfinite(world.x) || !std::isfinite(world.y) || !std::isfinite(world.z)) {
                d.error =
                    badInput(file, p.label,
                             "record " + std::to_string(job.first + done + i) + " of " +
                                 std::to_string(s.records) + ": a coordinate is NaN or infinite");
                return d;
            }
            out.position[w] = world;
            if (a & kIntensity)
                out.intensity[w] = intensityInvalid && intensityInvalid[i] != 0.0
                                       ? std::uint16_t{0}
                                       : p.intensity(values[kIntensityValue][i]);
            if (a & kRgb)
                out.rgb[w] =
                    colorInvalid && colorInvalid[i] != 0.0
                        ? glm::u16vec3(0)
                        : glm::u16vec3(p.color[0](values[kRed][i]), p.color[1](values[kGreen][i]),
                                       p.color[2](values[kBlue][i]));
            if (a & kReturnNumber) out.returnNumber[w] = toByte(values[kReturnIndex][i] + 1);
            if (a & kNumberOfReturns) out.numberOfReturns[w] = toByte(values[kReturnCount][i]);
            ++w;
        }
        out.position.resize(w);
        if (a & kIntensity) out.intensity.resize(w);
        if (a & kRgb) out.rgb.resize(w);
        if (a & kReturnNumber) out.returnNumber.resize(w);
        if (a & kNumberOfReturns) out.numberOfReturns.resize(w);
        done += n;
    }
    return d;
}

// The calling thread reads the packets (page checks, bytestream bookkeeping) and cuts each scan's
// records into jobs of kJobRecords; the jobs' bit unpacking, poses and normalisation run on a
// pool of mThreads (1: on the calling thread), and their points are handed out in file order.
class E57Reader final : public PointReader {
  public:
    E57Reader(PagedFile file, Layout layout, std::vector<ScanPlan> plans, CloudHeader header,
              unsigned threads)
        : mFile(std::move(file)),
          mLayout(std::move(layout)),
          mPlans(std::move(plans)),
          mHeader(std::move(header)),
          mThreads(threads) {
        // A file of one job's records gains nothing from a pool (small files, fuzzing).
        std::uint64_t records = 0;
        for (const Scan& scan : mLayout.scans) records += scan.records;
        if (records <= kJobRecords) mThreads = 1;
        startScan(0);
    }

    const CloudHeader& header() const override { return mHeader; }
    std::uint64_t invalidPoints() const override { return mInvalid; }

    Result<std::size_t> read(PointChunk& out, std::size_t maxPoints) override {
        if (mError) return *mError;
        out.reset(mHeader.attributes);
        while (out.size() < maxPoints) {
            if (mAt == mCurrent.size()) {
                if (mPending.empty() && mFedAll) break;
                if (auto e = nextJob()) {
                    mError = *e;
                    return *mError;
                }
                continue;
            }
            const std::size_t n = std::min(maxPoints - out.size(), mCurrent.size() - mAt);
            out.appendRange(mCurrent, mAt, n);
            mAt += n;
        }
        return out.size();
    }

  private:
    // Records per job: large enough that a job's hand-over costs little against its decoding,
    // small enough that a scan of a few 100,000 points still spreads over the cores.
    static constexpr std::uint64_t kJobRecords = 32768;

    // Cuts jobs until mThreads (twice that with a pool, so threads never wait for the feeder)
    // are in flight, then takes the oldest's points.
    std::optional<Error> nextJob() {
        const std::size_t ahead = mThreads <= 1 ? 1 : 2 * std::size_t{mThreads};
        while (mPending.size() < ahead && !mFedAll) {
            Result<std::optional<Job>> job = cutJob();
            if (!job) {
                // Points before the damage are handed out first, as on one thread.
                std::promise<Decoded> failed;
                Decoded d;
                d.error = job.error();
                failed.set_value(std::move(d));
                mPending.push_back(failed.get_future());
                mFedAll = true;
                break;
            }
            if (!*job) {
                mFedAll = true;
                break;
            }
            const std::size_t scan = (*job)->scan;
            std::packaged_task<Decoded()> task([this, scan, j = std::move(**job)]() mutable {
                return decodeJob(mFile.name(), mPlans[scan], mLayout.scans[scan],
                                 mHeader.attributes, std::move(j));
            });
            if (mThreads <= 1) {
                mPending.push_back(task.get_future());
                task();
            } else {
                if (!mPool) mPool = std::make_unique<DecodePool<Decoded>>(mThreads);
                mPending.push_back(mPool->submit(std::move(task)));
            }
        }
        if (mPending.empty()) return std::nullopt;
        Decoded d = mPending.front().get();
        mPending.pop_front();
        if (d.error) return *d.error;
        mInvalid += d.invalid;
        mCurrent = std::move(d.points);
        mAt = 0;
        return std::nullopt;
    }

    // The next job of the file, reading packets until its records are buffered; none at the end.
    Result<std::optional<Job>> cutJob() {
        while (mScan < mPlans.size()) {
            const Scan& s = mLayout.scans[mScan];
            if (mDone == s.records) {
                startScan(mScan + 1);
                continue;
            }
            const std::uint64_t want = std::min(kJobRecords, s.records - mDone);
            while (availableRecords() < want) PCVR_TRY(readPacket());
            Job job;
            job.scan = mScan;
            job.first = mDone;
            job.records = want;
            job.streams.resize(s.fields.size());
            for (std::size_t f = 0; f < s.fields.size(); ++f)
                if (mWanted[f]) job.streams[f] = mStreams[f].take(s.fields[f].bits, want);
            mDone += want;
            return std::optional<Job>(std::move(job));
        }
        return std::optional<Job>();
    }

    void startScan(std::size_t i) {
        mScan = i;
        mDone = 0;
        mPackets = 0;
        if (i >= mPlans.size()) return;
        const std::size_t fields = mLayout.scans[i].fields.size();
        mStreams.assign(fields, BitStream{});
        mWanted.assign(fields, false);
        for (int r = 0; r < kRoleCount; ++r)
            if (used(mPlans[i], mHeader.attributes, r)) mWanted[mPlans[i].role[r]] = true;
        mNext = mPlans[i].dataStart;
    }

    std::uint64_t availableRecords() const {
        const ScanPlan& p = mPlans[mScan];
        const Scan& s = mLayout.scans[mScan];
        std::uint64_t have = std::numeric_limits<std::uint64_t>::max();
        for (int r = 0; r < kRoleCount; ++r) {
            if (!used(p, mHeader.attributes, r)) continue;
            const int f = p.role[r];
            have = std::min(have, mStreams[f].available(s.fields[f].bits));
        }
        return have;
    }

    Error packetError(std::uint64_t at, const std::string& what) const {
        return badInputAt(
            mFile.name(), mFile.toPhysical(at),
            mPlans[mScan].label + ": packet " + std::to_string(mPackets) + ": " + what);
    }

    // Reads the packet at mNext: a data packet feeds the bytestreams the reader uses; index and
    // empty packets are stepped over.
    Status readPacket() {
        const ScanPlan& p = mPlans[mScan];
        const Scan& s = mLayout.scans[mScan];
        if (mNext + 4 > p.sectionEnd) {
            const std::uint64_t buffered = mDone + std::min(availableRecords(), s.records - mDone);
            return badInputAt(mFile.name(), mFile.toPhysical(mNext),
                              p.label + ": the compressed vector ends after " +
                                  std::to_string(buffered) + " of " + std::to_string(s.records) +
                                  " records (" + std::to_string(mPackets) + " packets)");
        }
        unsigned char head[4];
        PCVR_TRY(mFile.read(mNext, head, sizeof head));
        const std::uint8_t type = head[0];
        const std::size_t length = std::size_t{load<std::uint16_t>(head + 2)} + 1;
        if (type != kDataPacket && type != kIndexPacket && type != kEmptyPacket)
            return packetError(mNext, "unknown packet type " + std::to_string(type) +
                                          " (0 index, 1 data, 2 empty)");
        if (mNext + length > p.sectionEnd)
            return packetError(mNext, "its " + std::to_string(length) +
                                          " bytes run past the end of the section at byte " +
                                          std::to_string(mFile.toPhysical(p.sectionEnd)));
        if (type == kDataPacket) {
            mPacket.resize(length);
            PCVR_TRY(mFile.read(mNext, mPacket.data(), length));
            if (length < kDataPacketHeaderSize)
                return packetError(mNext, "a data packet of " + std::to_string(length) +
                                              " bytes is shorter than its header");
            const std::size_t streams = load<std::uint16_t>(mPacket.data() + 4);
            if (streams != s.fields.size())
                return packetError(mNext, "holds " + std::to_string(streams) +
                                              " bytestreams, the prototype has " +
                                              std::to_string(s.fields.size()) + " fields");
            std::size_t at = kDataPacketHeaderSize + 2 * streams;
            if (at > length)
                return packetError(mNext, "its bytestream table runs past its " +
                                              std::to_string(length) + " bytes");
            std::size_t total = at;
            for (std::size_t i = 0; i < streams; ++i)
                total += load<std::uint16_t>(mPacket.data() + kDataPacketHeaderSize + 2 * i);
            if (total > length)
                return packetError(mNext, "its bytestreams add up to " + std::to_string(total) +
                                              " bytes, the packet holds " + std::to_string(length));
            for (std::size_t i = 0; i < streams; ++i) {
                const std::size_t n =
                    load<std::uint16_t>(mPacket.data() + kDataPacketHeaderSize + 2 * i);
                if (mWanted[i]) mStreams[i].append(mPacket.data() + at, n);
                at += n;
            }
        }
        mNext += length;
        ++mPackets;
        return Ok{};
    }

    PagedFile mFile;
    Layout mLayout;
    std::vector<ScanPlan> mPlans;
    CloudHeader mHeader;
    unsigned mThreads;
    // The feeder: the scan being cut into jobs and its bytestreams.
    std::vector<BitStream> mStreams;
    std::vector<bool> mWanted;
    std::vector<unsigned char> mPacket;
    std::size_t mScan = 0;
    std::uint64_t mDone = 0;     // records of the current scan cut into jobs
    std::uint64_t mNext = 0;     // logical offset of the current scan's next packet
    std::uint64_t mPackets = 0;  // packets of the current scan read
    bool mFedAll = false;        // every job cut (or the feeder failed)
    // The jobs in flight, oldest first, and the points of the one being handed out.
    std::deque<std::future<Decoded>> mPending;
    PointChunk mCurrent;
    std::size_t mAt = 0;
    std::uint64_t mInvalid = 0;
    std::optional<Error> mError;
    std::unique_ptr<DecodePool<Decoded>> mPool;  // last: its threads end before what they read
};

}  // namespace

namespace {

/** The CRS of an E57 file's coordinateMetadata, which ASTM E2807 leaves free: WKT, PROJJSON or an
 *  "EPSG:n" code, all through PROJ. E57 coordinates are Cartesian metres whatever the CRS says
 *  (the standard fixes them), so only a geocentric CRS changes how they are viewed. */
void describeE57Crs(const std::string& name, const std::string& metadata, CloudHeader& header) {
    auto crs = geo::parseCrs(metadata);
    if (!crs) {
        logWarnOnce(name + ": coordinateMetadata: " + crs.error().what +
                    "; the coordinates are taken as metres (E57's unit)");
        return;
    }
    describeFileCrs(name, *crs, header);
    if (crs->geographic() || crs->horizontal.toSi != 1.0 || crs->vertical.toSi != 1.0) {
        logWarnOnce(name + ": coordinateMetadata names " + crs->name + " (" +
                    geo::kindName(crs->kind) + ", " + crs->horizontal.name + "), but E57 " +
                    "coordinates are Cartesian metres; they are taken as metres");
        LinearUnits metres;
        metres.horizontalM = metres.verticalM = 1.0;
        metres.horizontalName = metres.verticalName = "metre";
        metres.geocentric = crs->geocentric();
        header.units = metres;
    }
}

}  // namespace

Result<std::unique_ptr<PointReader>> openE57(const std::filesystem::path& file, unsigned threads) {
    auto opened = PagedFile::open(file);
    if (!opened) return opened.error();
    PagedFile& pf = *opened;
    const std::string& name = pf.name();
    const FileHeader& fh = pf.header();

    const std::optional<std::uint64_t> xmlAt = pf.toLogical(fh.xmlOffset);
    if (!xmlAt)
        return badInputAt(name, kXmlOffsetAt,
                          "XML section offset " + std::to_string(fh.xmlOffset) +
                              " lies in a page checksum or past the end of the file (" +
                              std::to_string(fh.physicalLength) + " bytes)");
    if (fh.xmlLength == 0 || fh.xmlLength > pf.logicalSize() - *xmlAt)
        return badInputAt(name, kXmlLengthAt,
                          "XML section of " + std::to_string(fh.xmlLength) + " bytes at byte " +
                              std::to_string(fh.xmlOffset) +
                              (fh.xmlLength == 0 ? " is empty" : " runs past the end of the file"));
    if (fh.xmlLength > kMaxXmlBytes)
        return badInputAt(name, kXmlLengthAt,
                          "XML section of " + std::to_string(fh.xmlLength) +
                              " bytes is larger than the " + std::to_string(kMaxXmlBytes >> 20) +
                              " MiB this reader takes");
    std::string xml(static_cast<std::size_t>(fh.xmlLength), '\0');
    PCVR_TRY(pf.read(*xmlAt, xml.data(), xml.size()));
    auto parsed = parseXml(name, xml.data(), xml.size());
    if (!parsed) return parsed.error();
    Layout& layout = *parsed;

    std::vector<ScanPlan> plans;
    std::optional<std::uint32_t> attributes;  // those every scan with points has
    bool boundsKnown = true;
    Box3d bounds;
    for (std::size_t i = 0; i < layout.scans.size(); ++i) {
        const Scan& s = layout.scans[i];
        ScanPlan p;
        p.label = scanLabel(i, s);
        for (int r = 0; r < kRoleCount; ++r) p.role[r] = s.find(kRoleField[r]);
        const bool cartesian = p.role[kX] >= 0 && p.role[kY] >= 0 && p.role[kZ] >= 0;
        const bool spherical =
            p.role[kRange] >= 0 && p.role[kAzimuth] >= 0 && p.role[kElevation] >= 0;
        if (!cartesian && !spherical)
            return badInput(name, "XML line " + std::to_string(s.line),
                            p.label +
                                ": the records have neither cartesianX/Y/Z nor "
                                "sphericalRange/Azimuth/Elevation");
        p.spherical = !cartesian;
        const glm::dquat& q = s.pose.orientation;
        p.identity = q == glm::dquat(1.0, 0.0, 0.0, 0.0) && s.pose.position == glm::dvec3(0.0);
        p.rotation = glm::mat3_cast(q);
        p.translation = s.pose.position;
        if (p.role[kIntensityValue] >= 0) p.attributes |= kIntensity;
        if (p.role[kRed] >= 0 && p.role[kGreen] >= 0 && p.role[kBlue] >= 0) p.attributes |= kRgb;
        if (p.role[kReturnIndex] >= 0) p.attributes |= kReturnNumber;
        if (p.role[kReturnCount] >= 0) p.attributes |= kNumberOfReturns;

        if (s.records > 0) {
            attributes = attributes.value_or(p.attributes) & p.attributes;
            const std::string where = "XML line " + std::to_string(s.line);
            const std::optional<std::uint64_t> start = pf.toLogical(s.sectionOffset);
            if (!start || *start + kSectionHeaderSize > pf.logicalSize())
                return badInput(name, where,
                                p.label + ": fileOffset " + std::to_string(s.sectionOffset) +
                                    " lies in a page checksum or past the end of the file (" +
                                    std::to_string(fh.physicalLength) + " bytes)");
            unsigned char h[kSectionHeaderSize];
            PCVR_TRY(pf.read(*start, h, sizeof h));
            if (h[0] != kCompressedVectorSection)
                return badInputAt(name, s.sectionOffset,
                                  p.label + ": no compressed vector section at its fileOffset " +
                                      "(section id " + std::to_string(h[0]) + ", 1 expected; " +
                                      where + ")");
            const auto length = load<std::uint64_t>(h + 8);
            const auto dataOffset = load<std::uint64_t>(h + 16);
            if (length < kSectionHeaderSize || length > pf.logicalSize() - *start)
                return badInputAt(
                    name, pf.toPhysical(*start + 8),
                    p.label + ": section length " + std::to_string(length) +
                        (length < kSectionHeaderSize ? " is shorter than the section header"
                                                     : " runs past the end of the file"));
            p.sectionStart = *start;
            p.sectionEnd = *start + length;
            const std::optional<std::uint64_t> data = pf.toLogical(dataOffset);
            if (!data || *data < p.sectionStart + kSectionHeaderSize || *data >= p.sectionEnd)
                return badInputAt(name, pf.toPhysical(*start + 16),
                                  p.label + ": data offset " + std::to_string(dataOffset) +
                                      " lies outside its section (bytes " +
                                      std::to_string(s.sectionOffset) + "-" +
                                      std::to_string(pf.toPhysical(p.sectionEnd - 1)) + ")");
            p.dataStart = *data;
            // Every record has a value in every bytestream: the section must hold their bits. A
            // prototype of constants only (0 bits) is held to one record per bit of its section.
            std::uint64_t bitsPerRecord = 0;
            for (const Field& f : s.fields) bitsPerRecord += f.bits;
            const std::uint64_t capacity = length * 8 / std::max<std::uint64_t>(1, bitsPerRecord);
            if (s.records > capacity)
                return badInput(name, where,
                                p.label + ": recordCount " + std::to_string(s.records) + " needs " +
                                    std::to_string(bitsPerRecord) +
                                    " bits per record, its section of " + std::to_string(length) +
                                    " bytes holds at most " + std::to_string(capacity) +
                                    " records");

            if (!s.cartesianBounds || p.spherical) {
                boundsKnown = false;
            } else {
                // The box is in the scan's own frame: its corners through the pose bound the
                // points; a turned box is widened by a few ulps of rounding in the rotation.
                const Box3d& b = *s.cartesianBounds;
                Box3d turned;
                for (int c = 0; c < 8; ++c) {
                    const glm::dvec3 corner((c & 1) ? b.max.x : b.min.x,
                                            (c & 2) ? b.max.y : b.min.y,
                                            (c & 4) ? b.max.z : b.min.z);
                    turned.extend(p.identity ? corner : p.rotation * corner + p.translation);
                }
                if (!p.identity) {
                    const double m = std::max({glm::length(turned.min), glm::length(turned.max)});
                    const glm::dvec3 pad(m * 1e-12);
                    turned.min -= pad;
                    turned.max += pad;
                }
                bounds.extend(turned);
            }
        }
        plans.push_back(std::move(p));
    }

    CloudHeader header;
    header.format = "E57";
    header.version = std::to_string(fh.versionMajor) + "." + std::to_string(fh.versionMinor);
    header.attributes = attributes.value_or(0);
    header.crs = !layout.coordinateMetadata.empty();
    if (header.crs) describeE57Crs(name, layout.coordinateMetadata, header);
    std::uint64_t declared = 0;
    for (const Scan& s : layout.scans) declared += s.records;
    header.declaredPoints = declared;
    if (boundsKnown && !bounds.empty()) header.headerBounds = bounds;

    // Colour depth of the whole file: 8 when every scan's channels span at most 0..255 (values
    // then stay as written), 16 otherwise (each scan's values stretched over 0..65535).
    if (header.attributes & kRgb) {
        header.declaredColorDepth = 8;
        for (std::size_t i = 0; i < plans.size(); ++i)
            for (int c = 0; c < 3; ++c) {
                const Scan& s = layout.scans[i];
                if (plans[i].role[kRed + c] < 0) continue;  // a scan without points
                const Limits l = limitsFor(s.colorLimits[c], s.fields[plans[i].role[kRed + c]]);
                if (l.maximum - l.minimum > 255.0) header.declaredColorDepth = 16;
            }
    }
    const double colorMax = header.declaredColorDepth == 16 ? 65535.0 : 255.0;
    for (std::size_t i = 0; i < plans.size(); ++i) {
        ScanPlan& p = plans[i];
        const Scan& s = layout.scans[i];
        if ((header.attributes & kIntensity) && p.role[kIntensityValue] >= 0)
            p.intensity = normalizer(
                limitsFor(s.intensityLimits, s.fields[p.role[kIntensityValue]]), 65535.0);
        if ((header.attributes & kRgb) && (p.attributes & kRgb))
            for (int c = 0; c < 3; ++c)
                p.color[c] =
                    normalizer(limitsFor(s.colorLimits[c], s.fields[p.role[kRed + c]]), colorMax);
        ScanHeader sh;
        sh.name = s.name;
        sh.declaredPoints = s.records;
        sh.spherical = p.spherical;
        sh.pose = s.pose;
        for (const Field& f : s.fields) sh.fields.push_back(f.name);
        header.scans.push_back(std::move(sh));
    }
    return std::unique_ptr<PointReader>(std::make_unique<E57Reader>(
        std::move(pf), std::move(layout), std::move(plans), std::move(header),
        threads == 0 ? std::clamp(std::thread::hardware_concurrency(), 1u, 8u) : threads));
}

}  // namespace pcvr::cloud::detail
