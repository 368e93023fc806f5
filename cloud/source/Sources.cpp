#include "cloud/source/Sources.h"

#include "cloud/store/Store.h"

#include <cstring>

namespace pcvr::cloud {

Result<std::shared_ptr<const ByteSource>> openBytes(const std::filesystem::path& path,
                                                    const HttpSettings& http) {
    if (isUrl(path.string())) return openUrl(path.string(), http);
    return openFileBytes(path);
}

Result<std::unique_ptr<LodSource>> openSource(std::shared_ptr<const ByteSource> bytes,
                                              const SourceOptions& options) {
    char magic[sizeof(kStoreMagic)] = {};
    if (bytes->size() >= sizeof magic) PCVR_TRY(bytes->read(0, magic, sizeof magic));
    if (std::memcmp(magic, kStoreMagic, sizeof magic) == 0) {
        auto store = Store::open(std::move(bytes));
        if (!store) return store.error();
        return std::unique_ptr<LodSource>(std::move(store).value());
    }
    return openCopc(std::move(bytes), options);
}

Result<std::unique_ptr<LodSource>> openSource(const std::filesystem::path& path,
                                              const SourceOptions& options) {
    if (isEptPath(path.string())) return openEpt(path.string(), options);
    auto bytes = openBytes(path, options.http);
    if (!bytes) return bytes.error();
    return openSource(std::move(bytes).value(), options);
}

}  // namespace pcvr::cloud
