// Cost of the navigation of a campaign step: the lane-batched NavFilterBatch (propagate at the step
// rate, update_gnss at 10 Hz) per lane, for batches of 8, 32 and 128 lanes, against the per-lane
// filter it replaced; and ImuModel::measure with the campaign's Philox noise (campaigns/run_noise.h)
// against its previous noise path. Everything measured in the same run (thread CPU time; the
// machines are shared), printed as ratios.
//
// The reference filter below is the previous NavFilter (commit 4fd67f3, core/src/nav_filter.cpp):
// one lane in fixed-size Eigen matrices, Phi P Phi^T as 60 column axpys per side over the
// transition's nonzeros with a transpose between, the GNSS update with a 6x6 LLT, hand-written
// 15x6 solves and the Joseph form from 15x6 factors, the 64-entry history corrected at every
// update. The reference IMU noise path is twelve standard_normal() calls per sample through the
// per-thread block memo. After the timings the bench flies both filters over the same inputs and
// prints the largest covariance and state differences, so a speed-up that changed the numbers
// beyond rounding would show.
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>

#include <array>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <vector>

#include "campaigns/run_noise.h"
#include "core/earth.h"
#include "core/gravity.h"
#include "core/imu_model.h"
#include "core/nav_filter.h"

namespace {

using namespace touchdown::core;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

double thread_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e9 + static_cast<double>(ts.tv_nsec);
}

Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

Quat quat_exp(const Vec3& theta_rad) {
  const double angle = theta_rad.norm();
  if (angle < 1e-12) return Quat(1.0, 0.5 * theta_rad.x(), 0.5 * theta_rad.y(), 0.5 * theta_rad.z());
  const double s = std::sin(0.5 * angle) / angle;
  return Quat(std::cos(0.5 * angle), s * theta_rad.x(), s * theta_rad.y(), s * theta_rad.z());
}

Vec3 scale_misalignment_variance(double sf, double mis, const Vec3& dx) {
  const Vec3 dx2 = dx.cwiseAbs2();
  return (sf * sf) * dx2 + (mis * mis) * (Vec3::Constant(dx2.sum()) - dx2);
}

// The previous filter's kernels (commit 4fd67f3, core/src/nav_filter.cpp), unchanged.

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


/// The previous per-lane filter's propagation and update (filter mode, no gate).
struct ReferenceFilter {
  NavFilterConfig config;
  Vec3 w_IE_E;
  Vec3 p, v, b_g = Vec3::Zero(), b_a = Vec3::Zero();
  Quat q;
  NavMatrix P, Phi = NavMatrix::Identity(), work_a, work_b;
  Vec3 last_f = Vec3::Zero(), last_w = Vec3::Zero();
  bool have_last = false;
  double last_dt = -1.0, q_v = 0, q_att = 0, q_bg = 0, q_ba = 0;
  Quat q_ie_half, q_ie_full;
  Mat3 ww_dt;
  NavVector covariance_diag;
  std::array<Vec6, 64> history{};
  int head = 0;

  ReferenceFilter(const NavFilterConfig& c, const NavInitialEstimate& init)
      : config(c), w_IE_E(0.0, 0.0, c.earth.omega_radps()), p(init.p_EBcm_E_m), v(init.v_EBcm_E_mps), q(init.q_EB) {
    NavVector sigma;
    sigma << init.sigma_p_E_m, init.sigma_v_E_mps, init.sigma_att_E_rad, init.sigma_gyro_bias_radps,
        init.sigma_accel_bias_mps2;
    P = sigma.cwiseAbs2().asDiagonal();
  }

