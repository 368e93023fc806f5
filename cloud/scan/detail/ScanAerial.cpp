// Airborne laser scanning of a procedural city: an aircraft flies parallel strips (alternating
// direction, 30 % side overlap) over a square area, an oscillating mirror sweeps each scan line
// across the track in a zig-zag, and every pulse is cast into terrain, buildings and trees. Later
// passes fly cross strips, as surveys do for strip adjustment, so the point count can always be
// met.

#include "cloud/scan/detail/ScanCommon.h"

#include <array>

namespace pcvr::cloud::detail {
namespace {

constexpr double kTargetDensity = 16.0;  // points per m2 of ground, overlap included
constexpr double kOverlap = 0.3;         // side overlap of neighbouring strips
constexpr double kMaxHalfAngle = 20.0 * kPi / 180.0;
constexpr double kNominalAltitude = 800.0;  // metres above ground
constexpr double kMinAltitude = 250.0;      // always above roofs and crowns
constexpr double kSpeedMps = 60.0;
constexpr double kTurnS = 90.0;            // between strips
constexpr double kGpsStart = 3.0e8;        // adjusted standard GPS time (s), late 2018
constexpr double kBlockPitch = 120.0;      // city block with its road
constexpr double kLotPitch = 40.0;         // three lots per block side
constexpr double kCarriageHalf = 5.0;      // carriageway half width about the block line
constexpr double kStreetHalf = 7.0;        // carriageway plus sidewalk
constexpr double kTerrainAmplitude = 8.4;  // |terrain| never exceeds this
constexpr double kLayerTop = 80.0;         // nothing stands higher above the highest terrain

constexpr int kMaxParts = 2;
constexpr int kMaxTrees = 16;

enum class BlockType { Built, Park, Field };

struct Part {
    std::array<HalfSpace, 9> planes;
    int count = 0;
    Surface roof;
    Surface facade;
};

struct Tree {
    glm::dvec3 centre;
    glm::dvec3 radii;
    double groundZ;
    Surface leaves;
};

struct Lot {
    std::int64_t i = 0, j = 0;
    bool valid = false;
    BlockType type = BlockType::Built;
    int parts = 0;
    Part part[kMaxParts];
    int trees = 0;
    Tree tree[kMaxTrees];
    float yardTint = 1.0f;
    bool paved = false;
};

HalfSpace plane(glm::dvec3 n, double d) {
    const double len = glm::length(n);
    return HalfSpace{n / len, d / len};
}

class AerialSource final : public ScanSource {
  public:
    AerialSource(std::uint64_t seed, std::uint64_t points, double pointsPerPulse)
        : mSeed(seed), mNoiseSeed(mix64(seed ^ 0x7E88A1Bull)) {
        mSide = std::sqrt(static_cast<double>(points) / kTargetDensity);
        const double nominalSpacing =
            2.0 * kNominalAltitude * std::tan(kMaxHalfAngle) * (1.0 - kOverlap);
        mStrips = std::max<std::int64_t>(1, std::llround(mSide / nominalSpacing));
        mSpacing = mSide / static_cast<double>(mStrips);
        const double swath = mSpacing / (1.0 - kOverlap);
        mAltitude = std::max(kMinAltitude, 0.5 * swath / std::tan(kMaxHalfAngle));
        mHalfAngle = std::atan(0.5 * swath / mAltitude);
        // Pulses per m2 of one strip so that, with overlap and echoes, the area gets the target.
        const double stripDensity =
            kTargetDensity * (1.0 - kOverlap) / std::max(0.2, pointsPerPulse);
        const double d = 1.0 / std::sqrt(stripDensity);
        mPerLine = std::max<std::int64_t>(4, std::llround(swath / d));
        const double dx = swath / static_cast<double>(mPerLine);
        mLineSpacing = 1.0 / (stripDensity * dx);
        mLines =
            std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(mSide / mLineSpacing)));
        mLinePeriodS = mLineSpacing / kSpeedMps;
        mStripS = static_cast<double>(mLines) * mLinePeriodS;
        mPassS = static_cast<double>(mStrips) * (mStripS + kTurnS);
        Rng rng(hashOf(seed, 0xA77));
        mRollPhase = rng.range(0.0, 2.0 * kPi);
        mPitchPhase = rng.range(0.0, 2.0 * kPi);
    }

