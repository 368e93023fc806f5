// pcvr serve's HTTP answers on 127.0.0.1 at a port the OS chooses: the page, the scene, panoramas
// of the asked size where the markers say, the cache, 400s naming the parameter, 404 and 503.

#include "cloud/io/Reader.h"
#include "geo/Crs.h"
#include "geo/LocalFrame.h"
#include "serve/Http.h"
#include "serve/Server.h"
#include "tests/serve/Markers.h"
#include "tests/support/TestData.h"

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <latch>
#include <thread>

namespace pcvr::serve {
namespace {

using Params = std::multimap<std::string, std::string>;

std::string whereOf(const Params& params, int maxWidth = 4096) {
    auto q = parsePanoramaQuery(params, maxWidth);
    EXPECT_FALSE(q.ok());
    if (q.ok()) return {};
    EXPECT_EQ(q.error().kind, ErrorKind::BadInput);
    return q.error().where;
}

TEST(PanoramaQuery, ParsesEveryKeyAndNamesWhatIsWrong) {
    auto q = parsePanoramaQuery({{"x", "1.5"},
                                 {"y", "-2"},
                                 {"z", "3e2"},
                                 {"heading", "45"},
                                 {"width", "512"},
                                 {"stereo", "true"},
                                 {"strips", "16"},
                                 {"ipd", "0.07"},
                                 {"format", "jpeg"},
                                 {"style", "fill+edl"}},
                                4096);
    ASSERT_TRUE(q.ok()) << q.error().message();
    EXPECT_TRUE(q->centreGiven);
    EXPECT_EQ(q->request.centreWorld, glm::dvec3(1.5, -2.0, 300.0));
    EXPECT_EQ(q->request.headingDeg, 45.0);
    EXPECT_EQ(q->request.width, 512);
    EXPECT_TRUE(q->request.stereo);
    EXPECT_EQ(q->request.strips, 16);
    EXPECT_EQ(q->request.ipdM, 0.07);
    EXPECT_TRUE(q->jpeg);
    EXPECT_EQ(q->request.style, "fill+edl");
    auto empty = parsePanoramaQuery({}, 4096);
    ASSERT_TRUE(empty.ok());
    EXPECT_FALSE(empty->centreGiven);

    EXPECT_EQ(whereOf({{"x", "1"}, {"y", "2"}}), "x");
    EXPECT_EQ(whereOf({{"x", "1"}, {"y", "2"}, {"z", "abc"}}), "z");
    EXPECT_EQ(whereOf({{"width", "12.5"}}), "width");
    EXPECT_EQ(whereOf({{"width", "2048"}}, 1024), "width");
    // A scene's named style is a style; another name is not.
    EXPECT_TRUE(parsePanoramaQuery({{"style", "heights"}}, 4096, {"heights"}).ok());
    auto unknown = parsePanoramaQuery({{"style", "height"}}, 4096, {"heights"});
    ASSERT_FALSE(unknown.ok());
    EXPECT_EQ(unknown.error().where, "style");
    EXPECT_NE(unknown.error().what.find("a style of the scene (heights)"), std::string::npos)
        << unknown.error().what;
    EXPECT_EQ(whereOf({{"width", "1000"}, {"stereo", "1"}, {"strips", "7"}}), "strips");
    EXPECT_EQ(whereOf({{"stereo", "yes"}}), "stereo");
    EXPECT_EQ(whereOf({{"format", "gif"}}), "format");
    EXPECT_EQ(whereOf({{"colour", "red"}}), "colour");
    EXPECT_EQ(whereOf({{"width", "64"}, {"width", "128"}}), "width");
    EXPECT_EQ(whereOf({{"heading", "nan"}}), "heading");
}

TEST(PanoramaCache, DropsTheLeastRecentlyUsedBeyondItsBudget) {
    PanoramaCache cache(100);
    auto bytes = [](std::size_t n) { return std::make_shared<std::vector<std::uint8_t>>(n, 7); };
    cache.put("a", bytes(40));
    cache.put("b", bytes(40));
    ASSERT_TRUE(cache.find("a"));  // a is now the most recent
    cache.put("c", bytes(40));     // b goes
    EXPECT_TRUE(cache.find("a"));
    EXPECT_FALSE(cache.find("b"));
    EXPECT_TRUE(cache.find("c"));
    EXPECT_EQ(cache.bytes(), 80u);
    cache.put("huge", bytes(101));
    EXPECT_FALSE(cache.find("huge"));
    cache.put("a", bytes(10));
    EXPECT_EQ(cache.bytes(), 50u);
    EXPECT_EQ(cache.entries(), 2u);
}

std::string whereOfPost(const std::string& body) {
    auto m = interaction::parseMeasurements(body, "request");
    EXPECT_FALSE(m.ok()) << body;
    if (m.ok()) return {};
    EXPECT_EQ(m.error().kind, ErrorKind::BadInput);
    return m.error().where;
}

TEST(MeasurementPost, MeasuresWhatItIsGivenAndNamesWhatIsWrong) {
    auto one = interaction::parseMeasurements(
        R"({"kind": "distance", "points": [[0, 0, 0], [3, 4, 0]]})", "request");
    ASSERT_TRUE(one.ok()) << one.error().message();
    ASSERT_EQ(one->size(), 1u);
    EXPECT_DOUBLE_EQ((*one)[0].lengthM, 5.0);
    // A measurements.json's list: the lengths and areas given are measured anew.
    auto doc = interaction::parseMeasurements(R"({"format": "pcvr-measurements", "measurements": [
        {"kind": "tape", "points": [[1, 1, 1], [1, 1, 3]], "length_m": 99},
        {"kind": "area", "points": [[0, 0, 0], [2, 0, 0], [2, 3, 0], [0, 3, 0]]}]})",
                                              "request");
    ASSERT_TRUE(doc.ok()) << doc.error().message();
    ASSERT_EQ(doc->size(), 2u);
    EXPECT_EQ((*doc)[0].kind, interaction::MeasureKind::Tape);
    EXPECT_DOUBLE_EQ((*doc)[0].lengthM, 2.0);
    EXPECT_NEAR((*doc)[1].areaM2, 6.0, 1e-12);

    EXPECT_EQ(whereOfPost("{"), "body");
    EXPECT_EQ(whereOfPost("[1, 2]"), "body");
    EXPECT_EQ(whereOfPost(R"({"kind": "angle", "points": []})"), "kind");
    EXPECT_EQ(whereOfPost(R"({"kind": "distance"})"), "points");
    EXPECT_EQ(whereOfPost(R"({"kind": "distance", "points": [[0, 0, 0]]})"), "points");
    EXPECT_EQ(whereOfPost(R"({"kind": "area", "points": [[0, 0, 0], [1, 0, 0]]})"), "points");
    EXPECT_EQ(whereOfPost(R"({"kind": "tape", "points": [[0, 0, 0], [1, "a", 0]]})"), "points[1]");
    EXPECT_EQ(whereOfPost(R"({"measurements": [{"kind": "distance", "points": [[0,0,0],[1,1,1]]},
                                                {"kind": "distance", "points": [[0, 0]]}]})"),
              "measurements[1].points[0]");
    EXPECT_EQ(whereOfPost(R"({"measurements": 3})"), "measurements");
}