  void set_step(double dt_s) {
    const ImuConfig& m = config.imu;
    const double gyro_phi = std::exp(-dt_s / m.gyro.bias_gm_tau_s);
    const double accel_phi = std::exp(-dt_s / m.accel.bias_gm_tau_s);
    q_v = m.accel.vrw_mpspsqrts * m.accel.vrw_mpspsqrts * dt_s;
    q_att = m.gyro.arw_radpsqrts * m.gyro.arw_radpsqrts * dt_s;
    q_bg = m.gyro.bias_gm_sigma_radps * m.gyro.bias_gm_sigma_radps * (1.0 - gyro_phi * gyro_phi);
    q_ba = m.accel.bias_gm_sigma_mps2 * m.accel.bias_gm_sigma_mps2 * (1.0 - accel_phi * accel_phi);
    q_ie_half = quat_exp(-0.5 * dt_s * w_IE_E);
    q_ie_full = quat_exp(-dt_s * w_IE_E);
    const Mat3 W = skew(w_IE_E);
    ww_dt = W * W * dt_s;
    Phi.block<3, 3>(kNavPos, kNavVel) = Mat3::Identity() * dt_s;
    Phi.block<3, 3>(kNavVel, kNavVel) = Mat3::Identity() - 2.0 * dt_s * W;
    Phi.block<3, 3>(kNavAtt, kNavAtt) = Mat3::Identity() - dt_s * W;
    last_dt = dt_s;
  }

  void propagate(const ImuSample& imu, double dt_s) {
    if (dt_s != last_dt) set_step(dt_s);
    const Vec3 f_B = imu.f_B_mps2 - b_a;
    const Vec3 w_B = imu.w_IB_B_radps - b_g;
    const Quat q_half = quat_exp(0.5 * dt_s * w_B);
    const Mat3 R_mid = (q_ie_half * q * q_half).normalized().toRotationMatrix();
    const Vec3 f_E = R_mid * f_B;
    Vec3 g;
    gravitation_E(config.gravity, p.x(), p.y(), p.z(), g.x(), g.y(), g.z());
    const Vec3 a = f_E + g - 2.0 * w_IE_E.cross(v) - w_IE_E.cross(w_IE_E.cross(p));
    const Vec3 v_new = v + dt_s * a;
    const Vec3 p_new = p + (0.5 * dt_s) * (v + v_new);
    const double r2 = p.squaredNorm();
    const double r = std::sqrt(r2);
    const Vec3 u = p / r;
    const Mat3 G = (config.gravity.gm_m3ps2 / (r2 * r)) * (3.0 * u * u.transpose() - Mat3::Identity());
    const Mat3 R_dt = R_mid * dt_s;
    Phi.block<3, 3>(kNavVel, kNavPos) = G * dt_s - ww_dt;
    Phi.block<3, 3>(kNavVel, kNavAtt) = -skew(f_E) * dt_s;
    Phi.block<3, 3>(kNavVel, kNavAccelBias) = -R_dt;
    Phi.block<3, 3>(kNavAtt, kNavGyroBias) = -R_dt;
    multiply_by_transition_transpose(P, Phi, work_a);
    work_b = work_a.transpose();
    multiply_by_transition_transpose(work_b, Phi, P);
    const ImuConfig& m = config.imu;
    const Vec3 dw = imu.w_IB_B_radps - (have_last ? last_w : Vec3::Zero());
    const Vec3 df = imu.f_B_mps2 - (have_last ? last_f : Vec3::Zero());
    const Vec3 q_bg_extra = scale_misalignment_variance(m.gyro.scale_factor_sigma, m.gyro.misalignment_sigma_rad, dw);
    const Vec3 q_ba_extra = scale_misalignment_variance(m.accel.scale_factor_sigma, m.accel.misalignment_sigma_rad, df);
    for (int i = 0; i < 3; ++i) {
      P(kNavVel + i, kNavVel + i) += q_v;
      P(kNavAtt + i, kNavAtt + i) += q_att;
      P(kNavGyroBias + i, kNavGyroBias + i) += q_bg + q_bg_extra(i);
      P(kNavAccelBias + i, kNavAccelBias + i) += q_ba + q_ba_extra(i);
    }
    symmetrize(P);
    const Quat q_full(q_half.w() * q_half.w() - q_half.vec().squaredNorm(), 2.0 * q_half.w() * q_half.x(),
                      2.0 * q_half.w() * q_half.y(), 2.0 * q_half.w() * q_half.z());
    q = (q_ie_full * q * q_full).normalized();
    v = v_new;
    p = p_new;
    last_f = imu.f_B_mps2;
    last_w = imu.w_IB_B_radps;
    have_last = true;
    head = (head + 1) % 64;
    history[static_cast<std::size_t>(head)] << p, v;
    covariance_diag = P.diagonal();
  }

