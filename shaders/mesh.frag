#version 450
// Mesh surfaces: the material's base colour times its texture, lit by a head light (Lambert,
// both faces: models rarely agree on a winding) over an ambient floor.

layout(location = 0) in vec3 vEyePosition;
layout(location = 1) in vec3 vNormal;
layout(location = 2) in vec2 vUv;

/** RGBA: the material's base colour, alpha times the placement's opacity. */
layout(location = 5) uniform vec4 uBaseColor;
/** 1: multiply with the texture at binding 0. */
layout(location = 6) uniform int uTextured;
/** 1: the model has no normals; faces are shaded flat from the position's derivatives. */
layout(location = 7) uniform int uFlat;
/** Alpha mask: fragments below it are discarded; negative: none. */
layout(location = 8) uniform float uAlphaCutoff;
/** 1: write alpha 1 (opaque materials ignore their alpha). */
layout(location = 9) uniform int uOpaque;

layout(binding = 0) uniform sampler2D uTexture;

layout(location = 0) out vec4 outColor;

const float kAmbient = 0.35;

void main() {
    vec4 base = uBaseColor;
    if (uTextured != 0) base *= texture(uTexture, vUv);
    if (base.a < uAlphaCutoff) discard;
    const vec3 n = uFlat != 0 ? cross(dFdx(vEyePosition), dFdy(vEyePosition)) : vNormal;
    const float lambert = abs(dot(normalize(n), normalize(-vEyePosition)));
    outColor = vec4(base.rgb * (kAmbient + (1.0 - kAmbient) * lambert), uOpaque != 0 ? 1.0 : base.a);
}
