#version 450
// "edges": a surface pixel whose 4-neighbours at uWidth include background or a pixel farther by
// more than uThreshold (relatively) lies on a depth edge; it is blended toward uEdgeColor.

#include "post_common.glsl"

layout(location = 1) uniform float uThreshold;
layout(location = 2) uniform float uStrength;
layout(location = 3) uniform int uWidth;
layout(location = 4) uniform vec3 uEdgeColor;

void main() {
    const ivec2 p = ivec2(gl_FragCoord.xy);
    keep(p);
    const float d = depthAt(p);
    if (!isSurface(d)) return;
    const ivec2 offsets[4] = ivec2[4](ivec2(1, 0), ivec2(-1, 0), ivec2(0, 1), ivec2(0, -1));
    bool edge = false;
    for (int i = 0; i < 4; ++i) {
        const ivec2 q = p + uWidth * offsets[i];
        if (!inside(q)) continue;
        const float dq = depthAt(q);
        if (isMasked(dq)) continue;
        // distance_q > (1 + t) distance_p  <=>  depth_p / depth_q > 1 + t
        if (dq <= 0.0 || d > (1.0 + uThreshold) * dq) edge = true;
    }
    if (edge) outColor.rgb = mix(outColor.rgb, uEdgeColor, uStrength);
}