class ServerTest : public ::testing::Test {
  protected:
    void start(const std::string& name, int queue = 2) {
        const auto dir = pcvr::test::scratchDir(name);
        mDir = dir;
        test::writeMarkers(dir / "markers.las", kCentre, {kRed});
        ServerOptions options;
        options.port = 0;
        options.queue = queue;
        options.maxWidth = 1024;
        options.measurementsFile = dir / "measurements.json";
        auto server = Server::start(test::markerScene(dir / "markers.las"), options);
        ASSERT_TRUE(server.ok()) << server.error().message();
        mServer = std::move(server).value();
        ASSERT_GT(mServer->port(), 0);
    }
    httplib::Client client() { return httplib::Client("127.0.0.1", mServer->port()); }
    /** The body decoded through OpenImageIO (written to a scratch file first). */
    render::Image decode(const std::string& body, const std::string& name) {
        pcvr::test::writeFile(mDir / name, body);
        auto image = render::readImage(mDir / name);
        EXPECT_TRUE(image.ok()) << image.error().message();
        return image.ok() ? *image : render::Image{};
    }
    std::string centreQuery() const {
        return "x=" + std::to_string(kCentre.x) + "&y=" + std::to_string(kCentre.y) +
               "&z=" + std::to_string(kCentre.z);
    }

    const glm::dvec3 kCentre{1000.0, 2000.0, 30.0};
    const test::Marker kRed{30.0, 10.0, 5.0, {255, 0, 0}, 0.3};
    std::filesystem::path mDir;
    std::unique_ptr<Server> mServer;
};

