#pragma once
/// Main-engine cluster of the booster: nine Merlin-1D-like engines (centre + ring of 8, the
/// "octaweb"), each with throttle and pitch/yaw gimbal actuators, start-up and shut-down
/// transients and a failed state, over a batch of lanes in structure-of-arrays form.
/// Model description, sources and validity: docs/models/propulsion_mass.md.
///
/// Thrust (thesis eq. 4.1; Sutton & Biblarz, Rocket Propulsion Elements, 9th ed., eq. 2-14):
///   F = mdot v_e + A_e (p_e - p_a)
/// split into a vacuum part mdot v_e + A_e p_e, which this model adds to the external force, and
/// the ambient part -p_a A_e, which the rigid-body derivative adds from the per-lane "pressure
/// area" (sum of A_e times the thrust direction) with p_a at the lane's altitude at every RK stage.
///
/// Thrust direction (thesis eq. 4.2, signs verified): the force on the vehicle of an undeflected
/// engine is along +x_B; with pitch gimbal angle d_theta and yaw gimbal angle d_psi,
///   u_B = (cos d_theta cos d_psi, -cos d_theta sin d_psi, sin d_theta) = R_z(-d_psi) R_y(-d_theta) e_x.
/// Convention: for an engine aft of the centre of mass, a positive pitch gimbal angle produces a
/// positive (nose-up, +y_B) pitching moment and a positive yaw gimbal angle a positive (+z_B)
/// yawing moment. The force acts at the engine's gimbal point; moments are about each lane's Bcm.
///
/// Actuators (throttle, gimbal pitch, gimbal yaw): first-order lag with time constant tau and a
/// rate limit r, d(y)/dt = sat((u - y) / tau, -r, r), integrated exactly over a step for a command
/// u held over the step. Per-lane dispersions of the actuators: a scale on the throttle and on the
/// gimbal time constant (tau = scale * tau_config, rate limits unchanged), and a per-engine gimbal
/// bias b (actuator null offset): the gimbal actuator drives toward u = clamp(command + b,
/// -gimbal_max, +gimbal_max), so a biased actuator sits at command + b in the steady state and
/// saturates at a command of +-gimbal_max - b; the reported gimbal position is the actuator's.
/// The thrust misalignment (engine alignment error) is separate: a fixed offset of the thrust line
/// added after the actuator, d_theta = gimbal position + misalignment, never clamped. Run level s in [0, 1] (start/stop transient): first-order toward 1 (on)
/// or 0 (off) with separate start-up and shut-down time constants, exact over the step. A failed
/// engine has s = 0 at once and gives no thrust and no flow until the failure is cleared.
///
/// Time stepping: loads (add_loads(cg, out, dt)) are held over a step at the step means of the run
/// level, throttle and gimbal positions under the commands held over the step (exact means of the
/// exact actuator solutions, below); advance(dt) then moves the states to the end of the step.
/// Held at the start-of-step state instead (a zero-order hold, add_loads with dt = 0), a shut-down
/// gives a step-dependent tail-off impulse: a left Riemann sum of exp(-t / tau), 10 % more than
/// the exact tau at 0.04 s steps for tau = 0.2 s, 27 % more at 0.1 s; and the thrust direction lags
/// the gimbal by half a step. An ignition switch (a shut-down or a start-up) may be scheduled inside
/// a step (ignition_switch_after_s): the run level then follows the present command's law until that
/// instant and the other's after it, so an engine cut-off or ignition does not have to fall on a
/// step boundary. The loops are branch-free over lanes
/// (one per engine) and vectorise; lanes with a shut-down inside the step are fixed up after.
///
/// Validity: steady-state engine performance scaled by flow; flow separation in the nozzle at
/// low throttle near sea level is not modelled; thrust transients are first-order fits, not a
/// start-sequence model; gimbal angles up to the configured limit (5 deg).
#include <Eigen/Core>

#include <array>
#include <vector>

#include "core/batch_state.h"

