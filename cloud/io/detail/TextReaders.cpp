// Text point formats: Leica PTS and PTX, and delimited XYZ/CSV/TXT. All stream line by line
// through a fixed buffer; blank lines are skipped everywhere.
//
// Attribute mapping (the formats fix few units, so these are this reader's conventions):
// - PTS intensity is -2048..2047 by the Leica convention; it is mapped linearly onto 0..65535,
//   u = round((i + 2048) * 65535 / 4095), so -2048 -> 0, 0 -> 32776, 2047 -> 65535; values outside
//   the range are clamped.
// - PTX intensity is normalised 0..1; it is scaled to 0..65535 and clamped.
// - XYZ/CSV intensity, colour and classification are taken as written, rounded to the nearest
//   integer and clamped to 0..65535 (classification 0..255). 16-bit colours written as floats
//   ("41728.000") keep their value.
// - Colour depth is never declared (0): 8 or 16 is detected from the values.

#include "cloud/io/detail/Readers.h"
#include "cloud/io/detail/TextParse.h"

#include <array>
#include <optional>
#include <span>

namespace pcvr::cloud::detail {
namespace {

/** One point as parsed, before it is appended to a chunk. */
struct Sample {
    glm::dvec3 position{0.0};
    std::uint16_t intensity = 0;
    glm::u16vec3 rgb{0};
    std::uint8_t classification = 0;
    glm::vec3 normal{0.0f};
};

void append(PointChunk& out, const Sample& s) {
    out.position.push_back(s.position);
    if (out.has(kIntensity)) out.intensity.push_back(s.intensity);
    if (out.has(kRgb)) out.rgb.push_back(s.rgb);
    if (out.has(kClassification)) out.classification.push_back(s.classification);
    if (out.has(kNormal)) out.normal.push_back(s.normal);
}

/** The non-blank lines of a text file. */
class Lines {
  public:
    Status open(const std::filesystem::path& file) { return mIn.open(file); }
    /** Moves to the next non-blank line; false at the end of the file. */
    Result<bool> next() {
        for (;;) {
            auto got = mIn.readLine(mText);
            if (!got) return got.error();
            if (!*got) return false;
            if (!isBlankLine(mText)) return true;
        }
    }
    const std::string& text() const { return mText; }
    std::uint64_t number() const { return mIn.line(); }
    const std::string& name() const { return mIn.name(); }
    std::uint64_t remainingBytes() const { return mIn.remaining(); }

  private:
    InputFile mIn;
    std::string mText;
};

/** What the text readers share: the chunk loop, the sticky error and field parsing. */
class TextReader : public PointReader {
  public:
    const CloudHeader& header() const override { return mHeader; }

    Result<std::size_t> read(PointChunk& out, std::size_t maxPoints) override {
        out.reset(mHeader.attributes);
        if (mError) return *mError;
        while (out.size() < maxPoints) {
            auto got = nextPoint(mSample);
            if (!got) {
                mError = got.error();
                out.reset(mHeader.attributes);
                return *mError;
            }
            if (!*got) break;
            append(out, mSample);
        }
        return out.size();
    }

  protected:
    /** Parses the next point into s; false at the end of the file. */
    virtual Result<bool> nextPoint(Sample& s) = 0;

    Error lineError(std::string what) const {
        return badInputLine(mLines.name(), mLines.number(), std::move(what));
    }

    Status number(std::string_view field, std::string_view what, double& out) const {
        if (!parseDouble(field, out))
            return lineError(std::string(what) + ": " + quote(field) + " is not a number");
        return Ok{};
    }

    Status position(std::string_view x, std::string_view y, std::string_view z,
                    glm::dvec3& out) const {
        PCVR_TRY(number(x, "x", out.x));
        PCVR_TRY(number(y, "y", out.y));
        PCVR_TRY(number(z, "z", out.z));
        if (!std::isfinite(out.x) || !std::isfinite(out.y) || !std::isfinite(out.z))
            return lineError("coordinate is NaN or infinite");
        return Ok{};
    }

    Status color(std::span<const std::string_view> rgb, glm::u16vec3& out) const {
        static constexpr std::array<std::string_view, 3> kNames{"red", "green", "blue"};
        for (int c = 0; c < 3; ++c) {
            double v = 0;
            PCVR_TRY(number(rgb[c], kNames[c], v));
            out[c] = toU16(v);
        }
        return Ok{};
    }

    Error tooFew(std::size_t have, std::size_t need) const {
        return lineError("too few values (" + std::to_string(have) + ", need " +
                         std::to_string(need) + ")");
    }

