// Terrestrial laser scanning indoors: a floor of rooms on a grid (walls with doorways between
// neighbours, floor, ceiling, tables, boxes and cabinets), one scanner station per scanned room.
// Each station sweeps a spherical grid (azimuth columns, elevation -60..90 degrees), so density
// falls with the square of the range; rays stop at the first surface, so walls occlude and only
// doorways let rays into the next room. The rooms are closed, so every ray returns exactly once.

#include "cloud/scan/detail/ScanCommon.h"

namespace pcvr::cloud::detail {
namespace {

constexpr double kPointsPerStation = 2.0e6;
constexpr double kPulseRateHz = 250000.0;
constexpr double kSetupS = 600.0;  // moving the tripod between stations
constexpr double kGpsStart = 3.2e8;
constexpr double kMinElevation = -60.0 * kPi / 180.0;  // below that the tripod hides the floor
constexpr double kMaxElevation = 0.5 * kPi;
constexpr double kWallHalf = 0.1;
constexpr double kDoorHeight = 2.1;
constexpr double kStationHeight = 1.5;

struct Door {
    bool present = false;
    double lo = 0.0, hi = 0.0;  // along the wall, world coordinates
};

struct Item {
    glm::dvec3 lo, hi;
    Surface surface;
};

/** Indoor paint and wood vary less in colour than outdoor materials. */
constexpr float kIndoorNoise = 0.04f;

struct Room {
    Surface wall, floor, ceiling;
    int floorPattern = 0;  // 0 planks, 1 tiles, 2 carpet
    std::size_t firstItem = 0, itemCount = 0;
};

class IndoorSource final : public ScanSource {
  public:
    IndoorSource(std::uint64_t seed, std::uint64_t points, double /*every ray hits*/)
        : mSeed(seed) {
        const double n = static_cast<double>(points);
        mStations = std::max<std::int64_t>(1, std::llround(n / kPointsPerStation));
        mNx = static_cast<std::int64_t>(std::ceil(std::sqrt(static_cast<double>(mStations))));
        mNy = (mStations + mNx - 1) / mNx;
        const auto perStation =
            static_cast<double>((points + static_cast<std::uint64_t>(mStations) - 1) /
                                static_cast<std::uint64_t>(mStations));
        const double span = (kMaxElevation - kMinElevation) / (2.0 * kPi);
        mAz = std::max<std::int64_t>(
            4, static_cast<std::int64_t>(std::ceil(std::sqrt(perStation / span))));
        mEl = std::max<std::int64_t>(
            1, static_cast<std::int64_t>(std::ceil(perStation / static_cast<double>(mAz))));

        Rng rng(hashOf(seed, 0x1D00));
        mHeight = rng.range(2.7, 3.3);
        mX.push_back(0.0);
        for (std::int64_t i = 0; i < mNx; ++i) mX.push_back(mX.back() + rng.range(4.0, 9.0));
        mY.push_back(0.0);
        for (std::int64_t j = 0; j < mNy; ++j) mY.push_back(mY.back() + rng.range(4.0, 8.0));

        // Doors: every room opens to its east neighbour; rows are joined through some north doors,
        // at least one per row.
        mDoorX.resize(static_cast<std::size_t>(std::max<std::int64_t>(0, mNx - 1) * mNy));
        mDoorY.resize(static_cast<std::size_t>(mNx * std::max<std::int64_t>(0, mNy - 1)));
        for (std::int64_t i = 0; i + 1 < mNx; ++i)
            for (std::int64_t j = 0; j < mNy; ++j)
                doorX(i, j) = makeDoor(rng, mY[static_cast<std::size_t>(j)],
                                       mY[static_cast<std::size_t>(j + 1)]);
        for (std::int64_t j = 0; j + 1 < mNy; ++j) {
            const std::int64_t forced = rng.below(static_cast<int>(mNx));
            for (std::int64_t i = 0; i < mNx; ++i)
                if (i == forced || rng.chance(0.4))
                    doorY(i, j) = makeDoor(rng, mX[static_cast<std::size_t>(i)],
                                           mX[static_cast<std::size_t>(i + 1)]);
        }

        static const glm::vec3 kWalls[] = {
            {235, 233, 228}, {230, 220, 195}, {200, 205, 210}, {190, 210, 225}, {205, 220, 195}};
        mRooms.resize(static_cast<std::size_t>(mNx * mNy));
        for (std::int64_t j = 0; j < mNy; ++j) {
            for (std::int64_t i = 0; i < mNx; ++i) {
                Room& room = mRooms[static_cast<std::size_t>(j * mNx + i)];
                room.wall = makeSurface(kWalls[rng.below(5)], 0.8f, 6, kIndoorNoise);
                room.ceiling = makeSurface({240, 240, 238}, 0.85f, 6, 0.02f);
                room.floorPattern = rng.below(3);
                static const glm::vec3 kFloors[] = {{155, 112, 72}, {180, 178, 172}, {70, 75, 95}};
                room.floor = makeSurface(kFloors[room.floorPattern], 0.45f, 2, 0.05f);
                const glm::dvec2 lo(mX[static_cast<std::size_t>(i)] + kWallHalf,
                                    mY[static_cast<std::size_t>(j)] + kWallHalf);
                const glm::dvec2 hi(mX[static_cast<std::size_t>(i + 1)] - kWallHalf,
                                    mY[static_cast<std::size_t>(j + 1)] - kWallHalf);
                // The station first, so that no furniture stands where the tripod is.
                const glm::dvec2 st(rng.range(lo.x + 1.0, hi.x - 1.0),
                                    rng.range(lo.y + 1.0, hi.y - 1.0));
                mRoomStation.push_back(glm::dvec3(st, kStationHeight));
                room.firstItem = mItems.size();
                furnish(rng, lo, hi, st);
                room.itemCount = mItems.size() - room.firstItem;
            }
        }
        // Stations walk the rooms row by row, back and forth.
        for (std::int64_t s = 0; s < mStations; ++s) {
            const std::int64_t j = s / mNx, k = s % mNx;
            const std::int64_t i = j % 2 == 0 ? k : mNx - 1 - k;
            mStationRoom.push_back(j * mNx + i);
            mHeading.push_back(rng.range(0.0, 2.0 * kPi));
        }
    }

