#include "core/attitude_control.h"

#include <algorithm>
#include <cmath>

#include "core/simd_math.h"

namespace touchdown::core {

namespace {

// The lanes' loop of attitude_control_step, with the natural-frequency floor per lane or one for
// all (a template parameter, so that the loop has no conditional load and vectorises).
template <bool kFloorPerLane>
void attitude_control_lanes(const AttitudeControlGains& g, std::size_t n, double dt_s, const AttitudeControlInputs& in,
                            const AttitudeControlState& st, const AttitudeControlOutputs& out) {
  // simd_math's atan2 (within 2 ulp of std::atan2) since session 23, libm's one lane at a time
  // before; fmax / fmin as simd_math's max_num / min_num (the same functions as selects).
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i) {
    const double wn_floor = kFloorPerLane ? in.wn_floor_radps[i] : g.wn_floor_radps;
    // Pointing error: rotation taking x_B = (1, 0, 0) onto d_hat. Axis x_B x d_hat = (0, -dz, dy).
    const double dn = std::sqrt(in.dir_x[i] * in.dir_x[i] + in.dir_y[i] * in.dir_y[i] + in.dir_z[i] * in.dir_z[i]);
    const double inv = dn > 0.0 ? 1.0 / dn : 0.0;
    // dx is 1 for a zero direction; written as a sum, not a select, because g++ 12 does not
    // vectorise simd_math::atan2 of a select (its sign-bit test). The sum changes only a -0 to +0,
    // where s > 0 and the angle is pi/2 either way.
    const double dx = in.dir_x[i] * inv + (dn > 0.0 ? 0.0 : 1.0), dy = in.dir_y[i] * inv, dz = in.dir_z[i] * inv;
    const double s = std::sqrt(dy * dy + dz * dz);             // sin(angle)
    const double angle = simd_math::atan2(s, dx);              // [0, pi]
    const double scale = s > 1e-12 ? angle / s : 1.0;          // error vector of magnitude = angle
    const double e_y = -dz * scale, e_z = dy * scale;

    // Scheduled natural frequency for pitch/yaw (same inertia assumed for both: use the larger).
    const double i_yz = simd_math::max_num(in.i_yy_kgm2[i], in.i_zz_kgm2[i]);
    const double aero_rate = std::sqrt(simd_math::max_num(in.aero_stiffness_nmprad[i], 0.0) / i_yz);
    const double authority = std::sqrt(simd_math::max_num(in.max_moment_yz_nm[i], 0.0) / (i_yz * g.error_ref_rad));
    double wn = simd_math::max_num(wn_floor, g.aero_margin * aero_rate);
    wn = simd_math::min_num(wn, simd_math::min_num(authority, g.wn_ceiling_radps));
    wn = simd_math::max_num(wn, 1e-3);
    const double kp = wn * wn;
    const double kd = 2.0 * g.zeta * wn;
    const double ki = g.ki_fraction * wn * wn * wn;
    // Gyroscopic coupling w x (I w), cancelled in the command.
    const double wx = in.w_x_radps[i], wy = in.w_y_radps[i], wz = in.w_z_radps[i];
    const double hx = in.i_xx_kgm2[i] * wx, hy = in.i_yy_kgm2[i] * wy, hz = in.i_zz_kgm2[i] * wz;
    const double gyro_x = wy * hz - wz * hy, gyro_y = wz * hx - wx * hz, gyro_z = wx * hy - wy * hx;
    // The aerodynamic stiffness acts on the angle of attack, not on this error, so it is handled by
    // the scheduling of wn (net stiffness I wn^2 - K > 0), not fed forward.
    // Braking curve: the PD asks for the rate (kp / kd) e toward the command; beyond the error where
    // that exceeds sqrt(2 f alpha |e|), alpha = M_max / I, the vehicle could not stop that rate
    // within the error using the fraction f of its authority, and a saturated loop overshoots. The
    // proportional term is then scaled to ask for the braking curve's rate instead (the
    // square-root controller of time-optimal slewing, with margin 1 - f; f = 0: linear PD).
    double fp = 1.0;
    if (g.braking_fraction > 0.0) {
      const double alpha = simd_math::max_num(in.max_moment_yz_nm[i], 0.0) / i_yz;
      const double w_linear = (kp / kd) * angle;
      const double w_braking = std::sqrt(2.0 * g.braking_fraction * alpha * angle);
      fp = w_linear > w_braking ? w_braking / w_linear : 1.0;
    }
    double m_y = in.i_yy_kgm2[i] * (fp * kp * e_y - kd * wy + ki * st.integral_y_rad_s[i]) + gyro_y;
    double m_z = in.i_zz_kgm2[i] * (fp * kp * e_z - kd * wz + ki * st.integral_z_rad_s[i]) + gyro_z;
    // Saturate the pitch/yaw moment vector to the available authority, keeping its direction.
    const double m_max = simd_math::max_num(in.max_moment_yz_nm[i], 0.0);
    const double m_norm = std::sqrt(m_y * m_y + m_z * m_z);
    const bool saturated = m_norm > m_max;
    const double sat = saturated ? (m_norm > 0.0 ? m_max / m_norm : 0.0) : 1.0;
    m_y *= sat;
    m_z *= sat;
    // Conditional integration (anti-windup), clamped.
    if (!saturated && m_max > 0.0) {
      const double lim = g.integral_limit_rad_s;
      st.integral_y_rad_s[i] = simd_math::min_num(lim, simd_math::max_num(-lim, st.integral_y_rad_s[i] + e_y * dt_s));
      st.integral_z_rad_s[i] = simd_math::min_num(lim, simd_math::max_num(-lim, st.integral_z_rad_s[i] + e_z * dt_s));
    }
    // Roll: PD on the roll error, saturated.
    const double kp_r = g.roll_wn_radps * g.roll_wn_radps, kd_r = 2.0 * g.roll_zeta * g.roll_wn_radps;
    const double m_x_cmd = in.i_xx_kgm2[i] * (kp_r * in.roll_error_rad[i] - kd_r * wx) + gyro_x;
    const double mx_max = simd_math::max_num(in.max_moment_x_nm[i], 0.0);
    out.moment_x_nm[i] = simd_math::min_num(mx_max, simd_math::max_num(-mx_max, m_x_cmd));
    out.moment_y_nm[i] = m_y;
    out.moment_z_nm[i] = m_z;
    out.error_angle_rad[i] = angle;
    out.wn_radps[i] = wn;
  }
}

}  // namespace

