#version 450
// The point pick's index pass (PointPick::pickPoint), drawn as GL_POINTS with rasterisation off:
// each vertex of one plain cloud that lies in the pick's window, a box about the ray (half-width
// uHalfWidth across it, depths in (uDepth.x, uDepth.y] along it), appends its (cloud, point
// index) pair to Hits, in no order, and keeps the nearest depth listed (positive floats order like
// their bits), so that a window with more points than Hits holds can be narrowed to the nearest
// depths. The exact positions are looked up on the CPU; this test in float only has to keep every
// point the exact one keeps, so the caller widens the box by the float error.

layout(location = 0) in vec3 inOffset;
/** The alpha byte holds the point's layer (255: none; docs/layers.md). */
layout(location = 1) in vec4 inColor;

layout(std430, binding = 1) buffer Hits {
    uint count;
    uint nearestBits;
    uvec2 padding;
    uvec2 hits[];
};

/** Cloud offsets into the ray's frame (the ray along -z), formed camera-relative in double. */
layout(location = 0) uniform mat4 uToRay;
layout(location = 1) uniform float uHalfWidth;
layout(location = 2) uniform vec2 uDepth;
/** The cloud's number, the index of this draw's first point, the capacity of hits. */
layout(location = 3) uniform uvec3 uRange;
/** Bit l set: layer l is hidden, its points are not listed. */
layout(location = 4) uniform uint uHiddenLayers;

#include "pick_lens.glsl"

void main() {
    gl_Position = vec4(0.0);
    const vec3 p = (uToRay * vec4(inOffset, 1.0)).xyz;
    const float depth = -p.z;
    if (abs(p.x) > uHalfWidth || abs(p.y) > uHalfWidth) return;
    if (!(depth > uDepth.x) || depth > uDepth.y) return;
    const int layer = int(inColor.a * 255.0 + 0.5);
    if (layer < 16 && (uHiddenLayers & (1u << uint(layer))) != 0u) return;
    if (lensHides(inOffset, layer)) return;
    atomicMin(nearestBits, floatBitsToUint(max(depth, 0.0)));
    const uint at = atomicAdd(count, 1u);
    if (at < uRange.z) hits[at] = uvec2(uRange.x, uRange.y + uint(gl_VertexID));
}
