#pragma once
// Synthetic laser scans: a simulated scanner (airborne, mobile or terrestrial) casts rays into a
// procedural scene, so point densities, occlusion and multiple returns look like real data.

#include "cloud/io/Points.h"
#include "core/Math.h"
#include "core/Result.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string_view>
#include <vector>

namespace pcvr::cloud {

/** Which scanner and scene. */
enum class ScanKind {
    Aerial,  ///< a city flown in parallel strips (then cross strips) by an oscillating-mirror
             ///< scanner
    Mobile,  ///< a street corridor scanned in profiles by a rotating line scanner on a car
    Indoor,  ///< rooms joined by doorways, one terrestrial station per scanned room
};

/** "aerial", "mobile" or "indoor"; BadInput naming the word otherwise. */
Result<ScanKind> parseScanKind(std::string_view word);
/** The lower-case name parseScanKind accepts. */
const char* scanKindName(ScanKind kind);

/** What to generate. The scene grows with points so that the density stays realistic. */
struct ScanOptions {
    ScanKind kind = ScanKind::Aerial;
    std::uint64_t points = 0;  ///< exact number of points produced; must be > 0
    std::uint64_t seed = 1;    ///< same options and seed give the same points, bit for bit
    glm::dvec3 origin{0.0};    ///< metres added to every position; the scene does not depend on it
    unsigned threads =
        0;  ///< worker threads, 0: hardware concurrency; output does not depend on it
    /** Bits of the intensity values (1..16): a scanner's range, e.g. 12 for 0..4095, as much
     *  national lidar ships; values are the 16-bit ones rescaled, rounded. */
    int intensityBits = 16;
    /** Whether points carry colour (kRgb); without it they are laser only, as most aerial
     *  lidar ships. */
    bool rgb = true;
};

/** Attributes synthetic points carry (RGB as 8-bit values 0..255; no kRgb where
 *  ScanOptions::rgb is false). */
inline constexpr std::uint32_t kScanAttributes =
    kIntensity | kReturnNumber | kNumberOfReturns | kClassification | kGpsTime | kRgb;

/** How the generated scene is laid out, in world coordinates (origin added). */
struct ScanLayout {
    Box3d bounds;                      ///< every point lies inside (closed box)
    std::vector<glm::dvec3> stations;  ///< terrestrial scanner positions (indoor); empty otherwise
    std::vector<Box3d> rooms;          ///< indoor: each room's free space (inner wall faces)
    std::vector<Box3d> doorways;       ///< indoor: the openings through the walls
    double targetDensityPerM2 = 0.0;   ///< aerial: mean points per m2 of ground the plan aims at
};

/** Streams the points of one synthetic scan in order of GPS time. Points are computed in blocks of
 *  pulses, each from seeds derived from (seed, pulse index), by a pool of worker threads with a
 *  bounded look-ahead, so memory stays constant and the output does not depend on the thread
 *  count. Not thread-safe itself; one consumer. */
class SyntheticScanner {
  public:
    /** BadInput when options.points is 0. Plans the scene (a few milliseconds of pilot scanning).
     */
    static Result<std::unique_ptr<SyntheticScanner>> create(const ScanOptions& options);
    ~SyntheticScanner();
    SyntheticScanner(const SyntheticScanner&) = delete;
    SyntheticScanner& operator=(const SyntheticScanner&) = delete;

    const ScanOptions& options() const;
    const ScanLayout& layout() const;
    /** Points handed out so far. */
    std::uint64_t produced() const;

    /** Resets out to kScanAttributes and fills it with up to maxPoints (> 0) next points; returns
     *  how many, 0 once options().points have been produced. Other if the scanner stops hitting
     *  anything (a planning bug; never expected). */
    Result<std::size_t> next(PointChunk& out, std::size_t maxPoints);

  private:
    struct Impl;
    explicit SyntheticScanner(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> mImpl;
};

/** Called after each written chunk with the number of points written so far. */
using ScanProgress = std::function<void(std::uint64_t written)>;

/** Generates the scan into a LAS 1.4 file, point format 7, scale 1 mm, offset = options.origin,
 *  streaming in bounded chunks. The file appears only when complete (LasWriter's temporary file).
 */
Status writeSyntheticScan(const ScanOptions& options, const std::filesystem::path& file,
                          const ScanProgress& progress = {});

}  // namespace pcvr::cloud
