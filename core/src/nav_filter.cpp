#include "core/nav_filter.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>

#include "common/error.h"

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

/// Variance per axis of the change of M x when x changes by dx, for independent elements of M with
/// sigma `sf` on the diagonal and `mis` off it: var_i = sf^2 dx_i^2 + mis^2 sum_{j != i} dx_j^2.
Vec3 scale_misalignment_variance(double sf, double mis, const Vec3& dx) {
  const Vec3 dx2 = dx.cwiseAbs2();
  const double total = dx2.sum();
  return (sf * sf) * dx2 + (mis * mis) * (Vec3::Constant(total) - dx2);
}

/// acc += sum_{k in [k0, k1)} Phi(c, k) X.col(k) (X column-major, columns of kNavStates; acc not in X).
inline void accumulate_columns(const double* __restrict x, const NavMatrix& Phi, int c, int k0, int k1,
                               double* __restrict acc) {
  for (int k = k0; k < k1; ++k) {
    const double a = Phi(c, k);
    const double* xk = x + k * kNavStates;
    for (int r = 0; r < kNavStates; ++r) acc[r] += a * xk[r];
  }
}

/// Y = X Phi^T for the transition's block structure (header comment), column by column: column c of
/// Y is sum_k Phi(c, k) X.col(k) over the nonzeros of row c of Phi, so every operation is an axpy on a
/// contiguous 15-vector (column-major storage) that the compiler vectorises. Rows of Phi: position
/// {I, dt I} at columns {c, c + 3}; velocity: columns 0-8 and 12-14; attitude: columns 6-11; bias rows
/// identity. 60 axpys of 15 (900 multiply-adds) with no strided access; the previous version did the
/// same count as 3-row strided block products, a dense product would be 3375. The zeros skipped are
/// structural (F has no other entries), so the result equals the dense X Phi^T up to the order of the
/// additions. (Tried and measured no faster on the AVX-512 development machine: columns padded to 16
/// rows, and Phi P Phi^T = P + U + U^T + D U with U = P (Phi - I)^T, which avoids the full transpose.)
void multiply_by_transition_transpose(const NavMatrix& X, const NavMatrix& Phi, NavMatrix& Y) {
  constexpr int n = kNavStates;
  const double* __restrict x = X.data();
  double* __restrict y = Y.data();
  for (int j = 0; j < 3; ++j) {
    const int c = kNavPos + j;
    const double dt = Phi(c, kNavVel + j);
    const double* xp = x + c * n;
    const double* xv = x + (kNavVel + j) * n;
    for (int r = 0; r < n; ++r) y[c * n + r] = xp[r] + dt * xv[r];
  }
  for (int j = 0; j < 3; ++j) {
    double* acc = y + (kNavVel + j) * n;
    for (int r = 0; r < n; ++r) acc[r] = 0.0;
    accumulate_columns(x, Phi, kNavVel + j, kNavPos, kNavGyroBias, acc);
    accumulate_columns(x, Phi, kNavVel + j, kNavAccelBias, kNavStates, acc);
  }
  for (int j = 0; j < 3; ++j) {
    double* acc = y + (kNavAtt + j) * n;
    for (int r = 0; r < n; ++r) acc[r] = 0.0;
    accumulate_columns(x, Phi, kNavAtt + j, kNavAtt, kNavAccelBias, acc);
  }
  Y.rightCols<6>() = X.rightCols<6>();
}

using Mat15x6 = Eigen::Matrix<double, kNavStates, 6>;
using Mat6x15 = Eigen::Matrix<double, 6, kNavStates>;

/// Y.col(j) += sum_k coef(k, j) A.col(k) for the 15 columns of Y (A 15x6): Y += A C with C(k, j) =
/// coef(k, j), as contiguous axpys (the products of the GNSS update).
template <class Coef>
void add_product_15x6(NavMatrix& Y, const Mat15x6& A, Coef coef) {
  const double* __restrict a = A.data();
  double* __restrict y = Y.data();
  for (int j = 0; j < kNavStates; ++j) {
    double* __restrict yj = y + j * kNavStates;
    for (int k = 0; k < 6; ++k) {
      const double c = coef(k, j);
      const double* __restrict ak = a + k * kNavStates;
      for (int r = 0; r < kNavStates; ++r) yj[r] += c * ak[r];
    }
  }
}

