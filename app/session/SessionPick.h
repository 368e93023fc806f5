#pragma once
// The tools' picks answered by the renderer's pick pass over the session's clouds.

#include "app/session/SessionClouds.h"
#include "interaction/Picker.h"
#include "render/PointPick.h"
#include "render/StereoRenderer.h"

#include <memory>

namespace pcvr::session {

/** interaction::Picker over render::PointPick: the renderer's plain clouds and the stores'
 *  points along the ray (StoreClouds::pickPoints: every level of every node the window meets,
 *  drawn or not). Scan-point picks report plain points at the coordinates they were loaded with
 *  (SessionClouds::plainPositions) and store points as stored. The pick pass is made at the first
 * pick, so sessions that never pick allocate nothing. Needs the renderer's GL context current; must
 * not outlive renderer or clouds. Locomotion's teleport and dash snap keep SessionClouds::pick
 * (points of the data). */
class SessionPicker final : public interaction::Picker {
  public:
    SessionPicker(render::StereoRenderer& renderer, const SessionClouds& clouds)
        : mRenderer(renderer), mClouds(clouds) {}

    /** nullopt also when the pick pass cannot be built (logged once). */
    std::optional<glm::dvec3> pick(const interaction::PickRequest& request) override;

    /** Wall time of the last pick, ms; 0 before any. */
    double lastMs() const { return mPass ? mPass->lastMs() : 0.0; }

  private:
    render::StereoRenderer& mRenderer;
    const SessionClouds& mClouds;
    std::unique_ptr<render::PointPick> mPass;
    bool mFailed = false;
};

}  // namespace pcvr::session
