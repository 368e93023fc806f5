#include "geo/LocalFrame.h"

#include "geo/detail/Proj.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

namespace pcvr::geo {

struct LocalFrame::State {
    CrsKind kind = CrsKind::Geographic;
    double xyToSi = 1.0;  // radians (geographic) or metres (geocentric) per x/y unit
    double zToSi = 1.0;   // metres per z unit
    double primeMeridianRad = 0.0;
    glm::dvec2 originDeg{0.0};
    std::string pipeline;  // the PROJ operation: CRS coordinates in SI units -> ENU metres
    detail::ContextPtr ctx;
    detail::PjPtr pj;

    /** A state of the same frame with its own context and operation. */
    static Result<std::unique_ptr<State>> make(const State& like) {
        auto s = std::make_unique<State>();
        s->kind = like.kind;
        s->xyToSi = like.xyToSi;
        s->zToSi = like.zToSi;
        s->primeMeridianRad = like.primeMeridianRad;
        s->originDeg = like.originDeg;
        s->pipeline = like.pipeline;
        s->ctx = detail::newContext();
        if (!s->ctx) return badInput("", "", detail::proj().error);
        s->pj.reset(detail::proj().proj_create(s->ctx.get(), s->pipeline.c_str()));
        if (!s->pj)
            return badInput(
                "", "",
                "PROJ cannot build the local frame (" + detail::lastError(s->ctx.get()) + ")");
        return s;
    }

    /** CRS coordinates to PROJ's input: radians and metres, longitude from Greenwich. */
    glm::dvec3 toSi(const glm::dvec3& p) const {
        if (kind == CrsKind::Geographic)
            return {p.x * xyToSi + primeMeridianRad, p.y * xyToSi, p.z * zToSi};
        return {p.x * xyToSi, p.y * xyToSi, p.z * zToSi};
    }
    glm::dvec3 fromSi(const glm::dvec3& p) const {
        if (kind == CrsKind::Geographic)
            return {(p.x - primeMeridianRad) / xyToSi, p.y / xyToSi, p.z / zToSi};
        return p / glm::dvec3(xyToSi, xyToSi, zToSi);
    }
};

namespace {

std::string number(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.17g", v);
    return text;
}

std::string ellipsoidText(const Ellipsoid& e) {
    if (e.inverseFlattening > 0.0)
        return " +a=" + number(e.semiMajorM) + " +rf=" + number(e.inverseFlattening);
    return " +R=" + number(e.semiMajorM);
}

constexpr double kInf = std::numeric_limits<double>::infinity();

bool finite(const PJ_COORD& c) {
    return std::isfinite(c.xyz.x) && std::isfinite(c.xyz.y) && std::isfinite(c.xyz.z) &&
           c.xyz.x != HUGE_VAL;
}

}  // namespace

LocalFrame::LocalFrame(std::unique_ptr<State> state) : mState(std::move(state)) {}
LocalFrame::LocalFrame(const LocalFrame& other)
    : mState(std::move(State::make(*other.mState)).value()) {}
LocalFrame& LocalFrame::operator=(const LocalFrame& other) {
    if (this != &other) mState = std::move(State::make(*other.mState)).value();
    return *this;
}
LocalFrame::LocalFrame(LocalFrame&&) noexcept = default;
LocalFrame& LocalFrame::operator=(LocalFrame&&) noexcept = default;
LocalFrame::~LocalFrame() = default;

Result<LocalFrame> LocalFrame::about(const Crs& crs, const glm::dvec3& centre) {
    if (!crs.geographic() && !crs.geocentric())
        return badInput("", "",
                        std::string("a local frame is for geographic and geocentric "
                                    "CRSs, not a ") +
                            kindName(crs.kind) + " one");
    if (!crs.ellipsoid || !(crs.horizontal.toSi > 0.0))
        return badInput("", "", "the CRS has no ellipsoid or no unit for a local frame");
    State s;
    s.kind = crs.kind;
    s.xyToSi = crs.horizontal.toSi;
    s.zToSi = crs.vertical.toSi > 0.0 ? crs.vertical.toSi : 1.0;
    if (crs.geocentric()) s.zToSi = s.xyToSi;  // one unit for the three axes
    s.primeMeridianRad = crs.primeMeridianDeg * std::numbers::pi / 180.0;
    const std::string ellipsoid = ellipsoidText(*crs.ellipsoid);

    // The origin on the ellipsoid below the centre: heights in the frame stay heights there.
    const glm::dvec3 c = s.toSi(centre);
    glm::dvec2 originRad(c.x, c.y);
    if (crs.geocentric()) {
        auto ctx = detail::newContext();
        if (!ctx) return badInput("", "", detail::proj().error);
        detail::PjPtr cart(
            detail::proj().proj_create(ctx.get(), ("+proj=cart" + ellipsoid).c_str()));
        if (!cart)
            return badInput("", "",
                            "PROJ cannot build the geocentric conversion (" +
                                detail::lastError(ctx.get()) + ")");
        const PJ_COORD g = detail::proj().proj_trans(cart.get(), PJ_INV,
                                                     detail::proj().proj_coord(c.x, c.y, c.z, 0.0));
        if (!finite(g)) return badInput("", "", "the data's centre has no geodetic position");
        originRad = {g.lpz.lam, g.lpz.phi};
    }
    originRad.y = std::clamp(originRad.y, -std::numbers::pi / 2, std::numbers::pi / 2);
    s.originDeg = originRad * (180.0 / std::numbers::pi);
    const std::string topocentric = "+proj=topocentric" + ellipsoid +
                                    " +lon_0=" + number(s.originDeg.x) +
                                    " +lat_0=" + number(s.originDeg.y) + " +h_0=0";
    s.pipeline = crs.geocentric()
                     ? topocentric
                     : "+proj=pipeline +step +proj=cart" + ellipsoid + " +step " + topocentric;
    auto made = State::make(s);
    if (!made) return made.error();
    return LocalFrame(std::move(made).value());
}

glm::dvec3 LocalFrame::toLocal(const glm::dvec3& p) const {
    const glm::dvec3 si = mState->toSi(p);
    const PJ_COORD r = detail::proj().proj_trans(mState->pj.get(), PJ_FWD,
                                                 detail::proj().proj_coord(si.x, si.y, si.z, 0.0));
    return finite(r) ? glm::dvec3(r.xyz.x, r.xyz.y, r.xyz.z) : glm::dvec3(kInf);
}

std::size_t LocalFrame::toLocal(std::span<glm::dvec3> points) const {
    if (points.empty()) return 0;
    for (glm::dvec3& p : points) p = mState->toSi(p);
    constexpr std::size_t kStride = sizeof(glm::dvec3);
    detail::proj().proj_trans_generic(mState->pj.get(), PJ_FWD, &points[0].x, kStride,
                                      points.size(), &points[0].y, kStride, points.size(),
                                      &points[0].z, kStride, points.size(), nullptr, 0, 0);
    std::size_t failed = 0;
    for (glm::dvec3& p : points) {
        if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && p.x != HUGE_VAL)
            continue;
        p = glm::dvec3(kInf);
        ++failed;
    }
    return failed;
}

