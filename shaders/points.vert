#version 450
// GL_POINTS of a cloud: float offsets from the cloud origin, one camera-relative MVP per cloud.

layout(location = 0) in vec3 inOffset;
layout(location = 1) in vec4 inColor;

layout(location = 0) uniform mat4 uModelViewProjection;
layout(location = 1) uniform float uPointSizePx;

layout(location = 0) out vec4 vColor;

void main() {
    gl_Position = uModelViewProjection * vec4(inOffset, 1.0);
    gl_PointSize = uPointSizePx;
    vColor = inColor;
}
