// An EPT dataset (Entwine Point Tile) as a LOD source: ept.json's cube, schema and data type,
// the octree of its JSON hierarchy pages turned into the store's node table (detail/Octree.h,
// as COPC's), and each node one tile file (LAZ or binary records) read whole and checked when
// the selector first wants it.

#include "cloud/io/Reader.h"
#include "cloud/io/ValueRanges.h"
#include "cloud/source/Sources.h"
#include "cloud/source/detail/Octree.h"
#include "geo/Crs.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <set>
#include <string_view>

namespace pcvr::cloud {
namespace {

using nlohmann::json;

/** One dimension of a binary tile's records, in schema order. */
struct Dimension {
    std::string name;
    char type = 'u';  ///< 's' signed, 'u' unsigned, 'f' floating
    int size = 0;     ///< bytes: 1, 2, 4 or 8 (floating: 4 or 8)
    double scale = 1.0, offset = 0.0;
    std::size_t at = 0;  ///< byte offset in the record
};

/** The dimension's value in the record at p (little-endian), scale and offset applied. */
double valueOf(const Dimension& d, const unsigned char* p) {
    p += d.at;
    double v = 0.0;
    if (d.type == 'f') {
        if (d.size == 4) {
            float f;
            std::memcpy(&f, p, 4);
            v = f;
        } else {
            std::memcpy(&v, p, 8);
        }
    } else {
        std::uint64_t u = 0;
        std::memcpy(&u, p, static_cast<std::size_t>(d.size));
        if (d.type == 's' && d.size < 8 && (u >> (8 * d.size - 1)) & 1u)
            u |= ~std::uint64_t{0} << (8 * d.size);  // sign-extend
        v = d.type == 's' ? static_cast<double>(static_cast<std::int64_t>(u))
                          : static_cast<double>(u);
    }
    return v * d.scale + d.offset;
}

/** "D-X-Y-Z" as an entry key; false unless it is four non-negative integers. */
bool parseKey(const std::string& text, CopcEntry& e) {
    std::int32_t v[4];
    const char* p = text.data();
    const char* end = text.data() + text.size();
    for (int i = 0; i < 4; ++i) {
        auto [next, ec] = std::from_chars(p, end, v[i]);
        if (ec != std::errc() || v[i] < 0) return false;
        p = next;
        if (i < 3) {
            if (p == end || *p != '-') return false;
            ++p;
        }
    }
    if (p != end) return false;
    e.level = v[0];
    e.x = v[1];
    e.y = v[2];
    e.z = v[3];
    return true;
}

/** Every byte at path (a local file or a URL). */
Result<std::vector<unsigned char>> readWhole(const std::string& path, const HttpSettings& http) {
    auto bytes = openBytes(path, http);
    if (!bytes) return bytes.error();
    std::vector<unsigned char> out(static_cast<std::size_t>((*bytes)->size()));
    if (!out.empty()) PCVR_TRY((*bytes)->read(0, out.data(), out.size()));
    return out;
}

Result<json> readJson(const std::string& path, const HttpSettings& http) {
    auto bytes = readWhole(path, http);
    if (!bytes) return bytes.error();
    json j = json::parse(bytes->begin(), bytes->end(), nullptr, false);
    if (j.is_discarded()) return badInput(path, "", "not JSON");
    return j;
}

/** A number member of o, else BadInput `path: member: what`. */
Result<double> numberAt(const json& o, const char* member, const std::string& path) {
    if (!o.contains(member)) return badInput(path, member, "missing");
    if (!o[member].is_number() || !std::isfinite(o[member].get<double>()))
        return badInput(path, member, "not a finite number");
    return o[member].get<double>();
}

/** A box [xmin, ymin, zmin, xmax, ymax, zmax] member of o. */
Result<Box3d> boxAt(const json& o, const char* member, const std::string& path) {
    // A const json's operator[] of a missing member is undefined (the fuzzer found it).
    if (!o.contains(member)) return badInput(path, member, "missing");
    const json& b = o[member];
    if (!b.is_array() || b.size() != 6) return badInput(path, member, "not an array of 6 numbers");
    double v[6];
    for (std::size_t i = 0; i < 6; ++i) {
        if (!b[i].is_number() || !std::isfinite(b[i].get<double>()))
            return badInput(path, member, "not an array of 6 numbers");
        v[i] = b[i].get<double>();
    }
    const Box3d box{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
    for (int a = 0; a < 3; ++a)
        if (!(box.min[a] <= box.max[a])) return badInput(path, member, "min above max");
    return box;
}

class EptSource final : public detail::OctreeSource {
  public:
    const std::string& name() const override { return mName; }
    const char* kind() const override { return "ept"; }

    Status open(const std::string& path, const SourceOptions& options);

  private:
    Result<NodePoints> readEntry(std::uint32_t index, std::size_t entry) const override {
        const CopcEntry& e = mEntries[entry];
        const std::string tile = tilePath(e);
        const std::string where = "node " + copcKey(e);
        auto bytes = index == 0 && !mRootTile.empty()
                         ? Result<std::vector<unsigned char>>(mRootTile)
                         : readWhole(tile, mOptions.http);
        if (!bytes) return inTile(bytes.error(), e);
        auto chunk = decodeTile(std::move(bytes).value(), tile, e);
        if (!chunk) return inTile(chunk.error(), e);
        return mTable.toNode(*chunk, index, mHeader.attributes, badInput(tile, where, ""));
    }

    std::string tilePath(const CopcEntry& e) const {
        return mBase + "ept-data/" + copcKey(e) + (mLaz ? ".laz" : ".bin");
    }
    /** A damaged or missing tile as `TILE: node D-X-Y-Z: what`; a URL that never came keeps
     *  its own error (its URL and range). */
    Error inTile(const Error& err, const CopcEntry& e) const {
        if (err.kind != ErrorKind::BadInput) return err;
        return badInput(tilePath(e), "node " + copcKey(e),
                        (err.where.empty() ? "" : err.where + ": ") + err.what);
    }
    Result<PointChunk> decodeTile(std::vector<unsigned char> bytes, const std::string& tile,
                                  const CopcEntry& e) const;
    Status readHierarchy(const std::string& key, std::set<std::string>& pages,
                         std::set<std::string>& keys);
    Status readSchema(const json& schema);

    std::string mName;
    std::string mBase;  ///< the folder of ept.json, with its '/'
    SourceOptions mOptions;
    bool mLaz = false;
    std::vector<Dimension> mDims;
    std::size_t mRecord = 0;  ///< bytes of a binary record
    int mX = -1, mY = -1, mZ = -1, mR = -1, mG = -1, mB = -1, mIntensity = -1, mClass = -1;
    std::vector<CopcEntry> mEntries;
    /** The root's tile, read once at open: every selection starts with the root, and the
     *  streamer may read it again whenever it was let go. */
    std::vector<unsigned char> mRootTile;
};

Result<PointChunk> EptSource::decodeTile(std::vector<unsigned char> bytes, const std::string& tile,
                                         const CopcEntry& e) const {
    PointChunk chunk;
    if (mLaz) {
        auto reader = openLazBytes(memoryBytes(tile, std::move(bytes)));
        if (!reader) return reader.error();
        const CloudHeader& h = (*reader)->header();
        if (h.declaredPoints != e.points)
            return badInput(tile, "",
                            "the LAZ header declares " +
                                std::to_string(h.declaredPoints.value_or(0)) +
                                " points, the hierarchy " + std::to_string(e.points));
        if ((h.attributes & mHeader.attributes) != mHeader.attributes)
            return badInput(tile, "", "the tile lacks attributes the schema lists");
        chunk.reset(h.attributes);
        PointChunk part;
        for (;;) {
            auto n = (*reader)->read(part, 1u << 16);
            if (!n) return n.error();
            if (*n == 0) break;
            chunk.append(part);
        }
        if (chunk.size() != e.points)
            return badInput(tile, "",
                            "the tile holds " + std::to_string(chunk.size()) +
                                " points, the hierarchy " + std::to_string(e.points));
        return chunk;
    }
    const std::uint64_t want = std::uint64_t{e.points} * mRecord;
    if (bytes.size() != want)
        return badInput(tile, "",
                        std::to_string(bytes.size()) + " bytes, not " + std::to_string(e.points) +
                            " points of " + std::to_string(mRecord) + " bytes");
    chunk.reset(mHeader.attributes);
    const auto dim = [&](int i) -> const Dimension& { return mDims[static_cast<std::size_t>(i)]; };
    const auto colour = [](double v) {
        return static_cast<std::uint16_t>(std::clamp(std::round(v), 0.0, 65535.0));
    };
    for (std::uint32_t i = 0; i < e.points; ++i) {
        const unsigned char* r = bytes.data() + std::size_t{i} * mRecord;
        const glm::dvec3 p(valueOf(dim(mX), r), valueOf(dim(mY), r), valueOf(dim(mZ), r));
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            return badInput(tile, "", "point " + std::to_string(i) + " is not finite");
        chunk.position.push_back(p);
        if (chunk.has(kRgb))
            chunk.rgb.emplace_back(colour(valueOf(dim(mR), r)), colour(valueOf(dim(mG), r)),
                                   colour(valueOf(dim(mB), r)));
        if (chunk.has(kIntensity)) chunk.intensity.push_back(colour(valueOf(dim(mIntensity), r)));
        if (chunk.has(kClassification))
            chunk.classification.push_back(static_cast<std::uint8_t>(
                std::clamp(std::round(valueOf(dim(mClass), r)), 0.0, 255.0)));
    }
    return chunk;
}

Status EptSource::readSchema(const json& schema) {
    if (!schema.is_array() || schema.empty())
        return badInput(mName, "schema", "not an array of dimensions");
    for (std::size_t i = 0; i < schema.size(); ++i) {
        const json& d = schema[i];
        const std::string where = "schema[" + std::to_string(i) + "]";
        if (!d.is_object() || !d.contains("name") || !d["name"].is_string() ||
            !d.contains("type") || !d["type"].is_string() || !d.contains("size") ||
            !d["size"].is_number_integer())
            return badInput(mName, where, "a dimension needs a name, a type and a size");
        Dimension dim;
        dim.name = d["name"].get<std::string>();
        const std::string type = d["type"].get<std::string>();
        dim.size = d["size"].get<int>();
        dim.type = type == "signed" ? 's' : type == "unsigned" ? 'u' : type == "float" ? 'f' : 0;
        if (!dim.type)
            return badInput(mName, where, "type " + type + " is not signed, unsigned or float");
        const bool sizeOk =
            dim.type == 'f' ? (dim.size == 4 || dim.size == 8)
                            : (dim.size == 1 || dim.size == 2 || dim.size == 4 || dim.size == 8);
        if (!sizeOk)
            return badInput(mName, where,
                            "size " + std::to_string(dim.size) + " is not one of its type's");
        if (d.contains("scale")) {
            auto s = numberAt(d, "scale", mName);
            if (!s) return badInput(mName, where, "scale: " + s.error().what);
            if (*s == 0.0) return badInput(mName, where, "scale 0");
            dim.scale = *s;
        }
        if (d.contains("offset")) {
            auto o = numberAt(d, "offset", mName);
            if (!o) return badInput(mName, where, "offset: " + o.error().what);
            dim.offset = *o;
        }
        dim.at = mRecord;
        mRecord += static_cast<std::size_t>(dim.size);
        const int at = static_cast<int>(mDims.size());
        for (auto [name, slot] : {std::pair<const char*, int*>{"X", &mX},
                                  {"Y", &mY},
                                  {"Z", &mZ},
                                  {"Red", &mR},
                                  {"Green", &mG},
                                  {"Blue", &mB},
                                  {"Intensity", &mIntensity},
                                  {"Classification", &mClass}})
            if (dim.name == name) *slot = at;
        mDims.push_back(dim);
    }
    if (mX < 0 || mY < 0 || mZ < 0) return badInput(mName, "schema", "no X, Y and Z dimensions");
    std::uint32_t attributes = 0;
    if (mR >= 0 && mG >= 0 && mB >= 0) attributes |= kRgb;
    if (mIntensity >= 0) attributes |= kIntensity;
    if (mClass >= 0) attributes |= kClassification;
    mHeader.attributes = attributes;
    mHeader.colorDepth = (attributes & kRgb) ? 16 : 0;
    return Ok{};
}

Status EptSource::readHierarchy(const std::string& key, std::set<std::string>& pages,
                                std::set<std::string>& keys) {
    const std::string page = mBase + "ept-hierarchy/" + key + ".json";
    if (!pages.insert(key).second) return badInput(page, "", "the hierarchy page is named twice");
    auto j = readJson(page, mOptions.http);
    if (!j) return j.error();
    if (!j->is_object()) return badInput(page, "", "not an object of node keys and point counts");
    std::vector<std::string> subpages;
    for (auto it = j->begin(); it != j->end(); ++it) {
        CopcEntry e;
        if (!parseKey(it.key(), e)) return badInput(page, it.key(), "not a key D-X-Y-Z");
        const std::int64_t cells = std::int64_t{1} << std::min(e.level, 62);
        if (e.level > 30 || e.x >= cells || e.y >= cells || e.z >= cells)
            return badInput(page, it.key(), "key outside the octree");
        if (!it->is_number_integer() || it->get<std::int64_t>() < -1 ||
            it->get<std::int64_t>() > std::int64_t{0xFFFFFFFF})
            return badInput(page, it.key(), "the count is not -1 or a point count");
        const std::int64_t count = it->get<std::int64_t>();
        if (count == -1) {
            if (it.key() == key)
                return badInput(page, it.key(), "the page names itself as a sub-page");
            subpages.push_back(it.key());
            continue;
        }
        if (!keys.insert(it.key()).second) return badInput(page, it.key(), "listed twice");
        if (count == 0) continue;  // a node without points: the tree adds it where it has children
        e.points = static_cast<std::uint32_t>(count);
        mEntries.push_back(e);
    }
    for (const std::string& sub : subpages) PCVR_TRY(readHierarchy(sub, pages, keys));
    return Ok{};
}

Status EptSource::open(const std::string& path, const SourceOptions& options) {
    mName = path;
    mOptions = options;
    const std::size_t slash = path.find_last_of('/');
    mBase = slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
    auto j = readJson(path, options.http);
    if (!j) return j.error();
    if (!j->is_object()) return badInput(path, "", "not a JSON object");
    auto cube = boxAt(*j, "bounds", path);
    if (!cube) return cube.error();
    const glm::dvec3 size = cube->size();
    if (!(size.x > 0.0) || std::abs(size.x - size.y) > 1e-6 * size.x ||
        std::abs(size.x - size.z) > 1e-6 * size.x)
        return badInput(path, "bounds", "not a cube");
    detail::OctreeFrame frame;
    frame.center = cube->center();
    frame.halfSize = 0.5 * size.x;
    if (j->contains("boundsConforming")) {
        auto tight = boxAt(*j, "boundsConforming", path);
        if (!tight) return tight.error();
        frame.clip = *tight;
    }
    auto span = numberAt(*j, "span", path);
    if (!span) return span.error();
    if (!(*span >= 1.0)) return badInput(path, "span", "not a positive number");
    frame.rootSpacing = size.x / *span;

    const json& type = (*j)["dataType"];
    if (!type.is_string()) return badInput(path, "dataType", "missing");
    if (type == "laszip") {
        mLaz = true;
    } else if (type != "binary") {
        return badInput(path, "dataType",
                        type.get<std::string>() + " is not supported (laszip, binary)");
    }
    const json& hierarchyType = (*j)["hierarchyType"];
    if (j->contains("hierarchyType") && hierarchyType != "json")
        return badInput(path, "hierarchyType", "not json");
    PCVR_TRY(readSchema((*j)["schema"]));
    glm::dvec3 step(1e-9);
    for (int a = 0; a < 3; ++a) {
        const Dimension& d = mDims[static_cast<std::size_t>(a == 0 ? mX : a == 1 ? mY : mZ)];
        if (d.type != 'f') step[a] += std::abs(d.scale);
    }

    if (const json& srs = (*j)["srs"]; srs.is_object()) {
        std::string definition;
        if (srs.contains("wkt") && srs["wkt"].is_string()) {
            definition = srs["wkt"].get<std::string>();
        } else if (srs.contains("authority") && srs.contains("horizontal") &&
                   srs["authority"].is_string() && srs["horizontal"].is_string()) {
            definition =
                srs["authority"].get<std::string>() + ":" + srs["horizontal"].get<std::string>();
        }
        if (!definition.empty()) {
            mHeader.crs = true;
            // A CRS PROJ cannot read leaves the units unknown, as a LAS file's does.
            if (auto crs = geo::parseCrs(definition)) mHeader.units = linearUnitsOf(*crs);
        }
    }

    // z's factor is known once the srs is: the boxes and steps take it.
    const double zScale = detail::zScaleOf(options, mHeader.units, path);
    frame.zScale = zScale;
    step.z *= std::abs(zScale);
    frame.step = step;

    std::set<std::string> pages, keys;
    PCVR_TRY(readHierarchy("0-0-0-0", pages, keys));
    auto table = detail::OctreeTable::build(path, mEntries, frame, "EPT node");
    if (!table) return table.error();
    mTable = std::move(table).value();
    mTable.fill(mHeader, frame);
    detail::scaleUnits(mHeader.units, zScale);
    // The root samples the whole cloud: its ranges stand for every point's. Its tile is read
    // (and checked) here.
    if (mTable.entry.front() >= 0) {
        const CopcEntry& e = mEntries[static_cast<std::size_t>(mTable.entry.front())];
        auto tile = readWhole(tilePath(e), options.http);
        if (!tile) return inTile(tile.error(), e);
        mRootTile = std::move(tile).value();
        auto root = readNode(0);
        if (!root) return root.error();
        PointChunk sample;
        sample.reset(mHeader.attributes);
        for (std::size_t i = 0; i < root->size(); ++i) sample.position.push_back(root->position(i));
        if (sample.has(kRgb))
            for (const glm::u16vec4& c : root->rgba16) sample.rgb.emplace_back(c.r, c.g, c.b);
        sample.intensity = root->intensity;
        sample.classification = root->classification;
        RangeAccumulator ranges;
        ranges.add(sample);
        mHeader.ranges = ranges.ranges();
    }
    return Ok{};
}

}  // namespace

bool isEptPath(const std::string& path) {
    constexpr std::string_view kName = "ept.json";
    return path.size() >= kName.size() &&
           path.compare(path.size() - kName.size(), kName.size(), kName) == 0;
}

Result<std::unique_ptr<LodSource>> openEpt(const std::string& path, const SourceOptions& options) {
    auto source = std::make_unique<EptSource>();
    PCVR_TRY(source->open(path, options));
    return std::unique_ptr<LodSource>(std::move(source));
}

}  // namespace pcvr::cloud
