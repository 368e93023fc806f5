#pragma once
// A deliberate breach for the layering check's own test: core may include nothing above it.

#include "render/StereoRenderer.h"
