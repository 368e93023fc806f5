#include "locomotion/SurfacePick.h"

#include "core/RayBox.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <utility>

namespace pcvr::locomotion {
namespace {

/** Spreads the low 21 bits of v so that two zero bits follow each. */
std::uint64_t spreadBits(std::uint64_t v) {
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
}

}  // namespace

PointSetPick::PointSetPick(std::span<const glm::dvec3> pointsWorld, double radiusM,
                           double maxDistanceM, std::span<const std::uint8_t> tags)
    : mRadiusM(radiusM), mMaxDistanceM(maxDistanceM) {
    assert(radiusM > 0.0 && maxDistanceM > 0.0);
    assert(tags.empty() || tags.size() == pointsWorld.size());
    const bool tagged = !tags.empty();
    Box3d all;
    mPoints.reserve(pointsWorld.size());
    if (tagged) mTags.reserve(pointsWorld.size());
    for (std::size_t i = 0; i < pointsWorld.size(); ++i) {
        const glm::dvec3& p = pointsWorld[i];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
        mPoints.push_back(p);
        if (tagged) mTags.push_back(tags[i]);
        all.extend(p);
    }
    if (mPoints.empty()) return;

    // Morton order makes each block of consecutive points spatially compact, whatever order the
    // scanner wrote them in, so that block boxes are small and prune well.
    const glm::dvec3 extent = glm::max(all.size(), glm::dvec3(1e-9));
    const double cells = static_cast<double>((1u << 21) - 1);
    std::vector<std::pair<std::uint64_t, std::size_t>> keys(mPoints.size());
    for (std::size_t i = 0; i < mPoints.size(); ++i) {
        const glm::dvec3 q = (mPoints[i] - all.min) / extent * cells;
        keys[i] = {spreadBits(static_cast<std::uint64_t>(q.x)) |
                       spreadBits(static_cast<std::uint64_t>(q.y)) << 1 |
                       spreadBits(static_cast<std::uint64_t>(q.z)) << 2,
                   i};
    }
    std::sort(keys.begin(), keys.end());
    std::vector<glm::dvec3> sorted(mPoints.size());
    for (std::size_t i = 0; i < keys.size(); ++i) sorted[i] = mPoints[keys[i].second];
    mPoints = std::move(sorted);
    if (tagged) {
        std::vector<std::uint8_t> sortedTags(mTags.size());
        for (std::size_t i = 0; i < keys.size(); ++i) sortedTags[i] = mTags[keys[i].second];
        mTags = std::move(sortedTags);
    }

    for (std::size_t begin = 0; begin < mPoints.size(); begin += kBlockPoints) {
        Block b;
        b.begin = begin;
        b.end = std::min(begin + kBlockPoints, mPoints.size());
        for (std::size_t i = b.begin; i < b.end; ++i) b.bounds.extend(mPoints[i]);
        b.bounds.min -= glm::dvec3(mRadiusM);
        b.bounds.max += glm::dvec3(mRadiusM);
        mBlocks.push_back(b);
    }
}

std::optional<glm::dvec3> PointSetPick::pick(const Ray& ray) {
    // A point within the radius of the ray projects onto the ray inside its block's grown box,
    // so a block's entry parameter bounds the parameters of every hit it can hold.
    std::vector<std::pair<double, std::size_t>> order;
    for (std::size_t b = 0; b < mBlocks.size(); ++b)
        if (auto t = rayBoxEntry(ray, mBlocks[b].bounds, mMaxDistanceM)) order.emplace_back(*t, b);
    std::sort(order.begin(), order.end());

    const double r2 = mRadiusM * mRadiusM;
    const bool filtered = mHiddenTags != 0 && !mTags.empty();
    double bestT = std::numeric_limits<double>::infinity();
    std::optional<glm::dvec3> best;
    for (const auto& [enter, b] : order) {
        if (enter > bestT) break;
        for (std::size_t i = mBlocks[b].begin; i < mBlocks[b].end; ++i) {
            const glm::dvec3 rel = mPoints[i] - ray.origin;
            const double t = glm::dot(rel, ray.direction);
            if (t < 0.0 || t > mMaxDistanceM || t >= bestT) continue;
            const glm::dvec3 off = rel - ray.direction * t;
            if (glm::dot(off, off) > r2) continue;
            if (filtered && mTags[i] < 32 && (mHiddenTags >> mTags[i] & 1u) != 0u) continue;
            if (mSkip && mSkip(mPoints[i], mTags.empty() ? std::uint8_t{255} : mTags[i])) continue;
            bestT = t;
            best = mPoints[i];
        }
    }
    return best;
}

}  // namespace pcvr::locomotion