namespace touchdown::core {

/// [m/s^2] standard gravity (CGPM 1901; NIST SP 330), used to turn a specific impulse into an
/// exhaust velocity.
inline constexpr double kStandardGravity_mps2 = 9.80665;

/// Non-owning per-lane arrays into which effector models ADD their loads for one step.
/// Force [N] and moment about Bcm [N m] in body axes, "pressure area" [m^2] and "pressure moment"
/// [m^3] (the rigid-body derivative adds F += -p_a * area, M += -p_a * moment), and mass flow out
/// of the vehicle [kg/s]. Every pointer must be valid for `n` lanes.
struct BodyLoadsView {
  std::array<double*, 3> force_B_n{};
  std::array<double*, 3> moment_B_nm{};
  std::array<double*, 3> pressure_area_B_m2{};
  std::array<double*, 3> pressure_moment_B_m3{};
  double* mass_flow_out_kgps = nullptr;
  int n = 0;
};

/// Owning storage for BodyLoadsView (13 per-lane arrays), e.g. for tests or to sum several
/// models before copying into the dynamics.
class BodyLoads {
 public:
  explicit BodyLoads(int n_lanes) : data_(n_lanes, 13) {}
  /// View over all padded lanes.
  BodyLoadsView view() const;
  /// Sets every array to zero.
  void zero() const;
  const BatchState& data() const { return data_; }

 private:
  BatchState data_;
};

/// Per-lane centre of mass: p_BoBcm_B_m[axis][lane] [m], body axes.
using CgArrays = std::array<const double*, 3>;

/// Performance and actuator parameters shared by all engines of a cluster.
/// Defaults: thesis Appendix A (A_e, p_e, v_e, mdot, 40 % minimum throttle, 5 deg gimbal);
/// actuator and transient constants are engineering choices (docs/models/propulsion_mass.md).
struct EngineConfig {
  double exit_area_m2 = 1.227185;         ///< [m^2] nozzle exit area A_e
  double exit_pressure_pa = 84424.0;      ///< [Pa] nozzle exit static pressure p_e at 100 % throttle
  double exhaust_velocity_mps = 3000.0;   ///< [m/s] effective exhaust velocity v_e
  double mass_flow_max_kgps = 273.6;      ///< [kg/s] propellant flow at 100 % throttle
  double throttle_min = 0.4;              ///< minimum throttle when running, fraction of full flow
  double throttle_max = 1.0;              ///< maximum throttle
  double throttle_time_constant_s = 0.1;  ///< [s] throttle actuator lag
  double throttle_rate_max_ps = 1.0;      ///< [1/s] throttle slew limit (fraction of full per second)
  double gimbal_max_rad = 5.0 * 3.14159265358979323846 / 180.0;        ///< [rad] per axis
  double gimbal_rate_max_radps = 15.0 * 3.14159265358979323846 / 180.0;  ///< [rad/s] per axis
  double gimbal_time_constant_s = 0.05;   ///< [s] gimbal actuator lag
  double startup_time_constant_s = 0.5;   ///< [s] run-level rise (ignition to full: ~3 tau)
  double shutdown_time_constant_s = 0.2;  ///< [s] run-level decay (tail-off)
  /// true: p_e scales with throttle (p_e/p_c is fixed by the nozzle area ratio and p_c is
  /// proportional to flow; Sutton & Biblarz sec. 3.3); false: p_e constant (thesis).
  bool exit_pressure_scales_with_throttle = true;
};

/// Geometry and parameters of an engine cluster.
struct EngineClusterConfig {
  EngineConfig engine;
  /// [m] gimbal point of each engine from the body origin Bo, body axes; engine 0 first.
  std::vector<Eigen::Vector3d> p_BoGimbal_B_m;

