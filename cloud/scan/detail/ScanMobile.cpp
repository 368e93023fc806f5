// Mobile laser scanning of a street: a car drives along the street axis (x) with a line scanner
// on its roof that rotates in the plane across the track, so each turn is one profile. The street
// has a cambered road, parking lanes, kerbs, sidewalks, facades with recessed windows on both
// sides (gaps and side streets between them), a back row of buildings, street lights, trees and
// parked cars. Later passes drive back on the other lane, as survey vehicles do.

#include "cloud/scan/detail/ScanCommon.h"

namespace pcvr::cloud::detail {
namespace {

constexpr double kPulseRateHz = 500000.0;
constexpr std::int64_t kPulsesPerProfile = 2500;  // 200 profiles per second
constexpr double kSpeedMps = 10.0;
constexpr double kProfileSpacing =
    kSpeedMps * static_cast<double>(kPulsesPerProfile) / kPulseRateHz;
constexpr double kScannerHeight = 2.6;  // above the road
constexpr double kLaneY = 1.8;          // distance of the lane axis from the street axis
constexpr double kMaxRange = 120.0;
constexpr double kBlindHalfAngle = 32.0 * kPi / 180.0;  // the car's own roof, straight down
constexpr double kGpsStart = 3.1e8;
constexpr double kTurnS = 120.0;

constexpr double kCarriageHalf = 4.0;
constexpr double kKerbY = 6.2;
constexpr double kKerbHeight = 0.12;
constexpr double kBackRowY = 60.0;
constexpr double kLotPitch = 18.0;
constexpr double kPolePitch = 32.0;
constexpr double kTreePitch = 12.0;
constexpr double kCarPitch = 6.0;
constexpr double kBaseAmplitude = 2.0;

struct Building {
    bool present = false;
    double x0 = 0.0, x1 = 0.0;  // along the street
    double facadeY = 0.0;       // distance of the facade from the street axis
    double eave = 0.0;          // above the street base
    double roofSlope = 0.0;     // 0: flat
    double windowPitch = 2.5, windowWidth = 1.3;
    Surface facade, roof, glass;
};

struct Pole {
    double x = 0.0, y = 0.0, r = 0.09, top = 7.5;
};

struct StreetTree {
    bool present = false;
    double x = 0.0, y = 0.0, trunkR = 0.2, trunkTop = 3.0;
    glm::dvec3 radii{2.0};
    double crownZ = 5.0;
    Surface leaves, bark;
};

struct Car {
    bool present = false;
    glm::dvec3 bodyLo{0.0}, bodyHi{0.0}, cabinLo{0.0}, cabinHi{0.0};
    glm::dvec3 wheelLo[4], wheelHi[4];
    Surface paint, glass, tyre;
};

struct Side {
    std::int64_t lotKey = INT64_MIN, poleKey = INT64_MIN, treeKey = INT64_MIN, carKey = INT64_MIN;
    Building building;
    Pole pole;
    StreetTree tree;
    Car car;
};

struct Hit {
    double t = kNoHit;
    glm::dvec3 normal{0.0};
    Surface surface;
    bool drop = false;  // the pulse went through glass: no echo
};

class MobileSource final : public ScanSource {
  public:
    MobileSource(std::uint64_t seed, std::uint64_t points, double pointsPerPulse)
        : mSeed(seed), mNoiseSeed(mix64(seed ^ 0x57EE7ull)) {
        const double pointsPerMetre = kPulseRateHz / kSpeedMps * std::max(0.05, pointsPerPulse);
        const double length = static_cast<double>(points) / pointsPerMetre;
        mProfiles = std::max<std::int64_t>(
            1, static_cast<std::int64_t>(std::ceil(length / kProfileSpacing)));
        mLength = static_cast<double>(mProfiles) * kProfileSpacing;
        mPassS = mLength / kSpeedMps + kTurnS;
    }

    std::uint64_t pulsesPerPass() const override {
        return static_cast<std::uint64_t>(mProfiles * kPulsesPerProfile);
    }

    ScanLayout layout() const override {
        ScanLayout l;
        l.bounds.min = glm::dvec3(0.0, -kBackRowY, -kBaseAmplitude - 0.5);
        l.bounds.max = glm::dvec3(mLength, kBackRowY, kBaseAmplitude + 40.0);
        return l;
    }

