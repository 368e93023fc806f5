#pragma once
// The entropy coder of LASzip (LAZ), written from its public description: a 32-bit range
// (arithmetic) decoder and encoder after Amir Said's FastAC, the adaptive bit and symbol models
// both share, and the integer coder that codes a corrector to a prediction as a bit-length class
// plus low bits. Everything here works on in-memory buffers; decoding past the end of its buffer
// yields zeros and sets overrun(), which the callers turn into a "damaged chunk" error.
//
// Both coders offer the same calls (symbol, bit, raw, rawInt, each given the value to code and
// returning the value coded), so that an item's coding is written once as a template over the
// coder: decoding ignores the value passed and returns what the stream holds, encoding writes the
// value passed and returns it (kEncodes tells the two apart where an item must compute what to
// code from the point it encodes).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace pcvr::cloud::detail::laz {

inline constexpr std::uint32_t kMinLength = 0x01000000u;  // renormalise below 2^24
inline constexpr std::uint32_t kMaxLength = 0xFFFFFFFFu;
inline constexpr int kBitLengthShift = 13;  // bit model probabilities in 1/2^13
inline constexpr std::uint32_t kBitMaxCount = 1u << kBitLengthShift;
inline constexpr int kSymbolLengthShift = 15;  // symbol model distributions in 1/2^15
inline constexpr std::uint32_t kSymbolMaxCount = 1u << kSymbolLengthShift;

/** Adaptive binary model: counts zeros, re-estimates the probability on a growing cycle. */
class BitModel {
  public:
    BitModel() { reset(); }
    void reset() {
        mBit0Count = 1;
        mBitCount = 2;
        mBit0Prob = 1u << (kBitLengthShift - 1);
        mUpdateCycle = mBitsUntilUpdate = 4;
    }

  private:
    friend class ArithmeticDecoder;
    friend class ArithmeticEncoder;
    void update() {
        if ((mBitCount += mUpdateCycle) > kBitMaxCount) {
            mBitCount = (mBitCount + 1) >> 1;
            mBit0Count = (mBit0Count + 1) >> 1;
            if (mBit0Count == mBitCount) ++mBitCount;
        }
        const std::uint32_t scale = 0x80000000u / mBitCount;
        mBit0Prob = (mBit0Count * scale) >> (31 - kBitLengthShift);
        mUpdateCycle = (5 * mUpdateCycle) >> 2;
        if (mUpdateCycle > 64) mUpdateCycle = 64;
        mBitsUntilUpdate = mUpdateCycle;
    }

    std::uint32_t mBit0Count, mBitCount, mBit0Prob, mUpdateCycle, mBitsUntilUpdate;
};

/** Adaptive model over symbols 0..n-1; models of more than 16 symbols keep a lookup table that
 *  narrows the search for the decoded symbol. */
class SymbolModel {
  public:
    explicit SymbolModel(std::uint32_t symbols = 2) { init(symbols); }
    void init(std::uint32_t symbols) {
        mSymbols = symbols;
        mLastSymbol = symbols - 1;
        if (symbols > 16) {
            std::uint32_t tableBits = 3;
            while (symbols > (1u << (tableBits + 2))) ++tableBits;
            mTableSize = 1u << tableBits;
            mTableShift = kSymbolLengthShift - tableBits;
        } else {
            mTableSize = mTableShift = 0;
        }
        // One allocation: distribution, counts, then the decoder table (if any).
        mData.assign(2 * symbols + (mTableSize ? mTableSize + 2 : 0), 0);
        std::fill(mData.begin() + symbols, mData.begin() + 2 * symbols, 1u);
        mTotalCount = 0;
        mUpdateCycle = symbols;
        update();
        mSymbolsUntilUpdate = mUpdateCycle = (symbols + 6) >> 1;
    }
    std::uint32_t symbols() const { return mSymbols; }

