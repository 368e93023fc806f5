#version 450
// The compute rasterizer's scatter (ComputePointPass), one dispatch per draw: each invocation
// takes points of the draw and projects each into every view of the dispatch, covering a
// footprint of pixels (1 px, or the settings' square, round or paraboloid size). PASS picks what
// a covered pixel gets (one program each: llvmpipe runs both sides of a branch under a mask, so a
// run-time choice would pay for every pass's atomics):
//   0 depth:      atomicMax of the reverse-Z depth bits (nearer is larger; positive floats order
//                 like their bits), after a plain read so most hidden points skip the atomic;
//   1 colour:     only a point whose depth equals the pixel's winner writes its RGBA8 word into
//                 Color, which is then copied into the view's colour texture as it is: the
//                 first by a swap with the background's word uBackground, which Color holds
//                 until a point wins, later ones by atomicMax, so equal depths resolve to the
//                 same colour (the largest word) in every run, and a point that lost the depth
//                 test never colours a pixel.
//                 A point of exactly the background's word is written with alpha 254, or a later
//                 equal-depth point would take it for an empty pixel;
//   2 accumulate: points within BLEND_EPSILON (relative distance) of the winner add their colour
//                 and a count (high-quality splatting, after Schuetz et al. 2021).
// The projection is `precise` (no contraction or reassociation), so it is bit-identical in every
// pass's program.
// A workgroup's points are one batch. The depth pass lists a batch (once: its flag in Batches)
// in List, counted in its dispatch's Args, when one of its points was not behind a pixel's depth
// by more than BLEND_EPSILON when it read it (the final depth is never less, so no other point
// can win or blend); the second pass is dispatched indirectly over the listed batches alone (on
// llvmpipe a workgroup that finds its batch unmarked and returns costs a third of a drawn one).
// A pixel whose depth is MASKED (1.0, which the hidden-area mesh wrote: HIDDEN_AREA) is never
// written: no point's depth exceeds it, and the second pass leaves a depth of MASKED alone.
// Defines: PASS, VIEWS (views of this dispatch, 1 to MAX_VIEWS: one program per count, since
// llvmpipe would run a view skipped by a uniform branch under an empty mask, atomics included),
// MAX_VIEWS, POINTS_PER_GROUP, BLEND_EPSILON, HIDDEN_AREA, and one of FIXED_PX
// (square points of that many pixels), ROUND, PARABOLOID or none (squares of any size).

layout(local_size_x = 128) in;

const uint MASKED = 0x3F800000u;  // 1.0

/** Whether a pixel's depth word is the hidden-area mask's (without a mask, 1.0 is a point on the
 *  near plane). */
bool masked(const uint word) {
#ifdef HIDDEN_AREA
    return word == MASKED;
#else
    return false;
#endif
}

/** x, y, z (float bits: metres from the draw's origin) and RGBA8, as PackedPoint. */
layout(std430, binding = 0) readonly buffer Points { uvec4 points[]; };

/** Per view, width * height pixels from the view's base, rows bottom to top. */
layout(std430, binding = 3) buffer Depth { uint depth[]; };
#if PASS == 1
/** Per pixel, its RGBA8 word (uBackground until a point wins). */
layout(std430, binding = 4) buffer Color { uint color[]; };
/** The background's RGBA8 word: what Color holds where no point won. */
layout(location = 1) uniform uint uBackground;
#elif PASS == 2
/** r, g, b sums and the count per pixel. */
layout(std430, binding = 4) buffer Color { uint color[]; };
#endif

/** One word per batch of the frame's dispatches: 1 once the depth pass listed it. */
layout(std430, binding = 5) buffer Batches { uint batches[]; };
/** Per dispatch of the frame, the second pass's indirect workgroup counts: x (listed batches), 1,
 *  1. */
layout(std430, binding = 6) buffer Args { uint args[]; };
/** From each dispatch's first batch on, the batches of it that the second pass draws. */
layout(std430, binding = 7) buffer List { uint list[]; };

