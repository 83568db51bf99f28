#include "core/rcs.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <vector>

namespace touchdown::core {
namespace {

// Sums of a few products of O(1e3) N and O(10) m: rounding only.
constexpr double kLoadTol = 1e-9;

RcsConfig thesis_rcs() {
  RcsConfig c;
  c.thrusters = RcsConfig::thesis_blocks();
  return c;
}

struct Cg {
  std::vector<double> x, y, z;
  Cg(int n, double cx) : x(n, cx), y(n, 0.0), z(n, 0.0) {}
  CgArrays arrays() const { return {x.data(), y.data(), z.data()}; }
};

// Loads of one step with the given thrusters commanded on in lane 0.
BodyLoads one_step(Rcs& rcs, const std::vector<int>& on, double dt, double x_cg = 20.0) {
  for (int j = 0; j < rcs.n_thrusters(); ++j) rcs.set_command(0, j, false);
  for (int j : on) rcs.set_command(0, j, true);
  BodyLoads loads(rcs.n_lanes());
  loads.zero();
  rcs.step(dt, Cg(rcs.n_padded(), x_cg).arrays(), loads.view());
  return loads;
}

Eigen::Vector3d force(const BodyLoads& l) {
  const BodyLoadsView v = l.view();
  return {v.force_B_n[0][0], v.force_B_n[1][0], v.force_B_n[2][0]};
}
Eigen::Vector3d moment(const BodyLoads& l) {
  const BodyLoadsView v = l.view();
  return {v.moment_B_nm[0][0], v.moment_B_nm[1][0], v.moment_B_nm[2][0]};
}

TEST(Rcs, ThesisBlocksSitAtTheTabulatedPositionsWithTangentialNozzles) {
  const auto t = RcsConfig::thesis_blocks();
  ASSERT_EQ(t.size(), 8u);
  // booster_parameters.md: [39, 1.83, 0], [39, 0, -1.83], [39, -1.83, 0], [39, 0, 1.83].
  const Eigen::Vector3d blocks[4] = {{39, 1.83, 0}, {39, 0, -1.83}, {39, -1.83, 0}, {39, 0, 1.83}};
  for (int b = 0; b < 4; ++b) {
    for (int k = 0; k < 2; ++k) {
      const auto& th = t[static_cast<std::size_t>(2 * b + k)];
      EXPECT_EQ(th.p_BoThruster_B_m, blocks[b]) << b;
      EXPECT_NEAR(th.direction_B.norm(), 1.0, 1e-15);
      const Eigen::Vector3d radial(0.0, th.p_BoThruster_B_m.y(), th.p_BoThruster_B_m.z());
      EXPECT_NEAR(th.direction_B.dot(radial), 0.0, 1e-15);  // tangential
      // +t nozzles (even index) give a positive roll moment: (radial x direction).x > 0.
      EXPECT_GT(radial.cross(th.direction_B).x() * (k == 0 ? 1.0 : -1.0), 0.0);
      EXPECT_EQ(th.direction_B.x(), 0.0);
    }
    EXPECT_EQ(t[static_cast<std::size_t>(2 * b)].direction_B, -t[static_cast<std::size_t>(2 * b + 1)].direction_B);
  }
}

TEST(Rcs, SingleThrusterForceAndMomentAboutTheCg) {
  Rcs rcs(thesis_rcs(), 1);
  // Thruster 0: block at (39, 1.83, 0), force +z. r = (19, 1.83, 0), M = r x F = (1.83 F, -19 F, 0).
  const BodyLoads l = one_step(rcs, {0}, 0.1);
  EXPECT_NEAR((force(l) - Eigen::Vector3d(0, 0, 2000)).norm(), 0.0, kLoadTol);
  EXPECT_NEAR((moment(l) - Eigen::Vector3d(1.83 * 2000, -19 * 2000, 0)).norm(), 0.0, kLoadTol);
}

TEST(Rcs, OpposedBlockPairsGivePureRollPitchAndYaw) {
  Rcs rcs(thesis_rcs(), 1);
  // +t on the +y block and +t on the -y block: forces +z and -z, pure +roll 2 * 1.83 * 2000.
  BodyLoads l = one_step(rcs, {0, 4}, 0.1);
  EXPECT_NEAR(force(l).norm(), 0.0, kLoadTol);
  EXPECT_NEAR((moment(l) - Eigen::Vector3d(2 * 1.83 * 2000, 0, 0)).norm(), 0.0, kLoadTol);
  // +z forces on both y blocks (thrusters 0 and 5): pure pitch, nose down (-y moment), 2 F r_x.
  l = one_step(rcs, {0, 5}, 0.1);
  EXPECT_NEAR((force(l) - Eigen::Vector3d(0, 0, 4000)).norm(), 0.0, kLoadTol);
  EXPECT_NEAR((moment(l) - Eigen::Vector3d(0, -2 * 19 * 2000, 0)).norm(), 0.0, kLoadTol);
  // +y forces on both z blocks (thrusters 2 and 7): pure yaw, +z moment r_x F_y.
  l = one_step(rcs, {2, 7}, 0.1);
  EXPECT_NEAR((force(l) - Eigen::Vector3d(0, 4000, 0)).norm(), 0.0, kLoadTol);
  EXPECT_NEAR((moment(l) - Eigen::Vector3d(0, 0, 2 * 19 * 2000)).norm(), 0.0, kLoadTol);
}

TEST(Rcs, ShortCommandStillFiresForTheMinimumOnTime) {
  RcsConfig c = thesis_rcs();
  c.min_on_time_s = 0.04;
  Rcs rcs(c, 1);
  const double dt = 0.01;
  double impulse = 0.0;
  impulse += force(one_step(rcs, {3}, dt)).norm() * dt;  // commanded for one step only
  for (int k = 0; k < 10; ++k) impulse += force(one_step(rcs, {}, dt)).norm() * dt;
  EXPECT_NEAR(impulse, 2000.0 * 0.04, 1e-9);  // minimum impulse bit F t_min
  EXPECT_NEAR(rcs.propellant_kg()[0], 400.0 - 0.04 * rcs.thruster_mass_flow_kgps(), 1e-12);

  // Steps longer than the minimum on-time: one step.
  Rcs coarse(c, 1);
  double coarse_impulse = force(one_step(coarse, {3}, 0.1)).norm() * 0.1;
  coarse_impulse += force(one_step(coarse, {}, 0.1)).norm() * 0.1;
  EXPECT_NEAR(coarse_impulse, 2000.0 * 0.1, 1e-9);

  // A held command fires for as long as it is held.
  Rcs held(c, 1);
  double held_impulse = 0.0;
  for (int k = 0; k < 7; ++k) held_impulse += force(one_step(held, {3}, dt)).norm() * dt;
  for (int k = 0; k < 7; ++k) held_impulse += force(one_step(held, {}, dt)).norm() * dt;
  EXPECT_NEAR(held_impulse, 2000.0 * 0.07, 1e-9);
}

TEST(Rcs, AFractionalCommandFiresThatFractionOfTheStepAtLeastTheMinimumOnTime) {
  // Pulse-width modulation (session 20): a command d in [0, 1] fires the first d of the step; the
  // loads are held over the step, so the step's force and gas are d times a whole step's.
  RcsConfig c = thesis_rcs();
  c.min_on_time_s = 0.04;
  const double mdot = c.thrust_n / (c.isp_s * 9.80665);
  const auto fire = [](Rcs& rcs, double command, double dt) {
    rcs.command(3)[0] = command;
    BodyLoads loads(rcs.n_lanes());
    loads.zero();
    rcs.step(dt, Cg(rcs.n_padded(), 20.0).arrays(), loads.view());
    return loads;
  };
  Rcs rcs(c, 1);
  const BodyLoads l = fire(rcs, 0.3, 1.0);
  EXPECT_NEAR(force(l).norm(), 0.3 * 2000.0, 1e-9);
  EXPECT_DOUBLE_EQ(rcs.firing(3)[0], 0.3);
  EXPECT_NEAR(rcs.propellant_kg()[0], 400.0 - 0.3 * mdot, 1e-12);
  EXPECT_NEAR(l.view().mass_flow_out_kgps[0], 0.3 * mdot, 1e-12);
  // That pulse ended inside its step: with the command off, the next step does not fire.
  EXPECT_EQ(force(fire(rcs, 0.0, 1.0)).norm(), 0.0);

  // A command shorter than the minimum on-time fires for the minimum on-time.
  Rcs brief(c, 1);
  EXPECT_NEAR(force(fire(brief, 0.01, 1.0)).norm() * 1.0, 2000.0 * 0.04, 1e-9);

  // A pulse that ran to the end of its step (0.03 s steps) goes on for the rest of the minimum
  // on-time only: 0.01 s of the next step. (Before, it fired the whole next step.)
  Rcs running(c, 1);
  double impulse = force(fire(running, 1.0, 0.03)).norm() * 0.03;
  impulse += force(fire(running, 0.0, 0.03)).norm() * 0.03;
  impulse += force(fire(running, 0.0, 0.03)).norm() * 0.03;
  EXPECT_NEAR(impulse, 2000.0 * 0.04, 1e-9);

  // A fraction asked while a pulse is running: the longer of the two.
  Rcs both(c, 1);
  double both_impulse = force(fire(both, 1.0, 0.03)).norm() * 0.03;
  both_impulse += force(fire(both, 0.5, 0.03)).norm() * 0.03;
  EXPECT_NEAR(both_impulse, 2000.0 * 0.045, 1e-9);
}

TEST(Rcs, GasFlowMatchesIspAndIsReportedAsMassFlowOut) {
  Rcs rcs(thesis_rcs(), 1);
  const double mdot = 2000.0 / (70.0 * 9.80665);  // F / (Isp g0)
  EXPECT_NEAR(rcs.thruster_mass_flow_kgps(), mdot, 1e-15);
  const BodyLoads l = one_step(rcs, {0, 4}, 0.5);
  EXPECT_NEAR(l.view().mass_flow_out_kgps[0], 2 * mdot, 1e-12);
  EXPECT_NEAR(rcs.mass_flow_kgps()[0], 2 * mdot, 1e-12);
  EXPECT_NEAR(rcs.propellant_kg()[0], 400.0 - 2 * mdot * 0.5, 1e-12);
}

TEST(Rcs, EmptiesExactlyAndGivesNoThrustWhenEmpty) {
  RcsConfig c = thesis_rcs();
  c.propellant_kg = 1.0;
  Rcs rcs(c, 1);
  const double dt = 0.1;
  double impulse = 0.0, drawn = 0.0;
  for (int k = 0; k < 20; ++k) {
    const BodyLoads l = one_step(rcs, {0, 1}, dt);  // opposed pair: impulse from the firing fractions
    impulse += 2000.0 * (rcs.firing(0)[0] + rcs.firing(1)[0]) * dt;
    drawn += l.view().mass_flow_out_kgps[0] * dt;
  }
  EXPECT_EQ(rcs.propellant_kg()[0], 0.0);
  EXPECT_NEAR(drawn, 1.0, 1e-12);
  // Total impulse of 1 kg of gas: m Isp g0.
  EXPECT_NEAR(impulse, 1.0 * 70.0 * 9.80665, 1e-9);
  const BodyLoads after = one_step(rcs, {0}, dt);
  EXPECT_EQ(force(after).norm(), 0.0);
  EXPECT_EQ(after.view().mass_flow_out_kgps[0], 0.0);
}

TEST(Rcs, LanesAreIndependent) {
  constexpr int kLanes = 12;
  auto run = [](bool perturb) {
    Rcs rcs(thesis_rcs(), kLanes);
    Cg cg(rcs.n_padded(), 20.0);
    BodyLoads loads(kLanes);
    for (int k = 0; k < 30; ++k) {
      for (int lane = 0; lane < kLanes; ++lane)
        for (int j = 0; j < 8; ++j) rcs.set_command(lane, j, ((k + lane + j) % 5) == 0);
      if (perturb) rcs.set_command(4, 6, true);
      loads.zero();
      rcs.step(0.01, cg.arrays(), loads.view());
    }
    std::vector<double> out;
    for (int c = 0; c < loads.data().n_states(); ++c)
      for (int lane = 0; lane < kLanes; ++lane) out.push_back(loads.data().at(c, lane));
    for (int lane = 0; lane < kLanes; ++lane) out.push_back(rcs.propellant_kg()[lane]);
    return out;
  };
  const auto a = run(false), b = run(true);
  bool lane4_differs = false;
  for (std::size_t j = 0; j < a.size(); ++j) {
    if (j % kLanes == 4) {
      lane4_differs = lane4_differs || a[j] != b[j];
    } else {
      EXPECT_EQ(a[j], b[j]) << j;
    }
  }
  EXPECT_TRUE(lane4_differs);
}

}  // namespace
}  // namespace touchdown::core
