// pcvr info FILE [--json]: what a point cloud file holds.

#include "app/Commands.h"
#include "cloud/io/Reader.h"
#include "cloud/source/Sources.h"
#include "cloud/store/Store.h"
#include "geo/Crs.h"

#include <nlohmann/json.hpp>

#include <iomanip>
#include <iostream>
#include <sstream>

namespace pcvr::app {
namespace {

using nlohmann::json;

// Strings from files (PLY versions, ...) may hold bytes that are not UTF-8: they are written
// with U+FFFD in their place, so the output is always valid JSON.
std::string dumpJson(const json& j) {
    return j.dump(2, ' ', false, json::error_handler_t::replace);
}

json boxJson(const Box3d& b) {
    if (b.empty()) return nullptr;
    return {{"min", {b.min.x, b.min.y, b.min.z}}, {"max", {b.max.x, b.max.y, b.max.z}}};
}

json poseJson(const Pose& p) {
    const glm::dquat& q = p.orientation;
    return {{"rotation", {q.w, q.x, q.y, q.z}},
            {"translation", {p.position.x, p.position.y, p.position.z}}};
}

// Metres per unit from the CRS; a null length for angles (geographic CRSs) or unknown units.
json unitsJson(const cloud::LinearUnits& u) {
    const auto metres = [](const std::optional<double>& m) { return m ? json(*m) : json(nullptr); };
    return {{"horizontal_m", metres(u.horizontalM)},
            {"vertical_m", metres(u.verticalM)},
            {"horizontal", u.horizontalName},
            {"vertical", u.verticalName},
            {"vertical_assumed", u.verticalAssumed},
            {"geographic", u.geographic},
            {"geocentric", u.geocentric},
            {"z_scaled", u.zScaled}};
}

// The CRS as PROJ read it; null without one (or one PROJ could not read: "crs" is then true).
json crsInfoJson(const std::optional<geo::Crs>& crs) {
    if (!crs) return nullptr;
    const auto unit = [](const geo::Unit& u) {
        return json{{"name", u.name.empty() ? json(nullptr) : json(u.name)},
                    {"to_si", u.toSi > 0.0 ? json(u.toSi) : json(nullptr)}};
    };
    const auto code = [](const std::optional<int>& c) { return c ? json(*c) : json(nullptr); };
    return {{"name", crs->name},
            {"epsg", code(crs->epsg)},
            {"kind", geo::kindName(crs->kind)},
            {"compound", crs->compound},
            {"vertical_name", crs->verticalName.empty() ? json(nullptr) : json(crs->verticalName)},
            {"vertical_epsg", code(crs->verticalEpsg)},
            {"horizontal_unit", unit(crs->horizontal)},
            {"vertical_unit", unit(crs->vertical)},
            {"vertical_assumed", crs->verticalAssumed},
            {"ellipsoid", crs->ellipsoid
                              ? json{{"semi_major_m", crs->ellipsoid->semiMajorM},
                                     {"inverse_flattening", crs->ellipsoid->inverseFlattening}}
                              : json(nullptr)}};
}

// The ranges colours are mapped through (cloud/io/ValueRanges.h): null for what the cloud
// lacks; a store written before ranges were kept has none at all (colours then use its root's).
json rangesJson(const std::optional<cloud::ValueRanges>& r) {
    if (!r) return nullptr;
    const auto range = [](const auto& v) { return v ? json{v->lo, v->hi} : json(nullptr); };
    return {{"intensity", range(r->intensity)},
            {"rgb_white", r->rgbWhite ? json(*r->rgbWhite) : json(nullptr)},
            {"z", range(r->z)},
            {"percentiles", {cloud::kLowPercentile, cloud::kHighPercentile}}};
}

std::string rangesText(const cloud::ValueRanges& r) {
    std::ostringstream s;
    s << std::setprecision(10);
    const char* sep = "";
    if (r.intensity) s << "intensity " << r.intensity->lo << ".." << r.intensity->hi, sep = ", ";
    if (r.rgbWhite) s << sep << "colour white " << *r.rgbWhite, sep = ", ";
    if (r.z) s << sep << "z " << r.z->lo << ".." << r.z->hi;
    s << " (percentiles " << cloud::kLowPercentile << " to " << cloud::kHighPercentile << ")";
    return s.str();
}

// Scans of a file that holds several (E57): [] for the other formats.
json scansJson(const std::vector<cloud::ScanHeader>& scans) {
    json out = json::array();
    for (const cloud::ScanHeader& s : scans)
        out.push_back({{"name", s.name},
                       {"declared_points", s.declaredPoints},
                       {"coordinates", s.spherical ? "spherical" : "cartesian"},
                       {"pose", poseJson(s.pose)},
                       {"fields", s.fields}});
    return out;
}

// How a LAZ file is compressed; null for the other formats.
json lazJson(const std::optional<cloud::LazInfo>& laz) {
    if (!laz) return nullptr;
    return {{"compressor", laz->compressor},
            {"laszip_version", laz->laszipVersion},
            {"chunk_size", laz->chunkSize ? json(laz->chunkSize) : json(nullptr)},
            {"chunks", laz->chunks},
            {"items", laz->items}};
}

// A COPC file's info VLR and hierarchy summary; null for files that are not COPC.
json copcJson(const std::optional<cloud::CopcInfo>& c) {
    if (!c) return nullptr;
    const json root = {{"offset", c->rootHierarchyOffset}, {"size", c->rootHierarchySize}};
    return {{"center", {c->center.x, c->center.y, c->center.z}},
            {"half_size", c->halfSize},
            {"spacing", c->spacing},
            {"root_hierarchy", root},
            {"gps_time", {c->gpsTimeMin, c->gpsTimeMax}},
            {"hierarchy_pages", c->hierarchyPages},
            {"nodes", c->nodes},
            {"node_points", c->nodePoints},
            {"max_level", c->maxLevel}};
}

json infoJson(const cloud::CloudInfo& info) {
    const cloud::CloudHeader& h = info.header;
    json j;
    j["format"] = h.format;
    j["version"] = h.version;
    j["point_format"] = h.pointFormat >= 0 ? json(h.pointFormat) : json(nullptr);
    j["points"] = info.points;
    j["declared_points"] = h.declaredPoints ? json(*h.declaredPoints) : json(nullptr);
    j["bounds"] = boxJson(info.bounds);
    j["header_bounds"] = h.headerBounds ? boxJson(*h.headerBounds) : json(nullptr);
    j["points_outside_header"] = info.pointsOutsideHeader;
    j["attributes"] = cloud::attributeNames(h.attributes);
    j["color_depth"] = info.colorDepth;
    j["crs"] = h.crs;
    j["crs_name"] = h.crsName.empty() ? json(nullptr) : json(h.crsName);
    j["crs_info"] = crsInfoJson(h.crsInfo);
    j["units"] = h.units ? unitsJson(*h.units) : json(nullptr);
    j["invalid_points"] = info.invalidPoints;
    j["ranges"] = rangesJson(info.ranges);
    j["scans"] = scansJson(h.scans);
    j["laz"] = lazJson(h.laz);
    j["copc"] = copcJson(h.copc);
    return j;
}

std::string vec(const glm::dvec3& v) {
    std::ostringstream s;
    s << std::setprecision(17) << v.x << ", " << v.y << ", " << v.z;
    return s.str();
}

std::string vec4(double w, double x, double y, double z) {
    std::ostringstream s;
    s << std::setprecision(17) << w << ", " << x << ", " << y << ", " << z;
    return s.str();
}

std::string unitText(const std::string& name, const std::optional<double>& metres) {
    std::ostringstream s;
    s << (name.empty() ? "unknown" : name);
    if (metres) s << " (" << std::setprecision(17) << *metres << " m)";
    return s.str();
}

// A store built with z moved into the horizontal unit says by how much.
std::string zScaledText(double zScaled) {
    if (zScaled == 1.0) return "";
    std::ostringstream s;
    s << "; z scaled by " << std::setprecision(17) << zScaled << " from its CRS's vertical unit";
    return s.str();
}

std::string unitsText(const cloud::LinearUnits& u) {
    return "horizontal " + unitText(u.horizontalName, u.horizontalM) +
           (u.geographic ? ", geographic" : "") + (u.geocentric ? ", geocentric" : "") +
           "; vertical " + unitText(u.verticalName, u.verticalM) +
           (u.verticalAssumed ? ", assumed" : "") + zScaledText(u.zScaled);
}

void printText(const std::string& file, const cloud::CloudInfo& info) {
    const cloud::CloudHeader& h = info.header;
    std::cout << file << "\n";
    std::cout << "  format:        " << h.format << (h.version.empty() ? "" : " " + h.version);
    if (h.pointFormat >= 0) std::cout << ", point format " << h.pointFormat;
    std::cout << "\n  points:        " << info.points;
    if (h.declaredPoints && *h.declaredPoints != info.points)
        std::cout << " (header says " << *h.declaredPoints << ")";
    std::cout << "\n";
    if (!info.bounds.empty()) {
        std::cout << "  bounds min:    " << vec(info.bounds.min) << "\n";
        std::cout << "  bounds max:    " << vec(info.bounds.max) << "\n";
    }
    if (h.headerBounds) {
        std::cout << "  header min:    " << vec(h.headerBounds->min) << "\n";
        std::cout << "  header max:    " << vec(h.headerBounds->max) << "\n";
        if (info.pointsOutsideHeader)
            std::cout << "  warning:       " << info.pointsOutsideHeader
                      << " points lie outside the header's bounding box\n";
    }
    std::cout << "  attributes:   ";
    for (const std::string& a : cloud::attributeNames(h.attributes)) std::cout << " " << a;
    std::cout << "\n  colour depth:  " << info.colorDepth << "\n";
    std::cout << "  CRS:           " << (h.crs ? "present" : "none")
              << (h.crsName.empty() ? "" : " (" + h.crsName + ")") << "\n";
    if (h.crsInfo) {
        const geo::Crs& c = *h.crsInfo;
        std::cout << "  CRS kind:      " << geo::kindName(c.kind)
                  << (c.compound ? ", compound" : "");
        if (c.epsg) std::cout << ", EPSG:" << *c.epsg;
        if (c.verticalEpsg) std::cout << " + EPSG:" << *c.verticalEpsg;
        if (!c.verticalName.empty()) std::cout << ", heights " << c.verticalName;
        std::cout << "\n";
    }
    if (h.units) std::cout << "  units:         " << unitsText(*h.units) << "\n";
    if (info.points) std::cout << "  ranges:        " << rangesText(info.ranges) << "\n";
    if (info.invalidPoints)
        std::cout << "  invalid:       " << info.invalidPoints
                  << " points the file marks invalid, left out\n";
    if (!h.scans.empty()) std::cout << "  scans:         " << h.scans.size() << "\n";
    for (std::size_t i = 0; i < h.scans.size(); ++i) {
        const cloud::ScanHeader& s = h.scans[i];
        const glm::dquat& q = s.pose.orientation;
        std::cout << "    " << i << (s.name.empty() ? "" : " " + s.name) << ": " << s.declaredPoints
                  << " records, " << (s.spherical ? "spherical" : "cartesian")
                  << ", pose translation " << vec(s.pose.position) << ", rotation (w, x, y, z) "
                  << vec4(q.w, q.x, q.y, q.z) << "\n";
    }
    if (h.laz) {
        std::cout << "  LAZ:           " << h.laz->compressor << ", " << h.laz->chunks << " chunks";
        if (h.laz->chunkSize)
            std::cout << " of " << h.laz->chunkSize << " points";
        else
            std::cout << " of variable size";
        std::cout << ", LASzip " << h.laz->laszipVersion << ", items";
        for (const std::string& item : h.laz->items) std::cout << " " << item;
        std::cout << "\n";
    }
    if (h.copc) {
        const cloud::CopcInfo& c = *h.copc;
        std::cout << "  COPC:          root cube centre " << vec(c.center) << ", half size "
                  << c.halfSize << ", spacing " << c.spacing << "\n";
        std::cout << "  hierarchy:     " << c.hierarchyPages << " pages, " << c.nodes
                  << " nodes holding " << c.nodePoints << " points, levels 0-" << c.maxLevel
                  << "\n";
    }
}

// A LOD source is described with the same keys as a point cloud file, plus its tree.
json sourceJson(const cloud::LodSource& source) {
    const cloud::StoreHeader& h = source.header();
    json j;
    j["format"] = source.kind();
    j["version"] = std::to_string(h.version);
    j["point_format"] = nullptr;
    j["points"] = h.points;
    j["declared_points"] = h.points;
    j["bounds"] = boxJson(h.bounds);
    j["header_bounds"] = boxJson(h.bounds);
    j["points_outside_header"] = 0;
    j["attributes"] = cloud::attributeNames(h.attributes);
    j["color_depth"] = h.colorDepth;
    j["crs"] = h.crs;
    j["crs_info"] = nullptr;  // a store keeps its inputs' units, not their CRS
    j["units"] = h.units ? unitsJson(*h.units) : json(nullptr);
    j["ranges"] = rangesJson(h.ranges);
    j["nodes"] = h.nodeCount;
    j["node_points"] = h.nodePoints;
    j["depth"] = h.depth;
    // Layered stores (docs/layers.md): each layer's subtree, its points and nodes.
    if (h.layers.empty()) {
        j["layers"] = nullptr;
    } else {
        json layers = json::array();
        for (const cloud::StoreLayer& l : h.layers)
            layers.push_back({{"name", l.name},
                              {"select", json::parse(l.rule, nullptr, false)},
                              {"points", l.points},
                              {"nodes", l.nodes},
                              {"root", l.points ? json(l.root) : json(nullptr)}});
        j["layers"] = layers;
    }
    // Subset builds (tiles) and stores merged from them (docs/store.md).
    const bool tiled = h.subset.count > 0 || h.merged;
    j["tile"] =
        h.subset.count ? json{{"index", h.subset.index}, {"count", h.subset.count}} : json(nullptr);
    j["merged_tiles"] = h.merged ? json(h.mergedTiles) : json(nullptr);
    j["tiling"] = tiled ? json{{"grid", {h.tiling.gridX, h.tiling.gridY}},
                               {"min", {h.tiling.minX, h.tiling.minY}},
                               {"max", {h.tiling.maxX, h.tiling.maxY}},
                               {"input_points", h.inputPoints}}
                        : json(nullptr);
    return j;
}

// A store file: every node is read and its checksum verified, as a file's points are all read.
Result<nlohmann::json> storeJson(const std::string& file) {
    auto store = cloud::Store::open(file);
    if (!store) return store.error();
    for (std::uint32_t i = 0; i < (*store)->nodes().size(); ++i) {
        auto node = (*store)->readNode(i);
        if (!node) return node.error();
    }
    return sourceJson(**store);
}

// A local EPT dataset: every node's tile is read and checked, as a file's points are all read.
Result<nlohmann::json> eptJson(const std::string& file) {
    auto source = cloud::openEpt(file);
    if (!source) return source.error();
    for (std::uint32_t i = 0; i < (*source)->nodes().size(); ++i) {
        auto node = (*source)->readNode(i);
        if (!node) return node.error();
    }
    return sourceJson(**source);
}

// A URL (a store, a COPC file or an EPT dataset over HTTP): what its header and tree say, and what
// reading them fetched; its nodes are not all read (that would fetch the whole file).
Result<nlohmann::json> urlJson(const std::string& url, const cloud::HttpSettings& http) {
    cloud::SourceOptions options;
    options.http = http;
    auto source = cloud::openSource(url, options);
    if (!source) return source.error();
    json j = sourceJson(**source);
    j["url"] = url;
    // An EPT dataset is many files, their sizes unknown until fetched.
    j["bytes"] = (*source)->header().fileSize ? json((*source)->header().fileSize) : json();
    const cloud::HttpStats stats = cloud::httpStats();
    j["http"] = {{"requests", stats.requests},
                 {"bytes_fetched", stats.bytesFetched},
                 {"retries", stats.retries},
                 {"cache_hits", stats.cacheHits}};
    return j;
}

void printStoreText(const std::string& file, const json& j) {
    std::cout << file << "\n";
    std::cout << "  format:        " << j["format"].get<std::string>();
    if (j["format"] == "pcvr-store") std::cout << " " << j["version"].get<std::string>();
    std::cout << "\n";
    if (j.contains("url"))
        std::cout << "  fetched:       " << j["http"]["bytes_fetched"]
                  << (j["bytes"].is_null() ? std::string() : " of " + j["bytes"].dump())
                  << " bytes in " << j["http"]["requests"] << " requests\n";
    std::cout << "  points:        " << j["points"] << "\n";
    const auto& b = j["bounds"];
    std::cout << "  bounds min:    " << vec({b["min"][0], b["min"][1], b["min"][2]}) << "\n";
    std::cout << "  bounds max:    " << vec({b["max"][0], b["max"][1], b["max"][2]}) << "\n";
    std::cout << "  attributes:   ";
    for (const auto& a : j["attributes"]) std::cout << " " << a.get<std::string>();
    std::cout << "\n  colour depth:  " << j["color_depth"] << "\n";
    std::cout << "  CRS:           " << (j["crs"].get<bool>() ? "present" : "none") << "\n";
    if (!j["units"].is_null()) {
        const json& u = j["units"];
        const auto metres = [](const json& m) {
            return m.is_null() ? std::optional<double>() : std::optional<double>(m.get<double>());
        };
        cloud::LinearUnits lu;
        lu.horizontalM = metres(u["horizontal_m"]);
        lu.verticalM = metres(u["vertical_m"]);
        lu.horizontalName = u["horizontal"].get<std::string>();
        lu.verticalName = u["vertical"].get<std::string>();
        lu.geographic = u["geographic"].get<bool>();
        lu.geocentric = u["geocentric"].get<bool>();
        lu.zScaled = u["z_scaled"].get<double>();
        lu.verticalAssumed = u["vertical_assumed"].get<bool>();
        std::cout << "  units:         " << unitsText(lu) << "\n";
    }
    if (!j["ranges"].is_null()) {
        const json& r = j["ranges"];
        cloud::ValueRanges vr;
        if (!r["intensity"].is_null())
            vr.intensity = cloud::ValueRange<std::uint16_t>{r["intensity"][0], r["intensity"][1]};
        if (!r["rgb_white"].is_null()) vr.rgbWhite = r["rgb_white"].get<std::uint16_t>();
        if (!r["z"].is_null()) vr.z = cloud::ValueRange<double>{r["z"][0], r["z"][1]};
        std::cout << "  ranges:        " << rangesText(vr) << "\n";
    }
    std::cout << "  nodes:         " << j["nodes"] << " of " << j["node_points"]
              << " points, depth " << j["depth"] << "\n";
    if (j.contains("layers") && j["layers"].is_array())
        for (const json& l : j["layers"])
            std::cout << "  layer:         " << l["name"].get<std::string>() << " "
                      << l["select"].dump() << ": " << l["points"] << " points in " << l["nodes"]
                      << " nodes\n";
    if (!j["tile"].is_null())
        std::cout << "  tile:          " << j["tile"]["index"] << " of " << j["tile"]["count"]
                  << " (of " << j["tiling"]["input_points"] << " input points)\n";
    if (!j["merged_tiles"].is_null())
        std::cout << "  merged from:   " << j["merged_tiles"] << " tiles\n";
}

}  // namespace

void addInfoCommand(CLI::App& app, int& exitCode) {
    auto* cmd = app.add_subcommand("info", "what a point cloud file holds");
    auto file = std::make_shared<std::string>();
    auto asJson = std::make_shared<bool>(false);
    cmd->add_option("FILE", *file,
                    "point cloud file (LAS, LAZ, COPC, PLY, E57, PTS, PTX, XYZ/CSV), LOD store, "
                    "EPT dataset (its ept.json), or the http(s) URL of a store, a COPC file or "
                    "an EPT dataset")
        ->required();
    cmd->add_flag("--json", *asJson, "print a JSON object (a stable interface for scripts)");
    auto httpOptions = std::make_shared<HttpOptions>();
    addHttpOptions(*cmd, *httpOptions);
    cmd->callback([&exitCode, file, asJson, httpOptions] {
        // A store or a URL: the keys of a file and the source's tree.
        const bool url = cloud::isUrl(*file);
        const bool ept = cloud::isEptPath(*file);
        if (url || ept || cloud::isStoreFile(*file)) {
            const auto describe = [&]() -> Result<json> {
                if (!url) return ept ? eptJson(*file) : storeJson(*file);
                auto http = httpSettings(*httpOptions);
                if (!http) return http.error();
                return urlJson(*file, *http);
            };
            const Result<json> j = describe();
            if (!j) {
                exitCode = reportError(j.error());
                return;
            }
            if (*asJson)
                std::cout << dumpJson(*j) << "\n";
            else
                printStoreText(*file, *j);
            exitCode = 0;
            return;
        }
        auto info = cloud::scanCloud(*file);
        if (!info) {
            exitCode = reportError(info.error());
            return;
        }
        if (*asJson)
            std::cout << dumpJson(infoJson(*info)) << "\n";
        else
            printText(*file, *info);
        exitCode = 0;
    });
}

}  // namespace pcvr::app
