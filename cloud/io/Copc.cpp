#include "cloud/io/Copc.h"

#include "cloud/io/detail/LazFile.h"

#include <new>

namespace pcvr::cloud {

struct CopcFile::State {
    detail::LazFile file;
};

CopcFile::~CopcFile() = default;

Result<std::unique_ptr<CopcFile>> CopcFile::open(std::shared_ptr<const ByteSource> bytes) {
    const std::string name = bytes->name();
    auto file = detail::parseLaz(std::move(bytes));
    if (!file) return file.error();
    if (!file->header.copc)
        return badInput(name, "", "a LAZ file without a COPC info VLR: not a COPC file");
    if (file->laszip.compressor != detail::laz::kCompressorLayeredChunked ||
        file->laszip.chunkSize != detail::laz::kVariableChunkSize)
        return badInput(name, "",
                        "a COPC file must be LAZ of variable-size layered chunks (point formats "
                        "6-8)");
    std::unique_ptr<CopcFile> f(new CopcFile());
    f->mState = std::make_unique<State>();
    f->mState->file = std::move(file).value();
    return f;
}

const CloudHeader& CopcFile::header() const {
    return mState->file.header;
}
std::span<const CopcEntry> CopcFile::entries() const {
    return mState->file.copcEntries;
}
const ByteSource& CopcFile::bytes() const {
    return *mState->file.bytes;
}
glm::dvec3 CopcFile::scale() const {
    return mState->file.layout.scale;
}

std::string copcKey(const CopcEntry& e) {
    return std::to_string(e.level) + "-" + std::to_string(e.x) + "-" + std::to_string(e.y) + "-" +
           std::to_string(e.z);
}

Result<PointChunk> CopcFile::readNode(std::size_t i) const {
    const detail::LazFile& f = mState->file;
    const std::string& name = f.bytes->name();
    if (i >= f.copcEntries.size())
        return badInput(name, "", "COPC node " + std::to_string(i) + " out of range");
    const CopcEntry& e = f.copcEntries[i];
    const std::string node = "COPC node " + copcKey(e) + ": ";
    const std::size_t recordLength = f.layout.recordLength;
    if (e.bytes < recordLength)
        return badInputAt(name, e.offset, node + "its chunk is shorter than one point");
    auto bytes = f.bytes->readVector(e.offset, e.bytes);
    if (!bytes) return bytes.error();
    std::vector<unsigned char> records;
    try {
        records.resize(std::size_t{e.points} * recordLength);
    } catch (const std::bad_alloc&) {
        return badInputAt(name, e.offset,
                          node + "no memory for its " + std::to_string(e.points) + " points");
    }
    // The layered codec checks the chunk's own point count against the entry's and that every
    // layer's decoder ends on its last byte: a short or damaged chunk is never taken for points.
    const std::string error = detail::laz::decodeChunk(f.laszip, recordLength, bytes->data(),
                                                       bytes->size(), e.points, records.data());
    if (!error.empty()) return badInputAt(name, e.offset, node + error);
    PointChunk out;
    out.reset(f.header.attributes);
    detail::appendRecords(f.layout, records.data(), e.points, out);
    return out;
}

}  // namespace pcvr::cloud
