// pcvr serve's page in a real browser: Debian's headless chromium opens it on 127.0.0.1, loads
// the panorama and draws it: a red wall north of the start eye, to the east and above the
// horizon, is drawn right of and above the middle (the page looks north at first), and where a
// mirrored or upside-down reprojection would put it stays black.

#include "cloud/io/LasWriter.h"
#include "render/Image.h"
#include "tests/app/RunPcvr.h"
#include "tests/support/TestData.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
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
    writeWall(dir / "wall.las");
    const nlohmann::json scene = {
        {"format", "pcvr-scene"},
        {"version", 1},
        {"clouds", {{{"path", (dir / "wall.las").string()}}}},
        {"start", {{"position", {0.0, 0.0, 0.0}}, {"heading_deg", 0.0}}},
        {"render",
         {{"primitive", "square"}, {"point_size_px", 3}, {"effects", nlohmann::json::array()}}}};
    std::ofstream(dir / "wall.json") << scene.dump(1);

    const pid_t server = startServer(dir / "wall.json", dir / "serve.err");
    ASSERT_GT(server, 0);
    int port = 0;
    const std::regex serving("serving on http://127.0.0.1:([0-9]+)/");
    for (int i = 0; i < 300 && port == 0; ++i) {
        std::smatch m;
        const std::string err = readFile(dir / "serve.err");
        if (std::regex_search(err, m, serving))
            port = std::stoi(m[1]);
        else
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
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

}  // namespace
}  // namespace pcvr::test
