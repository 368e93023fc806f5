#pragma once
// A local HTTP/1.1 file server for the tests of URL sources: 127.0.0.1 only, an ephemeral port,
// started and stopped by the test that owns it. GET and HEAD of files under a folder with Range
// support and keep-alive, and faults injected on purpose: 503s, connections dropped in the middle
// of a body, wrong lengths (short and long bodies), wrong Content-Range, slow answers, and
// ranges that always fail or come back damaged.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace pcvr::test {

/** Faults for the next requests (each count is taken one per request that would send a body),
 *  and faults on byte ranges that hold for every request. */
struct HttpFaults {
    int unavailable = 0;     ///< answer 503 Service Unavailable
    int dropMidBody = 0;     ///< send half the body, then close the connection
    int shortBody = 0;       ///< a whole response of half the range (Content-Length says half)
    int longBody = 0;        ///< the range and 16 bytes more (Content-Length counts them)
    int wrongRange = 0;      ///< answer the range one byte later than asked
    int slow = 0;            ///< wait slowSeconds before the body (cut short by the server's end)
    double slowSeconds = 0;  ///< for slow
    /** Every request that touches [first, last] answers 503 (a range that never comes). */
    std::optional<std::pair<std::uint64_t, std::uint64_t>> alwaysUnavailable;
    /** Bytes in [first, last] go out with their bits flipped (a damaged copy on the server). */
    std::optional<std::pair<std::uint64_t, std::uint64_t>> corrupt;
};

class HttpServer {
  public:
    /** Serves the files under root. */
    explicit HttpServer(std::filesystem::path root);
    ~HttpServer();
    HttpServer(const HttpServer&) = delete;
    HttpServer& operator=(const HttpServer&) = delete;

    /** http://127.0.0.1:PORT/name */
    std::string url(const std::string& name) const;
    void setFaults(const HttpFaults& faults);

    std::uint64_t requests() const { return mRequests; }
    std::uint64_t connections() const { return mConnections; }
    /** Body bytes sent, whole or cut. */
    std::uint64_t bytesServed() const { return mBytes; }
    /** One served body: the file's path under root and the byte range sent, first to last. */
    struct Served {
        std::string target;
        std::uint64_t first = 0, last = 0;
        bool operator==(const Served&) const = default;
    };
    /** Every body sent whole or cut, in the order sent. */
    std::vector<Served> served() const;
    void resetCounters();

  private:
    void acceptLoop();
    void serve(int fd);

    std::filesystem::path mRoot;
    int mListen = -1;
    int mPort = 0;
    std::atomic<bool> mStop{false};
    std::thread mAccept;
    mutable std::mutex mMutex;
    std::condition_variable mStopped;  ///< notified when mStop is set
    HttpFaults mFaults;
    std::vector<std::thread> mWorkers;
    std::vector<int> mOpen;
    std::vector<Served> mServed;
    std::atomic<std::uint64_t> mRequests{0}, mConnections{0}, mBytes{0};
};

}  // namespace pcvr::test
