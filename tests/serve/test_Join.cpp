// Sessions joined to a server's shared measurements (`pcvr replay --server URL`): the bundled
// measurement session (scenes/measure_room.json, scenes/traces/measure_session.json) replayed
// against a `pcvr serve` of the same scene on 127.0.0.1 takes in another client's measurement,
// posts its own, keeps its poses, and goes on when the server dies; a server of other data is
// refused at the start.

#include "app/session/Replay.h"
#include "app/session/Scene.h"
#include "app/session/SharedMeasurements.h"
#include "hmd/Profiles.h"
#include "hmd/SimulatedHmd.h"
#include "hmd/Trace.h"
#include "serve/Http.h"
#include "serve/Join.h"
#include "serve/Server.h"
#include "tests/support/TestData.h"

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>

namespace pcvr::serve {
namespace {

session::Scene measureRoom() {
    auto scene = session::loadScene(pcvr::test::sourcePath("scenes/measure_room.json"));
    EXPECT_TRUE(scene.ok()) << scene.error().message();
    return scene.ok() ? *scene : session::Scene{};
}

std::unique_ptr<Server> startServer(const session::Scene& scene) {
    ServerOptions options;
    options.port = 0;
    auto server = Server::start(scene, options);
    EXPECT_TRUE(server.ok()) << server.error().message();
    return server.ok() ? std::move(server).value() : nullptr;
}

std::string urlOf(const Server& server) {
    return "http://127.0.0.1:" + std::to_string(server.port());
}

/** What a replay wrote. */
struct Replayed {
    std::string measurements;  ///< measurements.json
    std::string poses;         ///< poses.csv
};

/** Replays the bundled measurement trace into scratch folder name, joined to server (null:
 *  alone); empty texts with a failure when the replay failed. */
Replayed replay(const session::Scene& scene, const std::string& name,
                std::shared_ptr<session::MeasurementLink> server) {
    auto trace = hmd::loadTrace(pcvr::test::sourcePath("scenes/traces/measure_session.json"));
    EXPECT_TRUE(trace.ok());
    if (!trace) return {};
    auto profile = hmd::profileByName(scene.hmdProfile);
    EXPECT_TRUE(profile.ok());
    hmd::SimulatedHmd hmd(*profile, *trace);
    session::ReplayOptions options;
    options.outDir = pcvr::test::scratchDir(name);
    options.writeImages = false;
    options.server = std::move(server);
    auto summary = session::runReplay(scene, hmd, options);
    EXPECT_TRUE(summary.ok()) << (summary.ok() ? "" : summary.error().message());
    if (!summary) return {};
    EXPECT_EQ(summary->frames, 550);  // the whole trace
    return {pcvr::test::readFile(options.outDir / "measurements.json"),
            pcvr::test::readFile(options.outDir / "poses.csv")};
}

std::shared_ptr<session::MeasurementLink> link(const std::string& url) {
    auto l = linkToServer(url);
    EXPECT_TRUE(l.ok()) << l.error().message();
    return l.ok() ? *l : nullptr;
}

TEST(Join, AReplayTakesInAnotherClientsMeasurementAndPostsItsOwn) {
    const session::Scene scene = measureRoom();
    auto server = startServer(scene);
    ASSERT_TRUE(server);
    httplib::Client other("127.0.0.1", server->port());
    auto posted = other.Post(
        "/measurements",
        R"({"kind": "distance", "points": [[5000000, 5000001, 100], [5000003, 5000005, 100]]})",
        "application/json");
    ASSERT_TRUE(posted);
    ASSERT_EQ(posted->status, 201);

    const Replayed alone = replay(scene, "JoinAlone", nullptr);
    const Replayed joined = replay(scene, "JoinJoined", link(urlOf(*server)));
    ASSERT_FALSE(joined.measurements.empty());
    // The poses are the replay's alone, to the bit.
    EXPECT_FALSE(alone.poses.empty());
    EXPECT_EQ(joined.poses, alone.poses);

    // measurements.json: the other client's first, then the replay's own three as alone.
    const auto mine = nlohmann::json::parse(alone.measurements)["measurements"];
    const auto written = nlohmann::json::parse(joined.measurements)["measurements"];
    ASSERT_EQ(mine.size(), 3u);
    ASSERT_EQ(written.size(), 4u) << joined.measurements;
    EXPECT_EQ(written[0]["kind"], "distance");
    EXPECT_DOUBLE_EQ(written[0]["length_m"].get<double>(), 5.0);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(written[i + 1], mine[i]);

    // The server's list: the other client's first, then every measurement the trace ended (a
    // distance it deleted too: deletions stay local), each measured anew on the server.
    auto seen = other.Get("/measurements");
    ASSERT_TRUE(seen);
    const auto list = nlohmann::json::parse(seen->body)["measurements"];
    ASSERT_EQ(list.size(), 5u) << seen->body;
    EXPECT_EQ(list[0], written[0]);
    for (const auto& m : mine) {
        const auto same = [&](const nlohmann::json& s) { return s["points"] == m["points"]; };
        const auto found = std::find_if(list.begin() + 1, list.end(), same);
        ASSERT_NE(found, list.end()) << m.dump();
        EXPECT_EQ((*found)["kind"], m["kind"]);
    }
}

/** A link that kills the server after the first measurement it posted was taken. */
class DyingServerLink final : public session::MeasurementLink {
  public:
    DyingServerLink(std::shared_ptr<session::MeasurementLink> link, std::unique_ptr<Server>& server)
        : mLink(std::move(link)), mServer(server) {}
    std::string url() const override { return mLink->url(); }
    Result<std::string> scene() override { return mLink->scene(); }
    Result<std::optional<List>> measurements(const std::string& revision) override {
        return mLink->measurements(revision);
    }
    Status post(const std::string& body) override {
        Status s = mLink->post(body);
        if (s && mServer) {
            mServer.reset();  // stops listening, joins its threads
            died = true;
        }
        return s;
    }
    std::atomic<bool> died{false};