void attitude_control_step(const AttitudeControlGains& g, std::size_t n, double dt_s, const AttitudeControlInputs& in,
                           const AttitudeControlState& st, const AttitudeControlOutputs& out) {
  if (in.wn_floor_radps) attitude_control_lanes<true>(g, n, dt_s, in, st, out);
  else attitude_control_lanes<false>(g, n, dt_s, in, st, out);
}

namespace {
/// Fraction of the shortest pulse's rate change the rate error must exceed before the axis fires.
/// Above 0.5 a pulse leaves a smaller error than it found; at exactly 0.5 the rate after a pulse
/// sits on the other threshold, and the estimated rate's noise and the error of the modelled
/// angular acceleration fired it back and forth (one run of 2000 with the flip at 0.1 s steps
/// emptied its tank in the coast that way, roll rate +-0.33 deg/s). 0.6 leaves 0.2 of a pulse.
constexpr double kRcsPulseThresholdFraction = 0.6;
/// Fraction of the rate deadband a pulse-width-modulated pulse leaves of the rate error it fires on
/// (rcs_phase_plane_pulse).
constexpr double kRcsPulseResidualFraction = 0.75;

// The phase plane's commanded rate (rcs_phase_plane_sign): zero inside the deadband, outside it
// the switching line, the slew limit and the braking curve, toward the target.
double commanded_rate(const RcsPhasePlane& p, double theta_rad, double alpha_radps2) {
  const double excess = std::fabs(theta_rad) - p.deadband_rad;
  if (!(excess > 0.0)) return 0.0;
  double w_max = std::min(excess / p.gain_s, p.slew_rate_max_radps);
  if (p.braking_fraction > 0.0 && alpha_radps2 > 0.0) {
    w_max = std::min(w_max, std::sqrt(2.0 * p.braking_fraction * alpha_radps2 * excess));
  }
  return std::copysign(w_max, theta_rad);
}

// The torque sign for the rate error err = commanded rate - rate (rcs_phase_plane_sign).
int sign_for_rate_error(const RcsPhasePlane& p, double err, double alpha_radps2, double pulse_s) {
  const double threshold = std::max(p.rate_deadband_radps, kRcsPulseThresholdFraction * std::max(alpha_radps2, 0.0) * pulse_s);
  if (err > threshold) return 1;
  if (err < -threshold) return -1;
  return 0;
}
}  // namespace

RcsPhasePlane rcs_phase_plane_for_axis(const RcsPhasePlane& p, double theta_axis_rad, double theta_y_rad,
                                       double theta_z_rad, double min_share) {
  RcsPhasePlane a = p;
  const double turn = std::hypot(theta_y_rad, theta_z_rad);
  if (turn > 0.0) a.slew_rate_max_radps *= std::max(std::fabs(theta_axis_rad) / turn, min_share);
  return a;
}

int rcs_phase_plane_sign(const RcsPhasePlane& p, double theta_rad, double w_radps, double alpha_radps2, double pulse_s) {
  return sign_for_rate_error(p, commanded_rate(p, theta_rad, alpha_radps2) - w_radps, alpha_radps2, pulse_s);
}

RcsPulse rcs_phase_plane_pulse(const RcsPhasePlane& p, double theta_rad, double w_radps, double alpha_radps2,
                               double min_on_s, double period_s) {
  RcsPulse out;
  const double err = commanded_rate(p, theta_rad, alpha_radps2) - w_radps;
  out.sign = sign_for_rate_error(p, err, alpha_radps2, min_on_s);
  if (out.sign == 0) return out;
  const double longest = std::max(period_s, min_on_s);
  const double change = std::fabs(err) - kRcsPulseResidualFraction * p.rate_deadband_radps;
  out.on_time_s = alpha_radps2 > 0.0 ? std::clamp(change / alpha_radps2, min_on_s, longest) : longest;
  return out;
}

}  // namespace touchdown::core