  /// Octaweb layout: engine 0 on the axis, `n_ring` engines equally spaced on a circle of radius
  /// `ring_radius_m` in the gimbal plane x = `gimbal_x_m`, engine k (1..n_ring) at azimuth
  /// `ring_phase_rad` + (k - 1) 2 pi / n_ring measured from +y_B toward +z_B.
  static EngineClusterConfig octaweb(const EngineConfig& engine, double gimbal_x_m, double ring_radius_m,
                                     int n_ring = 8, double ring_phase_rad = 0.0);
};

/// Rate-limited first-order lag advanced exactly over a step of length `dt_s` with the input
/// `target` held: dy/dt = sat((target - y) / tau_s, -rate_max, rate_max). Returns y(dt).
/// Branch-free (usable in vectorised loops). Preconditions: tau_s > 0, rate_max > 0, dt_s >= 0.
double rate_limited_lag_step(double y, double target, double tau_s, double rate_max, double dt_s);

/// The engine cluster over `n_lanes` lanes: commands, actuator states, failures and loads.
/// All per-lane arrays have n_padded() entries (lane i at index i); padded lanes are computed
/// like real ones and never reported.
class EngineCluster {
 public:
  /// Allocates all state; every engine starts off (run level 0), throttle at the minimum,
  /// gimbals centred, not failed. Throws std::logic_error on an empty cluster or bad constants.
  EngineCluster(EngineClusterConfig config, int n_lanes);

  int n_engines() const { return n_engines_; }
  int n_lanes() const { return state_.n_lanes(); }
  int n_padded() const { return state_.n_padded(); }
  const EngineClusterConfig& config() const { return config_; }

  // Commands, written by guidance/control per lane (held until changed).
  /// Ignition command of engine `e` per lane: 1 = run, 0 = shut down.
  double* ignition_command(int e) { return col(kCmdOn, e); }
  /// Throttle command per lane, fraction of full flow; clamped to [throttle_min, throttle_max].
  double* throttle_command(int e) { return col(kCmdThrottle, e); }
  /// [rad] Gimbal commands per lane; clamped to +-gimbal_max_rad.
  double* gimbal_pitch_command_rad(int e) { return col(kCmdPitch, e); }
  double* gimbal_yaw_command_rad(int e) { return col(kCmdYaw, e); }
  /// [s] Scheduled ignition switch of engine `e` per lane, seconds after the start of the next
  /// step (0: none): the ignition command flips at that instant (1 -> 0, a shut-down; 0 -> 1, a
  /// start-up), inside the step or a later one. add_loads(dt) and advance() follow it; advance()
  /// applies the flip and clears it. Writing the ignition command does not clear it.
  double* ignition_switch_after_s(int e) { return col(kCmdSwitchAfter, e); }
  /// Sets all four commands of one engine in one lane.
  void set_command(int lane, int e, bool on, double throttle, double pitch_rad, double yaw_rad);
  /// Marks engine `e` of lane `lane` failed (no thrust, no flow, run level 0) or clears the failure.
  void set_failed(int lane, int e, bool failed);
  /// Per-lane performance dispersions of engine `e` (defaults 1, 1, 0, 0): mass-flow scale (thrust
  /// and flow scale together), exhaust-velocity scale (specific impulse), and the fixed thrust
  /// misalignment [rad] added to the pitch and yaw gimbal positions (engine alignment error).
  double* flow_scale(int e) { return col(kFlowScale, e); }
  double* exhaust_velocity_scale(int e) { return col(kVeScale, e); }
  double* misalignment_pitch_rad(int e) { return col(kBiasPitch, e); }
  double* misalignment_yaw_rad(int e) { return col(kBiasYaw, e); }
  /// [rad] Per-lane gimbal bias of engine `e` (default 0): actuator null offset added to the pitch
  /// and yaw gimbal commands before the +-gimbal_max_rad clamp (see the file comment).
  double* gimbal_bias_pitch_rad(int e) { return col(kGimbalBiasPitch, e); }
  double* gimbal_bias_yaw_rad(int e) { return col(kGimbalBiasYaw, e); }
  /// Per-lane scale (default 1, > 0) of the throttle actuator time constant of every engine of
  /// the lane: tau = scale * throttle_time_constant_s.
  double* throttle_time_constant_scale() { return lane_.col(kThrottleTauScale); }
  /// Per-lane scale (default 1, > 0) of the gimbal actuator time constant (pitch and yaw, every
  /// engine of the lane): tau = scale * gimbal_time_constant_s.
  double* gimbal_time_constant_scale() { return lane_.col(kGimbalTauScale); }
  /// Copies the actuator states and dispersions into padding lanes from lane `from` (as
  /// BatchState::fill_padding_from).
  void fill_padding_from(int from);

