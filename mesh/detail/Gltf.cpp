// glTF 2.0 through tinygltf (libtinygltf-dev): tinygltf parses the JSON and loads buffers and
// images; every accessor is checked against its buffer here before a byte of it is read, since
// tinygltf does not check them.

#include "mesh/detail/Soup.h"

#include <tiny_gltf.h>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <cstring>
#include <functional>
#include <map>

namespace pcvr::mesh::detail {
namespace {

/** Node nesting deeper than this is refused (a cycle in a malformed file would never end). */
constexpr int kMaxNodeDepth = 64;

/** tinygltf's image callback: stb_image through decodeImage; an image that cannot be decoded is
 *  left empty (a warning later, the material untextured) rather than failing the model. */
bool loadImage(tinygltf::Image* image, const int index, std::string*, std::string* warn, int, int,
               const unsigned char* bytes, int size, void*) {
    std::string why;
    const std::optional<Texture> decoded =
        decodeImage({bytes, static_cast<std::size_t>(std::max(size, 0))},
                    "image " + std::to_string(index), why);
    if (!decoded) {
        if (warn) *warn += "image " + std::to_string(index) + ": " + why + "\n";
        return true;  // the material says it is drawn untextured (Reader::texture)
    }
    image->width = decoded->width;
    image->height = decoded->height;
    image->component = 4;
    image->bits = 8;
    image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    image->image = decoded->rgba;
    return true;
}

class Reader {
  public:
    Reader(const tinygltf::Model& gltf, const std::string& name, const LoadOptions& options)
        : mGltf(gltf), mName(name), mOptions(options) {}

    Result<Soup> read() {
        for (const std::string& ext : mGltf.extensionsRequired)
            if (ext != "KHR_materials_unlit" && ext != "KHR_texture_transform")
                return badInput(mName, "extensionsRequired",
                                "needs " + ext + ", which pcvr does not read");
        std::vector<int> roots;
        if (!mGltf.scenes.empty()) {
            const int s = mGltf.defaultScene >= 0 ? mGltf.defaultScene : 0;
            if (s >= static_cast<int>(mGltf.scenes.size()))
                return badInput(mName, "scene",
                                "names scene " + std::to_string(s) + " of " +
                                    std::to_string(mGltf.scenes.size()));
            roots = mGltf.scenes[s].nodes;
            for (int n : roots) PCVR_TRY(node(n, glm::dmat4(1.0), 0));
        } else {
            // No scene: every mesh once, where it stands.
            for (std::size_t m = 0; m < mGltf.meshes.size(); ++m)
                PCVR_TRY(mesh(static_cast<int>(m), glm::dmat4(1.0)));
        }
        // A primitive without normals makes the whole model flat-shaded.
        if (!mAllNormals) mSoup.normals.clear();
        return std::move(mSoup);
    }

  private:
    Status node(int index, const glm::dmat4& parent, int depth) {
        const std::string where = "nodes[" + std::to_string(index) + "]";
        if (index < 0 || index >= static_cast<int>(mGltf.nodes.size()))
            return badInput(mName, where, "no such node");
        if (depth > kMaxNodeDepth)
            return badInput(mName, where,
                            "nested deeper than " + std::to_string(kMaxNodeDepth) + " nodes");
        const tinygltf::Node& n = mGltf.nodes[index];
        glm::dmat4 local(1.0);
        if (n.matrix.size() == 16) {
            for (int i = 0; i < 16; ++i) local[i / 4][i % 4] = n.matrix[i];
        } else {
            glm::dmat4 t(1.0), r(1.0), s(1.0);
            if (n.translation.size() == 3)
                t[3] = glm::dvec4(n.translation[0], n.translation[1], n.translation[2], 1.0);
            if (n.rotation.size() == 4) {
                const glm::dquat q(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);
                r = glm::mat4_cast(glm::normalize(q));
            }
            if (n.scale.size() == 3)
                s = glm::scale(glm::dmat4(1.0), {n.scale[0], n.scale[1], n.scale[2]});
            local = t * r * s;
        }
        const glm::dmat4 world = parent * local;
        if (n.mesh >= 0) PCVR_TRY(mesh(n.mesh, world));
        for (int child : n.children) PCVR_TRY(node(child, world, depth + 1));
        return Ok{};
    }