TEST_F(ServerTest, AnswersThePageTheSceneAndPanoramasOfTheAskedSize) {
    start("ServerAnswers");
    httplib::Client c = client();
    auto page = c.Get("/");
    ASSERT_TRUE(page);
    EXPECT_EQ(page->status, 200);
    EXPECT_EQ(page->get_header_value("Content-Type"), "text/html; charset=utf-8");
    EXPECT_NE(page->body.find("viewer.js"), std::string::npos);
    auto js = c.Get("/viewer.js");
    ASSERT_TRUE(js);
    EXPECT_EQ(js->status, 200);
    EXPECT_EQ(js->get_header_value("Content-Type"), "text/javascript; charset=utf-8");
    EXPECT_NE(js->body.find("panorama?"), std::string::npos);

    auto scene = c.Get("/scene");
    ASSERT_TRUE(scene);
    EXPECT_EQ(scene->status, 200);
    const auto j = nlohmann::json::parse(scene->body);
    EXPECT_EQ(j["start"].size(), 3u);
    EXPECT_EQ(j["max_width"], 1024);
    EXPECT_EQ(j["styles"], nlohmann::json::array());  // the marker scene names no styles

    auto mono = c.Get("/panorama?" + centreQuery() + "&width=128");
    ASSERT_TRUE(mono);
    ASSERT_EQ(mono->status, 200) << mono->body;
    EXPECT_EQ(mono->get_header_value("Content-Type"), "image/png");
    EXPECT_EQ(mono->get_header_value("X-Pcvr-Cache"), "miss");
    const render::Image image = decode(mono->body, "mono.png");
    EXPECT_EQ(image.width, 128);
    EXPECT_EQ(image.height, 64);
    const glm::dvec2 want = equirectPixel(0.0, 128, 64, test::markerDirection(kRed));
    const auto got = test::centroidOf(image, kRed.rgb, 0, 64, want.x);
    ASSERT_TRUE(got);
    EXPECT_NEAR(got->x, want.x, 2.0);
    EXPECT_NEAR(got->y, want.y, 2.0);

    auto again = c.Get("/panorama?" + centreQuery() + "&width=128");
    ASSERT_TRUE(again);
    EXPECT_EQ(again->status, 200);
    EXPECT_EQ(again->get_header_value("X-Pcvr-Cache"), "hit");
    EXPECT_EQ(again->body, mono->body);

    auto stereo = c.Get("/panorama?width=64&stereo=1&strips=8&format=jpeg");
    ASSERT_TRUE(stereo);
    ASSERT_EQ(stereo->status, 200) << stereo->body;
    EXPECT_EQ(stereo->get_header_value("Content-Type"), "image/jpeg");
    const render::Image pair = decode(stereo->body, "stereo.jpg");
    EXPECT_EQ(pair.width, 64);
    EXPECT_EQ(pair.height, 64);
}

TEST_F(ServerTest, BadRequestsAre400NamingTheParameterAndUnknownPaths404) {
    start("ServerBad");
    httplib::Client c = client();
    const std::vector<std::pair<std::string, std::string>> bad = {
        {"/panorama?width=63", "width"},
        {"/panorama?width=2048", "width"},
        {"/panorama?x=1&y=2", "x"},
        {"/panorama?y=1&x=2&z=north", "z"},
        {"/panorama?stereo=1&width=64&strips=6", "strips"},
        {"/panorama?ipd=-1&stereo=1&width=64&strips=8", "ipd"},
        {"/panorama?colour=red", "colour"},
        {"/panorama?style=sparkle", "style"},
    };
    for (const auto& [path, name] : bad) {
        auto r = c.Get(path);
        ASSERT_TRUE(r) << path;
        EXPECT_EQ(r->status, 400) << path;
        EXPECT_EQ(r->get_header_value("Content-Type"), "text/plain") << path;
        EXPECT_NE(r->body.find(": " + name + ": "), std::string::npos) << path << ": " << r->body;
    }
    auto missing = c.Get("/nothing");
    ASSERT_TRUE(missing);
    EXPECT_EQ(missing->status, 404);
    // Still answering after all that.
    auto ok = c.Get("/panorama?width=32");
    ASSERT_TRUE(ok);
    EXPECT_EQ(ok->status, 200);
}

