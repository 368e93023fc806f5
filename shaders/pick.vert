#version 450
// The pick pass: points seen down a controller's ray through an orthographic window. Offsets are
// relative to the draw's origin; uModelViewProjection is formed camera-relative in double.

layout(location = 0) in vec3 inOffset;

layout(location = 0) uniform mat4 uModelViewProjection;
/** Splat diameter, pixels. */
layout(location = 1) uniform float uSizePx;

out gl_PerVertex {
    vec4 gl_Position;
    float gl_PointSize;
};

void main() {
    gl_Position = uModelViewProjection * vec4(inOffset, 1.0);
    gl_PointSize = uSizePx;
}