    /** The bytes of accessor index as count elements of components of the given types; every
     *  byte checked to lie within its buffer. */
    struct View {
        const std::uint8_t* data = nullptr;
        std::size_t count = 0;
        std::size_t stride = 0;
        int componentType = 0;
        int components = 0;
        bool normalized = false;
    };

    Result<View> accessor(int index, const std::string& what) {
        const std::string where = what + ": accessors[" + std::to_string(index) + "]";
        if (index < 0 || index >= static_cast<int>(mGltf.accessors.size()))
            return badInput(mName, where, "no such accessor");
        const tinygltf::Accessor& a = mGltf.accessors[index];
        if (a.sparse.isSparse) return badInput(mName, where, "sparse accessors are not read");
        if (a.bufferView < 0 || a.bufferView >= static_cast<int>(mGltf.bufferViews.size()))
            return badInput(mName, where, "names no buffer view");
        const tinygltf::BufferView& bv = mGltf.bufferViews[a.bufferView];
        if (bv.buffer < 0 || bv.buffer >= static_cast<int>(mGltf.buffers.size()))
            return badInput(mName, where, "its buffer view names no buffer");
        const std::vector<unsigned char>& buffer = mGltf.buffers[bv.buffer].data;
        const int componentBytes = tinygltf::GetComponentSizeInBytes(a.componentType);
        const int components = tinygltf::GetNumComponentsInType(a.type);
        if (componentBytes <= 0 || components <= 0)
            return badInput(mName, where, "unknown component type or element type");
        const std::size_t element = static_cast<std::size_t>(componentBytes) * components;
        const std::size_t stride = bv.byteStride ? bv.byteStride : element;
        if (stride < element) return badInput(mName, where, "byteStride smaller than an element");
        if (bv.byteOffset > buffer.size() || bv.byteLength > buffer.size() - bv.byteOffset)
            return badInput(mName, where, "its buffer view runs past its buffer");
        if (a.count > mOptions.maxElements)
            return badInput(mName, where,
                            "more than " + std::to_string(mOptions.maxElements) + " elements");
        if (a.count > 0) {
            // The last element's end, in double so that huge counts cannot wrap.
            const double end = static_cast<double>(a.byteOffset) +
                               static_cast<double>(stride) * static_cast<double>(a.count - 1) +
                               static_cast<double>(element);
            if (end > static_cast<double>(bv.byteLength))
                return badInput(mName, where, "runs past its buffer view");
        }
        View v;
        v.data = buffer.data() + bv.byteOffset + a.byteOffset;
        v.count = a.count;
        v.stride = stride;
        v.componentType = a.componentType;
        v.components = components;
        v.normalized = a.normalized;
        return v;
    }

    /** Component c of element i as a double (normalised integers to 0..1 or -1..1). */
    static double component(const View& v, std::size_t i, int c) {
        const std::uint8_t* p = v.data + i * v.stride;
        const auto get = [&]<typename T>(T, double scale) {
            T x;
            std::memcpy(&x, p + c * sizeof(T), sizeof(T));
            return v.normalized ? std::max(-1.0, static_cast<double>(x) / scale)
                                : static_cast<double>(x);
        };
        switch (v.componentType) {
            case TINYGLTF_COMPONENT_TYPE_FLOAT:
                return get(float{}, 1.0);
            case TINYGLTF_COMPONENT_TYPE_DOUBLE:
                return get(double{}, 1.0);
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
                return get(std::uint8_t{}, 255.0);
            case TINYGLTF_COMPONENT_TYPE_BYTE:
                return get(std::int8_t{}, 127.0);
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
                return get(std::uint16_t{}, 65535.0);
            case TINYGLTF_COMPONENT_TYPE_SHORT:
                return get(std::int16_t{}, 32767.0);
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
                return get(std::uint32_t{}, 4294967295.0);
            case TINYGLTF_COMPONENT_TYPE_INT:
                return get(std::int32_t{}, 2147483647.0);
            default:
                return 0.0;
        }
    }