/** The draw (a cloud or a store node): points [uFirst, uFirst + uCount) of the bound range. */
layout(location = 0) uniform uint uFirst;
/** Fixed size, smallest and largest size, pixels. */
layout(location = 3) uniform vec3 uSizePx;
layout(location = 4) uniform uint uCount;
/** World size of the draw's points, metres; <= 0: uSizePx.x pixels. */
layout(location = 5) uniform float uSizeM;
/** The dispatch's first batch in Batches and List. */
layout(location = 6) uniform uint uBatch;
/** The dispatch's index in Args. */
layout(location = 7) uniform uint uDispatch;
/** Per view: width, height, first pixel in the buffers. */
layout(location = 8) uniform uvec3 uView[MAX_VIEWS];
/** Per view: pixels per unit of view-space tangent, vertically. */
layout(location = 16) uniform float uPixelsPerTan[MAX_VIEWS];
/** Per view: near plane distance, metres. */
layout(location = 24) uniform float uNearM[MAX_VIEWS];
/** Per view: the draw's camera-relative model-view-projection (uniforms, not a table: on
 *  llvmpipe a uniform is one scalar load, a storage-buffer read a gather per invocation). */
layout(location = 32) uniform mat4 uMvp[MAX_VIEWS];

#ifdef ADAPTIVE_TREE
#include "adaptive_size.glsl"
/** The draw's entry in the size tree, -1 for none (then uSizeM holds for every point). */
layout(location = 40) uniform int uSizeNode;
/** The draw's origin less the size tree's, metres (formed in double). */
layout(location = 41) uniform vec3 uNodeToTree;
/** render.point_size.scale: a point is this many times the spacing where it lies. */
layout(location = 42) uniform float uAdaptiveScale;
/** Per view: normalised device x, y to view-space tangents (x scale, x offset, y scale, y
 *  offset). */
layout(location = 44) uniform vec4 uNdcToTan[MAX_VIEWS];
#endif

#if PASS == 0
bool gCandidate = false;  // a point of this invocation may win or blend
#endif

void cover(const uint pixel, const float d, const uint rgba) {
    const uint bits = floatBitsToUint(d);
#if PASS == 0
    const uint current = depth[pixel];
    if (current < bits) atomicMax(depth[pixel], bits);
    // The same test as the second pass's, against a depth that can only grow.
    if (!masked(current) && d * (1.0 + BLEND_EPSILON) >= uintBitsToFloat(current))
        gCandidate = true;
#elif PASS == 1
    if (depth[pixel] != bits || masked(bits)) return;
    const uint word = rgba == uBackground ? rgba - 0x01000000u : rgba;
    if (atomicCompSwap(color[pixel], uBackground, word) != uBackground)
        atomicMax(color[pixel], word);
#else
    const uint nearest = depth[pixel];
    // Reverse-Z: within epsilon of the nearest distance means depth >= nearest / (1 + eps).
    if (masked(nearest) || d * (1.0 + BLEND_EPSILON) < uintBitsToFloat(nearest)) return;
    const uvec4 c = (uvec4(rgba) >> uvec4(0, 8, 16, 24)) & 0xFFu;
    atomicAdd(color[4 * pixel + 0], c.r);
    atomicAdd(color[4 * pixel + 1], c.g);
    atomicAdd(color[4 * pixel + 2], c.b);
    atomicAdd(color[4 * pixel + 3], 1u);
#endif
}