  void update_gnss(const GnssFix& fix) {
    Vec6 y;
    y << fix.p_EBcm_E_m - p, fix.v_EBcm_E_mps - v;
    Mat6 R = Mat6::Zero();
    R.topLeftCorner<3, 3>() = fix.R_p_E_m2;
    R.bottomRightCorner<3, 3>() = (fix.sigma_v_mps * fix.sigma_v_mps) * Mat3::Identity();
    Eigen::LLT<Mat6> llt(P.topLeftCorner<6, 6>() + R);
    const Mat6 L = llt.matrixL();
    const Vec6 inv_d = L.diagonal().cwiseInverse();
    Eigen::Matrix<double, 1, 6> S_inv_y = y.transpose();
    solve_right_cholesky_6(L, inv_d, S_inv_y);
    const double nis = S_inv_y.dot(y.transpose());
    benchmark::DoNotOptimize(nis);
    const Mat6x15 HP = P.topRows<6>();
    Mat15x6 K = P.leftCols<6>();
    solve_right_cholesky_6(L, inv_d, K);
    const NavVector dx = K * y;
    add_product_15x6(P, K, [&](int k, int j) { return -HP(k, j); });
    const Mat15x6 N = K * R - P.leftCols<6>();
    add_product_15x6(P, N, [&](int k, int j) { return K(j, k); });
    const Vec3 dp = dx.segment<3>(kNavPos), dv = dx.segment<3>(kNavVel), dtheta = dx.segment<3>(kNavAtt);
    p += dp;
    v += dv;
    q = (quat_exp(dtheta) * q).normalized();
    b_g += dx.segment<3>(kNavGyroBias);
    b_a += dx.segment<3>(kNavAccelBias);
    for (Vec6& e : history) e += (Vec6() << dp, dv).finished();
    const Mat3 G_theta = Mat3::Identity() - 0.5 * skew(dtheta);
    P.middleRows<3>(kNavAtt) = (G_theta * P.middleRows<3>(kNavAtt)).eval();
    P.middleCols<3>(kNavAtt) = (P.middleCols<3>(kNavAtt) * G_theta.transpose()).eval();
    symmetrize(P);
    covariance_diag = P.diagonal();
  }
};

/// A NormalSource that forwards single draws only, so ImuModel's triad requests take the default
/// per-counter path: the previous cost of twelve standard_normal() calls through the block memo.
class SingleDrawSource final : public NormalSource {
 public:
  explicit SingleDrawSource(const NormalSource& s) : s_(s) {}
  double standard_normal(std::uint64_t lane, std::uint64_t stream, std::uint64_t counter) const override {
    return s_.standard_normal(lane, stream, counter);
  }

 private:
  const NormalSource& s_;
};

constexpr double kDt_s = 0.01;

/// A boosting lane near the Cape: 30 m/s^2 along body x, slow pitch rate.
struct Inputs {
  NavFilterConfig config;
  NavInitialEstimate init;
  Inputs() {
    const EarthModel earth;
    init.p_EBcm_E_m = ecef_from_geodetic(earth, Geodetic{0.4985, -1.4063, 20000.0});
    init.v_EBcm_E_mps = Vec3(300.0, -200.0, 800.0);
    init.q_EB = Quat(0.7, 0.1, -0.5, 0.3).normalized();
    init.sigma_gyro_bias_radps = Vec3::Constant(config.imu.gyro_bias_sigma_radps());
    init.sigma_accel_bias_mps2 = Vec3::Constant(config.imu.accel_bias_sigma_mps2());
  }
  ImuSample sample(int k) const {
    ImuSample s;
    s.t_s = k * kDt_s;
    s.f_B_mps2 = Vec3(30.0 + 1e-3 * (k % 7), 0.2, -0.1);
    s.w_IB_B_radps = Vec3(1e-3, 2e-2 + 1e-5 * (k % 5), -1e-3);
    return s;
  }
};