    std::uint64_t pulsesPerPass() const override {
        return static_cast<std::uint64_t>(mStations * mAz * mEl);
    }

    ScanLayout layout() const override {
        ScanLayout l;
        l.bounds.min = glm::dvec3(0.0, 0.0, 0.0);
        l.bounds.max = glm::dvec3(mX.back(), mY.back(), mHeight);
        for (std::int64_t s = 0; s < mStations; ++s)
            l.stations.push_back(
                mRoomStation[static_cast<std::size_t>(mStationRoom[static_cast<std::size_t>(s)])]);
        for (std::int64_t j = 0; j < mNy; ++j) {
            for (std::int64_t i = 0; i < mNx; ++i) {
                const auto ui = static_cast<std::size_t>(i), uj = static_cast<std::size_t>(j);
                l.rooms.push_back(
                    Box3d{glm::dvec3(mX[ui] + kWallHalf, mY[uj] + kWallHalf, 0.0),
                          glm::dvec3(mX[ui + 1] - kWallHalf, mY[uj + 1] - kWallHalf, mHeight)});
                if (i + 1 < mNx && doorX(i, j).present) {
                    const Door& d = doorX(i, j);
                    l.doorways.push_back(
                        Box3d{glm::dvec3(mX[ui + 1] - kWallHalf, d.lo, 0.0),
                              glm::dvec3(mX[ui + 1] + kWallHalf, d.hi, kDoorHeight)});
                }
                if (j + 1 < mNy && doorY(i, j).present) {
                    const Door& d = doorY(i, j);
                    l.doorways.push_back(
                        Box3d{glm::dvec3(d.lo, mY[uj + 1] - kWallHalf, 0.0),
                              glm::dvec3(d.hi, mY[uj + 1] + kWallHalf, kDoorHeight)});
                }
            }
        }
        return l;
    }

