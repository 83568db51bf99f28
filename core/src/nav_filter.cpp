#include "core/nav_filter.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/error.h"
#include "core/simd_math.h"

namespace touchdown::core {
namespace {

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

/// Below this rotation angle [rad] Exp uses its second-order series (the closed form divides by the
/// angle; the series' truncation error, theta^4/48 relative, is below 1e-50 there).
constexpr double kSmallAngle_rad = 1e-12;

/// Time tolerance [s] for matching a fix's validity time to the history (rounding of accumulated
/// time, far below one step).
constexpr double kTimeTol_s = 1e-9;

Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// Quaternion of the rotation vector theta (Sola 2017, sec. 4.4, exponential map: q = [cos(t/2), sin(t/2) u]).
Quat quat_exp(const Vec3& theta_rad) {
  const double angle = theta_rad.norm();
  if (angle < kSmallAngle_rad) return Quat(1.0, 0.5 * theta_rad.x(), 0.5 * theta_rad.y(), 0.5 * theta_rad.z());
  const double s = std::sin(0.5 * angle) / angle;
  return Quat(std::cos(0.5 * angle), s * theta_rad.x(), s * theta_rad.y(), s * theta_rad.z());
}

constexpr int kN = kNavStates;
/// Index of element (r, c) of a 15x15 lane matrix (column-major).
constexpr int el(int r, int c) { return c * kN + r; }
/// Index of element (r, c) of the 6x6 innovation matrices and of the 15x6 gain (column-major).
constexpr int el6(int r, int c) { return c * 6 + r; }
constexpr int el15x6(int r, int c) { return c * kN + r; }
/// Index of Phi(row, c) for rows 3-8 in the stored rows of the transition.
constexpr int phi_el(int row, int c) { return (row - kNavVel) * kN + c; }

/// Column sets of the transition's rows (header comment): velocity rows have nonzeros in columns
/// 0-8 and 12-14, attitude rows in 6-11; position rows are {c, c + 3}, bias rows the identity.
constexpr std::array<int, 12> kVelCols = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 13, 14};
constexpr std::array<int, 6> kAttCols = {6, 7, 8, 9, 10, 11};

/// Lanes per block: the kernels below run over blocks of kB lanes with fixed-length inner loops
/// (one AVX-512 register of doubles, two AVX2 ones), so that no loop set-up is paid per element.
constexpr int kB = 8;
inline void copy8(double* __restrict o, const double* __restrict x) {
#pragma omp simd
  for (int l = 0; l < kB; ++l) o[l] = x[l];
}
inline void zero8(double* __restrict o) {
#pragma omp simd
  for (int l = 0; l < kB; ++l) o[l] = 0.0;
}
/// o -= a x (per lane).
inline void fms8(double* __restrict o, const double* __restrict a, const double* __restrict x) {
#pragma omp simd
  for (int l = 0; l < kB; ++l) o[l] -= a[l] * x[l];
}
/// Eight lanes of doubles in one value (GCC vector extension: one AVX-512 register, two AVX2 ones),
/// so that coefficients held across a loop stay in registers.
typedef double V8 __attribute__((vector_size(kB * sizeof(double))));
inline V8 load8(const double* p) {
  V8 v;
  std::memcpy(&v, p, sizeof(V8));
  return v;
}
inline void store8(double* p, V8 v) { std::memcpy(p, &v, sizeof(V8)); }
/// o = sum_t cf[t] x[t][off + .] per lane (t ascending: the order of the additions is fixed).
template <int T>
inline void dot8(double* o, const V8 (&cf)[T], const double* const (&x)[T], std::size_t off) {
  V8 acc = cf[0] * load8(x[0] + off);
  for (int t = 1; t < T; ++t) acc += cf[t] * load8(x[t] + off);
  store8(o, acc);
}

/// One row c of Phi, over its nonzero columns `cols` (coefficients held in registers), against X for
/// rows r in [r0, 15) of the result, 8 lanes of one block: out(r) = sum_t Phi(c, cols[t]) X-term,
/// with the X term of column k and row r at x + k * stride_k + r * stride_r. `phi_row` points at
/// Phi(c, 0) of the block (columns kB apart).
template <std::size_t T, class Out>
inline void transition_row(const std::array<int, T>& cols, const double* phi_row, const double* x, std::size_t stride_k,
                           std::size_t stride_r, int r0, Out out) {
  V8 cf[T];
  const double* xb[T];
  for (std::size_t t = 0; t < T; ++t) {
    cf[t] = load8(phi_row + static_cast<std::size_t>(cols[t]) * kB);
    xb[t] = x + static_cast<std::size_t>(cols[t]) * stride_k;
  }
  // Three rows at a time, their sums interleaved: each is a chain of dependent FMAs, and one chain
  // at a time waited on the FMA latency. Every sum keeps its order (t ascending): the same bits.
  const int groups = (kN - r0) / 3;
  for (int g = 0; g < groups; ++g) {
    const int r = r0 + 3 * g;
    const std::size_t o0 = static_cast<std::size_t>(r) * stride_r, o1 = o0 + stride_r, o2 = o1 + stride_r;
    V8 a0 = cf[0] * load8(xb[0] + o0), a1 = cf[0] * load8(xb[0] + o1), a2 = cf[0] * load8(xb[0] + o2);
    for (std::size_t t = 1; t < T; ++t) {
      a0 += cf[t] * load8(xb[t] + o0);
      a1 += cf[t] * load8(xb[t] + o1);
      a2 += cf[t] * load8(xb[t] + o2);
    }
    store8(out(r), a0);
    store8(out(r + 1), a1);
    store8(out(r + 2), a2);
  }
  for (int r = r0 + 3 * groups; r < kN; ++r) dot8<static_cast<int>(T)>(out(r), cf, xb, static_cast<std::size_t>(r) * stride_r);
}

}  // namespace

NavMode parse_nav_mode(const std::string& name, const std::string& where) {
  if (name == "filter") return NavMode::filter;
  if (name == "perfect") return NavMode::perfect;
  throw InputError(where + ": navigation mode '" + name + "': expected \"filter\" or \"perfect\"");
}

Vec3 attitude_error_E_rad(const Quat& q_EB_true, const Quat& q_EB_est) {
  const Quat q_err = normalized_positive(q_EB_true * q_EB_est.conjugate());
  const double sin_half = q_err.vec().norm();
  if (sin_half < kSmallAngle_rad) return 2.0 * q_err.vec();
  const double angle = 2.0 * std::atan2(sin_half, q_err.w());
  return (angle / sin_half) * q_err.vec();
}

