// Picks through a see-through lens (PickQuery::lens, docs/layers.md "Lens"): a point of a
// layer the lens masks, inside the lens as seen from the pick's eye, is no pick. The same test as
// render/Lens.h's lensContains (which is lensDepthRange's for the point's pixel), in float, on
// positions relative to the draw's origin (the lens's formed in double).

/** -1: no lens; else the LensShape: 0 sphere, 1 box, 2 cone. */
layout(location = 8) uniform int uLensShape;
/** The lens centre and the eye, relative to the draw's origin, metres. */
layout(location = 9) uniform vec3 uLensCentre;
layout(location = 10) uniform vec3 uLensEye;
/** Box: world directions into the box's axes (locations 11 to 13). */
layout(location = 11) uniform mat3 uLensToBox;
/** Sphere radius, box half-edge, cone radius at the centre, metres. */
layout(location = 14) uniform float uLensRadiusM;
/** Bit l: layer l is the lens's context; bit 31: so are points in no layer (a scene without
 *  layers). */
layout(location = 15) uniform uint uLensLayers;

bool lensHides(vec3 p, int layer) {
    if (uLensShape < 0) return false;
    const uint bit = layer < 16 ? 1u << uint(layer) : 0x80000000u;
    if ((uLensLayers & bit) == 0u) return false;
    const float r = uLensRadiusM;
    if (uLensShape == 0) {
        const vec3 d = p - uLensCentre;
        return dot(d, d) <= r * r;
    }
    if (uLensShape == 1) return all(lessThanEqual(abs(uLensToBox * (p - uLensCentre)), vec3(r)));
    const vec3 c = uLensCentre - uLensEye, dir = p - uLensEye;
    const float dist = length(c);
    if (dot(dir, dir) == 0.0 || dist == 0.0) return false;
    return dot(normalize(dir), c / dist) >= dist / sqrt(dist * dist + r * r);
}