glm::dvec3 LocalFrame::toCrs(const glm::dvec3& local) const {
    const PJ_COORD r = detail::proj().proj_trans(
        mState->pj.get(), PJ_INV, detail::proj().proj_coord(local.x, local.y, local.z, 0.0));
    if (!finite(r)) return glm::dvec3(kInf);
    return mState->fromSi({r.xyz.x, r.xyz.y, r.xyz.z});
}

Box3d LocalFrame::toLocal(const Box3d& b) const {
    if (b.empty()) return b;
    Box3d out;
    if (mState->kind == CrsKind::Geocentric) {
        for (int i = 0; i < 8; ++i)
            out.extend(toLocal(glm::dvec3(i & 1 ? b.max.x : b.min.x, i & 2 ? b.max.y : b.min.y,
                                          i & 4 ? b.max.z : b.min.z)));
        return out;
    }
    // East, north and up are affine in the height for a fixed longitude and latitude, so two
    // levels of a grid over longitude and latitude bound them, up to the curvature between grid
    // points: (spacing)^2 / (8 R) at most, covered by the margin below.
    constexpr int kSteps = 16;
    std::vector<glm::dvec3> grid;
    grid.reserve(2 * (kSteps + 1) * (kSteps + 1));
    for (double z : {b.min.z, b.max.z})
        for (int i = 0; i <= kSteps; ++i)
            for (int j = 0; j <= kSteps; ++j)
                grid.emplace_back(b.min.x + (b.max.x - b.min.x) * i / kSteps,
                                  b.min.y + (b.max.y - b.min.y) * j / kSteps, z);
    toLocal(std::span<glm::dvec3>(grid));
    for (const glm::dvec3& p : grid) out.extend(p);
    if (out.empty()) return out;
    const double spacing = std::max(out.size().x, out.size().y) / kSteps;
    const double margin = 2.0 * spacing * spacing / (8.0 * 6.3e6) + 1e-6 * glm::length(out.size());
    out.min -= glm::dvec3(margin);
    out.max += glm::dvec3(margin);
    return out;
}

glm::dvec2 LocalFrame::originDeg() const {
    return mState->originDeg;
}

CrsKind LocalFrame::kind() const {
    return mState->kind;
}

std::string LocalFrame::key() const {
    return "enu " + std::string(kindName(mState->kind)) + " " + number(mState->xyToSi) + " " +
           number(mState->zToSi) + " " + number(mState->primeMeridianRad) + " " + mState->pipeline;
}

}  // namespace pcvr::geo
