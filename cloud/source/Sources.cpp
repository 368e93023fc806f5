#include "cloud/source/Sources.h"

#include "cloud/store/Store.h"

namespace pcvr::cloud {

Result<std::unique_ptr<LodSource>> openSource(const std::filesystem::path& path,
                                              const SourceOptions& options) {
    if (isStoreFile(path)) {
        auto store = Store::open(path);
        if (!store) return store.error();
        return std::unique_ptr<LodSource>(std::move(store).value());
    }
    auto bytes = openFileBytes(path);
    if (!bytes) return bytes.error();
    return openCopc(std::move(bytes).value(), options);
}

}  // namespace pcvr::cloud
