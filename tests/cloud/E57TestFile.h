#pragma once
// Writes small E57 files for the reader tests, from the standard's description and independent
// of the reader's code: bit packing, packets, sections, pages and their CRC-32C are done here
// again, plainly (a bitwise CRC, one value at a time).

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace pcvr::test::e57 {

/** One prototype field and its values (one per record, as the numbers they stand for). */
struct Field {
    std::string name;
    std::string type = "Float";  ///< Float, Integer or ScaledInteger
    bool single = false;         ///< Float: precision="single"
    std::int64_t minimum = 0;    ///< Integer kinds
    std::int64_t maximum = 0;
    bool declareRange = true;  ///< write minimum/maximum (else the int64 range applies)
    double scale = 1.0;        ///< ScaledInteger
    double offset = 0.0;
    std::vector<double> values;

    unsigned bits() const {
        if (type == "Float") return single ? 32 : 64;
        const auto range =
            static_cast<std::uint64_t>(maximum) - static_cast<std::uint64_t>(minimum);
        unsigned b = 0;
        while (b < 64 && (range >> b) != 0) ++b;
        return b;
    }
};

struct Scan {
    std::string name;
    std::string extraXml;  ///< pose, limits, bounds... written inside the data3D entry
    std::vector<Field> fields;
    std::size_t records = 0;
    int packets = 1;                    ///< data packets the bytestreams are split over
    bool leadingEmptyAndIndex = false;  ///< an empty and an index packet before the data
    std::string fileOffsetText;         ///< replaces the fileOffset attribute's value if set
    std::string prototypeXml;           ///< written into the prototype after the fields
};

/** Bitwise CRC-32C (reflected polynomial 0x82F63B78). */
inline std::uint32_t crc32c(const unsigned char* p, std::size_t n) {
    std::uint32_t c = ~0u;
    for (std::size_t i = 0; i < n; ++i) {
        c ^= p[i];
        for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
    }
    return ~c;
}

/** Rewrites the checksum of every 1024-byte page of an E57 file (after a patch). */
inline void rechecksum(std::string& file) {
    for (std::size_t at = 0; at + 1024 <= file.size(); at += 1024) {
        auto* page = reinterpret_cast<unsigned char*>(file.data() + at);
        const std::uint32_t c = crc32c(page, 1020);
        page[1020] = static_cast<unsigned char>(c >> 24);
        page[1021] = static_cast<unsigned char>(c >> 16);
        page[1022] = static_cast<unsigned char>(c >> 8);
        page[1023] = static_cast<unsigned char>(c);
    }
}

inline std::uint64_t physicalOf(std::uint64_t logical) {
    return logical / 1020 * 1024 + logical % 1020;
}

template <typename T>
void put(std::string& s, std::size_t at, T v) {
    std::memcpy(s.data() + at, &v, sizeof v);
}
template <typename T>
void append(std::string& s, T v) {
    s.append(reinterpret_cast<const char*>(&v), sizeof v);
}

/** The bytestream of one field: values packed least significant bit first. */
inline std::string packStream(const Field& f) {
    std::string out;
    const unsigned bits = f.bits();
    std::uint64_t acc = 0;
    unsigned have = 0;
    auto pushBits = [&](std::uint64_t v, unsigned n) {
        for (unsigned i = 0; i < n; ++i) {
            acc |= ((v >> i) & 1u) << have;
            if (++have == 8) {
                out.push_back(static_cast<char>(acc));
                acc = 0;
                have = 0;
            }
        }
    };
    for (double v : f.values) {
        if (f.type == "Float") {
            if (f.single)
                append(out, static_cast<float>(v));
            else
                append(out, v);
            continue;
        }
        const auto raw = f.type == "Integer" ? static_cast<std::int64_t>(v)
                                             : std::llround((v - f.offset) / f.scale);
        pushBits(static_cast<std::uint64_t>(raw) - static_cast<std::uint64_t>(f.minimum), bits);
    }
    if (have > 0) out.push_back(static_cast<char>(acc));
    return out;
}

inline std::string fieldXml(const Field& f) {
    std::string x = "<" + f.name + " type=\"" + f.type + "\"";
    if (f.type == "Float") {
        x += f.single ? " precision=\"single\"" : " precision=\"double\"";
    } else if (f.declareRange) {
        x += " minimum=\"" + std::to_string(f.minimum) + "\" maximum=\"" +
             std::to_string(f.maximum) + "\"";
    }
    if (f.type == "ScaledInteger") {
        char b[80];
        std::snprintf(b, sizeof b, " scale=\"%.17g\" offset=\"%.17g\"", f.scale, f.offset);
        x += b;
    }
    return x + "/>";
}

/** A whole E57 file (1024-byte pages) holding scans; rootXml goes into e57Root. */
inline std::string writeFile(const std::vector<Scan>& scans, const std::string& rootXml = "") {
    std::string logical(48, '\0');
    std::vector<std::uint64_t> sectionAt;
    for (const Scan& s : scans) {
        while (logical.size() % 4) logical.push_back('\0');
        const std::size_t start = logical.size();
        sectionAt.push_back(start);
        logical.append(32, '\0');
        if (s.leadingEmptyAndIndex) {
            std::string empty(8, '\0');
            empty[0] = 2;
            put<std::uint16_t>(empty, 2, 7);
            logical += empty;
            std::string index(32, '\0');  // an index packet with one entry
            index[0] = 0;
            put<std::uint16_t>(index, 2, 31);
            put<std::uint16_t>(index, 4, 1);
            logical += index;
        }
        const std::size_t dataAt = logical.size();
        std::vector<std::string> streams;
        for (const Field& f : s.fields) streams.push_back(packStream(f));
        for (int p = 0; p < s.packets; ++p) {
            std::string packet(6, '\0');
            packet[0] = 1;
            put<std::uint16_t>(packet, 4, static_cast<std::uint16_t>(streams.size()));
            std::string body;
            for (const std::string& st : streams) {
                const std::size_t a = st.size() * p / s.packets;
                const std::size_t b = st.size() * (p + 1) / s.packets;
                append(packet, static_cast<std::uint16_t>(b - a));
                body += st.substr(a, b - a);
            }
            packet += body;
            while (packet.size() % 4) packet.push_back('\0');
            put<std::uint16_t>(packet, 2, static_cast<std::uint16_t>(packet.size() - 1));
            logical += packet;
        }
        logical[start] = 1;
        put<std::uint64_t>(logical, start + 8, logical.size() - start);
        put<std::uint64_t>(logical, start + 16, physicalOf(dataAt));
    }
    std::string xml =
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
        "<e57Root type=\"Structure\" xmlns=\"http://www.astm.org/COMMIT/E57/2010-e57-v1.0\">\n"
        "<formatName type=\"String\"><![CDATA[ASTM E57 3D Imaging Data File]]></formatName>\n"
        "<versionMajor type=\"Integer\">1</versionMajor>\n<versionMinor type=\"Integer\"/>\n" +
        rootXml + "\n<data3D type=\"Vector\" allowHeterogeneousChildren=\"1\">\n";
    for (std::size_t i = 0; i < scans.size(); ++i) {
        const Scan& s = scans[i];
        const std::string offset =
            s.fileOffsetText.empty() ? std::to_string(physicalOf(sectionAt[i])) : s.fileOffsetText;
        xml += "<vectorChild type=\"Structure\">\n<name type=\"String\"><![CDATA[" + s.name +
               "]]></name>\n" + s.extraXml + "\n<points type=\"CompressedVector\" fileOffset=\"" +
               offset + "\" recordCount=\"" + std::to_string(s.records) +
               "\">\n<prototype type=\"Structure\">\n";
        for (const Field& f : s.fields) xml += fieldXml(f) + "\n";
        xml += s.prototypeXml;
        xml +=
            "</prototype>\n<codecs type=\"Vector\" allowHeterogeneousChildren=\"1\"/>\n"
            "</points>\n</vectorChild>\n";
    }
    xml += "</data3D>\n</e57Root>\n";
    const std::size_t xmlAt = logical.size();
    logical += xml;
    while (logical.size() % 1020) logical.push_back('\0');
    const std::size_t pages = logical.size() / 1020;

    std::memcpy(logical.data(), "ASTM-E57", 8);
    put<std::uint32_t>(logical, 8, 1);
    put<std::uint32_t>(logical, 12, 0);
    put<std::uint64_t>(logical, 16, pages * 1024);
    put<std::uint64_t>(logical, 24, physicalOf(xmlAt));
    put<std::uint64_t>(logical, 32, xml.size());
    put<std::uint64_t>(logical, 40, 1024);
    std::string file;
    for (std::size_t p = 0; p < pages; ++p) file += logical.substr(p * 1020, 1020) + "----";
    rechecksum(file);
    return file;
}

}  // namespace pcvr::test::e57