NavFilterBatch::NavFilterBatch(const NavFilterConfig& config, int n_lanes) : config_(config), n_(n_lanes) {
  TOUCHDOWN_CHECK(n_lanes >= 1, n_lanes);
  validate_imu_config(config.imu, "NavFilterConfig.imu");
  TOUCHDOWN_CHECK(std::isfinite(config.gnss_extra_position_sigma_m) && config.gnss_extra_position_sigma_m >= 0.0 &&
                      std::isfinite(config.gnss_gate_chi2) && config.gnss_gate_chi2 >= 0.0,
                  config.gnss_extra_position_sigma_m, config.gnss_gate_chi2);
  w_ = (n_lanes + 7) / 8 * 8;
  w_IE_E_radps_ = Vec3(0.0, 0.0, config.earth.omega_radps());
  lanes_.resize(static_cast<std::size_t>(n_));
  const std::size_t w = static_cast<std::size_t>(w_);
  x_.assign(kXCount, w, 0.0);
  // Lanes not yet reset and padding lanes: a point on the equator at rest, unit attitude, so that
  // the mechanisation they run (its result discarded) stays finite.
  for (int l = 0; l < w_; ++l) {
    at_lane(x_, kXp, l) = wgs84::kA_m;
    at_lane(x_, kXq, l) = 1.0;
  }
  imu_.assign(6, w, 0.0);
  last_imu_.assign(7, w, 0.0);
  P_.assign(kN * kN, w, 0.0);
  A_.assign(kN * kN, w, 0.0);
  B_.assign(kN * kN, w, 0.0);
  phi_.assign(6 * kN, w, 0.0);
  q_extra_.assign(6, w, 0.0);
  active_.assign(1, w, 0.0);
  y_.assign(6, w, 0.0);
  R_.assign(36, w, 0.0);
  S_.assign(36, w, 0.0);
  L_.assign(36, w, 0.0);
  inv_d_.assign(6, w, 0.0);
  K_.assign(6 * kN, w, 0.0);
  N_.assign(6 * kN, w, 0.0);
  dx_.assign(kN, w, 0.0);
  nis_.assign(1, w, 0.0);
  chol_ok_.assign(1, w, 0.0);
  use_.assign(1, w, 0.0);
}

void NavFilterBatch::reset(int lane, const NavInitialEstimate& initial) {
  TOUCHDOWN_CHECK(lane >= 0 && lane < n_, lane, n_);
  TOUCHDOWN_CHECK(initial.q_EB.norm() > 0.0, initial.q_EB.norm());
  auto ok = [](const Vec3& s) { return s.allFinite() && (s.array() >= 0.0).all(); };
  TOUCHDOWN_CHECK(ok(initial.sigma_p_E_m) && ok(initial.sigma_v_E_mps) && ok(initial.sigma_att_E_rad) &&
                      ok(initial.sigma_gyro_bias_radps) && ok(initial.sigma_accel_bias_mps2),
                  "initial sigmas must be finite and >= 0");
  Lane& ln = lanes_[static_cast<std::size_t>(lane)];
  ln = Lane{};
  NavEstimate& e = ln.estimate;
  e.t_s = initial.t_s;
  e.p_EBcm_E_m = initial.p_EBcm_E_m;
  e.v_EBcm_E_mps = initial.v_EBcm_E_mps;
  e.q_EB = normalized_positive(initial.q_EB);
  e.gyro_bias_radps = initial.gyro_bias_radps;
  e.accel_bias_mps2 = initial.accel_bias_mps2;
  NavVector sigma;
  sigma << initial.sigma_p_E_m, initial.sigma_v_E_mps, initial.sigma_att_E_rad, initial.sigma_gyro_bias_radps,
      initial.sigma_accel_bias_mps2;
  const bool perfect = config_.mode == NavMode::perfect;
  for (int c = 0; c < kN; ++c)
    for (int r = 0; r < kN; ++r) at_lane(P_, el(r, c), lane) = (r == c && !perfect) ? sigma(r) * sigma(r) : 0.0;
  for (int k = 0; k < 3; ++k) {
    at_lane(x_, kXp + k, lane) = e.p_EBcm_E_m(k);
    at_lane(x_, kXv + k, lane) = e.v_EBcm_E_mps(k);
    at_lane(x_, kXbg + k, lane) = e.gyro_bias_radps(k);
    at_lane(x_, kXba + k, lane) = e.accel_bias_mps2(k);
  }
  at_lane(x_, kXq, lane) = e.q_EB.w();
  at_lane(x_, kXq + 1, lane) = e.q_EB.x();
  at_lane(x_, kXq + 2, lane) = e.q_EB.y();
  at_lane(x_, kXq + 3, lane) = e.q_EB.z();
  for (int k = 0; k < 7; ++k) at_lane(last_imu_, k, lane) = 0.0;
  refresh_estimate(lane);
  push_history(ln);
}

void NavFilterBatch::push_history(Lane& ln) {
  ln.history_head = (ln.history_head + 1) % kHistory;
  if (ln.history_size < kHistory) ++ln.history_size;
  HistoryEntry& e = ln.history[static_cast<std::size_t>(ln.history_head)];
  e.t_s = ln.estimate.t_s;
  e.p_E_m = ln.estimate.p_EBcm_E_m - ln.correction_p_E_m;
  e.v_E_mps = ln.estimate.v_EBcm_E_mps - ln.correction_v_E_mps;
}

bool NavFilterBatch::history_at(const Lane& ln, double t_s, Vec3& p_E_m, Vec3& v_E_mps) const {
  const HistoryEntry& newest = ln.history[static_cast<std::size_t>(ln.history_head)];
  if (t_s >= newest.t_s - kTimeTol_s) {
    p_E_m = newest.p_E_m + ln.correction_p_E_m;
    v_E_mps = newest.v_E_mps + ln.correction_v_E_mps;
    return true;
  }
  // Walk back from the newest entry to the first one at or before t_s, interpolate linearly.
  int newer = ln.history_head;
  for (int n = 1; n < ln.history_size; ++n) {
    const int older = (ln.history_head - n + kHistory) % kHistory;
    const HistoryEntry& a = ln.history[static_cast<std::size_t>(older)];
    if (a.t_s <= t_s + kTimeTol_s) {
      const HistoryEntry& b = ln.history[static_cast<std::size_t>(newer)];
      const double span = b.t_s - a.t_s;
      const double w = span > 0.0 ? std::clamp((t_s - a.t_s) / span, 0.0, 1.0) : 0.0;
      p_E_m = a.p_E_m + w * (b.p_E_m - a.p_E_m) + ln.correction_p_E_m;
      v_E_mps = a.v_E_mps + w * (b.v_E_mps - a.v_E_mps) + ln.correction_v_E_mps;
      return true;
    }
    newer = older;
  }
  return false;
}

