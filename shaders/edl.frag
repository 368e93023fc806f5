#version 450
// "edl": eye-dome lighting (Boucheny). A surface pixel is darkened by exp(-uStrength * s), s the
// mean over uNeighbors pixels at uRadius of how much nearer (in log2 distance) each is than it;
// background, the mask and pixels outside the image do not darken (render/PostEffects.h).

#include "post_common.glsl"

/** 300 times the scene's strength (Potree's scale). */
layout(location = 1) uniform float uStrength;
layout(location = 2) uniform float uRadius;
layout(location = 3) uniform int uNeighbors;

void main() {
    const ivec2 p = ivec2(gl_FragCoord.xy);
    keep(p);
    const float d = depthAt(p);
    if (!isSurface(d)) return;
    const float logDistance = log2(distanceOf(d));
    float sum = 0.0;
    for (int i = 0; i < uNeighbors; ++i) {
        const float a = 6.28318530718 * float(i) / float(uNeighbors);
        const ivec2 q = p + ivec2(round(uRadius * vec2(cos(a), sin(a))));
        if (!inside(q)) continue;
        const float dq = depthAt(q);
        if (!isSurface(dq)) continue;
        sum += max(0.0, logDistance - log2(distanceOf(dq)));
    }
    const float shade = exp(-uStrength * sum / float(uNeighbors));
    outColor.rgb *= shade;
}
