#version 450
// The "lens" pass (docs/layers.md, "Lens"): per pixel of one view, the reverse-Z depths the lens
// covers along the pixel's ray, nearer in x (above 1 where the lens reaches the eye), farther in
// y (0 where it goes on to infinity); a miss writes (-1, 2), a range no depth lies in. The same
// sums as render/Lens.cpp's lensDepthRange, in float.

/** The view's rectangle in the framebuffer, pixels: x, y, width, height. */
layout(location = 0) uniform vec4 uRect;
/** The view's tangents: left, right, down, up. */
layout(location = 1) uniform vec4 uFov;
layout(location = 2) uniform float uNearM;
/** 0 sphere, 1 box, 2 cone. */
layout(location = 3) uniform int uShape;
/** The lens centre in eye space, metres. */
layout(location = 4) uniform vec3 uCentre;
/** Box: eye-space directions into the box's axes. */
layout(location = 5) uniform mat3 uEyeToBox;
/** Sphere radius, box half-edge, cone radius at the centre, metres. */
layout(location = 8) uniform float uRadiusM;

layout(location = 0) out vec2 outRange;

const vec2 kMiss = vec2(-1.0, 2.0);

void main() {
    const vec2 f = (gl_FragCoord.xy - uRect.xy) / uRect.zw;
    // z = -1: a ray parameter is the distance along the view axis, whose reverse-Z depth is
    // near / t.
    const vec3 dir = vec3(mix(uFov.x, uFov.y, f.x), mix(uFov.z, uFov.w, f.y), -1.0);
    const vec3 c = uCentre;
    const float r = uRadiusM;
    float t0 = 0.0, t1 = 0.0;
    bool infinite = false;
    if (uShape == 0) {
        const float a = dot(dir, dir), b = dot(dir, c);
        const float disc = b * b - a * (dot(c, c) - r * r);
        if (disc < 0.0) {
            outRange = kMiss;
            return;
        }
        const float s = sqrt(disc);
        t0 = (b - s) / a;
        t1 = (b + s) / a;
    } else if (uShape == 1) {
        const vec3 o = uEyeToBox * -c, d = uEyeToBox * dir;
        t0 = -3.4e38;
        t1 = 3.4e38;
        for (int i = 0; i < 3; ++i) {
            if (abs(d[i]) < 1e-12) {
                if (abs(o[i]) > r) {
                    outRange = kMiss;
                    return;
                }
                continue;
            }
            const float a = (-r - o[i]) / d[i], b = (r - o[i]) / d[i];
            t0 = max(t0, min(a, b));
            t1 = min(t1, max(a, b));
        }
        if (t0 > t1) {
            outRange = kMiss;
            return;
        }
    } else {
        const float dist = length(c);
        const float cosHalf = dist / sqrt(dist * dist + r * r);
        if (dot(normalize(dir), c / dist) < cosHalf) {
            outRange = kMiss;
            return;
        }
        infinite = true;
    }
    if (!infinite && t1 <= 0.0) {
        outRange = kMiss;
        return;
    }
    outRange = vec2(t0 > 0.0 ? uNearM / t0 : 2.0, infinite ? 0.0 : uNearM / t1);
}
