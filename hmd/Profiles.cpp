#include "hmd/Profiles.h"

namespace pcvr::hmd {
namespace {

/** Both eyes from the left eye's tangents: the right eye mirrors them about the nose, and each
 *  eye sits half the IPD from the head's centre. */
HmdProfile symmetricPair(std::string name, double hz, double ipd, FovTangents left, int w, int h,
                         glm::dvec2 lens) {
    HmdProfile p;
    p.lensRadius = lens;
    p.name = std::move(name);
    p.refreshHz = hz;
    p.ipdM = ipd;
    const FovTangents right{-left.right, -left.left, left.up, left.down};
    p.eyes[0] = EyeInfo{left, Pose{{-ipd / 2.0, 0.0, 0.0}, {1, 0, 0, 0}}, w, h, {}};
    p.eyes[1] = EyeInfo{right, Pose{{ipd / 2.0, 0.0, 0.0}, {1, 0, 0, 0}}, w, h, {}};
    return p;
}

}  // namespace

std::vector<std::string> profileNames() {
    return {"vive", "rift_cv1", "index"};
}

Result<HmdProfile> profileByName(const std::string& name, double ipdM) {
    const double ipd = ipdM > 0.0 ? ipdM : 0.064;
    // Tangents as the devices' runtimes report them (outer edge wider than the nasal edge). Lens
    // radii are what the devices' hidden-area meshes leave visible, roughly: the corners.
    if (name == "vive")
        return symmetricPair(name, 90.0, ipd, FovTangents{-1.396, 1.246, 1.466, -1.472}, 1080, 1200,
                             {0.54, 0.52});
    if (name == "rift_cv1")
        return symmetricPair(name, 90.0, ipd, FovTangents{-1.291, 1.058, 1.329, -1.329}, 1080, 1200,
                             {0.55, 0.55});
    if (name == "index")
        return symmetricPair(name, 120.0, ipd, FovTangents{-1.386, 1.235, 1.470, -1.460}, 1440,
                             1600, {0.56, 0.54});
    std::string known;
    for (const std::string& n : profileNames()) known += (known.empty() ? "" : ", ") + n;
    return badInput("", "", "unknown headset profile '" + name + "' (known: " + known + ")");
}

}  // namespace pcvr::hmd
