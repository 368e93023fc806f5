#version 450
// Point primitives: squares (the whole sprite), ROUND discs, and PARABOLOID discs whose depth
// bulges toward the eye by up to the splat's world radius (reverse-Z: depth = near / distance).

layout(location = 0) in vec4 vColor;
layout(location = 1) flat in float vDistanceM;
layout(location = 2) flat in float vRadiusM;

/** Near plane distance, metres (PARABOLOID only). */
layout(location = 6) uniform float uNearM;

layout(location = 0) out vec4 outColor;

void main() {
#if defined(ROUND) || defined(PARABOLOID)
    const vec2 c = 2.0 * gl_PointCoord - 1.0;
    const float r2 = dot(c, c);
    if (r2 > 1.0) discard;
#endif
#ifdef PARABOLOID
    // Never nearer than the near plane: depth stays within (0, 1], finite.
    const float distance = max(vDistanceM - (1.0 - r2) * vRadiusM, uNearM);
    gl_FragDepth = uNearM / distance;
#endif
    outColor = vColor;
}