// Per-lane costs [ns]: 0 reference propagate, 1 reference update, 2-4 batch propagate (8, 32, 128
// lanes), 5-7 batch update, 8 IMU new, 9 IMU reference.
double g_ns[10] = {};
constexpr int kBatchLanes[3] = {8, 32, 128};

/// Lane l's inputs: the same vehicle with a small per-lane change, so that the lanes differ.
ImuSample lane_sample(const Inputs& in, int k, int l) {
  ImuSample s = in.sample(k);
  s.f_B_mps2.y() += 1e-3 * l;
  return s;
}

GnssFix fix_at(const Vec3& p, const Vec3& v) {
  GnssFix fix;
  fix.p_EBcm_E_m = p + Vec3(0.3, -0.2, 0.5);
  fix.v_EBcm_E_mps = v + Vec3(0.01, 0.0, -0.02);
  fix.R_p_E_m2 = Mat3::Identity();
  fix.sigma_v_mps = 0.05;
  return fix;
}

void BM_NavPropagateReference(benchmark::State& state) {
  const Inputs in;
  ReferenceFilter f(in.config, in.init);
  long calls = 0;
  int k = 0;
  const double t0 = thread_cpu_ns();
  for (auto _ : state) {
    f.propagate(in.sample(k++ % 1000), kDt_s);
    ++calls;
  }
  g_ns[0] = (thread_cpu_ns() - t0) / static_cast<double>(calls);
  state.counters["ns_per_lane"] = g_ns[0];
}
BENCHMARK(BM_NavPropagateReference)->MinTime(0.5);

// The update benchmarks propagate 10 steps between fixes (a 10 Hz receiver on a 100 Hz filter, so
// that the covariance stays that of a flight) and time the updates alone.
void BM_NavUpdateReference(benchmark::State& state) {
  const Inputs in;
  ReferenceFilter f(in.config, in.init);
  for (int k = 0; k < 100; ++k) f.propagate(in.sample(k), kDt_s);
  long calls = 0;
  int k = 100;
  double ns = 0.0;
  for (auto _ : state) {
    for (int j = 0; j < 10; ++j) f.propagate(in.sample(k++ % 1000), kDt_s);
    const GnssFix fix = fix_at(f.p, f.v);
    const double t0 = thread_cpu_ns();
    f.update_gnss(fix);
    ns += thread_cpu_ns() - t0;
    ++calls;
  }
  g_ns[1] = ns / static_cast<double>(calls);
  state.counters["ns_per_lane"] = g_ns[1];
}
BENCHMARK(BM_NavUpdateReference)->MinTime(0.5);

/// A batch of n lanes of the bench vehicle and its per-step inputs.
struct BatchRig {
  Inputs in;
  int n;
  NavFilterBatch f;
  std::vector<ImuSample> samples;
  std::vector<std::uint8_t> active;
  explicit BatchRig(int lanes)
      : n(lanes), f(in.config, lanes), samples(static_cast<std::size_t>(lanes)), active(static_cast<std::size_t>(lanes), 1) {
    for (int l = 0; l < n; ++l) f.reset(l, in.init);
  }
  void propagate(int k) {
    for (int l = 0; l < n; ++l) samples[static_cast<std::size_t>(l)] = lane_sample(in, k % 1000, l);
    f.propagate(samples.data(), active.data(), kDt_s);
  }
};