    void scan(std::uint64_t first, std::uint64_t count, PointChunk& out) const override {
        const auto perStation = static_cast<std::uint64_t>(mAz * mEl);
        const auto perPass = pulsesPerPass();
        const double stationS = static_cast<double>(perStation) / kPulseRateHz + kSetupS;
        for (std::uint64_t p = first; p < first + count; ++p) {
            const std::uint64_t pass = p / perPass;
            const std::uint64_t q = p % perPass;
            const auto s = static_cast<std::size_t>(q / perStation);
            const std::uint64_t r = q % perStation;
            const auto a = static_cast<double>(r / static_cast<std::uint64_t>(mEl));
            const auto e = static_cast<double>(r % static_cast<std::uint64_t>(mEl));
            // A repeated pass (never needed: every ray hits) turns by half a step.
            const double phase = pass % 2 == 1 ? 0.25 : 0.5;
            const double az = mHeading[s] + 2.0 * kPi * (a + phase) / static_cast<double>(mAz);
            const double el = kMinElevation + (kMaxElevation - kMinElevation) * (e + 0.5) /
                                                  static_cast<double>(mEl);
            const double gps =
                kGpsStart +
                static_cast<double>(pass * static_cast<std::uint64_t>(mStations) + s) * stationS +
                static_cast<double>(r) / kPulseRateHz;
            const std::int64_t roomIndex = mStationRoom[s];
            Ray ray{
                mRoomStation[static_cast<std::size_t>(roomIndex)],
                glm::dvec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el))};
            Pulse pulse;
            Echo echo;
            if (cast(ray, roomIndex, echo)) pulse.add(echo);
            Rng rng(hashOf(mSeed, p, 0x7E5));
            emitPulse(pulse, ray, gps, 30.0, rng, out);
        }
    }

  private:
    Door& doorX(std::int64_t i, std::int64_t j) {
        return mDoorX[static_cast<std::size_t>(i * mNy + j)];
    }
    Door& doorY(std::int64_t i, std::int64_t j) {
        return mDoorY[static_cast<std::size_t>(j * mNx + i)];
    }
    const Door& doorX(std::int64_t i, std::int64_t j) const {
        return mDoorX[static_cast<std::size_t>(i * mNy + j)];
    }
    const Door& doorY(std::int64_t i, std::int64_t j) const {
        return mDoorY[static_cast<std::size_t>(j * mNx + i)];
    }

    static Door makeDoor(Rng& rng, double wallLo, double wallHi) {
        Door d;
        d.present = true;
        const double width = rng.range(0.85, 1.6);
        const double room = wallHi - wallLo - 2.0 * kWallHalf;
        const double start = wallLo + kWallHalf + rng.range(0.3, std::max(0.3, room - width - 0.3));
        d.lo = start;
        d.hi = std::min(start + width, wallHi - kWallHalf - 0.1);
        return d;
    }

    bool freeSpot(const glm::dvec3& lo, const glm::dvec3& hi, std::size_t from,
                  const glm::dvec2& station) const {
        if (station.x > lo.x - 0.6 && station.x < hi.x + 0.6 && station.y > lo.y - 0.6 &&
            station.y < hi.y + 0.6)
            return false;
        for (std::size_t k = from; k < mItems.size(); ++k) {
            const Item& it = mItems[k];
            if (lo.x < it.hi.x && hi.x > it.lo.x && lo.y < it.hi.y && hi.y > it.lo.y &&
                lo.z < it.hi.z)
                return false;
        }
        return true;
    }