  private:
    friend class ArithmeticDecoder;
    friend class ArithmeticEncoder;
    void update() {
        if ((mTotalCount += mUpdateCycle) > kSymbolMaxCount) {
            mTotalCount = 0;
            for (std::uint32_t k = 0; k < mSymbols; ++k)
                mTotalCount += (count(k) = (count(k) + 1) >> 1);
        }
        const std::uint32_t scale = 0x80000000u / mTotalCount;
        std::uint32_t sum = 0;
        if (mTableSize == 0) {
            for (std::uint32_t k = 0; k < mSymbols; ++k) {
                dist(k) = (scale * sum) >> (31 - kSymbolLengthShift);
                sum += count(k);
            }
        } else {
            std::uint32_t s = 0;
            for (std::uint32_t k = 0; k < mSymbols; ++k) {
                dist(k) = (scale * sum) >> (31 - kSymbolLengthShift);
                sum += count(k);
                const std::uint32_t w = dist(k) >> mTableShift;
                while (s < w) table(++s) = k - 1;
            }
            table(0) = 0;
            while (s <= mTableSize) table(++s) = mSymbols - 1;
        }
        mUpdateCycle = (5 * mUpdateCycle) >> 2;
        const std::uint32_t maxCycle = (mSymbols + 6) << 3;
        if (mUpdateCycle > maxCycle) mUpdateCycle = maxCycle;
        mSymbolsUntilUpdate = mUpdateCycle;
    }

    std::uint32_t& dist(std::uint32_t k) { return mData[k]; }
    std::uint32_t& count(std::uint32_t k) { return mData[mSymbols + k]; }
    std::uint32_t& table(std::uint32_t i) { return mData[2 * mSymbols + i]; }

    std::vector<std::uint32_t> mData;
    std::uint32_t mSymbols = 0, mLastSymbol = 0, mTableSize = 0, mTableShift = 0;
    std::uint32_t mTotalCount = 0, mUpdateCycle = 0, mSymbolsUntilUpdate = 0;
};

/** Range decoder over [data, data + size). */
class ArithmeticDecoder {
  public:
    ArithmeticDecoder() = default;
    ArithmeticDecoder(const unsigned char* data, std::size_t size) { init(data, size); }

    /** Starts decoding at data: the first four bytes seed the value. */
    void init(const unsigned char* data, std::size_t size) {
        mAt = data;
        mEnd = data + size;
        mOverrun = 0;
        mLength = kMaxLength;
        mValue = 0;
        for (int i = 0; i < 4; ++i) mValue = (mValue << 8) | byte();
    }
    /** True when decoding needed bytes past the end of the buffer (a damaged or cut stream). */
    bool overrun() const { return mOverrun != 0; }
    /** Bytes of the buffer not yet read. */
    std::size_t remaining() const { return static_cast<std::size_t>(mEnd - mAt); }

    static constexpr bool kEncodes = false;
    /** The coder-uniform calls (see the file comment): the value argument is ignored. */
    std::uint32_t symbol(SymbolModel& m, std::uint32_t) { return decodeSymbol(m); }
    std::uint32_t bit(BitModel& m, std::uint32_t) { return decodeBit(m); }
    std::uint32_t raw(std::uint32_t bits, std::uint32_t) { return readBits(bits); }
    std::uint32_t rawInt(std::uint32_t) { return readInt(); }

    std::uint32_t decodeBit(BitModel& m) {
        const std::uint32_t x = m.mBit0Prob * (mLength >> kBitLengthShift);
        std::uint32_t sym;
        if (mValue < x) {
            sym = 0;
            mLength = x;
            ++m.mBit0Count;
        } else {
            sym = 1;
            mValue -= x;
            mLength -= x;
        }
        if (mLength < kMinLength) renormalise();
        if (--m.mBitsUntilUpdate == 0) m.update();
        return sym;
    }

    std::uint32_t decodeSymbol(SymbolModel& m) {
        std::uint32_t sym, x, y = mLength;
        if (m.mTableSize) {
            mLength >>= kSymbolLengthShift;
            const std::uint32_t dv = mValue / mLength;
            std::uint32_t t = dv >> m.mTableShift;
            if (t > m.mTableSize) t = m.mTableSize;  // only on damaged input
            sym = m.table(t);
            std::uint32_t n = m.table(t + 1) + 1;
            while (n > sym + 1) {
                const std::uint32_t k = (sym + n) >> 1;
                if (m.dist(k) > dv)
                    n = k;
                else
                    sym = k;
            }
            x = m.dist(sym) * mLength;
            if (sym != m.mLastSymbol) y = m.dist(sym + 1) * mLength;
        } else {
            x = sym = 0;
            mLength >>= kSymbolLengthShift;
            std::uint32_t n = m.mSymbols;
            std::uint32_t k = n >> 1;
            do {
                const std::uint32_t z = mLength * m.dist(k);
                if (z > mValue) {
                    n = k;
                    y = z;
                } else {
                    sym = k;
                    x = z;
                }
            } while ((k = (sym + n) >> 1) != sym);
        }
        mValue -= x;
        mLength = y - x;
        if (mLength < kMinLength) renormalise();
        ++m.count(sym);
        if (--m.mSymbolsUntilUpdate == 0) m.update();
        return sym;
    }