    Result<std::uint32_t> material(int index) {
        if (index < 0) {
            if (mDefaultMaterial < 0) {
                mDefaultMaterial = static_cast<int>(mSoup.materials.size());
                mSoup.materials.push_back(Material{"default"});
            }
            return static_cast<std::uint32_t>(mDefaultMaterial);
        }
        if (index >= static_cast<int>(mGltf.materials.size()))
            return badInput(mName, "materials[" + std::to_string(index) + "]", "no such material");
        if (auto it = mMaterials.find(index); it != mMaterials.end()) return it->second;
        const tinygltf::Material& m = mGltf.materials[index];
        Material out;
        out.name = m.name.empty() ? "materials[" + std::to_string(index) + "]" : m.name;
        const std::vector<double>& f = m.pbrMetallicRoughness.baseColorFactor;
        if (f.size() == 4)
            out.baseColor = glm::clamp(glm::vec4(f[0], f[1], f[2], f[3]), 0.0f, 1.0f);
        out.alpha = m.alphaMode == "BLEND"  ? AlphaMode::Blend
                    : m.alphaMode == "MASK" ? AlphaMode::Mask
                                            : AlphaMode::Opaque;
        out.alphaCutoff = static_cast<float>(m.alphaCutoff);
        const int t = m.pbrMetallicRoughness.baseColorTexture.index;
        if (t >= 0) out.texture = texture(t, out.name);
        const auto id = static_cast<std::uint32_t>(mSoup.materials.size());
        mSoup.materials.push_back(out);
        mMaterials[index] = id;
        return id;
    }

    /** Our texture of glTF texture t, or -1 (with a warning) when its image is missing. */
    int texture(int t, const std::string& material) {
        const std::string where = material + ": textures[" + std::to_string(t) + "]";
        if (t >= static_cast<int>(mGltf.textures.size()) || mGltf.textures[t].source < 0 ||
            mGltf.textures[t].source >= static_cast<int>(mGltf.images.size())) {
            mSoup.warnings.push_back(where + ": no such texture or image; drawn untextured");
            return -1;
        }
        const int source = mGltf.textures[t].source;
        if (auto it = mTextures.find(source); it != mTextures.end()) return it->second;
        const tinygltf::Image& image = mGltf.images[source];
        const std::string label =
            image.uri.empty() ? "images[" + std::to_string(source) + "]" : image.uri;
        int id = -1;
        if (image.width > 0 && image.height > 0 && image.component == 4 && image.bits == 8 &&
            image.image.size() == std::size_t{4} * image.width * image.height) {
            id = static_cast<int>(mSoup.textures.size());
            mSoup.textures.push_back(Texture{label, image.width, image.height, image.image});
        } else {
            mSoup.warnings.push_back(where + ": image " + label +
                                     " is missing or cannot be read; drawn untextured");
        }
        mTextures[source] = id;
        return id;
    }

