#version 450
// Flat colour (mode 0), signed-distance-field text (1: 0.5 is the outline, sharp at any scale
// through the screen-space derivative) or the comfort vignette (2: darkening toward the rim).

layout(location = 0) in vec4 vColor;
layout(location = 1) in vec2 vUv;

layout(location = 1) uniform int uMode;
layout(location = 2) uniform float uVignette;
layout(binding = 0) uniform sampler2D uAtlas;

layout(location = 0) out vec4 outColor;

void main() {
    if (uMode == 1) {
        const float d = texture(uAtlas, vUv).r;
        const float w = max(fwidth(d), 1e-4);
        const float a = smoothstep(0.5 - w, 0.5 + w, d);
        if (a <= 0.0) discard;
        outColor = vec4(vColor.rgb, vColor.a * a);
    } else if (uMode == 2) {
        const float r = length(vUv);
        outColor = vec4(0.0, 0.0, 0.0, uVignette * smoothstep(0.45, 1.0, r));
    } else {
        outColor = vColor;
    }
}
