#pragma once
// The format readers behind openReader(); each opens its file, parses and validates the header.

#include "cloud/io/Reader.h"

namespace pcvr::cloud::detail {

Result<std::unique_ptr<PointReader>> openLas(const std::filesystem::path& file);
Result<std::unique_ptr<PointReader>> openPly(const std::filesystem::path& file);
Result<std::unique_ptr<PointReader>> openPts(const std::filesystem::path& file);
Result<std::unique_ptr<PointReader>> openPtx(const std::filesystem::path& file);
Result<std::unique_ptr<PointReader>> openXyz(const std::filesystem::path& file);

}  // namespace pcvr::cloud::detail
