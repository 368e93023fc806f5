#version 450
// The "blueprint_outline" pass (docs/layers.md, focus technique blueprint): over the frame the
// "points" pass drew, the outlines of the merged areas where context points occlude focus points
// (the "blueprint" pass's depths: a pixel is occluded where the context's nearest depth is
// nearer than the focus's), uWidthPx wide on the inside of each area, in uColor. Every other
// pixel is left as it is.

layout(binding = 0) uniform sampler2D uFocusDepth;
layout(binding = 1) uniform sampler2D uContextDepth;
/** The view's rectangle in the framebuffer, pixels: x, y, width, height. */
layout(location = 0) uniform ivec4 uRect;
layout(location = 1) uniform int uWidthPx;
layout(location = 2) uniform vec3 uColor;

layout(location = 0) out vec4 outColor;

bool occluded(ivec2 p) {
    const float focus = texelFetch(uFocusDepth, p, 0).r;
    return focus > 0.0 && texelFetch(uContextDepth, p, 0).r > focus;
}

void main() {
    const ivec2 at = ivec2(gl_FragCoord.xy);
    if (!occluded(at)) discard;
    const ivec2 lo = uRect.xy, hi = uRect.xy + uRect.zw - 1;
    for (int dy = -uWidthPx; dy <= uWidthPx; ++dy)
        for (int dx = -uWidthPx; dx <= uWidthPx; ++dx) {
            if (dx * dx + dy * dy > uWidthPx * uWidthPx) continue;
            const ivec2 p = at + ivec2(dx, dy);
            // The view's border is no edge of an area: only pixels the view has count.
            if (any(lessThan(p, lo)) || any(greaterThan(p, hi))) continue;
            if (!occluded(p)) {
                outColor = vec4(uColor, 1.0);
                return;
            }
        }
    discard;
}
