#version 450
// The compute rasterizer's high-quality resolve (ComputePointPass): each pixel of a view that
// points blended into gets the mean of their colours in the view's colour target; every other
// pixel keeps what the earlier passes wrote (background, hidden-area mask). The basic method
// needs no resolve: its colour pass writes the winners into the target itself.

layout(local_size_x = 64) in;

/** r, g, b sums and the count per pixel. */
layout(std430, binding = 4) readonly buffer Color { uvec4 color[]; };

layout(binding = 0, rgba8) uniform writeonly image2D uTarget;

/** Width, height, first pixel in the buffers. */
layout(location = 0) uniform uvec3 uView;

void main() {
    const uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x >= uView.x) return;
    const uint pixel = uView.z + p.y * uView.x + p.x;
    const uvec4 sum = color[pixel];
    if (sum.w == 0u) return;
    imageStore(uTarget, ivec2(p), vec4(vec3(sum.rgb) / (255.0 * float(sum.w)), 1.0));
}
