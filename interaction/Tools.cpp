#include "interaction/Tools.h"

#include <algorithm>
#include <cmath>

namespace pcvr::interaction {

std::string_view toolName(Tool t) {
    switch (t) {
        case Tool::None:
            return "none";
        case Tool::Measure:
            return "measure";
        case Tool::Tape:
            return "tape";
        case Tool::Transform:
            return "transform";
        case Tool::Lens:
            return "lens";
    }
    return "none";
}

std::optional<Tool> toolFromName(std::string_view name) {
    for (Tool t : {Tool::None, Tool::Measure, Tool::Tape, Tool::Transform, Tool::Lens})
        if (toolName(t) == name) return t;
    return std::nullopt;
}

std::string_view measureModeName(MeasureMode m) {
    return m == MeasureMode::Distance ? "distance" : "area";
}

std::optional<MeasureMode> measureModeFromName(std::string_view name) {
    if (name == "distance") return MeasureMode::Distance;
    if (name == "area") return MeasureMode::Area;
    return std::nullopt;
}

std::string_view lensShapeName(LensShape s) {
    return s == LensShape::Sphere ? "sphere" : (s == LensShape::Box ? "box" : "cone");
}

std::optional<LensShape> lensShapeFromName(std::string_view name) {
    for (LensShape s : {LensShape::Sphere, LensShape::Box, LensShape::Cone})
        if (lensShapeName(s) == name) return s;
    return std::nullopt;
}

std::string_view pickModeName(PickMode mode) {
    return mode == PickMode::Point ? "point" : "surface";
}

std::optional<PickMode> pickModeFromName(std::string_view name) {
    if (name == "point") return PickMode::Point;
    if (name == "surface") return PickMode::Surface;
    return std::nullopt;
}

Tools::Tools(ToolSettings settings)
    : mSettings(settings), mLensShape(settings.lens.shape), mLensRadiusM(settings.lens.radiusM) {}

namespace {

/** Whether a measurement under way measures something worth keeping. */
bool measuresSomething(const Measurement& m) {
    return m.kind == MeasureKind::Area ? m.points.size() >= 3 : m.points.size() >= 2;
}

}  // namespace

void Tools::setTool(Tool tool) {
    if (tool == mSettings.tool) return;
    endMeasurement();
    endTape();
    mGrab.reset();
    mSettings.tool = tool;
}

void Tools::setMeasureMode(MeasureMode mode) {
    if (mode == mSettings.measureMode) return;
    endMeasurement();
    mSettings.measureMode = mode;
}

void Tools::setTriangulation(Triangulation method) {
    mSettings.triangulation = method;
    if (mCurrent && mCurrent->kind == MeasureKind::Area)
        mCurrent = measureArea(mCurrent->points, method);
}

std::vector<Measurement> Tools::measurements() const {
    std::vector<Measurement> all = mEnded;
    if (mCurrent && measuresSomething(*mCurrent)) all.push_back(*mCurrent);
    return all;
}

void Tools::addPoint(const glm::dvec3& p) {
    if (mSettings.measureMode == MeasureMode::Distance) {
        if (!mCurrent) {
            mCurrent = measureDistance(std::span(&p, 1));
            return;
        }
        const glm::dvec3 both[2] = {mCurrent->points[0], p};
        mEnded.push_back(measureDistance(both));
        mCurrent.reset();
        return;
    }
    std::vector<glm::dvec3> pts = mCurrent ? mCurrent->points : std::vector<glm::dvec3>{};
    pts.push_back(p);
    mCurrent = measureArea(pts, mSettings.triangulation);
}

void Tools::endMeasurement() {
    if (mCurrent && measuresSomething(*mCurrent)) mEnded.push_back(*mCurrent);
    mCurrent.reset();
}

void Tools::deleteLast() {
    if (mCurrent) {
        mCurrent.reset();
    } else if (!mEnded.empty()) {
        mEnded.pop_back();
    }
}

void Tools::endTape() {
    if (mTape) mEnded.push_back(*mTape);
    mTape.reset();
}

void Tools::update(const hmd::FrameInput& in, Rig& rig, Picker* picker) {
    const int hand = mSettings.hand;
    const hmd::ControllerState& b = in.buttons[hand];
    const hmd::ControllerState& prev = mPrev[hand];
    // Switches first, so a press acts in the tool it switched to from the next frame on (the
    // desk keys for the same switches are the session's commands).
    const bool nextTool = b.menu && !prev.menu;
    const bool nextMode = b.a && !prev.a;
    const bool nextTriangulation = b.b && !prev.b;
    if (nextTool) {
        switch (mSettings.tool) {
            case Tool::Measure:
                setTool(Tool::Tape);
                break;
            case Tool::Tape:
                setTool(Tool::Transform);
                break;
            case Tool::Transform:
                setTool(Tool::Lens);
                break;
            case Tool::Lens:
                setTool(Tool::None);
                break;
            case Tool::None:
                setTool(Tool::Measure);
                break;
        }
    }
    if (nextMode && mSettings.tool == Tool::Lens)
        setLensShape(mLensShape == LensShape::Sphere
                         ? LensShape::Box
                         : (mLensShape == LensShape::Box ? LensShape::Cone : LensShape::Sphere));
    else if (nextMode)
        setMeasureMode(mSettings.measureMode == MeasureMode::Distance ? MeasureMode::Area
                                                                      : MeasureMode::Distance);
    if (nextTriangulation)
        setTriangulation(mSettings.triangulation == Triangulation::BowyerWatson
                             ? Triangulation::AdvancingFront
                             : Triangulation::BowyerWatson);

    bool pressed = false;
    mTriggerValue = std::isfinite(b.trigger) ? b.trigger : 0.0f;
    if (!mTriggerDown && b.trigger >= mSettings.triggerPressLevel) {
        mTriggerDown = true;
        pressed = true;
    } else if (mTriggerDown && b.trigger < mSettings.triggerReleaseLevel) {
        mTriggerDown = false;
    }

    mRay.reset();
    mLens.reset();
    switch (mSettings.tool) {
        case Tool::Measure:
            updateMeasure(in, rig, picker, pressed);
            break;
        case Tool::Tape:
            updateTape(in, rig);
            break;
        case Tool::Transform:
            updateTransform(in, rig);
            break;
        case Tool::Lens:
            updateLens(in, rig);
            break;
        case Tool::None:
            break;
    }
    mPrev = in.buttons;
    mPrevTimeNs = in.displayTimeNs;
}

void Tools::updateLens(const hmd::FrameInput& in, const Rig& rig) {
    const LensSettings& s = mSettings.lens;
    const int hand = mSettings.hand;
    // Sized by display time, never by frames, so a replay at any rate sizes it alike.
    const double dt = mPrevTimeNs && in.displayTimeNs > *mPrevTimeNs
                          ? static_cast<double>(in.displayTimeNs - *mPrevTimeNs) * 1e-9
                          : 0.0;
    const double push = in.buttons[hand].axis.y;
    if (std::isfinite(push) && std::abs(push) >= s.deadZone)
        mLensRadiusM = std::clamp(mLensRadiusM * std::exp(s.resizeRatePerS * push * dt),
                                  s.minRadiusM, s.maxRadiusM);
    const hmd::TrackedPose& c = in.controllers[hand];
    if (!c.valid) return;
    const Pose w = rig.worldPose(c.pose);
    LensState lens;
    lens.shape = mLensShape;
    lens.orientation = w.orientation;
    lens.radiusM = mLensRadiusM * rig.scale;
    // The cone runs from each eye through the hand; the others lie ahead of it.
    lens.centre = mLensShape == LensShape::Cone
                      ? w.position
                      : w.position + glm::normalize(w.forward()) * (s.distanceM * rig.scale);
    mLens = lens;
}

void Tools::updateMeasure(const hmd::FrameInput& in, const Rig& rig, Picker* picker, bool pressed) {
    const int hand = mSettings.hand;
    const hmd::TrackedPose& c = in.controllers[hand];
    if (c.valid) {
        const Pose w = rig.worldPose(c.pose);
        mRay = Ray{w.position, glm::normalize(w.forward())};
    }
    if (pressed && mRay) {
        ++mPicks;
        PickRequest request{*mRay, mSettings.pickRadiusM * rig.scale,
                            mSettings.maxPickDistanceM * rig.scale, mSettings.pickMode};
        mLastPick = picker ? picker->pick(request) : std::nullopt;
        if (mLastPick) {
            addPoint(*mLastPick);
        } else {
            ++mMisses;
        }
    }
    const auto rising = [&](int h) { return in.buttons[h].grip && !mPrev[h].grip; };
    if (rising(hmd::kLeftHand)) endMeasurement();
    if (rising(hmd::kRightHand)) deleteLast();
}

void Tools::updateTape(const hmd::FrameInput& in, const Rig& rig) {
    const bool both = in.buttons[0].grip && in.buttons[1].grip;
    if (!both) {
        endTape();
        return;
    }
    // A hand that lost tracking holds the tape where it was.
    if (!in.controllers[0].valid || !in.controllers[1].valid) return;
    mTape = measureTape(rig.worldPoint(in.controllers[0].pose.position),
                        rig.worldPoint(in.controllers[1].pose.position));
}

void Tools::updateTransform(const hmd::FrameInput& in, Rig& rig) {
    int mask = 0;
    for (int h = 0; h < 2; ++h)
        if (in.buttons[h].grip) mask |= 1 << h;
    if (mask == 0) {
        mGrab.reset();
        return;
    }
    // A gripping hand without tracking: hold the rig (and the grab) as it is.
    for (int h = 0; h < 2; ++h)
        if ((mask >> h & 1) && !in.controllers[h].valid) return;
    std::array<glm::dvec3, 2> hands{in.controllers[0].pose.position,
                                    in.controllers[1].pose.position};
    if (!mGrab || mGrab->mask != mask) {
        mGrab = Grab{rig, hands, mask};
        return;
    }
    if (mask == 3) {
        rig = twoHandGrab(mGrab->start, mGrab->hands, hands, mSettings.gesture);
    } else {
        const int h = mask == 1 ? 0 : 1;
        rig = oneHandGrab(mGrab->start, mGrab->hands[h], hands[h]);
    }
}

}  // namespace pcvr::interaction