TEST_F(ServerTest, RequestsBeyondTheRendererAndItsQueueAre503) {
    // One renderer and no queue: of requests arriving together, one draws at a time and those
    // that find it busy are refused at once; each answer is an image or a 503.
    start("ServerBusy", 0);
    constexpr int kClients = 6;
    std::latch go(kClients);
    std::vector<int> status(kClients, 0);
    std::vector<std::string> body(kClients);
    std::vector<std::thread> clients;
    for (int i = 0; i < kClients; ++i)
        clients.emplace_back([&, i] {
            httplib::Client c = client();
            const std::string path = "/panorama?width=1024&stereo=1&strips=16&heading=" +
                                     std::to_string(i);  // no two alike: no cache hits
            go.arrive_and_wait();
            auto r = c.Get(path);
            if (!r) return;
            status[i] = r->status;
            body[i] = r->body;
        });
    for (std::thread& t : clients) t.join();
    int drawn = 0, refused = 0;
    for (int i = 0; i < kClients; ++i) {
        EXPECT_TRUE(status[i] == 200 || status[i] == 503) << i << ": " << status[i];
        if (status[i] == 200) {
            ++drawn;
            EXPECT_EQ(decode(body[i], "busy" + std::to_string(i) + ".png").height, 1024);
        }
        if (status[i] == 503) ++refused;
    }
    EXPECT_GE(drawn, 1);
    EXPECT_GE(refused, 1);
}

/** The resident set of this process (the server runs in it), in bytes; 0 where unknown. */
std::uint64_t residentBytes() {
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);)
        if (line.rfind("VmRSS:", 0) == 0) return std::stoull(line.substr(6)) * 1024;
    return 0;
}

TEST_F(ServerTest, EightConcurrentClientsGetCorrectPanoramasOr503InBoundedTimeAndMemory) {
    // The issue's load: 8 clients on loopback asking for panoramas at once, 3 rounds each, no
    // two alike (no cache hits). Every answer is a panorama with the marker where its heading
    // puts it, or a 503; p50 and p95 of the 200s are reported; the process stays bounded.
    start("ServerLoad");
    const std::uint64_t before = residentBytes();
    constexpr int kClients = 8, kRounds = 3, kWidth = 128;
    std::latch go(kClients);
    struct Answer {
        int status = 0;
        double heading = 0.0, ms = 0.0;
        std::string body;
    };
    std::vector<Answer> answers(kClients * kRounds);
    std::vector<std::thread> clients;
    for (int i = 0; i < kClients; ++i)
        clients.emplace_back([&, i] {
            httplib::Client c = client();
            c.set_read_timeout(120, 0);
            go.arrive_and_wait();
            for (int r = 0; r < kRounds; ++r) {
                Answer& a = answers[i * kRounds + r];
                a.heading = 40.0 * i + 13.0 * r;
                const auto t0 = std::chrono::steady_clock::now();
                auto got = c.Get("/panorama?" + centreQuery() + "&width=" + std::to_string(kWidth) +
                                 "&heading=" + std::to_string(a.heading));
                a.ms =
                    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                        .count();
                if (!got) continue;
                a.status = got->status;
                a.body = got->body;
            }
        });
    for (std::thread& t : clients) t.join();
    std::vector<double> ms;
    int refused = 0;
    for (std::size_t k = 0; k < answers.size(); ++k) {
        const Answer& a = answers[k];
        ASSERT_TRUE(a.status == 200 || a.status == 503) << k << ": " << a.status;
        if (a.status == 503) {
            ++refused;
            continue;
        }
        ms.push_back(a.ms);
        const render::Image image = decode(a.body, "load" + std::to_string(k) + ".png");
        ASSERT_EQ(image.width, kWidth);
        ASSERT_EQ(image.height, kWidth / 2);
        const glm::dvec2 want =
            equirectPixel(a.heading, kWidth, kWidth / 2, test::markerDirection(kRed));
        const auto at = test::centroidOf(image, kRed.rgb, 0, kWidth / 2, want.x);
        ASSERT_TRUE(at) << "heading " << a.heading;
        EXPECT_NEAR(at->x, want.x, 2.0) << "heading " << a.heading;
        EXPECT_NEAR(at->y, want.y, 2.0) << "heading " << a.heading;
    }
    ASSERT_FALSE(ms.empty());
    std::sort(ms.begin(), ms.end());
    const auto pct = [&](double p) {
        return ms[std::min(ms.size() - 1, static_cast<std::size_t>(p * (ms.size() - 1) + 0.5))];
    };
    std::printf("load: %zu of %d answered 200, %d 503; p50 %.0f ms, p95 %.0f ms\n", ms.size(),
                kClients * kRounds, refused, pct(0.5), pct(0.95));
    RecordProperty("p50_ms", std::to_string(pct(0.5)));
    RecordProperty("p95_ms", std::to_string(pct(0.95)));
    const std::uint64_t after = residentBytes();
    EXPECT_LT(after, before + (std::uint64_t{256} << 20))
        << "resident set grew from " << before << " to " << after << " bytes";
}