void NavFilterBatch::set_step(double dt_s) {
  const ImuConfig& m = config_.imu;
  const double gyro_phi = std::exp(-dt_s / m.gyro.bias_gm_tau_s);
  const double accel_phi = std::exp(-dt_s / m.accel.bias_gm_tau_s);
  q_v_ = m.accel.vrw_mpspsqrts * m.accel.vrw_mpspsqrts * dt_s;
  q_att_ = m.gyro.arw_radpsqrts * m.gyro.arw_radpsqrts * dt_s;
  q_bg_ = m.gyro.bias_gm_sigma_radps * m.gyro.bias_gm_sigma_radps * (1.0 - gyro_phi * gyro_phi);
  q_ba_ = m.accel.bias_gm_sigma_mps2 * m.accel.bias_gm_sigma_mps2 * (1.0 - accel_phi * accel_phi);
  q_ie_half_ = quat_exp(-0.5 * dt_s * w_IE_E_radps_);
  q_ie_full_ = quat_exp(-dt_s * w_IE_E_radps_);
  const Mat3 W = skew(w_IE_E_radps_);
  ww_dt_ = W * W * dt_s;
  phi_vv_ = Mat3::Identity() - 2.0 * dt_s * W;
  phi_aa_ = Mat3::Identity() - dt_s * W;
  for (int j = 0; j < 3; ++j)
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l < w_; ++l) {
        at_lane(phi_, phi_el(kNavVel + j, kNavVel + k), l) = phi_vv_(j, k);
        at_lane(phi_, phi_el(kNavAtt + j, kNavAtt + k), l) = phi_aa_(j, k);
      }
  dt_s_ = dt_s;
}

void NavFilterBatch::propagate(const ImuSample* samples, const std::uint8_t* active, double dt_s) {
  TOUCHDOWN_CHECK(std::isfinite(dt_s) && dt_s > 0.0 && dt_s <= 1.0, dt_s);
  if (config_.mode == NavMode::perfect) {
    for (int l = 0; l < n_; ++l)
      if (active[l]) lanes_[static_cast<std::size_t>(l)].estimate.t_s += dt_s;
    return;
  }
  if (dt_s != dt_s_) set_step(dt_s);
  bool any = false;
  for (int l = 0; l < w_; ++l) {
    const bool on = l < n_ && active[l] != 0;
    active_[static_cast<std::size_t>(l)] = on ? 1.0 : 0.0;
    any = any || on;
    for (int k = 0; k < 3; ++k) {
      at_lane(imu_, k, l) = on ? samples[l].f_B_mps2(k) : 0.0;
      at_lane(imu_, 3 + k, l) = on ? samples[l].w_IB_B_radps(k) : 0.0;
    }
  }
  if (!any) return;
  mechanise();

  // --- P <- Phi P Phi^T + Q over lanes. Pass 1: A = P Phi^T, column c of A is the sum over the
  // nonzeros k of row c of Phi of Phi(c, k) P.col(k). Pass 2: P = Phi A, row c of P the same sum
  // over the rows of A, for the upper triangle only (the result is symmetric: the lower triangle
  // is its mirror, so P stays exactly symmetric). Block by block of 8 lanes. ---
  const double dt = dt_s;
  for (int b = 0; b < w_; b += kB) {
    // A block of finished (or padding) lanes keeps its P: nothing to do (A is scratch).
    bool block_active = false;
    for (int l = b; l < b + kB; ++l) block_active = block_active || active_[static_cast<std::size_t>(l)] != 0.0;
    if (!block_active) continue;
    // Pass 1: A = P Phi^T.
    for (int c = 0; c < kN; ++c) {
      if (c < kNavVel) {  // position row: {c, c + 3}
        for (int r = 0; r < kN; ++r) {
          double* __restrict o = blk(A_, el(r, c), b);
          const double* __restrict x0 = blk(P_, el(r, c), b);
          const double* __restrict x1 = blk(P_, el(r, c + 3), b);
#pragma omp simd
          for (int l = 0; l < kB; ++l) o[l] = x0[l] + dt * x1[l];
        }
      } else if (c < kNavGyroBias) {  // velocity and attitude rows: their nonzero columns; X(r, k) = P(r, k)
        const double* phi_row = blk(phi_, phi_el(c, 0), b);
        const double* x = blk(P_, 0, b);
        const auto out = [&](int r) { return blk(A_, el(r, c), b); };
        if (c < kNavAtt) transition_row(kVelCols, phi_row, x, kN * kB, kB, 0, out);
        else transition_row(kAttCols, phi_row, x, kN * kB, kB, 0, out);
      } else {
        for (int r = 0; r < kN; ++r) copy8(blk(A_, el(r, c), b), blk(P_, el(r, c), b));
      }
    }
    // Pass 2: P = Phi A for r >= c, plus Q on the diagonal, mirrored, active lanes only.
    const double* act = active_.data() + b;
    alignas(64) double z[kN][kB];
    for (int c = 0; c < kN; ++c) {
      if (c < kNavVel) {
        for (int r = c; r < kN; ++r) {
          const double* __restrict x0 = blk(A_, el(c, r), b);
          const double* __restrict x1 = blk(A_, el(c + 3, r), b);
#pragma omp simd
          for (int l = 0; l < kB; ++l) z[r][l] = x0[l] + dt * x1[l];
        }
      } else if (c < kNavGyroBias) {  // X(k, r) = A(k, r): the rows of A
        const double* phi_row = blk(phi_, phi_el(c, 0), b);
        const double* x = blk(A_, 0, b);
        const auto out = [&](int r) { return z[r]; };
        if (c < kNavAtt) transition_row(kVelCols, phi_row, x, kB, kN * kB, c, out);
        else transition_row(kAttCols, phi_row, x, kB, kN * kB, c, out);
      } else {
        for (int r = c; r < kN; ++r) copy8(z[r], blk(A_, el(c, r), b));
      }
      // Process noise (diagonal): white noise densities, GM driving noise (set_step), and the change
      // of M f, M w.
      double q = 0.0;
      const double* qx = nullptr;
      if (c >= kNavVel && c < kNavAtt) q = q_v_;
      else if (c >= kNavAtt && c < kNavGyroBias) q = q_att_;
      else if (c >= kNavGyroBias && c < kNavAccelBias) q = q_bg_, qx = blk(q_extra_, c - kNavGyroBias, b);
      else if (c >= kNavAccelBias) q = q_ba_, qx = blk(q_extra_, 3 + c - kNavAccelBias, b);
      if (qx != nullptr) {
#pragma omp simd
        for (int l = 0; l < kB; ++l) z[c][l] += q + qx[l];
      } else {
#pragma omp simd
        for (int l = 0; l < kB; ++l) z[c][l] += q;
      }
      for (int r = c; r < kN; ++r) {
        double* o = blk(P_, el(c, r), b);
        double* o_t = blk(P_, el(r, c), b);
#pragma omp simd
        for (int l = 0; l < kB; ++l) {
          const double v = act[l] != 0.0 ? z[r][l] : o[l];
          o[l] = v;
          o_t[l] = v;
        }
      }
    }
  }
  for (int l = 0; l < n_; ++l) {
    if (!active[l]) continue;
    Lane& ln = lanes_[static_cast<std::size_t>(l)];
    ln.estimate.t_s += dt_s;
    ln.propagated = true;
    refresh_estimate(l);
    push_history(ln);
  }
}

