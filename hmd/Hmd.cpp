#include "hmd/Hmd.h"

namespace pcvr::hmd {

std::array<View, 2> eyeViews(const Hmd& hmd, const Rig& rig, const Pose& headInTracking) {
    std::array<View, 2> views;
    for (int i = 0; i < 2; ++i) {
        const EyeInfo& info = hmd.eye(static_cast<Eye>(i));
        // The rig scale applies to the IPD too: a giant's eyes are far apart, which is what makes
        // the world look small.
        View& v = views[i];
        v.eyeInWorld = rig.worldPose(headInTracking * info.eyeInHead);
        v.fov = info.fov;
        v.width = info.width;
        v.height = info.height;
    }
    return views;
}

}  // namespace pcvr::hmd