    void scan(std::uint64_t first, std::uint64_t count, PointChunk& out) const override {
        Side sides[2];
        const auto perPass = pulsesPerPass();
        for (std::uint64_t p = first; p < first + count; ++p) {
            const std::uint64_t pass = p / perPass;
            const std::uint64_t q = p % perPass;
            const double tPass = static_cast<double>(q) / kPulseRateHz;
            const double gps = kGpsStart + static_cast<double>(pass) * mPassS + tPass;
            const bool back = pass % 2 == 1;
            const double x = back ? mLength - tPass * kSpeedMps : tPass * kSpeedMps;
            const auto k = static_cast<std::int64_t>(q % kPulsesPerProfile);
            // The mirror turns the same way on both drives; the drive back sees it mirrored.
            double phi =
                2.0 * kPi * (static_cast<double>(k) + 0.5) / static_cast<double>(kPulsesPerProfile);
            if (back) phi = kPi - phi;
            const double down = std::abs(std::remainder(phi + 0.5 * kPi, 2.0 * kPi));
            if (down < kBlindHalfAngle) continue;

            const double base = baseHeight(x);
            Ray ray{glm::dvec3(x, back ? kLaneY : -kLaneY, base + kScannerHeight),
                    glm::dvec3(0.0, std::cos(phi), std::sin(phi))};
            updateSide(sides[0], -1, x);
            updateSide(sides[1], 1, x);
            Rng rng(hashOf(mSeed, p, 0x30B1));
            Pulse pulse;
            cast(ray, base, sides, rng, pulse);
            emitPulse(pulse, ray, gps, 60.0, rng, out);
        }
    }

  private:
    double baseHeight(double x) const {
        return kBaseAmplitude * valueNoise(mNoiseSeed, x / 350.0, 0.5);
    }

    std::uint64_t key(int side, std::int64_t cell, std::uint64_t what) const {
        return hashOf(mSeed, static_cast<std::uint64_t>(cell), static_cast<std::uint64_t>(side + 2),
                      what);
    }

    void updateSide(Side& s, int side, double x) const {
        const double sy = static_cast<double>(side);
        const auto lot = static_cast<std::int64_t>(std::floor(x / kLotPitch));
        if (lot != s.lotKey) {
            s.lotKey = lot;
            Rng rng(key(side, lot, 0x101));
            Building& b = s.building;
            b = Building{};
            b.present = !rng.chance(0.08);  // else a side street
            const double lotX0 = static_cast<double>(lot) * kLotPitch;
            b.x0 = lotX0 + (rng.chance(0.25) ? rng.range(2.0, 6.0) : 0.0);
            b.x1 = lotX0 + kLotPitch;
            b.facadeY = kKerbY + rng.range(2.5, 5.5);
            b.eave = rng.range(8.0, 24.0);
            b.roofSlope = rng.chance(0.5) ? std::tan(rng.range(30.0, 45.0) * kPi / 180.0) : 0.0;
            b.windowPitch = rng.range(2.2, 3.2);
            b.windowWidth = rng.range(1.0, 1.6);
            static const glm::vec3 kPlaster[] = {{215, 205, 185}, {235, 230, 220}, {170, 90, 70},
                                                 {200, 180, 150}, {160, 165, 170}, {225, 200, 160}};
            static const glm::vec3 kRoof[] = {{160, 70, 50}, {90, 90, 95}, {60, 60, 65}};
            b.facade = makeSurface(kPlaster[rng.below(6)], 0.55f, 6);
            b.roof = makeSurface(kRoof[rng.below(3)], 0.35f, 6);
            b.glass = makeSurface({45, 55, 65}, 0.08f, 6, 0.1f);
        }
        const auto poleCell = static_cast<std::int64_t>(std::floor(x / kPolePitch));
        if (poleCell != s.poleKey) {
            s.poleKey = poleCell;
            Rng rng(key(side, poleCell, 0x202));
            s.pole.x =
                static_cast<double>(poleCell) * kPolePitch + rng.range(2.0, kPolePitch - 2.0);
            s.pole.y = sy * (kKerbY + 0.45);
            s.pole.r = rng.range(0.07, 0.11);
            s.pole.top = rng.range(6.5, 8.5);
        }
        const auto treeCell = static_cast<std::int64_t>(std::floor(x / kTreePitch));
        if (treeCell != s.treeKey) {
            s.treeKey = treeCell;
            Rng rng(key(side, treeCell, 0x303));
            StreetTree& t = s.tree;
            t.present = rng.chance(0.55);
            const double r = rng.range(1.8, 3.5);
            t.radii = glm::dvec3(r, r, r * rng.range(0.9, 1.3));
            t.x = static_cast<double>(treeCell) * kTreePitch + rng.range(r, kTreePitch - r);
            t.y = sy * (kKerbY + 1.4);
            t.trunkR = rng.range(0.12, 0.25);
            t.trunkTop = rng.range(2.5, 4.0);
            t.crownZ = kKerbHeight + t.trunkTop + t.radii.z * 0.8;
            t.leaves = makeSurface(
                glm::vec3(65, 110, 50) * static_cast<float>(rng.range(0.8, 1.15)), 0.45f, 5, 0.12f);
            t.bark = makeSurface({95, 75, 60}, 0.35f, 5);
        }
        const auto carCell = static_cast<std::int64_t>(std::floor(x / kCarPitch));
        if (carCell != s.carKey) {
            s.carKey = carCell;
            Rng rng(key(side, carCell, 0x404));
            Car& c = s.car;
            c.present = rng.chance(0.55);
            const double len = rng.range(4.0, 4.8), wid = rng.range(1.72, 1.9);
            const double cx =
                static_cast<double>(carCell) * kCarPitch + 0.5 * kCarPitch + rng.range(-0.4, 0.4);
            const double cy = sy * (kKerbY - 1.1);
            c.bodyLo = glm::dvec3(cx - 0.5 * len, cy - 0.5 * wid, 0.3);
            c.bodyHi = glm::dvec3(cx + 0.5 * len, cy + 0.5 * wid, 0.95);
            const double cabin = len * rng.range(0.45, 0.6);
            const double shift = rng.range(-0.1, 0.2) * len;
            c.cabinLo = glm::dvec3(cx - 0.5 * cabin - shift, cy - 0.5 * wid + 0.12, 0.95);
            c.cabinHi =
                glm::dvec3(cx + 0.5 * cabin - shift, cy + 0.5 * wid - 0.12, rng.range(1.4, 1.6));
            for (int w = 0; w < 4; ++w) {
                const double wx = cx + (w < 2 ? -1.0 : 1.0) * (0.5 * len - 0.8);
                const double wy = cy + (w % 2 == 0 ? -1.0 : 1.0) * (0.5 * wid - 0.12);
                c.wheelLo[w] = glm::dvec3(wx - 0.32, wy - 0.11, 0.0);
                c.wheelHi[w] = glm::dvec3(wx + 0.32, wy + 0.11, 0.62);
            }
            static const glm::vec3 kPaint[] = {{200, 30, 30}, {230, 230, 230}, {30, 30, 35},
                                               {40, 70, 150}, {150, 150, 155}, {90, 90, 90}};
            c.paint = makeSurface(kPaint[rng.below(6)], 0.6f, 1, 0.05f);
            c.glass = makeSurface({35, 40, 45}, 0.1f, 1, 0.1f);
            c.tyre = makeSurface({25, 25, 25}, 0.1f, 1, 0.1f);
        }
    }