void NavFilterBatch::refresh_estimate(int l) {
  Lane& ln = lanes_[static_cast<std::size_t>(l)];
  NavEstimate& e = ln.estimate;
  for (int k = 0; k < 3; ++k) {
    e.p_EBcm_E_m(k) = at_lane(x_, kXp + k, l);
    e.v_EBcm_E_mps(k) = at_lane(x_, kXv + k, l);
    e.gyro_bias_radps(k) = at_lane(x_, kXbg + k, l);
    e.accel_bias_mps2(k) = at_lane(x_, kXba + k, l);
    e.f_B_mps2(k) = at_lane(last_imu_, k, l) - e.accel_bias_mps2(k);
    e.w_IB_B_radps(k) = at_lane(last_imu_, 3 + k, l) - e.gyro_bias_radps(k);
  }
  e.q_EB = Quat(at_lane(x_, kXq, l), at_lane(x_, kXq + 1, l), at_lane(x_, kXq + 2, l), at_lane(x_, kXq + 3, l));
  for (int k = 0; k < kN; ++k) e.covariance_diag(k) = at_lane(P_, el(k, k), l);
}

void NavFilterBatch::mechanise() {
  // --- Nominal state of every lane (Groves sec. 5.2, ECEF mechanisation; file comment) and its
  // entries of the transition Phi = I + F dt, as one branch-free loop over the lanes (the lanes not
  // active keep their state: selects). The blocks that depend only on dt and w_IE (position-velocity,
  // velocity-velocity, attitude-attitude, the centrifugal part of velocity-position) come from
  // set_step(); here the ones that change every step. Quaternions are (w, x, y, z) Hamilton
  // products, as Eigen's. ---
  const double dt = dt_s_;
  const double om = w_IE_E_radps_.z();  // w_IE = (0, 0, om)
  const GravityField grav = config_.gravity;
  const ImuConfig& m = config_.imu;
  const double sf_g2 = m.gyro.scale_factor_sigma * m.gyro.scale_factor_sigma;
  const double mis_g2 = m.gyro.misalignment_sigma_rad * m.gyro.misalignment_sigma_rad;
  const double sf_a2 = m.accel.scale_factor_sigma * m.accel.scale_factor_sigma;
  const double mis_a2 = m.accel.misalignment_sigma_rad * m.accel.misalignment_sigma_rad;
  const double model_m = config_.model_scale_misalignment ? 1.0 : 0.0;
  const Quat qh = q_ie_half_, qf = q_ie_full_;
  const Mat3 ww = ww_dt_;
  for (int b = 0; b < w_; b += kB) {
  const double* act = blk(active_, 0, b);
  double* X[16];
  for (int k = 0; k < 16; ++k) X[k] = blk(x_, k, b);
  double* F[6];
  for (int k = 0; k < 6; ++k) F[k] = blk(imu_, k, b);
  double* Lst[7];
  for (int k = 0; k < 7; ++k) Lst[k] = blk(last_imu_, k, b);
  double* QX[6];
  for (int k = 0; k < 6; ++k) QX[k] = blk(q_extra_, k, b);
  double* VP[9];
  double* VA[9];
  double* RV[9];
  double* RA[9];
  for (int j = 0; j < 3; ++j)
    for (int k = 0; k < 3; ++k) {
      VP[3 * j + k] = blk(phi_, phi_el(kNavVel + j, kNavPos + k), b);
      VA[3 * j + k] = blk(phi_, phi_el(kNavVel + j, kNavAtt + k), b);
      RV[3 * j + k] = blk(phi_, phi_el(kNavVel + j, kNavAccelBias + k), b);
      RA[3 * j + k] = blk(phi_, phi_el(kNavAtt + j, kNavGyroBias + k), b);
    }
  const auto qmul = [](double aw, double ax, double ay, double az, double bw, double bx, double by, double bz,
                       double& w, double& x, double& y, double& z) {
    w = aw * bw - ax * bx - ay * by - az * bz;
    x = aw * bx + ax * bw + ay * bz - az * by;
    y = aw * by - ax * bz + ay * bw + az * bx;
    z = aw * bz + ax * by - ay * bx + az * bw;
  };
#pragma omp simd
  for (int l = 0; l < kB; ++l) {
    const bool on = act[l] != 0.0;
    const double px = X[kXp][l], py = X[kXp + 1][l], pz = X[kXp + 2][l];
    const double vx = X[kXv][l], vy = X[kXv + 1][l], vz = X[kXv + 2][l];
    const double qw = X[kXq][l], qx = X[kXq + 1][l], qy = X[kXq + 2][l], qz = X[kXq + 3][l];
    const double fx = F[0][l] - X[kXba][l], fy = F[1][l] - X[kXba + 1][l], fz = F[2][l] - X[kXba + 2][l];
    const double wx = F[3][l] - X[kXbg][l], wy = F[4][l] - X[kXbg + 1][l], wz = F[5][l] - X[kXbg + 2][l];
    // Exp_B(w dt / 2) (Sola 2017 sec. 4.4; second-order series below kSmallAngle_rad), and
    // Exp_B(w dt) = Exp_B(w dt / 2)^2 (same axis).
    const double tx = 0.5 * dt * wx, ty = 0.5 * dt * wy, tz = 0.5 * dt * wz;
    const double angle = std::sqrt(tx * tx + ty * ty + tz * tz);
    const bool small = angle < kSmallAngle_rad;
    double sin_h, cos_h;
    simd_math::sincos(0.5 * angle, sin_h, cos_h);
    const double sc = small ? 0.5 : sin_h / (small ? 1.0 : angle);
    const double hw = small ? 1.0 : cos_h, hx = sc * tx, hy = sc * ty, hz = sc * tz;
    // Mid-interval attitude q_ie_half * q * q_body_half, normalised, and its rotation matrix.
    double aw, ax, ay, az, mw, mx, my, mz;
    qmul(qh.w(), qh.x(), qh.y(), qh.z(), qw, qx, qy, qz, aw, ax, ay, az);
    qmul(aw, ax, ay, az, hw, hx, hy, hz, mw, mx, my, mz);
    const double inv_m = 1.0 / std::sqrt(mw * mw + mx * mx + my * my + mz * mz);
    mw *= inv_m, mx *= inv_m, my *= inv_m, mz *= inv_m;
    const double r00 = 1.0 - 2.0 * (my * my + mz * mz), r01 = 2.0 * (mx * my - mz * mw), r02 = 2.0 * (mx * mz + my * mw);
    const double r10 = 2.0 * (mx * my + mz * mw), r11 = 1.0 - 2.0 * (mx * mx + mz * mz), r12 = 2.0 * (my * mz - mx * mw);
    const double r20 = 2.0 * (mx * mz - my * mw), r21 = 2.0 * (my * mz + mx * mw), r22 = 1.0 - 2.0 * (mx * mx + my * my);
    const double fEx = r00 * fx + r01 * fy + r02 * fz;
    const double fEy = r10 * fx + r11 * fy + r12 * fz;
    const double fEz = r20 * fx + r21 * fy + r22 * fz;
    double gx, gy, gz;
    gravitation_E(grav, px, py, pz, gx, gy, gz);
    // a = f_E + g - 2 w_IE x v - w_IE x (w_IE x p), w_IE = (0, 0, om).
    const double ax_E = fEx + gx + 2.0 * om * vy + om * om * px;
    const double ay_E = fEy + gy - 2.0 * om * vx + om * om * py;
    const double az_E = fEz + gz;
    const double nvx = vx + dt * ax_E, nvy = vy + dt * ay_E, nvz = vz + dt * az_E;
    const double npx = px + 0.5 * dt * (vx + nvx), npy = py + 0.5 * dt * (vy + nvy), npz = pz + 0.5 * dt * (vz + nvz);
    // Transition blocks of this step: G dt - ww_dt (G = GM / r^3 (3 u u^T - I)), -[f_E]x dt, -R dt.
    const double r2 = px * px + py * py + pz * pz;
    const double r = std::sqrt(r2);
    const double k_g = grav.gm_m3ps2 / (r2 * r) * dt;
    const double ux = px / r, uy = py / r, uz = pz / r;
    const double u[3] = {ux, uy, uz};
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) VP[3 * j + k][l] = k_g * (3.0 * u[j] * u[k] - (j == k ? 1.0 : 0.0)) - ww(j, k);
    VA[0][l] = 0.0, VA[1][l] = fEz * dt, VA[2][l] = -fEy * dt;
    VA[3][l] = -fEz * dt, VA[4][l] = 0.0, VA[5][l] = fEx * dt;
    VA[6][l] = fEy * dt, VA[7][l] = -fEx * dt, VA[8][l] = 0.0;
    const double rr[9] = {r00, r01, r02, r10, r11, r12, r20, r21, r22};
    for (int e = 0; e < 9; ++e) {
      RV[e][l] = -rr[e] * dt;
      RA[e][l] = -rr[e] * dt;
    }
    // Process noise from the change of M f, M w (file comment): var_i = sf^2 dx_i^2 + mis^2 sum_{j != i} dx_j^2.
    const double have = Lst[6][l];
    double dwv[3], dfv[3];
    for (int k = 0; k < 3; ++k) {
      dwv[k] = F[3 + k][l] - have * Lst[3 + k][l];
      dfv[k] = F[k][l] - have * Lst[k][l];
    }
    const double dw2[3] = {dwv[0] * dwv[0], dwv[1] * dwv[1], dwv[2] * dwv[2]};
    const double df2[3] = {dfv[0] * dfv[0], dfv[1] * dfv[1], dfv[2] * dfv[2]};
    const double dw_tot = dw2[0] + dw2[1] + dw2[2], df_tot = df2[0] + df2[1] + df2[2];
    for (int k = 0; k < 3; ++k) {
      QX[k][l] = model_m * (sf_g2 * dw2[k] + mis_g2 * (dw_tot - dw2[k]));
      QX[3 + k][l] = model_m * (sf_a2 * df2[k] + mis_a2 * (df_tot - df2[k]));
    }
    // New attitude q_ie_full * q * q_body_full, normalised.
    const double bw = hw * hw - (hx * hx + hy * hy + hz * hz), bx = 2.0 * hw * hx, by = 2.0 * hw * hy, bz = 2.0 * hw * hz;
    double cw, cx, cy, cz, nw, nx, ny, nz;
    qmul(qf.w(), qf.x(), qf.y(), qf.z(), qw, qx, qy, qz, cw, cx, cy, cz);
    qmul(cw, cx, cy, cz, bw, bx, by, bz, nw, nx, ny, nz);
    const double inv_n = 1.0 / std::sqrt(nw * nw + nx * nx + ny * ny + nz * nz);
    X[kXp][l] = on ? npx : px;
    X[kXp + 1][l] = on ? npy : py;
    X[kXp + 2][l] = on ? npz : pz;
    X[kXv][l] = on ? nvx : vx;
    X[kXv + 1][l] = on ? nvy : vy;
    X[kXv + 2][l] = on ? nvz : vz;
    X[kXq][l] = on ? nw * inv_n : qw;
    X[kXq + 1][l] = on ? nx * inv_n : qx;
    X[kXq + 2][l] = on ? ny * inv_n : qy;
    X[kXq + 3][l] = on ? nz * inv_n : qz;
    for (int k = 0; k < 6; ++k) Lst[k][l] = on ? F[k][l] : Lst[k][l];
    Lst[6][l] = on ? 1.0 : have;
  }
  }
}

