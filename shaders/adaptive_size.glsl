// Adaptive sizes per point (render/AdaptiveSizes.h): the frame's drawn store nodes, each with its
// box (metres from the tree's origin), the spacing of the points drawn in it and its drawn
// children. A point takes the spacing of the deepest drawn node whose box holds it.
struct SizeNode {
    vec4 lo;      // xyz: box minimum; w: spacing, metres
    vec4 hi;      // xyz: box maximum
    ivec4 kids;   // xy: entries of the drawn children, -1 for none
};
layout(std430, binding = 9) readonly buffer SizeTree { SizeNode sizeNodes[]; };

bool holds(const int node, const vec3 p) {
    return all(greaterThanEqual(p, sizeNodes[node].lo.xyz)) &&
           all(lessThanEqual(p, sizeNodes[node].hi.xyz));
}

/** The spacing at p (metres from the tree's origin) of the points drawn from entry node down. */
float treeSpacing(int node, const vec3 p) {
    // A kd-tree of a billion points is about 20 levels deep; 40 bounds a damaged tree's loop.
    for (int depth = 0; depth < 40; ++depth) {
        const ivec2 kids = sizeNodes[node].kids.xy;
        if (kids.x >= 0 && holds(kids.x, p)) {
            node = kids.x;
        } else if (kids.y >= 0 && holds(kids.y, p)) {
            node = kids.y;
        } else {
            break;
        }
    }
    return sizeNodes[node].lo.w;
}
