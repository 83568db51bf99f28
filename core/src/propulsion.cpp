#include "core/propulsion.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/error.h"
#include "core/simd_math.h"

namespace touchdown::core {

BodyLoadsView BodyLoads::view() const {
  BodyLoadsView v;
  for (int a = 0; a < 3; ++a) {
    v.force_B_n[a] = data_.col(a);
    v.moment_B_nm[a] = data_.col(3 + a);
    v.pressure_area_B_m2[a] = data_.col(6 + a);
    v.pressure_moment_B_m3[a] = data_.col(9 + a);
  }
  v.mass_flow_out_kgps = data_.col(12);
  v.n = data_.n_padded();
  return v;
}

void BodyLoads::zero() const {
  double* p = data_.col(0);
  std::fill(p, p + static_cast<std::ptrdiff_t>(data_.n_padded()) * data_.n_states(), 0.0);
}

EngineClusterConfig EngineClusterConfig::octaweb(const EngineConfig& engine, double gimbal_x_m, double ring_radius_m,
                                                 int n_ring, double ring_phase_rad) {
  TOUCHDOWN_CHECK(n_ring >= 0 && ring_radius_m >= 0, n_ring, ring_radius_m);
  EngineClusterConfig c;
  c.engine = engine;
  c.p_BoGimbal_B_m.emplace_back(gimbal_x_m, 0.0, 0.0);
  for (int k = 0; k < n_ring; ++k) {
    const double az = ring_phase_rad + 2.0 * 3.14159265358979323846 * k / n_ring;
    c.p_BoGimbal_B_m.emplace_back(gimbal_x_m, ring_radius_m * std::cos(az), ring_radius_m * std::sin(az));
  }
  return c;
}

namespace {

/// The run level over a step with an ignition switch at t_s: toward target_1 (the present
/// command's) with tau_1 from s0 until t_s, where it is s_s (decay_1 = exp(-t_s / tau_1)), then
/// toward target_2 (the other) with tau_2. Shared by the step mean and advance().
struct SwitchLegs {
  double target_1, tau_1, decay_1, s_s, target_2, tau_2;
};

SwitchLegs switch_legs(double s0, bool on, double t_s, double tau_up, double tau_down) {
  SwitchLegs l;
  l.target_1 = on ? 1.0 : 0.0;
  l.target_2 = 1.0 - l.target_1;
  l.tau_1 = l.target_1 > s0 ? tau_up : tau_down;
  l.decay_1 = std::exp(-t_s / l.tau_1);
  l.s_s = l.target_1 + (s0 - l.target_1) * l.decay_1;
  l.tau_2 = l.target_2 > l.s_s ? tau_up : tau_down;
  return l;
}

}  // namespace

double rate_limited_lag_step(double y, double target, double tau_s, double rate_max, double dt_s) {
  // While |e| = |target - y| > rate_max tau the rate is saturated and e shrinks linearly; once
  // |e| <= rate_max tau the lag is linear and e decays as exp(-t / tau). t_lin is the time spent
  // in the saturated regime during this step (0 if it starts unsaturated, dt if it never leaves).
  const double e = target - y;
  const double t_sat = std::max(0.0, (std::fabs(e) - rate_max * tau_s) / rate_max);
  const double t_lin = std::min(t_sat, dt_s);
  const double e_after_ramp = e - std::copysign(rate_max * t_lin, e);
  return target - e_after_ramp * std::exp(-(dt_s - t_lin) / tau_s);
}

EngineCluster::EngineCluster(EngineClusterConfig config, int n_lanes)
    : config_(std::move(config)),
      n_engines_(static_cast<int>(config_.p_BoGimbal_B_m.size())),
      state_(n_lanes, kNumFields * std::max(n_engines_, 1)),
      lane_(n_lanes, kNumLaneCols),
      scratch_(n_lanes, kNumScratch),
      alloc_(n_lanes, kNumAlloc + std::max(n_engines_, 1)) {
  const EngineConfig& c = config_.engine;
  TOUCHDOWN_CHECK(n_engines_ > 0, n_engines_);
  TOUCHDOWN_CHECK(c.throttle_time_constant_s > 0 && c.gimbal_time_constant_s > 0 && c.startup_time_constant_s > 0 &&
                      c.shutdown_time_constant_s > 0,
                  c.throttle_time_constant_s, c.gimbal_time_constant_s, c.startup_time_constant_s,
                  c.shutdown_time_constant_s);
  TOUCHDOWN_CHECK(c.throttle_rate_max_ps > 0 && c.gimbal_rate_max_radps > 0 && c.gimbal_max_rad > 0,
                  c.throttle_rate_max_ps, c.gimbal_rate_max_radps, c.gimbal_max_rad);
  TOUCHDOWN_CHECK(c.throttle_min > 0 && c.throttle_min <= c.throttle_max, c.throttle_min, c.throttle_max);
  const int np = n_padded();
  for (int e = 0; e < n_engines_; ++e) {
    std::fill(col(kThrottle, e), col(kThrottle, e) + np, c.throttle_min);
    std::fill(col(kCmdThrottle, e), col(kCmdThrottle, e) + np, c.throttle_min);
    std::fill(col(kFlowScale, e), col(kFlowScale, e) + np, 1.0);
    std::fill(col(kVeScale, e), col(kVeScale, e) + np, 1.0);
  }
  std::fill(lane_.col(kThrottleTauScale), lane_.col(kThrottleTauScale) + np, 1.0);
  std::fill(lane_.col(kGimbalTauScale), lane_.col(kGimbalTauScale) + np, 1.0);
}

void EngineCluster::set_command(int lane, int e, bool on, double throttle, double pitch_rad, double yaw_rad) {
  TOUCHDOWN_CHECK(lane >= 0 && lane < n_padded() && e >= 0 && e < n_engines_, lane, e);
  col(kCmdOn, e)[lane] = on ? 1.0 : 0.0;
  col(kCmdThrottle, e)[lane] = throttle;
  col(kCmdPitch, e)[lane] = pitch_rad;
  col(kCmdYaw, e)[lane] = yaw_rad;
}

void EngineCluster::set_failed(int lane, int e, bool is_failed) {
  TOUCHDOWN_CHECK(lane >= 0 && lane < n_padded() && e >= 0 && e < n_engines_, lane, e);
  col(kFailed, e)[lane] = is_failed ? 1.0 : 0.0;
  if (is_failed) col(kRunLevel, e)[lane] = 0.0;
}

void EngineCluster::fill_padding_from(int from) {
  state_.fill_padding_from(from);
  lane_.fill_padding_from(from);
}

double EngineCluster::thrust_n(int e, int lane, double p_ambient_pa) const {
  TOUCHDOWN_CHECK(lane >= 0 && lane < n_padded() && e >= 0 && e < n_engines_, lane, e);
  const EngineConfig& c = config_.engine;
  const double s = col(kRunLevel, e)[lane] * (1.0 - col(kFailed, e)[lane]);
  const double thr = col(kThrottle, e)[lane];
  const double pe_factor = c.exit_pressure_scales_with_throttle ? thr : 1.0;
  const double fs = col(kFlowScale, e)[lane], vs = col(kVeScale, e)[lane];
  return s * (thr * fs * c.mass_flow_max_kgps * vs * c.exhaust_velocity_mps +
              c.exit_area_m2 * (c.exit_pressure_pa * pe_factor - p_ambient_pa));
}

double EngineCluster::full_thrust_n(int e, int lane, double p_ambient_pa) const {
  TOUCHDOWN_CHECK(lane >= 0 && lane < n_padded() && e >= 0 && e < n_engines_, lane, e);
  const EngineConfig& c = config_.engine;
  const double fs = col(kFlowScale, e)[lane], vs = col(kVeScale, e)[lane];
  const double pe_factor = c.exit_pressure_scales_with_throttle ? c.throttle_max : 1.0;
  return c.throttle_max * fs * c.mass_flow_max_kgps * vs * c.exhaust_velocity_mps +
         c.exit_area_m2 * (c.exit_pressure_pa * pe_factor - p_ambient_pa);
}

void EngineCluster::add_loads(const CgArrays& cg, const BodyLoadsView& out, double dt_s) {
  const int n = out.n;
  TOUCHDOWN_CHECK(n <= n_padded(), n, n_padded());
  TOUCHDOWN_CHECK(dt_s >= 0.0, dt_s);
  const EngineConfig& c = config_.engine;
  const bool step_mean = dt_s > 0.0;
  const double flow_full = c.mass_flow_max_kgps;
  const double jet_full = c.mass_flow_max_kgps * c.exhaust_velocity_mps;  // mdot v_e at 100 %
  const double ae = c.exit_area_m2;
  const double ae_pe = c.exit_area_m2 * c.exit_pressure_pa;
  const double pe_scales = c.exit_pressure_scales_with_throttle ? 1.0 : 0.0;

  double* __restrict cth = scratch_.col(kCosPitch);
  double* __restrict sth = scratch_.col(kSinPitch);
  double* __restrict cps = scratch_.col(kCosYaw);
  double* __restrict sps = scratch_.col(kSinYaw);
  double* __restrict total = scratch_.col(kTotalFlow);
  const double* __restrict cgx = cg[0];
  const double* __restrict cgy = cg[1];
  const double* __restrict cgz = cg[2];
  double* __restrict fx = out.force_B_n[0];
  double* __restrict fy = out.force_B_n[1];
  double* __restrict fz = out.force_B_n[2];
  double* __restrict mx = out.moment_B_nm[0];
  double* __restrict my = out.moment_B_nm[1];
  double* __restrict mz = out.moment_B_nm[2];
  double* __restrict ax = out.pressure_area_B_m2[0];
  double* __restrict ay = out.pressure_area_B_m2[1];
  double* __restrict az = out.pressure_area_B_m2[2];
  double* __restrict bx = out.pressure_moment_B_m3[0];
  double* __restrict by = out.pressure_moment_B_m3[1];
  double* __restrict bz = out.pressure_moment_B_m3[2];
  double* __restrict flow_out = out.mass_flow_out_kgps;

  std::fill(total, total + n, 0.0);
  for (int e = 0; e < n_engines_; ++e) {
    // An engine that runs in no lane and is lit in none, now or inside the step (most engines
    // after MECO), adds nothing.
    {
      const double* run = col(kRunLevel, e);
      const double* on = col(kCmdOn, e);
      const double* sw = col(kCmdSwitchAfter, e);
      bool idle = true;
      for (int i = 0; i < n && idle; ++i) idle = run[i] == 0.0 && !(step_mean && (on[i] > 0.5 || sw[i] > 0.0));
      if (idle) {
        std::fill(col(kMassFlow, e), col(kMassFlow, e) + n, 0.0);
        std::fill(col(kThrustVac, e), col(kThrustVac, e) + n, 0.0);
        std::fill(col(kPressureArea, e), col(kPressureArea, e) + n, 0.0);
        continue;
      }
    }
    // The actuator positions the loads are held at: the step means under the held commands (the
    // gimbal means before the misalignment is added), or the present states.
    double* __restrict th = scratch_.col(kPitchEff);
    double* __restrict ps = scratch_.col(kYawEff);
    const double* thr_src = col(kThrottle, e);
    const double* run_src = col(kRunLevel, e);
    if (step_mean) {
      const double gmax = c.gimbal_max_rad;
      const double* gimbal_scale = lane_.col(kGimbalTauScale);
      lag_mean_lanes(col(kPitch, e), col(kCmdPitch, e), col(kGimbalBiasPitch, e), -gmax, gmax,
                     c.gimbal_time_constant_s, gimbal_scale, c.gimbal_rate_max_radps, dt_s, n, th);
      lag_mean_lanes(col(kYaw, e), col(kCmdYaw, e), col(kGimbalBiasYaw, e), -gmax, gmax, c.gimbal_time_constant_s,
                     gimbal_scale, c.gimbal_rate_max_radps, dt_s, n, ps);
      lag_mean_lanes(col(kThrottle, e), col(kCmdThrottle, e), nullptr, c.throttle_min, c.throttle_max,
                     c.throttle_time_constant_s, lane_.col(kThrottleTauScale), c.throttle_rate_max_ps, dt_s, n,
                     scratch_.col(kMeanThrottle));
      run_level_mean_lanes(e, dt_s, n, scratch_.col(kMeanRun));
      thr_src = scratch_.col(kMeanThrottle);
      run_src = scratch_.col(kMeanRun);
    } else {
      std::copy(col(kPitch, e), col(kPitch, e) + n, th);
      std::copy(col(kYaw, e), col(kYaw, e) + n, ps);
    }
    // Direction of the thrust: actuator position plus the lane's fixed misalignment (bias).
    {
      const double* __restrict th_bias = col(kBiasPitch, e);
      const double* __restrict ps_bias = col(kBiasYaw, e);
      // simd_math::sincos is inline arithmetic, so this loop vectorises (glibc's sin/cos and
      // Eigen 3.4's ArrayXd::sin/cos, which calls them for double, are scalar: see simd_math.h).
#pragma omp simd
      for (int i = 0; i < n; ++i) {
        th[i] += th_bias[i];
        ps[i] += ps_bias[i];
        simd_math::sincos(th[i], sth[i], cth[i]);
        simd_math::sincos(ps[i], sps[i], cps[i]);
      }
    }

    const double* __restrict thr = thr_src;
    const double* __restrict run = run_src;
    const double* __restrict failed = col(kFailed, e);
    const double* __restrict flow_scale = col(kFlowScale, e);
    const double* __restrict ve_scale = col(kVeScale, e);
    double* __restrict flow = col(kMassFlow, e);
    double* __restrict thrust_vac = col(kThrustVac, e);
    double* __restrict area = col(kPressureArea, e);
    const Eigen::Vector3d& g = config_.p_BoGimbal_B_m[static_cast<std::size_t>(e)];
    const double gx = g.x(), gy = g.y(), gz = g.z();
#pragma omp simd
    for (int i = 0; i < n; ++i) {
      const double s = run[i] * (1.0 - failed[i]);  // effective run level
      const double k = s * thr[i] * flow_scale[i];  // flow fraction of the nominal full flow
      const double pe_factor = 1.0 + pe_scales * (thr[i] - 1.0);
      const double t_vac = k * jet_full * ve_scale[i] + s * ae_pe * pe_factor;
      const double a_eff = s * ae;
      flow[i] = k * flow_full;
      thrust_vac[i] = t_vac;
      area[i] = a_eff;
      total[i] += k * flow_full;
      // Thrust direction u_B (thesis eq. 4.2).
      const double ux = cth[i] * cps[i], uy = -cth[i] * sps[i], uz = sth[i];
      const double rx = gx - cgx[i], ry = gy - cgy[i], rz = gz - cgz[i];
      // r x u, scaled by thrust (moment) and by the effective exit area (pressure moment).
      const double cx = ry * uz - rz * uy, cy = rz * ux - rx * uz, cz = rx * uy - ry * ux;
      fx[i] += t_vac * ux;
      fy[i] += t_vac * uy;
      fz[i] += t_vac * uz;
      mx[i] += t_vac * cx;
      my[i] += t_vac * cy;
      mz[i] += t_vac * cz;
      ax[i] += a_eff * ux;
      ay[i] += a_eff * uy;
      az[i] += a_eff * uz;
      bx[i] += a_eff * cx;
      by[i] += a_eff * cy;
      bz[i] += a_eff * cz;
      flow_out[i] += k * flow_full;
    }
  }
}

void EngineCluster::lag_prepare_lanes(const double* y, const double* command, const double* bias, double lo,
                                      double hi, double tau_s, const double* tau_scale, double rate_max, double dt_s,
                                      int n) {
  // rate_limited_lag_step's segments over the step for lanes 0..n-1: the clamped target u, the
  // time t_lin on the saturated ramp, the error left after it and its decay exp(-(dt - t_lin) /
  // tau), the exp as one vectorised Eigen call (glibc's exp does not vectorise without
  // -ffast-math). With bias 0 and scale 1 the values are those of rate_limited_lag_step(y,
  // clamp(command, lo, hi), tau_s, ...) bit for bit (x + 0 and tau_s * 1 are exact).
  const double* __restrict yy = y;
  const double* __restrict cmd = command;
  const double* __restrict b = bias != nullptr ? bias : scratch_.col(kZero);
  const double* __restrict scale = tau_scale;
  double* __restrict u = scratch_.col(kLagTarget);
  double* __restrict ramp_e = scratch_.col(kLagError);
  double* __restrict decay = scratch_.col(kLagDecay);
  double* __restrict t_lin_s = scratch_.col(kLagTLin);
  int ramps = 0;
#pragma omp simd reduction(| : ramps)
  for (int i = 0; i < n; ++i) {
    const double tau = tau_s * scale[i];
    u[i] = std::min(std::max(cmd[i] + b[i], lo), hi);
    const double e = u[i] - yy[i];
    const double t_sat = std::max(0.0, (std::fabs(e) - rate_max * tau) / rate_max);
    const double t_lin = std::min(t_sat, dt_s);
    t_lin_s[i] = t_lin;
    ramp_e[i] = e - std::copysign(rate_max * t_lin, e);
    decay[i] = -(dt_s - t_lin) / tau;
    ramps |= t_lin > 0.0 ? 1 : 0;
  }
  if (ramps) {
    Eigen::Map<Eigen::ArrayXd>(decay, n) = Eigen::Map<const Eigen::ArrayXd>(decay, n).exp();
  } else {  // no lane on its rate limit: the decays of this lag and step, computed once
    settled_decay(tau_s, scale, dt_s, n, decay);
  }
}

void EngineCluster::settled_decay(double tau_s, const double* tau_scale, double dt_s, int n, double* decay) {
  // Keyed on the scales' values (the mission sets them through a pointer after construction).
  for (const DecayCache& c : decay_cache_) {
    if (c.tau_s != tau_s || c.dt_s != dt_s || c.n != n) continue;
    if (std::memcmp(c.tau_scale.data(), tau_scale, sizeof(double) * static_cast<std::size_t>(n)) == 0) {
      std::copy(c.decay.begin(), c.decay.end(), decay);
      return;
    }
  }
  // lag_prepare_lanes's argument with t_lin = 0 and its exp, in the same column (Eigen peels an
  // unaligned head off with scalar code: the same address takes the same path), kept.
  for (int i = 0; i < n; ++i) decay[i] = -(dt_s - 0.0) / (tau_s * tau_scale[i]);
  Eigen::Map<Eigen::ArrayXd>(decay, n) = Eigen::Map<const Eigen::ArrayXd>(decay, n).exp();
  if (decay_cache_.size() >= 16) decay_cache_.erase(decay_cache_.begin());  // bounded: lags x step sizes
  decay_cache_.push_back({tau_s, dt_s, n, std::vector<double>(tau_scale, tau_scale + n), std::vector<double>(decay, decay + n)});
}

void EngineCluster::lag_step_lanes(double* y, const double* command, const double* bias, double lo, double hi,
                                   double tau_s, const double* tau_scale, double rate_max, double dt_s, int n) {
  lag_prepare_lanes(y, command, bias, lo, hi, tau_s, tau_scale, rate_max, dt_s, n);
  double* __restrict yy = y;
  const double* __restrict u = scratch_.col(kLagTarget);
  const double* __restrict ramp_e = scratch_.col(kLagError);
  const double* __restrict decay = scratch_.col(kLagDecay);
#pragma omp simd
  for (int i = 0; i < n; ++i) yy[i] = u[i] - ramp_e[i] * decay[i];
}

void EngineCluster::lag_mean_lanes(const double* y, const double* command, const double* bias, double lo, double hi,
                                   double tau_s, const double* tau_scale, double rate_max, double dt_s, int n,
                                   double* mean) {
  // The solution lag_step_lanes advances: a ramp at the rate limit for t_lin, y(t) = y0 +- r t,
  // then u - e1 exp(-(t - t_lin) / tau) with e1 the error left after the ramp. Its integral over
  // [0, dt]: t_lin (y0 +- r t_lin / 2) + (dt - t_lin) u - e1 tau (1 - exp(-(dt - t_lin) / tau)).
  TOUCHDOWN_CHECK(dt_s > 0.0, dt_s);
  lag_prepare_lanes(y, command, bias, lo, hi, tau_s, tau_scale, rate_max, dt_s, n);
  const double* __restrict yy = y;
  const double* __restrict scale = tau_scale;
  const double* __restrict u = scratch_.col(kLagTarget);
  const double* __restrict ramp_e = scratch_.col(kLagError);
  const double* __restrict decay = scratch_.col(kLagDecay);
  const double* __restrict t_lin_s = scratch_.col(kLagTLin);
  double* __restrict out = mean;
  const double inv_dt = 1.0 / dt_s;
#pragma omp simd
  for (int i = 0; i < n; ++i) {
    const double tau = tau_s * scale[i];
    const double t_lin = t_lin_s[i];
    const double e0 = u[i] - yy[i];
    const double ramp = t_lin * (yy[i] + std::copysign(0.5 * rate_max * t_lin, e0));
    const double lag = (dt_s - t_lin) * u[i] - ramp_e[i] * tau * (1.0 - decay[i]);
    out[i] = (ramp + lag) * inv_dt;
  }
}

void EngineCluster::run_level_mean_lanes(int e, double dt_s, int n, double* mean) {
  // First order toward the target T (1 on, 0 off): s(t) = T + (s0 - T) exp(-t / tau), whose mean
  // over [0, dt] is T + (s0 - T) tau / dt (1 - exp(-dt / tau)).
  TOUCHDOWN_CHECK(dt_s > 0.0, dt_s);
  const EngineConfig& c = config_.engine;
  const double tau_up = c.startup_time_constant_s, tau_down = c.shutdown_time_constant_s;
  const double f_up = tau_up / dt_s * (1.0 - std::exp(-dt_s / tau_up));
  const double f_down = tau_down / dt_s * (1.0 - std::exp(-dt_s / tau_down));
  const double* __restrict on = col(kCmdOn, e);
  const double* __restrict failed = col(kFailed, e);
  const double* __restrict run = col(kRunLevel, e);
  const double* __restrict sw = col(kCmdSwitchAfter, e);
  double* __restrict out = mean;
#pragma omp simd
  for (int i = 0; i < n; ++i) {
    const double alive = 1.0 - failed[i];
    const double target = (on[i] > 0.5 ? 1.0 : 0.0) * alive;
    const double f = target > run[i] ? f_up : f_down;
    out[i] = (target + (run[i] - target) * f) * alive;
  }
  // An ignition switch inside the step (a shut-down or a start-up at t_s, rare: one step per burn):
  // toward the present command's target until t_s, then toward the other.
  for (int i = 0; i < n; ++i) {
    if (!(sw[i] > 0.0 && sw[i] <= dt_s && failed[i] < 0.5)) continue;
    const double t_s = sw[i], s0 = run[i];
    const SwitchLegs l = switch_legs(s0, on[i] > 0.5, t_s, tau_up, tau_down);
    const double integral = l.target_1 * t_s + (s0 - l.target_1) * l.tau_1 * (1.0 - l.decay_1) +
                            l.target_2 * (dt_s - t_s) +
                            (l.s_s - l.target_2) * l.tau_2 * (1.0 - std::exp(-(dt_s - t_s) / l.tau_2));
    out[i] = integral / dt_s;
  }
}

void EngineCluster::advance(double dt_s) {
  TOUCHDOWN_CHECK(dt_s >= 0, dt_s);
  const EngineConfig& c = config_.engine;
  const int n = n_padded();
  const double decay_up = std::exp(-dt_s / c.startup_time_constant_s);
  const double decay_down = std::exp(-dt_s / c.shutdown_time_constant_s);
  const double tmin = c.throttle_min, tmax = c.throttle_max, gmax = c.gimbal_max_rad;
  const double* throttle_scale = lane_.col(kThrottleTauScale);
  const double* gimbal_scale = lane_.col(kGimbalTauScale);
  for (int e = 0; e < n_engines_; ++e) {
    // An ignition switch scheduled inside this step: the run level at the step's end, from the
    // start value (toward the present command's target until t_s, then toward the other), applied
    // after the branch-free loop below.
    double* sw = col(kCmdSwitchAfter, e);
    double* cmd_on = col(kCmdOn, e);
    double* end_run = scratch_.col(kMeanRun);
    bool any_switch = false;
    for (int i = 0; i < n; ++i) {
      if (!(sw[i] > 0.0)) continue;
      any_switch = true;
      if (sw[i] > dt_s) continue;
      const SwitchLegs l = switch_legs(col(kRunLevel, e)[i], cmd_on[i] > 0.5, sw[i], c.startup_time_constant_s,
                                       c.shutdown_time_constant_s);
      end_run[i] = l.target_2 + (l.s_s - l.target_2) * std::exp(-(dt_s - sw[i]) / l.tau_2);
    }
    {
      const double* __restrict on = col(kCmdOn, e);
      const double* __restrict failed = col(kFailed, e);
      double* __restrict run = col(kRunLevel, e);
#pragma omp simd
      for (int i = 0; i < n; ++i) {
        const double alive = 1.0 - failed[i];
        const double target = (on[i] > 0.5 ? 1.0 : 0.0) * alive;
        const double decay = target > run[i] ? decay_up : decay_down;
        const double next = (target + (run[i] - target) * decay) * alive;
        // The tail-off ends: below 1e-9 of full thrust an engine commanded off is off (an
        // exponential never reaches zero; subnormal thrust would slow every later step and the
        // allocation).
        run[i] = target == 0.0 && next < 1e-9 ? 0.0 : next;
      }
    }
    if (any_switch) {
      double* run = col(kRunLevel, e);
      const double* failed = col(kFailed, e);
      for (int i = 0; i < n; ++i) {
        if (!(sw[i] > 0.0)) continue;
        if (sw[i] > dt_s) {
          sw[i] -= dt_s;
          continue;
        }
        run[i] = end_run[i] * (1.0 - failed[i]);
        cmd_on[i] = cmd_on[i] > 0.5 ? 0.0 : 1.0;
        sw[i] = 0.0;
      }
    }
    const double* cmd_thr = col(kCmdThrottle, e);
    const double* cmd_th = col(kCmdPitch, e);
    const double* cmd_ps = col(kCmdYaw, e);
    double* thr = col(kThrottle, e);
    double* th = col(kPitch, e);
    double* ps = col(kYaw, e);
    lag_step_lanes(thr, cmd_thr, nullptr, tmin, tmax, c.throttle_time_constant_s, throttle_scale,
                   c.throttle_rate_max_ps, dt_s, n);
    lag_step_lanes(th, cmd_th, col(kGimbalBiasPitch, e), -gmax, gmax, c.gimbal_time_constant_s, gimbal_scale,
                   c.gimbal_rate_max_radps, dt_s, n);
    lag_step_lanes(ps, cmd_ps, col(kGimbalBiasYaw, e), -gmax, gmax, c.gimbal_time_constant_s, gimbal_scale,
                   c.gimbal_rate_max_radps, dt_s, n);
  }
}

void EngineCluster::allocate_gimbals(const CgArrays& cg, const std::array<const double*, 3>& moment_des_B_nm,
                                     const double* p_ambient_pa, const std::array<double*, 3>& moment_achieved_B_nm) {
  const int n = n_padded();
  const double gmax = config_.engine.gimbal_max_rad;
  // Regularisation: the d pivot and the roll Schur complement get 1e-15 of the trace (finite when
  // there is no thrust arm at all). When roll authority is lost (one engine, or engines in a line
  // with the centre of mass, e.g. the landing engine alone with the CG off the axis), B B^T is
  // singular: its Schur complement is rounding, below 1e-9 of a, and the solve would turn rounding
  // noise into gimbal deflections (times 1e15 for a roll demand). Such a lane has no roll direction
  // in the solve: pitch and yaw are met (they take priority; the roll they induce is the RCS's) and
  // a roll demand moves no gimbal. A lane with roll authority has a complement of the order of a.
  constexpr double kRelativeRegularisation = 1e-15;
  constexpr double kRollAuthorityFloor = 1e-9;
  constexpr double kMinAllocationThrust_n = 1.0;  // [N] below: nothing to allocate
  const EngineConfig& c = config_.engine;
  const double pe_scales = c.exit_pressure_scales_with_throttle ? 1.0 : 0.0;
  // Structure of arrays over lanes, every loop vectorised (this runs at every GNC step). With
  // r = p_BoGimbal - p_BoBcm and the columns b_pitch = T (r_y, -r_x, 0), b_yaw = T (r_z, 0, -r_x) of
  // B, the matrix B B^T = sum over engines has the arrow form
  //   [a b c; b d 0; c 0 d],  a = sum T^2 (r_y^2 + r_z^2), b = -sum T^2 r_x r_y, c = -sum T^2 r_x r_z,
  //   d = sum T^2 r_x^2,
  // and M0 = sum r x (T, 0, 0) = (0, sum T r_z, -sum T r_y). Its solve by the Schur complement of the
  // d block, s = a - (b^2 + c^2) / d, is the elimination LDLT with pivoting performs on it (the d
  // pivots first).
  double* __restrict A = alloc_.col(kAllocA);
  double* __restrict Bc = alloc_.col(kAllocB);
  double* __restrict C = alloc_.col(kAllocC);
  double* __restrict D = alloc_.col(kAllocD);
  double* __restrict m0y = alloc_.col(kAllocM0y);
  double* __restrict m0z = alloc_.col(kAllocM0z);
  double* __restrict tsum = alloc_.col(kAllocThrustSum);
  const double* __restrict cx = cg[0];
  const double* __restrict cy = cg[1];
  const double* __restrict cz = cg[2];
#pragma omp simd
  for (int i = 0; i < n; ++i) A[i] = Bc[i] = C[i] = D[i] = m0y[i] = m0z[i] = tsum[i] = 0.0;
  for (int e = 0; e < n_engines_; ++e) {
    const Eigen::Vector3d& g = config_.p_BoGimbal_B_m[static_cast<std::size_t>(e)];
    const double* __restrict run = col(kRunLevel, e);
    const double* __restrict failed = col(kFailed, e);
    const double* __restrict thr = col(kThrottle, e);
    const double* __restrict fs = col(kFlowScale, e);
    const double* __restrict vs = col(kVeScale, e);
    double* __restrict te = alloc_.col(kNumAlloc + e);
#pragma omp simd
    for (int i = 0; i < n; ++i) {
      // thrust_n(e, i, p_ambient_pa[i]) with the same operations, written out with the config's
      // scalars (a shared inline helper for both changed the records by rounding).
      const double pe_factor = pe_scales > 0.0 ? thr[i] : 1.0;
      const double t = run[i] * (1.0 - failed[i]) *
                       (thr[i] * fs[i] * c.mass_flow_max_kgps * vs[i] * c.exhaust_velocity_mps +
                        c.exit_area_m2 * (c.exit_pressure_pa * pe_factor - p_ambient_pa[i]));
      te[i] = t;
      const double rx = g.x() - cx[i], ry = g.y() - cy[i], rz = g.z() - cz[i];
      const double t2 = t * t;
      A[i] += t2 * (ry * ry + rz * rz);
      Bc[i] -= t2 * (rx * ry);
      C[i] -= t2 * (rx * rz);
      D[i] += t2 * (rx * rx);
      m0y[i] += t * rz;
      m0z[i] -= t * ry;
      tsum[i] += std::fabs(t);
    }
  }
  double* __restrict yp0 = alloc_.col(kAllocYp0);
  double* __restrict yr0 = alloc_.col(kAllocYr0);
  double* __restrict beta = alloc_.col(kAllocBeta);
  double* __restrict gamma = alloc_.col(kAllocGamma);
  double* __restrict q1 = alloc_.col(kAllocQ1);
  double* __restrict q2 = alloc_.col(kAllocQ2);
  double* __restrict on = alloc_.col(kAllocOn);
  const double* __restrict mdx = moment_des_B_nm[0];
  const double* __restrict mdy = moment_des_B_nm[1];
  const double* __restrict mdz = moment_des_B_nm[2];
#pragma omp simd
  for (int i = 0; i < n; ++i) {
    // No thrust to steer with (engines off or tailing off): centre the gimbals (on = 0). Solving
    // with a vanishing B would overflow (a tail-off decays to subnormal thrust).
    const bool steer = tsum[i] > kMinAllocationThrust_n;
    on[i] = steer ? 1.0 : 0.0;
    const double reg = kRelativeRegularisation * (A[i] + 2.0 * D[i]) + 1e-300;
    const double d = steer ? D[i] + reg : 1.0;
    const double inv_d = 1.0 / d;
    const double be = Bc[i] * inv_d, ga = C[i] * inv_d;
    const double schur = A[i] - (be * Bc[i] + ga * C[i]);
    const bool roll = steer && schur > kRollAuthorityFloor * A[i];
    const double inv_s = roll ? 1.0 / (schur + reg) : 0.0;
    const double dmy = mdy[i] - m0y[i], dmz = mdz[i] - m0z[i];
    // y = (B B^T)^-1 rhs for rhs (0, dm_y, dm_z) (pitch/yaw) and (dm_x, 0, 0) (roll): y0 by the Schur
    // complement, then y1 = q1 - beta y0, y2 = q2 - gamma y0 (q = rhs / d), folded into u below.
    yp0[i] = -(be * dmy + ga * dmz) * inv_s;
    yr0[i] = mdx[i] * inv_s;
    beta[i] = be;
    gamma[i] = ga;
    q1[i] = dmy * inv_d;
    q2[i] = dmz * inv_d;
  }
  // u = B^T y per engine: d_theta = T (r_y y0 - r_x y1) = T (k_th y0 - r_x q1), k_th = r_y + r_x beta,
  // d_psi = T (k_ps y0 - r_x q2), k_ps = r_z + r_x gamma (the roll solve has q = 0). The large y0 of a
  // lane without roll authority multiplies k, which is small there, instead of cancelling between
  // two large terms.
  double* __restrict spy = alloc_.col(kAllocScalePy);
  double* __restrict sro = alloc_.col(kAllocScaleRoll);
#pragma omp simd
  for (int i = 0; i < n; ++i) spy[i] = sro[i] = 1.0;
  // Pitch/yaw scale: the largest common factor keeping every gimbal within +-gmax.
  for (int e = 0; e < n_engines_; ++e) {
    const Eigen::Vector3d& g = config_.p_BoGimbal_B_m[static_cast<std::size_t>(e)];
    const double* __restrict te = alloc_.col(kNumAlloc + e);
#pragma omp simd
    for (int i = 0; i < n; ++i) {
      const double rx = g.x() - cx[i], ry = g.y() - cy[i], rz = g.z() - cz[i];
      const double t = te[i];
      const double u_th = std::fabs(t * ((ry + rx * beta[i]) * yp0[i] - rx * q1[i]));
      const double u_ps = std::fabs(t * ((rz + rx * gamma[i]) * yp0[i] - rx * q2[i]));
      // gmax / max(u, gmax): 1 within the limit (no division under a condition: vectorises).
      const double u_max = u_th > u_ps ? u_th : u_ps;
      const double sc = gmax / (u_max > gmax ? u_max : gmax);
      spy[i] = sc < spy[i] ? sc : spy[i];
    }
  }
  // Roll: the largest factor with |scale_py u_py + scale_roll u_roll| <= gmax, moving toward the
  // limit on u_roll's side.
  for (int e = 0; e < n_engines_; ++e) {
    const Eigen::Vector3d& g = config_.p_BoGimbal_B_m[static_cast<std::size_t>(e)];
    const double* __restrict te = alloc_.col(kNumAlloc + e);
#pragma omp simd
    for (int i = 0; i < n; ++i) {
      const double rx = g.x() - cx[i], ry = g.y() - cy[i], rz = g.z() - cz[i];
      const double t = te[i];
      const double k_th = ry + rx * beta[i], k_ps = rz + rx * gamma[i];
      const double base_th = spy[i] * (t * (k_th * yp0[i] - rx * q1[i]));
      const double base_ps = spy[i] * (t * (k_ps * yp0[i] - rx * q2[i]));
      const double ur_th = t * k_th * yr0[i];
      const double ur_ps = t * k_ps * yr0[i];
      const double room_th = gmax - std::copysign(1.0, ur_th) * base_th;
      const double room_ps = gmax - std::copysign(1.0, ur_ps) * base_ps;
      const double a_th = std::fabs(ur_th), a_ps = std::fabs(ur_ps);
      const double q_th = room_th / (a_th > 1e-300 ? a_th : 1e-300);
      const double q_ps = room_ps / (a_ps > 1e-300 ? a_ps : 1e-300);
      const double s_th = a_th > 0.0 ? (q_th > 0.0 ? q_th : 0.0) : 1.0;
      const double s_ps = a_ps > 0.0 ? (q_ps > 0.0 ? q_ps : 0.0) : 1.0;
      const double sm = s_th < s_ps ? s_th : s_ps;
      sro[i] = sm < sro[i] ? sm : sro[i];
    }
  }
  const bool want_achieved = moment_achieved_B_nm[0] != nullptr || moment_achieved_B_nm[1] != nullptr ||
                             moment_achieved_B_nm[2] != nullptr;
  double* __restrict ax = alloc_.col(kAllocAchX);
  double* __restrict ay = alloc_.col(kAllocAchY);
  double* __restrict az = alloc_.col(kAllocAchZ);
  if (want_achieved) {
#pragma omp simd
    for (int i = 0; i < n; ++i) {
      ax[i] = 0.0;
      ay[i] = std::isfinite(m0y[i]) || on[i] > 0.0 ? m0y[i] : 0.0;
      az[i] = std::isfinite(m0z[i]) || on[i] > 0.0 ? m0z[i] : 0.0;
    }
  }
  for (int e = 0; e < n_engines_; ++e) {
    const Eigen::Vector3d& g = config_.p_BoGimbal_B_m[static_cast<std::size_t>(e)];
    const double* __restrict te = alloc_.col(kNumAlloc + e);
    double* __restrict cmd_th = col(kCmdPitch, e);
    double* __restrict cmd_ps = col(kCmdYaw, e);
#pragma omp simd
    for (int i = 0; i < n; ++i) {
      const double rx = g.x() - cx[i], ry = g.y() - cy[i], rz = g.z() - cz[i];
      const double t = te[i];
      const double k_th = ry + rx * beta[i], k_ps = rz + rx * gamma[i];
      const double d_theta = spy[i] * (t * (k_th * yp0[i] - rx * q1[i])) + sro[i] * (t * k_th * yr0[i]);
      const double d_psi = spy[i] * (t * (k_ps * yp0[i] - rx * q2[i])) + sro[i] * (t * k_ps * yr0[i]);
      cmd_th[i] = on[i] > 0.0 ? d_theta : 0.0;
      cmd_ps[i] = on[i] > 0.0 ? d_psi : 0.0;
    }
    if (want_achieved) {
#pragma omp simd
      for (int i = 0; i < n; ++i) {
        const double rx = g.x() - cx[i], ry = g.y() - cy[i], rz = g.z() - cz[i];
        const double t = te[i] * on[i];
        ax[i] += t * ry * cmd_th[i] + t * rz * cmd_ps[i];
        ay[i] -= t * rx * cmd_th[i];
        az[i] -= t * rx * cmd_ps[i];
      }
    }
  }
  if (want_achieved)
    for (int a = 0; a < 3; ++a)
      if (double* out = moment_achieved_B_nm[static_cast<std::size_t>(a)]; out != nullptr)
        std::copy(alloc_.col(kAllocAchX + a), alloc_.col(kAllocAchX + a) + n, out);
}

}  // namespace touchdown::core
