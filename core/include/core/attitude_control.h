#pragma once
/// Attitude control for thrust-vector and RCS steering, over lanes (SoA).
///
/// Thrust-axis pointing: the body x axis (the thrust line, toward the nose) is steered toward a
/// commanded direction d, given in body axes. The pointing error is the small rotation that takes x_B
/// to d: e = x_B x d_hat (body y and z components; |e| = sin of the angle, with the angle used for
/// errors beyond 90 deg), and a PID law with rate damping commands an angular acceleration
///   alpha_cmd = wn^2 e_angle - 2 zeta wn (w - w_cmd) + ki integral(e)
/// which becomes a body moment M = I alpha_cmd + w x (I w) (the gyroscopic term is cancelled).
/// Roll is controlled separately: a roll-angle-about-x hold (or rate damping when no roll reference
/// is given) with its own bandwidth.
///
/// Gain scheduling (Wie, Space Vehicle Dynamics and Control, 2nd ed., sec. 7.4 on TVC of launch
/// vehicles; Greensite, Analysis and Design of Space Vehicle Flight Control Systems, 1970, ch. 3): the
/// natural frequency wn is raised above the aerodynamic divergence rate sqrt(qbar S c |Cm_alpha| / I)
/// of a statically unstable vehicle by a margin factor, and capped by the control authority
/// M_max / (I e_ref) so that a reference error e_ref does not saturate the actuators; it never drops
/// below a floor. Integral action is conditional (anti-windup: it integrates only while the commanded
/// moment is not saturated, and is clamped).
///
/// Braking curve (optional, AttitudeControlGains::braking_fraction f): the PD asks for the rate
/// (kp / kd) |e| toward the command; where that exceeds sqrt(2 f alpha |e|), alpha = M_max / I, the
/// body could not stop that rate within the error using the fraction f of its authority, and a
/// loop saturated over a long slew overshoots. There the proportional term is scaled down to ask
/// for the braking curve's rate (the switching curve of minimum-time control of a double
/// integrator, e.g. Kirk, Optimal Control Theory, 1970, with the margin 1 - f). With wn capped by
/// the authority the curve's corner is at 8 f zeta^2 e_ref (7.8 deg for f = 0.5, zeta = 0.7,
/// e_ref = 4 deg); below it the law is the linear one.
///
/// The law is evaluated once per lane per control step (10-100 Hz) by plain loops written once over
/// lanes; all inputs are arrays of length n.
#include <cstddef>

