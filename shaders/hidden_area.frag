#version 450
// Depth only: colour writes are masked off while the hidden area is drawn.

void main() {}
