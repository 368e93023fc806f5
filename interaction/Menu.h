#pragma once
// The menu panel held on the hand without the tool: rows of run-time settings (tool, measure
// mode, triangulation, locomotion, point primitive and size, post effects, saving), each with its
// values, opened, moved through and switched from that hand's controller, pointed at and clicked
// with the tool hand's ray, or from desk keys (docs/interaction.md).
// Pure logic: the session fills the rows from what it runs and applies what is chosen; render/
// draws the panel.

#include "hmd/Hmd.h"

#include <optional>
#include <string>
#include <vector>

namespace pcvr::interaction {

/** One row: a setting and its values, the current one highlighted. */
struct MenuRow {
    std::string label;                ///< "tool"
    std::vector<std::string> values;  ///< "measure", "tape"...; at least one
    int current = 0;                  ///< index into values
};

/** A value chosen this frame: row `row` is to become values[value]. */
struct MenuChoice {
    int row = 0;
    int value = 0;
    friend bool operator==(const MenuChoice&, const MenuChoice&) = default;
};

struct MenuSettings {
    /** The controller that opens and works the menu (the one without the tool). */
    int hand = hmd::kRightHand;
    /** The controller whose ray points at rows and whose trigger clicks them (the tool's). */
    int pointerHand = hmd::kLeftHand;
    double pushLevel = 0.5;     ///< axis deflection or trigger pull that counts as a push
    double releaseLevel = 0.3;  ///< below it the axis or trigger counts as released
};

/** Menu state between frames. Not thread-safe.
 *
 *  The hand's menu button or the desk key M opens and closes it. While open: the thumbstick or
 *  touchpad pushed up or down (past pushLevel, once per push) or the desk keys PAGE_UP and
 *  PAGE_DOWN move the highlight (wrapping); the trigger, the axis pushed right or ENTER choose
 *  the highlighted row's next value, the axis pushed left its previous one (wrapping). While
 *  closed nothing but the open button and key is read. */
class Menu {
  public:
    explicit Menu(MenuSettings settings = {}) : mSettings(settings) {}

    /** The rows as the session runs them now (called each frame before update()); the
     *  highlight keeps its index, clamped to the rows. */
    void setRows(std::vector<MenuRow> rows);
    /** Steps one frame; the value chosen this frame, if any. pointedRow: the row the pointer
     *  hand's ray meets this frame (nullopt: none, or the panel is not hit). */
    std::optional<MenuChoice> update(const hmd::FrameInput& in,
                                     std::optional<int> pointedRow = std::nullopt);

    bool isOpen() const { return mOpen; }
    int highlighted() const { return mHighlighted; }
    const std::vector<MenuRow>& rows() const { return mRows; }
    const MenuSettings& settings() const { return mSettings; }

    /** Whether the pointer hand's ray was on a row at the last update(). */
    bool pointed() const { return mPointed; }

    /** in without what the menu reads of its hand (trigger, axis, menu, a, b; the grip stays)
     *  while the menu is open, and without the pointer hand's trigger while its ray is on the
     *  panel (and until a trigger pulled there is released), so locomotion and the tools never
     *  act on a menu push or click; in itself while closed. */
    hmd::FrameInput withoutMenuInput(const hmd::FrameInput& in) const;

  private:
    MenuSettings mSettings;
    std::vector<MenuRow> mRows;
    bool mOpen = false;
    int mHighlighted = 0;
    bool mPrevMenu = false;
    bool mTriggerDown = false;
    bool mPointerDown = false;  ///< the pointer hand's trigger
    bool mPointed = false;
    bool mClickHeld = false;  ///< the pointer's trigger, pulled on a row, is not yet released
    int mAxisX = 0;           ///< -1, 0, 1: the axis is pushed left, centred, right
    int mAxisY = 0;
    std::vector<std::string> mPrevKeys;
};

}  // namespace pcvr::interaction
