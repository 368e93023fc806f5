#include "tests/support/HttpServer.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>

namespace pcvr::test {
namespace {

bool sendAll(int fd, const char* data, std::size_t n) {
    while (n > 0) {
        const ssize_t w = ::send(fd, data, n, MSG_NOSIGNAL);
        if (w <= 0) return false;
        data += w;
        n -= static_cast<std::size_t>(w);
    }
    return true;
}

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    return s;
}

}  // namespace

HttpServer::HttpServer(std::filesystem::path root) : mRoot(std::move(root)) {
    mListen = ::socket(AF_INET, SOCK_STREAM, 0);
    int one = 1;
    ::setsockopt(mListen, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    ::bind(mListen, reinterpret_cast<sockaddr*>(&a), sizeof a);
    ::listen(mListen, 64);
    socklen_t len = sizeof a;
    ::getsockname(mListen, reinterpret_cast<sockaddr*>(&a), &len);
    mPort = ntohs(a.sin_port);
    mAccept = std::thread([this] { acceptLoop(); });
}

HttpServer::~HttpServer() {
    {
        std::lock_guard lock(mMutex);
        mStop = true;
    }
    mStopped.notify_all();  // a slow answer waits on this, not out its whole delay
    ::shutdown(mListen, SHUT_RDWR);
    ::close(mListen);
    mAccept.join();
    {
        std::lock_guard lock(mMutex);
        for (int fd : mOpen) ::shutdown(fd, SHUT_RDWR);
    }
    for (std::thread& t : mWorkers) t.join();
}

std::string HttpServer::url(const std::string& name) const {
    return "http://127.0.0.1:" + std::to_string(mPort) + "/" + name;
}

void HttpServer::setFaults(const HttpFaults& faults) {
    std::lock_guard lock(mMutex);
    mFaults = faults;
}

std::vector<HttpServer::Served> HttpServer::served() const {
    std::lock_guard lock(mMutex);
    return mServed;
}

void HttpServer::resetCounters() {
    {
        std::lock_guard lock(mMutex);
        mServed.clear();
    }
    mRequests = 0;
    mConnections = 0;
    mBytes = 0;
}

void HttpServer::acceptLoop() {
    while (!mStop) {
        pollfd p{mListen, POLLIN, 0};
        if (::poll(&p, 1, 100) <= 0) continue;
        const int fd = ::accept(mListen, nullptr, nullptr);
        if (fd < 0) continue;
        // Headers and body go out in separate sends: without this, delayed ACKs hold each
        // response back 40 ms.
        int one = 1;
        ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        ++mConnections;
        std::lock_guard lock(mMutex);
        mOpen.push_back(fd);
        mWorkers.emplace_back([this, fd] { serve(fd); });
    }
}

void HttpServer::serve(int fd) {
    std::string buffer;
    char chunk[4096];
    // Out of the open list before the number is freed: the destructor's shutdown must never
    // reach a socket that reused it (a client's, in the same process).
    const auto closeIt = [&] {
        std::lock_guard lock(mMutex);
        mOpen.erase(std::remove(mOpen.begin(), mOpen.end(), fd), mOpen.end());
        ::close(fd);
    };
    while (!mStop) {
        std::size_t end;
        while ((end = buffer.find("\r\n\r\n")) == std::string::npos) {
            const ssize_t r = ::recv(fd, chunk, sizeof chunk, 0);
            if (r <= 0) return closeIt();
            buffer.append(chunk, static_cast<std::size_t>(r));
        }
        std::istringstream head(buffer.substr(0, end));
        buffer.erase(0, end + 4);
        ++mRequests;
        std::string method, target, version, line;
        head >> method >> target >> version;
        std::getline(head, line);
        std::optional<std::pair<std::uint64_t, std::uint64_t>> range;
        while (std::getline(head, line)) {
            if (!line.empty() && line.back() == '\r') line.pop_back();
            const auto colon = line.find(':');
            if (colon == std::string::npos) continue;
            if (lower(line.substr(0, colon)) != "range") continue;
            unsigned long long a = 0, b = 0;
            if (std::sscanf(line.c_str() + colon + 1, " bytes=%llu-%llu", &a, &b) == 2)
                range = std::make_pair(a, b);
        }
        const std::filesystem::path file = mRoot / target.substr(1);
        std::ifstream in(file, std::ios::binary);
        std::error_code ec;
        const std::uint64_t size = std::filesystem::file_size(file, ec);
        if (target.find("..") != std::string::npos || !in || ec) {
            const std::string r = "HTTP/1.1 404 Not Found\r\nContent-Length: 0\r\n\r\n";
            if (!sendAll(fd, r.data(), r.size())) return closeIt();
            continue;
        }
        if (range && (range->first >= size || range->second < range->first)) {
            const std::string r = "HTTP/1.1 416 Range Not Satisfiable\r\nContent-Range: bytes */" +
                                  std::to_string(size) + "\r\nContent-Length: 0\r\n\r\n";
            if (!sendAll(fd, r.data(), r.size())) return closeIt();
            continue;
        }
        std::uint64_t first = 0, last = size ? size - 1 : 0;
        if (range) {
            first = range->first;
            last = std::min<std::uint64_t>(range->second, size - 1);
        }
        HttpFaults f;
        bool unavailable = false, drop = false, cut = false, longer = false, shifted = false,
             slow = false;
        {
            std::lock_guard lock(mMutex);
            f = mFaults;
            // At most one fault of the counted kinds a request (a slow one may come on top).
            const auto take = [](int& n) { return n > 0 ? (--n, true) : false; };
            if (method == "GET") {
                unavailable = take(mFaults.unavailable);
                drop = !unavailable && take(mFaults.dropMidBody);
                cut = !unavailable && !drop && take(mFaults.shortBody);
                longer = !unavailable && !drop && !cut && take(mFaults.longBody);
                shifted = !unavailable && !drop && !cut && !longer && take(mFaults.wrongRange);
                slow = !unavailable && take(mFaults.slow);
            }
        }
        if (f.alwaysUnavailable && first <= f.alwaysUnavailable->second &&
            last >= f.alwaysUnavailable->first)
            unavailable = true;
        if (unavailable) {
            const std::string r = "HTTP/1.1 503 Service Unavailable\r\nContent-Length: 0\r\n\r\n";
            if (!sendAll(fd, r.data(), r.size())) return closeIt();
            continue;
        }
        const std::uint64_t from = shifted ? first + 1 : first;
        const std::uint64_t to = shifted ? std::min(last + 1, size - 1) : last;
        std::string body(static_cast<std::size_t>(to - from + 1), '\0');
        in.seekg(static_cast<std::streamoff>(from));
        in.read(body.data(), static_cast<std::streamsize>(body.size()));
        if (f.corrupt)
            for (std::uint64_t k = std::max(from, f.corrupt->first);
                 k <= std::min(to, f.corrupt->second); ++k)
                body[k - from] = static_cast<char>(body[k - from] ^ 0xFF);
        // What goes out: half the body (a dropped connection, or a short body that says so), or
        // the body and 16 bytes more (a long one).
        std::size_t send = body.size();
        if (drop || cut) send = body.size() / 2;
        if (longer) body.append(16, '\x5a');
        if (longer) send = body.size();
        std::ostringstream r;
        r << "HTTP/1.1 " << (range ? "206 Partial Content" : "200 OK") << "\r\n"
          << "Content-Length: " << (drop ? body.size() : send) << "\r\nAccept-Ranges: bytes\r\n"
          << "ETag: \"" << size << "\"\r\n";
        if (range) r << "Content-Range: bytes " << from << "-" << to << "/" << size << "\r\n";
        r << "\r\n";
        const std::string header = r.str();
        if (!sendAll(fd, header.data(), header.size())) return closeIt();
        if (method == "HEAD") continue;
        if (slow) {
            bool stopped = false;
            {
                std::unique_lock lock(mMutex);
                stopped = mStopped.wait_for(lock, std::chrono::duration<double>(f.slowSeconds),
                                            [this] { return mStop.load(); });
            }
            if (stopped) return closeIt();
        }
        if (!sendAll(fd, body.data(), send)) return closeIt();
        mBytes += send;
        if (send > 0) {
            std::lock_guard lock(mMutex);
            mServed.push_back({target.substr(1), from, from + send - 1});
        }
        if (drop) return closeIt();
    }
    closeIt();
}

}  // namespace pcvr::test
