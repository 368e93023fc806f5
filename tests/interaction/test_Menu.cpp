// The menu's logic: opened by its hand's menu button or the desk key M, moved through and
// switched with the axis, the trigger and desk keys, once per push, and owning its hand's input
// only while open.

#include "interaction/Menu.h"

#include <gtest/gtest.h>

#include <cmath>

namespace pcvr::interaction {
namespace {

std::vector<MenuRow> rows() {
    return {{"tool", {"measure", "tape", "transform", "none"}, 0},
            {"points", {"square", "round", "paraboloid"}, 2},
            {"edl", {"off", "on"}, 0}};
}

/** A frame with the right hand's buttons b and desk keys. */
hmd::FrameInput frame(hmd::ControllerState b = {}, std::vector<std::string> keys = {}) {
    hmd::FrameInput in;
    in.buttons[hmd::kRightHand] = b;
    in.desktop.keysDown = std::move(keys);
    return in;
}

hmd::ControllerState axis(float x, float y) {
    hmd::ControllerState b;
    b.axis = {x, y};
    b.axisTouched = true;
    return b;
}

TEST(Menu, OpensAndClosesWithItsHandsMenuButtonOrKeyM) {
    Menu menu;
    menu.setRows(rows());
    EXPECT_FALSE(menu.isOpen());
    hmd::ControllerState pressed;
    pressed.menu = true;
    EXPECT_FALSE(menu.update(frame(pressed)));
    EXPECT_TRUE(menu.isOpen());
    EXPECT_FALSE(menu.update(frame(pressed)));  // held: once
    EXPECT_TRUE(menu.isOpen());
    menu.update(frame());
    menu.update(frame(pressed));
    EXPECT_FALSE(menu.isOpen());
    menu.update(frame({}, {"M"}));
    EXPECT_TRUE(menu.isOpen());
    menu.update(frame({}, {"M"}));
    EXPECT_TRUE(menu.isOpen());
    menu.update(frame({}, {}));
    menu.update(frame({}, {"M"}));
    EXPECT_FALSE(menu.isOpen());
    // The other hand's menu button is the tools' (it cycles the tool), not the menu's.
    hmd::FrameInput left;
    left.buttons[hmd::kLeftHand].menu = true;
    menu.update(left);
    EXPECT_FALSE(menu.isOpen());
}

TEST(Menu, ClosedItReadsNothingButTheOpenButton) {
    Menu menu;
    menu.setRows(rows());
    hmd::ControllerState b = axis(0.0f, -1.0f);
    b.trigger = 1.0f;
    EXPECT_FALSE(menu.update(frame(b, {"PAGE_DOWN", "ENTER"})));
    EXPECT_EQ(menu.highlighted(), 0);
    // Closed, the hand's input is locomotion's and the tools' as it is.
    EXPECT_EQ(menu.withoutMenuInput(frame(b)).buttons, frame(b).buttons);
}

TEST(Menu, TheAxisMovesOncePerPushAndTheTriggerChoosesTheNextValue) {
    Menu menu;
    menu.setRows(rows());
    hmd::ControllerState open;
    open.menu = true;
    menu.update(frame(open));
    ASSERT_TRUE(menu.isOpen());
    // Down, held for several frames: one row.
    for (int i = 0; i < 5; ++i) EXPECT_FALSE(menu.update(frame(axis(0.0f, -0.9f))));
    EXPECT_EQ(menu.highlighted(), 1);
    // Resting at 0.4 (between release 0.3 and push 0.5) does not push again.
    menu.update(frame(axis(0.0f, -0.4f)));
    menu.update(frame(axis(0.0f, -0.9f)));
    EXPECT_EQ(menu.highlighted(), 1);
    menu.update(frame(axis(0.0f, 0.0f)));
    menu.update(frame(axis(0.0f, -0.9f)));
    EXPECT_EQ(menu.highlighted(), 2);
    menu.update(frame(axis(0.0f, 0.0f)));
    menu.update(frame(axis(0.0f, -0.9f)));  // wraps to the top
    EXPECT_EQ(menu.highlighted(), 0);
    menu.update(frame(axis(0.0f, 0.0f)));
    menu.update(frame(axis(0.0f, 0.9f)));  // up wraps to the bottom
    EXPECT_EQ(menu.highlighted(), 2);
    menu.update(frame(axis(0.0f, 0.0f)));
    menu.update(frame(axis(0.0f, 0.9f)));
    EXPECT_EQ(menu.highlighted(), 1);
    menu.update(frame());
    // "points" is at paraboloid (2): the trigger wraps it to square, the axis left goes back.
    hmd::ControllerState pull;
    pull.trigger = 0.8f;
    EXPECT_EQ(menu.update(frame(pull)), (MenuChoice{1, 0}));
    EXPECT_FALSE(menu.update(frame(pull)));  // held: once
    pull.trigger = 0.4f;
    EXPECT_FALSE(menu.update(frame(pull)));  // above the release level: still held
    pull.trigger = 0.9f;
    EXPECT_FALSE(menu.update(frame(pull)));
    menu.update(frame());
    EXPECT_EQ(menu.update(frame(axis(-0.8f, 0.0f))), (MenuChoice{1, 1}));
    menu.update(frame());
    EXPECT_EQ(menu.update(frame(axis(0.8f, 0.0f))), (MenuChoice{1, 0}));
    // NaN axes and triggers (a broken runtime) push nothing.
    menu.update(frame());
    hmd::ControllerState nan = axis(std::nanf(""), std::nanf(""));
    nan.trigger = std::nanf("");
    EXPECT_FALSE(menu.update(frame(nan)));
    EXPECT_EQ(menu.highlighted(), 1);
}

TEST(Menu, DeskKeysMoveAndChoose) {
    Menu menu;
    menu.setRows(rows());
    menu.update(frame({}, {"M"}));
    menu.update(frame({}, {"PAGE_DOWN"}));
    menu.update(frame({}, {"PAGE_DOWN"}));  // held: once
    menu.update(frame({}, {}));
    menu.update(frame({}, {"PAGE_DOWN"}));
    EXPECT_EQ(menu.highlighted(), 2);
    EXPECT_EQ(menu.update(frame({}, {"PAGE_DOWN", "ENTER"})), (MenuChoice{2, 1}));
    menu.update(frame({}, {}));
    menu.update(frame({}, {"PAGE_UP"}));
    EXPECT_EQ(menu.highlighted(), 1);
}

TEST(Menu, ATriggerHeldWhenItOpensDoesNotChoose) {
    Menu menu;
    menu.setRows(rows());
    hmd::ControllerState b;
    b.trigger = 1.0f;
    menu.update(frame(b));
    b.menu = true;
    EXPECT_FALSE(menu.update(frame(b)));
    b.menu = false;
    EXPECT_FALSE(menu.update(frame(b)));
    EXPECT_TRUE(menu.isOpen());
}

TEST(Menu, OpenItOwnsItsHandsInputButTheGrip) {
    Menu menu;
    menu.setRows(rows());
    hmd::ControllerState open;
    open.menu = true;
    menu.update(frame(open));
    hmd::ControllerState b = axis(0.5f, 0.7f);
    b.trigger = 0.9f;
    b.grip = true;
    b.a = b.b = b.menu = b.axisClicked = true;
    hmd::FrameInput in = frame(b);
    in.buttons[hmd::kLeftHand].trigger = 0.7f;
    const hmd::FrameInput out = menu.withoutMenuInput(in);
    EXPECT_EQ(out.buttons[hmd::kRightHand].trigger, 0.0f);
    EXPECT_EQ(out.buttons[hmd::kRightHand].axis, glm::vec2(0.0f));
    EXPECT_FALSE(out.buttons[hmd::kRightHand].axisTouched);
    EXPECT_FALSE(out.buttons[hmd::kRightHand].menu || out.buttons[hmd::kRightHand].a ||
                 out.buttons[hmd::kRightHand].b || out.buttons[hmd::kRightHand].axisClicked);
    EXPECT_TRUE(out.buttons[hmd::kRightHand].grip);
    EXPECT_EQ(out.buttons[hmd::kLeftHand].trigger, 0.7f);  // the tool hand's stays
}

TEST(Menu, RowsReplacedKeepTheHighlightInRange) {
    Menu menu;
    menu.setRows(rows());
    menu.update(frame({}, {"M"}));
    menu.update(frame({}, {"PAGE_UP"}));
    EXPECT_EQ(menu.highlighted(), 2);
    menu.setRows({{"tool", {"measure"}, 0}});
    EXPECT_EQ(menu.highlighted(), 0);
    menu.setRows({});
    EXPECT_EQ(menu.highlighted(), 0);
    menu.update(frame({}, {"ENTER"}));  // nothing to choose: no crash, no choice
    EXPECT_FALSE(menu.update(frame({}, {})));
}

}  // namespace
}  // namespace pcvr::interaction

