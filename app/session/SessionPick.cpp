#include "app/session/SessionPick.h"

#include "core/Log.h"
#include "render/Layers.h"

#include <cassert>
#include <span>
#include <vector>

namespace pcvr::session {

std::optional<glm::dvec3> SessionPicker::pick(const interaction::PickRequest& request) {
    const std::optional<glm::dvec3> point = pickPoints(request);
    if (!mMeshes) return point;
    const Ray& ray = request.rayWorld;
    const double pointAt = point ? glm::dot(*point - ray.origin, ray.direction) : 0.0;
    // A wall in front of the points answers; points in front of the wall (or a ray past it)
    // keep theirs.
    const std::optional<double> wall =
        mMeshes->raycast(ray, point ? pointAt : request.maxDistanceM);
    if (wall && (!point || *wall < pointAt)) return ray.origin + *wall * ray.direction;
    return point;
}

std::optional<glm::dvec3> SessionPicker::pickPoints(const interaction::PickRequest& request) {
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
    const render::PickQuery query{request.rayWorld, request.radiusM, request.maxDistanceM,
                                  render::hiddenLayerMask(mRenderer.settings().layers), mLens};
    const std::vector<const render::GpuCloud*> clouds = mRenderer.gpuClouds();
    std::vector<render::PickPoint> points;
    if (mClouds.stores) {
        auto found = mClouds.stores->pickPoints(query);
        if (!found) {
            logWarn("the pick misses: " + found.error().message());
            return std::nullopt;
        }
        points = std::move(found).value();
    }
    if (request.mode == interaction::PickMode::Surface) return mPass->pick(query, clouds, points);
    // The renderer holds the plain files in the order they were loaded, one cloud each.
    assert(clouds.size() == mClouds.plainPositions.size());
    std::vector<std::span<const glm::dvec3>> positions(clouds.size());
    for (std::size_t i = 0; i < clouds.size() && i < mClouds.plainPositions.size(); ++i)
        positions[i] = mClouds.plainPositions[i];
    const std::optional<render::PickPoint> hit = mPass->pickPoint(query, clouds, positions, points);
    if (!hit) return std::nullopt;
    return hit->position;
}

}  // namespace pcvr::session
