#include "interaction/Menu.h"

#include <algorithm>
#include <cmath>

namespace pcvr::interaction {

void Menu::setRows(std::vector<MenuRow> rows) {
    mRows = std::move(rows);
    mHighlighted = std::clamp(mHighlighted, 0, std::max(0, static_cast<int>(mRows.size()) - 1));
}

namespace {

/** The axis component's state after this frame: pushed (+-1) at `push`, back to 0 below
 *  `release`, so a thumb resting half way neither repeats nor flickers. */
int axisState(int state, float value, double push, double release) {
    if (!std::isfinite(value)) return 0;
    if (state == 0) return value >= push ? 1 : value <= -push ? -1 : 0;
    return std::abs(value) < release ? 0 : state;
}

int wrap(int i, int n) {
    return n > 0 ? ((i % n) + n) % n : 0;
}

}  // namespace

std::optional<MenuChoice> Menu::update(const hmd::FrameInput& in, std::optional<int> pointedRow) {
    const hmd::ControllerState& b = in.buttons[mSettings.hand];
    const auto held = [&](const std::vector<std::string>& keys, const char* k) {
        return std::find(keys.begin(), keys.end(), k) != keys.end();
    };
    const auto key = [&](const char* k) {
        return held(in.desktop.keysDown, k) && !held(mPrevKeys, k);
    };
    const bool toggle = (b.menu && !mPrevMenu) || key("M");
    const bool up = key("PAGE_UP");
    const bool down = key("PAGE_DOWN");
    const bool enter = key("ENTER");
    mPrevMenu = b.menu;
    mPrevKeys = in.desktop.keysDown;

    // Edges of the triggers and the axis, tracked while closed too, so that a trigger held
    // when the menu opens does not choose at once.
    const auto edge = [&](float value, bool& down) {
        const double v = std::isfinite(value) ? value : 0.0;
        if (!down && v >= mSettings.pushLevel) {
            down = true;
            return true;
        }
        if (down && v < mSettings.releaseLevel) down = false;
        return false;
    };
    const bool pulled = edge(b.trigger, mTriggerDown);
    const bool clicked = edge(in.buttons[mSettings.pointerHand].trigger, mPointerDown);
    if (!mPointerDown) mClickHeld = false;
    const int x = axisState(mAxisX, b.axis.x, mSettings.pushLevel, mSettings.releaseLevel);
    const int y = axisState(mAxisY, b.axis.y, mSettings.pushLevel, mSettings.releaseLevel);
    const int pushedX = x != mAxisX ? x : 0;
    const int pushedY = y != mAxisY ? y : 0;
    mAxisX = x;
    mAxisY = y;

    mPointed = false;
    if (toggle) {
        mOpen = !mOpen;
        return std::nullopt;
    }
    if (!mOpen || mRows.empty()) return std::nullopt;
    const int rows = static_cast<int>(mRows.size());
    if (pointedRow && *pointedRow >= 0 && *pointedRow < rows) {
        mPointed = true;
        mHighlighted = *pointedRow;
        const MenuRow& row = mRows[mHighlighted];
        if (clicked) mClickHeld = true;
        if (clicked && !row.values.empty())
            return MenuChoice{mHighlighted,
                              wrap(row.current + 1, static_cast<int>(row.values.size()))};
    }
    if (pushedY > 0 || up) mHighlighted = wrap(mHighlighted - 1, rows);
    if (pushedY < 0 || down) mHighlighted = wrap(mHighlighted + 1, rows);
    const int step = (pulled || pushedX > 0 || enter) ? 1 : pushedX < 0 ? -1 : 0;
    if (step == 0) return std::nullopt;
    const MenuRow& row = mRows[mHighlighted];
    if (row.values.empty()) return std::nullopt;
    const int n = static_cast<int>(row.values.size());
    return MenuChoice{mHighlighted, wrap(row.current + step, n)};
}

hmd::FrameInput Menu::withoutMenuInput(const hmd::FrameInput& in) const {
    if (!mOpen) return in;
    hmd::FrameInput out = in;
    hmd::ControllerState& b = out.buttons[mSettings.hand];
    const bool grip = b.grip;
    b = hmd::ControllerState{};
    b.grip = grip;
    if (mPointed || mClickHeld) out.buttons[mSettings.pointerHand].trigger = 0.0f;
    return out;
}

}  // namespace pcvr::interaction
