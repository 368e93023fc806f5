#pragma once
// How far a rendered eye is from a reference rendering of the same view (post effects' and the
// level of detail's accuracy): holes, PSNR and SSIM. CPU only; images as StereoRenderer reads
// them (RGBA8 and reverse-Z depth, rows top to bottom).

#include "render/Image.h"

#include <cstdint>
#include <span>

namespace pcvr::render {

/** Peak signal-to-noise ratio of the RGB channels of a against b, dB: 10 log10(255^2 / MSE).
 *  +infinity for identical images; NaN when the shapes differ or an image is empty. */
double psnrDb(const Image& a, const Image& b);

/** Structural similarity (Wang et al. 2004) of the luma (Rec. 601) of a and b: the mean over
 *  every 11 x 11 Gaussian window (sigma 1.5) that lies inside the image, C1 = (0.01 * 255)^2,
 *  C2 = (0.03 * 255)^2; images smaller than a window are one window. 1 for identical images;
 *  NaN when the shapes differ or an image is empty. */
double ssim(const Image& a, const Image& b);

/** A frame against its reference rendering. */
struct Accuracy {
    /** Pixels inside the reference's silhouette (the reference shows a point there, not
     *  background and not the hidden-area mask). */
    std::uint64_t silhouettePixels = 0;
    /** The share of those where the frame shows background (depth 0); 0 when there are none. */
    double holes = 0.0;
    double psnrDb = 0.0;  ///< psnrDb(frame, reference)
    double ssim = 0.0;    ///< ssim(frame, reference)
};

/** Holes, PSNR and SSIM of frame (colour and its depth) against reference; depths are
 *  width * height reverse-Z values (0 background, >= 1 the hidden-area mask). Depth spans of
 *  the wrong size count no holes. */
Accuracy measureAccuracy(const Image& frame, std::span<const float> frameDepth,
                         const Image& reference, std::span<const float> referenceDepth);

}  // namespace pcvr::render
