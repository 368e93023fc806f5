#version 450
// Round splats into depth only: the window's depth is the distance along the ray.

void main() {
    const vec2 c = 2.0 * gl_PointCoord - 1.0;
    if (dot(c, c) > 1.0) discard;
}