void NavFilterBatch::factor_innovation_covariance() {
  // S = P[0:6, 0:6] + R for the lanes in use, the identity elsewhere (whatever their P holds), then
  // S = L L^T column by column (Cholesky-Banachiewicz), over blocks of lanes; a lane whose pivot is
  // not positive gets chol_ok_ = 0 and a unit pivot, so that its numbers stay finite. Then the
  // normalised innovation squared y^T S^-1 y = |L^-1 y|^2 (forward substitution, z in dx_[0:6]).
  for (int b = 0; b < w_; b += kB) {
    const double* use = use_.data() + b;
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 6; ++i) {
        const double* __restrict p = blk(P_, el(i, j), b);
        const double* __restrict r = blk(R_, el6(i, j), b);
        double* __restrict s = blk(S_, el6(i, j), b);
        const double id = i == j ? 1.0 : 0.0;
#pragma omp simd
        for (int l = 0; l < kB; ++l) s[l] = use[l] != 0.0 ? p[l] + r[l] : id;
      }
    double* __restrict ok = chol_ok_.data() + b;
#pragma omp simd
    for (int l = 0; l < kB; ++l) ok[l] = 1.0;
    for (int j = 0; j < 6; ++j) {
      double* __restrict ljj = blk(L_, el6(j, j), b);
      double* __restrict inv = blk(inv_d_, j, b);
      copy8(ljj, blk(S_, el6(j, j), b));
      for (int k = 0; k < j; ++k) {
        const double* __restrict ljk = blk(L_, el6(j, k), b);
#pragma omp simd
        for (int l = 0; l < kB; ++l) ljj[l] -= ljk[l] * ljk[l];
      }
#pragma omp simd
      for (int l = 0; l < kB; ++l) {
        const bool pos = ljj[l] > 0.0;
        ok[l] = pos ? ok[l] : 0.0;
        ljj[l] = pos ? std::sqrt(ljj[l]) : 1.0;
        inv[l] = 1.0 / ljj[l];
      }
      for (int i = j + 1; i < 6; ++i) {
        double* __restrict lij = blk(L_, el6(i, j), b);
        copy8(lij, blk(S_, el6(i, j), b));
        for (int k = 0; k < j; ++k) fms8(lij, blk(L_, el6(i, k), b), blk(L_, el6(j, k), b));
#pragma omp simd
        for (int l = 0; l < kB; ++l) lij[l] *= inv[l];
      }
    }
    double* __restrict nis = nis_.data() + b;
    zero8(nis);
    for (int j = 0; j < 6; ++j) {
      double* __restrict z = blk(dx_, j, b);
      const double* __restrict inv = blk(inv_d_, j, b);
      copy8(z, blk(y_, j, b));
      for (int k = 0; k < j; ++k) fms8(z, blk(L_, el6(j, k), b), blk(dx_, k, b));
#pragma omp simd
      for (int l = 0; l < kB; ++l) {
        z[l] *= inv[l];
        nis[l] += z[l] * z[l];
      }
    }
  }
}