    void furnish(Rng& rng, const glm::dvec2& lo, const glm::dvec2& hi, const glm::dvec2& station) {
        const std::size_t from = mItems.size();
        const Surface wood =
            makeSurface(glm::vec3(150, 105, 65) * static_cast<float>(rng.range(0.8, 1.2)), 0.5f, 1,
                        kIndoorNoise);
        const int tables = 1 + rng.below(2);
        for (int t = 0; t < tables; ++t) {
            for (int attempt = 0; attempt < 10; ++attempt) {
                const double w = rng.range(0.8, 2.0), d = rng.range(0.6, 1.0);
                const double x = rng.range(lo.x + 0.2, std::max(lo.x + 0.2, hi.x - w - 0.2));
                const double y = rng.range(lo.y + 0.2, std::max(lo.y + 0.2, hi.y - d - 0.2));
                const glm::dvec3 a(x, y, 0.0), b(x + w, y + d, 0.76);
                if (b.x > hi.x || b.y > hi.y || !freeSpot(a, b, from, station)) continue;
                mItems.push_back(Item{glm::dvec3(x, y, 0.72), b, wood});
                for (int leg = 0; leg < 4; ++leg) {
                    const double lx = leg % 2 == 0 ? x + 0.05 : x + w - 0.1;
                    const double ly = leg < 2 ? y + 0.05 : y + d - 0.1;
                    mItems.push_back(Item{glm::dvec3(lx, ly, 0.0),
                                          glm::dvec3(lx + 0.05, ly + 0.05, 0.72), wood});
                }
                break;
            }
        }
        const int boxes = 2 + rng.below(4);
        for (int k = 0; k < boxes; ++k) {
            for (int attempt = 0; attempt < 10; ++attempt) {
                const double s = rng.range(0.3, 0.8), h = rng.range(0.25, 0.7);
                const double x = rng.range(lo.x + 0.05, std::max(lo.x + 0.05, hi.x - s - 0.05));
                const double y = rng.range(lo.y + 0.05, std::max(lo.y + 0.05, hi.y - s - 0.05));
                const glm::dvec3 a(x, y, 0.0), b(x + s, y + s, h);
                if (b.x > hi.x || b.y > hi.y || !freeSpot(a, b, from, station)) continue;
                mItems.push_back(Item{
                    a, b,
                    makeSurface(glm::vec3(185, 145, 95) * static_cast<float>(rng.range(0.85, 1.1)),
                                0.55f, 1, kIndoorNoise)});
                break;
            }
        }
        const int cabinets = rng.below(3);
        for (int k = 0; k < cabinets; ++k) {
            for (int attempt = 0; attempt < 10; ++attempt) {
                // Against a wall: west or east side of the room.
                const double w = rng.range(0.8, 1.8), d = rng.range(0.4, 0.6),
                             h = rng.range(1.0, 2.2);
                const bool west = rng.chance(0.5);
                const double x = west ? lo.x : hi.x - d;
                const double y = rng.range(lo.y + 0.1, std::max(lo.y + 0.1, hi.y - w - 0.1));
                const glm::dvec3 a(x, y, 0.0), b(x + d, y + w, h);
                if (b.y > hi.y || !freeSpot(a, b, from, station)) continue;
                static const glm::vec3 kCabinets[] = {
                    {225, 225, 222}, {120, 122, 128}, {160, 118, 80}};
                mItems.push_back(
                    Item{a, b, makeSurface(kCabinets[rng.below(3)], 0.6f, 1, kIndoorNoise)});
                break;
            }
        }
    }

    /** Exit of a ray from inside a box: t and the face (axis, +1 for the max side). */
    static double exitBox(const Ray& ray, const glm::dvec3& lo, const glm::dvec3& hi, int& axis,
                          int& sign) {
        double best = kNoHit;
        axis = 2;
        sign = 1;
        for (int a = 0; a < 3; ++a) {
            const double d = ray.direction[a];
            if (d == 0.0) continue;
            const double t = ((d > 0.0 ? hi[a] : lo[a]) - ray.origin[a]) / d;
            if (t < best) {
                best = t;
                axis = a;
                sign = d > 0.0 ? 1 : -1;
            }
        }
        return best;
    }

    Surface floorSurface(const Room& room, double x, double y) const {
        Surface s = room.floor;
        double tone = 1.0;
        if (room.floorPattern == 0) {  // planks along y, 18 cm wide, 1.2 m long
            const auto plank = static_cast<std::int64_t>(std::floor(x / 0.18));
            const auto row =
                static_cast<std::int64_t>(std::floor(y / 1.2 + 0.37 * static_cast<double>(plank)));
            tone = 0.85 + 0.3 * unitOf(latticeHash(mSeed, plank, row));
        } else if (room.floorPattern == 1) {  // 40 cm tiles with dark joints
            const double fx = x / 0.4 - std::floor(x / 0.4), fy = y / 0.4 - std::floor(y / 0.4);
            if (fx < 0.02 || fy < 0.02) tone = 0.55;
        }
        s.color *= static_cast<float>(tone);
        return s;
    }