    Lines mLines;
    CloudHeader mHeader;
    std::vector<std::string_view> mFields;  // of mLines.text()
    bool mPending = false;                  // mFields hold a point line read by open()

  private:
    std::optional<Error> mError;
    Sample mSample;
};

// ---- PTS ----------------------------------------------------------------------------------------

std::uint16_t ptsIntensity(double v) {
    return toU16((v + 2048.0) * (65535.0 / 4095.0));
}

class PtsReader final : public TextReader {
  public:
    Status open(const std::filesystem::path& file) {
        PCVR_TRY(mLines.open(file));
        mHeader.format = "PTS";
        auto got = nextDataLine();
        if (!got) return got.error();
        if (mFirstCount) mHeader.declaredPoints = mFirstCount;
        if (!*got) return Ok{};
        const std::size_t n = mFields.size();
        if (n == 3) {
            mColumns = 3;
        } else if (n == 4) {
            mColumns = 4;
            mIntensity = true;
        } else if (n == 6) {
            mColumns = 6;
            mRgbAt = 3;
        } else if (n >= 7) {
            mColumns = 7;
            mIntensity = true;
            mRgbAt = 4;
        } else {
            return lineError("expected 3 (x y z), 4 (+ intensity), 6 (+ r g b) or 7 values, not " +
                             std::to_string(n));
        }
        if (mIntensity) mHeader.attributes |= kIntensity;
        if (mRgbAt) mHeader.attributes |= kRgb;
        mPending = true;
        return Ok{};
    }

  private:
    Result<bool> nextPoint(Sample& s) override {
        if (mPending) {
            mPending = false;
        } else {
            auto got = nextDataLine();
            if (!got || !*got) return got;
        }
        if (mFields.size() < mColumns) return tooFew(mFields.size(), mColumns);
        PCVR_TRY(position(mFields[0], mFields[1], mFields[2], s.position));
        if (mIntensity) {
            double v = 0;
            PCVR_TRY(number(mFields[3], "intensity", v));
            s.intensity = ptsIntensity(v);
        }
        if (mRgbAt) PCVR_TRY(color(std::span(mFields).subspan(mRgbAt, 3), s.rgb));
        return true;
    }

    // Moves to the next point line, taking single-integer lines as the point count of the block
    // that follows (Leica files may hold several blocks) and checking each block's count.
    Result<bool> nextDataLine() {
        for (;;) {
            auto got = mLines.next();
            if (!got) return got.error();
            if (!*got) {
                if (mLeft && *mLeft > 0) return blockShort();
                return false;
            }
            splitWhitespace(mLines.text(), mFields);
            std::uint64_t count = 0;
            if (mFields.size() == 1 && parseUint(mFields[0], count)) {
                if (mLeft && *mLeft > 0) return blockShort();
                if (!mFirstCount) mFirstCount = count;
                mLeft = count;
                mCount = count;
                mCountLine = mLines.number();
                continue;
            }
            if (mLeft) {
                if (*mLeft == 0)
                    return lineError("more points than the " + std::to_string(mCount) +
                                     " that line " + std::to_string(mCountLine) + " declares");
                --*mLeft;
            }
            return true;
        }
    }

    Error blockShort() const {
        return lineError("only " + std::to_string(mCount - *mLeft) + " of the " +
                         std::to_string(mCount) + " points that line " +
                         std::to_string(mCountLine) + " declares (truncated)");
    }

    std::size_t mColumns = 3;
    bool mIntensity = false;
    std::size_t mRgbAt = 0;  // first colour column; 0: no colour
    std::optional<std::uint64_t> mFirstCount;
    std::optional<std::uint64_t> mLeft;  // points still due in the current block
    std::uint64_t mCount = 0;
    std::uint64_t mCountLine = 0;
};

// ---- PTX ----------------------------------------------------------------------------------------

// Every grid line ends in "\n" but perhaps the last, so each takes at least one byte: a bound on
// the grid points the rest of a file can hold that no truncated or short line trips early.
constexpr std::uint64_t kMinPtxLineBytes = 1;

class PtxReader final : public TextReader {
  public:
    Status open(const std::filesystem::path& file) {
        PCVR_TRY(mLines.open(file));
        mHeader.format = "PTX";
        auto got = nextGridLine();
        if (!got) return got.error();
        if (!*got) return Ok{};
        const std::size_t n = mFields.size();
        if (n < 3) return tooFew(n, 4);
        mColumns = n >= 7 ? 7 : n >= 4 ? 4 : 3;
        if (mColumns >= 4) mHeader.attributes |= kIntensity;
        if (mColumns == 7) mHeader.attributes |= kRgb;
        mPending = true;
        return Ok{};
    }

