#pragma once
/// Cold-gas reaction control system over a batch of lanes (SoA): on/off thrusters with a minimum
/// on-time (minimum impulse bit) and their own nitrogen budget. Model, layout and sources:
/// docs/models/propulsion_mass.md.
///
/// Each thruster gives a constant force `thrust_n` along its unit direction (the force on the
/// vehicle, body axes) at its position while it fires; mass flow F / (Isp g0) per firing thruster
/// (Sutton & Biblarz, Rocket Propulsion Elements, 9th ed., eq. 2-5). The thrust is taken as
/// constant (vacuum value, as in the thesis: the RCS fires mostly outside the atmosphere), so no
/// pressure area is added.
///
/// Firing logic per step (GNC rate, branch-free over lanes), pulse-width modulated: a thruster's
/// command is the fraction of the step it fires, from the step's start (1: all of it; the loads
/// are held over the step, so a fraction d gives d times the force and the gas). A pulse lasts
/// at least `min_on_time_s`: a new one is lengthened to it, and one that ran to the end of the
/// previous step goes on for the rest of it. With commands of 0 and 1 and steps up to the minimum
/// on-time, a pulse is the whole steps it was before pulse-width modulation (session 20). When the
/// remaining gas cannot supply the step, every firing thruster of the lane is scaled by the same
/// fraction so the tank empties exactly; with an empty tank there is no thrust.
///
/// Validity: steady-state thrust (no valve rise/decay), blow-down pressure decay neglected
/// (regulated supply), constant Isp.
#include <Eigen/Core>

#include <vector>

#include "core/batch_state.h"
#include "core/propulsion.h"

namespace touchdown::core {

/// One RCS nozzle.
struct RcsThrusterConfig {
  Eigen::Vector3d p_BoThruster_B_m = Eigen::Vector3d::Zero();  ///< [m] position from Bo, body axes
  Eigen::Vector3d direction_B = Eigen::Vector3d::UnitX();      ///< unit direction of the force on the vehicle
};

/// The RCS: thrusters sharing one gas supply.
struct RcsConfig {
  double thrust_n = 2000.0;        ///< [N] per thruster (thesis: 2000 N per block)
  double isp_s = 70.0;             ///< [s] specific impulse (cold nitrogen, see docs)
  double min_on_time_s = 0.04;     ///< [s] minimum on-time of a pulse
  double propellant_kg = 400.0;    ///< [kg] gas loaded at start
  std::vector<RcsThrusterConfig> thrusters;

  /// The thesis layout: four blocks at x = `x_m` on radius `radius_m` at azimuths 0, -90, 180,
  /// 90 deg from +y_B toward +z_B (positions [39, 1.83, 0], [39, 0, -1.83], [39, -1.83, 0],
  /// [39, 0, 1.83] for the defaults), each with two opposed tangential nozzles: thruster 2b
  /// pushes along +t (t = x_B x radial, giving +roll), thruster 2b+1 along -t.
  static std::vector<RcsThrusterConfig> thesis_blocks(double x_m = 39.0, double radius_m = 1.83);
};

/// The RCS of a batch of lanes.
class Rcs {
 public:
  /// Every lane starts with `config.propellant_kg` of gas, all thrusters off. Throws
  /// std::logic_error for non-positive thrust or Isp, a negative minimum on-time or load, or no
  /// thrusters.
  Rcs(RcsConfig config, int n_lanes);

  const RcsConfig& config() const { return config_; }
  int n_thrusters() const { return n_thrusters_; }
  int n_lanes() const { return state_.n_lanes(); }
  int n_padded() const { return state_.n_padded(); }

  /// Command of thruster `j` per lane: the fraction of the coming step it fires, in [0, 1]
  /// (1 = the whole step, 0 = off; held until changed).
  double* command(int j) { return col(kCommand, j); }
  void set_command(int lane, int j, bool on);
  /// Fraction of the last step thruster `j` fired, per lane (its on-time over the step, times the
  /// empty-tank fraction).
  const double* firing(int j) const { return col(kFiring, j); }
  /// [kg] gas left per lane (writable for dispersions).
  double* propellant_kg() { return lane_.col(kPropellant); }
  const double* propellant_kg() const { return lane_.col(kPropellant); }
  /// [kg/s] gas flow of the last step per lane.
  const double* mass_flow_kgps() const { return lane_.col(kFlow); }
  /// [kg/s] flow of one firing thruster, thrust / (Isp g0).
  double thruster_mass_flow_kgps() const { return config_.thrust_n / (config_.isp_s * kStandardGravity_mps2); }

  /// Decides which thrusters fire over the step [t, t + dt_s] (commands, minimum on-time, gas
  /// left), ADDS their force, moment about the lane's centre of mass `cg` [m] and gas flow to
  /// `out` (held over the step), and draws the gas for the step.
  void step(double dt_s, const CgArrays& cg, const BodyLoadsView& out);

 private:
  enum Field : int { kCommand, kFiring, kOnTime, kNumFields };
  enum LaneCol : int { kPropellant, kFlow, kFraction, kNumLaneCols };
  double* col(int field, int j) const { return state_.col(field * n_thrusters_ + j); }

  RcsConfig config_;
  int n_thrusters_;
  BatchState state_;  ///< per thruster: command, firing fraction, on-time since ignition [s]
  BatchState lane_;   ///< per lane: gas [kg], flow [kg/s], supplied fraction of the demand
};

}  // namespace touchdown::core
