// pcvr serve's page in a real browser: Debian's headless chromium opens it on 127.0.0.1, loads
// the panorama and draws it: a red wall north of the start eye, to the east and above the
// horizon, is drawn right of and above the middle (the page looks north at first), and where a
// mirrored or upside-down reprojection would put it stays black.

#include "cloud/io/LasWriter.h"
#include "render/Image.h"
#include "tests/app/RunPcvr.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <regex>
#include <thread>

namespace pcvr::test {
namespace {

/** A wall of red points every 2 cm, 10 m north of the eye at (0, 0, 1.7), from 1 to 5 m east
 *  and from the eye's height to 3 m above it. */
void writeWall(const std::filesystem::path& file) {
    cloud::PointChunk chunk;
    chunk.reset(cloud::kRgb);
    for (int i = 0; i <= 200; ++i)
        for (int j = 0; j <= 150; ++j) {
            chunk.position.push_back({1.0 + 0.02 * i, 10.0, 1.7 + 0.02 * j});
            chunk.rgb.push_back({65535, 0, 0});
        }
    cloud::LasWriteOptions o;
    o.scale = glm::dvec3(1e-4);
    auto writer = cloud::LasWriter::create(file, o);
    ASSERT_TRUE(writer.ok()) << writer.error().message();
    ASSERT_TRUE((*writer)->write(chunk).ok());
    ASSERT_TRUE((*writer)->close().ok());
}

/** dir/wall.json: the wall (writeWall, dir/wall.las) seen from (0, 0, 0) looking north, 3 px
 *  squares without effects. */
void writeWallScene(const std::filesystem::path& dir) {
    writeWall(dir / "wall.las");
    const nlohmann::json scene = {
        {"format", "pcvr-scene"},
        {"version", 1},
        {"clouds", {{{"path", (dir / "wall.las").string()}}}},
        {"start", {{"position", {0.0, 0.0, 0.0}}, {"heading_deg", 0.0}}},
        {"render",
         {{"primitive", "square"}, {"point_size_px", 3}, {"effects", nlohmann::json::array()}}}};
    std::ofstream(dir / "wall.json") << scene.dump(1);
}

/** The port a server logging to errFile says it serves on, waiting up to 30 s; 0 if none. */
int servedPort(const std::filesystem::path& errFile) {
    const std::regex serving("serving on http://127.0.0.1:([0-9]+)/");
    for (int i = 0; i < 300; ++i) {
        std::smatch m;
        const std::string err = readFile(errFile);
        if (std::regex_search(err, m, serving)) return std::stoi(m[1]);
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return 0;
}

/** Starts `pcvr serve scene --port 0` with stderr into errFile; its pid. */
pid_t startServer(const std::filesystem::path& scene, const std::filesystem::path& errFile) {
    const pid_t pid = ::fork();
    if (pid == 0) {
        if (!std::freopen(errFile.c_str(), "w", stderr)) ::_exit(127);
        std::string binary = PCVR_BINARY;
        std::string serve = "serve", file = scene.string(), portFlag = "--port", port = "0";
        char* argv[] = {binary.data(),   serve.data(), file.data(),
                        portFlag.data(), port.data(),  nullptr};
        ::execv(binary.c_str(), argv);
        ::_exit(127);
    }
    return pid;
}

TEST(ServeBrowser, HeadlessChromiumShowsThePanoramaWhereItLooks) {
    const auto dir = scratchDir("ServeBrowser");
    writeWallScene(dir);

    const pid_t server = startServer(dir / "wall.json", dir / "serve.err");
    ASSERT_GT(server, 0);
    const int port = servedPort(dir / "serve.err");
    ASSERT_GT(port, 0) << readFile(dir / "serve.err");

    // Virtual time lets the page fetch the scene and the panorama and draw before the shot;
    // on a loaded machine the panorama may come after it, so the shot is taken again (the
    // second one finds the panorama in the server's cache).
    const std::string shot = (dir / "shot.png").string();
    const std::string command =
        "timeout 120 chromium --headless --no-sandbox --use-angle=swiftshader "
        "--enable-unsafe-swiftshader --window-size=800,600 --virtual-time-budget=15000 "
        "--screenshot=" +
        shot + " 'http://127.0.0.1:" + std::to_string(port) + "/?width=512' > " +
        (dir / "chromium.log").string() + " 2>&1";
    std::optional<render::Image> image;
    int browser = 0;
    const auto redAt = [](const render::Image& im, int x, int y) {
        return im.at(x, y, 0) > 150 && im.at(x, y, 1) < 80 && im.at(x, y, 2) < 80;
    };
    for (int attempt = 0; attempt < 3; ++attempt) {
        browser = std::system(command.c_str());
        if (browser != 0) break;
        auto read = render::readImage(shot);
        ASSERT_TRUE(read.ok()) << read.error().message();
        image = std::move(*read);
        if (redAt(*image, 517, 240)) break;
    }
    ::kill(server, SIGTERM);
    int status = 0;
    ::waitpid(server, &status, 0);
    ASSERT_EQ(browser, 0) << "chromium (tools/setup.sh installs it): "
                          << readFile(dir / "chromium.log");
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << readFile(dir / "serve.err");
    const std::string log = readFile(dir / "serve.err");
    EXPECT_NE(log.find("GET /panorama?"), std::string::npos) << log;
    ASSERT_TRUE(image);
    ASSERT_EQ(image->width, 800);
    ASSERT_EQ(image->height, 600);
    const auto red = [&](int x, int y) { return redAt(*image, x, y); };
    const auto black = [&](int x, int y) {
        return image->at(x, y, 0) < 30 && image->at(x, y, 1) < 30 && image->at(x, y, 2) < 30;
    };
    // 75 degrees of height over 600 px, 4:3: the wall's tangents 0.1..0.5 across and 0..0.3 up
    // fall on x 439..595 and y 183..300.
    for (const auto& [x, y] : {std::pair{517, 240}, {460, 200}, {580, 290}})
        EXPECT_TRUE(red(x, y)) << x << " " << y;
    for (const auto& [x, y] : {std::pair{283, 240}, {517, 360}, {283, 360}, {400, 300}})
        EXPECT_TRUE(black(x, y)) << x << " " << y;
}

constexpr double kDeg = 3.14159265358979323846 / 180.0;

/** Standard base64 (a WebDriver screenshot) to bytes. */
std::string fromBase64(const std::string& text) {
    std::string out;
    int bits = 0, value = 0;
    for (const char ch : text) {
        int v = -1;
        if (ch >= 'A' && ch <= 'Z') v = ch - 'A';
        if (ch >= 'a' && ch <= 'z') v = ch - 'a' + 26;
        if (ch >= '0' && ch <= '9') v = ch - '0' + 52;
        if (ch == '+') v = 62;
        if (ch == '/') v = 63;
        if (v < 0) continue;
        value = (value << 6) | v;
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(static_cast<char>((value >> bits) & 0xff));
        }
    }
    return out;
}

/** A WebDriver session of headless chromium through Debian's chromedriver (chromium-driver)
 *  on port: what a person's mouse does on the page, as real input events. */
class Browser {
  public:
    explicit Browser(int port) : mHttp("127.0.0.1", port) {
        mHttp.set_read_timeout(std::chrono::seconds(120));
    }
    bool open() {
        const nlohmann::json caps = {
            {"capabilities",
             {{"alwaysMatch",
               {{"goog:chromeOptions",
                 {{"binary", "/usr/bin/chromium"},
                  {"args",
                   {"--headless", "--no-sandbox", "--use-angle=swiftshader",
                    "--enable-unsafe-swiftshader", "--window-size=800,600"}}}}}}}}};
        // chromedriver listens a moment after it starts.
        for (int i = 0; i < 100 && mSession.empty(); ++i) {
            const nlohmann::json s = call("POST", "/session", caps);
            if (s.contains("value") && s["value"].contains("sessionId"))
                mSession = "/session/" + s["value"]["sessionId"].get<std::string>();
            else
                std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
        return !mSession.empty();
    }
    ~Browser() {
        if (!mSession.empty()) call("DELETE", mSession, nullptr);
    }
    void go(const std::string& url) { call("POST", mSession + "/url", {{"url", url}}); }
    nlohmann::json script(const std::string& body) {
        return call("POST", mSession + "/execute/sync",
                    {{"script", body}, {"args", nlohmann::json::array()}})["value"];
    }
    /** Waits (at most 60 s) until the page has shown `count` panoramas. */
    bool loaded(int count) {
        for (int i = 0; i < 600; ++i) {
            const nlohmann::json n = script("return Number(document.body.dataset.loaded || 0);");
            if (n.is_number() && n.get<int>() >= count) return true;
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
        return false;
    }
    /** A mouse press at (x, y) of the viewport, moved by (dx, 0) in steps before the release. */
    void press(int x, int y, int dx = 0) {
        nlohmann::json acts = nlohmann::json::array(
            {{{"type", "pointerMove"}, {"x", x}, {"y", y}, {"origin", "viewport"}},
             {{"type", "pointerDown"}, {"button", 0}}});
        for (int s = 1; s <= 4 && dx != 0; ++s)
            acts.push_back({{"type", "pointerMove"},
                            {"x", x + dx * s / 4},
                            {"y", y},
                            {"origin", "viewport"},
                            {"duration", 50}});
        acts.push_back({{"type", "pointerUp"}, {"button", 0}});
        call("POST", mSession + "/actions",
             {{"actions",
               {{{"type", "pointer"},
                 {"id", "mouse"},
                 {"parameters", {{"pointerType", "mouse"}}},
                 {"actions", acts}}}}});
    }
    void clickElement(const std::string& css) {
        const nlohmann::json el = call("POST", mSession + "/element",
                                       {{"using", "css selector"}, {"value", css}})["value"];
        call("POST", mSession + "/element/" + el.begin().value().get<std::string>() + "/click",
             nlohmann::json::object());
    }
    /** The viewport's screenshot, decoded. */
    std::optional<render::Image> screenshot(const std::filesystem::path& file) {
        const nlohmann::json png = call("GET", mSession + "/screenshot", nullptr)["value"];
        if (!png.is_string()) return std::nullopt;
        writeFile(file, fromBase64(png.get<std::string>()));
        auto image = render::readImage(file);
        return image.ok() ? std::optional(std::move(*image)) : std::nullopt;
    }

  private:
    nlohmann::json call(const std::string& method, const std::string& path,
                        const nlohmann::json& body) {
        httplib::Result res = method == "GET" ? mHttp.Get(path)
                              : method == "DELETE"
                                  ? mHttp.Delete(path)
                                  : mHttp.Post(path, body.dump(), "application/json");
        if (!res) return nlohmann::json();
        const nlohmann::json j = nlohmann::json::parse(res->body, nullptr, false);
        return j.is_discarded() ? nlohmann::json() : j;
    }

    httplib::Client mHttp;
    std::string mSession;
};

/** The last /panorama centre the server's log names. */
std::optional<glm::dvec3> lastCentre(const std::string& log) {
    const std::regex query("GET /panorama\\?x=([-0-9.e]+)&y=([-0-9.e]+)&z=([-0-9.e]+)");
    std::optional<glm::dvec3> last;
    for (auto it = std::sregex_iterator(log.begin(), log.end(), query);
         it != std::sregex_iterator(); ++it)
        last = glm::dvec3(std::stod((*it)[1]), std::stod((*it)[2]), std::stod((*it)[3]));
    return last;
}

TEST(ServeBrowser, ADragTurnsTheViewAClickMovesAndTwoMeasureClicksPostADistance) {
    const auto dir = scratchDir("ServeBrowserDriven");
    writeWallScene(dir);
    const pid_t server = startServer(dir / "wall.json", dir / "serve.err");
    ASSERT_GT(server, 0);
    const int port = servedPort(dir / "serve.err");
    ASSERT_GT(port, 0) << readFile(dir / "serve.err");
    const int driverPort = 20000 + ::getpid() % 20000;
    const pid_t driver = ::fork();
    if (driver == 0) {
        if (!std::freopen((dir / "chromedriver.log").c_str(), "w", stderr)) ::_exit(127);
        if (!std::freopen((dir / "chromedriver.out").c_str(), "w", stdout)) ::_exit(127);
        const std::string flag = "--port=" + std::to_string(driverPort);
        ::execlp("chromedriver", "chromedriver", flag.c_str(), static_cast<char*>(nullptr));
        ::_exit(127);
    }
    ASSERT_GT(driver, 0);
    const std::string page = "http://127.0.0.1:" + std::to_string(port) + "/?width=512";
    nlohmann::json list;
    {
        Browser browser(driverPort);
        ASSERT_TRUE(browser.open()) << "chromedriver (tools/setup.sh installs chromium-driver): "
                                    << readFile(dir / "chromedriver.log");
        browser.go(page);
        ASSERT_TRUE(browser.loaded(1)) << readFile(dir / "serve.err");
        const nlohmann::json size = browser.script(
            "const c = document.querySelector('canvas'); return [c.clientWidth, c.clientHeight];");
        ASSERT_TRUE(size.is_array()) << size.dump();
        const int w = size[0].get<int>(), h = size[1].get<int>();
        // Pixels per tangent: 75 degrees over the canvas's height.
        const double f = 0.5 * h / std::tan(37.5 * kDeg);
        const auto at = [&](double tx, double ty) {
            return std::pair{static_cast<int>(std::lround(0.5 * w + f * tx)),
                             static_cast<int>(std::lround(0.5 * h - f * ty))};
        };
        const auto redAt = [](const render::Image& im, std::pair<int, int> p) {
            return im.at(p.first, p.second, 0) > 150 && im.at(p.first, p.second, 1) < 80 &&
                   im.at(p.first, p.second, 2) < 80;
        };
        const auto before = browser.screenshot(dir / "before.png");
        ASSERT_TRUE(before);
        EXPECT_TRUE(redAt(*before, at(0.12, 0.15)));
        EXPECT_TRUE(redAt(*before, at(0.45, 0.15)));

        // A drag 100 px to the right turns the view 100 / h of 75 degrees to the left: the wall
        // (east 1..5 m, 10 m north) moves right, where that heading puts it.
        const int dx = 100;
        const double turn = dx * 75.0 * kDeg / h;
        browser.press(w / 2, h / 2, dx);
        std::this_thread::sleep_for(std::chrono::milliseconds(1500));
        const auto after = browser.screenshot(dir / "after.png");
        ASSERT_TRUE(after);
        EXPECT_TRUE(redAt(*after, at(std::tan(std::atan(0.3) + turn), 0.15)));
        EXPECT_TRUE(redAt(*after, at(std::tan(std::atan(0.15) + turn), 0.15)));
        EXPECT_FALSE(redAt(*after, at(0.12, 0.15)));  // where it was
        EXPECT_FALSE(redAt(*after, at(std::tan(std::atan(0.55) + turn), 0.15)));

        // A click without a drag at the middle moves the centre two metres the way it looks.
        browser.press(w / 2, h / 2);
        ASSERT_TRUE(browser.loaded(2)) << readFile(dir / "serve.err");
        const auto centre = lastCentre(readFile(dir / "serve.err"));
        ASSERT_TRUE(centre) << readFile(dir / "serve.err");
        EXPECT_NEAR(centre->x, -2.0 * std::sin(turn), 1e-3);
        EXPECT_NEAR(centre->y, 2.0 * std::cos(turn), 1e-3);
        EXPECT_NEAR(centre->z, 1.7, 1e-3);

        // Measure mode on a fresh page: two clicks on the wall pick two of its points and post
        // their distance, which the server's list then holds.
        browser.go(page);
        ASSERT_TRUE(browser.loaded(1));
        browser.clickElement("#measure");
        const auto [x1, y1] = at(0.15, 0.15);
        const auto [x2, y2] = at(0.45, 0.15);
        browser.press(x1, y1);
        std::this_thread::sleep_for(std::chrono::milliseconds(1000));
        browser.press(x2, y2);
        // The page posts after its second pick comes back: wait for the post while the browser
        // is still open (closing it first can drop the post; CI once saw that).
        httplib::Client viewer("127.0.0.1", port);
        for (int i = 0; i < 300; ++i) {
            auto res = viewer.Get("/measurements");
            if (res && res->status == 200) list = nlohmann::json::parse(res->body)["measurements"];
            if (list.size() >= 1) break;
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
    }
    ::kill(driver, SIGTERM);
    ::waitpid(driver, nullptr, 0);
    ::kill(server, SIGTERM);
    int status = 0;
    ::waitpid(server, &status, 0);
    const std::string log = readFile(dir / "serve.err");
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << log;
    ASSERT_EQ(list.size(), 1u) << log;
    EXPECT_EQ(list[0]["kind"], "distance");
    // Rays from (0, 0, 1.7) at tangents 0.15 and 0.45 east, 0.15 up meet the wall at
    // (1.5, 10, 3.2) and (4.5, 10, 3.2): 3 m apart.
    EXPECT_NEAR(list[0]["length_m"].get<double>(), 3.0, 0.1) << list.dump();
    for (const auto& p : list[0]["points"]) EXPECT_NEAR(p[1].get<double>(), 10.0, 0.05);
    EXPECT_NE(log.find("GET /pick?"), std::string::npos) << log;
}

}  // namespace
}  // namespace pcvr::test