  private:
    Result<bool> nextPoint(Sample& s) override {
        for (;;) {
            if (mPending) {
                mPending = false;
            } else {
                auto got = nextGridLine();
                if (!got || !*got) return got;
            }
            if (mFields.size() < mColumns) return tooFew(mFields.size(), mColumns);
            glm::dvec3 p;
            PCVR_TRY(position(mFields[0], mFields[1], mFields[2], p));
            // The scanner writes 0 0 0 for directions without a return.
            if (p.x == 0.0 && p.y == 0.0 && p.z == 0.0) continue;
            // Row-vector convention: p' = [x y z 1] * M, translation in the last row.
            for (int j = 0; j < 3; ++j)
                s.position[j] =
                    p.x * mMatrix[0][j] + p.y * mMatrix[1][j] + p.z * mMatrix[2][j] + mMatrix[3][j];
            // Finite values and a finite matrix can still overflow to infinity (or NaN).
            if (!std::isfinite(s.position.x) || !std::isfinite(s.position.y) ||
                !std::isfinite(s.position.z))
                return lineError("coordinate is NaN or infinite after the transform of scan " +
                                 std::to_string(mScan) + " (its matrix overflows the point)");
            if (mColumns >= 4) {
                double v = 0;
                PCVR_TRY(number(mFields[3], "intensity", v));
                s.intensity = unitToU16(v);
            }
            if (mColumns == 7) PCVR_TRY(color(std::span(mFields).subspan(4, 3), s.rgb));
            return true;
        }
    }

    // Moves to the next grid line, reading scan headers as they come; false at the end of the
    // file between scans.
    Result<bool> nextGridLine() {
        while (mGridLeft == 0) {
            auto got = readScanHeader();
            if (!got || !*got) return got;
        }
        auto got = mLines.next();
        if (!got) return got.error();
        if (!*got)
            return lineError("scan " + std::to_string(mScan) + " ends after " +
                             std::to_string(mGrid - mGridLeft) + " of its " +
                             std::to_string(mGrid) + " grid points (truncated)");
        --mGridLeft;
        splitWhitespace(mLines.text(), mFields);
        return true;
    }

    Result<bool> readScanHeader() {
        auto got = mLines.next();
        if (!got) return got.error();
        if (!*got) return false;
        ++mScan;
        std::uint64_t columns = 0, rows = 0;
        PCVR_TRY(headerCount("columns", columns));
        PCVR_TRY(nextHeaderLine());
        PCVR_TRY(headerCount("rows", rows));
        // Scanner position and its x, y, z axes: checked, not used (the matrix places the scan).
        for (int i = 0; i < 4; ++i) {
            PCVR_TRY(nextHeaderLine());
            PCVR_TRY(headerValues(3, nullptr));
        }
        for (int r = 0; r < 4; ++r) {
            PCVR_TRY(nextHeaderLine());
            PCVR_TRY(headerValues(4, mMatrix[r].data()));
        }
        if (columns != 0 && rows > (~std::uint64_t{0} / kMinPtxLineBytes) / columns)
            return lineError("scan grid of " + std::to_string(columns) + " x " +
                             std::to_string(rows) + " points is too large");
        mGrid = columns * rows;
        if (mGrid > mLines.remainingBytes() / kMinPtxLineBytes)
            return lineError("scan grid of " + std::to_string(columns) + " x " +
                             std::to_string(rows) + " points cannot fit in the " +
                             std::to_string(mLines.remainingBytes()) + " bytes left");
        mGridLeft = mGrid;
        return true;
    }

    Status nextHeaderLine() {
        auto got = mLines.next();
        if (!got) return got.error();
        if (!*got)
            return lineError("the file ends inside the header of scan " + std::to_string(mScan));
        return Ok{};
    }

    Status headerCount(std::string_view what, std::uint64_t& out) {
        splitWhitespace(mLines.text(), mFields);
        if (mFields.size() != 1 || !parseUint(mFields[0], out))
            return lineError("expected the number of " + std::string(what) + " of scan " +
                             std::to_string(mScan));
        return Ok{};
    }

