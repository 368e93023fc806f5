#pragma once
// Post effects over a view's G-buffer (colour and reverse-Z depth), run after the points in the
// order a scene lists them (render.effects, docs/scene.md). Each effect is one named, GPU-timed
// pass; an effect a scene does not list allocates nothing and issues no GL work.

#include "core/Math.h"

#include <string>
#include <string_view>
#include <vector>

namespace pcvr::render {

/** The effects, by the names scene files and frames.csv columns use. */
enum class EffectKind {
    Fill,   ///< "fill": hole filling (Dobrev et al., as two one-dimensional passes)
    Edl,    ///< "edl": eye-dome lighting (Boucheny)
    Ssao,   ///< "ssao": screen-space ambient occlusion from depth, with a depth-aware blur
    Blur,   ///< "blur": bilateral blur, edges in depth kept sharp
    Edges,  ///< "edges": depth discontinuities drawn in a colour
};

/** Hole filling. A pixel is a hole along a line (a row, then a column) when at least
 *  minNeighbors of the pixels within radiusPx on that line are significantly closer to the eye
 *  (their distance below (1 - depthThreshold) times the pixel's; background is infinitely far),
 *  and such pixels lie on both sides of it. A hole takes the depth of the nearest of them and
 *  the mean colour of those within depthThreshold of that nearest. Requiring closer pixels on
 *  both sides keeps a surface's silhouette in place: a plane in front of a far background does
 *  not grow. */
struct FillEffect {
    int radiusPx = 2;             ///< 1..8: neighbours on each side of a pixel
    double depthThreshold = 0.1;  ///< (0, 1): how much closer a neighbour must be, relatively
    int minNeighbors = 2;         ///< 1..2 * radiusPx
};

/** Eye-dome lighting: each pixel is darkened by exp(-300 * strength * s), s the mean over
 *  `neighbors` pixels at radiusPx of max(0, log2 of its distance - log2 of theirs) (a
 *  neighbour showing background counts as far: it does not darken; the factor 300 is
 *  Potree's, so equal strengths look alike). A surface facing the eye stays as it was; creases
 *  darken. */
struct EdlEffect {
    double strength = 1.0;  ///< >= 0
    double radiusPx = 1.4;  ///< > 0, at most 16
    int neighbors = 8;      ///< 4 or 8
};

/** Screen-space ambient occlusion from depth: the normal is reconstructed from neighbouring
 *  depths; `samples` points in the hemisphere of radiusM metres above each pixel's surface are
 *  tested against the depth buffer (an occluder further than radiusM in depth does not count);
 *  the occlusion is blurred over blurPx pixels where depths agree, then the colour is scaled by
 *  1 - strength * occlusion. The sample pattern is fixed per pixel, so frames are deterministic. */
struct SsaoEffect {
    int samples = 16;       ///< 1..64
    double radiusM = 0.5;   ///< > 0, world metres
    double strength = 1.0;  ///< 0..1
    int blurPx = 2;         ///< 0..8; 0: no blur
};

/** Bilateral blur in two one-dimensional passes: a Gaussian of radiusPx pixels (sigma = radius /
 *  2) whose weights fall off with relative depth difference (sigma depthSigma), so colours mix
 *  within a surface and not across its edges; background pixels stay background. */
struct BlurEffect {
    int radiusPx = 2;          ///< 1..8
    double depthSigma = 0.02;  ///< > 0: relative depth difference of weight exp(-1/2)
};

/** Depth edges: a pixel of a surface whose 4-neighbours (at widthPx) include one farther by
 *  more than `threshold` relatively (or background) is blended toward color by strength. */
struct EdgesEffect {
    double threshold = 0.05;  ///< > 0: relative depth jump that is an edge
    double strength = 1.0;    ///< 0..1
    int widthPx = 1;          ///< 1..4
    glm::vec3 color{0.0f};    ///< linear 0..1
};

/** One entry of a scene's effect list: its kind and that kind's parameters (the others are
 *  unused). */
struct EffectSettings {
    EffectKind kind = EffectKind::Fill;
    FillEffect fill;
    EdlEffect edl;
    SsaoEffect ssao;
    BlurEffect blur;
    EdgesEffect edges;
};

/** An effect of kind with its parameters' defaults. */
EffectSettings effectOf(EffectKind kind);

std::string_view nameOf(EffectKind kind);
/** False for an unknown name. */
bool parse(std::string_view name, EffectKind& out);

/** Empty when the effect's parameters are usable, else which one is wrong and why
 *  ("fill.radius_px: must be 1..8"). */
std::string validate(const EffectSettings& effect);
/** validate() of each, and no kind twice (its pass name would be ambiguous). */
std::string validate(const std::vector<EffectSettings>& effects);

}  // namespace pcvr::render