    /** bits (1-32) raw bits, most significant part first for more than 19. */
    std::uint32_t readBits(std::uint32_t bits) {
        if (bits > 19) {
            const std::uint32_t lower = readShort();
            const std::uint32_t upper = readBits(bits - 16);
            return (upper << 16) | lower;
        }
        mLength >>= bits;
        const std::uint32_t sym = mValue / mLength;
        mValue -= mLength * sym;
        if (mLength < kMinLength) renormalise();
        return sym;
    }
    std::uint32_t readShort() {
        mLength >>= 16;
        const std::uint32_t sym = mValue / mLength;
        mValue -= mLength * sym;
        if (mLength < kMinLength) renormalise();
        return sym & 0xFFFFu;
    }
    std::uint32_t readInt() {
        const std::uint32_t lower = readShort();
        const std::uint32_t upper = readShort();
        return (upper << 16) | lower;
    }

  private:
    std::uint32_t byte() {
        if (mAt < mEnd) return *mAt++;
        ++mOverrun;
        return 0;
    }
    void renormalise() {
        do {
            mValue = (mValue << 8) | byte();
        } while ((mLength <<= 8) < kMinLength);
    }

    const unsigned char* mAt = nullptr;
    const unsigned char* mEnd = nullptr;
    std::uint32_t mOverrun = 0;
    std::uint32_t mValue = 0;
    std::uint32_t mLength = kMaxLength;
};

/** Range encoder into a growing buffer: the inverse of ArithmeticDecoder, with the carry that
 *  a growing base pushes into bytes already written. done() flushes so that a decoder over the
 *  bytes ends exactly on their last byte. */
class ArithmeticEncoder {
  public:
    static constexpr bool kEncodes = true;

    /** The bytes written so far; complete after done(). */
    const std::vector<unsigned char>& bytes() const { return mOut; }

    void encodeBit(BitModel& m, std::uint32_t sym) {
        const std::uint32_t x = m.mBit0Prob * (mLength >> kBitLengthShift);
        if (sym == 0) {
            mLength = x;
            ++m.mBit0Count;
        } else {
            advance(x);
            mLength -= x;
        }
        if (mLength < kMinLength) renormalise();
        if (--m.mBitsUntilUpdate == 0) m.update();
    }

    void encodeSymbol(SymbolModel& m, std::uint32_t sym) {
        std::uint32_t x;
        if (sym == m.mLastSymbol) {
            x = m.dist(sym) * (mLength >> kSymbolLengthShift);
            advance(x);
            mLength -= x;
        } else {
            mLength >>= kSymbolLengthShift;
            x = m.dist(sym) * mLength;
            advance(x);
            mLength = m.dist(sym + 1) * mLength - x;
        }
        if (mLength < kMinLength) renormalise();
        ++m.count(sym);
        if (--m.mSymbolsUntilUpdate == 0) m.update();
    }

    /** bits (1-32) raw bits of value, the low 16 first for more than 19. */
    void writeBits(std::uint32_t bits, std::uint32_t value) {
        if (bits > 19) {
            writeShort(value & 0xFFFFu);
            value >>= 16;
            bits -= 16;
        }
        mLength >>= bits;
        advance(value * mLength);
        if (mLength < kMinLength) renormalise();
    }
    void writeShort(std::uint32_t value) {
        mLength >>= 16;
        advance(value * mLength);
        if (mLength < kMinLength) renormalise();
    }
    void writeInt(std::uint32_t value) {
        writeShort(value & 0xFFFFu);
        writeShort(value >> 16);
    }

