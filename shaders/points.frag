#version 450
// Point primitives: squares (the whole sprite), ROUND discs, and PARABOLOID discs whose depth
// bulges toward the eye by up to the splat's world radius (reverse-Z: depth = near / distance).
// LAYERS: the primitive is the point's layer's (vPrimitive; discs only compiled in when any layer
// or the scene draws them, LAYER_DISCS), gl_FragDepth written when any draws paraboloids
// (LAYER_DEPTH); FOCUS_MASK / FOCUS_BLEND: context points in
// front of a focus point (the focus pass's depth there) are left out, or mixed over its colour.
// LENS: context fragments (every fragment without layers) within the depths the lens pass
// found at their pixel are left out.
// FOCUS_SAMPLES (MSAA: the sample count): the focus pass's targets are multisampled like the
// framebuffer drawn into and each sample is tested against the focus depth of the same sample:
// mask and halo clear a context fragment's samples that fail (gl_SampleMask, one invocation per
// pixel), blend runs per sample (gl_SampleID), since each sample mixes its own focus colour.

layout(location = 0) in vec4 vColor;
layout(location = 1) flat in float vDistanceM;
layout(location = 2) flat in float vRadiusM;
#ifdef LAYERS
layout(location = 3) flat in int vPrimitive;
layout(location = 4) flat in int vRole;
#endif

/** Near plane distance, metres (PARABOLOID only). */
layout(location = 6) uniform float uNearM;

#if defined(FOCUS_MASK) || defined(FOCUS_BLEND) || defined(FOCUS_HALO)
/** The focus pass's depth and colour, the size of the framebuffer drawn into (0: no focus). */
#ifdef FOCUS_SAMPLES
layout(binding = 0) uniform sampler2DMS uFocusDepth;
layout(binding = 1) uniform sampler2DMS uFocusColor;
const int kFocusSamples = FOCUS_SAMPLES;
float focusDepthAt(ivec2 p, int s) { return texelFetch(uFocusDepth, p, s).r; }
vec3 focusColorAt(ivec2 p, int s) { return texelFetch(uFocusColor, p, s).rgb; }
/** The samples this fragment covers, as the test starts from. */
int coveredSamples() { return gl_SampleMaskIn[0]; }
ivec2 focusSize() { return textureSize(uFocusDepth); }
#else
layout(binding = 0) uniform sampler2D uFocusDepth;
layout(binding = 1) uniform sampler2D uFocusColor;
const int kFocusSamples = 1;
float focusDepthAt(ivec2 p, int s) { return texelFetch(uFocusDepth, p, 0).r; }
vec3 focusColorAt(ivec2 p, int s) { return texelFetch(uFocusColor, p, 0).rgb; }
int coveredSamples() { return 1; }
ivec2 focusSize() { return textureSize(uFocusDepth, 0); }
#endif
/** Whether a fragment of this depth lies in front of a focus point at sample s of pixel p. */
bool hidesFocus(float depth, ivec2 p, int s) {
    const float focusDepth = focusDepthAt(p, s);
    return focusDepth > 0.0 && depth > focusDepth;
}
/** FOCUS_BLEND: the context colour's weight. */
layout(location = 57) uniform float uBlend;
/** FOCUS_HALO: the cut-away radius around each focus point, pixels. */
layout(location = 58) uniform int uHaloPx;
#endif

#ifdef LENS
/** The "lens" pass's depths the lens covers at each pixel: nearer in r, farther in g. */
layout(binding = 2) uniform sampler2D uLensRange;

/** Whether a context fragment of this depth lies within the lens (and so is left out). */
bool inLens(float depth) {
    const vec2 range = texelFetch(uLensRange, ivec2(gl_FragCoord.xy), 0).rg;
    return depth <= range.r && depth >= range.g;
}
#endif

layout(location = 0) out vec4 outColor;

void main() {
#ifdef LAYERS
    float depth = gl_FragCoord.z;
#ifdef LAYER_DISCS
    // Only where a disc is drawn: a shader that may discard loses early depth tests.
    if (vPrimitive != 0) {
        const vec2 c = 2.0 * gl_PointCoord - 1.0;
        const float r2 = dot(c, c);
        if (r2 > 1.0) discard;
        if (vPrimitive == 2) {
            const float distance = max(vDistanceM - (1.0 - r2) * vRadiusM, uNearM);
            depth = uNearM / distance;
        }
    }
#endif
#ifdef LAYER_DEPTH
    gl_FragDepth = depth;
#endif
#ifdef LENS
    if (vRole == 2 && inLens(depth)) discard;
#endif
    outColor = vColor;
#if defined(FOCUS_SAMPLES) && (defined(FOCUS_MASK) || defined(FOCUS_HALO))
    // Every invocation writes the mask once the shader does (all bits: what it covers).
    gl_SampleMask[0] = -1;
#endif
#ifdef FOCUS_HALO
    if (vRole == 2) {
        // Left out in front of any focus point within the radius: a disc cut around each (per
        // sample: the same sample of each pixel within the radius).
        const ivec2 at = ivec2(gl_FragCoord.xy);
        const ivec2 size = focusSize();
        int keep = coveredSamples();
        for (int dy = -uHaloPx; dy <= uHaloPx; ++dy)
            for (int dx = -uHaloPx; dx <= uHaloPx; ++dx) {
                const ivec2 p = at + ivec2(dx, dy);
                if (dx * dx + dy * dy > uHaloPx * uHaloPx || any(lessThan(p, ivec2(0))) ||
                    any(greaterThanEqual(p, size)))
                    continue;
                for (int s = 0; s < kFocusSamples; ++s)
                    if ((keep >> s & 1) != 0 && hidesFocus(depth, p, s)) keep &= ~(1 << s);
            }
        if (keep == 0) discard;
#ifdef FOCUS_SAMPLES
        gl_SampleMask[0] = keep;
#endif
    }
#endif
#ifdef FOCUS_MASK
    if (vRole == 2) {
        const ivec2 at = ivec2(gl_FragCoord.xy);
        int keep = coveredSamples();
        for (int s = 0; s < kFocusSamples; ++s)
            if ((keep >> s & 1) != 0 && hidesFocus(depth, at, s)) keep &= ~(1 << s);
        if (keep == 0) discard;
#ifdef FOCUS_SAMPLES
        gl_SampleMask[0] = keep;
#endif
    }
#endif
#ifdef FOCUS_BLEND
    if (vRole == 2) {
        const ivec2 at = ivec2(gl_FragCoord.xy);
#ifdef FOCUS_SAMPLES
        const int s = gl_SampleID;
#else
        const int s = 0;
#endif
        if (hidesFocus(depth, at, s))
            outColor = vec4(mix(focusColorAt(at, s), vColor.rgb, uBlend), 1.0);
    }
#endif
#else
#if defined(ROUND) || defined(PARABOLOID)
    const vec2 c = 2.0 * gl_PointCoord - 1.0;
    const float r2 = dot(c, c);
    if (r2 > 1.0) discard;
#endif
#ifdef PARABOLOID
    // Never nearer than the near plane: depth stays within (0, 1], finite.
    const float distance = max(vDistanceM - (1.0 - r2) * vRadiusM, uNearM);
    gl_FragDepth = uNearM / distance;
#endif
#ifdef LENS
    // Without layers every point is the lens's context.
#ifdef PARABOLOID
    if (inLens(gl_FragDepth)) discard;
#else
    if (inLens(gl_FragCoord.z)) discard;
#endif
#endif
    outColor = vColor;
#endif
}