    std::uint64_t pulsesPerPass() const override {
        return static_cast<std::uint64_t>(mStrips * mLines * mPerLine);
    }

    ScanLayout layout() const override {
        ScanLayout l;
        l.bounds.min = glm::dvec3(0.0, 0.0, -kTerrainAmplitude);
        l.bounds.max = glm::dvec3(mSide, mSide, kTerrainAmplitude + kLayerTop);
        l.targetDensityPerM2 = kTargetDensity;
        return l;
    }

    void scan(std::uint64_t first, std::uint64_t count, PointChunk& out) const override {
        std::array<Lot, 16> cache;
        const auto perPass = pulsesPerPass();
        const auto perStrip = static_cast<std::uint64_t>(mLines * mPerLine);
        const auto perLine = static_cast<std::uint64_t>(mPerLine);
        double warmRange = 0.0;
        std::uint64_t wobbleLine = ~0ull;
        double rollWobble = 0.0, pitch = 0.0;
        for (std::uint64_t p = first; p < first + count; ++p) {
            const std::uint64_t pass = p / perPass;
            const std::uint64_t q = p % perPass;
            const std::uint64_t strip = q / perStrip;
            const std::uint64_t line = (q % perStrip) / perLine;
            const std::uint64_t k = q % perLine;
            const double inLine = (static_cast<double>(k) + 0.5) / static_cast<double>(mPerLine);
            const double tStrip = (static_cast<double>(line) + inLine) * mLinePeriodS;
            const double gps = kGpsStart + static_cast<double>(pass) * mPassS +
                               static_cast<double>(strip) * (mStripS + kTurnS) + tStrip;

            // The mirror swings one way on even lines and back on odd ones; the aircraft rolls
            // and pitches a little, so the pattern is not a perfect grid.
            const double sweep = (line % 2 == 0) ? inLine : 1.0 - inLine;
            const std::uint64_t lineKey = p / perLine;
            if (lineKey != wobbleLine) {  // attitude drifts slowly: once per scan line is enough
                wobbleLine = lineKey;
                rollWobble = 0.002 * std::sin(0.31 * gps + mRollPhase);
                pitch = 0.0015 * std::sin(0.23 * gps + mPitchPhase);
            }
            const double roll = -mHalfAngle + 2.0 * mHalfAngle * sweep + rollWobble;
            double along = tStrip * kSpeedMps;
            if (strip % 2 == 1) along = mSide - along;
            const double shift = (pass / 2) % 2 == 1 ? 0.5 : 0.0;
            double across = (static_cast<double>(strip) + 0.5 + shift) * mSpacing;

            glm::dvec3 dir(std::sin(roll), std::sin(pitch), -std::cos(roll) * std::cos(pitch));
            glm::dvec3 origin(across, along, mAltitude);
            if (pass % 2 == 1) {  // cross strips
                std::swap(origin.x, origin.y);
                std::swap(dir.x, dir.y);
            }
            Ray ray{origin, glm::normalize(dir)};
            Rng rng(hashOf(mSeed, p, 0x5CA7));
            Pulse pulse;
            cast(ray, rng, cache, warmRange, pulse);
            // Returns outside the project area are clipped, as delivered tiles are.
            int kept = 0;
            for (int e = 0; e < pulse.count; ++e) {
                const glm::dvec3 hit = ray.origin + ray.direction * pulse.echoes[e].t;
                if (hit.x >= 0.0 && hit.y >= 0.0 && hit.x <= mSide && hit.y <= mSide)
                    pulse.echoes[kept++] = pulse.echoes[e];
            }
            pulse.count = kept;
            emitPulse(pulse, ray, gps, 3000.0, rng, out);
        }
    }

