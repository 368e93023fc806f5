#include "app/session/SessionPick.h"

#include "core/Log.h"

namespace pcvr::session {

std::optional<glm::dvec3> SessionPicker::pick(const interaction::PickRequest& request) {
    if (mFailed) return std::nullopt;
    if (!mPass) {
        auto pass = render::PointPick::create();
        if (!pass) {
            logWarn("the pick pass failed, picks miss: " + pass.error().message());
            mFailed = true;
            return std::nullopt;
        }
        mPass = std::move(pass).value();
    }
    const render::PickQuery query{request.rayWorld, request.radiusM, request.maxDistanceM};
    const std::vector<const render::GpuCloud*> clouds = mRenderer.gpuClouds();
    if (!mClouds.stores) return mPass->pick(query, clouds);
    auto points = mClouds.stores->pickPoints(query);
    if (!points) {
        logWarn("the pick misses: " + points.error().message());
        return std::nullopt;
    }
    return mPass->pick(query, clouds, *points);
}

}  // namespace pcvr::session
