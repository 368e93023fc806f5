#version 450
// "ssao", first step: the occlusion of each surface pixel (0: open, 1: closed) into a one-channel
// target. The view-space position comes from depth and the view's tangents, the normal from the
// neighbours whose depth differs least on each axis; uSamples points in the hemisphere of
// uRadiusM about the normal are projected and tested against the depth there. The pattern turns
// by a fixed per-pixel angle (interleaved gradient noise): the same frame gives the same image.

#include "post_common.glsl"

/** The view's tangents: left, right, down, up. */
layout(location = 1) uniform vec4 uTan;
layout(location = 2) uniform int uSamples;
layout(location = 3) uniform float uRadiusM;

vec3 viewPosition(ivec2 p, float depth) {
    const vec2 uv = (vec2(p) + 0.5) / vec2(textureSize(uDepth, 0));
    const float z = distanceOf(depth);
    return vec3(mix(uTan.x, uTan.y, uv.x) * z, mix(uTan.z, uTan.w, uv.y) * z, -z);
}

/** The step from p to its neighbour along axis whose depth is closest to p's (one-sided at
 *  edges); false when neither neighbour is a surface. */
bool tangent(ivec2 p, ivec2 axis, vec3 pos, out vec3 step) {
    bool found = false;
    float best = 0.0;
    step = vec3(0.0);
    for (int s = -1; s <= 1; s += 2) {
        const ivec2 q = p + s * axis;
        if (!inside(q)) continue;
        const float dq = depthAt(q);
        if (!isSurface(dq)) continue;
        const vec3 delta = float(s) * (viewPosition(q, dq) - pos);
        if (!found || abs(delta.z) < best) {
            best = abs(delta.z);
            step = delta;
            found = true;
        }
    }
    return found;
}

void main() {
    const ivec2 p = ivec2(gl_FragCoord.xy);
    const float d = depthAt(p);
    if (!isSurface(d)) {
        outColor = vec4(0.0);
        return;
    }
    const vec3 pos = viewPosition(p, d);
    vec3 dx;
    vec3 dy;
    vec3 n = -normalize(pos);
    if (tangent(p, ivec2(1, 0), pos, dx) && tangent(p, ivec2(0, 1), pos, dy)) {
        const vec3 c = cross(dx, dy);
        if (dot(c, c) > 0.0) n = normalize(c);
    }
    if (dot(n, pos) > 0.0) n = -n;  // toward the eye
    const vec3 helper = abs(n.z) < 0.999 ? vec3(0.0, 0.0, 1.0) : vec3(1.0, 0.0, 0.0);
    const vec3 t = normalize(cross(helper, n));
    const vec3 b = cross(n, t);
    const float turn =
        6.28318530718 * fract(52.9829189 * fract(dot(vec2(p), vec2(0.06711056, 0.00583715))));
    const vec2 size = vec2(textureSize(uDepth, 0));
    // Nearer samples miss the depth's own quantisation; a sample counts only when the surface
    // at its pixel is in front of it by more than this.
    const float bias = 0.03 * uRadiusM + 0.002 * -pos.z;
    float occluded = 0.0;
    for (int i = 0; i < uSamples; ++i) {
        const float h = (float(i) + 0.5) / float(uSamples);
        const float cosTheta = mix(1.0, 0.15, h);  // never in the tangent plane
        const float sinTheta = sqrt(1.0 - cosTheta * cosTheta);
        const float phi = turn + 2.39996323 * float(i);
        const vec3 dir = sinTheta * (cos(phi) * t + sin(phi) * b) + cosTheta * n;
        const float scale = mix(0.1, 1.0, fract(0.618034 * float(i) + 0.5));
        const vec3 s = pos + (scale * scale * uRadiusM) * dir;
        const float sz = -s.z;
        if (sz <= uNearM) continue;
        const vec2 uv = vec2((s.x / sz - uTan.x) / (uTan.y - uTan.x),
                             (s.y / sz - uTan.z) / (uTan.w - uTan.z));
        const ivec2 q = ivec2(floor(uv * size));
        if (!inside(q)) continue;
        const float dq = depthAt(q);
        if (!isSurface(dq)) continue;
        const float zq = distanceOf(dq);
        // A surface far in front (beyond the radius) occludes less and less.
        if (zq < sz - bias) occluded += clamp(uRadiusM / (sz - zq), 0.0, 1.0);
    }
    outColor = vec4(occluded / float(uSamples));
}
