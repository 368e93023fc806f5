#pragma once
#include <filesystem>
#include <string>

namespace pcvr::test {

/** ../shared/data/<relative>, next to the project checkout. */
std::filesystem::path sharedData(const std::string& relative);
/** A path under the project source tree. */
std::filesystem::path sourcePath(const std::string& relative);
/** A fresh, empty scratch folder for one test (build/test-scratch/<name>.<pid>), created on call;
 *  unique per process, so tests that ctest runs in parallel never share one. */
std::filesystem::path scratchDir(const std::string& name);
/** Writes bytes to a file (for corrupted copies made at test time). */
void writeFile(const std::filesystem::path& file, const std::string& bytes);
/** The whole file as bytes. */
std::string readFile(const std::filesystem::path& file);
/** The whole file as bytes, failing the test when it is missing or empty: for outputs that a test
 *  compares (two missing files would compare equal). */
std::string readOutput(const std::filesystem::path& file);

}  // namespace pcvr::test
