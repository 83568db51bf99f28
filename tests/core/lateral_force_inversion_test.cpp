// gnc::tilt_on_rising_branch_deg: the inversion of a sampled lateral-force curve that the descent
// and landing-burn steering use (core/lateral_force_inversion.h).
#include "core/lateral_force_inversion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

namespace touchdown::core::gnc {
namespace {

TEST(TiltOnRisingBranch, InvertsAMonotoneCurveLinearlyBetweenWholeDegrees) {
  auto linear = [](int d) { return 2.0 * d; };  // 2 units per degree
  EXPECT_DOUBLE_EQ(tilt_on_rising_branch_deg(linear, 20, 5.0), 2.5);
  EXPECT_DOUBLE_EQ(tilt_on_rising_branch_deg(linear, 20, 2.0), 1.0);
  EXPECT_DOUBLE_EQ(tilt_on_rising_branch_deg(linear, 20, 0.5), 0.25);  // between 0 (force 0) and 1 deg
  EXPECT_DOUBLE_EQ(tilt_on_rising_branch_deg(linear, 20, 100.0), 20.0);  // beyond the range: the limit
  EXPECT_DOUBLE_EQ(tilt_on_rising_branch_deg(linear, 20, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(tilt_on_rising_branch_deg(linear, 20, -3.0), 0.0);
  EXPECT_DOUBLE_EQ(tilt_on_rising_branch_deg(linear, 20, std::numeric_limits<double>::quiet_NaN()), 0.0);
}

TEST(TiltOnRisingBranch, HoldsThePeakOfAFirstBranchThatTurnsDown) {
  // Rises to 16 at 4 deg, falls through zero at 8 deg and grows negative: the shape of the
  // engine-first booster's nose-side force (mission_phases.md).
  auto peaked = [](int d) { return d * (8.0 - d); };
  EXPECT_DOUBLE_EQ(tilt_on_rising_branch_deg(peaked, 30, 10.0), 1.0 + 3.0 / 5.0);  // 7 at 1, 12 at 2
  EXPECT_DOUBLE_EQ(tilt_on_rising_branch_deg(peaked, 30, 16.0), 4.0);
  EXPECT_DOUBLE_EQ(tilt_on_rising_branch_deg(peaked, 30, 50.0), 4.0);  // more than the peak: the peak
  // A curve that starts the wrong way gives no tilt at all.
  EXPECT_DOUBLE_EQ(tilt_on_rising_branch_deg([](int d) { return -1.0 * d; }, 30, 5.0), 0.0);
}

TEST(TiltOnRisingBranch, IsContinuousAndMonotoneInTheWantedForce) {
  // Thrust 600 kN with an opposing aerodynamic force that grows faster than the tilt's sine: the
  // landing-burn curve T sin(th) - q L(th) at a high dynamic pressure, peaking inside the range.
  auto burn = [](int d) {
    const double th = d * std::numbers::pi / 180.0;
    return 600e3 * std::sin(th) - 30e3 * 40.0 * th * th;
  };
  double previous = 0.0;
  for (double need = 0.0; need <= 80e3; need += 500.0) {
    const double deg = tilt_on_rising_branch_deg(burn, 30, need);
    EXPECT_GE(deg, previous - 1e-12) << need;
    previous = deg;
  }
  EXPECT_GT(previous, 5.0);  // the branch peaks near 14 deg (600e3 cos th = 2.4e6 th)
  EXPECT_LT(previous, 15.0);
  // Exact at the samples and continuous across them (the inverse of a piecewise-linear rising
  // curve): 1 mN below or above each whole degree of the branch moves the tilt by < 1e-4 deg.
  for (int d = 1; d < static_cast<int>(previous); ++d) {
    EXPECT_NEAR(tilt_on_rising_branch_deg(burn, 30, burn(d)), d, 1e-9);
    EXPECT_NEAR(tilt_on_rising_branch_deg(burn, 30, burn(d) - 1e-3), d, 1e-4);
    EXPECT_NEAR(tilt_on_rising_branch_deg(burn, 30, burn(d) + 1e-3), d, 1e-4);
  }
}

}  // namespace
}  // namespace touchdown::core::gnc