  private:
    double terrain(double x, double y) const {
        return 6.0 * valueNoise(mNoiseSeed, x / 500.0, y / 500.0) +
               2.0 * valueNoise(mNoiseSeed + 1, x / 160.0, y / 160.0) +
               0.4 * valueNoise(mNoiseSeed + 2, x / 45.0, y / 45.0);
    }

    BlockType blockType(std::int64_t bi, std::int64_t bj) const {
        const double u = unitOf(
            hashOf(mSeed, static_cast<std::uint64_t>(bi), static_cast<std::uint64_t>(bj), 0xB10C));
        return u < 0.65 ? BlockType::Built : (u < 0.85 ? BlockType::Park : BlockType::Field);
    }

    static std::int64_t floorDiv(std::int64_t a, std::int64_t b) {
        return a / b - ((a % b != 0) && ((a < 0) != (b < 0)));
    }

    Part makePart(double x0, double x1, double y0, double y1, double base, double eave,
                  int roofType, double slope, const Surface& roof, const Surface& facade) const {
        Part part;
        part.roof = roof;
        part.facade = facade;
        auto add = [&](glm::dvec3 n, double d) { part.planes[part.count++] = plane(n, d); };
        add({-1, 0, 0}, -x0);
        add({1, 0, 0}, x1);
        add({0, -1, 0}, -y0);
        add({0, 1, 0}, y1);
        add({0, 0, -1}, -base);
        const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
        const double hx = 0.5 * (x1 - x0), hy = 0.5 * (y1 - y0);
        if (roofType == 0) {
            add({0, 0, 1}, eave);
            return part;
        }
        // Ridge along the long axis; hipped roofs slope on the short ends too.
        const bool ridgeAlongY = hy >= hx;
        const double hw = ridgeAlongY ? hx : hy, hl = ridgeAlongY ? hy : hx;
        const double c = ridgeAlongY ? cx : cy, cl = ridgeAlongY ? cy : cx;
        const glm::dvec3 across = ridgeAlongY ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
        const glm::dvec3 along = ridgeAlongY ? glm::dvec3(0, 1, 0) : glm::dvec3(1, 0, 0);
        const glm::dvec3 up(0, 0, 1);
        // z <= eave + slope * (hw - |u|)  <=>  z +- slope*(u - c) <= eave + slope*hw
        add(up + slope * across, eave + slope * hw + slope * c);
        add(up - slope * across, eave + slope * hw - slope * c);
        if (roofType == 2) {
            add(up + slope * along, eave + slope * hl + slope * cl);
            add(up - slope * along, eave + slope * hl - slope * cl);
        }
        return part;
    }

    /** A tree (or shrub) at (tx, ty) unless its crown would touch a building part. */
    bool addTreeAt(Lot& lot, Rng& rng, double tx, double ty, double r, bool shrub,
                   const Part* avoid, int avoidCount) const {
        if (lot.trees >= kMaxTrees) return false;
        for (int a = 0; a < avoidCount; ++a) {
            // planes 0-3 are the footprint: -x <= -x0, x <= x1, -y <= -y0, y <= y1
            const auto& pl = avoid[a].planes;
            const bool clear = tx + r + 0.5 < -pl[0].d || tx - r - 0.5 > pl[1].d ||
                               ty + r + 0.5 < -pl[2].d || ty - r - 0.5 > pl[3].d;
            if (!clear) return false;
        }
        Tree& t = lot.tree[lot.trees++];
        const double ground = terrain(tx, ty);
        const double rz = shrub ? r * rng.range(0.5, 0.8) : r * rng.range(0.8, 1.4);
        const double trunk = shrub ? 0.0 : rng.range(1.5, 5.0);
        t.centre = glm::dvec3(tx, ty, ground + trunk + rz);
        t.radii = glm::dvec3(r, r, rz);
        t.groundZ = ground;
        const float g = static_cast<float>(rng.range(0.75, 1.15));
        const bool conifer = !shrub && rng.chance(0.25);
        const glm::vec3 leaf = conifer ? glm::vec3(40, 70, 45) : glm::vec3(70, 110, 50);
        t.leaves = makeSurface(leaf * g, 0.45f, 5, 0.12f);
        return true;
    }