    static void take(Hit& best, double t, const glm::dvec3& n, const Surface& s) {
        if (t > 1e-6 && t < best.t) {
            best.t = t;
            best.normal = n;
            best.surface = s;
            best.drop = false;
        }
    }

    static bool rayCylinder(const Ray& ray, double cx, double cy, double r, double z0, double z1,
                            double& t, glm::dvec3& n) {
        const double ox = ray.origin.x - cx, oy = ray.origin.y - cy;
        const double dx = ray.direction.x, dy = ray.direction.y;
        const double a = dx * dx + dy * dy;
        if (a < 1e-12) return false;
        const double b = ox * dx + oy * dy;
        const double c = ox * ox + oy * oy - r * r;
        const double disc = b * b - a * c;
        if (disc < 0.0) return false;
        t = (-b - std::sqrt(disc)) / a;
        if (t <= 0.0) return false;
        const double z = ray.origin.z + ray.direction.z * t;
        if (z < z0 || z > z1) return false;
        n = glm::dvec3(ox + dx * t, oy + dy * t, 0.0) / r;
        return true;
    }

    void ground(const Ray& ray, double base, double x, Hit& best) const {
        const double dz = ray.direction.z, dy = ray.direction.y;
        if (dz >= 0.0) return;
        const double oy = ray.origin.y;
        // The road falls 1.5 % from its crown towards the kerbs.
        const double side = dy >= 0.0 ? 1.0 : -1.0;
        auto roadT = [&](double s) {  // plane z = base - 0.015 * s * y
            return (base - 0.015 * s * oy - ray.origin.z) / (dz + 0.015 * s * dy);
        };
        double t = roadT(oy >= 0.0 ? 1.0 : -1.0);
        double y = oy + dy * t;
        if ((y >= 0.0) != (oy >= 0.0)) {  // crossed the crown first
            t = roadT(side);
            y = oy + dy * t;
        }
        if (std::abs(y) <= kKerbY) {
            Surface s = makeSurface({70, 70, 73}, 0.15f, 2, 0.08f);
            const double ay = std::abs(y);
            const bool centre = ay < 0.06 && std::fmod(std::abs(x), 8.0) < 4.0;
            const bool edge = ay > kCarriageHalf - 0.12 && ay < kCarriageHalf;
            if (centre || edge)
                s = makeSurface({225, 225, 220}, 0.6f, 2, 0.04f);
            else if (ay > kCarriageHalf)
                s = makeSurface({82, 80, 80}, 0.18f, 2, 0.08f);
            take(best, t, {0, 0, 1}, s);
            return;
        }
        // The kerb face, then the raised sidewalk or yards beyond it.
        const double tk = (side * kKerbY - oy) / dy;
        const double zk = ray.origin.z + dz * tk;
        const double gutter = base - 0.015 * kKerbY;
        if (zk < base + kKerbHeight && zk >= gutter) {
            take(best, tk, {0, -side, 0}, makeSurface({175, 172, 165}, 0.4f, 2));
            return;
        }
        const double ts = (base + kKerbHeight - ray.origin.z) / dz;
        const double ys = oy + dy * ts;
        const double xs = x;
        const double ay = std::abs(ys);
        if (ay < kKerbY + 3.0) {
            // Paving slabs, each a little different.
            const double tone =
                0.9 + 0.2 * unitOf(latticeHash(mNoiseSeed + 3,
                                               static_cast<std::int64_t>(std::floor(xs / 0.4)),
                                               static_cast<std::int64_t>(std::floor(ys / 0.4))));
            take(best, ts, {0, 0, 1},
                 makeSurface(glm::vec3(160, 152, 140) * static_cast<float>(tone), 0.3f, 2, 0.04f));
        } else {
            take(best, ts, {0, 0, 1}, makeSurface({90, 120, 60}, 0.4f, 2, 0.1f));
        }
    }

