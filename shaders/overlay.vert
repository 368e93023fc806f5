#version 450
// Overlay geometry: positions relative to the eye (formed in double, rotated into the eye's
// frame), projected with the eye's reverse-Z projection; MODE 2 (the vignette) is in clip space.

layout(location = 0) in vec3 inPosition;
layout(location = 1) in vec4 inColor;
layout(location = 2) in vec2 inUv;

layout(location = 0) uniform mat4 uProjection;
layout(location = 1) uniform int uMode;  // 0 flat, 1 SDF text, 2 vignette

layout(location = 0) out vec4 vColor;
layout(location = 1) out vec2 vUv;

void main() {
    gl_Position = uMode == 2 ? vec4(inPosition.xy, 0.0, 1.0) : uProjection * vec4(inPosition, 1.0);
    vColor = inColor;
    vUv = inUv;
}