  private:
    std::shared_ptr<session::MeasurementLink> mLink;
    std::unique_ptr<Server>& mServer;
};

TEST(Join, TheServerDyingMidSessionDoesNotStopTheReplay) {
    const session::Scene scene = measureRoom();
    auto server = startServer(scene);
    ASSERT_TRUE(server);
    const std::string url = urlOf(*server);
    auto dying = std::make_shared<DyingServerLink>(link(url), server);
    const Replayed alone = replay(scene, "JoinDyingAlone", nullptr);
    const Replayed joined = replay(scene, "JoinDying", dying);
    EXPECT_TRUE(dying->died);
    EXPECT_FALSE(server);
    // The replay ran every frame, with its own poses and its own measurements.
    EXPECT_FALSE(alone.poses.empty());
    EXPECT_EQ(joined.poses, alone.poses);
    EXPECT_EQ(joined.measurements, alone.measurements);
    // Nothing answers there any more.
    httplib::Client gone("127.0.0.1", std::stoi(url.substr(url.rfind(':') + 1)));
    gone.set_connection_timeout(std::chrono::seconds(1));
    EXPECT_FALSE(gone.Get("/measurements"));
}

TEST(Join, AServerOfOtherDataIsRefusedAtTheStart) {
    const session::Scene scene = measureRoom();
    auto server = startServer(scene);
    ASSERT_TRUE(server);
    Box3d other;
    other.extend({0.0, 0.0, 0.0});
    other.extend({10.0, 10.0, 3.0});
    auto joined = session::SharedMeasurements::join(link(urlOf(*server)), other, 1.0);
    ASSERT_FALSE(joined.ok());
    EXPECT_EQ(joined.error().kind, ErrorKind::BadInput);
    EXPECT_EQ(joined.error().where, "/scene");
    EXPECT_NE(joined.error().what.find("other data"), std::string::npos)
        << joined.error().message();

    // A server that is not there is an error of its own, not bad input.
    auto nobody = session::SharedMeasurements::join(link("http://127.0.0.1:1"), other, 1.0);
    ASSERT_FALSE(nobody.ok());
    EXPECT_EQ(nobody.error().kind, ErrorKind::Other);
    EXPECT_NE(nobody.error().message().find("no answer"), std::string::npos)
        << nobody.error().message();
}

TEST(Join, ServerUrlsAreHttpHostAndPort) {
    auto a = parseHttpUrl("http://127.0.0.1:8080/");
    ASSERT_TRUE(a.ok()) << a.error().message();
    EXPECT_EQ(a->host, "127.0.0.1");
    EXPECT_EQ(a->port, 8080);
    auto b = parseHttpUrl("http://viewer.local");
    ASSERT_TRUE(b.ok());
    EXPECT_EQ(b->port, 80);
    for (const std::string bad :
         {"https://127.0.0.1:8080", "127.0.0.1:8080", "http://127.0.0.1:8080/scene",
          "http://127.0.0.1:0", "http://127.0.0.1:99999", "http://127.0.0.1:8o", "http://:80"}) {
        auto r = parseHttpUrl(bad);
        ASSERT_FALSE(r.ok()) << bad;
        EXPECT_EQ(r.error().kind, ErrorKind::BadInput) << bad;
        EXPECT_EQ(r.error().where, "url") << bad;
    }
}

}  // namespace
}  // namespace pcvr::serve
