// The same 1,065 Autzen points in three formats: LAS (the source), PTX (a 15 x 71 grid written from
// it) and the derived binary PLY. Readers must agree on every position and colour.

#include "cloud/io/Reader.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <tuple>

namespace pcvr::cloud {
namespace {

using test::sharedData;

struct Pt {
    glm::dvec3 position;
    glm::u16vec3 rgb;
};

// The points sorted by position rounded to 0.1 mm, so lists that differ only by float noise in the
// last digits (the files print 0.01 ft steps) sort the same way.
std::vector<Pt> sortedPoints(const std::filesystem::path& file) {
    auto all = readAll(file, 1u << 20);
    EXPECT_TRUE(all.ok()) << (all.ok() ? "" : all.error().message());
    std::vector<Pt> out;
    if (!all.ok()) return out;
    EXPECT_TRUE(all->has(kRgb)) << file;
    if (!all->has(kRgb)) return out;
    for (std::size_t i = 0; i < all->size(); ++i) out.push_back({all->position[i], all->rgb[i]});
    auto key = [](const Pt& p) {
        return std::make_tuple(std::llround(p.position.x * 1e4), std::llround(p.position.y * 1e4),
                               std::llround(p.position.z * 1e4), p.rgb.x, p.rgb.y, p.rgb.z);
    };
    std::sort(out.begin(), out.end(), [&](const Pt& a, const Pt& b) { return key(a) < key(b); });
    return out;
}

void expectSameMultiset(const std::vector<Pt>& a, const std::vector<Pt>& b, const char* what) {
    ASSERT_EQ(a.size(), b.size()) << what;
    for (std::size_t i = 0; i < a.size(); ++i) {
        ASSERT_NEAR(a[i].position.x, b[i].position.x, 1e-6) << what << " point " << i;
        ASSERT_NEAR(a[i].position.y, b[i].position.y, 1e-6) << what << " point " << i;
        ASSERT_NEAR(a[i].position.z, b[i].position.z, 1e-6) << what << " point " << i;
        ASSERT_EQ(a[i].rgb, b[i].rgb) << what << " point " << i;
    }
}

TEST(CrossFormat, PtxAndPlyMatchLas) {
    const std::vector<Pt> las = sortedPoints(sharedData("las/1.2-with-color.las"));
    ASSERT_EQ(las.size(), 1065u);
    expectSameMultiset(las, sortedPoints(sharedData("ascii/1.2-with-color.ptx")), "PTX");
    expectSameMultiset(las, sortedPoints(sharedData("derived/1.2-with-color_binary_le.ply")),
                       "PLY");
}

}  // namespace
}  // namespace pcvr::cloud