TEST_F(ServerTest, AMeasurementPostedByOneViewerIsInAnothersListAndTheFile) {
    start("ServerMeasurements");
    httplib::Client alice = client();
    httplib::Client bob = client();
    auto empty = bob.Get("/measurements");
    ASSERT_TRUE(empty);
    EXPECT_EQ(empty->status, 200);
    EXPECT_EQ(nlohmann::json::parse(empty->body)["measurements"].size(), 0u);
    EXPECT_EQ(empty->get_header_value("X-Pcvr-Revision"), "0");

    auto posted = alice.Post(
        "/measurements", R"({"kind": "distance", "points": [[1000, 2000, 30], [1003, 2004, 30]]})",
        "application/json");
    ASSERT_TRUE(posted);
    EXPECT_EQ(posted->status, 201) << posted->body;
    auto seen = bob.Get("/measurements");
    ASSERT_TRUE(seen);
    EXPECT_EQ(seen->get_header_value("X-Pcvr-Revision"), "1");
    // A poller holding revision 1 is told it is unchanged, without the list; one holding
    // another revision gets the list.
    auto unchanged = bob.Get("/measurements", {{"X-Pcvr-Revision", "1"}});
    ASSERT_TRUE(unchanged);
    EXPECT_EQ(unchanged->status, 304);
    EXPECT_TRUE(unchanged->body.empty());
    auto stale = bob.Get("/measurements", {{"X-Pcvr-Revision", "0"}});
    ASSERT_TRUE(stale);
    EXPECT_EQ(stale->status, 200);
    EXPECT_EQ(stale->body, seen->body);
    const auto list = nlohmann::json::parse(seen->body);
    EXPECT_EQ(list["format"], "pcvr-measurements");
    ASSERT_EQ(list["measurements"].size(), 1u);
    EXPECT_EQ(list["measurements"][0]["kind"], "distance");
    EXPECT_DOUBLE_EQ(list["measurements"][0]["length_m"].get<double>(), 5.0);
    // The file says the same.
    const auto file = nlohmann::json::parse(pcvr::test::readFile(mDir / "measurements.json"));
    EXPECT_EQ(file["measurements"], list["measurements"]);

    auto bad = bob.Post("/measurements", R"({"kind": "distance", "points": [[1, 2, 3]]})",
                        "application/json");
    ASSERT_TRUE(bad);
    EXPECT_EQ(bad->status, 400);
    EXPECT_NE(bad->body.find("points"), std::string::npos) << bad->body;
    // A body beyond the limit is refused before it is parsed; the server goes on.
    auto huge =
        bob.Post("/measurements", std::string(kMaxRequestBodyBytes + 1, ' '), "application/json");
    ASSERT_TRUE(huge);
    EXPECT_EQ(huge->status, 413);
    EXPECT_EQ(nlohmann::json::parse(alice.Get("/measurements")->body)["measurements"].size(), 1u);
}

