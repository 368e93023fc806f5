#pragma once
// A GPU pool of equal-sized chunks, one store node per chunk, in one vertex buffer.

#include "cloud/store/Store.h"
#include "core/Result.h"
#include "render/RenderSettings.h"
#include "render/detail/PointPacking.h"
#include "render/gl/Gl.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

namespace pcvr::render {

struct NodeLayers;

/** How a store's node points become RGBA8, the same for every node of the store so that
 *  neighbouring nodes match. */
struct NodeColoring {
    /** The source and ranges (detail::colorMapping; stores hold no return numbers, so Return
     *  falls back to elevation); a node without the source's attribute is drawn by height. */
    detail::ColorMapping mapping;
    /** 8 or 16: the payload's rgba8 or rgba16; anything else: no colour. */
    int colorDepth = 0;
    /** The scene's layers (RenderSettings::layers) for this store; null: none, every point's
     *  alpha byte 255 (kNoLayer). */
    std::shared_ptr<const NodeLayers> layers;
};

/** A store's layers: which layer each point is in, and the coloring of each layer with its
 *  own colour settings. */
struct NodeLayers {
    std::vector<LayerSettings> layers;
    int sceneCloud = -1;  ///< the store's index in the scene's clouds list
    /** One per layer: the layer's colour settings through the store's ranges (coloringFor);
     *  the store's own coloring for layers without. */
    std::vector<NodeColoring> coloring;
};

/** The coloring of a store in the given colour settings, through the value ranges its header
 *  keeps (the ranges of every point; stores written before them: the ranges of the root, a
 *  sample of the whole cloud). */
NodeColoring coloringFor(const cloud::StoreHeader& header, const cloud::NodePoints& root,
                         const ColorSettings& color = {});

/** The layers of a store (coloringFor each layer's colours, base for the others); null when
 *  layers is empty. */
std::shared_ptr<const NodeLayers> nodeLayersFor(const cloud::StoreHeader& header,
                                                const cloud::NodePoints& root,
                                                const NodeColoring& base,
                                                const std::vector<LayerSettings>& layers,
                                                int sceneCloud);

/** What ChunkPool::upload writes for points under coloring: their float offsets and colours,
 *  points.size() entries of out. */
void packNode(const cloud::NodePoints& points, const NodeColoring& coloring,
              detail::PackedPoint* out);

/** One resident node to draw: a pool chunk, how many of its points, and the world position its
 *  float offsets are relative to. */
struct DrawNode {
    std::uint32_t chunk = 0;
    std::uint32_t points = 0;
    glm::dvec3 origin{0.0};
    /** Point spacing for adaptive sizes, metres: the node's own (StoreClouds); 0: unknown,
     *  drawn at the fixed size. */
    double spacingM = 0.0;
    /** Adaptive sizes per point: the node's entry in the frame's SizeTree, -1 for none (then
     *  every point takes spacingM). */
    std::int32_t sizeNode = -1;
};

/** chunkCount chunks of chunkPoints vertices each (16 bytes: float offsets and RGBA8, the
 *  layout of StereoRenderer's clouds) in one immutable GL buffer; chunk i starts at vertex
 *  i * chunkPoints. Nodes are named by their cloud::NodeKey.
 *
 *  Frames: beginFrame(), then use() or upload() for each node the frame draws. A chunk used in
 *  the current frame is pinned; upload() takes a free chunk, else evicts the chunk used least
 *  recently before this frame. Needs the GL context current that was current at create(), and
 *  must be destroyed before it. */
class ChunkPool {
  public:
    using Key = cloud::NodeKey;

    /** chunkPoints and chunkCount >= 1, chunkPoints * chunkCount below 2^31 vertices (GLint
     *  first vertex). BadInput when out of range; Other when GL cannot allocate the buffer. */
    static Result<std::unique_ptr<ChunkPool>> create(std::uint32_t chunkPoints,
                                                     std::uint32_t chunkCount);
    ChunkPool(const ChunkPool&) = delete;
    ChunkPool& operator=(const ChunkPool&) = delete;

    /** Grows the pool to at least chunks chunks (at most maxChunks, never shrinking): a new
     *  buffer, the old one's contents copied into it on the GPU, so every resident node keeps
     *  its chunk and its points. For a pool made small and grown to what frames need (llvmpipe
     *  zeroes every buffer it allocates, in the CPU's time). Other when GL cannot allocate the
     *  larger buffer (the pool stays as it was). */
    Status reserve(std::uint32_t chunks, std::uint32_t maxChunks);
    /** Starts a frame: no chunk is pinned until use() or upload() pins it. */
    void beginFrame();
    /** The chunk holding key, pinned for this frame; nullopt when key is not resident. */
    std::optional<std::uint32_t> use(Key key);
    /** True when key is resident (does not pin it). */
    bool contains(Key key) const { return mChunkOf.count(key) > 0; }
    /** Packs points (see NodeColoring) into a chunk for key and pins it: key's own chunk if
     *  resident, else a free one, else the least recently used unpinned one (evicted). nullopt,
     *  uploading nothing, when points holds more than chunkPoints() points or every chunk is
     *  pinned. */
    std::optional<std::uint32_t> upload(Key key, const cloud::NodePoints& points,
                                        const NodeColoring& coloring);

    /** Frees the chunk of every resident key for which which(key) is true and that no use()
     *  or upload() of this frame pinned (call it after beginFrame()): it goes back to the free
     *  chunks, so later uploads take it before evicting anything. Returns the chunks freed. */
    std::uint32_t release(const std::function<bool(Key)>& which);
    /** The draw entry of a resident chunk (points, origin as uploaded). */
    DrawNode drawNode(std::uint32_t chunk) const;

    std::uint32_t chunkPoints() const { return mChunkPoints; }
    std::uint32_t chunkCount() const { return static_cast<std::uint32_t>(mChunks.size()); }
    std::uint32_t residentCount() const { return static_cast<std::uint32_t>(mChunkOf.size()); }
    std::uint64_t uploads() const { return mUploads; }
    std::uint64_t evictions() const { return mEvictions; }

    /** The vertex buffer and a vertex array reading it (attribute 0: offset, 1: colour). */
    const gl::Buffer& buffer() const { return mBuffer; }
    const gl::VertexArray& vertexArray() const { return mVertexArray; }

  private:
    struct Chunk {
        bool used = false;
        Key key;
        std::uint32_t points = 0;
        glm::dvec3 origin{0.0};
        std::uint64_t lastUse = 0;  ///< mClock at the last use() or upload()
        std::uint64_t frame = 0;    ///< frame of the last use() or upload()
    };

    ChunkPool() = default;
    void touch(std::uint32_t chunk);

    std::uint32_t mChunkPoints = 0;
    std::vector<Chunk> mChunks;
    std::unordered_map<Key, std::uint32_t> mChunkOf;
    std::vector<std::uint32_t> mFree;  ///< free chunks, the lowest index last
    std::uint64_t mFrame = 1;
    std::uint64_t mClock = 0;
    std::uint64_t mUploads = 0;
    std::uint64_t mEvictions = 0;
    gl::Buffer mBuffer;
    gl::VertexArray mVertexArray;
};

}  // namespace pcvr::render