void BM_NavPropagateBatch(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  BatchRig rig(n);
  long calls = 0;
  int k = 0;
  const double t0 = thread_cpu_ns();
  for (auto _ : state) {
    rig.propagate(k++);
    calls += n;
  }
  const double ns = (thread_cpu_ns() - t0) / static_cast<double>(calls);
  for (int i = 0; i < 3; ++i)
    if (kBatchLanes[i] == n) g_ns[2 + i] = ns;
  state.counters["ns_per_lane"] = ns;
}
BENCHMARK(BM_NavPropagateBatch)->Arg(kBatchLanes[0])->Arg(kBatchLanes[1])->Arg(kBatchLanes[2])->MinTime(0.5);

void BM_NavUpdateBatch(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  BatchRig rig(n);
  NavFilterBatch& f = rig.f;
  for (int k = 0; k < 100; ++k) rig.propagate(k);
  std::vector<GnssFix> fixes(static_cast<std::size_t>(n));
  std::vector<const GnssFix*> ptr(static_cast<std::size_t>(n));
  std::vector<GnssUpdateResult> results(static_cast<std::size_t>(n));
  long calls = 0;
  int k = 100;
  double ns_sum = 0.0;
  for (auto _ : state) {
    for (int j = 0; j < 10; ++j) rig.propagate(k++);
    for (int l = 0; l < n; ++l) {
      const NavEstimate& e = f.estimate(l);
      fixes[static_cast<std::size_t>(l)] = fix_at(e.p_EBcm_E_m, e.v_EBcm_E_mps);
      fixes[static_cast<std::size_t>(l)].t_valid_s = e.t_s;
      ptr[static_cast<std::size_t>(l)] = &fixes[static_cast<std::size_t>(l)];
    }
    const double t0 = thread_cpu_ns();
    f.update_gnss(ptr.data(), results.data());
    ns_sum += thread_cpu_ns() - t0;
    calls += n;
  }
  const double ns = ns_sum / static_cast<double>(calls);
  for (int i = 0; i < 3; ++i)
    if (kBatchLanes[i] == n) g_ns[5 + i] = ns;
  state.counters["ns_per_lane"] = ns;
}
BENCHMARK(BM_NavUpdateBatch)->Arg(kBatchLanes[0])->Arg(kBatchLanes[1])->Arg(kBatchLanes[2])->MinTime(0.5);

void run_imu(benchmark::State& state, const NormalSource& noise, double& ns_out) {
  const ImuConfig config = ImuConfig::navigation_grade();
  ImuModel imu(config, sample_imu_errors(config, noise, 0, 100), noise, 0, 100, kDt_s);
  long calls = 0;
  int k = 0;
  const double t0 = thread_cpu_ns();
  for (auto _ : state) {
    const ImuSample s = imu.measure(k * kDt_s, Vec3(30.0, 0.2, -0.1), Vec3(1e-3, 2e-2, -1e-3));
    benchmark::DoNotOptimize(s);
    ++k;
    ++calls;
  }
  ns_out = (thread_cpu_ns() - t0) / static_cast<double>(calls);
  state.counters["ns_per_sample"] = ns_out;
}
void BM_ImuPhilox(benchmark::State& s) {
  const touchdown::campaigns::RunNormalSource noise(20261213, 5);
  run_imu(s, noise, g_ns[8]);
}
void BM_ImuPhiloxReference(benchmark::State& s) {
  const touchdown::campaigns::RunNormalSource noise(20261213, 5);
  const SingleDrawSource single(noise);
  run_imu(s, single, g_ns[9]);
}
BENCHMARK(BM_ImuPhilox)->MinTime(0.5);
BENCHMARK(BM_ImuPhiloxReference)->MinTime(0.5);

