#include "tests/support/TlsServer.h"

#include <gtest/gtest.h>
#include <httplib.h>

#include <chrono>
#include <cstdlib>
#include <fstream>

namespace pcvr::test {
namespace {

/** Runs a shell command line, failing the test when it fails. */
void run(const std::string& command) {
    const int rc = std::system((command + " 2>/dev/null").c_str());
    EXPECT_EQ(rc, 0) << command;
}

}  // namespace

TlsServer::TlsServer(const std::filesystem::path& root, const std::filesystem::path& certDir) {
    std::filesystem::create_directories(certDir);
    const std::string d = certDir.string() + "/";
    mCaFile = certDir / "ca.pem";
    // A day-long authority, and a server certificate it signs for the address served.
    const std::string key = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    run("openssl req -x509 " + key + " -keyout " + d + "ca.key -out " + d +
        "ca.pem -days 1 -subj /CN=pcvr-test-ca");
    run("openssl req " + key + " -keyout " + d + "server.key -out " + d +
        "server.csr -subj /CN=127.0.0.1");
    std::ofstream(certDir / "server.ext") << "subjectAltName=IP:127.0.0.1\n"
                                          << "basicConstraints=CA:FALSE\n";
    run("openssl x509 -req -in " + d + "server.csr -CA " + d + "ca.pem -CAkey " + d +
        "ca.key -CAcreateserial -days 1 -out " + d + "server.pem -extfile " + d + "server.ext");

    mServer = std::make_unique<httplib::SSLServer>((d + "server.pem").c_str(),
                                                   (d + "server.key").c_str());
    EXPECT_TRUE(mServer->is_valid()) << "the certificate in " << d << " did not load";
    mServer->set_mount_point("/", root.string());
    mServer->set_logger([this](const httplib::Request&, const httplib::Response&) { ++mRequests; });
    mPort = mServer->bind_to_any_port("127.0.0.1");
    EXPECT_GT(mPort, 0);
    mThread = std::thread([this] { mServer->listen_after_bind(); });
    // The socket listens from the bind on; stop() only ends a loop that runs.
    while (!mServer->is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

TlsServer::~TlsServer() {
    mServer->stop();
    if (mThread.joinable()) mThread.join();
}

std::string TlsServer::url(const std::string& name) const {
    return "https://127.0.0.1:" + std::to_string(mPort) + "/" + name;
}

}  // namespace pcvr::test