    std::uint32_t symbol(SymbolModel& m, std::uint32_t s) {
        encodeSymbol(m, s);
        return s;
    }
    std::uint32_t bit(BitModel& m, std::uint32_t b) {
        encodeBit(m, b);
        return b;
    }
    std::uint32_t raw(std::uint32_t bits, std::uint32_t v) {
        writeBits(bits, v);
        return v;
    }
    std::uint32_t rawInt(std::uint32_t v) {
        writeInt(v);
        return v;
    }

    /** Ends the stream: the last bytes of the base, then the zeros the decoder's four-byte
     *  look-ahead reads (LASzip's flush, so that LASzip's decoder reads the bytes the same). */
    void done() {
        const std::uint32_t before = mBase;
        bool anotherByte = true;
        if (mLength > 2 * kMinLength) {
            mBase += kMinLength;
            mLength = kMinLength >> 1;
        } else {
            mBase += kMinLength >> 1;
            mLength = kMinLength >> 9;
            anotherByte = false;
        }
        if (before > mBase) carry();
        renormalise();
        mOut.push_back(0);
        mOut.push_back(0);
        if (anotherByte) mOut.push_back(0);
    }

  private:
    void advance(std::uint32_t x) {
        const std::uint32_t before = mBase;
        mBase += x;
        if (before > mBase) carry();
    }
    // The base overflowed: add one to the bytes written, through any run of 0xFF.
    void carry() {
        std::size_t i = mOut.size();
        while (i > 0 && mOut[i - 1] == 0xFF) mOut[--i] = 0;
        if (i > 0) ++mOut[i - 1];
    }
    void renormalise() {
        do {
            mOut.push_back(static_cast<unsigned char>(mBase >> 24));
            mBase <<= 8;
        } while ((mLength <<= 8) < kMinLength);
    }

    std::vector<unsigned char> mOut;
    std::uint32_t mBase = 0;
    std::uint32_t mLength = kMaxLength;
};

/** Codes integers as prediction + corrector. The corrector's bit length k (0-32) is coded with
 *  a per-context model; its value with a model per k (up to bitsHigh bits) plus raw low bits.
 *  k of the last call (k()) is context for the coordinates that follow it. One object either
 *  decodes or encodes a stream, never both (its models adapt to what it codes). */
class IntegerCoder {
  public:
    IntegerCoder() = default;
    explicit IntegerCoder(std::uint32_t bits, std::uint32_t contexts = 1,
                          std::uint32_t bitsHigh = 8, std::uint32_t range = 0) {
        init(bits, contexts, bitsHigh, range);
    }

    void init(std::uint32_t bits, std::uint32_t contexts, std::uint32_t bitsHigh = 8,
              std::uint32_t range = 0) {
        mBitsHigh = bitsHigh;
        if (range) {
            mCorrBits = 0;
            mCorrRange = range;
            while (range) {
                range >>= 1;
                ++mCorrBits;
            }
            if (mCorrRange == (1u << (mCorrBits - 1))) --mCorrBits;
            mCorrMin = -static_cast<std::int32_t>(mCorrRange / 2);
        } else if (bits && bits < 32) {
            mCorrBits = bits;
            mCorrRange = 1u << bits;
            mCorrMin = -static_cast<std::int32_t>(mCorrRange / 2);
        } else {
            mCorrBits = 32;
            mCorrRange = 0;
            mCorrMin = INT32_MIN;
        }
        // Models are made on first use: a fresh model is what an initialised one would be, and
        // most contexts and corrector sizes never occur in a chunk (cheap chunk starts).
        mBits.clear();
        mBits.resize(contexts);
        mCorrector0.reset();
        mCorrector.clear();
        mCorrector.resize(mCorrBits + 1);  // slot 0 unused: k = 0 codes through the bit model
        mK = 0;
    }

