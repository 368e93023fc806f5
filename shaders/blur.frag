#version 450
// "blur", one of its two one-dimensional passes (uStep): a Gaussian over surface pixels whose
// weights fall off with relative depth difference, so edges in depth stay sharp; background and
// the mask are copied through (render/PostEffects.h, BlurEffect).

#include "post_common.glsl"

layout(location = 1) uniform ivec2 uStep;
layout(location = 2) uniform int uRadius;
layout(location = 3) uniform float uDepthSigma;

void main() {
    const ivec2 p = ivec2(gl_FragCoord.xy);
    keep(p);
    const float d = depthAt(p);
    if (!isSurface(d)) return;
    const float sigma = max(0.5, 0.5 * float(uRadius));
    vec4 sum = vec4(0.0);
    float weights = 0.0;
    for (int i = -uRadius; i <= uRadius; ++i) {
        const ivec2 q = p + i * uStep;
        if (!inside(q)) continue;
        const float dq = depthAt(q);
        if (!isSurface(dq)) continue;
        // Relative difference of distances: distance_q / distance_p - 1 = depth_p / depth_q - 1.
        const float rel = (d / dq - 1.0) / uDepthSigma;
        const float x = float(i) / sigma;
        const float w = exp(-0.5 * (x * x + rel * rel));
        sum += w * texelFetch(uColor, q, 0);
        weights += w;
    }
    outColor = sum / weights;  // weights >= 1: the pixel itself
}
