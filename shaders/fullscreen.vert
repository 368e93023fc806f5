#version 450
// One triangle that covers the viewport (vertices from gl_VertexID, no attributes): the vertex
// stage of every post effect.

void main() {
    const vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);
    gl_Position = vec4(2.0 * p - 1.0, 0.0, 1.0);
}