    /** A tree somewhere in [x0, x1] x [y0, y1], a few tries to avoid buildings. */
    void addTree(Lot& lot, Rng& rng, double x0, double x1, double y0, double y1, bool shrub,
                 const Part* avoid, int avoidCount) const {
        for (int attempt = 0; attempt < 6; ++attempt) {
            double r = shrub ? rng.range(0.5, 1.5) : rng.range(2.0, 5.0);
            r = std::min(r, 0.45 * std::min(x1 - x0, y1 - y0));
            if (r < 0.3) return;
            const double tx = rng.range(x0 + r, x1 - r), ty = rng.range(y0 + r, y1 - r);
            if (addTreeAt(lot, rng, tx, ty, r, shrub, avoid, avoidCount)) return;
        }
    }

    /** Rows of street trees on the sidewalks the lot faces (its cell includes half the street). */
    void addStreetTrees(Lot& lot, Rng& rng, std::int64_t i, std::int64_t j, std::int64_t li,
                        std::int64_t lj) const {
        const double cx0 = static_cast<double>(i) * kLotPitch,
                     cy0 = static_cast<double>(j) * kLotPitch;
        for (int edge = 0; edge < 4; ++edge) {
            const bool faces = (edge == 0 && li == 0) || (edge == 1 && li == 2) ||
                               (edge == 2 && lj == 0) || (edge == 3 && lj == 2);
            if (!faces) continue;
            for (double along = 5.0; along <= kLotPitch - 5.0; along += 10.0) {
                if (!rng.chance(0.7)) continue;
                const double r = rng.range(1.8, 3.0);
                const double off = kStreetHalf - 1.0;  // on the sidewalk, near the kerb
                const double tx = edge == 0   ? cx0 + off
                                  : edge == 1 ? cx0 + kLotPitch - off
                                              : cx0 + along;
                const double ty = edge == 2   ? cy0 + off
                                  : edge == 3 ? cy0 + kLotPitch - off
                                              : cy0 + along;
                addTreeAt(lot, rng, tx, ty, r, false, lot.part, lot.parts);
            }
        }
    }

