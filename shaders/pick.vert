#version 450
// The pick pass: points seen down a controller's ray through an orthographic window. Offsets are
// relative to the draw's origin; uModelViewProjection is formed camera-relative in double.

layout(location = 0) in vec3 inOffset;
/** The alpha byte holds the point's layer (255: none; docs/layers.md). */
layout(location = 1) in vec4 inColor;

layout(location = 0) uniform mat4 uModelViewProjection;
/** Splat diameter, pixels. */
layout(location = 1) uniform float uSizePx;
/** Bit l set: layer l is hidden, its points are no surface to pick. */
layout(location = 2) uniform uint uHiddenLayers;

#include "pick_lens.glsl"

out gl_PerVertex {
    vec4 gl_Position;
    float gl_PointSize;
};

void main() {
    gl_Position = uModelViewProjection * vec4(inOffset, 1.0);
    gl_PointSize = uSizePx;
    const int layer = int(inColor.a * 255.0 + 0.5);
    // Outside the clip volume, as the points pass hides them: no fragment.
    if ((layer < 16 && (uHiddenLayers & (1u << uint(layer))) != 0u) || lensHides(inOffset, layer))
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
}
