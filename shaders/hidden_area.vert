#version 450
// A view's hidden-area mesh: triangles in normalised viewport coordinates (0..1, origin lower
// left) drawn at the nearest depth (1 in reverse-Z), so that no point lands behind them.

layout(location = 0) in vec2 inViewport;

void main() {
    gl_Position = vec4(2.0 * inViewport - 1.0, 1.0, 1.0);
}
