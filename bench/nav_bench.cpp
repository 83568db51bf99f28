// Cost of the per-lane navigation of a campaign step: NavFilter::propagate (100 Hz), update_gnss
// (10 Hz) and ImuModel::measure with the campaign's Philox noise (campaigns/run_noise.h), each against
// the implementation it replaced, measured in the same run (thread CPU time; the machines are shared).
//
// The reference filter below is the previous NavFilter (commit 3724a1c, core/src/nav_filter.cpp)
// reduced to what a campaign step runs: the same mechanisation, Phi = I + F dt, Phi P Phi^T with
// 3-row strided block products and a transpose, Q, a full symmetrisation with a temporary, four
// Exp() per step; the GNSS update with an LLT solve of 15 right-hand sides and the dense Joseph form
// (I - K H) P (I - K H)^T + K R K^T. The reference IMU noise path is the previous one: twelve
// standard_normal() calls per sample through the per-thread block memo. After the timings the bench
// flies both filters over the same inputs and prints the largest covariance and state differences,
// so a speed-up that changed the numbers beyond rounding would show.
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>

#include <cmath>
#include <cstdio>
#include <ctime>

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

/// The previous row-oriented block product Y = Phi X.
void reference_apply_transition(const NavMatrix& Phi, const NavMatrix& X, NavMatrix& Y) {
  Y.middleRows<3>(kNavPos) = X.middleRows<3>(kNavPos) + Phi(kNavPos, kNavVel) * X.middleRows<3>(kNavVel);
  Y.middleRows<3>(kNavVel).noalias() = Phi.block<3, 3>(kNavVel, kNavPos) * X.middleRows<3>(kNavPos);
  Y.middleRows<3>(kNavVel).noalias() += Phi.block<3, 3>(kNavVel, kNavVel) * X.middleRows<3>(kNavVel);
  Y.middleRows<3>(kNavVel).noalias() += Phi.block<3, 3>(kNavVel, kNavAtt) * X.middleRows<3>(kNavAtt);
  Y.middleRows<3>(kNavVel).noalias() += Phi.block<3, 3>(kNavVel, kNavAccelBias) * X.middleRows<3>(kNavAccelBias);
  Y.middleRows<3>(kNavAtt).noalias() = Phi.block<3, 3>(kNavAtt, kNavAtt) * X.middleRows<3>(kNavAtt);
  Y.middleRows<3>(kNavAtt).noalias() += Phi.block<3, 3>(kNavAtt, kNavGyroBias) * X.middleRows<3>(kNavGyroBias);
  Y.bottomRows<6>() = X.bottomRows<6>();
}

/// The previous filter's propagation and update (filter mode; fixes valid at the current time).
struct ReferenceFilter {
  NavFilterConfig config;
  Vec3 w_IE_E;
  Vec3 p, v, b_g = Vec3::Zero(), b_a = Vec3::Zero();
  Quat q;
  NavMatrix P, Phi = NavMatrix::Identity(), work_a, work_b;
  Vec3 last_f = Vec3::Zero(), last_w = Vec3::Zero();
  bool have_last = false;
  double gyro_phi = 1.0, accel_phi = 1.0, last_dt = -1.0;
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

