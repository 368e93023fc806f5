#include "hmd/Hmd.h"

namespace pcvr::hmd {

std::array<View, 2> eyeViews(const Hmd& hmd, const Pose& worldFromTracking, double rigScale,
                             const Pose& headInTracking) {
    std::array<View, 2> views;
    for (int i = 0; i < 2; ++i) {
        const EyeInfo& info = hmd.eye(static_cast<Eye>(i));
        Pose eyeInTracking = headInTracking * info.eyeInHead;
        // The rig scale makes the world look smaller or larger: tracking-space offsets are scaled
        // before the rig places them in the world.
        eyeInTracking.position *= rigScale;
        View& v = views[i];
        v.eyeInWorld = worldFromTracking * eyeInTracking;
        v.fov = info.fov;
        v.width = info.width;
        v.height = info.height;
    }
    return views;
}

}  // namespace pcvr::hmd
