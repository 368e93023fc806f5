// What every reader says about files it cannot read: one rule for empty files, messages that name
// the file and the reason, and values that overflow on the way in.

#include "cloud/io/Reader.h"
#include "cloud/io/detail/FileCheck.h"
#include "tests/cloud/ReadSupport.h"
#include "tests/support/TestData.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cerrno>

namespace pcvr::cloud {
namespace {

using test::errorOf;
using test::scratchDir;
using test::writeFile;
using ::testing::HasSubstr;

// One rule for every format: a file of 0 bytes is bad input; a text file of blank lines holds 0
// points (TextReaders.EmptyFilesHoldNoPoints).
TEST(ReaderErrors, ZeroByteFilesAreBadInputInEveryFormat) {
    const auto dir = scratchDir("ReaderErrors.ZeroBytes");
    for (const char* name : {"e.las", "e.ply", "e.pts", "e.ptx", "e.csv", "e.xyz", "e.txt"}) {
        writeFile(dir / name, "");
        const Error e = errorOf(dir / name);
        EXPECT_EQ(e.kind, ErrorKind::BadInput) << name;
        EXPECT_EQ(e.message(), (dir / name).string() + ": the file is empty (0 bytes)") << name;
    }
}

TEST(ReaderErrors, OpenFailuresSayWhy) {
    const auto dir = scratchDir("ReaderErrors.Open");
    EXPECT_EQ(errorOf(dir / "missing.las").message(),
              (dir / "missing.las").string() + ": no such file");
    std::filesystem::create_directory(dir / "folder.xyz");
    EXPECT_EQ(errorOf(dir / "folder.xyz").message(),
              (dir / "folder.xyz").string() + ": is a folder, not a point cloud file");
    EXPECT_EQ(errorOf(dir).message(), dir.string() + ": is a folder, not a point cloud file");
    // Tests run as root in CI, where no file is unreadable: the message is checked directly.
    errno = EACCES;
    EXPECT_EQ(detail::openError("f.las").message(), "f.las: permission denied");
    errno = ENOENT;
    EXPECT_EQ(detail::openError("f.las").message(), "f.las: no such file");
}

TEST(ReaderErrors, DamagedStoreAndMissingExtensionAreNamed) {
    const auto dir = scratchDir("ReaderErrors.Names");
    writeFile(dir / "city.pcvr", "PCVRSTQRxxxxxxxx");
    EXPECT_THAT(errorOf(dir / "city.pcvr").message(),
                HasSubstr("city.pcvr: byte 0: not a pcvr store: its first bytes are not the "
                          "store's magic"));
    writeFile(dir / "noext", "1 2 3\n");
    EXPECT_THAT(errorOf(dir / "noext").message(),
                HasSubstr("noext: no file extension to tell the format by"));
    writeFile(dir / "scan.abc", "1 2 3\n");
    EXPECT_THAT(errorOf(dir / "scan.abc").message(),
                HasSubstr("unknown point cloud format '.abc'"));
}

TEST(ReaderErrors, PlyElementCountThatIsNotACount) {
    const auto dir = scratchDir("ReaderErrors.PlyCount");
    for (const char* count : {"-1", "18446744073709551616", "3.5"}) {
        writeFile(dir / "c.ply", std::string("ply\nformat ascii 1.0\nelement vertex ") + count +
                                     "\nproperty float x\nproperty float y\nproperty float "
                                     "z\nend_header\n1 2 3\n");
        EXPECT_EQ(errorOf(dir / "c.ply").message(),
                  (dir / "c.ply").string() + ": line 3: element 'vertex' count '" + count +
                      "' is not a whole number from 0 to 18446744073709551615")
            << count;
    }
}

TEST(ReaderErrors, PtxTransformThatOverflowsIsRejected) {
    const auto dir = scratchDir("ReaderErrors.PtxOverflow");
    // Finite values and a finite matrix whose product is infinite.
    writeFile(dir / "big.ptx",
              "1\n1\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1e308 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n"
              "10 2 3 0.5\n");
    const Error e = errorOf(dir / "big.ptx");
    EXPECT_EQ(e.kind, ErrorKind::BadInput);
    EXPECT_EQ(e.message(), (dir / "big.ptx").string() +
                               ": line 11: coordinate is NaN or infinite after the transform of "
                               "scan 1 (its matrix overflows the point)");
    auto info = scanCloud(dir / "big.ptx");
    EXPECT_FALSE(info.ok());
}

}  // namespace
}  // namespace pcvr::cloud