void NavFilterBatch::update_gnss(const GnssFix* const* fixes, GnssUpdateResult* results) {
  const int w = w_;  // lane arrays are w_ long (padding lanes stay unused)
  bool any = false;
  const double extra_m2 = config_.gnss_extra_position_sigma_m * config_.gnss_extra_position_sigma_m;
  for (int l = 0; l < w; ++l) {
    use_[static_cast<std::size_t>(l)] = 0.0;
    for (int k = 0; k < 6; ++k) at_lane(y_, k, l) = 0.0;
    if (l >= n_) continue;
    results[l] = GnssUpdateResult::ignored;
    const GnssFix* fix = fixes[l];
    if (fix == nullptr || config_.mode == NavMode::perfect) continue;
    Lane& ln = lanes_[static_cast<std::size_t>(l)];
    Vec3 p_ref_E_m, v_ref_E_mps;
    if (!history_at(ln, fix->t_valid_s, p_ref_E_m, v_ref_E_mps)) {
      ++ln.n_rejected;
      results[l] = GnssUpdateResult::too_old;
      continue;
    }
    const Vec3 dp = fix->p_EBcm_E_m - p_ref_E_m, dv = fix->v_EBcm_E_mps - v_ref_E_mps;
    for (int k = 0; k < 3; ++k) {
      at_lane(y_, k, l) = dp(k);
      at_lane(y_, 3 + k, l) = dv(k);
    }
    const double var_v = fix->sigma_v_mps * fix->sigma_v_mps;
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 6; ++i) {
        double rij = 0.0;
        if (i < 3 && j < 3) rij = fix->R_p_E_m2(i, j) + (i == j ? extra_m2 : 0.0);
        else if (i == j) rij = var_v;
        at_lane(R_, el6(i, j), l) = rij;
      }
    use_[static_cast<std::size_t>(l)] = 1.0;
    any = true;
  }
  if (!any) return;
  factor_innovation_covariance();

  // Gate and lock-out recovery, lane by lane (file comment).
  const auto reject = [&](int l) {  // the fix is not taken: counted, the lane's P untouched
    ++lanes_[static_cast<std::size_t>(l)].n_rejected;
    results[l] = GnssUpdateResult::gated;
    use_[static_cast<std::size_t>(l)] = 0.0;
  };
  bool any_reset = false;
  for (int l = 0; l < n_; ++l) {
    if (use_[static_cast<std::size_t>(l)] == 0.0) continue;
    Lane& ln = lanes_[static_cast<std::size_t>(l)];
    if (chol_ok_[static_cast<std::size_t>(l)] == 0.0) {
      reject(l);
      continue;
    }
    ln.last_nis = nis_[static_cast<std::size_t>(l)];
    results[l] = GnssUpdateResult::applied;
    if (config_.gnss_gate_chi2 > 0.0 && ln.last_nis > config_.gnss_gate_chi2) {
      if (config_.gnss_gate_reset_fixes <= 0 || ln.consecutive_gated < config_.gnss_gate_reset_fixes) {
        ++ln.consecutive_gated;
        reject(l);
        continue;
      }
      // Lock-out: the filter's position and velocity variances are below what the fixes say. Raise
      // them by the innovation and take the fix (a covariance inflation, not a state reset: the
      // cross-covariances that let the fix correct attitude and biases stay).
      for (int i = 0; i < 6; ++i) at_lane(P_, el(i, i), l) += at_lane(y_, i, l) * at_lane(y_, i, l);
      results[l] = GnssUpdateResult::reset;
      any_reset = true;
    }
  }
  if (any_reset) {
    // Refactor (the lanes without a reset get the same factor again, bit for bit).
    factor_innovation_covariance();
    for (int l = 0; l < n_; ++l) {
      if (use_[static_cast<std::size_t>(l)] == 0.0 || results[l] != GnssUpdateResult::reset) continue;
      if (chol_ok_[static_cast<std::size_t>(l)] == 0.0) reject(l);
      else ++lanes_[static_cast<std::size_t>(l)].n_gate_resets;
    }
  }
  bool any_use = false;
  for (int l = 0; l < n_; ++l) any_use = any_use || use_[static_cast<std::size_t>(l)] != 0.0;
  if (!any_use) return;

  for (int b = 0; b < w_; b += kB) {  // blocks without a lane taking a fix keep their P as it is
    bool block_in_use = false;
    for (int l = b; l < b + kB; ++l) block_in_use = block_in_use || use_[static_cast<std::size_t>(l)] != 0.0;
    if (block_in_use) update_block(b);
  }

  // Injection (file comment) and the same correction for the stored history, lane by lane.
  for (int l = 0; l < n_; ++l) {
    if (use_[static_cast<std::size_t>(l)] == 0.0) continue;
    Lane& ln = lanes_[static_cast<std::size_t>(l)];
    NavVector dx;
    for (int k = 0; k < kN; ++k) dx(k) = at_lane(dx_, k, l);
    const Vec3 dp = dx.segment<3>(kNavPos), dv = dx.segment<3>(kNavVel), dtheta = dx.segment<3>(kNavAtt);
    for (int k = 0; k < 3; ++k) {
      at_lane(x_, kXp + k, l) += dp(k);
      at_lane(x_, kXv + k, l) += dv(k);
      at_lane(x_, kXbg + k, l) += dx(kNavGyroBias + k);
      at_lane(x_, kXba + k, l) += dx(kNavAccelBias + k);
    }
    const Quat q(at_lane(x_, kXq, l), at_lane(x_, kXq + 1, l), at_lane(x_, kXq + 2, l), at_lane(x_, kXq + 3, l));
    const Quat q_new = (quat_exp(dtheta) * q).normalized();
    at_lane(x_, kXq, l) = q_new.w();
    at_lane(x_, kXq + 1, l) = q_new.x();
    at_lane(x_, kXq + 2, l) = q_new.y();
    at_lane(x_, kXq + 3, l) = q_new.z();
    ln.correction_p_E_m += dp;  // the history's entries carry it from now on (push_history, history_at)
    ln.correction_v_E_mps += dv;
    ln.consecutive_gated = 0;
    ++ln.n_applied;
    refresh_estimate(l);
  }
}