    Status headerValues(std::size_t n, double* out) {
        splitWhitespace(mLines.text(), mFields);
        if (mFields.size() != n)
            return lineError("expected " + std::to_string(n) + " values in the header of scan " +
                             std::to_string(mScan) + ", not " + std::to_string(mFields.size()));
        for (std::size_t i = 0; i < n; ++i) {
            double v = 0;
            PCVR_TRY(number(mFields[i], "scan header", v));
            if (!std::isfinite(v)) return lineError("scan header value is NaN or infinite");
            if (out) out[i] = v;
        }
        return Ok{};
    }

    std::size_t mColumns = 4;
    std::uint64_t mScan = 0;      // 1-based number of the current scan
    std::uint64_t mGrid = 0;      // grid points of the current scan
    std::uint64_t mGridLeft = 0;  // grid lines still due in the current scan
    std::array<std::array<double, 4>, 4> mMatrix{};
};

// ---- XYZ / CSV / TXT ----------------------------------------------------------------------------

enum class Column { X, Y, Z, Intensity, R, G, B, Classification, Nx, Ny, Nz, Count };

std::optional<Column> columnOf(std::string_view header) {
    while (!header.empty() &&
           (header.front() == '/' || header.front() == '#' || isBlank(header.front())))
        header.remove_prefix(1);
    const std::string n = lowercase(header);
    struct Name {
        std::string_view name;
        Column column;
    };
    static constexpr std::array<Name, 19> kNames{{
        {"x", Column::X},
        {"y", Column::Y},
        {"z", Column::Z},
        {"intensity", Column::Intensity},
        {"scalar_intensity", Column::Intensity},
        {"i", Column::Intensity},
        {"red", Column::R},
        {"green", Column::G},
        {"blue", Column::B},
        {"r", Column::R},
        {"g", Column::G},
        {"b", Column::B},
        {"classification", Column::Classification},
        {"scalar_classification", Column::Classification},
        {"nx", Column::Nx},
        {"ny", Column::Ny},
        {"nz", Column::Nz},
        {"normal_x", Column::Nx},
        {"normal_y", Column::Ny},
    }};
    for (const Name& k : kNames)
        if (k.name == n) return k.column;
    if (n == "normal_z") return Column::Nz;
    return std::nullopt;
}

// The delimiter a line uses most, outside quotes, of comma, semicolon and tab; 0 for whitespace.
char detectDelimiter(std::string_view line) {
    std::array<std::size_t, 3> counts{};
    static constexpr std::array<char, 3> kDelims{',', ';', '\t'};
    bool quoted = false;
    for (char c : line) {
        if (c == '"') quoted = !quoted;
        if (quoted) continue;
        for (std::size_t d = 0; d < kDelims.size(); ++d)
            if (c == kDelims[d]) ++counts[d];
    }
    std::size_t best = 0;
    for (std::size_t d = 1; d < kDelims.size(); ++d)
        if (counts[d] > counts[best]) best = d;
    return counts[best] > 0 ? kDelims[best] : '\0';
}

class XyzReader final : public TextReader {
  public:
    Status open(const std::filesystem::path& file) {
        PCVR_TRY(mLines.open(file));
        mHeader.format = "XYZ";
        auto got = mLines.next();
        if (!got) return got.error();
        if (!*got) return Ok{};
        mDelimiter = detectDelimiter(mLines.text());
        // Delimiter-separated columns are CSV whatever the extension; runs of blanks are XYZ.
        if (mDelimiter) mHeader.format = "CSV";
        split();
        mAt.fill(kNone);
        std::size_t numeric = 0;
        std::string_view bad;
        for (std::string_view f : mFields) {
            double v = 0;
            if (parseDouble(f, v))
                ++numeric;
            else if (bad.empty())
                bad = f;
        }
        if (numeric == mFields.size()) {
            mapByCount();
            mPending = true;
        } else {
            for (std::size_t i = 0; i < mFields.size(); ++i) {
                auto c = columnOf(mFields[i]);
                if (c && mAt[static_cast<int>(*c)] == kNone) mAt[static_cast<int>(*c)] = i;
            }
            if (mAt[0] == kNone || mAt[1] == kNone || mAt[2] == kNone)
                return lineError(numeric > 0 ? quote(bad) + " is not a number"
                                             : "the header names no x, y and z columns");
        }
        if (mAt[0] == kNone) return tooFew(mFields.size(), 3);
        auto has = [&](Column c) { return mAt[static_cast<int>(c)] != kNone; };
        if (has(Column::Intensity)) mHeader.attributes |= kIntensity;
        if (has(Column::R) && has(Column::G) && has(Column::B)) mHeader.attributes |= kRgb;
        if (has(Column::Classification)) mHeader.attributes |= kClassification;
        if (has(Column::Nx) && has(Column::Ny) && has(Column::Nz)) mHeader.attributes |= kNormal;
        for (std::size_t i = 0; i < mAt.size(); ++i) {
            // Columns outside an attribute actually read (one colour channel alone) need not exist.
            const bool used = mAt[i] != kNone && usedColumn(static_cast<Column>(i));
            if (used) mNeed = std::max(mNeed, mAt[i] + 1);
        }
        return Ok{};
    }

