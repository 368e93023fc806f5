#version 450
// The compute rasterizer's per-view start (ComputePointPass): each pixel's depth from the view's
// depth texture as the earlier passes left it ("clear": 0, "hidden_area": 1, which becomes MASKED
// so that no point is ever written there), and no colour.

layout(local_size_x = 16, local_size_y = 8) in;

const uint MASKED = 0xFFFFFFFFu;

layout(std430, binding = 3) writeonly buffer Depth { uint depth[]; };
layout(std430, binding = 4) writeonly buffer Color { uint color[]; };

layout(binding = 0) uniform sampler2D uDepth;
/** Width, height, first pixel in the buffers. */
layout(location = 0) uniform uvec3 uView;
/** uint words of Color per pixel: 1 (basic) or 4 (high quality). */
layout(location = 1) uniform uint uColorWords;

void main() {
    const uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x >= uView.x || p.y >= uView.y) return;
    const uint pixel = uView.z + p.y * uView.x + p.x;
    const float d = texelFetch(uDepth, ivec2(p), 0).r;
    depth[pixel] = d >= 1.0 ? MASKED : floatBitsToUint(d);
    for (uint i = 0u; i < uColorWords; ++i) color[uColorWords * pixel + i] = 0u;
}