void NavFilterBatch::set_truth(int lane, const NavTruth& truth) {
  if (config_.mode != NavMode::perfect) return;
  NavEstimate& e = lanes_[static_cast<std::size_t>(lane)].estimate;
  e.t_s = truth.t_s;
  e.p_EBcm_E_m = truth.p_EBcm_E_m;
  e.v_EBcm_E_mps = truth.v_EBcm_E_mps;
  e.q_EB = truth.q_EB;
  e.w_IB_B_radps = truth.w_IB_B_radps;
  e.f_B_mps2 = truth.f_B_mps2;
  e.gyro_bias_radps.setZero();
  e.accel_bias_mps2.setZero();
  e.covariance_diag.setZero();
}

void NavFilterBatch::update_block(int b) {
  const double* use = use_.data() + b;
  // Row by row of the 15x6 factors, with that row of K (and of N) held in registers.
  V8 L[6][6], inv[6];
  for (int j = 0; j < 6; ++j) {
    inv[j] = load8(blk(inv_d_, j, b));
    for (int k = 0; k < j; ++k) L[j][k] = load8(blk(L_, el6(j, k), b));
  }
  V8 y[6];
  for (int j = 0; j < 6; ++j) y[j] = load8(blk(y_, j, b));
  const V8 zero = {};
  const V8 in_use = load8(use);
  for (int r = 0; r < kN; ++r) {
    // K(r, :) = P(r, 0:6) S^-1: z L^T = P(r, 0:6) forward, then k L = z backward.
    V8 k[6];
    for (int j = 0; j < 6; ++j) {
      V8 x = load8(blk(P_, el(r, j), b));
      for (int m = 0; m < j; ++m) x -= L[j][m] * k[m];
      k[j] = x * inv[j];
    }
    for (int j = 5; j >= 0; --j) {
      V8 x = k[j];
      for (int m = j + 1; m < 6; ++m) x -= L[m][j] * k[m];
      k[j] = x * inv[j];
    }
    // Lanes not updated: zero gain (their P is kept below anyway).
    for (int j = 0; j < 6; ++j) {
      k[j] = in_use != 0.0 ? k[j] : zero;
      store8(blk(K_, el15x6(r, j), b), k[j]);
    }
    // dx(r) = K(r, :) y.
    V8 d = k[0] * y[0];
    for (int j = 1; j < 6; ++j) d += k[j] * y[j];
    store8(blk(dx_, r, b), d);
  }
  // Joseph form P = (I - K H) P (I - K H)^T + K R K^T, expanded for H = [I 0] so that only 15x6
  // factors appear: M = (I - K H) P = P - K (H P), with H P the first six rows of P;
  // M (I - K H)^T = M - (M H^T) K^T with M H^T the first six columns of M; so
  // P = M + (K R - M H^T) K^T. The same value as the dense form (the products are reassociated).
  // M in A_, N = K R - M H^T in N_, the new P in B_. The new P is symmetric, so only its upper
  // triangle (j >= r) is formed and mirrored (session 22; all 225 entries before, averaged with
  // their mirrors afterwards): that needs M(r, j) for j >= r and, for N, j < 6; about 2400
  // multiply-adds instead of 3200.
  for (int r = 0; r < kN; ++r) {
    V8 k[6];
    for (int j = 0; j < 6; ++j) k[j] = load8(blk(K_, el15x6(r, j), b));
    for (int j = 0; j < kN; ++j) {
      if (j >= 6 && j < r) continue;  // below the diagonal and right of H^T: not needed
      V8 m = load8(blk(P_, el(r, j), b));
      for (int q = 0; q < 6; ++q) m -= k[q] * load8(blk(P_, el(q, j), b));
      store8(blk(A_, el(r, j), b), m);
    }
    for (int j = 0; j < 6; ++j) {
      V8 n = -load8(blk(A_, el(r, j), b));
      for (int q = 0; q < 6; ++q) n += k[q] * load8(blk(R_, el6(q, j), b));
      store8(blk(N_, el15x6(r, j), b), n);
    }
  }
  for (int r = 0; r < kN; ++r) {
    V8 n[6];
    for (int q = 0; q < 6; ++q) n[q] = load8(blk(N_, el15x6(r, q), b));
    for (int j = r; j < kN; ++j) {
      V8 v = load8(blk(A_, el(r, j), b));
      for (int q = 0; q < 6; ++q) v += n[q] * load8(blk(K_, el15x6(j, q), b));
      store8(blk(B_, el(r, j), b), v);
      store8(blk(B_, el(j, r), b), v);
    }
  }
  // Covariance reset for the attitude error (Sola 2017, sec. 6.3): B <- G B G^T on the attitude rows
  // and columns, G_theta = I - [dtheta / 2]x with dtheta = dx[6:9].
  alignas(64) double g[9][kB];
  {
    const double* d0 = blk(dx_, kNavAtt, b);
    const double* d1 = blk(dx_, kNavAtt + 1, b);
    const double* d2 = blk(dx_, kNavAtt + 2, b);
#pragma omp simd
    for (int l = 0; l < kB; ++l) {  // row-major: g[3 a + c] = G(a, c)
      const double hx = 0.5 * d0[l], hy = 0.5 * d1[l], hz = 0.5 * d2[l];
      g[0][l] = 1.0;
      g[1][l] = hz;
      g[2][l] = -hy;
      g[3][l] = -hz;
      g[4][l] = 1.0;
      g[5][l] = hx;
      g[6][l] = hy;
      g[7][l] = -hx;
      g[8][l] = 1.0;
    }
  }
  for (int j = 0; j < kN; ++j) {  // rows: B[6 + a, j] = sum_c G(a, c) B[6 + c, j]
    double* __restrict b0 = blk(B_, el(kNavAtt, j), b);
    double* __restrict b1 = blk(B_, el(kNavAtt + 1, j), b);
    double* __restrict b2 = blk(B_, el(kNavAtt + 2, j), b);
#pragma omp simd
    for (int l = 0; l < kB; ++l) {
      const double x0 = b0[l], x1 = b1[l], x2 = b2[l];
      b0[l] = g[0][l] * x0 + g[1][l] * x1 + g[2][l] * x2;
      b1[l] = g[3][l] * x0 + g[4][l] * x1 + g[5][l] * x2;
      b2[l] = g[6][l] * x0 + g[7][l] * x1 + g[8][l] * x2;
    }
  }
  for (int i = 0; i < kN; ++i) {  // columns: B[i, 6 + a] = sum_c B[i, 6 + c] G(a, c)
    double* __restrict b0 = blk(B_, el(i, kNavAtt), b);
    double* __restrict b1 = blk(B_, el(i, kNavAtt + 1), b);
    double* __restrict b2 = blk(B_, el(i, kNavAtt + 2), b);
#pragma omp simd
    for (int l = 0; l < kB; ++l) {
      const double x0 = b0[l], x1 = b1[l], x2 = b2[l];
      b0[l] = x0 * g[0][l] + x1 * g[1][l] + x2 * g[2][l];
      b1[l] = x0 * g[3][l] + x1 * g[4][l] + x2 * g[5][l];
      b2[l] = x0 * g[6][l] + x1 * g[7][l] + x2 * g[8][l];
    }
  }
  // P <- (B + B^T) / 2 for the updated lanes (removes the rounding asymmetry of the attitude
  // reset's products; B itself is symmetric above).
  for (int j = 0; j < kN; ++j)
    for (int i = 0; i <= j; ++i) {
      const double* bij = blk(B_, el(i, j), b);
      const double* bji = blk(B_, el(j, i), b);
      double* pij = blk(P_, el(i, j), b);
      double* pji = blk(P_, el(j, i), b);
#pragma omp simd
      for (int l = 0; l < kB; ++l) {
        const double v = use[l] != 0.0 ? 0.5 * (bij[l] + bji[l]) : pij[l];
        pij[l] = v;
        pji[l] = v;
      }
    }
}

