#include "render/ImageMetrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace pcvr::render {
namespace {

bool comparable(const Image& a, const Image& b) {
    return a.valid() && b.valid() && a.width == b.width && a.height == b.height &&
           a.channels == b.channels;
}

std::vector<double> luma(const Image& image) {
    std::vector<double> y(static_cast<std::size_t>(image.width) * image.height);
    for (int row = 0; row < image.height; ++row)
        for (int x = 0; x < image.width; ++x) {
            double v = image.at(x, row, 0);
            if (image.channels >= 3)
                v = 0.299 * image.at(x, row, 0) + 0.587 * image.at(x, row, 1) +
                    0.114 * image.at(x, row, 2);
            y[static_cast<std::size_t>(row) * image.width + x] = v;
        }
    return y;
}

constexpr int kWindow = 11;

std::array<double, kWindow> gaussianWeights() {
    std::array<double, kWindow> w{};
    double sum = 0.0;
    for (int i = 0; i < kWindow; ++i) {
        const double x = i - kWindow / 2;
        w[i] = std::exp(-x * x / (2.0 * 1.5 * 1.5));
        sum += w[i];
    }
    for (double& v : w) v /= sum;
    return w;
}

/** The Gaussian-weighted mean of f over each window that lies inside the image: (width - 10) x
 *  (height - 10) values, separably. */
std::vector<double> windowMeans(const std::vector<double>& f, int width, int height) {
    static const std::array<double, kWindow> w = gaussianWeights();
    const int outW = width - kWindow + 1;
    const int outH = height - kWindow + 1;
    std::vector<double> rows(static_cast<std::size_t>(outW) * height);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < outW; ++x) {
            double s = 0.0;
            for (int i = 0; i < kWindow; ++i)
                s += w[i] * f[static_cast<std::size_t>(y) * width + x + i];
            rows[static_cast<std::size_t>(y) * outW + x] = s;
        }
    std::vector<double> out(static_cast<std::size_t>(outW) * outH);
    for (int y = 0; y < outH; ++y)
        for (int x = 0; x < outW; ++x) {
            double s = 0.0;
            for (int i = 0; i < kWindow; ++i)
                s += w[i] * rows[static_cast<std::size_t>(y + i) * outW + x];
            out[static_cast<std::size_t>(y) * outW + x] = s;
        }
    return out;
}

double ssimOf(double muA, double muB, double varA, double varB, double cov) {
    constexpr double c1 = (0.01 * 255) * (0.01 * 255);
    constexpr double c2 = (0.03 * 255) * (0.03 * 255);
    return ((2 * muA * muB + c1) * (2 * cov + c2)) /
           ((muA * muA + muB * muB + c1) * (varA + varB + c2));
}

}  // namespace

double psnrDb(const Image& a, const Image& b) {
    if (!comparable(a, b)) return std::numeric_limits<double>::quiet_NaN();
    const int channels = std::min(a.channels, 3);
    double sum = 0.0;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x)
            for (int c = 0; c < channels; ++c) {
                const double d = double(a.at(x, y, c)) - double(b.at(x, y, c));
                sum += d * d;
            }
    const double mse = sum / (double(a.width) * a.height * channels);
    if (mse == 0.0) return std::numeric_limits<double>::infinity();
    return 10.0 * std::log10(255.0 * 255.0 / mse);
}

double ssim(const Image& a, const Image& b) {
    if (!comparable(a, b)) return std::numeric_limits<double>::quiet_NaN();
    const std::vector<double> ya = luma(a);
    const std::vector<double> yb = luma(b);
    if (a.width < kWindow || a.height < kWindow) {
        // One window: plain moments over the whole image.
        const double n = static_cast<double>(ya.size());
        double ma = 0, mb = 0;
        for (std::size_t i = 0; i < ya.size(); ++i) {
            ma += ya[i];
            mb += yb[i];
        }
        ma /= n;
        mb /= n;
        double va = 0, vb = 0, cov = 0;
        for (std::size_t i = 0; i < ya.size(); ++i) {
            va += (ya[i] - ma) * (ya[i] - ma);
            vb += (yb[i] - mb) * (yb[i] - mb);
            cov += (ya[i] - ma) * (yb[i] - mb);
        }
        return ssimOf(ma, mb, va / n, vb / n, cov / n);
    }
    std::vector<double> aa(ya.size()), bb(ya.size()), ab(ya.size());
    for (std::size_t i = 0; i < ya.size(); ++i) {
        aa[i] = ya[i] * ya[i];
        bb[i] = yb[i] * yb[i];
        ab[i] = ya[i] * yb[i];
    }
    const std::vector<double> muA = windowMeans(ya, a.width, a.height);
    const std::vector<double> muB = windowMeans(yb, a.width, a.height);
    const std::vector<double> mAA = windowMeans(aa, a.width, a.height);
    const std::vector<double> mBB = windowMeans(bb, a.width, a.height);
    const std::vector<double> mAB = windowMeans(ab, a.width, a.height);
    double sum = 0.0;
    for (std::size_t i = 0; i < muA.size(); ++i)
        sum += ssimOf(muA[i], muB[i], mAA[i] - muA[i] * muA[i], mBB[i] - muB[i] * muB[i],
                      mAB[i] - muA[i] * muB[i]);
    return sum / static_cast<double>(muA.size());
}

Accuracy measureAccuracy(const Image& frame, std::span<const float> frameDepth,
                         const Image& reference, std::span<const float> referenceDepth) {
    Accuracy a;
    a.psnrDb = psnrDb(frame, reference);
    a.ssim = ssim(frame, reference);
    const std::size_t pixels = static_cast<std::size_t>(reference.width) * reference.height;
    if (frameDepth.size() != pixels || referenceDepth.size() != pixels) return a;
    std::uint64_t holes = 0;
    for (std::size_t i = 0; i < pixels; ++i) {
        const float r = referenceDepth[i];
        if (!(r > 0.0f && r < 1.0f)) continue;
        ++a.silhouettePixels;
        holes += frameDepth[i] == 0.0f;
    }
    a.holes = a.silhouettePixels ? double(holes) / double(a.silhouettePixels) : 0.0;
    return a;
}

}  // namespace pcvr::render
