#version 450
// Points of a cloud or store node: float offsets from the draw's origin, one camera-relative MVP
// per view. Sizes: fixed pixels, or a world size (attenuated, adaptive: per point, from the
// frame's size tree) projected at the point's depth. Single pass (uSinglePass): instance 0 is the left eye, 1 the right, side by side in a double-wide
// target; points near the inner border shrink so that they do not spill into the other eye.

layout(location = 0) in vec3 inOffset;
layout(location = 1) in vec4 inColor;

layout(location = 0) uniform mat4 uModelViewProjection[2];
/** World size of this draw's points in metres; <= 0: uSizePx.x pixels. */
layout(location = 2) uniform float uSizeM;
/** Fixed size, smallest and largest size, pixels. */
layout(location = 3) uniform vec3 uSizePx;
/** Pixels per unit of view-space tangent, vertically: a metre at distance d covers this / d px. */
layout(location = 4) uniform float uPixelsPerTan[2];
/** Single pass: half the width of one eye, pixels. */
layout(location = 7) uniform float uHalfEyeWidthPx;
/** 1: both eyes in one instanced draw into a double-wide target; 0: one view per draw. */
layout(location = 8) uniform int uSinglePass;
#ifdef WORLD_FLOAT
/** The naive pipeline that RenderSettings::Coordinates::WorldFloat measures: the draw's origin
 *  and the world-to-clip matrices in float, each point's world position formed in float. */
layout(location = 9) uniform vec3 uOriginWorld;
layout(location = 10) uniform mat4 uWorldToClip[2];
#endif

#ifdef ADAPTIVE_TREE
#include "adaptive_size.glsl"
/** The draw's entry in the size tree, -1 for none (then uSizeM holds for every point). */
layout(location = 12) uniform int uSizeNode;
/** The draw's origin less the size tree's, metres (formed in double). */
layout(location = 13) uniform vec3 uNodeToTree;
/** render.point_size.scale: a point is this many times the spacing where it lies. */
layout(location = 14) uniform float uAdaptiveScale;
/** Per view: normalised device x, y to view-space tangents (x scale, x offset, y scale, y
 *  offset). */
layout(location = 15) uniform vec4 uNdcToTan[2];
#endif

#ifdef LAYERS
// Data layers (docs/layers.md): the vertex alpha byte is the point's layer (255: none).
/** Bit l: layer l is shown. */
layout(location = 20) uniform uint uLayerVisible;
/** Bit l: layer l is a context layer; bit 16 + l: a focus layer. */
layout(location = 21) uniform uint uLayerRoles;
/** 0: every shown point; 1: only the focus layers' (the focus pass); 2: only the context
 *  layers' (blueprint's focus pass, its second draw). */
layout(location = 22) uniform int uFocusOnly;
/** The scene's primitive (0 square, 1 round, 2 paraboloid). */
layout(location = 23) uniform int uScenePrimitive;
/** The draw's point spacing, metres, for layers with adaptive sizes (0: none). */
layout(location = 24) uniform float uSpacingM;
/** Per layer: its primitive, -1 for the scene's. */
layout(location = 25) uniform int uLayerPrimitive[16];
/** Per layer: x size mode (-1 the scene's, 0 fixed, 1 attenuated, 2 adaptive), y pixels, z
 *  metres or the spacing's multiple. */
layout(location = 41) uniform vec3 uLayerSize[16];
layout(location = 3) flat out int vPrimitive;
/** 0 neutral, 1 focus, 2 context. */
layout(location = 4) flat out int vRole;
#endif

layout(location = 0) out vec4 vColor;
/** Distance of the point along the view axis, metres (clip w). */
layout(location = 1) flat out float vDistanceM;
/** World radius the sprite covers at that distance, metres. */
layout(location = 2) flat out float vRadiusM;

out gl_PerVertex {
    vec4 gl_Position;
    float gl_PointSize;
    float gl_ClipDistance[1];
};

