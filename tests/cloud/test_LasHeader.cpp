// The LAS header parser the LAS and LAZ readers share (cloud/io/detail/LasHeader.h): one damaged
// header gives one error, whichever of the two formats carries it.

#include "cloud/io/Reader.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <functional>
#include <string>

namespace pcvr::cloud {
namespace {

/** The error of reading bytes as a file named name in this test's scratch folder. */
Error errorOf(const std::string& bytes, const std::string& name) {
    const auto file = test::scratchDir("LasHeader") / name;
    test::writeFile(file, bytes);
    auto reader = openReader(file);
    if (!reader) return reader.error();
    PointChunk c;
    auto n = (*reader)->read(c, 1 << 16);
    if (!n) return n.error();
    ADD_FAILURE() << name << " was read";
    return Error{};
}

template <typename T>
void put(std::string& bytes, std::size_t at, T v) {
    std::memcpy(bytes.data() + at, &v, sizeof v);
}

TEST(LasHeader, TheLasAndLazReadersRefuseADamagedHeaderAlike) {
    // The same 1,065 points, uncompressed and LASzip-compressed.
    const std::string las = test::readFile(test::sharedData("las/1.2-with-color.las"));
    const std::string laz = test::readFile(test::sharedData("laz/simple.laz"));
    struct Damage {
        const char* what;
        std::function<void(std::string&)> apply;
        const char* where;
        const char* says;
    };
    const Damage damages[] = {
        {"version", [](std::string& b) { b[25] = 9; }, "byte 24",
         "LAS version 1.9 is not supported"},
        {"header size", [](std::string& b) { put<std::uint16_t>(b, 94, 100); }, "byte 94",
         "header size 100 is smaller than the 227 bytes of LAS 1.2"},
        {"point offset", [](std::string& b) { put<std::uint32_t>(b, 96, 200); }, "byte 96",
         "offset to point data 200 lies inside the 227-byte header"},
        {"record length", [](std::string& b) { put<std::uint16_t>(b, 105, 5); }, "byte 105",
         "point record length 5 is shorter than the 34 bytes of point format 3"},
        {"scale", [](std::string& b) { put<double>(b, 139, 0.0); }, "byte 139",
         "y scale 0 is not a usable scale"},
        {"offset", [](std::string& b) { put<double>(b, 171, 1e300); }, "byte 171",
         "z offset 1.0000000000000001e+300 is not finite"},
    };
    for (const Damage& d : damages) {
        std::string a = las, b = laz;
        d.apply(a);
        d.apply(b);
        const Error ea = errorOf(a, "copy.las");
        const Error eb = errorOf(b, "copy.laz");
        EXPECT_EQ(ea.kind, ErrorKind::BadInput) << d.what;
        EXPECT_EQ(ea.where, d.where) << d.what << ": " << ea.message();
        EXPECT_EQ(ea.what.rfind(d.says, 0), 0u) << d.what << ": " << ea.message();
        EXPECT_EQ(eb.where, ea.where) << d.what << ": " << eb.message();
        EXPECT_EQ(eb.what, ea.what) << d.what;
    }
    // The signature names the format the file was opened as.
    std::string a = las, b = laz;
    a[0] = b[0] = 'X';
    EXPECT_EQ(errorOf(a, "copy.las").what, "not a LAS file (no LASF signature)");
    EXPECT_EQ(errorOf(b, "copy.laz").what, "not a LAZ file (no LASF signature)");
}

}  // namespace
}  // namespace pcvr::cloud
