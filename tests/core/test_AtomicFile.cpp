#include "core/AtomicFile.h"
#include "tests/support/TestData.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

namespace pcvr {
namespace {

using ::testing::HasSubstr;

std::vector<std::string> filesIn(const std::filesystem::path& dir) {
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(dir))
        names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

TEST(AtomicFile, CommittedFileHasTheContentAndNoPartialRemains) {
    const auto dir = test::scratchDir("atomic_commit");
    const auto file = dir / "out.txt";
    auto out = AtomicFile::create(file);
    ASSERT_TRUE(out.ok()) << out.error().message();
    EXPECT_EQ(out->partialPath(), dir / "out.txt.partial");
    out->stream() << "hello " << 42 << "\n";
    ASSERT_TRUE(out->write("more\n").ok());
    ASSERT_TRUE(out->writeAt("J", 1, 0).ok());  // positional writes land where they are aimed
    ASSERT_TRUE(out->commit().ok());
    EXPECT_EQ(out->fd(), -1);
    EXPECT_EQ(test::readFile(file), "Jello 42\nmore\n");
    EXPECT_EQ(filesIn(dir), std::vector<std::string>{"out.txt"});
    EXPECT_FALSE(out->commit().ok());
    EXPECT_FALSE(out->write("late").ok());
}

TEST(AtomicFile, DestroyedWithoutCommitLeavesNeitherFileNorPartial) {
    const auto dir = test::scratchDir("atomic_abandon");
    {
        auto out = AtomicFile::create(dir / "new.txt");
        ASSERT_TRUE(out.ok());
        out->stream() << std::string(200'000, 'x');  // past the buffer: on disk already
        ASSERT_TRUE(out->flush().ok());
        EXPECT_TRUE(std::filesystem::exists(out->partialPath()));
        EXPECT_FALSE(std::filesystem::exists(dir / "new.txt"));
    }
    EXPECT_TRUE(filesIn(dir).empty());
}

TEST(AtomicFile, AnExistingFileStaysUntouchedUntilCommit) {
    const auto dir = test::scratchDir("atomic_replace");
    const auto file = dir / "data.bin";
    test::writeFile(file, "old");
    {
        auto out = AtomicFile::create(file);
        ASSERT_TRUE(out.ok());
        ASSERT_TRUE(out->write("abandoned").ok());
        ASSERT_TRUE(out->flush().ok());
        EXPECT_EQ(test::readFile(file), "old");
    }
    EXPECT_EQ(test::readFile(file), "old");
    EXPECT_EQ(filesIn(dir), std::vector<std::string>{"data.bin"});

    auto out = AtomicFile::create(file);
    ASSERT_TRUE(out.ok());
    ASSERT_TRUE(out->write("new").ok());
    ASSERT_TRUE(out->flush().ok());
    EXPECT_EQ(test::readFile(file), "old");
    ASSERT_TRUE(out->commit().ok());
    EXPECT_EQ(test::readFile(file), "new");
}

TEST(AtomicFile, KeptPartialHoldsEverythingWrittenAndDiscardRemovesIt) {
    const auto dir = test::scratchDir("atomic_keep");
    {
        auto out = AtomicFile::create(dir / "rec.json", AtomicFile::Uncommitted::Keep);
        ASSERT_TRUE(out.ok());
        out->stream() << "[1,2";  // still buffered when the writer goes
    }
    EXPECT_EQ(test::readFile(dir / "rec.json.partial"), "[1,2");
    EXPECT_FALSE(std::filesystem::exists(dir / "rec.json"));

    // A stale partial file is emptied, not appended to.
    auto again = AtomicFile::create(dir / "rec.json", AtomicFile::Uncommitted::Keep);
    ASSERT_TRUE(again.ok());
    EXPECT_TRUE(test::readFile(dir / "rec.json.partial").empty());
    again->discard();
    EXPECT_TRUE(filesIn(dir).empty());
    EXPECT_FALSE(again->commit().ok());
}

TEST(AtomicFile, MissingFolderIsAnError) {
    const auto dir = test::scratchDir("atomic_missing");
    auto out = AtomicFile::create(dir / "no" / "such" / "out.txt");
    ASSERT_FALSE(out.ok());
    EXPECT_EQ(out.error().kind, ErrorKind::Other);
    EXPECT_THAT(out.error().message(), HasSubstr("out.txt.partial: cannot create: "));
}

TEST(AtomicFile, CommitThatCannotRenameIsAnErrorAndLeavesNoPartial) {
    const auto dir = test::scratchDir("atomic_blocked");
    // A non-empty folder where the file should go: the rename fails.
    const auto target = dir / "taken";
    std::filesystem::create_directories(target / "inside");
    auto out = AtomicFile::create(target);
    ASSERT_TRUE(out.ok());
    ASSERT_TRUE(out->write("text").ok());
    const Status s = out->commit();
    ASSERT_FALSE(s.ok());
    EXPECT_THAT(s.error().message(), HasSubstr("taken: cannot rename taken.partial into place"));
    EXPECT_TRUE(std::filesystem::is_directory(target / "inside"));
    EXPECT_EQ(filesIn(dir), std::vector<std::string>{"taken"});
}

TEST(AtomicFile, ASecondWriterOfTheSameFileIsRefused) {
    const auto dir = test::scratchDir("atomic_two");
    const auto file = dir / "one.txt";
    auto first = AtomicFile::create(file);
    ASSERT_TRUE(first.ok());
    auto second = AtomicFile::create(file);
    ASSERT_FALSE(second.ok());
    EXPECT_THAT(second.error().message(), HasSubstr("another writer"));
    ASSERT_TRUE(first->write("first").ok());
    ASSERT_TRUE(first->commit().ok());
    auto third = AtomicFile::create(file);
    ASSERT_TRUE(third.ok()) << third.error().message();
    ASSERT_TRUE(third->write("third").ok());
    ASSERT_TRUE(third->commit().ok());
    EXPECT_EQ(test::readFile(file), "third");
}

TEST(AtomicFile, ALibraryWritingThePathIsCommittedEvenWhenItReplacesTheFile) {
    const auto dir = test::scratchDir("atomic_library");
    auto out = AtomicFile::create(dir / "image.png");
    ASSERT_TRUE(out.ok());
    {
        std::ofstream lib(out->partialPath(), std::ios::binary | std::ios::trunc);
        lib << "written in place";
    }
    std::filesystem::remove(out->partialPath());
    {
        std::ofstream lib(out->partialPath(), std::ios::binary | std::ios::trunc);
        lib << "a new file under the name";
    }
    ASSERT_TRUE(out->commit().ok());
    EXPECT_EQ(test::readFile(dir / "image.png"), "a new file under the name");
    EXPECT_EQ(filesIn(dir), std::vector<std::string>{"image.png"});
}

TEST(AtomicFile, DescriptorWritersAndMovesKeepTheirFile) {
    const auto dir = test::scratchDir("atomic_fd");
    auto created = AtomicFile::create(dir / "store.bin");
    ASSERT_TRUE(created.ok());
    AtomicFile out = std::move(created).value();
    ASSERT_GE(out.fd(), 0);
    ASSERT_EQ(::pwrite(out.fd(), "tail", 4, 6), 4);
    ASSERT_EQ(::pwrite(out.fd(), "head", 4, 0), 4);
    AtomicFile moved = std::move(out);
    ASSERT_TRUE(moved.commit().ok());
    EXPECT_EQ(test::readFile(dir / "store.bin"), std::string("head\0\0tail", 10));
}

}  // namespace
}  // namespace pcvr