void main() {
    const int eye = uSinglePass != 0 ? gl_InstanceID : 0;
#ifdef WORLD_FLOAT
    const vec3 world = uOriginWorld + inOffset;
    vec4 clip = uWorldToClip[eye] * vec4(world, 1.0);
#else
    vec4 clip = uModelViewProjection[eye] * vec4(inOffset, 1.0);
#endif
    const float w = max(clip.w, 1e-6);
    float size = uSizePx.x;
    float sizeM = uSizeM;
#ifdef ADAPTIVE_TREE
    const float spacingM =
        uSizeNode >= 0 ? treeSpacing(uSizeNode, inOffset + uNodeToTree) : 0.0;
    if (uSizeNode >= 0) sizeM = uAdaptiveScale * spacingM;
#endif
#ifdef LAYERS
    const int layer = int(inColor.a * 255.0 + 0.5);
    int primitive = uScenePrimitive;
    vRole = 0;
    if (layer < 16) {
        const uint bit = 1u << uint(layer);
        const bool focus = (uLayerRoles & (bit << 16u)) != 0u;
        vRole = focus ? 1 : ((uLayerRoles & bit) != 0u ? 2 : 0);
        // A hidden point (or, in the focus pass, one of no focus layer, or of no context layer
        // in blueprint's second draw) lies outside every clip volume: it costs its vertex, no
        // fragment.
        const bool context = (uLayerRoles & bit) != 0u && !focus;
        if ((uLayerVisible & bit) == 0u || (uFocusOnly == 1 && !focus) ||
            (uFocusOnly == 2 && !context)) {
            gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
            gl_PointSize = 1.0;
            gl_ClipDistance[0] = -1.0;
            return;
        }
        if (uLayerPrimitive[layer] >= 0) primitive = uLayerPrimitive[layer];
        const vec3 s = uLayerSize[layer];
        if (s.x == 0.0) {
            size = s.y;
            sizeM = 0.0;
        } else if (s.x == 1.0) {
            sizeM = s.z;
        } else if (s.x == 2.0) {
#ifdef ADAPTIVE_TREE
            sizeM = s.z * (uSizeNode >= 0 ? spacingM : uSpacingM);
#else
            sizeM = s.z * uSpacingM;
#endif
        }
    } else if (uFocusOnly != 0) {
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        gl_PointSize = 1.0;
        gl_ClipDistance[0] = -1.0;
        return;
    }
    vPrimitive = primitive;
#endif
#ifdef ADAPTIVE_TREE
    // A gap of sizeM metres at distance r along the ray projects to at most sizeM * r / w^2 per
    // unit of tangent (the projection's largest stretch, toward the edges of a wide view), in
    // whole pixels rounded up: a point is never smaller than the spacing it has to close.
    const vec2 tangent = clip.xy / w * uNdcToTan[eye].xz + uNdcToTan[eye].yw;
    const float stretch = sqrt(1.0 + dot(tangent, tangent));
    if (sizeM > 0.0)
        size = clamp(ceil(sizeM * stretch * uPixelsPerTan[eye] / w), uSizePx.y, uSizePx.z);
#else
    if (sizeM > 0.0) size = clamp(sizeM * uPixelsPerTan[eye] / w, uSizePx.y, uSizePx.z);
#endif
    if (uSinglePass != 0) {
        // The inner border is the left eye's right edge and the right eye's left edge; a point
        // is clipped by its centre only, so its sprite may reach at most that far across.
        const float inner = eye == 0 ? clip.w - clip.x : clip.w + clip.x;
        gl_ClipDistance[0] = inner;
        size = min(size, max(1.0, 2.0 * inner / w * uHalfEyeWidthPx));
        clip.x = 0.5 * clip.x + (eye == 0 ? -0.5 : 0.5) * clip.w;
    } else {
        gl_ClipDistance[0] = 1.0;
    }
    gl_Position = clip;
    gl_PointSize = size;
#ifdef LAYERS
    vColor = vec4(inColor.rgb, 1.0);
#else
    vColor = inColor;
#endif
    vDistanceM = w;
    vRadiusM = 0.5 * size * w / uPixelsPerTan[eye];
}