namespace touchdown::core {

/// Controller tuning shared by all lanes.
struct AttitudeControlGains {
  double zeta = 0.7;                 ///< damping ratio of pitch/yaw
  double wn_floor_radps = 0.5;       ///< [rad/s] lowest pitch/yaw natural frequency
  double wn_ceiling_radps = 4.0;     ///< [rad/s] highest (actuator bandwidth, structural modes)
  double aero_margin = 2.0;          ///< wn >= aero_margin * aerodynamic divergence rate
  double error_ref_rad = 0.1;        ///< [rad] error that may use the full control authority
  double ki_fraction = 0.1;          ///< integral gain as a fraction of wn^3 (0: no integral)
  double integral_limit_rad_s = 0.2; ///< [rad s] clamp of the integrated error
  /// Fraction f of the pitch/yaw authority's angular acceleration alpha = max_moment_yz / I that
  /// the approach to the command may need to stop: for errors where the PD's rate demand
  /// (kp / kd) |e| exceeds sqrt(2 f alpha |e|), the proportional term is scaled down to that
  /// braking curve (no overshoot when the moment saturates). 0: linear PD.
  double braking_fraction = 0.0;
  double roll_wn_radps = 1.0;        ///< [rad/s] roll loop natural frequency
  double roll_zeta = 0.8;            ///< roll damping ratio
};

/// Per-lane inputs (arrays of n). Body axes; rates w_B relative to the inertial frame (or the
/// navigation estimate of them).
struct AttitudeControlInputs {
  const double* dir_x;   ///< commanded thrust-axis direction, body axes (need not be unit)
  const double* dir_y;
  const double* dir_z;
  const double* roll_error_rad;  ///< roll angle error about x (commanded - current), 0 for rate damping only
  const double* w_x_radps;  ///< body rates
  const double* w_y_radps;
  const double* w_z_radps;
  const double* i_xx_kgm2;  ///< principal inertia estimate (products of inertia are neglected)
  const double* i_yy_kgm2;
  const double* i_zz_kgm2;
  const double* aero_stiffness_nmprad;  ///< qbar S c Cm_alpha about the CG [N m/rad], > 0 unstable (0 in vacuum)
  const double* max_moment_yz_nm;       ///< [N m] available pitch/yaw moment (e.g. T sin(delta_max) arm)
  const double* max_moment_x_nm;        ///< [N m] available roll moment
  /// [rad/s] per-lane lowest pitch/yaw natural frequency (nullptr: gains.wn_floor_radps for all;
  /// the mission's lanes after MECO take the descent floor, those before it the ascent's).
  const double* wn_floor_radps = nullptr;
};

/// Per-lane controller state (arrays of n, zero-initialised by the caller at the start).
struct AttitudeControlState {
  double* integral_y_rad_s;
  double* integral_z_rad_s;
};

/// Per-lane outputs: commanded body moment about the CG [N m], saturated to the available authority,
/// and the pointing error angle [rad] and natural frequency used [rad/s] for logging.
struct AttitudeControlOutputs {
  double* moment_x_nm;
  double* moment_y_nm;
  double* moment_z_nm;
  double* error_angle_rad;
  double* wn_radps;
};

/// One control step of length dt_s for lanes [0, n). Lanes with zero available moment get zero
/// moment and do not integrate.
void attitude_control_step(const AttitudeControlGains& gains, std::size_t n, double dt_s,
                           const AttitudeControlInputs& in, const AttitudeControlState& state,
                           const AttitudeControlOutputs& out);

/// On-off (RCS) attitude control of one axis: phase-plane switching logic with a deadband (Wie,
/// Space Vehicle Dynamics and Control, 2nd ed., sec. 7.6). The commanded rate is zero inside the
/// attitude deadband and, outside it, min(e / gain, sqrt(2 f alpha e), slew) toward the target, with
/// e = |theta| - deadband (continuous at the deadband's edge; the braking curve, f > 0, lets a slew
/// stop within f of the axis's angular acceleration alpha). The axis fires toward the commanded
/// rate when the rate error exceeds the rate deadband, and 0.6 of the rate change of the shortest
/// pulse (alpha pulse_s): a pulse then always leaves a smaller rate error than it found (with a
/// margin of 0.2 pulse for the estimate's noise), so an axis whose minimum impulse exceeds twice
/// the rate deadband does not chatter across it.
struct RcsPhasePlane {
  double deadband_rad = 0.035;         ///< [rad] attitude deadband
  double rate_deadband_radps = 0.005;  ///< [rad/s] rate deadband
  double gain_s = 3.0;                 ///< [s] linear switching line: rate = e / gain
  double slew_rate_max_radps = 0.14;   ///< [rad/s] commanded rate limit
  double braking_fraction = 0.7;       ///< f; 0: no braking curve
};

/// Torque sign (-1, 0 or +1) for an axis at attitude error theta_rad (the rotation still to go,
/// positive: a positive rate closes it) and rate w_radps, with angular acceleration alpha_radps2
/// when firing and a shortest pulse of pulse_s.
int rcs_phase_plane_sign(const RcsPhasePlane& p, double theta_rad, double w_radps, double alpha_radps2, double pulse_s);

/// A firing decided by the phase plane: its torque sign and its on-time.
struct RcsPulse {
  int sign = 0;          ///< -1, 0 or +1 (rcs_phase_plane_sign)
  double on_time_s = 0;  ///< [s] the pulse's length, 0 when the axis does not fire
};

/// Pulse-width-modulated phase plane: the torque sign of rcs_phase_plane_sign with the shortest
/// pulse min_on_s, and the on-time that leaves 3/4 of the rate deadband of the rate error at
/// alpha_radps2, (|error| - 0.75 rate_deadband) / alpha, between the shortest pulse and the control
/// period period_s (at least min_on_s). A pulse then ends inside a control period instead of
/// lasting a whole one, so the rate change of one decision no longer grows with the period (at
/// 1 s and 1 deg/s^2 a whole-period pulse is 1 deg/s against a rate deadband of 0.29 deg/s).
/// Leaving most of the deadband rather than none: a pulse then only brings the rate back inside
/// it, which is all the phase plane asks (session 20, the drone ship with its coast at 1 s:
/// median nitrogen left 196-197 kg, 189-191 kg leaving half the deadband; with the ascent still at
/// 0.2 s, 165-166 kg with pulses that null the error; 189-191 kg before session 20, the coast at
/// 0.2 s with whole-step pulses). At a period up to min_on_s the on-time is min_on_s: the
/// whole-step pulses of rcs_phase_plane_sign with pulse_s = min_on_s.
RcsPulse rcs_phase_plane_pulse(const RcsPhasePlane& p, double theta_rad, double w_radps, double alpha_radps2,
                               double min_on_s, double period_s);

/// The phase plane of one of the pitch and yaw axes for a turn whose pitch/yaw errors are
/// (theta_y_rad, theta_z_rad): `p` with its slew-rate limit scaled by the axis's share of the
/// turn, |theta_axis| / hypot(theta_y, theta_z) (at least `min_share`), so that the commanded rate
/// vector, not each component, is limited to p.slew_rate_max_radps and a turn about a diagonal body
/// axis is made about that axis at the slew rate. (Per axis, both axes would accelerate to the
/// limit: sqrt(2) times the rate, with twice the firing time of the same turn about one axis.)
RcsPhasePlane rcs_phase_plane_for_axis(const RcsPhasePlane& p, double theta_axis_rad, double theta_y_rad,
                                       double theta_z_rad, double min_share = 0.05);

}  // namespace touchdown::core