  void propagate(const ImuSample& imu, double dt_s) {
    if (dt_s != last_dt) {
      gyro_phi = std::exp(-dt_s / config.imu.gyro.bias_gm_tau_s);
      accel_phi = std::exp(-dt_s / config.imu.accel.bias_gm_tau_s);
      last_dt = dt_s;
    }
    const Vec3 f_B = imu.f_B_mps2 - b_a;
    const Vec3 w_B = imu.w_IB_B_radps - b_g;
    const Quat q_mid = quat_exp(-0.5 * dt_s * w_IE_E) * q * quat_exp(0.5 * dt_s * w_B);
    const Mat3 R_mid = q_mid.normalized().toRotationMatrix();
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
    const Mat3 W = skew(w_IE_E);
    const Mat3 R_dt = R_mid * dt_s;
    Phi.block<3, 3>(kNavPos, kNavVel) = Mat3::Identity() * dt_s;
    Phi.block<3, 3>(kNavVel, kNavPos) = (G - W * W) * dt_s;
    Phi.block<3, 3>(kNavVel, kNavVel) = Mat3::Identity() - 2.0 * dt_s * W;
    Phi.block<3, 3>(kNavVel, kNavAtt) = -skew(f_E) * dt_s;
    Phi.block<3, 3>(kNavVel, kNavAccelBias) = -R_dt;
    Phi.block<3, 3>(kNavAtt, kNavAtt) = Mat3::Identity() - dt_s * W;
    Phi.block<3, 3>(kNavAtt, kNavGyroBias) = -R_dt;
    reference_apply_transition(Phi, P, work_a);
    work_b = work_a.transpose();
    reference_apply_transition(Phi, work_b, P);
    const ImuConfig& m = config.imu;
    const double q_v = m.accel.vrw_mpspsqrts * m.accel.vrw_mpspsqrts * dt_s;
    const double q_att = m.gyro.arw_radpsqrts * m.gyro.arw_radpsqrts * dt_s;
    const double q_bg = m.gyro.bias_gm_sigma_radps * m.gyro.bias_gm_sigma_radps * (1.0 - gyro_phi * gyro_phi);
    const double q_ba = m.accel.bias_gm_sigma_mps2 * m.accel.bias_gm_sigma_mps2 * (1.0 - accel_phi * accel_phi);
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
    P = 0.5 * (P + P.transpose()).eval();
    q = (quat_exp(-dt_s * w_IE_E) * q * quat_exp(dt_s * w_B)).normalized();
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
    const Mat6 S = P.topLeftCorner<6, 6>() + R;
    const Eigen::LLT<Mat6> llt(S);
    const double nis = y.dot(llt.solve(y));
    benchmark::DoNotOptimize(nis);
    const Eigen::Matrix<double, kNavStates, 6> K = llt.solve(P.topRows<6>()).transpose();
    const NavVector dx = K * y;
    NavMatrix I_KH = NavMatrix::Identity();
    I_KH.leftCols<6>() -= K;
    P = (I_KH * P * I_KH.transpose()).eval() + K * R * K.transpose();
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
    P = 0.5 * (P + P.transpose()).eval();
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

double g_ns[6] = {0, 0, 0, 0, 0, 0};  // propagate new/ref, update new/ref, IMU new/ref

template <class Filter>
void run_propagate(benchmark::State& state, double& ns_out) {
  const Inputs in;
  Filter f(in.config, in.init);
  long calls = 0;
  int k = 0;
  const double t0 = thread_cpu_ns();
  for (auto _ : state) {
    f.propagate(in.sample(k++ % 1000), kDt_s);
    ++calls;
  }
  ns_out = (thread_cpu_ns() - t0) / static_cast<double>(calls);
  state.counters["ns_per_propagate"] = ns_out;
}
void BM_NavPropagate(benchmark::State& s) { run_propagate<NavFilter>(s, g_ns[0]); }
void BM_NavPropagateReference(benchmark::State& s) { run_propagate<ReferenceFilter>(s, g_ns[1]); }
BENCHMARK(BM_NavPropagate)->MinTime(0.5);
BENCHMARK(BM_NavPropagateReference)->MinTime(0.5);

GnssFix fix_at(const Vec3& p, const Vec3& v) {
  GnssFix fix;
  fix.p_EBcm_E_m = p + Vec3(0.3, -0.2, 0.5);
  fix.v_EBcm_E_mps = v + Vec3(0.01, 0.0, -0.02);
  fix.R_p_E_m2 = Mat3::Identity();
  fix.sigma_v_mps = 0.05;
  return fix;
}

void BM_NavUpdate(benchmark::State& state) {
  const Inputs in;
  NavFilter f(in.config, in.init);
  for (int k = 0; k < 100; ++k) f.propagate(in.sample(k), kDt_s);
  long calls = 0;
  const double t0 = thread_cpu_ns();
  for (auto _ : state) {
    GnssFix fix = fix_at(f.estimate().p_EBcm_E_m, f.estimate().v_EBcm_E_mps);
    fix.t_valid_s = f.estimate().t_s;
    f.update_gnss(fix);
    ++calls;
  }
  g_ns[2] = (thread_cpu_ns() - t0) / static_cast<double>(calls);
  state.counters["ns_per_update"] = g_ns[2];
}
void BM_NavUpdateReference(benchmark::State& state) {
  const Inputs in;
  ReferenceFilter f(in.config, in.init);
  for (int k = 0; k < 100; ++k) f.propagate(in.sample(k), kDt_s);
  long calls = 0;
  const double t0 = thread_cpu_ns();
  for (auto _ : state) {
    f.update_gnss(fix_at(f.p, f.v));
    ++calls;
  }
  g_ns[3] = (thread_cpu_ns() - t0) / static_cast<double>(calls);
  state.counters["ns_per_update"] = g_ns[3];
}
BENCHMARK(BM_NavUpdate)->MinTime(0.5);
BENCHMARK(BM_NavUpdateReference)->MinTime(0.5);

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
  run_imu(s, noise, g_ns[4]);
}
void BM_ImuPhiloxReference(benchmark::State& s) {
  const touchdown::campaigns::RunNormalSource noise(20261213, 5);
  const SingleDrawSource single(noise);
  run_imu(s, single, g_ns[5]);
}
BENCHMARK(BM_ImuPhilox)->MinTime(0.5);
BENCHMARK(BM_ImuPhiloxReference)->MinTime(0.5);

/// Flies both filters over 60 s (6000 propagations, 600 updates) and prints the largest differences
/// (covariance relative to sqrt(P_ii P_jj), position, velocity): rounding only if the rewrite kept
/// the arithmetic's meaning.
void compare_filters() {
  const Inputs in;
  NavFilter a(in.config, in.init);
  ReferenceFilter b(in.config, in.init);
  double max_rel_P = 0.0, max_dp = 0.0, max_dv = 0.0;
  for (int k = 1; k <= 6000; ++k) {
    const ImuSample s = in.sample(k);
    a.propagate(s, kDt_s);
    b.propagate(s, kDt_s);
    if (k % 10 == 0) {
      GnssFix fix = fix_at(b.p, b.v);
      fix.t_valid_s = a.estimate().t_s;
      a.update_gnss(fix);
      b.update_gnss(fix);
    }
    const NavMatrix& Pa = a.covariance();
    for (int i = 0; i < kNavStates; ++i)
      for (int j = 0; j < kNavStates; ++j)
        max_rel_P = std::max(max_rel_P, std::abs(Pa(i, j) - b.P(i, j)) / std::sqrt(b.P(i, i) * b.P(j, j)));
    max_dp = std::max(max_dp, (a.estimate().p_EBcm_E_m - b.p).norm());
    max_dv = std::max(max_dv, (a.estimate().v_EBcm_E_mps - b.v).norm());
  }
  std::printf("new vs reference filter over 60 s: max |dP_ij| / sqrt(P_ii P_jj) = %.2e, max |dp| = %.2e m, "
              "max |dv| = %.2e m/s\n",
              max_rel_P, max_dp, max_dv);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::printf("\nper-lane navigation cost, thread CPU time (same run):\n");
  auto line = [](const char* what, double ns_new, double ns_ref) {
    if (ns_new > 0 && ns_ref > 0)
      std::printf("  %-36s new %7.1f ns, reference %7.1f ns, ratio %.2fx\n", what, ns_new, ns_ref, ns_ref / ns_new);
  };
  line("NavFilter::propagate (100 Hz)", g_ns[0], g_ns[1]);
  line("NavFilter::update_gnss (10 Hz)", g_ns[2], g_ns[3]);
  line("ImuModel::measure, Philox noise", g_ns[4], g_ns[5]);
  if (g_ns[0] > 0 && g_ns[1] > 0 && g_ns[2] > 0 && g_ns[3] > 0 && g_ns[4] > 0 && g_ns[5] > 0) {
    const double step_new = g_ns[0] + 0.1 * g_ns[2] + g_ns[4], step_ref = g_ns[1] + 0.1 * g_ns[3] + g_ns[5];
    std::printf("  %-36s new %7.1f ns, reference %7.1f ns, ratio %.2fx\n", "per 100 Hz step (IMU + prop + upd/10)",
                step_new, step_ref, step_ref / step_new);
  }
  compare_filters();
  return 0;
}
