#pragma once
// An https:// file server for the tests of URL sources over TLS: cpp-httplib's SSLServer
// (Debian's libcpp-httplib-dev is built with OpenSSL), 127.0.0.1 only, a port the OS picks,
// started and stopped by the test that owns it. Its certificate (for IP 127.0.0.1) and the
// certificate authority that signs it are made when it starts, with the openssl command, in a
// folder the test names. GET of files under a folder, with Range support.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

namespace httplib {
class SSLServer;
}

namespace pcvr::test {

class TlsServer {
  public:
    /** Serves the files under root; the keys and certificates go into certDir (made). */
    TlsServer(const std::filesystem::path& root, const std::filesystem::path& certDir);
    ~TlsServer();
    TlsServer(const TlsServer&) = delete;
    TlsServer& operator=(const TlsServer&) = delete;

    /** https://127.0.0.1:PORT/name */
    std::string url(const std::string& name) const;
    /** PEM of the authority that signed the server's certificate: what a client must trust. */
    const std::filesystem::path& caFile() const { return mCaFile; }
    /** Requests answered. */
    std::uint64_t requests() const { return mRequests; }

  private:
    std::filesystem::path mCaFile;
    std::unique_ptr<httplib::SSLServer> mServer;
    int mPort = 0;
    std::thread mThread;
    std::atomic<std::uint64_t> mRequests{0};
};

}  // namespace pcvr::test
