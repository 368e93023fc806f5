// libFuzzer: the model readers (mesh::parseModel: tinygltf's parse and pcvr's accessor checks, the
// OBJ reader, the chunks and levels built from them). The first byte picks the format: 0 .gltf,
// 1 .glb, 2 .obj; files the model names are looked up in an empty folder. Seeds:
// tests/fuzz/seeds/mesh (a box in each format, buffers embedded).

#include "mesh/Model.h"
#include "tests/fuzz/FuzzSupport.h"

#include <cstdlib>

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    pcvr::fuzz::quiet();
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return 0;
    static const char* const kExt[] = {".gltf", ".glb", ".obj"};
    const char* ext = kExt[data[0] % 3];
    pcvr::mesh::LoadOptions options;
    options.maxElements = std::size_t{1} << 20;  // inputs may declare billions
    auto model = pcvr::mesh::parseModel({data + 1, size - 1}, ext, "input",
                                        pcvr::fuzz::scratchDir(), options);
    if (!model) return 0;
    // The contract: every chunk's levels index its own vertices.
    for (const pcvr::mesh::Chunk& c : model->chunks)
        for (const pcvr::mesh::Lod& lod : c.lods)
            for (std::uint32_t i = 0; i < lod.indexCount; ++i)
                if (model->indices.at(lod.firstIndex + i) >= c.vertexCount) std::abort();
    return 0;
}