NavMatrix NavFilterBatch::covariance(int lane) const {
  TOUCHDOWN_CHECK(lane >= 0 && lane < n_, lane, n_);
  NavMatrix P;
  for (int c = 0; c < kN; ++c)
    for (int r = 0; r < kN; ++r) P(r, c) = at_lane(P_, el(r, c), lane);
  return P;
}

NavMatrix NavFilterBatch::transition_matrix(int lane) const {
  TOUCHDOWN_CHECK(lane >= 0 && lane < n_, lane, n_);
  NavMatrix Phi = NavMatrix::Identity();
  if (!lanes_[static_cast<std::size_t>(lane)].propagated) return Phi;
  for (int j = 0; j < 3; ++j) Phi(kNavPos + j, kNavVel + j) = dt_s_;
  for (int row = kNavVel; row < kNavGyroBias; ++row)
    for (int c = 0; c < kN; ++c) Phi(row, c) = at_lane(phi_, phi_el(row, c), lane);
  return Phi;
}

NavFilter::NavFilter(const NavFilterConfig& config, const NavInitialEstimate& initial) : batch_(config, 1) {
  batch_.reset(0, initial);
}

void NavFilter::propagate(const ImuSample& imu, double dt_s) {
  const std::uint8_t on = 1;
  batch_.propagate(&imu, &on, dt_s);
}

GnssUpdateResult NavFilter::update_gnss(const GnssFix& fix) {
  const GnssFix* fixes[1] = {&fix};
  GnssUpdateResult result = GnssUpdateResult::ignored;
  batch_.update_gnss(fixes, &result);
  return result;
}

}  // namespace touchdown::core
