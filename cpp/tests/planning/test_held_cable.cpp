#include <gtest/gtest.h>

#include <cmath>

#include "tetherplan/planning/held_cable.hpp"

using namespace tetherplan;

namespace {

// The tool at the origin, unturned: T at (-0.11, 0, 0), υ along -x.
HeldCable heldUnderBalancerAt(double bx, double bz) {
  HeldCable held;
  held.anchor = Eigen::Vector3d(bx, 0, bz);
  held.max_bend = M_PI;
  return held;
}

}  // namespace

TEST(HeldCable, TheFoldAtTheSliderIsBoundedOnlyWhenAsked) {
  const Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d slider = Eigen::Isometry3d::Identity();
  slider.translation() << -0.23, 0, 0;  // 0.12 m along υ from T
  std::vector<double> flat;
  const char* why = nullptr;
  // B 1 m above the tool's origin: S -> B = (0.23, 0, 1) against
  // T -> S = (-0.12, 0, 0), so the cable turns by acos(-0.23 / |S -> B|).
  HeldCable held = heldUnderBalancerAt(0.0, 1.0);
  const double fold = std::acos(-0.23 / std::sqrt(0.23 * 0.23 + 1.0));
  EXPECT_TRUE(heldCablePolyline(held, tool, slider, flat, why));
  ASSERT_EQ(flat.size(), 9u);
  held.max_fold = fold + 1e-9;
  EXPECT_TRUE(heldCablePolyline(held, tool, slider, flat, why));
  held.max_fold = fold - 1e-6;
  flat.clear();
  EXPECT_FALSE(heldCablePolyline(held, tool, slider, flat, why));
  EXPECT_STREQ(why, "the cable folds too far at the slider");
  EXPECT_TRUE(flat.empty());
  // B on along υ: no turn at all, within any bound.
  held = heldUnderBalancerAt(-1.0, 0.0);
  held.max_fold = 1e-3;
  EXPECT_TRUE(heldCablePolyline(held, tool, slider, flat, why));
}

TEST(HeldCable, TheSlidersHoleIsKeptAlongTheCableOnlyWhenAsked) {
  const Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  HeldCable held = heldUnderBalancerAt(-0.23, 1.0);  // B straight above S
  std::vector<double> flat;
  const char* why = nullptr;
  for (const double tilt_deg : {0.0, 20.0, 70.0, 110.0, 180.0}) {
    const double tilt = tilt_deg * M_PI / 180.0;
    Eigen::Isometry3d slider = Eigen::Isometry3d::Identity();
    slider.linear() = Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitY()).toRotationMatrix();  // z tilted off world z
    slider.translation() << -0.23, 0, 0;
    const std::vector<Eigen::Vector3d> cable{{-0.11, 0, 0}, {-0.23, 0, 0}, {-0.23, 0, 1.0}};
    const double expected = std::min(tilt, M_PI - tilt);  // the hole is the same either way along it
    EXPECT_NEAR(sliderTilt(slider, cable), expected, 1e-9) << tilt_deg;
    held.max_tilt = M_PI / 2;
    EXPECT_TRUE(heldCablePolyline(held, tool, slider, flat, why)) << tilt_deg;
    held.max_tilt = 30.0 * M_PI / 180.0;
    EXPECT_EQ(heldCablePolyline(held, tool, slider, flat, why), expected <= held.max_tilt) << tilt_deg;
  }
  EXPECT_STREQ(why, "the slider is held across the cable");
}