    void building(const Ray& ray, double base, const Building& b, double side, Rng& rng,
                  Hit& best) const {
        const double x = ray.origin.x;
        if (!b.present || x < b.x0 || x > b.x1) return;
        const double dy = ray.direction.y * side;
        if (dy <= 0.0) return;
        const double t = (b.facadeY - ray.origin.y * side) / dy;
        const double z = ray.origin.z + ray.direction.z * t - base;
        if (z < -0.5) return;
        if (z <= b.eave) {
            const double u = x - b.x0;
            const double inFloor = std::fmod(z, 3.2);
            const bool window = z > 3.2 && std::fmod(u, b.windowPitch) > 0.5 &&
                                std::fmod(u, b.windowPitch) < 0.5 + b.windowWidth &&
                                inFloor > 0.9 && inFloor < 2.4 && z < b.eave - 0.6;
            const glm::dvec3 n(0.0, -side, 0.0);
            if (!window) {
                take(best, t, n, b.facade);
                return;
            }
            // A recessed pane: the glass lets part of the pulses into the building.
            const double tw = (b.facadeY + 0.25 - ray.origin.y * side) / dy;
            if (tw < best.t) {
                if (rng.chance(0.4)) {
                    best.t = tw;
                    best.drop = true;
                } else {
                    take(best, tw, n, b.glass);
                }
            }
            return;
        }
        if (b.roofSlope <= 0.0) return;
        // Pitched roof rising from the eave to a ridge 6 m behind the facade:
        // z = base + eave + slope * (side*y - facadeY).
        const double dzr = ray.direction.z - b.roofSlope * dy;
        if (dzr <= 0.0) return;
        const double tr =
            (base + b.eave + b.roofSlope * (ray.origin.y * side - b.facadeY) - ray.origin.z) / -dzr;
        const double yr = (ray.origin.y + ray.direction.y * tr) * side;
        if (tr > 0.0 && yr >= b.facadeY && yr <= b.facadeY + 6.0)
            take(best, tr, glm::normalize(glm::dvec3(0.0, b.roofSlope * side, 1.0)), b.roof);
    }