    bool cast(const Ray& ray, std::int64_t roomIndex, Echo& echo) const {
        std::int64_t i = roomIndex % mNx, j = roomIndex / mNx;
        for (int guard = 0; guard < 4 * static_cast<int>(mNx + mNy) + 8; ++guard) {
            const Room& room = mRooms[static_cast<std::size_t>(j * mNx + i)];
            const glm::dvec3 lo(mX[static_cast<std::size_t>(i)] + kWallHalf,
                                mY[static_cast<std::size_t>(j)] + kWallHalf, 0.0);
            const glm::dvec3 hi(mX[static_cast<std::size_t>(i + 1)] - kWallHalf,
                                mY[static_cast<std::size_t>(j + 1)] - kWallHalf, mHeight);
            int axis, sign;
            const double tExit = exitBox(ray, lo, hi, axis, sign);
            double tBest = tExit;
            const Item* item = nullptr;
            glm::dvec3 itemNormal(0.0);
            for (std::size_t k = room.firstItem; k < room.firstItem + room.itemCount; ++k) {
                double t;
                glm::dvec3 n;
                if (rayBox(ray, mItems[k].lo, mItems[k].hi, 0.0, t, n) && t < tBest) {
                    tBest = t;
                    item = &mItems[k];
                    itemNormal = n;
                }
            }
            if (item) {
                echo = Echo{tBest, itemNormal, item->surface};
                return true;
            }
            const glm::dvec3 p = ray.origin + ray.direction * tExit;
            glm::dvec3 n(0.0);
            n[axis] = -static_cast<double>(sign);
            if (axis == 2) {
                echo = Echo{tExit, n, sign < 0 ? floorSurface(room, p.x, p.y) : room.ceiling};
                return true;
            }
            // A wall: go on through its doorway, if the ray meets one.
            const Door* door = nullptr;
            if (axis == 0) {
                const std::int64_t wi = sign > 0 ? i : i - 1;
                if (wi >= 0 && wi + 1 < mNx) door = &doorX(wi, j);
            } else {
                const std::int64_t wj = sign > 0 ? j : j - 1;
                if (wj >= 0 && wj + 1 < mNy) door = &doorY(i, wj);
            }
            const double along = axis == 0 ? p.y : p.x;
            if (!door || !door->present || along < door->lo || along > door->hi ||
                p.z > kDoorHeight) {
                echo = Echo{tExit, n, room.wall};
                return true;
            }
            // Through the opening: the jambs, lintel and threshold can still stop the ray.
            glm::dvec3 vlo = lo, vhi = hi;
            const double wall = axis == 0 ? mX[static_cast<std::size_t>(sign > 0 ? i + 1 : i)]
                                          : mY[static_cast<std::size_t>(sign > 0 ? j + 1 : j)];
            vlo[axis] = wall - kWallHalf;
            vhi[axis] = wall + kWallHalf;
            const int other = 1 - axis;
            vlo[other] = door->lo;
            vhi[other] = door->hi;
            vlo.z = 0.0;
            vhi.z = kDoorHeight;
            int vAxis, vSign;
            const double tVoid = exitBox(ray, vlo, vhi, vAxis, vSign);
            if (vAxis != axis) {
                glm::dvec3 vn(0.0);
                vn[vAxis] = -static_cast<double>(vSign);
                const glm::dvec3 q = ray.origin + ray.direction * tVoid;
                echo = Echo{tVoid, vn,
                            vAxis == 2 && vSign < 0 ? floorSurface(room, q.x, q.y) : room.wall};
                return true;
            }
            if (axis == 0)
                i += sign;
            else
                j += sign;
        }
        return false;
    }

    std::uint64_t mSeed;
    std::int64_t mStations = 1, mNx = 1, mNy = 1, mAz = 4, mEl = 1;
    double mHeight = 3.0;
    std::vector<double> mX, mY;
    std::vector<Door> mDoorX, mDoorY;
    std::vector<Room> mRooms;
    std::vector<Item> mItems;
    std::vector<glm::dvec3> mRoomStation;
    std::vector<std::int64_t> mStationRoom;
    std::vector<double> mHeading;
};

}  // namespace

std::unique_ptr<ScanSource> makeIndoorSource(std::uint64_t seed, std::uint64_t points,
                                             double pointsPerPulse) {
    return std::make_unique<IndoorSource>(seed, points, pointsPerPulse);
}

}  // namespace pcvr::cloud::detail
