#version 450
// The point pick's index pass draws nothing (rasterisation is off); a program needs a fragment
// stage all the same.

void main() {}