    void makeLot(std::int64_t i, std::int64_t j, Lot& lot) const {
        lot = Lot{};
        lot.i = i;
        lot.j = j;
        lot.valid = true;
        const std::int64_t bi = floorDiv(i, 3), bj = floorDiv(j, 3);
        const std::int64_t li = i - 3 * bi, lj = j - 3 * bj;
        lot.type = blockType(bi, bj);
        const double x0 = static_cast<double>(i) * kLotPitch + (li == 0 ? kStreetHalf : 0.5);
        const double x1 = static_cast<double>(i + 1) * kLotPitch - (li == 2 ? kStreetHalf : 0.5);
        const double y0 = static_cast<double>(j) * kLotPitch + (lj == 0 ? kStreetHalf : 0.5);
        const double y1 = static_cast<double>(j + 1) * kLotPitch - (lj == 2 ? kStreetHalf : 0.5);
        Rng rng(
            hashOf(mSeed, static_cast<std::uint64_t>(i), static_cast<std::uint64_t>(j), 0x1071));
        lot.yardTint = static_cast<float>(rng.range(0.8, 1.15));
        lot.paved = rng.chance(0.3);

        if (lot.type == BlockType::Built && rng.chance(0.85)) {
            const double cxScene = 0.5 * mSide;
            const double dx = 0.5 * (x0 + x1) - cxScene, dy = 0.5 * (y0 + y1) - cxScene;
            const double core =
                std::exp(-(dx * dx + dy * dy) / std::pow(0.25 * mSide + 200.0, 2.0));
            const bool tall = rng.chance(0.7 * core);
            const double uw = x1 - x0, ul = y1 - y0;
            const double w = uw * rng.range(tall ? 0.6 : 0.4, 0.85);
            const double l = ul * rng.range(tall ? 0.6 : 0.4, 0.85);
            const double bx0 = x0 + rng.range(0.0, uw - w), by0 = y0 + rng.range(0.0, ul - l);
            const double bx1 = bx0 + w, by1 = by0 + l;
            const double ground = terrain(0.5 * (bx0 + bx1), 0.5 * (by0 + by1));
            const double base = ground - 4.0;
            static const glm::vec3 kFacades[] = {
                {210, 200, 180}, {230, 225, 215}, {160, 80, 60}, {190, 170, 140}, {150, 150, 155}};
            static const glm::vec3 kTiles[] = {
                {165, 70, 50}, {120, 60, 45}, {85, 85, 90}, {60, 60, 65}, {90, 120, 110}};
            static const glm::vec3 kFlat[] = {{110, 110, 110}, {70, 70, 75}, {140, 135, 125}};
            const Surface facade = makeSurface(kFacades[rng.below(5)], 0.5f, 6);
            if (tall) {
                const double eave = ground + rng.range(18.0, 55.0);
                const Surface roof = makeSurface(kFlat[rng.below(3)], 0.35f, 6);
                lot.part[lot.parts++] =
                    makePart(bx0, bx1, by0, by1, base, eave, 0, 0.0, roof, facade);
                // A stair or plant housing on the roof.
                const double hw = rng.range(2.0, 4.0), hl = rng.range(2.0, 5.0);
                const double hx =
                    rng.range(bx0 + hw + 1.0, std::max(bx0 + hw + 1.0, bx1 - hw - 1.0));
                const double hy =
                    rng.range(by0 + hl + 1.0, std::max(by0 + hl + 1.0, by1 - hl - 1.0));
                lot.part[lot.parts++] = makePart(hx - hw, hx + hw, hy - hl, hy + hl, eave - 1.0,
                                                 eave + rng.range(2.5, 4.0), 0, 0.0, roof, facade);
            } else {
                const double eave = ground + rng.range(4.0, 12.0);
                const double u = rng.uniform();
                const int roofType = u < 0.35 ? 0 : (u < 0.75 ? 1 : 2);
                const double slope = std::tan(rng.range(25.0, 45.0) * kPi / 180.0);
                const Surface roof = roofType == 0 ? makeSurface(kFlat[rng.below(3)], 0.35f, 6)
                                                   : makeSurface(kTiles[rng.below(5)], 0.4f, 6);
                lot.part[lot.parts++] =
                    makePart(bx0, bx1, by0, by1, base, eave, roofType, slope, roof, facade);
                // A lower wing along one side where the lot leaves room for it.
                if (rng.chance(0.4) && bx1 + 4.0 < x1) {
                    const double wx1 = std::min(x1, bx1 + rng.range(4.0, 9.0));
                    const double wy0 = by0 + rng.range(0.0, 0.4) * l;
                    const double wy1 = std::min(by1, wy0 + rng.range(0.3, 0.6) * l + 3.0);
                    lot.part[lot.parts++] =
                        makePart(bx1 - 0.5, wx1, wy0, wy1, base, eave - rng.range(1.0, 3.0), 0, 0.0,
                                 makeSurface(kFlat[rng.below(3)], 0.35f, 6), facade);
                }
            }
            const int yardTrees = 1 + rng.below(3);
            for (int t = 0; t < yardTrees; ++t)
                addTree(lot, rng, x0, x1, y0, y1, rng.chance(0.4), lot.part, lot.parts);
            addStreetTrees(lot, rng, i, j, li, lj);
            return;
        }
        if (lot.type != BlockType::Field) addStreetTrees(lot, rng, i, j, li, lj);
        const int trees = lot.type == BlockType::Park ? 5 + rng.below(6) : rng.below(4);
        for (int t = 0; t < trees; ++t) addTree(lot, rng, x0, x1, y0, y1, false, nullptr, 0);
        const int shrubs = rng.below(3);
        for (int t = 0; t < shrubs; ++t) addTree(lot, rng, x0, x1, y0, y1, true, nullptr, 0);
    }

    const Lot& lotAt(std::int64_t i, std::int64_t j, std::array<Lot, 16>& cache) const {
        Lot& slot = cache[static_cast<std::size_t>((i * 7 + j * 13) & 15)];
        if (!slot.valid || slot.i != i || slot.j != j) makeLot(i, j, slot);
        return slot;
    }