    std::int32_t decompress(ArithmeticDecoder& dec, std::int32_t pred, std::uint32_t context = 0) {
        std::uint32_t real = static_cast<std::uint32_t>(pred) +
                             static_cast<std::uint32_t>(readCorrector(dec, bits(context)));
        // Wrap into the corrector's range (no-op for 32 bits, where the range is 0).
        if (static_cast<std::int32_t>(real) < 0)
            real += mCorrRange;
        else if (real >= mCorrRange)
            real -= mCorrRange;
        return static_cast<std::int32_t>(real);
    }
    /** Encodes real as a correction of pred (the inverse of decompress). */
    void compress(ArithmeticEncoder& enc, std::int32_t pred, std::int32_t real,
                  std::uint32_t context = 0) {
        // The corrector wrapped into [min, min + range): what decompress wraps back.
        auto corr = static_cast<std::int32_t>(static_cast<std::uint32_t>(real) -
                                              static_cast<std::uint32_t>(pred));
        if (mCorrRange) {
            const std::int32_t max = mCorrMin + static_cast<std::int32_t>(mCorrRange) - 1;
            if (corr < mCorrMin)
                corr += static_cast<std::int32_t>(mCorrRange);
            else if (corr > max)
                corr -= static_cast<std::int32_t>(mCorrRange);
        }
        writeCorrector(enc, corr, bits(context));
    }
    /** The coder-uniform call: decodes, or encodes real; returns the value coded. */
    std::int32_t code(ArithmeticDecoder& dec, std::int32_t pred, std::int32_t,
                      std::uint32_t context = 0) {
        return decompress(dec, pred, context);
    }
    std::int32_t code(ArithmeticEncoder& enc, std::int32_t pred, std::int32_t real,
                      std::uint32_t context = 0) {
        compress(enc, pred, real, context);
        return real;
    }
    std::uint32_t k() const { return mK; }

  private:
    void writeCorrector(ArithmeticEncoder& enc, std::int32_t c, SymbolModel& bitsModel) {
        // The tightest interval [-(2^k - 1), 2^k] that holds c.
        std::uint32_t c1 =
            c <= 0 ? 0u - static_cast<std::uint32_t>(c) : static_cast<std::uint32_t>(c) - 1u;
        mK = 0;
        while (c1) {
            c1 >>= 1;
            ++mK;
        }
        enc.encodeSymbol(bitsModel, mK);
        if (mK == 0) {
            enc.encodeBit(mCorrector0, static_cast<std::uint32_t>(c));
            return;
        }
        if (mK >= 32) return;  // c is the range's minimum, which k = 32 alone stands for
        // Negatives move up by 2^k - 1, positives down by 1: k bits of interval position.
        std::uint32_t v = c < 0 ? static_cast<std::uint32_t>(c) + ((1u << mK) - 1u)
                                : static_cast<std::uint32_t>(c) - 1u;
        if (mK <= mBitsHigh) {
            enc.encodeSymbol(corrector(mK), v);
        } else {
            const std::uint32_t low = mK - mBitsHigh;
            enc.encodeSymbol(corrector(mK), v >> low);
            enc.writeBits(low, v & ((1u << low) - 1u));
        }
    }

    std::int32_t readCorrector(ArithmeticDecoder& dec, SymbolModel& bitsModel) {
        mK = dec.decodeSymbol(bitsModel);
        if (mK == 0) return static_cast<std::int32_t>(dec.decodeBit(mCorrector0));
        if (mK >= 32) return mCorrMin;
        std::int64_t c;
        if (mK <= mBitsHigh) {
            c = dec.decodeSymbol(corrector(mK));
        } else {
            const std::uint32_t low = mK - mBitsHigh;
            c = dec.decodeSymbol(corrector(mK));
            c = (c << low) | dec.readBits(low);
        }
        // Values 2^(k-1) .. 2^k - 1 stand for themselves + 1; smaller ones for negatives.
        if (c >= (std::int64_t{1} << (mK - 1)))
            c += 1;
        else
            c -= (std::int64_t{1} << mK) - 1;
        return static_cast<std::int32_t>(c);
    }

    SymbolModel& bits(std::uint32_t context) {
        std::optional<SymbolModel>& m = mBits[context];
        if (!m) m.emplace(mCorrBits + 1);
        return *m;
    }
    SymbolModel& corrector(std::uint32_t k) {
        std::optional<SymbolModel>& m = mCorrector[k];
        if (!m) m.emplace(k <= mBitsHigh ? (1u << k) : (1u << mBitsHigh));
        return *m;
    }

    std::vector<std::optional<SymbolModel>> mBits;
    BitModel mCorrector0;
    std::vector<std::optional<SymbolModel>> mCorrector;
    std::uint32_t mBitsHigh = 8, mCorrBits = 0, mCorrRange = 0, mK = 0;
    std::int32_t mCorrMin = 0;
};

}  // namespace pcvr::cloud::detail::laz
