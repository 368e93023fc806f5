#version 450
// "fill", one of its two one-dimensional passes (uStep: a row, then a column): a pixel is a
// hole when at least uMinNeighbors of the pixels within uRadius on the line are significantly
// closer to the eye and such pixels lie on both sides of it; it takes the depth of the nearest
// and the mean colour of those about as near (render/PostEffects.h, FillEffect).

#include "post_common.glsl"

layout(location = 1) uniform ivec2 uStep;
layout(location = 2) uniform int uRadius;
/** Relative: a neighbour is closer when its distance is below (1 - this) times the pixel's. */
layout(location = 3) uniform float uThreshold;
layout(location = 4) uniform int uMinNeighbors;

void main() {
    const ivec2 p = ivec2(gl_FragCoord.xy);
    keep(p);
    const float d = depthAt(p);
    if (isMasked(d)) return;
    // distance_q < (1 - t) distance_p  <=>  depth_q > depth_p / (1 - t); background (0): any.
    const float closer = d / (1.0 - uThreshold);
    int count = 0;
    bool before = false;
    bool after = false;
    float nearest = 0.0;
    for (int i = -uRadius; i <= uRadius; ++i) {
        const ivec2 q = p + i * uStep;
        if (i == 0 || !inside(q)) continue;
        const float dq = depthAt(q);
        if (!isSurface(dq) || dq <= closer) continue;
        ++count;
        before = before || i < 0;
        after = after || i > 0;
        nearest = max(nearest, dq);
    }
    if (count < uMinNeighbors || !before || !after) return;
    // Those within the threshold of the nearest: distance_q < distance_n / (1 - t).
    const float about = nearest * (1.0 - uThreshold);
    vec4 sum = vec4(0.0);
    float n = 0.0;
    for (int i = -uRadius; i <= uRadius; ++i) {
        const ivec2 q = p + i * uStep;
        if (i == 0 || !inside(q)) continue;
        const float dq = depthAt(q);
        if (!isSurface(dq) || dq <= closer || dq < about) continue;
        sum += texelFetch(uColor, q, 0);
        n += 1.0;
    }
    outColor = sum / n;
    gl_FragDepth = nearest;
}
