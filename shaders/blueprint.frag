#version 450
// The "blueprint_outline" pass (docs/layers.md, focus technique blueprint): over the frame the
// "points" pass drew, the outlines of the merged areas where context points occlude focus points
// (the "blueprint" pass's depths: a pixel is occluded where the context's nearest depth is
// nearer than the focus's), uWidthPx wide on the inside of each area, in uColor. Every other
// pixel is left as it is.

#ifdef SAMPLES
// MSAA: the depths are multisampled like the frame, and each sample is outlined on its own
// (the same sample of each pixel within the width), through gl_SampleMask.
layout(binding = 0) uniform sampler2DMS uFocusDepth;
layout(binding = 1) uniform sampler2DMS uContextDepth;
const int kSamples = SAMPLES;
float depthAt(sampler2DMS t, ivec2 p, int s) { return texelFetch(t, p, s).r; }
#else
layout(binding = 0) uniform sampler2D uFocusDepth;
layout(binding = 1) uniform sampler2D uContextDepth;
const int kSamples = 1;
float depthAt(sampler2D t, ivec2 p, int s) { return texelFetch(t, p, 0).r; }
#endif
/** The view's rectangle in the framebuffer, pixels: x, y, width, height. */
layout(location = 0) uniform ivec4 uRect;
layout(location = 1) uniform int uWidthPx;
layout(location = 2) uniform vec3 uColor;

layout(location = 0) out vec4 outColor;

bool occluded(ivec2 p, int s) {
    const float focus = depthAt(uFocusDepth, p, s);
    return focus > 0.0 && depthAt(uContextDepth, p, s) > focus;
}

/** Whether sample s of pixel at lies within uWidthPx of the same sample of a pixel outside
 *  every area. */
bool nearOutside(ivec2 at, int s) {
    const ivec2 lo = uRect.xy, hi = uRect.xy + uRect.zw - 1;
    for (int dy = -uWidthPx; dy <= uWidthPx; ++dy)
        for (int dx = -uWidthPx; dx <= uWidthPx; ++dx) {
            if (dx * dx + dy * dy > uWidthPx * uWidthPx) continue;
            const ivec2 p = at + ivec2(dx, dy);
            // The view's border is no edge of an area: only pixels the view has count.
            if (any(lessThan(p, lo)) || any(greaterThan(p, hi))) continue;
            if (!occluded(p, s)) return true;
        }
    return false;
}

void main() {
    const ivec2 at = ivec2(gl_FragCoord.xy);
    int outline = 0;
    for (int s = 0; s < kSamples; ++s)
        if (occluded(at, s) && nearOutside(at, s)) outline |= 1 << s;
    if (outline == 0) discard;
#ifdef SAMPLES
    gl_SampleMask[0] = outline;
#endif
    outColor = vec4(uColor, 1.0);
}
