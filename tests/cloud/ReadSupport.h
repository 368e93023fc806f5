#pragma once
// Reading helpers shared by the reader tests.

#include "cloud/io/Reader.h"

#include <gtest/gtest.h>

namespace pcvr::test {

/** Every point of a file (at most 16 M); an empty chunk and a test failure if it cannot be read. */
inline cloud::PointChunk readOrFail(const std::filesystem::path& file) {
    auto all = cloud::readAll(file, 1u << 24);
    EXPECT_TRUE(all.ok()) << (all.ok() ? "" : all.error().message());
    return all.ok() ? std::move(all).value() : cloud::PointChunk{};
}

/** The error that opening or reading the whole file gives; fails the test if there is none. */
inline Error errorOf(const std::filesystem::path& file) {
    auto reader = cloud::openReader(file);
    if (!reader) return reader.error();
    cloud::PointChunk chunk;
    for (;;) {
        auto n = (*reader)->read(chunk, 1000);
        if (!n) return n.error();
        if (*n == 0) break;
    }
    ADD_FAILURE() << file << " read without error";
    return Error{};
}

}  // namespace pcvr::test