/** p into view v; v is a constant at every call, so the view's uniforms are plain loads. */
void splat(const vec4 position, const uint rgba, const float sizeM, const int v) {
    precise const vec4 clip = uMvp[v] * position;
    // GL clips a point by its centre: inside -w <= x, y <= w and 0 <= z <= w.
    if (!(clip.w > 0.0) || abs(clip.x) > clip.w || abs(clip.y) > clip.w || clip.z > clip.w ||
        clip.z < 0.0)
        return;
    const uvec3 view = uView[v];
    const vec2 halfSize = 0.5 * vec2(view.xy);
    precise const vec2 window = clip.xy / clip.w * halfSize + halfSize;
    precise const float d = clip.z * (1.0 / clip.w);
#ifdef FIXED_PX
    // A fixed square of FIXED_PX pixels: constant trip counts the compiler unrolls (the
    // general footprint below costs about three times as much per point on llvmpipe).
    const ivec2 lo = ivec2(floor(window - 0.5 * float(FIXED_PX) + 0.5));
    for (int dy = 0; dy < FIXED_PX; ++dy) {
        const int y = lo.y + dy;
        if (y < 0 || y >= int(view.y)) continue;
        for (int dx = 0; dx < FIXED_PX; ++dx) {
            const int x = lo.x + dx;
            if (x < 0 || x >= int(view.x)) continue;
            cover(view.z + uint(y) * view.x + uint(x), d, rgba);
        }
    }
#else
    precise float size = uSizePx.x;
#ifdef ADAPTIVE_TREE
    // As points.vert: the projection's largest stretch at the point, whole pixels rounded up.
    const vec2 tangent = clip.xy / clip.w * uNdcToTan[v].xz + uNdcToTan[v].yw;
    const float stretch = sqrt(1.0 + dot(tangent, tangent));
    if (sizeM > 0.0)
        size = clamp(ceil(sizeM * stretch * uPixelsPerTan[v] / clip.w), uSizePx.y, uSizePx.z);
#else
    if (sizeM > 0.0) size = clamp(sizeM * uPixelsPerTan[v] / clip.w, uSizePx.y, uSizePx.z);
#endif
    // The pixels whose centres lie in the size x size square around the point (one pixel,
    // the one holding the centre, at 1 px), clipped to the view.
    const ivec2 lo = max(ivec2(floor(window - 0.5 * size + 0.5)), ivec2(0));
    const ivec2 hi = min(ivec2(floor(window + 0.5 * size - 0.5)), ivec2(view.xy) - 1);
#ifdef PARABOLOID
    precise const float radiusM = 0.5 * size * clip.w / uPixelsPerTan[v];
#endif
    for (int y = lo.y; y <= hi.y; ++y) {
        for (int x = lo.x; x <= hi.x; ++x) {
#if defined(ROUND) || defined(PARABOLOID)
            precise const vec2 c = (vec2(x, y) + 0.5 - window) / (0.5 * size);
            precise const float r2 = dot(c, c);
            if (r2 > 1.0) continue;  // as GL_POINTS' gl_PointCoord test, at any size
#endif
#ifdef PARABOLOID
            precise const float pd = uNearM[v] / max(clip.w - (1.0 - r2) * radiusM, uNearM[v]);
#else
            const float pd = d;
#endif
            cover(view.z + uint(y) * view.x + uint(x), pd, rgba);
        }
    }
#endif
}

void main() {
#if PASS == 0
    const uint batch = gl_WorkGroupID.x;
#else
    const uint batch = list[uBatch + gl_WorkGroupID.x];
#endif
    // A workgroup takes POINTS_PER_GROUP consecutive points of the draw.
    const uint first = batch * POINTS_PER_GROUP;
    const uint end = min(first + POINTS_PER_GROUP, uCount);
    for (uint i = first + gl_LocalInvocationID.x; i < end; i += gl_WorkGroupSize.x) {
        const uvec4 p = points[uFirst + i];
        const vec4 position = vec4(uintBitsToFloat(p.xyz), 1.0);
        float sizeM = uSizeM;
#ifdef ADAPTIVE_TREE
        if (uSizeNode >= 0) sizeM = uAdaptiveScale * treeSpacing(uSizeNode, position.xyz + uNodeToTree);
#endif
        // Unrolled over the views rather than a loop that indexes uniforms.
        splat(position, p.w, sizeM, 0);
#if VIEWS > 1
        splat(position, p.w, sizeM, 1);
#endif
#if VIEWS > 2
        splat(position, p.w, sizeM, 2);
#endif
#if VIEWS > 3
        splat(position, p.w, sizeM, 3);
#endif
    }
#if PASS == 0
    if (gCandidate && atomicExchange(batches[uBatch + batch], 1u) == 0u)
        list[uBatch + atomicAdd(args[3u * uDispatch], 1u)] = batch;
#endif
}