    Surface groundSurface(double x, double y, const Lot* lot) const {
        const double bx = x - std::round(x / kBlockPitch) * kBlockPitch;
        const double by = y - std::round(y / kBlockPitch) * kBlockPitch;
        const double ax = std::abs(bx), ay = std::abs(by);
        const double street = std::min(ax, ay);
        if (street < kCarriageHalf) {
            // Dashed centre lines, not inside crossings.
            const bool onX = ax < 0.08 && ay > kStreetHalf && std::fmod(std::abs(y), 9.0) < 4.5;
            const bool onY = ay < 0.08 && ax > kStreetHalf && std::fmod(std::abs(x), 9.0) < 4.5;
            if (onX || onY) return makeSurface({225, 225, 220}, 0.6f, 2, 0.04f);
            return makeSurface({72, 72, 75}, 0.15f, 2, 0.08f);
        }
        if (street < kStreetHalf) return makeSurface({150, 146, 140}, 0.3f, 2, 0.06f);
        const float tint = lot ? lot->yardTint : 1.0f;
        const double patch =
            unitOf(latticeHash(mNoiseSeed + 9, static_cast<std::int64_t>(std::floor(x / 3.0)),
                               static_cast<std::int64_t>(std::floor(y / 3.0))));
        if (lot && lot->type == BlockType::Built && lot->paved)
            return makeSurface(glm::vec3(135, 130, 125) * tint, 0.3f, 2, 0.06f);
        if (lot && lot->type == BlockType::Field && patch < 0.3)
            return makeSurface(glm::vec3(125, 100, 72) * tint, 0.3f, 2, 0.08f);
        return makeSurface(glm::vec3(88, 122, 58) * (tint * static_cast<float>(0.9 + 0.2 * patch)),
                           0.4f, 2, 0.08f);
    }

