#version 450
// "ssao", second and third steps: the occlusion blurred along uStep over surface pixels of
// similar depth (5 % relative), then (uComposite) the colour scaled by 1 - uStrength * occlusion
// with depth copied through.

#include "post_common.glsl"

layout(binding = 2) uniform sampler2D uOcclusion;
layout(location = 1) uniform ivec2 uStep;
layout(location = 2) uniform int uRadius;
layout(location = 3) uniform float uStrength;
layout(location = 4) uniform int uComposite;

void main() {
    const ivec2 p = ivec2(gl_FragCoord.xy);
    const float d = depthAt(p);
    float occlusion = 0.0;
    if (isSurface(d)) {
        const float sigma = max(0.5, 0.5 * float(uRadius));
        float sum = 0.0;
        float weights = 0.0;
        for (int i = -uRadius; i <= uRadius; ++i) {
            const ivec2 q = p + i * uStep;
            if (!inside(q)) continue;
            const float dq = depthAt(q);
            if (!isSurface(dq)) continue;
            const float rel = (d / dq - 1.0) / 0.05;
            const float x = float(i) / sigma;
            const float w = exp(-0.5 * (x * x + rel * rel));
            sum += w * texelFetch(uOcclusion, q, 0).r;
            weights += w;
        }
        occlusion = sum / weights;
    }
    if (uComposite == 0) {
        outColor = vec4(occlusion);
        gl_FragDepth = d;
        return;
    }
    keep(p);
    outColor.rgb *= 1.0 - uStrength * occlusion;
}