/// Solves X S = B in place for X (rows of B: any count R) with S = L L^T, L lower triangular 6x6 with
/// inverse diagonal `inv_d`: Z L^T = B column by column forward, then X L = Z backward. Every step is an
/// axpy on a contiguous column of R, so the 15-row case (the gain) vectorises; no division in the loop.
template <int R>
void solve_right_cholesky_6(const Mat6& L, const Vec6& inv_d, Eigen::Matrix<double, R, 6>& B) {
  for (int j = 0; j < 6; ++j) {  // (Z L^T).col(j) = sum_{k <= j} L(j, k) Z.col(k)
    for (int k = 0; k < j; ++k) B.col(j) -= L(j, k) * B.col(k);
    B.col(j) *= inv_d(j);
  }
  for (int j = 5; j >= 0; --j) {  // (X L).col(j) = sum_{k >= j} L(k, j) X.col(k)
    for (int k = j + 1; k < 6; ++k) B.col(j) -= L(k, j) * B.col(k);
    B.col(j) *= inv_d(j);
  }
}

/// P <- (P + P^T) / 2 in place (removes the rounding asymmetry of the products).
void symmetrize(NavMatrix& P) {
  for (int j = 1; j < kNavStates; ++j) {
    for (int i = 0; i < j; ++i) {
      const double s = 0.5 * (P(i, j) + P(j, i));
      P(i, j) = s;
      P(j, i) = s;
    }
  }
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

NavFilter::NavFilter(const NavFilterConfig& config, const NavInitialEstimate& initial) : config_(config) {
  TOUCHDOWN_CHECK(initial.q_EB.norm() > 0.0, initial.q_EB.norm());
  validate_imu_config(config.imu, "NavFilterConfig.imu");
  auto ok = [](const Vec3& s) { return s.allFinite() && (s.array() >= 0.0).all(); };
  TOUCHDOWN_CHECK(ok(initial.sigma_p_E_m) && ok(initial.sigma_v_E_mps) && ok(initial.sigma_att_E_rad) &&
                      ok(initial.sigma_gyro_bias_radps) && ok(initial.sigma_accel_bias_mps2),
                  "initial sigmas must be finite and >= 0");
  TOUCHDOWN_CHECK(std::isfinite(config.gnss_extra_position_sigma_m) && config.gnss_extra_position_sigma_m >= 0.0 &&
                      std::isfinite(config.gnss_gate_chi2) && config.gnss_gate_chi2 >= 0.0,
                  config.gnss_extra_position_sigma_m, config.gnss_gate_chi2);
  w_IE_E_radps_ = Vec3(0.0, 0.0, config.earth.omega_radps());
  gyro_phi_ = accel_phi_ = 1.0;
  estimate_.t_s = initial.t_s;
  estimate_.p_EBcm_E_m = initial.p_EBcm_E_m;
  estimate_.v_EBcm_E_mps = initial.v_EBcm_E_mps;
  estimate_.q_EB = normalized_positive(initial.q_EB);
  estimate_.gyro_bias_radps = initial.gyro_bias_radps;
  estimate_.accel_bias_mps2 = initial.accel_bias_mps2;
  NavVector sigma;
  sigma << initial.sigma_p_E_m, initial.sigma_v_E_mps, initial.sigma_att_E_rad, initial.sigma_gyro_bias_radps,
      initial.sigma_accel_bias_mps2;
  P_ = sigma.cwiseAbs2().asDiagonal();
  if (config_.mode == NavMode::perfect) P_.setZero();
  Phi_.setIdentity();
  push_history();
  refresh_estimate_outputs();
}

void NavFilter::push_history() {
  history_head_ = (history_head_ + 1) % kHistory;
  if (history_size_ < kHistory) ++history_size_;
  HistoryEntry& e = history_[static_cast<std::size_t>(history_head_)];
  e.t_s = estimate_.t_s;
  e.p_E_m = estimate_.p_EBcm_E_m;
  e.v_E_mps = estimate_.v_EBcm_E_mps;
}

bool NavFilter::history_at(double t_s, Vec3& p_E_m, Vec3& v_E_mps) const {
  const HistoryEntry& newest = history_[static_cast<std::size_t>(history_head_)];
  if (t_s >= newest.t_s - kTimeTol_s) {
    p_E_m = newest.p_E_m;
    v_E_mps = newest.v_E_mps;
    return true;
  }
  // Walk back from the newest entry to the first one at or before t_s, interpolate linearly.
  int newer = history_head_;
  for (int n = 1; n < history_size_; ++n) {
    const int older = (history_head_ - n + kHistory) % kHistory;
    const HistoryEntry& a = history_[static_cast<std::size_t>(older)];
    if (a.t_s <= t_s + kTimeTol_s) {
      const HistoryEntry& b = history_[static_cast<std::size_t>(newer)];
      const double span = b.t_s - a.t_s;
      const double w = span > 0.0 ? std::clamp((t_s - a.t_s) / span, 0.0, 1.0) : 0.0;
      p_E_m = a.p_E_m + w * (b.p_E_m - a.p_E_m);
      v_E_mps = a.v_E_mps + w * (b.v_E_mps - a.v_E_mps);
      return true;
    }
    newer = older;
  }
  return false;
}

void NavFilter::refresh_estimate_outputs() {
  estimate_.covariance_diag = P_.diagonal();
  estimate_.w_IB_B_radps = last_w_B_radps_ - estimate_.gyro_bias_radps;
  estimate_.f_B_mps2 = last_f_B_mps2_ - estimate_.accel_bias_mps2;
}

void NavFilter::set_step(double dt_s) {
  const ImuConfig& m = config_.imu;
  gyro_phi_ = std::exp(-dt_s / m.gyro.bias_gm_tau_s);
  accel_phi_ = std::exp(-dt_s / m.accel.bias_gm_tau_s);
  q_v_ = m.accel.vrw_mpspsqrts * m.accel.vrw_mpspsqrts * dt_s;
  q_att_ = m.gyro.arw_radpsqrts * m.gyro.arw_radpsqrts * dt_s;
  q_bg_ = m.gyro.bias_gm_sigma_radps * m.gyro.bias_gm_sigma_radps * (1.0 - gyro_phi_ * gyro_phi_);
  q_ba_ = m.accel.bias_gm_sigma_mps2 * m.accel.bias_gm_sigma_mps2 * (1.0 - accel_phi_ * accel_phi_);
  q_ie_half_ = quat_exp(-0.5 * dt_s * w_IE_E_radps_);
  q_ie_full_ = quat_exp(-dt_s * w_IE_E_radps_);
  const Mat3 W = skew(w_IE_E_radps_);
  ww_dt_ = W * W * dt_s;
  Phi_.block<3, 3>(kNavPos, kNavVel) = Mat3::Identity() * dt_s;
  Phi_.block<3, 3>(kNavVel, kNavVel) = Mat3::Identity() - 2.0 * dt_s * W;
  Phi_.block<3, 3>(kNavAtt, kNavAtt) = Mat3::Identity() - dt_s * W;
  last_dt_s_ = dt_s;
}

void NavFilter::propagate(const ImuSample& imu, double dt_s) {
  TOUCHDOWN_CHECK(std::isfinite(dt_s) && dt_s > 0.0 && dt_s <= 0.1, dt_s);
  if (config_.mode == NavMode::perfect) {
    estimate_.t_s += dt_s;
    return;
  }
  if (dt_s != last_dt_s_) set_step(dt_s);
  const Vec3 f_B_mps2 = imu.f_B_mps2 - estimate_.accel_bias_mps2;
  const Vec3 w_IB_B_radps = imu.w_IB_B_radps - estimate_.gyro_bias_radps;
  const Vec3& w_IE_E = w_IE_E_radps_;

  // --- Nominal state (Groves sec. 5.2, ECEF mechanisation; header comment) ---
  // Exp_B(w dt) = Exp_B(w dt / 2)^2 (same axis): one sine and cosine per step for both rotations; the
  // Earth-rotation factors depend only on dt (set_step).
  const Quat& q_EB = estimate_.q_EB;
  const Quat q_body_half = quat_exp(0.5 * dt_s * w_IB_B_radps);
  const Quat q_EB_mid = q_ie_half_ * q_EB * q_body_half;
  const Mat3 R_EB_mid = q_EB_mid.normalized().toRotationMatrix();
  const Vec3 f_E_mps2 = R_EB_mid * f_B_mps2;
  const Vec3& p = estimate_.p_EBcm_E_m;
  const Vec3& v = estimate_.v_EBcm_E_mps;
  Vec3 g_E_mps2;
  gravitation_E(config_.gravity, p.x(), p.y(), p.z(), g_E_mps2.x(), g_E_mps2.y(), g_E_mps2.z());
  const Vec3 a_E_mps2 = f_E_mps2 + g_E_mps2 - 2.0 * w_IE_E.cross(v) - w_IE_E.cross(w_IE_E.cross(p));
  const Vec3 v_new = v + dt_s * a_E_mps2;
  const Vec3 p_new = p + (0.5 * dt_s) * (v + v_new);

  // --- Error-state transition Phi = I + F dt, header comment ---
  // The blocks that depend only on dt and w_IE (position-velocity, velocity-velocity, attitude-attitude,
  // the centrifugal part of velocity-position) are set once per dt by set_step(); here the ones that
  // change every step.
  const double r2 = p.squaredNorm();
  const double r = std::sqrt(r2);
  const Vec3 u = p / r;
  const Mat3 G = (config_.gravity.gm_m3ps2 / (r2 * r)) * (3.0 * u * u.transpose() - Mat3::Identity());
  const Mat3 R_dt = R_EB_mid * dt_s;
  Phi_.block<3, 3>(kNavVel, kNavPos) = G * dt_s - ww_dt_;
  Phi_.block<3, 3>(kNavVel, kNavAtt) = -skew(f_E_mps2) * dt_s;
  Phi_.block<3, 3>(kNavVel, kNavAccelBias) = -R_dt;
  Phi_.block<3, 3>(kNavAtt, kNavGyroBias) = -R_dt;
  // Bias blocks stay identity: random constant plus random walk (header comment).

  // P <- Phi P Phi^T: X = P Phi^T, then X^T Phi^T = Phi P^T Phi^T = Phi P Phi^T (P symmetric).
  multiply_by_transition_transpose(P_, Phi_, work_a_);
  work_b_ = work_a_.transpose();
  multiply_by_transition_transpose(work_b_, Phi_, P_);

  // Process noise (diagonal): white noise densities, GM driving noise (set_step), and the change of
  // M f, M w.
  const ImuConfig& m = config_.imu;
  Vec3 q_bg_extra = Vec3::Zero(), q_ba_extra = Vec3::Zero();
  if (config_.model_scale_misalignment) {
    const Vec3 dw = imu.w_IB_B_radps - (have_last_imu_ ? last_w_B_radps_ : Vec3::Zero());
    const Vec3 df = imu.f_B_mps2 - (have_last_imu_ ? last_f_B_mps2_ : Vec3::Zero());
    q_bg_extra = scale_misalignment_variance(m.gyro.scale_factor_sigma, m.gyro.misalignment_sigma_rad, dw);
    q_ba_extra = scale_misalignment_variance(m.accel.scale_factor_sigma, m.accel.misalignment_sigma_rad, df);
  }
  for (int i = 0; i < 3; ++i) {
    P_(kNavVel + i, kNavVel + i) += q_v_;
    P_(kNavAtt + i, kNavAtt + i) += q_att_;
    P_(kNavGyroBias + i, kNavGyroBias + i) += q_bg_ + q_bg_extra(i);
    P_(kNavAccelBias + i, kNavAccelBias + i) += q_ba_ + q_ba_extra(i);
  }
  symmetrize(P_);

  const Quat q_body_full(q_body_half.w() * q_body_half.w() - q_body_half.vec().squaredNorm(),
                         2.0 * q_body_half.w() * q_body_half.x(), 2.0 * q_body_half.w() * q_body_half.y(),
                         2.0 * q_body_half.w() * q_body_half.z());
  estimate_.q_EB = (q_ie_full_ * q_EB * q_body_full).normalized();
  estimate_.v_EBcm_E_mps = v_new;
  estimate_.p_EBcm_E_m = p_new;
  estimate_.t_s += dt_s;
  last_f_B_mps2_ = imu.f_B_mps2;
  last_w_B_radps_ = imu.w_IB_B_radps;
  have_last_imu_ = true;
  push_history();
  refresh_estimate_outputs();
}

GnssUpdateResult NavFilter::update_gnss(const GnssFix& fix) {
  if (config_.mode == NavMode::perfect) return GnssUpdateResult::ignored;
  Vec3 p_ref_E_m, v_ref_E_mps;
  if (!history_at(fix.t_valid_s, p_ref_E_m, v_ref_E_mps)) {
    ++n_rejected_;
    return GnssUpdateResult::too_old;
  }
  Vec6 y;
  y << fix.p_EBcm_E_m - p_ref_E_m, fix.v_EBcm_E_mps - v_ref_E_mps;
  Mat6 R = Mat6::Zero();
  const double extra_m2 = config_.gnss_extra_position_sigma_m * config_.gnss_extra_position_sigma_m;
  R.topLeftCorner<3, 3>() = fix.R_p_E_m2 + extra_m2 * Mat3::Identity();
  R.bottomRightCorner<3, 3>() = (fix.sigma_v_mps * fix.sigma_v_mps) * Mat3::Identity();
  Eigen::LLT<Mat6> llt(P_.topLeftCorner<6, 6>() + R);  // fixed-size factorisation; the solves below are hand-written
  if (llt.info() != Eigen::Success) {
    ++n_rejected_;
    return GnssUpdateResult::gated;
  }
  Mat6 L = llt.matrixL();
  Vec6 inv_d = L.diagonal().cwiseInverse();
  Eigen::Matrix<double, 1, 6> S_inv_y = y.transpose();  // y^T S^-1 (S symmetric)
  solve_right_cholesky_6(L, inv_d, S_inv_y);
  last_nis_ = S_inv_y.dot(y.transpose());
  GnssUpdateResult result = GnssUpdateResult::applied;
  if (config_.gnss_gate_chi2 > 0.0 && last_nis_ > config_.gnss_gate_chi2) {
    if (config_.gnss_gate_reset_fixes <= 0 || consecutive_gated_ < config_.gnss_gate_reset_fixes) {
      ++consecutive_gated_;
      ++n_rejected_;
      return GnssUpdateResult::gated;
    }
    // Lock-out: the filter's position and velocity variances are below what the fixes say. Raise
    // them by the innovation and take the fix (a covariance inflation, not a state reset: the
    // cross-covariances that let the fix correct attitude and biases stay).
    for (int i = 0; i < 6; ++i) P_(i, i) += y(i) * y(i);
    llt.compute(P_.topLeftCorner<6, 6>() + R);
    if (llt.info() != Eigen::Success) {
      ++n_rejected_;
      return GnssUpdateResult::gated;
    }
    L = llt.matrixL();
    inv_d = L.diagonal().cwiseInverse();
    ++n_gate_resets_;
    result = GnssUpdateResult::reset;
  }
  consecutive_gated_ = 0;
  // K = P H^T S^-1, P H^T = the first six columns of P; H P = its transpose (P symmetric).
  const Mat6x15 HP = P_.topRows<6>();
  Mat15x6 K = P_.leftCols<6>();
  solve_right_cholesky_6(L, inv_d, K);
  const NavVector dx = K * y;
  // Joseph form P = (I - K H) P (I - K H)^T + K R K^T, expanded for H = [I 0] so that only 15x6
  // factors appear: M = (I - K H) P = P - K (H P); M (I - K H)^T = M - (M H^T) K^T with M H^T the first
  // six columns of M; so P = M + (K R - M H^T) K^T. Same value as the dense form (the products are
  // reassociated), about 3200 multiply-adds instead of 8600, as column axpys.
  add_product_15x6(P_, K, [&](int k, int j) { return -HP(k, j); });  // P_ is M now
  const Mat15x6 N = K * R - P_.leftCols<6>();
  add_product_15x6(P_, N, [&](int k, int j) { return K(j, k); });

  // Injection (header comment) and the same correction for the stored history.
  const Vec3 dp = dx.segment<3>(kNavPos), dv = dx.segment<3>(kNavVel), dtheta = dx.segment<3>(kNavAtt);
  estimate_.p_EBcm_E_m += dp;
  estimate_.v_EBcm_E_mps += dv;
  estimate_.q_EB = (quat_exp(dtheta) * estimate_.q_EB).normalized();
  estimate_.gyro_bias_radps += dx.segment<3>(kNavGyroBias);
  estimate_.accel_bias_mps2 += dx.segment<3>(kNavAccelBias);
  for (int n = 0; n < history_size_; ++n) {
    HistoryEntry& e = history_[static_cast<std::size_t>((history_head_ - n + kHistory) % kHistory)];
    e.p_E_m += dp;
    e.v_E_mps += dv;
  }
  // Covariance reset for the attitude error (Sola 2017, sec. 6.3): G_theta = I - [dtheta / 2]x.
  const Mat3 G_theta = Mat3::Identity() - 0.5 * skew(dtheta);
  P_.middleRows<3>(kNavAtt) = (G_theta * P_.middleRows<3>(kNavAtt)).eval();
  P_.middleCols<3>(kNavAtt) = (P_.middleCols<3>(kNavAtt) * G_theta.transpose()).eval();
  symmetrize(P_);
  ++n_applied_;
  refresh_estimate_outputs();
  return result;
}

void NavFilter::set_truth(const NavTruth& truth) {
  if (config_.mode != NavMode::perfect) return;
  estimate_.t_s = truth.t_s;
  estimate_.p_EBcm_E_m = truth.p_EBcm_E_m;
  estimate_.v_EBcm_E_mps = truth.v_EBcm_E_mps;
  estimate_.q_EB = truth.q_EB;
  estimate_.w_IB_B_radps = truth.w_IB_B_radps;
  estimate_.f_B_mps2 = truth.f_B_mps2;
  estimate_.gyro_bias_radps.setZero();
  estimate_.accel_bias_mps2.setZero();
  estimate_.covariance_diag.setZero();
}

}  // namespace touchdown::core
