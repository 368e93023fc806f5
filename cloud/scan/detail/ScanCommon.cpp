#include "cloud/scan/detail/ScanCommon.h"

namespace pcvr::cloud::detail {

void emitPulse(const Pulse& pulse, const Ray& ray, double gpsTime, double rangeScaleM, Rng& rng,
               PointChunk& out) {
    for (int i = 0; i < pulse.count; ++i) {
        const Echo& e = pulse.echoes[i];
        out.position.push_back(ray.origin + ray.direction * e.t);

        // Lambertian-ish return: strong at normal incidence, weak at grazing angles, falling with
        // range; later echoes of a split pulse carry less energy.
        const double cosInc = std::abs(glm::dot(e.normal, ray.direction));
        double energy = e.surface.reflectance * (0.2 + 0.8 * cosInc) / (1.0 + e.t / rangeScaleM);
        if (pulse.count > 1) energy *= 1.0 / (1.0 + 0.6 * i);
        const double intensity = energy * 60000.0 * (1.0 + 0.06 * rng.normal());
        out.intensity.push_back(static_cast<std::uint16_t>(std::clamp(intensity, 0.0, 65535.0)));

        const double shade = 1.0 + e.surface.colorNoise * rng.normal();
        glm::u16vec3 rgb;
        for (int c = 0; c < 3; ++c) {
            const double v = e.surface.color[c] * shade + 3.0 * rng.normal();
            rgb[c] = static_cast<std::uint16_t>(std::clamp(v, 0.0, 255.0) + 0.5);
        }
        out.rgb.push_back(rgb);
        out.classification.push_back(e.surface.classification);
        out.returnNumber.push_back(static_cast<std::uint8_t>(i + 1));
        out.numberOfReturns.push_back(static_cast<std::uint8_t>(pulse.count));
        out.gpsTime.push_back(gpsTime);
    }
}

bool crownEchoes(double tIn, double tOut, const glm::dvec3& centre, const glm::dvec3& radii,
                 const Ray& ray, const Surface& leaves, double minGapM, Rng& rng, Pulse& pulse) {
    // Gaps in the foliage let some pulses through untouched.
    if (!rng.chance(0.85)) return true;
    const glm::dvec3 entry = ray.origin + ray.direction * tIn;
    const glm::dvec3 outward = glm::normalize((entry - centre) / (radii * radii));
    double t = tIn + std::min(0.5 * (tOut - tIn), 0.4 * -std::log(1.0 - rng.uniform()));
    const int wanted = 1 + rng.below(3);
    for (int k = 0; k < wanted && t < tOut && pulse.count < kMaxEchoes; ++k) {
        Echo e;
        e.t = t;
        e.normal =
            k == 0 ? outward
                   : glm::normalize(glm::dvec3(rng.normal(), rng.normal(), rng.normal()) + 1e-9);
        e.surface = leaves;
        e.surface.reflectance = static_cast<float>(leaves.reflectance * rng.range(0.6, 1.2));
        pulse.add(e);
        // A laser cannot separate echoes closer than about half its pulse length.
        t += minGapM + rng.range(0.0, 2.0 * minGapM);
    }
    return rng.chance(0.55);
}

bool rayConvex(const Ray& ray, const HalfSpace* planes, int count, double tMin, double& tIn,
               glm::dvec3& normal) {
    double enter = -kNoHit, exit = kNoHit;
    int enterPlane = -1;
    for (int i = 0; i < count; ++i) {
        const double denom = glm::dot(planes[i].n, ray.direction);
        const double dist = planes[i].d - glm::dot(planes[i].n, ray.origin);
        if (denom == 0.0) {
            if (dist < 0.0) return false;
            continue;
        }
        const double t = dist / denom;
        if (denom < 0.0) {
            if (t > enter) {
                enter = t;
                enterPlane = i;
            }
        } else if (t < exit) {
            exit = t;
        }
        if (enter > exit) return false;
    }
    if (enterPlane < 0 || enter < tMin || enter > exit) return false;
    tIn = enter;
    normal = planes[enterPlane].n;
    return true;
}

bool rayBox(const Ray& ray, const glm::dvec3& lo, const glm::dvec3& hi, double tMin, double& tHit,
            glm::dvec3& normal) {
    double enter = -kNoHit, exit = kNoHit;
    int axis = -1;
    for (int a = 0; a < 3; ++a) {
        const double o = ray.origin[a], d = ray.direction[a];
        if (d == 0.0) {
            if (o < lo[a] || o > hi[a]) return false;
            continue;
        }
        double t0 = (lo[a] - o) / d, t1 = (hi[a] - o) / d;
        if (t0 > t1) std::swap(t0, t1);
        if (t0 > enter) {
            enter = t0;
            axis = a;
        }
        exit = std::min(exit, t1);
        if (enter > exit) return false;
    }
    if (axis < 0 || enter < tMin) return false;
    tHit = enter;
    normal = glm::dvec3(0.0);
    normal[axis] = ray.direction[axis] > 0.0 ? -1.0 : 1.0;
    return true;
}

bool rayEllipsoid(const Ray& ray, const glm::dvec3& centre, const glm::dvec3& radii, double& tIn,
                  double& tOut) {
    const glm::dvec3 o = (ray.origin - centre) / radii;
    const glm::dvec3 d = ray.direction / radii;
    const double a = glm::dot(d, d);
    const double b = glm::dot(o, d);
    const double c = glm::dot(o, o) - 1.0;
    const double disc = b * b - a * c;
    if (disc <= 0.0) return false;
    const double s = std::sqrt(disc);
    tIn = (-b - s) / a;
    tOut = (-b + s) / a;
    return tOut > 0.0;
}

}  // namespace pcvr::cloud::detail
