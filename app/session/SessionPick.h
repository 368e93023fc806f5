#pragma once
// The tools' picks answered by the renderer's pick pass over the session's clouds.

#include "app/session/SessionClouds.h"
#include "app/session/SessionMeshes.h"
#include "interaction/Picker.h"
#include "render/PointPick.h"
#include "render/StereoRenderer.h"

#include <memory>
#include <optional>

namespace pcvr::session {

/** interaction::Picker over render::PointPick and the scene's meshes: the nearer along the ray of
 *  the points' answer and the first triangle the ray's axis meets (SessionMeshes::raycast, at
 *  the exact point of the triangle). Points are the renderer's plain clouds and the stores'
 *  points along the ray (StoreClouds::pickPoints: every level of every node the window meets,
 *  drawn or not), but none of a layer hidden at the time (a point in no layer always answers).
 *  Scan-point picks report plain points at the coordinates they were loaded with
 *  (SessionClouds::plainPositions) and store points as stored. The pick pass is made at the first
 * pick, so sessions that never pick allocate nothing. Needs the renderer's GL context current; must
 * not outlive renderer or clouds. Locomotion's teleport and dash snap keep SessionClouds::pick
 * (points of the data). */
class SessionPicker final : public interaction::Picker {
  public:
    /** meshes may be null (none). */
    SessionPicker(render::StereoRenderer& renderer, const SessionClouds& clouds,
                  const SessionMeshes* meshes = nullptr)
        : mRenderer(renderer), mClouds(clouds), mMeshes(meshes) {}

    /** nullopt also when the pick pass cannot be built (logged once). */
    std::optional<glm::dvec3> pick(const interaction::PickRequest& request) override;

    /** The see-through lens picks look through from the next pick on (PickQuery::lens: its
     *  context points inside it answer none); nullopt: none. */
    void setLens(std::optional<render::PickLens> lens) { mLens = std::move(lens); }

    /** Wall time of the last pick, ms; 0 before any. */
    double lastMs() const { return mPass ? mPass->lastMs() : 0.0; }

  private:
    /** The points' answer alone. */
    std::optional<glm::dvec3> pickPoints(const interaction::PickRequest& request);

    render::StereoRenderer& mRenderer;
    const SessionClouds& mClouds;
    const SessionMeshes* mMeshes = nullptr;
    std::optional<render::PickLens> mLens;
    std::unique_ptr<render::PointPick> mPass;
    bool mFailed = false;
};

}  // namespace pcvr::session