  // Actuator and engine state per lane.
  const double* throttle(int e) const { return col(kThrottle, e); }          ///< actuator position
  const double* run_level(int e) const { return col(kRunLevel, e); }         ///< 0 off .. 1 running
  const double* gimbal_pitch_rad(int e) const { return col(kPitch, e); }     ///< [rad]
  const double* gimbal_yaw_rad(int e) const { return col(kYaw, e); }         ///< [rad]
  const double* failed(int e) const { return col(kFailed, e); }              ///< 1 failed, 0 healthy
  /// [kg/s] propellant flow of engine e from the last add_loads().
  const double* mass_flow_kgps(int e) const { return col(kMassFlow, e); }
  /// [N] vacuum thrust mdot v_e + A_e p_e of engine e from the last add_loads().
  const double* thrust_vacuum_n(int e) const { return col(kThrustVac, e); }
  /// [m^2] effective exit area (A_e times run level) of engine e from the last add_loads().
  const double* pressure_area_m2(int e) const { return col(kPressureArea, e); }
  /// [kg/s] total propellant flow of all engines per lane, from the last add_loads().
  const double* total_mass_flow_kgps() const { return scratch_.col(kTotalFlow); }

  /// [N] thrust magnitude of engine e in `lane` at ambient pressure `p_ambient_pa` [Pa] from the
  /// current actuator state (run level, throttle, failure): s (k mdot v_e + A_e (p_e - p_a)).
  double thrust_n(int e, int lane, double p_ambient_pa) const;
  /// [N] thrust of engine e in `lane` running at full throttle at ambient pressure `p_ambient_pa`
  /// (with the lane's performance scales), whatever its present state.
  double full_thrust_n(int e, int lane, double p_ambient_pa) const;

  /// Computes each engine's flow, vacuum thrust and thrust direction and ADDS, per lane, force,
  /// moment about the lane's centre of mass `cg` [m], pressure area, pressure moment and mass flow
  /// to `out` (out.n lanes, <= n_padded()). With `dt_s` > 0 they are the loads to hold over the
  /// coming step of that length: from the step means of the run level, throttle and gimbal
  /// positions under the present commands (and a scheduled ignition switch), the values advance(dt_s)
  /// integrates exactly; with `dt_s` = 0, from the present actuator states.
  void add_loads(const CgArrays& cg, const BodyLoadsView& out, double dt_s = 0.0);

  /// Advances run levels and actuators over `dt_s` under the current commands (exact for
  /// commands held over the step), applying an ignition switch scheduled inside the step. Failed
  /// engines stay at run level 0.
  void advance(double dt_s);

  /// Gimbal allocation: sets the gimbal commands of every engine in every lane so that the
  /// engines' moment about `cg` approaches the desired body moment `moment_des_B_nm` [N m]
  /// (roll about x_B by differential gimbal of the ring, pitch, yaw), using each engine's current
  /// thrust at ambient pressure `p_ambient_pa` (per lane) and the small-angle moment model
  ///   M = M0 + B u,  u = (d_theta_j, d_psi_j),  dM/d d_theta_j = T_j (r_yj, -r_xj, 0),
  ///   dM/d d_psi_j = T_j (r_zj, 0, -r_xj),  r_j = p_BoGimbal_j - p_BoBcm,
  /// where M0 is the moment at zero gimbal (trimmed out too). Minimum-norm solution
  /// u = B^T (B B^T + lambda I)^-1 dM, computed separately for pitch/yaw and roll; saturation at
  /// +-gimbal_max_rad first scales the pitch/yaw part, then fits as much roll as remains (pitch and
  /// yaw take priority). Writes the moment the allocation predicts (small-angle model) to
  /// `moment_achieved_B_nm` if its pointers are non-null. Vectorised over lanes (GNC rate).
  void allocate_gimbals(const CgArrays& cg, const std::array<const double*, 3>& moment_des_B_nm,
                        const double* p_ambient_pa, const std::array<double*, 3>& moment_achieved_B_nm);

