#pragma once
// Shared pieces of the synthetic scanners: counter-based random numbers (every value is a pure
// function of the seed and indices, so blocks of pulses can be computed in any order on any
// thread), smooth noise, ray primitives, and the interface each scanner implements.

#include "cloud/io/Points.h"
#include "cloud/scan/SyntheticScan.h"
#include "core/Math.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

namespace pcvr::cloud::detail {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kNoHit = std::numeric_limits<double>::infinity();

/** splitmix64 finaliser: a bijective mix of 64 bits. */
inline std::uint64_t mix64(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/** A hash of a seed and up to three indices (negative indices are fine through the cast). */
inline std::uint64_t hashOf(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0,
                            std::uint64_t c = 0) {
    std::uint64_t h = mix64(seed + 0x9E3779B97F4A7C15ull);
    h = mix64(h ^ (a + 0x632BE59BD9B4E019ull));
    h = mix64(h ^ (b + 0x8CB92BA72F3D8DD7ull));
    return mix64(h ^ (c + 0xD1B54A32D192ED03ull));
}

/** Uniform in [0, 1) from the top 53 bits of a hash. */
inline double unitOf(std::uint64_t h) {
    return static_cast<double>(h >> 11) * 0x1p-53;
}

/** A small random stream started from a hash; one per pulse, lot or room. */
class Rng {
  public:
    explicit Rng(std::uint64_t state) : mState(state) {}
    std::uint64_t bits() {
        mState += 0x9E3779B97F4A7C15ull;
        return mix64(mState);
    }
    double uniform() { return unitOf(bits()); }
    double range(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    /** 0 .. n-1 for n > 0. */
    int below(int n) { return static_cast<int>(uniform() * n); }
    bool chance(double p) { return uniform() < p; }
    /** Approximately standard normal (sum of four uniforms), cheap and bounded by +-3.5. */
    double normal() {
        return (uniform() + uniform() + uniform() + uniform() - 2.0) * 1.7320508075688772;
    }

  private:
    std::uint64_t mState;
};

/** A cheap hash of a lattice point (one mix), for noise. */
inline std::uint64_t latticeHash(std::uint64_t seedMix, std::int64_t ix, std::int64_t iy) {
    return mix64(seedMix ^ (static_cast<std::uint64_t>(ix) * 0x9E3779B97F4A7C15ull) ^
                 (static_cast<std::uint64_t>(iy) * 0xC2B2AE3D27D4EB4Full));
}

/** Smooth value noise on a unit lattice in [-1, 1] (quintic fade, C2 continuous); seedMix is any
 *  well-mixed 64-bit value. */
inline double valueNoise(std::uint64_t seedMix, double x, double y) {
    const double fx = std::floor(x), fy = std::floor(y);
    const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
    const double tx = x - fx, ty = y - fy;
    const double ux = tx * tx * tx * (tx * (tx * 6.0 - 15.0) + 10.0);
    const double uy = ty * ty * ty * (ty * (ty * 6.0 - 15.0) + 10.0);
    auto corner = [&](std::int64_t dx, std::int64_t dy) {
        return unitOf(latticeHash(seedMix, ix + dx, iy + dy)) * 2.0 - 1.0;
    };
    const double a = corner(0, 0), b = corner(1, 0), c = corner(0, 1), d = corner(1, 1);
    return (a + (b - a) * ux) * (1.0 - uy) + (c + (d - c) * ux) * uy;
}

/** What a ray hit, enough to make a point of it. */
struct Surface {
    glm::vec3 color{128.0f};   ///< 0..255 before per-point variation
    float reflectance = 0.5f;  ///< 0..1, scales intensity
    std::uint8_t classification = 1;
    float colorNoise = 0.06f;  ///< relative per-point colour variation
};

/** A surface of colour rgb (0..255), reflectance 0..1, LAS class cls and relative colour noise. */
inline Surface makeSurface(glm::vec3 rgb, float reflectance, std::uint8_t cls,
                           float colorNoise = 0.06f) {
    return Surface{rgb, reflectance, cls, colorNoise};
}

/** One echo of a pulse: where along the ray and off what. */
struct Echo {
    double t = 0.0;
    glm::dvec3 normal{0.0, 0.0, 1.0};
    Surface surface;
};

/** Up to kMaxEchoes echoes of one pulse, in range order. */
inline constexpr int kMaxEchoes = 5;
struct Pulse {
    Echo echoes[kMaxEchoes];
    int count = 0;
    void add(const Echo& e) {
        if (count < kMaxEchoes) echoes[count++] = e;
    }
};

/** Appends the echoes of a pulse to out as points: position origin + t*dir, colour varied per
 *  point, intensity from reflectance, incidence and range, return numbers 1..count. */
void emitPulse(const Pulse& pulse, const Ray& ray, double gpsTime, double rangeScaleM, Rng& rng,
               PointChunk& out);

/** Tree crown echoes along [tIn, tOut] of a ray through foliage: 1-3 echoes at least minGapM
 *  apart, first near the entry. Returns whether the pulse goes on past the crown. */
bool crownEchoes(double tIn, double tOut, const glm::dvec3& centre, const glm::dvec3& radii,
                 const Ray& ray, const Surface& leaves, double minGapM, Rng& rng, Pulse& pulse);

/** Ray against the convex solid {p : n_i . p <= d_i}. On a hit, tIn is the entry (>= tMin) and
 *  normal the entry plane's outward normal. */
struct HalfSpace {
    glm::dvec3 n;
    double d;
};
bool rayConvex(const Ray& ray, const HalfSpace* planes, int count, double tMin, double& tIn,
               glm::dvec3& normal);

/** Ray against an axis-aligned box from outside: the entry at or after tMin and its face normal.
 *  A ray starting inside the box does not hit it. */
bool rayBox(const Ray& ray, const glm::dvec3& lo, const glm::dvec3& hi, double tMin, double& tHit,
            glm::dvec3& normal);

/** Ray against an axis-aligned ellipsoid: the interval inside it. */
bool rayEllipsoid(const Ray& ray, const glm::dvec3& centre, const glm::dvec3& radii, double& tIn,
                  double& tOut);

/** A scanner and its scene. Implementations are immutable after construction: scan() may run on
 *  several threads at once. */
class ScanSource {
  public:
    virtual ~ScanSource() = default;
    /** Pulses in one pass of the plan; later passes (cross strips, the drive back, ...) follow. */
    virtual std::uint64_t pulsesPerPass() const = 0;
    /** Appends the points of pulses [first, first + count) in pulse order, local coordinates. */
    virtual void scan(std::uint64_t first, std::uint64_t count, PointChunk& out) const = 0;
    /** The box every local point lies in, the stations, the planned density. */
    virtual ScanLayout layout() const = 0;
};

/** Scanners planned for about `points` points in one pass, assuming `pointsPerPulse` on average. */
std::unique_ptr<ScanSource> makeAerialSource(std::uint64_t seed, std::uint64_t points,
                                             double pointsPerPulse);
std::unique_ptr<ScanSource> makeMobileSource(std::uint64_t seed, std::uint64_t points,
                                             double pointsPerPulse);
std::unique_ptr<ScanSource> makeIndoorSource(std::uint64_t seed, std::uint64_t points,
                                             double pointsPerPulse);

}  // namespace pcvr::cloud::detail
