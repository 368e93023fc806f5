// LASzip item decoders, written from the public description of LASzip's codecs:
//  - point-wise (formats 0-5, item version 2): every point is coded field after field, each
//    field predicted from the previous point (x/y from a running median of differences, z from
//    the last point of the same return level, GPS time as a multiple of the last difference).
//  - layered (formats 6-10, item version 3): the same predictions, but each field goes into its
//    own arithmetic-coded layer, per scanner channel context, so that a layer that never changes
//    within a chunk costs nothing. The items after POINT14 follow the channel the way LASzip's
//    own reader and writer do, which is not one context per channel (ItemContexts); checked
//    against LASzip's decode in tests/cloud/data.
// The first point of every chunk is stored raw; the decoders start from it.

#include "cloud/io/detail/LazCodec.h"

#include "cloud/io/detail/LasFormat.h"
#include "cloud/io/detail/LazCoder.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <memory>
#include <optional>
#include <utility>

namespace pcvr::cloud::detail::laz {
namespace {

using las::load;
using las::store;

// LASzip's encoder flushes so that its decoder ends exactly on the last byte of a stream; a
// decoder that ends elsewhere decoded something else: the stream is damaged. A few bytes of
// padding are tolerated from other writers.
constexpr std::size_t kEndSlack = 4;
std::string unread(std::size_t bytes) {
    return "decoding ended " + std::to_string(bytes) +
           " bytes before the end of the compressed data (damaged data)";
}

std::uint8_t fold(std::int32_t v) {
    return static_cast<std::uint8_t>(v < 0 ? v + 256 : (v > 255 ? v - 256 : v));
}
std::int32_t clamp255(std::int32_t v) {
    return v <= 0 ? 0 : (v >= 255 ? 255 : v);
}

/** Median of the last five values, updated in place (LASzip's StreamingMedian5). */
class Median5 {
  public:
    void add(std::int32_t v) {
        std::int32_t* x = mValues.data();
        if (mHigh) {
            if (v < x[2]) {
                x[4] = x[3];
                x[3] = x[2];
                if (v < x[0]) {
                    x[2] = x[1];
                    x[1] = x[0];
                    x[0] = v;
                } else if (v < x[1]) {
                    x[2] = x[1];
                    x[1] = v;
                } else {
                    x[2] = v;
                }
            } else {
                if (v < x[3]) {
                    x[4] = x[3];
                    x[3] = v;
                } else {
                    x[4] = v;
                }
                mHigh = false;
            }
        } else {
            if (x[2] < v) {
                x[0] = x[1];
                x[1] = x[2];
                if (x[4] < v) {
                    x[2] = x[3];
                    x[3] = x[4];
                    x[4] = v;
                } else if (x[3] < v) {
                    x[2] = x[3];
                    x[3] = v;
                } else {
                    x[2] = v;
                }
            } else {
                if (x[1] < v) {
                    x[0] = x[1];
                    x[1] = v;
                } else {
                    x[0] = v;
                }
                mHigh = true;
            }
        }
    }
    std::int32_t get() const { return mValues[2]; }