    void cast(const Ray& ray, double base, const Side* sides, Rng& rng, Pulse& pulse) const {
        Hit best;
        const double x = ray.origin.x;
        ground(ray, base, x, best);
        for (int s = 0; s < 2; ++s) {
            const Side& sd = sides[s];
            const double side = s == 0 ? -1.0 : 1.0;
            building(ray, base, sd.building, side, rng, best);
            double t;
            glm::dvec3 n;
            if (rayCylinder(ray, sd.pole.x, sd.pole.y, sd.pole.r, base, base + sd.pole.top, t, n))
                take(best, t, n, makeSurface({120, 125, 130}, 0.5f, 1));
            const glm::dvec3 armLo(sd.pole.x - 0.06, std::min(sd.pole.y, sd.pole.y - side * 1.6),
                                   base + sd.pole.top - 0.25);
            const glm::dvec3 armHi(sd.pole.x + 0.06, std::max(sd.pole.y, sd.pole.y - side * 1.6),
                                   base + sd.pole.top - 0.1);
            if (rayBox(ray, armLo, armHi, 0.0, t, n))
                take(best, t, n, makeSurface({120, 125, 130}, 0.5f, 1));
            if (sd.car.present) {
                const glm::dvec3 lift(0.0, 0.0, base - 0.015 * std::abs(sd.car.bodyLo.y));
                if (rayBox(ray, sd.car.bodyLo + lift, sd.car.bodyHi + lift, 0.0, t, n))
                    take(best, t, n, sd.car.paint);
                if (rayBox(ray, sd.car.cabinLo + lift, sd.car.cabinHi + lift, 0.0, t, n))
                    take(best, t, n, n.z > 0.5 ? sd.car.paint : sd.car.glass);
                for (int w = 0; w < 4; ++w)
                    if (rayBox(ray, sd.car.wheelLo[w] + lift, sd.car.wheelHi[w] + lift, 0.0, t, n))
                        take(best, t, n, sd.car.tyre);
            }
            if (sd.tree.present && rayCylinder(ray, sd.tree.x, sd.tree.y, sd.tree.trunkR, base,
                                               base + sd.tree.trunkTop + 1.0, t, n))
                take(best, t, n, sd.tree.bark);
        }
        // The back row across the blocks, seen through gaps and side streets.
        {
            const double dy = ray.direction.y;
            if (dy != 0.0) {
                const double side = dy > 0.0 ? 1.0 : -1.0;
                const double t = (side * kBackRowY - ray.origin.y) / dy;
                const double z = ray.origin.z + ray.direction.z * t - base;
                const auto seg = static_cast<std::int64_t>(std::floor(x / 25.0));
                const double height =
                    12.0 + 12.0 * unitOf(hashOf(mSeed, static_cast<std::uint64_t>(seg),
                                                side > 0 ? 1u : 2u, 0x505));
                if (z >= -0.5 && z <= height)
                    take(best, t, {0.0, -side, 0.0}, makeSurface({185, 180, 170}, 0.5f, 6));
            }
        }
        // Crowns in front of the first solid surface give echoes; the rest of the pulse goes on.
        bool alive = true;
        struct Crown {
            double tIn, tOut;
            const StreetTree* tree;
        } crowns[2];
        int crownCount = 0;
        for (int s = 0; s < 2; ++s) {
            const StreetTree& tr = sides[s].tree;
            double t0, t1;
            if (tr.present &&
                rayEllipsoid(ray, glm::dvec3(tr.x, tr.y, base + tr.crownZ), tr.radii, t0, t1) &&
                t0 > 0.0 && t0 < best.t)
                crowns[crownCount++] = Crown{t0, std::min(t1, best.t), &tr};
        }
        if (crownCount == 2 && crowns[1].tIn < crowns[0].tIn) std::swap(crowns[0], crowns[1]);
        for (int k = 0; k < crownCount && alive; ++k) {
            const StreetTree& tr = *crowns[k].tree;
            const int before = pulse.count;
            const glm::dvec3 centre(tr.x, tr.y, base + tr.crownZ);
            alive = crownEchoes(crowns[k].tIn, crowns[k].tOut, centre, tr.radii, ray, tr.leaves,
                                0.8, rng, pulse);
            for (int e = before; e < pulse.count; ++e) {
                if (pulse.echoes[e].t > kMaxRange) {
                    pulse.count = e;
                    break;
                }
                const double h = ray.origin.z + ray.direction.z * pulse.echoes[e].t - base;
                pulse.echoes[e].surface.classification = h < 2.0 ? 3 : (h < 5.0 ? 4 : 5);
            }
        }
        if (!alive || best.drop || best.t > kMaxRange || pulse.count >= kMaxEchoes) return;
        Echo e;
        e.t = best.t;
        e.normal = best.normal;
        e.surface = best.surface;
        pulse.add(e);
    }

    std::uint64_t mSeed;
    std::uint64_t mNoiseSeed;
    std::int64_t mProfiles = 1;
    double mLength = 0.0;
    double mPassS = 0.0;
};

}  // namespace

std::unique_ptr<ScanSource> makeMobileSource(std::uint64_t seed, std::uint64_t points,
                                             double pointsPerPulse) {
    return std::make_unique<MobileSource>(seed, points, pointsPerPulse);
}

}  // namespace pcvr::cloud::detail