/// Flies the reference filter and lane 5 of a 16-lane batch (the other lanes differ) over 60 s
/// (6000 propagations, 600 updates) and prints the largest differences (covariance relative to
/// sqrt(P_ii P_jj), position, velocity): rounding only if the rewrite kept the arithmetic's meaning.
void compare_filters() {
  const Inputs in;
  constexpr int kLanes = 16, kLane = 5;
  NavFilterBatch a(in.config, kLanes);
  for (int l = 0; l < kLanes; ++l) a.reset(l, in.init);
  ReferenceFilter b(in.config, in.init);
  std::vector<ImuSample> samples(kLanes);
  const std::vector<std::uint8_t> active(kLanes, 1);
  std::vector<GnssFix> fixes(kLanes);
  std::vector<const GnssFix*> ptr(kLanes);
  std::vector<GnssUpdateResult> results(kLanes);
  double max_rel_P = 0.0, max_dp = 0.0, max_dv = 0.0;
  for (int k = 1; k <= 6000; ++k) {
    for (int l = 0; l < kLanes; ++l) samples[static_cast<std::size_t>(l)] = lane_sample(in, k, l - kLane);
    a.propagate(samples.data(), active.data(), kDt_s);
    b.propagate(in.sample(k), kDt_s);
    if (k % 10 == 0) {
      for (int l = 0; l < kLanes; ++l) {
        const NavEstimate& e = a.estimate(l);
        fixes[static_cast<std::size_t>(l)] = l == kLane ? fix_at(b.p, b.v) : fix_at(e.p_EBcm_E_m, e.v_EBcm_E_mps);
        fixes[static_cast<std::size_t>(l)].t_valid_s = e.t_s;
        ptr[static_cast<std::size_t>(l)] = &fixes[static_cast<std::size_t>(l)];
      }
      a.update_gnss(ptr.data(), results.data());
      b.update_gnss(fix_at(b.p, b.v));
    }
    const NavMatrix Pa = a.covariance(kLane);
    for (int i = 0; i < kNavStates; ++i)
      for (int j = 0; j < kNavStates; ++j)
        max_rel_P = std::max(max_rel_P, std::abs(Pa(i, j) - b.P(i, j)) / std::sqrt(b.P(i, i) * b.P(j, j)));
    max_dp = std::max(max_dp, (a.estimate(kLane).p_EBcm_E_m - b.p).norm());
    max_dv = std::max(max_dv, (a.estimate(kLane).v_EBcm_E_mps - b.v).norm());
  }
  std::printf("batch lane vs reference filter over 60 s: max |dP_ij| / sqrt(P_ii P_jj) = %.2e, max |dp| = %.2e m, "
              "max |dv| = %.2e m/s\n",
              max_rel_P, max_dp, max_dv);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::printf("\nnavigation cost per lane, thread CPU time (same run):\n");
  auto line = [](const char* what, double ns_new, double ns_ref) {
    if (ns_new > 0 && ns_ref > 0)
      std::printf("  %-40s %7.1f ns, reference %7.1f ns, ratio %.2fx\n", what, ns_new, ns_ref, ns_ref / ns_new);
  };
  char what[64];
  for (int i = 0; i < 3; ++i) {
    std::snprintf(what, sizeof what, "propagate, batch of %d lanes", kBatchLanes[i]);
    line(what, g_ns[2 + i], g_ns[0]);
  }
  for (int i = 0; i < 3; ++i) {
    std::snprintf(what, sizeof what, "GNSS update, batch of %d lanes", kBatchLanes[i]);
    line(what, g_ns[5 + i], g_ns[1]);
  }
  line("ImuModel::measure, Philox noise", g_ns[8], g_ns[9]);
  // A 50 Hz campaign step: IMU sample, propagation, a fix every fifth step (128-lane chunks).
  if (g_ns[4] > 0 && g_ns[7] > 0 && g_ns[0] > 0 && g_ns[1] > 0 && g_ns[8] > 0)
    line("per 50 Hz step, 128 lanes (IMU+prop+upd/5)", g_ns[8] + g_ns[4] + 0.2 * g_ns[7],
         g_ns[8] + g_ns[0] + 0.2 * g_ns[1]);
  compare_filters();
  return 0;
}
