#version 450
// The compute rasterizer's resolve (ComputePointPass): a view's pixels that a point won get its
// colour (high quality: the mean of the blended colours) and its reverse-Z depth; every other
// pixel is discarded, keeping the background and the hidden-area mask the earlier passes wrote.
// Defines: HIGH_QUALITY.

layout(std430, binding = 3) readonly buffer Depth { uint depth[]; };
layout(std430, binding = 4) readonly buffer Color { uint color[]; };

/** Width, height, first pixel in the buffers. */
layout(location = 0) uniform uvec3 uView;

layout(location = 0) out vec4 outColor;

void main() {
    const uvec2 p = uvec2(gl_FragCoord.xy);
    const uint pixel = uView.z + p.y * uView.x + p.x;
#ifdef HIGH_QUALITY
    const uvec4 sum = uvec4(color[4 * pixel], color[4 * pixel + 1], color[4 * pixel + 2],
                            color[4 * pixel + 3]);
    if (sum.w == 0u) discard;
    outColor = vec4(vec3(sum.rgb) / (255.0 * float(sum.w)), 1.0);
#else
    const uint rgba = color[pixel];
    if (rgba == 0u) discard;
    outColor = unpackUnorm4x8(rgba);
#endif
    gl_FragDepth = uintBitsToFloat(depth[pixel]);
}
