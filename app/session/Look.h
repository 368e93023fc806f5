#pragma once
// The shipped look (what a scene gets for the render keys it leaves out, as `pcvr demo`, `pcvr
// view FILE` and `pcvr replay FILE` do), the profile's figures for each post effect, and a live
// session's adaptive effects (render.quality dynamic) built from them.

#include "core/Math.h"
#include "render/PostEffects.h"
#include "render/QualityController.h"
#include "render/RenderSettings.h"

#include <cstdint>
#include <string>
#include <vector>

namespace pcvr::session {

/** The render settings of a scene without render keys: the shipped primitive, point size and
 *  effects (Look.cpp says which profile figures chose them); the rest as RenderSettings{}. */
render::RenderSettings shippedRender();
/** The shipped look's keys (primitive, point size, effects) into settings, the rest kept: the
 *  profile's `shipped default` row on a scene that gives its own. */
void applyShippedLook(render::RenderSettings& settings);

/** What `pcvr profile` measured one post effect to cost and to buy on top of the shipped
 *  primitive and point size (Look.cpp names the run). */
struct EffectFigures {
    /** GPU time of its pass per million pixels (both eyes together), ms, on the machine that
     *  ran the profile. */
    double msPerMegapixel = 0.0;
    /** SSIM with the effect less SSIM without it (median over the reference scenes). */
    double ssimGain = 0.0;
};
EffectFigures effectFigures(render::EffectKind kind);

/** The steps a QualityController switches for a scene's effects, one per effect in list
 *  order: its effectFigures, the cost scaled to `pixels` (both eyes' pixels). */
std::vector<render::QualityStep> qualitySteps(const std::vector<render::EffectSettings>& effects,
                                              double pixels);

/** A live session's effects under a QualityController: the scene's list is the most it runs;
 *  the controller says which of them are on, and they run in the list's order. */
class AdaptiveEffects {
  public:
    /** effects: the scene's (not empty); pixels: both eyes' pixels per frame. Starts with none
     *  on. */
    AdaptiveEffects(std::vector<render::EffectSettings> effects, double targetMs, double pixels);

    /** The effects on now, in the scene's order. */
    std::vector<render::EffectSettings> current() const;
    /** The frame's points and CPU time (QualityController::drew). */
    void drew(std::uint64_t frame, std::uint64_t points, double cpuMs);
    /** A frame's GPU time arrived (QualityController::measured); true when current() changed,
     *  and then what changed and why is in lastChange(). */
    bool measured(std::uint64_t frame, double gpuMs, TimeNs nowNs,
                  const render::PointPressure& pressure);
    /** "edl on (frame 6.2 ms of 11.1, cost 1.0 ms)", for the log. */
    const std::string& lastChange() const { return mLastChange; }
    const render::QualityController& controller() const { return mController; }

  private:
    std::vector<render::EffectSettings> mEffects;
    render::QualityController mController;
    std::string mLastChange;
};

}  // namespace pcvr::session
