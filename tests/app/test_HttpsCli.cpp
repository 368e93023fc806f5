// pcvr info and pcvr replay on https:// URLs from a TLS server the test starts
// (tests/support/TlsServer: a certificate for 127.0.0.1 and its authority made at run time):
// trusted through --ca-file or PCVR_CA_FILE, the same header and frames as the local file; a
// certificate that is not trusted is a clear error, exit 2 (verification is never turned off).

#include "render/Image.h"
#include "tests/app/RunPcvr.h"
#include "tests/support/ScopedEnv.h"
#include "tests/support/TestData.h"
#include "tests/support/TlsServer.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace pcvr::test {
namespace {

using nlohmann::json;

const std::filesystem::path kCopc = sharedData("laz/1.2-with-color.copc.laz");

TEST(CliHttps, InfoAndAReplayOverTlsEqualTheLocalFiles) {
    const auto dir = scratchDir("cli_https");
    TlsServer server(kCopc.parent_path(), dir / "certs");
    const std::string url = server.url(kCopc.filename().string());

    RunResult local = runPcvr({"info", "--json", kCopc.string()});
    ASSERT_EQ(local.exitCode, 0) << local.err;
    RunResult remote = runPcvr({"info", "--json", "--ca-file", server.caFile().string(), url});
    ASSERT_EQ(remote.exitCode, 0) << remote.err;
    const json a = json::parse(local.out), b = json::parse(remote.out);
    EXPECT_EQ(b["url"], url);
    EXPECT_EQ(b["format"], "copc");
    EXPECT_EQ(b["points"], a["points"]);
    EXPECT_EQ(b["bytes"], std::filesystem::file_size(kCopc));
    EXPECT_EQ(b["units"], a["units"]);
    EXPECT_GT(server.requests(), 0u);

    // The same frame, the authority given by the environment this time.
    const std::string trace = writeShortTrace(dir).string();
    RunResult r =
        runPcvr({"replay", kCopc.string(), "--trace", trace, "--out", (dir / "local").string()});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    {
        ScopedEnv ca("PCVR_CA_FILE", server.caFile().c_str());
        r = runPcvr({"replay", url, "--trace", trace, "--out", (dir / "remote").string()});
    }
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_NE(r.err.find(url + ": copc opened over HTTP, 1065 points"), std::string::npos) << r.err;
    for (const char* eye : {"left", "right"}) {
        const std::string name = std::string("frames/000002_") + eye + ".png";
        auto x = render::readImage(dir / "local" / name);
        auto y = render::readImage(dir / "remote" / name);
        ASSERT_TRUE(x.ok() && y.ok()) << name;
        EXPECT_EQ(x->width, y->width);
        EXPECT_TRUE(x->pixels == y->pixels) << eye;
    }
}

TEST(CliHttps, AnUntrustedCertificateIsAClearErrorExit2) {
    const auto dir = scratchDir("cli_https_untrusted");
    TlsServer server(kCopc.parent_path(), dir / "certs");
    const std::string url = server.url(kCopc.filename().string());
    ScopedEnv none("PCVR_CA_FILE", nullptr);
    RunResult r = runPcvr({"info", url});
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_NE(r.err.find("pcvr: " + url + ": bytes 0-0: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("the server's TLS certificate is not trusted"), std::string::npos)
        << r.err;
    // Once: another try meets the same certificate.
    EXPECT_NE(r.err.find("(not retried)"), std::string::npos) << r.err;
    // Another authority than the one that signed it is no better.
    TlsServer other(kCopc.parent_path(), dir / "other-certs");
    r = runPcvr({"info", "--ca-file", other.caFile().string(), url});
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_NE(r.err.find("not trusted"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace pcvr::test
