#version 450
// bench_compute --ceiling only: the simplest scatters there are, to measure what bounds the
// compute rasterizer on a device (ComputePointPass does the real work). Each invocation takes
// points of one batch of WG points (one workgroup), projects each into VIEWS views at 1 px and
// keeps the nearest reverse-Z depth per pixel. Defines:
//   WG       workgroup size (points per batch);
//   VIEWS    1 or 2 (2: the second view at an offset of the depth buffer);
//   LAYOUT   0: 16 bytes per point (x, y, z float bits, RGBA8);
//            1: 4 bytes per point, 10-10-10 bits of the batch's box (a vec4 origin and a vec4
//               step per batch in Batches);
//   WRITE    0: no write (a per-invocation sum, so nothing is optimised away), 1: plain
//            store, 2: atomicMax, 3: read, then atomicMax only where nearer;
//   PPI      points per invocation (a loop; 1 when not defined);
//   CULL     1: a whole batch outside view 0's frustum (its box's corners) returns at once;
//            2: a batch whose flag (Batches' first w) is negative returns at once.

layout(local_size_x = WG) in;

#if LAYOUT == 0
layout(std430, binding = 0) readonly buffer Points { uvec4 points[]; };
#else
layout(std430, binding = 0) readonly buffer Points { uint words[]; };
#endif
layout(std430, binding = 1) readonly buffer Batches { vec4 batches[]; };
layout(std430, binding = 3) buffer Depth { uint depth[]; };
layout(std430, binding = 5) buffer Sink { float sink[]; };

layout(location = 0) uniform uint uCount;
layout(location = 1) uniform uvec2 uSize;
layout(location = 2) uniform mat4 uMvp[2];

void keep(const uint pixel, const float d) {
    const uint bits = floatBitsToUint(d);
#if WRITE == 1
    depth[pixel] = bits;
#elif WRITE == 2
    atomicMax(depth[pixel], bits);
#elif WRITE == 3
    if (depth[pixel] < bits) atomicMax(depth[pixel], bits);
#endif
}

float splat(const vec4 p, const int v) {
    const vec4 clip = uMvp[v] * p;
    if (!(clip.w > 0.0) || abs(clip.x) > clip.w || abs(clip.y) > clip.w || clip.z > clip.w)
        return 0.0;
    const vec2 half_ = 0.5 * vec2(uSize);
    const uvec2 w = min(uvec2(clip.xy / clip.w * half_ + half_), uSize - 1u);
    const float d = clip.z / clip.w;
    keep(uint(v) * uSize.x * uSize.y + w.y * uSize.x + w.x, d);
    return d;
}

#ifndef PPI
#define PPI 1
#endif

void main() {
  for (uint k = 0u; k < PPI; ++k) {
    const uint i = (gl_WorkGroupID.x * PPI + k) * WG + gl_LocalInvocationID.x;
#if CULL == 2
    if (batches[2u * gl_WorkGroupID.x].w < 0.0) return;
#endif
#if LAYOUT == 1 || CULL == 1
    const vec4 lo = batches[2u * gl_WorkGroupID.x];
    const vec4 step_ = batches[2u * gl_WorkGroupID.x + 1u];
#endif
#if CULL == 1
    // All eight corners beyond one clip plane: the batch is outside the frustum.
    const vec3 hi = lo.xyz + step_.xyz * 1023.0;
    uvec4 allOut = uvec4(1u);
    for (int c = 0; c < 8; ++c) {
        const vec3 corner = vec3((c & 1) != 0 ? hi.x : lo.x, (c & 2) != 0 ? hi.y : lo.y,
                                 (c & 4) != 0 ? hi.z : lo.z);
        const vec4 clip = uMvp[0] * vec4(corner, 1.0);
        allOut &= uvec4(bvec4(clip.x < -clip.w, clip.x > clip.w, clip.y < -clip.w,
                              clip.y > clip.w));
    }
    if (any(bvec4(allOut))) return;
#endif
    if (i >= uCount) return;
#if LAYOUT == 0
    const vec4 p = vec4(uintBitsToFloat(points[i].xyz), 1.0);
#else
    const uint q = words[i];
    const vec4 p = vec4(lo.xyz + step_.xyz * vec3(uvec3(q, q >> 10, q >> 20) & 1023u), 1.0);
#endif
    float s = splat(p, 0);
#if VIEWS == 2
    s += splat(p, 1);
#endif
#if WRITE == 0
    sink[i] = s;
#endif
  }
}
