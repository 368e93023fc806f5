// Shared by the post effects (inserted where a shader says #include "post_common.glsl"): the
// G-buffer they read and how its depth is interpreted. Depth is reverse-Z, near / distance
// along the view axis: 0 where nothing was drawn (background), 1 (or more) where the
// hidden-area mask lies. Neighbours are fetched only inside the image.

layout(binding = 0) uniform sampler2D uColor;
layout(binding = 1) uniform sampler2D uDepth;
/** Near plane distance of the view, metres. */
layout(location = 0) uniform float uNearM;

layout(location = 0) out vec4 outColor;

bool inside(ivec2 p) {
    return all(greaterThanEqual(p, ivec2(0))) && all(lessThan(p, textureSize(uDepth, 0)));
}

float depthAt(ivec2 p) {
    return texelFetch(uDepth, p, 0).r;
}

/** A pixel that shows a point (neither background nor the hidden-area mask). */
bool isSurface(float depth) {
    return depth > 0.0 && depth < 1.0;
}

bool isMasked(float depth) {
    return depth >= 1.0;
}

/** Distance along the view axis of a surface depth, metres. */
float distanceOf(float depth) {
    return uNearM / depth;
}

/** Copies the pixel's own colour and depth through: what an effect leaves unchanged. */
void keep(ivec2 p) {
    outColor = texelFetch(uColor, p, 0);
    gl_FragDepth = depthAt(p);
}