TEST(ServerGeographic, TheFileHoldsAGeographicCloudsDegreesTheAnswersItsLocalFrame) {
    // las/epsg_4326.las: longitude and latitude (degrees), z metres, viewed in a local metric
    // frame about its header box's centre (as a session views it).
    const auto dir = pcvr::test::scratchDir("ServerGeographic");
    session::Scene scene = test::markerScene(pcvr::test::sharedData("las/epsg_4326.las"));
    ServerOptions options;
    options.port = 0;
    options.maxWidth = 256;
    options.measurementsFile = dir / "measurements.json";
    auto server = Server::start(scene, options);
    ASSERT_TRUE(server.ok()) << server.error().message();
    httplib::Client c("127.0.0.1", (*server)->port());
    auto info = c.Get("/scene");
    ASSERT_TRUE(info);
    EXPECT_EQ(nlohmann::json::parse(info->body)["unit_to_metre"].get<double>(), 1.0);

    const std::array<glm::dvec3, 2> world = {glm::dvec3(-300.0, 200.0, 50.0),
                                             glm::dvec3(-297.0, 204.0, 62.0)};
    const nlohmann::json body = {
        {"kind", "distance"},
        {"points", {{world[0].x, world[0].y, world[0].z}, {world[1].x, world[1].y, world[1].z}}}};
    auto posted = c.Post("/measurements", body.dump(), "application/json");
    ASSERT_TRUE(posted);
    ASSERT_EQ(posted->status, 201) << posted->body;
    // The answers keep the world's metres.
    const auto answered = nlohmann::json::parse(posted->body)["measurements"][0];
    EXPECT_EQ(answered["points"][0], body["points"][0]);
    EXPECT_NEAR(answered["length_m"].get<double>(), 13.0, 1e-9);

    // The file holds the file's degrees: inside its header box, and the same points again
    // through the frame the session views it in (to 1e-6 m); the length stays metres.
    const auto file = nlohmann::json::parse(pcvr::test::readFile(dir / "measurements.json"));
    const auto& m = file["measurements"][0];
    EXPECT_NEAR(m["length_m"].get<double>(), 13.0, 1e-9);
    const Box3d header{{-94.6834654, 31.0367341, 39.0810002},
                       {-94.6606311, 31.0473291, 78.1190002}};
    auto wgs84 = geo::crsFromEpsg(4326);
    ASSERT_TRUE(wgs84);
    auto frame = geo::LocalFrame::about(*wgs84, header.center());
    ASSERT_TRUE(frame) << frame.error().message();
    for (int i = 0; i < 2; ++i) {
        const auto& p = m["points"][i];
        const glm::dvec3 deg(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
        EXPECT_GE(deg.x, header.min.x);
        EXPECT_LE(deg.x, header.max.x);
        EXPECT_GE(deg.y, header.min.y);
        EXPECT_LE(deg.y, header.max.y);
        EXPECT_LT(glm::distance(frame->toLocal(deg), world[i]), 1e-6) << i;
    }
}

TEST_F(ServerTest, APickAlongAMarkersDirectionFindsTheMarker) {
    start("ServerPick");
    httplib::Client c = client();
    const glm::dvec3 marker = kCentre + kRed.distanceM * test::markerDirection(kRed);
    auto hit = c.Get("/pick?" + centreQuery() + "&azimuth=" + std::to_string(kRed.azimuthDeg) +
                     "&elevation=" + std::to_string(kRed.elevationDeg));
    ASSERT_TRUE(hit);
    ASSERT_EQ(hit->status, 200) << hit->body;
    const auto j = nlohmann::json::parse(hit->body);
    ASSERT_TRUE(j["hit"].get<bool>()) << hit->body;
    const glm::dvec3 p(j["point"][0].get<double>(), j["point"][1].get<double>(),
                       j["point"][2].get<double>());
    // On the marker's cube (0.3 m across, its front face 0.15 m before its centre), and one
    // of the file's points exactly (a scan-point pick, as the tools pick).
    EXPECT_LT(glm::length(p - marker), kRed.sizeM) << p.x << " " << p.y << " " << p.z;
    auto points = cloud::readAll(mDir / "markers.las", 1u << 20);
    ASSERT_TRUE(points.ok()) << points.error().message();
    EXPECT_NE(std::find(points->position.begin(), points->position.end(), p),
              points->position.end())
        << "not a point of the file: " << p.x << " " << p.y << " " << p.z;
    auto miss = c.Get("/pick?" + centreQuery() + "&azimuth=-90&elevation=0");
    ASSERT_TRUE(miss);
    ASSERT_EQ(miss->status, 200);
    EXPECT_FALSE(nlohmann::json::parse(miss->body)["hit"].get<bool>());
    auto bad = c.Get("/pick?" + centreQuery() + "&azimuth=east&elevation=0");
    ASSERT_TRUE(bad);
    EXPECT_EQ(bad->status, 400);
    EXPECT_NE(bad->body.find("azimuth"), std::string::npos);
    auto missing = c.Get("/pick?azimuth=0&elevation=0");
    ASSERT_TRUE(missing);
    EXPECT_EQ(missing->status, 400);
}

}  // namespace
}  // namespace pcvr::serve