    void cast(const Ray& ray, Rng& rng, std::array<Lot, 16>& cache, double& warmRange,
              Pulse& pulse) const {
        // Terrain: fixed-point iteration on the heightfield; it contracts fast because rays are
        // within 20 degrees of nadir and slopes are gentle.
        // Neighbouring pulses hit nearly the same height, so the previous range is a warm start.
        const double dz = -ray.direction.z;
        double tGround =
            warmRange > 0.0 ? warmRange : (ray.origin.z - terrain(ray.origin.x, ray.origin.y)) / dz;
        for (int it = 0; it < 10; ++it) {
            const glm::dvec3 p = ray.origin + ray.direction * tGround;
            const double next = (ray.origin.z - terrain(p.x, p.y)) / dz;
            const bool converged = std::abs(next - tGround) < 1e-4;
            tGround = next;
            if (converged) break;
        }
        warmRange = tGround;
        double tSolid = tGround;
        glm::dvec3 solidNormal(0.0, 0.0, 1.0);
        const Surface* solidSurface = nullptr;

        struct Crown {
            double tIn, tOut;
            const Tree* tree;
        };
        Crown crowns[8];
        int crownCount = 0;

        // Walk the lots the ray crosses between the top of the object layer and the ground.
        const double tTop = std::max(0.0, (ray.origin.z - (kTerrainAmplitude + kLayerTop)) / dz);
        const glm::dvec3 start = ray.origin + ray.direction * tTop;
        std::int64_t ci = static_cast<std::int64_t>(std::floor(start.x / kLotPitch));
        std::int64_t cj = static_cast<std::int64_t>(std::floor(start.y / kLotPitch));
        const double ddx = ray.direction.x, ddy = ray.direction.y;
        const int stepI = ddx > 0 ? 1 : -1, stepJ = ddy > 0 ? 1 : -1;
        const double nextX = static_cast<double>(ci + (stepI > 0 ? 1 : 0)) * kLotPitch;
        const double nextY = static_cast<double>(cj + (stepJ > 0 ? 1 : 0)) * kLotPitch;
        double tMaxX = ddx != 0.0 ? tTop + (nextX - start.x) / ddx : kNoHit;
        double tMaxY = ddy != 0.0 ? tTop + (nextY - start.y) / ddy : kNoHit;
        const double tDeltaX = ddx != 0.0 ? kLotPitch / std::abs(ddx) : kNoHit;
        const double tDeltaY = ddy != 0.0 ? kLotPitch / std::abs(ddy) : kNoHit;
        double tCell = tTop;
        const Lot* groundLot = nullptr;
        for (int steps = 0; steps < 16 && tCell <= tSolid; ++steps) {
            const Lot& lot = lotAt(ci, cj, cache);
            const double tCellEnd = std::min(tMaxX, tMaxY);
            if (tGround >= tCell && tGround <= tCellEnd) groundLot = &lot;
            for (int k = 0; k < lot.parts; ++k) {
                double t;
                glm::dvec3 n;
                if (rayConvex(ray, lot.part[k].planes.data(), lot.part[k].count, 0.0, t, n) &&
                    t < tSolid) {
                    tSolid = t;
                    solidNormal = n;
                    solidSurface = n.z > 0.2 ? &lot.part[k].roof : &lot.part[k].facade;
                }
            }
            for (int k = 0; k < lot.trees && crownCount < 8; ++k) {
                double t0, t1;
                if (rayEllipsoid(ray, lot.tree[k].centre, lot.tree[k].radii, t0, t1) && t0 > 0.0)
                    crowns[crownCount++] = Crown{t0, t1, &lot.tree[k]};
            }
            if (tMaxX < tMaxY) {
                tCell = tMaxX;
                tMaxX += tDeltaX;
                ci += stepI;
            } else {
                tCell = tMaxY;
                tMaxY += tDeltaY;
                cj += stepJ;
            }
        }

        for (int a = 1; a < crownCount; ++a)  // a handful at most: insertion sort by entry
            for (int b = a; b > 0 && crowns[b].tIn < crowns[b - 1].tIn; --b)
                std::swap(crowns[b], crowns[b - 1]);
        bool alive = true;
        for (int k = 0; k < crownCount && alive; ++k) {
            if (crowns[k].tIn >= tSolid) break;
            const Tree& tree = *crowns[k].tree;
            const int before = pulse.count;
            alive = crownEchoes(crowns[k].tIn, std::min(crowns[k].tOut, tSolid), tree.centre,
                                tree.radii, ray, tree.leaves, 1.2, rng, pulse);
            for (int e = before; e < pulse.count; ++e) {
                const double height =
                    ray.origin.z + ray.direction.z * pulse.echoes[e].t - tree.groundZ;
                pulse.echoes[e].surface.classification = height < 2.0 ? 3 : (height < 5.0 ? 4 : 5);
            }
        }
        if (!alive || pulse.count >= kMaxEchoes) return;
        Echo solid;
        solid.t = tSolid;
        solid.normal = solidNormal;
        if (solidSurface) {
            solid.surface = *solidSurface;
        } else {
            const glm::dvec3 p = ray.origin + ray.direction * tGround;
            solid.surface = groundSurface(p.x, p.y, groundLot);
        }
        pulse.add(solid);
    }

    std::uint64_t mSeed;
    std::uint64_t mNoiseSeed;
    double mSide = 0.0;
    std::int64_t mStrips = 1;
    double mSpacing = 0.0;
    double mAltitude = 0.0;
    double mHalfAngle = 0.0;
    std::int64_t mPerLine = 4;
    double mLineSpacing = 1.0;
    std::int64_t mLines = 1;
    double mLinePeriodS = 0.0;
    double mStripS = 0.0;
    double mPassS = 0.0;
    double mRollPhase = 0.0;
    double mPitchPhase = 0.0;
};

}  // namespace

std::unique_ptr<ScanSource> makeAerialSource(std::uint64_t seed, std::uint64_t points,
                                             double pointsPerPulse) {
    return std::make_unique<AerialSource>(seed, points, pointsPerPulse);
}

}  // namespace pcvr::cloud::detail
