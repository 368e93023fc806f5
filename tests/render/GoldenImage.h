#pragma once
// Golden-image comparison for render tests: an image against tests/expected_images/<file> with a
// per-channel tolerance of 8 and a share of pixels that may differ (point rasterisation differs
// slightly between drivers at pixel-centre ties; llvmpipe matches its own goldens exactly).
// PCVR_UPDATE_GOLDEN=1 rewrites the expected file instead; on failure the rendered and diff
// images are written to <build>/test-scratch/<scratch>.<pid>/.

#include "render/Image.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

namespace pcvr::render::test {

inline void expectMatchesGolden(const Image& actual, const std::string& file,
                                const std::string& scratch, double maxDifferingShare = 0.005) {
    const auto golden = pcvr::test::sourcePath("tests/expected_images/" + file);
    const char* update = std::getenv("PCVR_UPDATE_GOLDEN");
    if (update && std::string(update) == "1") {
        ASSERT_TRUE(writePng(golden, actual).ok());
        return;
    }
    auto expected = readImage(golden);
    ASSERT_TRUE(expected.ok()) << expected.error().message()
                               << " (regenerate with PCVR_UPDATE_GOLDEN=1)";
    const ImageDiff diff = compareImages(actual, *expected, 8);
    const auto maxPixels =
        static_cast<std::size_t>(maxDifferingShare * actual.width * actual.height);
    if (!diff.within(maxPixels)) {
        const auto dir = pcvr::test::scratchDir(scratch);
        ASSERT_TRUE(writePng(dir / (file + ".actual.png"), actual).ok());
        if (diff.sameShape) {
            ASSERT_TRUE(writePng(dir / (file + ".diff.png"), diff.diffImage).ok());
        }
        ADD_FAILURE() << file << ": " << diff.differingPixels << " pixels differ (max " << maxPixels
                      << "); see " << dir;
    }
}

}  // namespace pcvr::render::test