  private:
    std::array<std::int32_t, 5> mValues{};
    bool mHigh = true;
};

// Context tables of LASzip: the return map folds (number of returns n, return number r) into a
// context, the return level is the distance |n - r| (capped).
constexpr std::uint8_t kReturnMap[8][8] = {
    {15, 14, 13, 12, 11, 10, 9, 8},  {14, 0, 1, 3, 6, 10, 10, 9},
    {13, 1, 2, 4, 7, 11, 11, 10},    {12, 3, 4, 5, 8, 12, 12, 11},
    {11, 6, 7, 8, 9, 13, 13, 12},    {10, 10, 11, 12, 13, 14, 14, 13},
    {9, 10, 11, 12, 13, 14, 15, 14}, {8, 9, 10, 11, 12, 13, 14, 15},
};
constexpr std::uint8_t kReturnMap6[16][16] = {
    {0, 1, 2, 3, 4, 5, 3, 4, 4, 5, 5, 5, 5, 5, 5, 5},
    {1, 0, 1, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3},
    {2, 1, 2, 4, 4, 4, 4, 4, 4, 4, 4, 3, 3, 3, 3, 3},
    {3, 3, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {5, 3, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {3, 3, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4, 4},
    {4, 3, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4, 4},
    {5, 3, 4, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4, 4},
    {5, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 4, 4, 4, 4, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 4, 4, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 4, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 4},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5},
    {5, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5},
};
std::uint32_t returnLevel(std::uint32_t n, std::uint32_t r, std::uint32_t cap) {
    const std::uint32_t d = n > r ? n - r : r - n;
    return d < cap ? d : cap;
}
/** k with its lowest bit cleared, capped: the context that x's corrector size gives y and z. */
std::uint32_t kContext(std::uint32_t k, std::uint32_t cap) {
    return k < cap ? (k & ~1u) : cap;
}

// GPS time: a difference is coded as a multiple (-10..500) of the last one, or in full.
constexpr std::int32_t kGpsMulti = 500;
constexpr std::int32_t kGpsMultiMinus = -10;

std::array<std::uint16_t, 3> loadRgb(const unsigned char* at) {
    return {load<std::uint16_t>(at), load<std::uint16_t>(at + 2), load<std::uint16_t>(at + 4)};
}

/** t + d modulo 2^64: a GPS time's bits as an integer, which damaged data may drive past its
 *  range (a signed overflow would be undefined). */
inline std::int64_t wrappingAdd(std::int64_t t, std::int32_t d) {
    return static_cast<std::int64_t>(static_cast<std::uint64_t>(t) +
                                     static_cast<std::uint64_t>(static_cast<std::int64_t>(d)));
}

/** The GPS time state of LASzip: four sequences (for interleaved flight lines), each with its
 *  last time and last difference. version 2 (point-wise) and 3 (layered) differ only in the
 *  symbol codes of the escape cases. Decodes, or (layered) encodes: the encoder codes each time
 *  as the nearest multiple of the current sequence's last difference, or in full when the
 *  difference does not fit 32 bits; it never switches sequences, which the format allows but
 *  does not require. */
class GpsTimeCoder {
  public:
    GpsTimeCoder(bool layered, std::uint64_t first)
        : mLayered(layered),
          mCodeFull(layered ? kGpsMulti - kGpsMultiMinus + 1 : kGpsMulti - kGpsMultiMinus + 2),
          mMulti(layered ? kGpsMulti - kGpsMultiMinus + 5 : kGpsMulti - kGpsMultiMinus + 6),
          mZeroDiff(layered ? 5 : 6),
          mIc(32, 9) {
        mTime[0] = static_cast<std::int64_t>(first);
    }

    /** The next time: decoded, or target encoded (layered only). */
    template <class Coder>
    std::uint64_t code(Coder& coder, std::uint64_t target = 0) {
        // A switch to another sequence re-reads; bounded because each switch is one symbol.
        for (int guard = 0; guard < 64; ++guard) {
            if (step(coder, target)) break;
        }
        return static_cast<std::uint64_t>(mTime[mLast]);
    }

  private:
    // One coded step; false when it only switched the sequence and the time is still to come.
    template <class Coder>
    bool step(Coder& coder, std::uint64_t target) {
        // The encoder's difference to the current sequence, and whether it fits 32 bits.
        const auto want =
            static_cast<std::int64_t>(target - static_cast<std::uint64_t>(mTime[mLast]));
        const bool fits = want >= INT32_MIN && want <= INT32_MAX;
        const auto diffWant = static_cast<std::int32_t>(fits ? want : 0);
        if (mDiff[mLast] == 0) {
            const std::int32_t small = mLayered ? 0 : 1;  // "fits 32 bits"
            const auto multi = static_cast<std::int32_t>(
                coder.symbol(mZeroDiff, static_cast<std::uint32_t>(fits ? small : small + 1)));
            if (multi == small) {
                mDiff[mLast] = mIc.code(coder, 0, diffWant, 0);
                mTime[mLast] = wrappingAdd(mTime[mLast], mDiff[mLast]);
                mExtreme[mLast] = 0;
            } else if (multi == small + 1) {
                full(coder, target);
            } else if (multi > small + 1) {
                mLast = (mLast + static_cast<std::uint32_t>(multi - small - 1)) & 3;
                return false;
            }
            return true;
        }
        auto multi = static_cast<std::int32_t>(
            coder.symbol(mMulti, fits ? multiOf(diffWant) : static_cast<std::uint32_t>(mCodeFull)));
        if (multi == 1) {
            mTime[mLast] = wrappingAdd(mTime[mLast], mIc.code(coder, mDiff[mLast], diffWant, 1));
            mExtreme[mLast] = 0;
        } else if (multi < mCodeFull - (mLayered ? 0 : 1)) {
            // version 2 keeps one code (511) for "unchanged"; version 3 has none.
            std::int32_t diff;
            const std::int32_t last = mDiff[mLast];
            if (multi == 0) {
                diff = mIc.code(coder, 0, diffWant, 7);
                extreme(diff);
            } else if (multi < kGpsMulti) {
                diff = mIc.code(coder, mul(multi, last), diffWant, multi < 10 ? 2 : 3);
            } else if (multi == kGpsMulti) {
                diff = mIc.code(coder, mul(kGpsMulti, last), diffWant, 4);
                extreme(diff);
            } else {
                multi = kGpsMulti - multi;
                if (multi > kGpsMultiMinus) {
                    diff = mIc.code(coder, mul(multi, last), diffWant, 5);
                } else {
                    diff = mIc.code(coder, mul(kGpsMultiMinus, last), diffWant, 6);
                    extreme(diff);
                }
            }
            mTime[mLast] = wrappingAdd(mTime[mLast], diff);
        } else if (multi == mCodeFull) {
            full(coder, target);
        } else if (multi > mCodeFull) {
            mLast = (mLast + static_cast<std::uint32_t>(multi - mCodeFull)) & 3;
            return false;
        }
        return true;
    }
    // The layered symbol for a difference: the nearest multiple of the last one (LASzip's
    // choice), with the codes of 0, 1, 2-499, 500 and above, and -1 to -10 and below.
    std::uint32_t multiOf(std::int32_t diff) const {
        const double ratio = std::clamp(static_cast<double>(diff) / mDiff[mLast], -20.0, 600.0);
        const auto m = static_cast<std::int32_t>(ratio >= 0 ? ratio + 0.5 : ratio - 0.5);
        if (m >= 0) return static_cast<std::uint32_t>(std::min(m, kGpsMulti));
        return static_cast<std::uint32_t>(kGpsMulti - std::max(m, kGpsMultiMinus));
    }
    static std::int32_t mul(std::int32_t a, std::int32_t b) {
        return static_cast<std::int32_t>(static_cast<std::uint32_t>(a) *
                                         static_cast<std::uint32_t>(b));
    }
    void extreme(std::int32_t diff) {
        if (++mExtreme[mLast] > 3) {
            mDiff[mLast] = diff;
            mExtreme[mLast] = 0;
        }
    }
    // A new sequence: the upper 32 bits predicted from the current one, the lower ones raw.
    template <class Coder>
    void full(Coder& coder, std::uint64_t target) {
        mNext = (mNext + 1) & 3;
        const auto upper = static_cast<std::uint32_t>(mIc.code(
            coder, static_cast<std::int32_t>(static_cast<std::uint64_t>(mTime[mLast]) >> 32),
            static_cast<std::int32_t>(target >> 32), 8));
        const std::uint64_t t = (static_cast<std::uint64_t>(upper) << 32) |
                                coder.rawInt(static_cast<std::uint32_t>(target));
        mTime[mNext] = static_cast<std::int64_t>(t);
        mLast = mNext;
        mDiff[mLast] = 0;
        mExtreme[mLast] = 0;
    }

    bool mLayered;
    std::int32_t mCodeFull;
    SymbolModel mMulti, mZeroDiff;
    IntegerCoder mIc;
    std::uint32_t mLast = 0, mNext = 0;
    std::array<std::int64_t, 4> mTime{};
    std::array<std::int32_t, 4> mDiff{};
    std::array<std::int32_t, 4> mExtreme{};
};

/** A byte coded as the difference to a prediction (mod 256): decoded, or target encoded. */
template <class Coder>
std::uint32_t byteCorrected(Coder& coder, SymbolModel& m, std::int32_t pred, std::uint32_t target) {
    const std::uint32_t corr = (target - static_cast<std::uint32_t>(pred)) & 0xFF;
    return fold(static_cast<std::int32_t>(coder.symbol(m, corr)) + pred);
}

/** RGB as LASzip codes it: which bytes changed, low and high bytes of red, green and blue each
 *  predicted from the last colour plus red's change. Shared by RGB12 v2 and the RGB layer; the
 *  last colour is the caller's, since the layered items may predict from another context's. */
class RgbCoder {
  public:
    RgbCoder() : mByteUsed(128) {
        for (auto& m : mDiff) m.init(256);
    }
    /** Codes one colour predicted from l (red, green, blue) and sets l to it: decoding writes
     *  it to item, encoding reads it from item. */
    template <class Coder>
    void code(Coder& coder, std::array<std::uint16_t, 3>& l, unsigned char* item) {
        std::array<std::uint16_t, 3> t{};  // the colour to encode
        std::uint32_t want = 0;
        if constexpr (Coder::kEncodes) {
            t = loadRgb(item);
            for (int i = 0; i < 3; ++i) {
                want |= ((l[i] & 0xFF) != (t[i] & 0xFF) ? 1u : 0u) << (2 * i);
                want |= ((l[i] & 0xFF00) != (t[i] & 0xFF00) ? 2u : 0u) << (2 * i);
            }
            if (t[1] != t[0] || t[2] != t[0]) want |= 1u << 6;
        }
        std::array<std::uint16_t, 3> c{};
        const std::uint32_t sym = coder.symbol(mByteUsed, want);
        auto lo = [&](int i, std::int32_t pred) {
            return byteCorrected(coder, mDiff[i], pred, t[i / 2] & 0xFFu);
        };
        auto hi = [&](int i, std::int32_t pred) {
            return static_cast<std::uint16_t>(byteCorrected(coder, mDiff[i], pred, t[i / 2] >> 8)
                                              << 8);
        };
        c[0] = (sym & 1) ? lo(0, l[0] & 0xFF) : (l[0] & 0xFF);
        c[0] |= (sym & 2) ? hi(1, l[0] >> 8) : (l[0] & 0xFF00);
        if (sym & (1 << 6)) {
            std::int32_t diff = (c[0] & 0xFF) - (l[0] & 0xFF);
            c[1] = (sym & 4) ? lo(2, clamp255(diff + (l[1] & 0xFF))) : (l[1] & 0xFF);
            if (sym & 16) {
                diff = (diff + ((c[1] & 0xFF) - (l[1] & 0xFF))) / 2;
                c[2] = lo(4, clamp255(diff + (l[2] & 0xFF)));
            } else {
                c[2] = l[2] & 0xFF;
            }
            diff = (c[0] >> 8) - (l[0] >> 8);
            c[1] |= (sym & 8) ? hi(3, clamp255(diff + (l[1] >> 8))) : (l[1] & 0xFF00);
            if (sym & 32) {
                diff = (diff + ((c[1] >> 8) - (l[1] >> 8))) / 2;
                c[2] |= hi(5, clamp255(diff + (l[2] >> 8)));
            } else {
                c[2] |= l[2] & 0xFF00;
            }
        } else {
            c[1] = c[2] = c[0];
        }
        l = c;
        if constexpr (!Coder::kEncodes) std::memcpy(item, c.data(), 6);
    }

  private:
    SymbolModel mByteUsed;
    std::array<SymbolModel, 6> mDiff;
};

// ---------------------------------------------------------------------------------------------
// Point-wise items (version 2)

class PointwiseItem {
  public:
    virtual ~PointwiseItem() = default;
    virtual void read(ArithmeticDecoder& dec, unsigned char* item) = 0;
};

/** X, Y, Z, intensity, return and class bytes, scan angle, user data, point source (20 bytes). */
class Point10v2 final : public PointwiseItem {
  public:
    explicit Point10v2(const unsigned char* first)
        : mChanged(64), mIntensity(16, 4), mPointSource(16), mDx(32, 2), mDy(32, 22), mZ(32, 20) {
        mScanAngle[0].init(256);
        mScanAngle[1].init(256);
        std::memcpy(mLast.data(), first, 20);
        mLast[12] = mLast[13] = 0;  // intensity is predicted from zero, not from the raw point
    }

    void read(ArithmeticDecoder& dec, unsigned char* item) override {
        unsigned char* l = mLast.data();
        const std::uint32_t changed = dec.decodeSymbol(mChanged);
        std::uint32_t r, n, m, lv;
        auto contexts = [&] {
            r = l[14] & 7;
            n = (l[14] >> 3) & 7;
            m = kReturnMap[n][r];
            lv = returnLevel(n, r, 7);
        };
        if (changed) {
            if (changed & 32)
                l[14] = static_cast<unsigned char>(dec.decodeSymbol(lazy(mBitByte, l[14])));
            contexts();
            if (changed & 16) {
                const auto v = static_cast<std::uint16_t>(
                    mIntensity.decompress(dec, mLastIntensity[m], m < 3 ? m : 3));
                mLastIntensity[m] = v;
                store(l + 12, v);
            } else {
                store(l + 12, mLastIntensity[m]);
            }
            if (changed & 8)
                l[15] = static_cast<unsigned char>(dec.decodeSymbol(lazy(mClass, l[15])));
            if (changed & 4) {
                const std::uint32_t dir = (l[14] >> 6) & 1;
                l[16] = fold(static_cast<std::int32_t>(dec.decodeSymbol(mScanAngle[dir])) + l[16]);
            }
            if (changed & 2)
                l[17] = static_cast<unsigned char>(dec.decodeSymbol(lazy(mUserData, l[17])));
            if (changed & 1) {
                const auto v = static_cast<std::uint16_t>(
                    mPointSource.decompress(dec, load<std::uint16_t>(l + 18)));
                store(l + 18, v);
            }
        } else {
            contexts();
        }
        const std::int32_t dx = mDx.decompress(dec, mXDiff[m].get(), n == 1);
        store(l, static_cast<std::int32_t>(static_cast<std::uint32_t>(load<std::int32_t>(l)) +
                                           static_cast<std::uint32_t>(dx)));
        mXDiff[m].add(dx);
        const std::int32_t dy =
            mDy.decompress(dec, mYDiff[m].get(), (n == 1) + kContext(mDx.k(), 20));
        store(l + 4,
              static_cast<std::int32_t>(static_cast<std::uint32_t>(load<std::int32_t>(l + 4)) +
                                        static_cast<std::uint32_t>(dy)));
        mYDiff[m].add(dy);
        const std::int32_t z =
            mZ.decompress(dec, mLastHeight[lv], (n == 1) + kContext((mDx.k() + mDy.k()) / 2, 18));
        store(l + 8, z);
        mLastHeight[lv] = z;
        std::memcpy(item, l, 20);
    }

  private:
    // Byte models per previous byte value, made on first use (most files use a handful).
    static SymbolModel& lazy(std::array<std::unique_ptr<SymbolModel>, 256>& models, unsigned v) {
        auto& m = models[v];
        if (!m) m = std::make_unique<SymbolModel>(256);
        return *m;
    }

    std::array<unsigned char, 20> mLast{};
    std::array<std::uint16_t, 16> mLastIntensity{};
    std::array<Median5, 16> mXDiff, mYDiff;
    std::array<std::int32_t, 8> mLastHeight{};
    SymbolModel mChanged;
    std::array<SymbolModel, 2> mScanAngle;
    std::array<std::unique_ptr<SymbolModel>, 256> mBitByte, mClass, mUserData;
    IntegerCoder mIntensity, mPointSource, mDx, mDy, mZ;
};

class GpsTime11v2 final : public PointwiseItem {
  public:
    explicit GpsTime11v2(const unsigned char* first) : mGps(false, load<std::uint64_t>(first)) {}
    void read(ArithmeticDecoder& dec, unsigned char* item) override { store(item, mGps.code(dec)); }

  private:
    GpsTimeCoder mGps;
};

class Rgb12v2 final : public PointwiseItem {
  public:
    explicit Rgb12v2(const unsigned char* first) : mLast(loadRgb(first)) {}
    void read(ArithmeticDecoder& dec, unsigned char* item) override { mRgb.code(dec, mLast, item); }

  private:
    RgbCoder mRgb;
    std::array<std::uint16_t, 3> mLast;
};

/** Extra bytes: each byte the last value plus a coded difference. */
class Byte10v2 final : public PointwiseItem {
  public:
    Byte10v2(const unsigned char* first, std::size_t n) : mLast(first, first + n), mModels(n) {
        for (auto& m : mModels) m.init(256);
    }
    void read(ArithmeticDecoder& dec, unsigned char* item) override {
        for (std::size_t i = 0; i < mLast.size(); ++i) {
            mLast[i] = fold(mLast[i] + static_cast<std::int32_t>(dec.decodeSymbol(mModels[i])));
            item[i] = mLast[i];
        }
    }

  private:
    std::vector<unsigned char> mLast;
    std::vector<SymbolModel> mModels;
};

// Point-wise items of LASzip 1.x (version 1): simpler contexts, a median of three for x/y, z
// predicted from the last z, GPS time as a multiple of the last difference.

class Point10v1 final : public PointwiseItem {
  public:
    explicit Point10v1(const unsigned char* first)
        : mChanged(64),
          mDx(32),
          mDy(32, 20),
          mZ(32, 20),
          mIntensity(16),
          mScanAngle(8, 2),
          mPointSource(16) {
        std::memcpy(mLast.data(), first, 20);
    }

    void read(ArithmeticDecoder& dec, unsigned char* item) override {
        unsigned char* l = mLast.data();
        const std::int32_t dx = mDx.decompress(dec, median3(mXDiff));
        store(l, static_cast<std::int32_t>(static_cast<std::uint32_t>(load<std::int32_t>(l)) +
                                           static_cast<std::uint32_t>(dx)));
        std::uint32_t k = mDx.k();
        const std::int32_t dy = mDy.decompress(dec, median3(mYDiff), k < 19 ? k : 19);
        store(l + 4,
              static_cast<std::int32_t>(static_cast<std::uint32_t>(load<std::int32_t>(l + 4)) +
                                        static_cast<std::uint32_t>(dy)));
        k = (k + mDy.k()) / 2;
        store(l + 8, mZ.decompress(dec, load<std::int32_t>(l + 8), k < 19 ? k : 19));
        const std::uint32_t changed = dec.decodeSymbol(mChanged);
        if (changed & 32)
            store(l + 12, static_cast<std::uint16_t>(
                              mIntensity.decompress(dec, load<std::uint16_t>(l + 12))));
        if (changed & 16) l[14] = byteSymbol(dec, mBitByte, l[14]);
        if (changed & 8) l[15] = byteSymbol(dec, mClass, l[15]);
        if (changed & 4)
            l[16] = static_cast<unsigned char>(mScanAngle.decompress(dec, l[16], k < 3));
        if (changed & 2) l[17] = byteSymbol(dec, mUserData, l[17]);
        if (changed & 1)
            store(l + 18, static_cast<std::uint16_t>(
                              mPointSource.decompress(dec, load<std::uint16_t>(l + 18))));
        mXDiff[mIncr] = dx;
        mYDiff[mIncr] = dy;
        mIncr = (mIncr + 1) % 3;
        std::memcpy(item, l, 20);
    }

  private:
    static std::int32_t median3(const std::array<std::int32_t, 3>& d) {
        if (d[0] < d[1]) return d[1] < d[2] ? d[1] : (d[0] < d[2] ? d[2] : d[0]);
        return d[0] < d[2] ? d[0] : (d[1] < d[2] ? d[2] : d[1]);
    }
    static unsigned char byteSymbol(ArithmeticDecoder& dec,
                                    std::array<std::unique_ptr<SymbolModel>, 256>& models,
                                    unsigned v) {
        auto& m = models[v];
        if (!m) m = std::make_unique<SymbolModel>(256);
        return static_cast<unsigned char>(dec.decodeSymbol(*m));
    }

    std::array<unsigned char, 20> mLast{};
    std::array<std::int32_t, 3> mXDiff{}, mYDiff{};
    int mIncr = 0;
    SymbolModel mChanged;
    std::array<std::unique_ptr<SymbolModel>, 256> mBitByte, mClass, mUserData;
    IntegerCoder mDx, mDy, mZ, mIntensity, mScanAngle, mPointSource;
};

class GpsTime11v1 final : public PointwiseItem {
  public:
    explicit GpsTime11v1(const unsigned char* first)
        : mMulti(kMultiMax), mZeroDiff(3), mIc(32, 6), mTime(load<std::int64_t>(first)) {}

    void read(ArithmeticDecoder& dec, unsigned char* item) override {
        if (mDiff == 0) {
            const std::uint32_t multi = dec.decodeSymbol(mZeroDiff);
            if (multi == 1) {
                mDiff = mIc.decompress(dec, 0, 0);
                mTime = wrappingAdd(mTime, mDiff);
            } else if (multi == 2) {
                mTime = static_cast<std::int64_t>(readInt64(dec));
            }
        } else {
            const auto multi = static_cast<std::int32_t>(dec.decodeSymbol(mMulti));
            if (multi < kMultiMax - 2) {
                std::int32_t diff;
                if (multi == 1) {
                    diff = mIc.decompress(dec, mDiff, 1);
                    mDiff = diff;
                    mExtreme = 0;
                } else if (multi == 0) {
                    diff = mIc.decompress(dec, mDiff / 4, 2);
                    extreme(diff);
                } else {
                    const std::int32_t pred = static_cast<std::int32_t>(
                        static_cast<std::uint32_t>(multi) * static_cast<std::uint32_t>(mDiff));
                    diff = mIc.decompress(dec, pred, multi < 10 ? 3 : multi < 50 ? 4 : 5);
                    if (multi == kMultiMax - 3) extreme(diff);
                }
                mTime = wrappingAdd(mTime, diff);
            } else if (multi < kMultiMax - 1) {
                mTime = static_cast<std::int64_t>(readInt64(dec));
            }
        }
        store(item, mTime);
    }

  private:
    static constexpr std::int32_t kMultiMax = 512;
    static std::uint64_t readInt64(ArithmeticDecoder& dec) {
        const std::uint64_t lower = dec.readInt();
        return (static_cast<std::uint64_t>(dec.readInt()) << 32) | lower;
    }
    void extreme(std::int32_t diff) {
        if (++mExtreme > 3) {
            mDiff = diff;
            mExtreme = 0;
        }
    }

    SymbolModel mMulti, mZeroDiff;
    IntegerCoder mIc;
    std::int64_t mTime;
    std::int32_t mDiff = 0;
    std::int32_t mExtreme = 0;
};

class Rgb12v1 final : public PointwiseItem {
  public:
    explicit Rgb12v1(const unsigned char* first) : mByteUsed(64), mIc(8, 6) {
        std::memcpy(mLast.data(), first, 6);
    }
    void read(ArithmeticDecoder& dec, unsigned char* item) override {
        const std::uint32_t sym = dec.decodeSymbol(mByteUsed);
        for (std::uint32_t c = 0; c < 3; ++c) {
            const std::uint16_t l = mLast[c];
            const std::uint32_t lo =
                (sym & (1u << (2 * c)))
                    ? static_cast<std::uint32_t>(mIc.decompress(dec, l & 0xFF, 2 * c)) & 0xFF
                    : (l & 0xFF);
            const std::uint32_t hi =
                (sym & (1u << (2 * c + 1)))
                    ? (static_cast<std::uint32_t>(mIc.decompress(dec, l >> 8, 2 * c + 1)) & 0xFF)
                          << 8
                    : (l & 0xFF00);
            mLast[c] = static_cast<std::uint16_t>(lo | hi);
        }
        std::memcpy(item, mLast.data(), 6);
    }

  private:
    SymbolModel mByteUsed;
    IntegerCoder mIc;
    std::array<std::uint16_t, 3> mLast{};
};

class Byte10v1 final : public PointwiseItem {
  public:
    Byte10v1(const unsigned char* first, std::size_t n)
        : mLast(first, first + n), mIc(8, static_cast<std::uint32_t>(n)) {}
    void read(ArithmeticDecoder& dec, unsigned char* item) override {
        for (std::size_t i = 0; i < mLast.size(); ++i) {
            mLast[i] = static_cast<unsigned char>(
                mIc.decompress(dec, mLast[i], static_cast<std::uint32_t>(i)));
            item[i] = mLast[i];
        }
    }

  private:
    std::vector<unsigned char> mLast;
    IntegerCoder mIc;
};

std::string decodePointwise(const Laszip& laszip, std::size_t recordLength,
                            const unsigned char* data, std::size_t size, std::size_t points,
                            unsigned char* out) {
    if (size < recordLength) return "the chunk is shorter than its first, raw point";
    std::memcpy(out, data, recordLength);
    if (points == 1) return {};
    std::vector<std::unique_ptr<PointwiseItem>> items;
    std::vector<std::size_t> offsets;
    std::size_t at = 0;
    for (const Item& it : laszip.items) {
        const unsigned char* first = out + at;
        const bool v1 = it.version == 1;
        switch (it.type) {
            case kItemPoint10:
                items.push_back(v1 ? std::unique_ptr<PointwiseItem>(new Point10v1(first))
                                   : std::make_unique<Point10v2>(first));
                break;
            case kItemGpsTime11:
                items.push_back(v1 ? std::unique_ptr<PointwiseItem>(new GpsTime11v1(first))
                                   : std::make_unique<GpsTime11v2>(first));
                break;
            case kItemRgb12:
                items.push_back(v1 ? std::unique_ptr<PointwiseItem>(new Rgb12v1(first))
                                   : std::make_unique<Rgb12v2>(first));
                break;
            default:
                items.push_back(v1 ? std::unique_ptr<PointwiseItem>(new Byte10v1(first, it.size))
                                   : std::make_unique<Byte10v2>(first, it.size));
                break;
        }
        offsets.push_back(at);
        at += it.size;
    }
    ArithmeticDecoder dec(data + recordLength, size - recordLength);
    for (std::size_t p = 1; p < points; ++p) {
        unsigned char* rec = out + p * recordLength;
        for (std::size_t i = 0; i < items.size(); ++i) items[i]->read(dec, rec + offsets[i]);
    }
    if (dec.overrun()) return "compressed data ends before the chunk's last point";
    if (dec.remaining() > kEndSlack) return unread(dec.remaining());
    return {};
}

// ---------------------------------------------------------------------------------------------
// Layered items (version 3)

/** The fields of a LAS 1.4 point record (formats 6-10, first 30 bytes) as the layers code them. */
struct Point14 {
    std::int32_t x = 0, y = 0, z = 0;
    std::uint16_t intensity = 0;
    std::uint32_t returnNumber = 0, numberOfReturns = 0;
    std::uint32_t classFlags = 0, scannerChannel = 0, scanDirection = 0, edge = 0;
    std::uint32_t classification = 0, userData = 0;
    std::int16_t scanAngle = 0;
    std::uint16_t pointSource = 0;
    std::uint64_t gpsTime = 0;
    bool gpsTimeChanged = false;

    static Point14 parse(const unsigned char* r) {
        Point14 p;
        p.x = load<std::int32_t>(r);
        p.y = load<std::int32_t>(r + 4);
        p.z = load<std::int32_t>(r + 8);
        p.intensity = load<std::uint16_t>(r + 12);
        p.returnNumber = r[14] & 15;
        p.numberOfReturns = r[14] >> 4;
        p.classFlags = r[15] & 15;
        p.scannerChannel = (r[15] >> 4) & 3;
        p.scanDirection = (r[15] >> 6) & 1;
        p.edge = r[15] >> 7;
        p.classification = r[16];
        p.userData = r[17];
        p.scanAngle = load<std::int16_t>(r + 18);
        p.pointSource = load<std::uint16_t>(r + 20);
        p.gpsTime = load<std::uint64_t>(r + 22);
        return p;
    }
    void write(unsigned char* r) const {
        store(r, x);
        store(r + 4, y);
        store(r + 8, z);
        store(r + 12, intensity);
        r[14] = static_cast<unsigned char>((returnNumber & 15) | (numberOfReturns << 4));
        r[15] = static_cast<unsigned char>(classFlags | (scannerChannel << 4) |
                                           (scanDirection << 6) | (edge << 7));
        r[16] = static_cast<unsigned char>(classification);
        r[17] = static_cast<unsigned char>(userData);
        store(r + 18, scanAngle);
        store(r + 20, pointSource);
        store(r + 22, gpsTime);
    }
};

/** One layer being decoded: its bytes and a decoder over them, live only when it has bytes. */
struct DecodeLayer {
    const unsigned char* data = nullptr;
    std::uint32_t size = 0;
    ArithmeticDecoder coder;
    bool live() const { return size != 0; }
    void start() {
        if (size) coder.init(data, size);
    }
};

/** One layer being encoded: live when its field changes within the chunk; a dead layer is
 *  written as 0 bytes, and the decoder keeps the chunk's first value, as LASzip's does. */
struct EncodeLayer {
    bool on = false;
    ArithmeticEncoder coder;
    bool live() const { return on; }
    void start() {}
};

/** The models of one scanner channel: a channel's points predict only from that channel. */
struct Point14Context {
    explicit Point14Context(const Point14& from)
        : last(from),
          scannerChannel(3),
          returnNumberGpsSame(13),
          dx(32, 2),
          dy(32, 22),
          dz(32, 20),
          intensity(16, 4),
          scanAngle(16, 2),
          pointSource(16),
          gps(true, from.gpsTime) {
        for (auto& m : changed) m.init(128);
        lastIntensity.fill(from.intensity);
        lastZ.fill(from.z);
        last.gpsTimeChanged = false;
    }

    Point14 last;
    std::array<std::uint16_t, 8> lastIntensity{};
    std::array<Median5, 12> xDiff, yDiff;
    std::array<std::int32_t, 8> lastZ{};
    std::array<SymbolModel, 8> changed;
    SymbolModel scannerChannel, returnNumberGpsSame;
    std::array<std::unique_ptr<SymbolModel>, 16> numberOfReturns, returnNumber;
    IntegerCoder dx, dy, dz;
    std::array<std::unique_ptr<SymbolModel>, 64> classification, flags, userData;
    IntegerCoder intensity, scanAngle, pointSource;
    GpsTimeCoder gps;
};

SymbolModel& lazyModel(std::unique_ptr<SymbolModel>& m, std::uint32_t symbols) {
    if (!m) m = std::make_unique<SymbolModel>(symbols);
    return *m;
}

/** POINT14 v3: nine layers (returns and XY, Z, class, flags, intensity, scan angle, user data,
 *  point source, GPS time). Sets the scanner channel context the other items follow. Layer is
 *  DecodeLayer (code() writes the point to its record) or EncodeLayer (code() reads it). */
template <class Layer>
class Point14v3 {
  public:
    using Coder = decltype(Layer::coder);
    static constexpr int kLayers = 9;
    enum { kXY, kZ, kClass, kFlags, kIntensity, kScanAngle, kUserData, kPointSource, kGps };

    std::array<Layer, kLayers> layers;

    void start(const unsigned char* first) {
        for (Layer& l : layers) l.start();
        const Point14 p = Point14::parse(first);
        mCurrent = mItemContext = p.scannerChannel;
        mContexts[mCurrent].emplace(p);
    }
    /** The context the items after POINT14 follow for the point last coded (see ItemContexts):
     *  its channel where it changed the channel, else 0; the first point's own channel. */
    std::uint32_t itemContext() const { return mItemContext; }

    void code(unsigned char* item) {
        Coder& coder = layers[kXY].coder;
        Point14 t;  // the point to encode
        if constexpr (Coder::kEncodes) t = Point14::parse(item);
        Point14Context* c = &*mContexts[mCurrent];
        Point14* l = &c->last;
        // Context from the last point: first (1) / last (2) return, and whether its time changed.
        std::uint32_t lpr = (l->returnNumber == 1 ? 1 : 0) +
                            (l->returnNumber >= l->numberOfReturns ? 2 : 0) +
                            (l->gpsTimeChanged ? 4 : 0);
        std::uint32_t want = 0;
        if constexpr (Coder::kEncodes) want = changes(t, l);
        const std::uint32_t changed = coder.symbol(c->changed[lpr], want);
        mItemContext = 0;
        if (changed & (1 << 6)) {
            const std::uint32_t diff =
                coder.symbol(c->scannerChannel, (t.scannerChannel + 3 - mCurrent) % 4);
            const std::uint32_t channel = (mCurrent + diff + 1) % 4;
            if (!mContexts[channel]) mContexts[channel].emplace(*l);
            mCurrent = mItemContext = channel;
            c = &*mContexts[mCurrent];
            l = &c->last;
            l->scannerChannel = channel;
        }
        const bool pointSourceChanged = (changed & (1 << 5)) != 0;
        const bool gpsChanged = (changed & (1 << 4)) != 0;
        const bool scanAngleChanged = (changed & (1 << 3)) != 0;

        const std::uint32_t lastN = l->numberOfReturns;
        const std::uint32_t lastR = l->returnNumber;
        std::uint32_t n = lastN;
        if (changed & (1 << 2)) {
            n = coder.symbol(lazyModel(c->numberOfReturns[lastN], 16), t.numberOfReturns);
            l->numberOfReturns = n;
        }
        std::uint32_t r = lastR;
        switch (changed & 3) {
            case 0:
                break;
            case 1:
                r = (lastR + 1) % 16;
                break;
            case 2:
                r = (lastR + 15) % 16;
                break;
            default:
                if (gpsChanged)
                    r = coder.symbol(lazyModel(c->returnNumber[lastR], 16), t.returnNumber);
                else
                    r = (lastR +
                         coder.symbol(c->returnNumberGpsSame, (t.returnNumber + 30 - lastR) % 16) +
                         2) %
                        16;
        }
        l->returnNumber = r;

        const std::uint32_t m = kReturnMap6[n][r];
        const std::uint32_t lv = returnLevel(n, r, 7);
        const std::uint32_t cpr = (r == 1 ? 2 : 0) + (r >= n ? 1 : 0);
        const std::uint32_t xy = (m << 1) | (gpsChanged ? 1 : 0);

        const std::int32_t dx = c->dx.code(coder, c->xDiff[xy].get(), delta(t.x, l->x), n == 1);
        l->x = static_cast<std::int32_t>(static_cast<std::uint32_t>(l->x) +
                                         static_cast<std::uint32_t>(dx));
        c->xDiff[xy].add(dx);
        const std::int32_t dy = c->dy.code(coder, c->yDiff[xy].get(), delta(t.y, l->y),
                                           (n == 1) + kContext(c->dx.k(), 20));
        l->y = static_cast<std::int32_t>(static_cast<std::uint32_t>(l->y) +
                                         static_cast<std::uint32_t>(dy));
        c->yDiff[xy].add(dy);

        if (layers[kZ].live()) {
            const std::uint32_t k = (c->dx.k() + c->dy.k()) / 2;
            l->z = c->dz.code(layers[kZ].coder, c->lastZ[lv], t.z, (n == 1) + kContext(k, 18));
            c->lastZ[lv] = l->z;
        }
        if (layers[kClass].live()) {
            const std::uint32_t ccc = ((l->classification & 0x1F) << 1) + (cpr == 3 ? 1 : 0);
            l->classification = layers[kClass].coder.symbol(lazyModel(c->classification[ccc], 256),
                                                            t.classification);
        }
        if (layers[kFlags].live()) {
            const std::uint32_t lastFlags =
                (l->edge << 5) | (l->scanDirection << 4) | l->classFlags;
            const std::uint32_t f =
                layers[kFlags].coder.symbol(lazyModel(c->flags[lastFlags], 64),
                                            (t.edge << 5) | (t.scanDirection << 4) | t.classFlags);
            l->edge = (f >> 5) & 1;
            l->scanDirection = (f >> 4) & 1;
            l->classFlags = f & 0x0F;
        }
        if (layers[kIntensity].live()) {
            const std::uint32_t at = (cpr << 1) | (gpsChanged ? 1 : 0);
            const auto v = static_cast<std::uint16_t>(c->intensity.code(
                layers[kIntensity].coder, c->lastIntensity[at], t.intensity, cpr));
            c->lastIntensity[at] = v;
            l->intensity = v;
        }
        if (layers[kScanAngle].live() && scanAngleChanged)
            l->scanAngle = static_cast<std::int16_t>(
                c->scanAngle.code(layers[kScanAngle].coder, l->scanAngle, t.scanAngle, gpsChanged));
        if (layers[kUserData].live())
            l->userData = layers[kUserData].coder.symbol(
                lazyModel(c->userData[l->userData / 4], 256), t.userData);
        if (layers[kPointSource].live() && pointSourceChanged)
            l->pointSource = static_cast<std::uint16_t>(
                c->pointSource.code(layers[kPointSource].coder, l->pointSource, t.pointSource));
        if (layers[kGps].live() && gpsChanged)
            l->gpsTime = c->gps.code(layers[kGps].coder, t.gpsTime);

        if constexpr (!Coder::kEncodes) l->write(item);
        l->gpsTimeChanged = gpsChanged;
    }

    /** Encoding: which layers a chunk of records (the first one included) needs; XY always. */
    void markLive(const unsigned char* records, std::size_t points, std::size_t recordLength) {
        layers[kXY].on = true;
        const Point14 f = Point14::parse(records);
        for (std::size_t i = 1; i < points; ++i) {
            const Point14 p = Point14::parse(records + i * recordLength);
            layers[kZ].on |= p.z != f.z;
            layers[kClass].on |= p.classification != f.classification;
            layers[kFlags].on |= p.classFlags != f.classFlags ||
                                 p.scanDirection != f.scanDirection || p.edge != f.edge;
            layers[kIntensity].on |= p.intensity != f.intensity;
            layers[kScanAngle].on |= p.scanAngle != f.scanAngle;
            layers[kUserData].on |= p.userData != f.userData;
            layers[kPointSource].on |= p.pointSource != f.pointSource;
            layers[kGps].on |= p.gpsTime != f.gpsTime;
        }
    }

  private:
    static std::int32_t delta(std::int32_t to, std::int32_t from) {
        return static_cast<std::int32_t>(static_cast<std::uint32_t>(to) -
                                         static_cast<std::uint32_t>(from));
    }
    // The changed bits that code t after l: compared with the last values of the context t's
    // channel switches to (l's own for a channel not seen yet, which starts from l).
    std::uint32_t changes(const Point14& t, const Point14* l) const {
        std::uint32_t bits = 0;
        if (t.scannerChannel != mCurrent) {
            bits |= 1u << 6;
            if (mContexts[t.scannerChannel]) l = &mContexts[t.scannerChannel]->last;
        }
        if (t.pointSource != l->pointSource) bits |= 1u << 5;
        if (t.gpsTime != l->gpsTime) bits |= 1u << 4;
        if (t.scanAngle != l->scanAngle) bits |= 1u << 3;
        if (t.numberOfReturns != l->numberOfReturns) bits |= 1u << 2;
        const std::uint32_t r = l->returnNumber;
        if (t.returnNumber == (r + 1) % 16)
            bits |= 1;
        else if (t.returnNumber == (r + 15) % 16)
            bits |= 2;
        else if (t.returnNumber != r)
            bits |= 3;
        return bits;
    }

    std::array<std::optional<Point14Context>, 4> mContexts;
    std::uint32_t mCurrent = 0, mItemContext = 0;
};

/** The scanner channel contexts of the items after POINT14 (colour, NIR, extra bytes), switched
 *  the way LASzip's reader and writer (and laz-perf, which mimics them) switch them, which the
 *  bytes of every such file follow:
 *  - the context an item is given is the point's scanner channel only on a point where POINT14
 *    decoded a change of channel, and channel 0 on every other point (the chunk's first point
 *    gives its own channel);
 *  - on a switch to a context that exists, that one point uses the new context's models but
 *    predicts from, and updates, the last values of the context it switches from;
 *  - a new context starts from the last values of the context it switches from.
 *  Context holds the models and `last`, the values the next point predicts from. */
template <class Context>
class ItemContexts {
  public:
    template <class... Args>
    void start(std::uint32_t context, Args&&... args) {
        for (auto& c : mContexts) c.reset();
        mCurrent = context;
        mContexts[context].emplace(std::forward<Args>(args)...);
    }
    /** The context whose models code this point, and the one whose last values it predicts
     *  from and updates. */
    std::pair<Context*, Context*> follow(std::uint32_t context) {
        Context* from = &*mContexts[mCurrent];
        if (context == mCurrent) return {from, from};
        mCurrent = context;
        if (mContexts[context]) return {&*mContexts[context], from};
        mContexts[context].emplace(from->last);
        return {&*mContexts[context], &*mContexts[context]};
    }

  private:
    std::array<std::optional<Context>, 4> mContexts;
    std::uint32_t mCurrent = 0;
};

/** RGB14 / RGBNIR14 v3: colour (and NIR) layers, with one model set per context. */
template <class Layer>
class Rgb14v3 {
  public:
    using Coder = decltype(Layer::coder);
    explicit Rgb14v3(bool nir) : mNir(nir) {}
    Layer rgb, nir;

    void start(const unsigned char* first, std::uint32_t context) {
        rgb.start();
        nir.start();
        std::array<std::uint16_t, 4> last{};
        for (int i = 0; i < (mNir ? 4 : 3); ++i) last[i] = load<std::uint16_t>(first + 2 * i);
        mContexts.start(context, last);
    }
    void code(unsigned char* item, std::uint32_t context) {
        const std::pair<Context*, Context*> to = mContexts.follow(context);
        Context* const models = to.first;
        std::array<std::uint16_t, 4>& l = to.second->last;
        std::array<std::uint16_t, 3> colour{l[0], l[1], l[2]};
        if (rgb.live()) models->rgb.code(rgb.coder, colour, item);
        std::copy(colour.begin(), colour.end(), l.begin());
        if constexpr (!Coder::kEncodes)
            for (int i = 0; i < 3; ++i) store(item + 2 * i, colour[i]);
        if (!mNir) return;
        if (nir.live()) {
            std::uint16_t t = 0;  // the NIR to encode
            std::uint32_t want = 0;
            if constexpr (Coder::kEncodes) {
                t = load<std::uint16_t>(item + 6);
                want = ((t & 0xFF) != (l[3] & 0xFF) ? 1u : 0u) |
                       ((t & 0xFF00) != (l[3] & 0xFF00) ? 2u : 0u);
            }
            const std::uint32_t sym = nir.coder.symbol(models->nirUsed, want);
            std::uint16_t v = (sym & 1)
                                  ? static_cast<std::uint16_t>(byteCorrected(
                                        nir.coder, models->nirDiff[0], l[3] & 0xFF, t & 0xFFu))
                                  : (l[3] & 0xFF);
            v |= (sym & 2)
                     ? static_cast<std::uint16_t>(
                           byteCorrected(nir.coder, models->nirDiff[1], l[3] >> 8, t >> 8) << 8)
                     : (l[3] & 0xFF00);
            l[3] = v;
        }
        if constexpr (!Coder::kEncodes) store(item + 6, l[3]);
    }

    /** Encoding: whether the chunk's colour (and NIR) change; at is the item's offset. */
    void markLive(const unsigned char* records, std::size_t points, std::size_t recordLength,
                  std::size_t at) {
        for (std::size_t i = 1; i < points; ++i) {
            const unsigned char* p = records + i * recordLength + at;
            rgb.on |= std::memcmp(p, records + at, 6) != 0;
            if (mNir) nir.on |= std::memcmp(p + 6, records + at + 6, 2) != 0;
        }
    }

  private:
    struct Context {
        explicit Context(const std::array<std::uint16_t, 4>& from) : last(from), nirUsed(4) {
            nirDiff[0].init(256);
            nirDiff[1].init(256);
        }
        std::array<std::uint16_t, 4> last;  ///< red, green, blue, NIR
        RgbCoder rgb;
        SymbolModel nirUsed;
        std::array<SymbolModel, 2> nirDiff;
    };
    bool mNir;
    ItemContexts<Context> mContexts;
};

/** BYTE14 v3: each extra byte its own layer. */
template <class Layer>
class Byte14v3 {
  public:
    using Coder = decltype(Layer::coder);
    explicit Byte14v3(std::size_t n) : layers(n), mN(n) {}
    std::vector<Layer> layers;

    void start(const unsigned char* first, std::uint32_t context) {
        for (Layer& l : layers) l.start();
        mContexts.start(context, std::vector<unsigned char>(first, first + mN));
    }
    void code(unsigned char* item, std::uint32_t context) {
        const std::pair<Context*, Context*> to = mContexts.follow(context);
        std::vector<unsigned char>& last = to.second->last;
        for (std::size_t i = 0; i < mN; ++i) {
            if (layers[i].live())
                last[i] = static_cast<unsigned char>(byteCorrected(
                    layers[i].coder, to.first->models[i], last[i], Coder::kEncodes ? item[i] : 0u));
            if constexpr (!Coder::kEncodes) item[i] = last[i];
        }
    }

    /** Encoding: which extra bytes change within the chunk; at is the item's offset. */
    void markLive(const unsigned char* records, std::size_t points, std::size_t recordLength,
                  std::size_t at) {
        for (std::size_t i = 1; i < points; ++i)
            for (std::size_t b = 0; b < mN; ++b)
                layers[b].on |= records[i * recordLength + at + b] != records[at + b];
    }

  private:
    struct Context {
        explicit Context(const std::vector<unsigned char>& from) : last(from), models(from.size()) {
            for (auto& m : models) m.init(256);
        }
        std::vector<unsigned char> last;
        std::vector<SymbolModel> models;
    };
    std::size_t mN;
    ItemContexts<Context> mContexts;
};

/** The items of a layered chunk (POINT14, then colour, then extra bytes) and their layers in
 *  the order a chunk lists their sizes and bytes. Holds pointers into itself: not movable. */
template <class Layer>
struct LayeredItems {
    explicit LayeredItems(const Laszip& laszip) {
        std::size_t off = 0;
        for (const Item& it : laszip.items) {
            if (it.type == kItemPoint14) {
                for (Layer& l : point.layers) all.push_back(&l);
            } else if (it.type == kItemRgb14 || it.type == kItemRgbNir14) {
                rgb.emplace(it.type == kItemRgbNir14);
                rgbAt = off;
                all.push_back(&rgb->rgb);
                if (it.type == kItemRgbNir14) all.push_back(&rgb->nir);
            } else {
                extra.emplace(it.size);
                extraAt = off;
                for (Layer& l : extra->layers) all.push_back(&l);
            }
            off += it.size;
        }
    }
    LayeredItems(const LayeredItems&) = delete;
    LayeredItems& operator=(const LayeredItems&) = delete;

    void start(const unsigned char* first) {
        point.start(first);
        if (rgb) rgb->start(first + rgbAt, point.itemContext());
        if (extra) extra->start(first + extraAt, point.itemContext());
    }
    void code(unsigned char* record) {
        point.code(record);
        if (rgb) rgb->code(record + rgbAt, point.itemContext());
        if (extra) extra->code(record + extraAt, point.itemContext());
    }

    Point14v3<Layer> point;
    std::optional<Rgb14v3<Layer>> rgb;
    std::optional<Byte14v3<Layer>> extra;
    std::vector<Layer*> all;
    std::size_t rgbAt = 0, extraAt = 0;
};

std::string decodeLayered(const Laszip& laszip, std::size_t recordLength, const unsigned char* data,
                          std::size_t size, std::size_t points, unsigned char* out) {
    if (size < recordLength) return "the chunk is shorter than its first, raw point";
    std::memcpy(out, data, recordLength);
    std::size_t at = recordLength;
    auto u32 = [&](std::uint32_t& v) {
        if (size - at < 4) return false;
        v = load<std::uint32_t>(data + at);
        at += 4;
        return true;
    };
    std::uint32_t count = 0;
    if (!u32(count)) return "the chunk ends inside its point count";
    if (count != points)
        return "the chunk says it holds " + std::to_string(count) + " points, the chunk table " +
               std::to_string(points);

    // Layer sizes of every item, in item order, then the layers' bytes in the same order.
    LayeredItems<DecodeLayer> items(laszip);
    const std::vector<DecodeLayer*>& all = items.all;
    for (DecodeLayer* l : all)
        if (!u32(l->size)) return "the chunk ends inside its table of layer sizes";
    for (std::size_t i = 0; i < all.size(); ++i) {
        if (all[i]->size > size - at)
            return "layer " + std::to_string(i) + " (" + std::to_string(all[i]->size) +
                   " bytes) runs past the end of the chunk";
        all[i]->data = data + at;
        at += all[i]->size;
    }
    if (points == 1) return {};
    if (!items.point.layers[Point14v3<DecodeLayer>::kXY].live())
        return "the chunk has no coordinate layer";

    items.start(out);
    for (std::size_t p = 1; p < points; ++p) items.code(out + p * recordLength);
    for (std::size_t i = 0; i < all.size(); ++i)
        if (all[i]->live() && all[i]->coder.overrun())
            return "layer " + std::to_string(i) + " ends before the chunk's last point";
    for (std::size_t i = 0; i < all.size(); ++i)
        if (all[i]->live() && all[i]->coder.remaining() > kEndSlack)
            return "layer " + std::to_string(i) + ": " + unread(all[i]->coder.remaining());
    return {};
}

void encodeLayered(const Laszip& laszip, std::size_t recordLength, const unsigned char* records,
                   std::size_t points, std::vector<unsigned char>& out) {
    // The first point raw, the point count, each layer's size, then the layers' bytes.
    out.insert(out.end(), records, records + recordLength);
    const auto u32 = [&out](std::uint32_t v) {
        unsigned char b[4];
        store(b, v);
        out.insert(out.end(), b, b + 4);
    };
    u32(static_cast<std::uint32_t>(points));
    LayeredItems<EncodeLayer> items(laszip);
    items.point.markLive(records, points, recordLength);
    if (items.rgb) items.rgb->markLive(records, points, recordLength, items.rgbAt);
    if (items.extra) items.extra->markLive(records, points, recordLength, items.extraAt);
    items.start(records);
    // The items read the point they encode from a record they may not write: a copy.
    std::vector<unsigned char> record(recordLength);
    for (std::size_t p = 1; p < points; ++p) {
        std::memcpy(record.data(), records + p * recordLength, recordLength);
        items.code(record.data());
    }
    for (EncodeLayer* l : items.all) {
        if (l->on) l->coder.done();
        u32(static_cast<std::uint32_t>(l->coder.bytes().size()));
    }
    for (const EncodeLayer* l : items.all)
        out.insert(out.end(), l->coder.bytes().begin(), l->coder.bytes().end());
}

}  // namespace

std::string itemName(std::uint16_t type) {
    switch (type) {
        case kItemByte:
            return "BYTE";
        case kItemPoint10:
            return "POINT10";
        case kItemGpsTime11:
            return "GPSTIME11";
        case kItemRgb12:
            return "RGB12";
        case kItemWavePacket13:
            return "WAVEPACKET13";
        case kItemPoint14:
            return "POINT14";
        case kItemRgb14:
            return "RGB14";
        case kItemRgbNir14:
            return "RGBNIR14";
        case kItemWavePacket14:
            return "WAVEPACKET14";
        case kItemByte14:
            return "BYTE14";
        default:
            return "item type " + std::to_string(type);
    }
}

std::string parseLaszip(const unsigned char* data, std::size_t size, Laszip& out) {
    constexpr std::size_t kFixed = 34;
    if (size < kFixed)
        return "LASzip VLR of " + std::to_string(size) + " bytes is shorter than its " +
               std::to_string(kFixed) + "-byte fixed part";
    out.compressor = load<std::uint16_t>(data);
    out.coder = load<std::uint16_t>(data + 2);
    out.versionMajor = data[4];
    out.versionMinor = data[5];
    out.versionRevision = load<std::uint16_t>(data + 6);
    out.options = load<std::uint32_t>(data + 8);
    out.chunkSize = load<std::uint32_t>(data + 12);
    const std::size_t count = load<std::uint16_t>(data + 32);
    if (size < kFixed + 6 * count)
        return "LASzip VLR lists " + std::to_string(count) + " items but holds " +
               std::to_string(size) + " bytes (" + std::to_string(kFixed + 6 * count) + " needed)";
    out.items.clear();
    for (std::size_t i = 0; i < count; ++i) {
        const unsigned char* p = data + kFixed + 6 * i;
        out.items.push_back(
            {load<std::uint16_t>(p), load<std::uint16_t>(p + 2), load<std::uint16_t>(p + 4)});
    }
    return {};
}

namespace {

/** The items a point format's records are coded with, in order (extra bytes aside). */
std::vector<std::uint16_t> itemsOf(int pointFormat) {
    switch (pointFormat) {
        case 0:
            return {kItemPoint10};
        case 1:
            return {kItemPoint10, kItemGpsTime11};
        case 2:
            return {kItemPoint10, kItemRgb12};
        case 3:
            return {kItemPoint10, kItemGpsTime11, kItemRgb12};
        case 4:
            return {kItemPoint10, kItemGpsTime11, kItemWavePacket13};
        case 5:
            return {kItemPoint10, kItemGpsTime11, kItemRgb12, kItemWavePacket13};
        case 6:
            return {kItemPoint14};
        case 7:
            return {kItemPoint14, kItemRgb14};
        case 8:
            return {kItemPoint14, kItemRgbNir14};
        case 9:
            return {kItemPoint14, kItemWavePacket14};
        case 10:
            return {kItemPoint14, kItemRgbNir14, kItemWavePacket14};
        default:
            return {};
    }
}

}  // namespace

std::string checkSupported(const Laszip& laszip, int pointFormat, std::size_t recordLength) {
    if (laszip.coder != 0)
        return "LASzip coder " + std::to_string(laszip.coder) +
               " is unknown (0, arithmetic, is defined)";
    const bool layered = laszip.compressor == kCompressorLayeredChunked;
    if (laszip.compressor != kCompressorPointwiseChunked &&
        laszip.compressor != kCompressorPointwise && !layered)
        return "LASzip compressor " + std::to_string(laszip.compressor) + " is unknown";
    if (laszip.items.empty()) return "LASzip VLR lists no items";
    std::size_t total = 0;
    for (std::size_t i = 0; i < laszip.items.size(); ++i) {
        const Item& it = laszip.items[i];
        const std::string name = itemName(it.type) + " version " + std::to_string(it.version);
        total += it.size;
        std::size_t want = 0;
        bool ok = false;
        const bool pointwiseVersion = it.version == 1 || it.version == 2;
        switch (it.type) {
            case kItemPoint10:
                want = 20, ok = !layered && i == 0 && pointwiseVersion;
                break;
            case kItemGpsTime11:
                want = 8, ok = !layered && pointwiseVersion;
                break;
            case kItemRgb12:
                want = 6, ok = !layered && pointwiseVersion;
                break;
            case kItemByte:
                ok = !layered && pointwiseVersion && it.size > 0;
                break;
            case kItemPoint14:
                want = 30, ok = layered && i == 0 && it.version == 3;
                break;
            case kItemRgb14:
                want = 6, ok = layered && it.version == 3;
                break;
            case kItemRgbNir14:
                want = 8, ok = layered && it.version == 3;
                break;
            case kItemByte14:
                ok = layered && it.version == 3 && it.size > 0;
                break;
            default:
                break;
        }
        if (!ok)
            return "LASzip item " + name + (i == 0 ? "" : " at position " + std::to_string(i)) +
                   " is not supported with compressor " + std::to_string(laszip.compressor) +
                   " (yet)";
        if (want && it.size != want)
            return "LASzip item " + name + " has size " + std::to_string(it.size) + ", not " +
                   std::to_string(want);
    }
    // The items must be the format's, then at most one extra-bytes item: the record layout and
    // the layered decoder (one object per item kind) rely on it.
    const std::vector<std::uint16_t> expected = itemsOf(pointFormat);
    const std::uint16_t extra = pointFormat >= 6 ? kItemByte14 : kItemByte;
    bool matches =
        laszip.items.size() == expected.size() ||
        (laszip.items.size() == expected.size() + 1 && laszip.items.back().type == extra);
    for (std::size_t i = 0; matches && i < expected.size(); ++i)
        matches = laszip.items[i].type == expected[i];
    if (!matches) {
        std::string listed;
        for (const Item& it : laszip.items)
            listed += (listed.empty() ? "" : ", ") + itemName(it.type);
        return "LASzip items (" + listed + ") are not those of point format " +
               std::to_string(pointFormat);
    }
    if (total != recordLength)
        return "LASzip items cover " + std::to_string(total) + " bytes of the " +
               std::to_string(recordLength) + "-byte point record";
    return {};
}

Laszip layeredFor(int pointFormat, std::size_t recordLength, std::uint32_t chunkSize) {
    Laszip z;
    z.compressor = kCompressorLayeredChunked;
    z.versionMajor = 3;
    z.versionMinor = 4;
    z.versionRevision = 3;
    z.chunkSize = chunkSize;
    std::size_t own = 30;
    z.items.push_back({kItemPoint14, 30, 3});
    if (pointFormat == 7) {
        z.items.push_back({kItemRgb14, 6, 3});
        own += 6;
    } else if (pointFormat == 8) {
        z.items.push_back({kItemRgbNir14, 8, 3});
        own += 8;
    }
    if (recordLength > own)
        z.items.push_back({kItemByte14, static_cast<std::uint16_t>(recordLength - own), 3});
    return z;
}

std::vector<unsigned char> laszipBytes(const Laszip& z) {
    std::vector<unsigned char> b(34 + 6 * z.items.size(), 0);
    store(b.data(), z.compressor);
    store(b.data() + 2, z.coder);
    b[4] = z.versionMajor;
    b[5] = z.versionMinor;
    store(b.data() + 6, z.versionRevision);
    store(b.data() + 8, z.options);
    store(b.data() + 12, z.chunkSize);
    // Number of and offset to the "special EVLRs": -1, none (what LASzip writes).
    store(b.data() + 16, std::int64_t{-1});
    store(b.data() + 24, std::int64_t{-1});
    store(b.data() + 32, static_cast<std::uint16_t>(z.items.size()));
    for (std::size_t i = 0; i < z.items.size(); ++i) {
        unsigned char* p = b.data() + 34 + 6 * i;
        store(p, z.items[i].type);
        store(p + 2, z.items[i].size);
        store(p + 4, z.items[i].version);
    }
    return b;
}

void encodeChunk(const Laszip& laszip, std::size_t recordLength, const unsigned char* records,
                 std::size_t points, std::vector<unsigned char>& out) {
    encodeLayered(laszip, recordLength, records, points, out);
}

std::vector<unsigned char> chunkTable(const std::vector<ChunkEntry>& chunks, bool variable) {
    std::vector<unsigned char> out(8);
    store(out.data(), std::uint32_t{0});
    store(out.data() + 4, static_cast<std::uint32_t>(chunks.size()));
    ArithmeticEncoder enc;
    IntegerCoder ic(32, 2);
    std::uint32_t lastPoints = 0, lastBytes = 0;
    for (const ChunkEntry& c : chunks) {
        if (variable)
            ic.compress(enc, static_cast<std::int32_t>(lastPoints),
                        static_cast<std::int32_t>(c.points), 0);
        ic.compress(enc, static_cast<std::int32_t>(lastBytes), static_cast<std::int32_t>(c.bytes),
                    1);
        lastPoints = c.points;
        lastBytes = c.bytes;
    }
    enc.done();
    out.insert(out.end(), enc.bytes().begin(), enc.bytes().end());
    return out;
}

std::string decodeChunk(const Laszip& laszip, std::size_t recordLength, const unsigned char* data,
                        std::size_t size, std::size_t points, unsigned char* out) {
    if (laszip.compressor == kCompressorLayeredChunked)
        return decodeLayered(laszip, recordLength, data, size, points, out);
    return decodePointwise(laszip, recordLength, data, size, points, out);
}

}  // namespace pcvr::cloud::detail::laz