 private:
  // Per-engine fields, stored as component field * n_engines + engine.
  enum Field : int {
    kCmdOn, kCmdThrottle, kCmdPitch, kCmdYaw, kThrottle, kRunLevel, kPitch, kYaw, kFailed,
    kMassFlow, kThrustVac, kPressureArea, kFlowScale, kVeScale, kBiasPitch, kBiasYaw, kGimbalBiasPitch,
    kGimbalBiasYaw, kCmdSwitchAfter, kNumFields
  };
  // Per-lane (not per-engine) dispersions.
  enum LaneCol : int { kThrottleTauScale, kGimbalTauScale, kNumLaneCols };
  // Per-lane scratch components.
  enum Scratch : int {
    kCosPitch, kSinPitch, kCosYaw, kSinYaw, kTotalFlow, kLagTarget, kLagError, kLagDecay, kPitchEff, kYawEff, kZero,
    kLagTLin, kMeanThrottle, kMeanRun, kNumScratch
  };
  double* col(int field, int e) const { return state_.col(field * n_engines_ + e); }
  /// y <- rate_limited_lag_step(y, clamp(command + bias, lo, hi), tau_s * tau_scale, ...) for lanes
  /// 0..n-1, vectorised; `bias` may be null (no bias).
  void lag_step_lanes(double* y, const double* command, const double* bias, double lo, double hi, double tau_s,
                      const double* tau_scale, double rate_max, double dt_s, int n);
  /// The step's segments of that solution into scratch (kLagTarget, kLagTLin, kLagError and the
  /// decay kLagDecay), shared by lag_step_lanes and lag_mean_lanes.
  void lag_prepare_lanes(const double* y, const double* command, const double* bias, double lo, double hi,
                         double tau_s, const double* tau_scale, double rate_max, double dt_s, int n);
  /// mean[i] <- the mean over [0, dt_s] (dt_s > 0) of the solution lag_step_lanes advances, from
  /// y[i] under the same command; y is not changed.
  void lag_mean_lanes(const double* y, const double* command, const double* bias, double lo, double hi,
                      double tau_s, const double* tau_scale, double rate_max, double dt_s, int n, double* mean);
  /// mean[i] <- the mean over [0, dt_s] (dt_s > 0) of engine e's run level (without the failure
  /// factor) under its ignition command and scheduled ignition switch.
  void run_level_mean_lanes(int e, double dt_s, int n, double* mean);

  EngineClusterConfig config_;
  int n_engines_;
  BatchState state_;
  BatchState lane_;  ///< per-lane dispersions (LaneCol)
  BatchState scratch_;
  /// The decay exp(-dt / tau) of the lanes of a lag off its rate limit (t_lin = 0), by time
  /// constant, the lanes' scale values and step: lag_prepare_lanes takes it from here when no lane
  /// of the call ramps. The same Eigen exp over the same lanes, so the same bits (session 19: the
  /// exp of 27 lags per step was most of that function's 3 % of a campaign's CPU).
  struct DecayCache {
    double tau_s = 0, dt_s = 0;
    int n = 0;
    std::vector<double> tau_scale, decay;
  };
  std::vector<DecayCache> decay_cache_;
  /// decay[i] <- exp(-dt_s / (tau_s tau_scale[i])) for lanes 0..n-1, from decay_cache_ (decay is
  /// the scratch column lag_prepare_lanes computes its exp in).
  void settled_decay(double tau_s, const double* tau_scale, double dt_s, int n, double* decay);
  // Per-lane work columns of allocate_gimbals() (sized once), then one thrust column per engine.
  enum Alloc : int {
    kAllocA, kAllocB, kAllocC, kAllocD, kAllocM0y, kAllocM0z, kAllocThrustSum, kAllocYp0, kAllocYr0, kAllocBeta,
    kAllocGamma, kAllocQ1, kAllocQ2, kAllocOn, kAllocScalePy, kAllocScaleRoll, kAllocAchX, kAllocAchY, kAllocAchZ,
    kNumAlloc
  };
  BatchState alloc_;
};

}  // namespace touchdown::core
