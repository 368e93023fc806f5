#include "serve/Join.h"

#include "serve/Http.h"

#include <utility>

namespace pcvr::serve {
namespace {

class HttpMeasurementLink final : public session::MeasurementLink {
  public:
    HttpMeasurementLink(std::string url, std::unique_ptr<HttpClient> client)
        : mUrl(std::move(url)), mClient(std::move(client)) {}

    std::string url() const override { return mUrl; }

    Result<std::string> scene() override {
        auto res = mClient->get("/scene");
        if (!res) return unreachable(res.error());
        if (res->status != 200) return refused("GET /scene", *res);
        return std::move(res->body);
    }

    Result<std::optional<List>> measurements(const std::string& revision) override {
        std::vector<std::pair<std::string, std::string>> headers;
        if (!revision.empty()) headers.emplace_back("X-Pcvr-Revision", revision);
        auto res = mClient->get("/measurements", headers);
        if (!res) return unreachable(res.error());
        if (res->status == 304) return std::optional<List>();
        if (res->status != 200) return refused("GET /measurements", *res);
        List list;
        list.body = std::move(res->body);
        for (const auto& h : res->headers)
            if (h.first == "X-Pcvr-Revision") list.revision = h.second;
        return std::optional<List>(std::move(list));
    }

    Status post(const std::string& body) override {
        auto res = mClient->post("/measurements", body, "application/json");
        if (!res) return unreachable(res.error());
        if (res->status != 201) return refused("POST /measurements", *res);
        return Ok{};
    }

  private:
    Error unreachable(const Error& e) const {
        return Error{ErrorKind::Other, mUrl, "", e.file + ": " + e.what};
    }
    Error refused(const std::string& what, const HttpResponse& res) const {
        return Error{ErrorKind::Other, mUrl, what,
                     "answered " + std::to_string(res.status) + " " + res.body.substr(0, 200)};
    }

    std::string mUrl;
    std::unique_ptr<HttpClient> mClient;
};

}  // namespace

Result<std::shared_ptr<session::MeasurementLink>> linkToServer(const std::string& url) {
    auto address = parseHttpUrl(url);
    if (!address) return address.error();
    auto client = createHttpClient(*address, kJoinTimeoutMs);
    if (!client) return client.error();
    std::string base = url;
    if (!base.empty() && base.back() == '/') base.pop_back();
    return std::shared_ptr<session::MeasurementLink>(
        std::make_shared<HttpMeasurementLink>(base, std::move(client).value()));
}

}  // namespace pcvr::serve