namespace pcvr::interaction {
namespace {

TEST(Menu, ThePointersRayHighlightsARowAndItsTriggerClicksIt) {
    Menu menu;  // the right hand holds it, the left (the tool's) points
    menu.setRows(rows());
    hmd::ControllerState open;
    open.menu = true;
    menu.update(frame(open));
    ASSERT_TRUE(menu.isOpen());
    // The ray on row 1 (points): highlighted; the left trigger chooses its next value.
    hmd::FrameInput in = frame();
    EXPECT_FALSE(menu.update(in, 1));
    EXPECT_EQ(menu.highlighted(), 1);
    EXPECT_TRUE(menu.pointed());
    in.buttons[hmd::kLeftHand].trigger = 1.0f;
    const auto choice = menu.update(in, 1);
    ASSERT_TRUE(choice);
    EXPECT_EQ(*choice, (MenuChoice{1, 0}));  // paraboloid -> square (wraps)
    // Held: once; and the tools do not see the click.
    EXPECT_FALSE(menu.update(in, 1));
    EXPECT_EQ(menu.withoutMenuInput(in).buttons[hmd::kLeftHand].trigger, 0.0f);
    // Moved off the panel with the trigger still held: still not the tools' until released.
    EXPECT_FALSE(menu.update(in, std::nullopt));
    EXPECT_FALSE(menu.pointed());
    EXPECT_EQ(menu.withoutMenuInput(in).buttons[hmd::kLeftHand].trigger, 0.0f);
    in.buttons[hmd::kLeftHand].trigger = 0.0f;
    menu.update(in, std::nullopt);
    in.buttons[hmd::kLeftHand].trigger = 1.0f;
    EXPECT_FALSE(menu.update(in, std::nullopt));  // off the panel: a pull is the tools'
    EXPECT_EQ(menu.withoutMenuInput(in).buttons[hmd::kLeftHand].trigger, 1.0f);
    // A row out of range points at nothing.
    in.buttons[hmd::kLeftHand].trigger = 0.0f;
    menu.update(in, 7);
    EXPECT_FALSE(menu.pointed());
    // Closed, the ray points at nothing.
    menu.update(frame(open));
    menu.update(frame());
    EXPECT_FALSE(menu.isOpen());
    in.buttons[hmd::kLeftHand].trigger = 1.0f;
    EXPECT_FALSE(menu.update(in, 0));
    EXPECT_FALSE(menu.pointed());
}

}  // namespace
}  // namespace pcvr::interaction