  private:
    static constexpr std::size_t kNone = ~std::size_t{0};

    bool usedColumn(Column c) const {
        switch (c) {
            case Column::X:
            case Column::Y:
            case Column::Z:
                return true;
            case Column::Intensity:
                return mHeader.attributes & kIntensity;
            case Column::R:
            case Column::G:
            case Column::B:
                return mHeader.attributes & kRgb;
            case Column::Classification:
                return mHeader.attributes & kClassification;
            case Column::Nx:
            case Column::Ny:
            case Column::Nz:
                return mHeader.attributes & kNormal;
            case Column::Count:
                break;
        }
        return false;
    }

    // Without a header: x y z, then intensity (4 or 5 columns), r g b (6) or intensity r g b (7+).
    void mapByCount() {
        const std::size_t n = mFields.size();
        if (n < 3) return;
        mAt[static_cast<int>(Column::X)] = 0;
        mAt[static_cast<int>(Column::Y)] = 1;
        mAt[static_cast<int>(Column::Z)] = 2;
        if (n == 4 || n == 5 || n >= 7) mAt[static_cast<int>(Column::Intensity)] = 3;
        const std::size_t rgb = n == 6 ? 3 : n >= 7 ? 4 : kNone;
        if (rgb != kNone)
            for (int c = 0; c < 3; ++c) mAt[static_cast<int>(Column::R) + c] = rgb + c;
    }

    void split() {
        if (mDelimiter)
            splitDelimited(mLines.text(), mDelimiter, mFields);
        else
            splitWhitespace(mLines.text(), mFields);
    }

    std::string_view field(Column c) const { return mFields[mAt[static_cast<int>(c)]]; }

    Result<bool> nextPoint(Sample& s) override {
        if (mPending) {
            mPending = false;
        } else {
            auto got = mLines.next();
            if (!got || !*got) return got;
            split();
        }
        if (mFields.size() < mNeed) return tooFew(mFields.size(), mNeed);
        PCVR_TRY(position(field(Column::X), field(Column::Y), field(Column::Z), s.position));
        double v = 0;
        if (mHeader.attributes & kIntensity) {
            PCVR_TRY(number(field(Column::Intensity), "intensity", v));
            s.intensity = toU16(v);
        }
        if (mHeader.attributes & kRgb) {
            const std::array<std::string_view, 3> rgb{field(Column::R), field(Column::G),
                                                      field(Column::B)};
            PCVR_TRY(color(rgb, s.rgb));
        }
        if (mHeader.attributes & kClassification) {
            PCVR_TRY(number(field(Column::Classification), "classification", v));
            s.classification = toU8(v);
        }
        if (mHeader.attributes & kNormal) {
            static constexpr std::array<Column, 3> kNormals{Column::Nx, Column::Ny, Column::Nz};
            for (int c = 0; c < 3; ++c) {
                PCVR_TRY(number(field(kNormals[c]), "normal", v));
                s.normal[c] = static_cast<float>(v);
            }
        }
        return true;
    }

    char mDelimiter = '\0';
    std::array<std::size_t, static_cast<int>(Column::Count)> mAt{};  // field index per column
    std::size_t mNeed = 0;  // fields a point line must have
};

template <typename R>
Result<std::unique_ptr<PointReader>> openWith(const std::filesystem::path& file) {
    auto reader = std::make_unique<R>();
    PCVR_TRY(reader->open(file));
    return std::unique_ptr<PointReader>(std::move(reader));
}

}  // namespace

Result<std::unique_ptr<PointReader>> openPts(const std::filesystem::path& file) {
    return openWith<PtsReader>(file);
}

Result<std::unique_ptr<PointReader>> openPtx(const std::filesystem::path& file) {
    return openWith<PtxReader>(file);
}

Result<std::unique_ptr<PointReader>> openXyz(const std::filesystem::path& file) {
    return openWith<XyzReader>(file);
}

}  // namespace pcvr::cloud::detail
