// pcvr build --max-memory bounds the whole process (docs/store.md): the build's own report of its
// peak resident set (the kernel's, from getrusage) stays inside the bound, in memory and out of
// core, and the default bound is said.

#include "tests/app/RunPcvr.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <regex>
#include <string>

namespace pcvr::test {
namespace {

struct Peak {
    double peakMiB = 0.0, boundMiB = 0.0;
    bool outOfCore = false;
};

Peak peakOf(const RunResult& r) {
    Peak p;
    std::smatch m;
    static const std::regex line("peak RSS ([0-9.]+) MiB of the ([0-9.]+) MiB bound");
    EXPECT_TRUE(std::regex_search(r.err, m, line)) << r.err;
    if (m.size() == 3) {
        p.peakMiB = std::stod(m[1]);
        p.boundMiB = std::stod(m[2]);
    }
    p.outOfCore = r.err.find("out of core") != std::string::npos;
    return p;
}

TEST(CliBuild, PeakMemoryStaysInsideMaxMemory) {
    const auto dir = scratchDir("build_memory");
    const auto las = (dir / "aerial.las").string();
    RunResult r = runPcvr({"gen", "aerial", "--points", "1500000", "--seed", "3", "-o", las});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    for (const char* bound : {"48M", "64M", "256M"}) {
        r = runPcvr({"build", las, "-o", (dir / "a.pcvr").string(), "--max-memory", bound,
                     "--node-points", "4096", "--quiet"});
        ASSERT_EQ(r.exitCode, 0) << r.err;
        const Peak p = peakOf(r);
        // 1.5 M points are 57 MiB as build records: out of core below that.
        EXPECT_EQ(p.outOfCore, std::string(bound) != "256M") << r.err;
        EXPECT_GT(p.peakMiB, 1.0) << bound;
#if !defined(__SANITIZE_ADDRESS__)
        // Under AddressSanitizer the process holds more at start than these bounds (they are
        // raised to the floor) and the shadow memory comes on top of any bound.
        EXPECT_NEAR(p.boundMiB, std::stod(bound), 0.1) << bound;
        EXPECT_LE(p.peakMiB, 1.05 * p.boundMiB) << bound << ": " << r.err;
#endif
    }
    // Without --max-memory the build says what it chose.
    r = runPcvr({"build", las, "-o", (dir / "b.pcvr").string(), "--quiet"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find("a quarter of the physical memory"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace pcvr::test
