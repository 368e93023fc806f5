#pragma once
// Counter-based random numbers: each draw is a hash of (seed, stream, frame, component), so a
// frame's noise does not depend on how many numbers earlier frames or other effects drew, and a
// seed gives the same numbers on every platform (no std:: distribution is involved).

#include <cmath>
#include <cstdint>
#include <numbers>

namespace pcvr::hmd::detail {

/** SplitMix64's finaliser: a bijective 64-bit mix. */
inline std::uint64_t mix64(std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

inline std::uint64_t hashKey(std::uint64_t seed, std::uint64_t stream, std::uint64_t frame,
                             std::uint64_t component) {
    return mix64(mix64(mix64(mix64(seed) ^ stream) ^ frame) ^ component);
}

/** Uniform in [0, 1). */
inline double uniform01(std::uint64_t seed, std::uint64_t stream, std::uint64_t frame,
                        std::uint64_t component) {
    return static_cast<double>(hashKey(seed, stream, frame, component) >> 11) * 0x1.0p-53;
}

/** Standard normal by Box-Muller from two uniforms of the same key. */
inline double gaussian(std::uint64_t seed, std::uint64_t stream, std::uint64_t frame,
                       std::uint64_t component) {
    const double u1 = 1.0 - uniform01(seed, stream, frame, 2 * component);  // (0, 1]
    const double u2 = uniform01(seed, stream, frame, 2 * component + 1);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace pcvr::hmd::detail