    Status mesh(int index, const glm::dmat4& toModel) {
        const std::string where = "meshes[" + std::to_string(index) + "]";
        if (index < 0 || index >= static_cast<int>(mGltf.meshes.size()))
            return badInput(mName, where, "no such mesh");
        const glm::dmat3 linear(toModel);
        const glm::dmat3 normalMatrix = glm::transpose(glm::inverse(linear));
        const bool mirrored = glm::determinant(linear) < 0.0;
        const auto& primitives = mGltf.meshes[index].primitives;
        for (std::size_t p = 0; p < primitives.size(); ++p) {
            const tinygltf::Primitive& prim = primitives[p];
            const std::string at = where + ".primitives[" + std::to_string(p) + "]";
            const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
            if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
                mode != TINYGLTF_MODE_TRIANGLE_FAN) {
                mSoup.warnings.push_back(at + ": points and lines are not drawn");
                continue;
            }
            if (prim.extensions.count("KHR_draco_mesh_compression"))
                return badInput(mName, at, "Draco compression is not read");
            const auto position = prim.attributes.find("POSITION");
            if (position == prim.attributes.end())
                return badInput(mName, at, "has no POSITION attribute");
            auto pos = accessor(position->second, at + " POSITION");
            if (!pos) return pos.error();
            if (pos->components != 3) return badInput(mName, at, "POSITION is not a VEC3");
            std::optional<View> normals, uvs;
            if (auto it = prim.attributes.find("NORMAL"); it != prim.attributes.end()) {
                auto v = accessor(it->second, at + " NORMAL");
                if (!v) return v.error();
                if (v->components != 3 || v->count != pos->count)
                    return badInput(mName, at, "NORMAL is not one VEC3 per position");
                normals = *v;
            }
            if (auto it = prim.attributes.find("TEXCOORD_0"); it != prim.attributes.end()) {
                auto v = accessor(it->second, at + " TEXCOORD_0");
                if (!v) return v.error();
                if (v->components != 2 || v->count != pos->count)
                    return badInput(mName, at, "TEXCOORD_0 is not one VEC2 per position");
                uvs = *v;
            }
            auto mat = material(prim.material);
            if (!mat) return mat.error();

            std::vector<std::uint32_t> order;
            if (prim.indices >= 0) {
                auto idx = accessor(prim.indices, at + " indices");
                if (!idx) return idx.error();
                if (idx->components != 1 ||
                    (idx->componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                     idx->componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                     idx->componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
                    return badInput(mName, at, "indices are not unsigned integer scalars");
                idx->normalized = false;
                order.resize(idx->count);
                for (std::size_t i = 0; i < idx->count; ++i) {
                    const double k = component(*idx, i, 0);
                    if (k >= static_cast<double>(pos->count))
                        return badInput(mName, at,
                                        "index " + std::to_string(i) + " names a vertex past the " +
                                            std::to_string(pos->count) + " it has");
                    order[i] = static_cast<std::uint32_t>(k);
                }
            } else {
                order.resize(pos->count);
                for (std::size_t i = 0; i < order.size(); ++i)
                    order[i] = static_cast<std::uint32_t>(i);
            }

            const std::size_t base = mSoup.positions.size();
            if (base + pos->count > mOptions.maxElements)
                return badInput(mName, at,
                                "more than " + std::to_string(mOptions.maxElements) + " vertices");
            for (std::size_t i = 0; i < pos->count; ++i) {
                const glm::dvec4 model =
                    toModel * glm::dvec4(component(*pos, i, 0), component(*pos, i, 1),
                                         component(*pos, i, 2), 1.0);
                mSoup.positions.push_back(glm::dvec3(model));
                mSoup.normals.push_back(
                    normals ? glm::vec3(normalMatrix * glm::dvec3(component(*normals, i, 0),
                                                                  component(*normals, i, 1),
                                                                  component(*normals, i, 2)))
                            : glm::vec3(0.0f));
                mSoup.uvs.push_back(uvs ? glm::vec2(component(*uvs, i, 0), component(*uvs, i, 1))
                                        : glm::vec2(0.0f));
            }
            mAllNormals = mAllNormals && normals.has_value();

            const auto triangle = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
                if (mirrored) std::swap(b, c);
                for (std::uint32_t k : {a, b, c})
                    mSoup.triangles.push_back(static_cast<std::uint32_t>(base + k));
                mSoup.triangleMaterial.push_back(*mat);
            };
            if (mode == TINYGLTF_MODE_TRIANGLES) {
                for (std::size_t i = 0; i + 2 < order.size(); i += 3)
                    triangle(order[i], order[i + 1], order[i + 2]);
            } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
                for (std::size_t i = 0; i + 2 < order.size(); ++i)
                    if (i % 2 == 0)
                        triangle(order[i], order[i + 1], order[i + 2]);
                    else
                        triangle(order[i + 1], order[i], order[i + 2]);
            } else {
                for (std::size_t i = 1; i + 1 < order.size(); ++i)
                    triangle(order[0], order[i], order[i + 1]);
            }
        }
        return Ok{};
    }

    const tinygltf::Model& mGltf;
    const std::string& mName;
    const LoadOptions& mOptions;
    Soup mSoup;
    std::map<int, std::uint32_t> mMaterials;
    std::map<int, int> mTextures;
    int mDefaultMaterial = -1;
    bool mAllNormals = true;
};

}  // namespace

Result<Soup> readGltf(std::span<const std::uint8_t> bytes, bool json, const std::string& name,
                      const std::filesystem::path& baseDir, const LoadOptions& options) {
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(loadImage, nullptr);
    tinygltf::Model gltf;
    std::string err, warn;
    const std::string dir = baseDir.string();
    const bool ok = json
                        ? loader.LoadASCIIFromString(&gltf, &err, &warn,
                                                     reinterpret_cast<const char*>(bytes.data()),
                                                     static_cast<unsigned int>(bytes.size()), dir)
                        : loader.LoadBinaryFromMemory(&gltf, &err, &warn, bytes.data(),
                                                      static_cast<unsigned int>(bytes.size()), dir);
    if (!ok) {
        while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
        for (char& c : err)
            if (c == '\n') c = ';';
        return badInput(name, "", err.empty() ? "not a glTF 2.0 file" : err);
    }
    auto soup = Reader(gltf, name, options).read();
    if (!soup) return soup.error();
    // tinygltf's warnings (an image it could not find) are said again, per material, by the
    // textures' own.
    return soup;
}

}  // namespace pcvr::mesh::detail
