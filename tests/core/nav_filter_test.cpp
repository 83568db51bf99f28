#include "core/nav_filter.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <vector>

#include "common/error.h"

namespace touchdown::core {
namespace {

using ::testing::HasSubstr;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt_s = 0.01;  // 100 Hz simulation and IMU rate

Quat exp_quat(const Vec3& theta_rad) {
  const double a = theta_rad.norm();
  if (a < 1e-15) return Quat::Identity();
  return Quat(Eigen::AngleAxisd(a, theta_rad / a));
}

/// Known specific force and inertial rate of the test vehicle (body axes): a climbing, accelerating,
/// slowly rotating vehicle, so that attitude and accelerometer biases become observable.
Vec3 profile_f_B_mps2(double t) {
  return Vec3(15.0 + 5.0 * std::sin(2.0 * kPi * t / 40.0), 1.0 * std::sin(2.0 * kPi * t / 23.0),
              0.8 * std::cos(2.0 * kPi * t / 31.0));
}
Vec3 profile_w_IB_B_radps(double t) {
  return Vec3(0.02 * std::sin(2.0 * kPi * t / 50.0), 0.01 * std::sin(2.0 * kPi * t / 37.0),
              0.015 * std::cos(2.0 * kPi * t / 29.0));
}

/// Truth trajectory: specific force and rate held over each step (as the simulator holds its
/// commands), attitude propagated exactly, translation by RK4 with 4 sub-steps of the ECEF equations
/// of motion (core/rigid_body.h) with the same gravity field. Sub-step error ~1e-12 m: exact here.
struct Truth {
  double t_s = 0.0;
  Vec3 p_E_m, v_E_mps;
  Quat q_EB;
  GravityField gravity = GravityField::jgm3(GravityModel::zonal_j2_j6);
  Vec3 w_IE_E = Vec3(0.0, 0.0, wgs84::kOmega_radps);

  Truth() {
    const EarthModel earth;
    const Geodetic g{28.5619 * kPi / 180.0, -80.5772 * kPi / 180.0, 1000.0};
    p_E_m = ecef_from_geodetic(earth, g);
    const Quat q_EN(R_EN(earth, g.lat_rad, g.lon_rad));
    q_EB = (q_EN * q_NB_from_euler(EulerAngles{90.0 * kPi / 180.0, 80.0 * kPi / 180.0, 0.0})).normalized();
    v_E_mps = q_EB * Vec3(50.0, 0.0, 0.0);
  }

  Vec3 accel(double tau, const Vec3& p, const Vec3& v, const Vec3& f_B, const Vec3& w_B) const {
    const Quat q = exp_quat(-tau * w_IE_E) * q_EB * exp_quat(tau * w_B);
    return q * f_B + gravitation_E(gravity, p) - 2.0 * w_IE_E.cross(v) - w_IE_E.cross(w_IE_E.cross(p));
  }

  void step(const Vec3& f_B, const Vec3& w_B) {
    const int n = 4;
    const double h = kDt_s / n;
    Vec3 p = p_E_m, v = v_E_mps;
    for (int i = 0; i < n; ++i) {
      const double tau = i * h;
      const Vec3 k1v = accel(tau, p, v, f_B, w_B), k1p = v;
      const Vec3 k2v = accel(tau + h / 2, p + h / 2 * k1p, v + h / 2 * k1v, f_B, w_B), k2p = v + h / 2 * k1v;
      const Vec3 k3v = accel(tau + h / 2, p + h / 2 * k2p, v + h / 2 * k2v, f_B, w_B), k3p = v + h / 2 * k2v;
      const Vec3 k4v = accel(tau + h, p + h * k3p, v + h * k3v, f_B, w_B), k4p = v + h * k3v;
      p += h / 6 * (k1p + 2 * k2p + 2 * k3p + k4p);
      v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
    p_E_m = p;
    v_E_mps = v;
    q_EB = (exp_quat(-kDt_s * w_IE_E) * q_EB * exp_quat(kDt_s * w_B)).normalized();
    t_s += kDt_s;
  }
};

struct RunOptions {
  ImuConfig imu = ImuConfig::navigation_grade();
  GnssConfig gnss;
  double duration_s = 150.0;
  std::uint64_t lane = 0;
  std::uint64_t seed = 2026;
  bool ignore_latency = false;  ///< negative control: pretend fixes are valid when delivered
  NavMode mode = NavMode::filter;
};

/// Per-sample record (every 0.1 s, after any GNSS update of that step).
struct Sample {
  double t_s;
  NavVector error;  ///< truth - estimate, filter's error-state convention
  NavVector sigma;  ///< sqrt of the covariance diagonal
  double nees;      ///< error^T P^-1 error over all 15 states
};

struct RunResult {
  std::vector<Sample> samples;
  std::vector<double> nis;
  NavVector sigma0;
};

RunResult run(const RunOptions& o) {
  const HashNormalSource noise(o.seed);
  const ImuErrors errors = sample_imu_errors(o.imu, noise, o.lane, 0);
  ImuModel imu(o.imu, errors, noise, o.lane, 0, kDt_s);
  GnssReceiver gnss(o.gnss, EarthModel{}, noise, o.lane, 10);
  Truth truth;

  NavFilterConfig fc;
  fc.mode = o.mode;
  fc.imu = o.imu;
  NavInitialEstimate init;
  init.t_s = 0.0;
  init.sigma_p_E_m = Vec3::Constant(3.0);
  init.sigma_v_E_mps = Vec3::Constant(0.1);
  init.sigma_att_E_rad = Vec3::Constant(2e-3);
  init.sigma_gyro_bias_radps = Vec3::Constant(o.imu.gyro_bias_sigma_radps());
  init.sigma_accel_bias_mps2 = Vec3::Constant(o.imu.accel_bias_sigma_mps2());
  // Initial errors drawn from the initial covariance (stream 50).
  auto n = [&](std::uint64_t c) { return noise.standard_normal(o.lane, 50, c); };
  init.p_EBcm_E_m = truth.p_E_m - init.sigma_p_E_m.cwiseProduct(Vec3(n(0), n(1), n(2)));
  init.v_EBcm_E_mps = truth.v_E_mps - init.sigma_v_E_mps.cwiseProduct(Vec3(n(3), n(4), n(5)));
  const Vec3 dtheta0 = init.sigma_att_E_rad.cwiseProduct(Vec3(n(6), n(7), n(8)));
  init.q_EB = exp_quat(-dtheta0) * truth.q_EB;  // so that q_true = Exp(dtheta0) q_est
  NavFilter filter(fc, init);

  RunResult r;
  r.sigma0 = filter.covariance().diagonal().cwiseSqrt();
  const int steps = static_cast<int>(std::lround(o.duration_s / kDt_s));
  gnss.observe(0.0, truth.p_E_m, truth.v_E_mps);
  for (int k = 0; k < steps; ++k) {
    const Vec3 f_B = profile_f_B_mps2(truth.t_s), w_B = profile_w_IB_B_radps(truth.t_s);
    const ImuSample s = imu.measure(truth.t_s, f_B, w_B);
    filter.propagate(s, kDt_s);
    truth.step(f_B, w_B);
    gnss.observe(truth.t_s, truth.p_E_m, truth.v_E_mps);
    GnssFix fix;
    while (gnss.poll(truth.t_s, fix)) {
      if (o.ignore_latency) fix.t_valid_s = fix.t_delivery_s;
      if (filter.update_gnss(fix) == GnssUpdateResult::applied) r.nis.push_back(filter.last_innovation_nis());
    }
    filter.set_truth(NavTruth{truth.t_s, truth.p_E_m, truth.v_E_mps, truth.q_EB, w_B, f_B});
    if ((k + 1) % 10 == 0) {
      const NavEstimate& e = filter.estimate();
      Sample smp;
      smp.t_s = truth.t_s;
      smp.error << truth.p_E_m - e.p_EBcm_E_m, truth.v_E_mps - e.v_EBcm_E_mps, attitude_error_E_rad(truth.q_EB, e.q_EB),
          imu.gyro_bias_radps() - e.gyro_bias_radps, imu.accel_bias_mps2() - e.accel_bias_mps2;
      smp.sigma = e.covariance_diag.cwiseSqrt();
      smp.nees = o.mode == NavMode::filter ? smp.error.dot(filter.covariance().ldlt().solve(smp.error)) : 0.0;
      r.samples.push_back(smp);
    }
  }
  return r;
}

/// Fraction of (sample, component) pairs of block `offset` (3 components) with |error| <= 3 sigma.
double fraction_within_3_sigma(const RunResult& r, int offset) {
  int inside = 0, total = 0;
  for (const Sample& s : r.samples) {
    for (int i = offset; i < offset + 3; ++i) {
      inside += std::abs(s.error(i)) <= 3.0 * s.sigma(i) ? 1 : 0;
      ++total;
    }
  }
  return static_cast<double>(inside) / total;
}

/// Quantile of chi-square(k) by the Wilson-Hilferty approximation (Wilson & Hilferty, PNAS 17 (1931)
/// 684-688): relative error well below 1e-2 for k > 100, small against the band it sets.
double chi2_quantile(double k, double z) {
  const double a = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - a + z * std::sqrt(a), 3);
}

/// Required fraction of samples inside 3 sigma: a consistent Gaussian estimate has 99.73 %.
constexpr double kMin3SigmaFraction = 0.99;

TEST(NavFilter, ErrorStaysWithinThreeSigmaOfItsCovarianceWithScaleFactorAndMisalignment) {
  RunOptions o;  // navigation grade with scale factor and misalignment, default GNSS
  const RunResult r = run(o);
  ASSERT_EQ(r.samples.size(), 1500u);
  EXPECT_GT(fraction_within_3_sigma(r, kNavPos), kMin3SigmaFraction);
  EXPECT_GT(fraction_within_3_sigma(r, kNavVel), kMin3SigmaFraction);
  EXPECT_GT(fraction_within_3_sigma(r, kNavAtt), kMin3SigmaFraction);
  // The GNSS-aided solution is better than one fix: position sigma below the 1 m / 2 m receiver noise.
  const Sample& last = r.samples.back();
  EXPECT_LT(last.sigma.segment<3>(kNavPos).norm(), std::hypot(std::sqrt(2.0) * 1.0, 2.0));
  std::printf("final sigma: pos %.3f m, vel %.4f m/s, att %.2e rad; error: pos %.3f m, vel %.4f m/s, att %.2e rad\n",
              last.sigma.segment<3>(kNavPos).norm(), last.sigma.segment<3>(kNavVel).norm(),
              last.sigma.segment<3>(kNavAtt).norm(), last.error.segment<3>(kNavPos).norm(),
              last.error.segment<3>(kNavVel).norm(), last.error.segment<3>(kNavAtt).norm());
}

TEST(NavFilter, EnsembleNeesIsChiSquareConsistent) {
  // Scale factor and misalignment off: the filter's model is then exact up to linearisation, so the
  // normalised estimation error squared over all 15 states must be chi-square(15) distributed
  // (Bar-Shalom, Li & Kirubarajan, Estimation with Applications to Tracking and Navigation, 2001,
  // sec. 5.4: M * ANEES ~ chi-square(15 M) over M independent runs).
  RunOptions o;
  o.imu.gyro.scale_factor_sigma = o.imu.gyro.misalignment_sigma_rad = 0.0;
  o.imu.accel.scale_factor_sigma = o.imu.accel.misalignment_sigma_rad = 0.0;
  o.duration_s = 100.0;
  const int runs = 24;
  std::vector<RunResult> results;
  for (int i = 0; i < runs; ++i) {
    o.lane = static_cast<std::uint64_t>(i);
    results.push_back(run(o));
  }
  // Checkpoints every 5 s; two-sided bounds at z = 4 (Bonferroni over 20 checkpoints: overall
  // false-alarm probability below 20 * 6.3e-5 = 1.3e-3).
  constexpr double kZNees = 4.0;
  const double dof = 15.0 * runs;
  const double lo = chi2_quantile(dof, -kZNees) / runs, hi = chi2_quantile(dof, kZNees) / runs;
  int checked = 0;
  double anees_min = 1e300, anees_max = 0.0;
  for (std::size_t j = 49; j < results[0].samples.size(); j += 50) {
    double anees = 0.0;
    for (const RunResult& r : results) anees += r.samples[j].nees;
    anees /= runs;
    anees_min = std::min(anees_min, anees);
    anees_max = std::max(anees_max, anees);
    EXPECT_GT(anees, lo) << "t = " << results[0].samples[j].t_s;
    EXPECT_LT(anees, hi) << "t = " << results[0].samples[j].t_s;
    ++checked;
  }
  EXPECT_EQ(checked, 20);
  std::printf("ANEES over %d runs at 20 checkpoints: %.2f .. %.2f (15 expected; bounds %.2f .. %.2f)\n", runs,
              anees_min, anees_max, lo, hi);
}

TEST(NavFilter, InnovationsAreConsistentWithLatencyAndInconsistentWhenLatencyIsIgnored) {
  RunOptions o;
  o.gnss.latency_s = 0.2;  // two epochs in flight
  const RunResult r = run(o);
  // NIS of a consistent filter: white, chi-square(6): mean 6, variance 12 per update.
  double mean = 0.0;
  for (double x : r.nis) mean += x;
  mean /= static_cast<double>(r.nis.size());
  ASSERT_GT(r.nis.size(), 1400u);
  const double tol = 5.0 * std::sqrt(12.0 / static_cast<double>(r.nis.size()));
  EXPECT_NEAR(mean, 6.0, tol);
  // Negative control: the 0.2 s delay at a few hundred m/s is a position error of tens of metres.
  o.ignore_latency = true;
  const RunResult bad = run(o);
  double mean_bad = 0.0;
  for (double x : bad.nis) mean_bad += x;
  mean_bad /= static_cast<double>(bad.nis.size());
  EXPECT_GT(mean_bad, 6.0 + tol);
}

TEST(NavFilter, AccelerometerAndGyroBiasEstimatesConverge) {
  RunOptions o;
  o.imu = ImuConfig::tactical_grade();
  o.imu.gyro.scale_factor_sigma = o.imu.gyro.misalignment_sigma_rad = 0.0;
  o.imu.accel.scale_factor_sigma = o.imu.accel.misalignment_sigma_rad = 0.0;
  o.duration_s = 150.0;
  const RunResult r = run(o);
  const Sample& last = r.samples.back();
  // Convergence: sigma at least halved, except for the gyro axis along the thrust (body x): a
  // rotation about the specific force leaves its direction unchanged, so that bias shows only through
  // the small lateral components of f (1 m/s^2 of 15); it must still improve (ratio < 0.9).
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(last.sigma(kNavAccelBias + i), 0.5 * r.sigma0(kNavAccelBias + i)) << i;
    EXPECT_LT(last.sigma(kNavGyroBias + i), (i == 0 ? 0.9 : 0.5) * r.sigma0(kNavGyroBias + i)) << i;
    EXPECT_LE(std::abs(last.error(kNavAccelBias + i)), 3.0 * last.sigma(kNavAccelBias + i)) << i;
    EXPECT_LE(std::abs(last.error(kNavGyroBias + i)), 3.0 * last.sigma(kNavGyroBias + i)) << i;
  }
  std::printf("bias sigma ratio final/initial: gyro %.3f %.3f %.3f, accel %.3f %.3f %.3f\n",
              last.sigma(9) / r.sigma0(9), last.sigma(10) / r.sigma0(10), last.sigma(11) / r.sigma0(11),
              last.sigma(12) / r.sigma0(12), last.sigma(13) / r.sigma0(13), last.sigma(14) / r.sigma0(14));
}

TEST(NavFilter, CovarianceGrowsInAGnssDropoutAndTheErrorStaysBounded) {
  RunOptions o;
  o.imu = ImuConfig::tactical_grade();
  o.gnss.dropouts = {{60.0, 90.0}};
  o.duration_s = 120.0;
  const RunResult r = run(o);
  double sigma_before = 0.0, sigma_end = 0.0, sigma_after = 0.0, prev = 0.0;
  bool monotone = true;
  for (const Sample& s : r.samples) {
    const double sp = s.sigma.segment<3>(kNavPos).norm();
    if (s.t_s > 59.95 && s.t_s < 60.05) sigma_before = sp;
    // From 1 s into the dropout on: just after the last update the position sigma can still dip by
    // 1e-4 relative (negative position-velocity correlation left by the update).
    if (s.t_s > 61.0 && s.t_s < 89.95 && sp <= prev) monotone = false;
    if (s.t_s > 89.85 && s.t_s < 89.95) sigma_end = sp;
    if (s.t_s > 119.95) sigma_after = sp;
    prev = sp;
    if (s.t_s > 60.0 && s.t_s < 90.0) {
      for (int i = 0; i < 9; ++i) EXPECT_LE(std::abs(s.error(i)), 3.5 * s.sigma(i)) << "t = " << s.t_s << " i = " << i;
    }
  }
  EXPECT_TRUE(monotone);
  EXPECT_GT(sigma_end, 2.0 * sigma_before);
  EXPECT_LT(sigma_after, 0.5 * sigma_end);
  std::printf("position sigma: before dropout %.2f m, at its end %.2f m, 30 s after %.2f m\n", sigma_before,
              sigma_end, sigma_after);
}

TEST(NavFilter, PerfectNavigationEqualsTruth) {
  RunOptions o;
  o.imu = ImuConfig::tactical_grade();
  o.mode = NavMode::perfect;
  o.duration_s = 5.0;
  const RunResult r = run(o);
  constexpr double kAttTol_rad = 1e-15;  // attitude_error_E_rad(q, q): round-off of q * conj(q)
  for (const Sample& s : r.samples) {
    for (int i = 0; i < 6; ++i) EXPECT_EQ(s.error(i), 0.0);
    EXPECT_LT(s.error.segment<3>(kNavAtt).norm(), kAttTol_rad);
    EXPECT_EQ(s.sigma.norm(), 0.0);
  }
}

/// State of a filter in the error-state convention relative to a reference filter.
NavVector error_between(const NavEstimate& a, const NavEstimate& ref) {
  NavVector d;
  d << a.p_EBcm_E_m - ref.p_EBcm_E_m, a.v_EBcm_E_mps - ref.v_EBcm_E_mps, attitude_error_E_rad(a.q_EB, ref.q_EB),
      a.gyro_bias_radps - ref.gyro_bias_radps, a.accel_bias_mps2 - ref.accel_bias_mps2;
  return d;
}

TEST(NavFilter, TransitionMatrixMatchesNumericalJacobianOfTheMechanisation) {
  // Two filters whose initial states differ by eps along error state j: after one propagate() with the
  // same IMU sample, their difference / eps is column j of the exact one-step Jacobian. Phi = I + F dt
  // is first order in dt, so use a short step: the neglected second-order terms are at most
  // 0.5 |f| dt^2 = 7.5e-8 (position from attitude), the perturbations' second-order terms below 2e-7.
  constexpr double kDtShort_s = 1e-4;
  constexpr double kTol = 1e-6;  // SI units of each element (m/m, m/s/rad, ...)
  Truth truth;
  NavFilterConfig fc;
  NavInitialEstimate init;
  init.p_EBcm_E_m = truth.p_E_m;
  init.v_EBcm_E_mps = Vec3(300.0, -200.0, 800.0);
  init.q_EB = truth.q_EB;
  init.gyro_bias_radps = Vec3(1e-6, -2e-6, 3e-6);
  init.accel_bias_mps2 = Vec3(1e-3, 2e-3, -1e-3);
  ImuSample s;
  s.f_B_mps2 = Vec3(15.0, 1.0, -0.8);
  s.w_IB_B_radps = Vec3(0.02, -0.01, 0.015);
  NavFilter ref(fc, init);
  ref.propagate(s, kDtShort_s);
  const NavMatrix& Phi = ref.transition_matrix();
  const double eps[5] = {1.0, 0.1, 1e-4, 1e-6, 1e-3};  // per block: m, m/s, rad, rad/s, m/s^2
  for (int j = 0; j < kNavStates; ++j) {
    NavInitialEstimate pert = init;
    const double e = eps[j / 3];
    const Vec3 d = Vec3::Unit(j % 3) * e;
    switch (j / 3) {
      case 0: pert.p_EBcm_E_m += d; break;
      case 1: pert.v_EBcm_E_mps += d; break;
      case 2: pert.q_EB = exp_quat(d) * init.q_EB; break;
      case 3: pert.gyro_bias_radps += d; break;
      default: pert.accel_bias_mps2 += d; break;
    }
    NavFilter f(fc, pert);
    f.propagate(s, kDtShort_s);
    const NavVector column = error_between(f.estimate(), ref.estimate()) / e;
    for (int i = 0; i < kNavStates; ++i) EXPECT_NEAR(column(i), Phi(i, j), kTol) << "row " << i << " column " << j;
  }
}

TEST(NavFilter, CovariancePropagationIsPhiPPhiTransposePlusDiagonalQ) {
  NavFilterConfig fc;
  fc.imu.gyro.scale_factor_sigma = fc.imu.gyro.misalignment_sigma_rad = 0.0;
  fc.imu.accel.scale_factor_sigma = fc.imu.accel.misalignment_sigma_rad = 0.0;
  Truth truth;
  NavInitialEstimate init;
  init.p_EBcm_E_m = truth.p_E_m;
  init.v_EBcm_E_mps = truth.v_E_mps;
  init.q_EB = truth.q_EB;
  init.sigma_gyro_bias_radps = Vec3::Constant(fc.imu.gyro_bias_sigma_radps());
  init.sigma_accel_bias_mps2 = Vec3::Constant(fc.imu.accel_bias_sigma_mps2());
  NavFilter filter(fc, init);
  ImuSample s;
  s.f_B_mps2 = Vec3(15.0, 1.0, -0.8);
  s.w_IB_B_radps = Vec3(0.02, -0.01, 0.015);
  // Build a fully correlated covariance first (propagation + one update).
  for (int k = 0; k < 50; ++k) filter.propagate(s, kDt_s);
  GnssFix fix;
  fix.t_valid_s = filter.estimate().t_s;
  fix.p_EBcm_E_m = filter.estimate().p_EBcm_E_m + Vec3(1.0, -1.0, 0.5);
  fix.v_EBcm_E_mps = filter.estimate().v_EBcm_E_mps;
  fix.R_p_E_m2 = Mat3::Identity();
  fix.sigma_v_mps = 0.05;
  ASSERT_EQ(filter.update_gnss(fix), GnssUpdateResult::applied);
  const NavMatrix P0 = filter.covariance();
  filter.propagate(s, kDt_s);
  const NavMatrix& Phi = filter.transition_matrix();
  NavVector q = NavVector::Zero();
  const ImuConfig& m = fc.imu;
  const double phi_g = std::exp(-kDt_s / m.gyro.bias_gm_tau_s), phi_a = std::exp(-kDt_s / m.accel.bias_gm_tau_s);
  q.segment<3>(kNavVel).setConstant(m.accel.vrw_mpspsqrts * m.accel.vrw_mpspsqrts * kDt_s);
  q.segment<3>(kNavAtt).setConstant(m.gyro.arw_radpsqrts * m.gyro.arw_radpsqrts * kDt_s);
  q.segment<3>(kNavGyroBias).setConstant(std::pow(m.gyro.bias_gm_sigma_radps, 2) * (1.0 - phi_g * phi_g));
  q.segment<3>(kNavAccelBias).setConstant(std::pow(m.accel.bias_gm_sigma_mps2, 2) * (1.0 - phi_a * phi_a));
  const NavMatrix expected = Phi * P0 * Phi.transpose() + NavMatrix(q.asDiagonal());
  // Element-wise, relative to the diagonal scale of the element's row and column (rounding only).
  constexpr double kRelTol = 1e-12;
  for (int i = 0; i < kNavStates; ++i) {
    for (int j = 0; j < kNavStates; ++j) {
      const double scale = std::sqrt(expected(i, i) * expected(j, j));
      EXPECT_NEAR(filter.covariance()(i, j), expected(i, j), kRelTol * scale) << i << "," << j;
    }
  }
}

TEST(NavFilter, TransitionFollowsAChangeOfStepSize) {
  // The blocks that depend only on dt (I dt, I - 2 dt W, I - dt W, W W dt) are cached per dt: a step of
  // another size must rebuild them, and the noise Q with them.
  NavFilterConfig fc;
  Truth truth;
  NavInitialEstimate init;
  init.p_EBcm_E_m = truth.p_E_m;
  init.q_EB = truth.q_EB;
  NavFilter filter(fc, init);
  ImuSample s;
  s.f_B_mps2 = Vec3(9.8, 0.0, 0.0);
  const double omega = fc.earth.omega_radps();
  for (double dt : {0.01, 0.005, 0.01, 0.02}) {
    const double var_v0 = filter.covariance()(kNavVel + 2, kNavVel + 2);
    const Vec3 p = filter.estimate().p_EBcm_E_m;
    const Vec3 u = p.normalized();
    const Mat3 G = fc.gravity.gm_m3ps2 / std::pow(p.norm(), 3) * (3.0 * u * u.transpose() - Mat3::Identity());
    filter.propagate(s, dt);
    const NavMatrix& Phi = filter.transition_matrix();
    EXPECT_EQ(Phi(kNavPos, kNavVel), dt);
    EXPECT_DOUBLE_EQ(Phi(kNavVel, kNavVel + 1), 2.0 * dt * omega);  // I - 2 dt [w_IE]x, w_IE along z
    EXPECT_DOUBLE_EQ(Phi(kNavAtt + 1, kNavAtt), -dt * omega);      // I - dt [w_IE]x
    // (G - W W) dt with W W = diag(-w^2, -w^2, 0).
    EXPECT_NEAR(Phi(kNavVel, kNavPos), (G(0, 0) + omega * omega) * dt, 1e-12 * omega * omega * dt);
    EXPECT_NEAR(Phi(kNavVel + 2, kNavPos + 2), G(2, 2) * dt, 1e-12 * omega * omega * dt);
    // Vertical-axis (ECEF z) velocity variance grows by at least the white-noise variance N_a^2 dt.
    EXPECT_GE(filter.covariance()(kNavVel + 2, kNavVel + 2) - var_v0,
              0.999 * fc.imu.accel.vrw_mpspsqrts * fc.imu.accel.vrw_mpspsqrts * dt);
  }
}

TEST(NavFilter, OneSecondStepsInAFreeFallCoastDriftAsTheirFirstOrderGravityTermSays) {
  // The drone ship's coast at 1 s steps (since session 20; the filter's largest step): free fall
  // 100 km up at 2 km/s, the IMU perfect (zero specific force and inertial rate). The mechanisation
  // takes gravity at the step's start, so each step's velocity is off by at most about
  // |dg/dp| v dt^2 / 2 <= 2 GM / r^3 x 2062 m/s x (1 s)^2 / 2 = 3.0 mm/s (docs/gnc/navigation.md,
  // validity; 1.1 mm/s here, most of the motion horizontal), 25 times less per step at 0.2 s.
  // Against a GNSS fix a second (0.1 m/s noise) that is small.
  Truth truth;
  const Vec3 up = truth.p_E_m.normalized();
  truth.p_E_m += 100e3 * up;
  const Vec3 east = Vec3::UnitZ().cross(up).normalized();
  truth.v_E_mps = 2000.0 * east - 500.0 * up;
  truth.q_EB = Quat::Identity();
  const Truth start = truth;
  const NavFilterConfig fc;
  auto drift_after = [&](double dt_s, double duration_s) {
    NavInitialEstimate init;
    init.p_EBcm_E_m = start.p_E_m;
    init.v_EBcm_E_mps = start.v_E_mps;
    init.q_EB = start.q_EB;
    NavFilter filter(fc, init);
    ImuSample s;  // free fall: no specific force, no inertial rate
    Truth t = start;
    const int steps = static_cast<int>(std::lround(duration_s / dt_s));
    const int sub = static_cast<int>(std::lround(dt_s / kDt_s));
    for (int k = 0; k < steps; ++k) {
      s.t_s = t.t_s;
      filter.propagate(s, dt_s);
      for (int j = 0; j < sub; ++j) t.step(Vec3::Zero(), Vec3::Zero());
    }
    return std::pair<double, double>((filter.estimate().p_EBcm_E_m - t.p_E_m).norm(),
                                     (filter.estimate().v_EBcm_E_mps - t.v_E_mps).norm());
  };
  const double r = start.p_E_m.norm();
  const double per_step_1s = 2.0 * fc.gravity.gm_m3ps2 / (r * r * r) * 2062.0 * 0.5;  // dt = 1 s
  const auto [p1, v1] = drift_after(1.0, 1.0);
  const auto [p02, v02] = drift_after(0.2, 1.0);
  EXPECT_LT(v1, per_step_1s);
  EXPECT_GT(v1, 0.2 * per_step_1s);  // the first-order term is really there
  // Five steps of 1/25 each: the error per step goes with dt^2.
  EXPECT_LT(v02, v1 / 4.0);
  EXPECT_GT(v02, v1 / 6.5);
  EXPECT_LT(p1, 0.5 * per_step_1s);  // position: the trapezoid of the velocities
  // Ten seconds without a fix at 1 s: about a centimetre per second (1.2 cm/s, 5.7 cm).
  const auto [p10, v10] = drift_after(1.0, 10.0);
  EXPECT_LT(v10, 0.03);
  EXPECT_LT(p10, 0.15);
  // Beyond 1 s the first-order transition is not claimed: a precondition.
  NavInitialEstimate init;
  init.p_EBcm_E_m = start.p_E_m;
  init.v_EBcm_E_mps = start.v_E_mps;
  NavFilter filter(fc, init);
  EXPECT_THROW(filter.propagate(ImuSample{}, 1.5), std::logic_error);
  EXPECT_NO_THROW(filter.propagate(ImuSample{}, 1.0));
}

TEST(NavFilter, GnssUpdateIsTheDenseJosephFormAndInjection) {
  // The update computes the gain and the Joseph form from 15x6 factors (H = [I 0]); compare with the
  // textbook dense expressions: K = P H^T S^-1, P+ = (I - K H) P (I - K H)^T + K R K^T, dx = K y,
  // NIS = y^T S^-1 y, then the attitude reset G P G^T (G_theta = I - [dtheta/2]x).
  NavFilterConfig fc;
  Truth truth;
  NavInitialEstimate init;
  init.p_EBcm_E_m = truth.p_E_m;
  init.v_EBcm_E_mps = truth.v_E_mps;
  init.q_EB = truth.q_EB;
  init.sigma_gyro_bias_radps = Vec3::Constant(fc.imu.gyro_bias_sigma_radps());
  init.sigma_accel_bias_mps2 = Vec3::Constant(fc.imu.accel_bias_sigma_mps2());
  NavFilter filter(fc, init);
  ImuSample s;
  s.f_B_mps2 = Vec3(15.0, 1.0, -0.8);
  s.w_IB_B_radps = Vec3(0.02, -0.01, 0.015);
  for (int k = 0; k < 80; ++k) filter.propagate(s, kDt_s);  // correlated P
  GnssFix fix;
  fix.t_valid_s = filter.estimate().t_s;
  fix.p_EBcm_E_m = filter.estimate().p_EBcm_E_m + Vec3(1.5, -0.7, 2.0);
  fix.v_EBcm_E_mps = filter.estimate().v_EBcm_E_mps + Vec3(0.02, 0.05, -0.03);
  fix.R_p_E_m2 << 1.2, 0.3, -0.1, 0.3, 0.9, 0.2, -0.1, 0.2, 2.5;
  fix.sigma_v_mps = 0.05;
  const NavMatrix P0 = filter.covariance();
  const NavEstimate e0 = filter.estimate();
  ASSERT_EQ(filter.update_gnss(fix), GnssUpdateResult::applied);

  using Mat6 = Eigen::Matrix<double, 6, 6>;
  Eigen::Matrix<double, 6, kNavStates> H = Eigen::Matrix<double, 6, kNavStates>::Zero();
  H.leftCols<6>().setIdentity();
  Mat6 R = Mat6::Zero();
  R.topLeftCorner<3, 3>() = fix.R_p_E_m2;
  R.bottomRightCorner<3, 3>() = fix.sigma_v_mps * fix.sigma_v_mps * Mat3::Identity();
  Eigen::Matrix<double, 6, 1> y;
  y << fix.p_EBcm_E_m - e0.p_EBcm_E_m, fix.v_EBcm_E_mps - e0.v_EBcm_E_mps;
  const Mat6 S = H * P0 * H.transpose() + R;
  const Eigen::Matrix<double, kNavStates, 6> K = P0 * H.transpose() * S.inverse();
  const NavMatrix I_KH = NavMatrix::Identity() - K * H;
  NavMatrix expected = I_KH * P0 * I_KH.transpose() + K * R * K.transpose();
  const NavVector dx = K * y;
  Mat3 G_theta = Mat3::Identity();
  G_theta << 1.0, 0.5 * dx(kNavAtt + 2), -0.5 * dx(kNavAtt + 1), -0.5 * dx(kNavAtt + 2), 1.0, 0.5 * dx(kNavAtt),
      0.5 * dx(kNavAtt + 1), -0.5 * dx(kNavAtt), 1.0;
  NavMatrix G = NavMatrix::Identity();
  G.block<3, 3>(kNavAtt, kNavAtt) = G_theta;
  expected = (G * expected * G.transpose()).eval();

  EXPECT_NEAR(filter.last_innovation_nis(), y.dot(S.inverse() * y), 1e-10 * y.dot(S.inverse() * y));
  EXPECT_LT((filter.estimate().p_EBcm_E_m - (e0.p_EBcm_E_m + dx.segment<3>(kNavPos))).norm(), 1e-9);
  EXPECT_LT((filter.estimate().v_EBcm_E_mps - (e0.v_EBcm_E_mps + dx.segment<3>(kNavVel))).norm(), 1e-12);
  EXPECT_LT((filter.estimate().accel_bias_mps2 - (e0.accel_bias_mps2 + dx.segment<3>(kNavAccelBias))).norm(), 1e-15);
  // Element-wise relative to sqrt(P_ii P_jj): the two forms differ by rounding only (S's condition
  // number here is below 1e3, so 1e-10 leaves a wide margin).
  for (int i = 0; i < kNavStates; ++i)
    for (int j = 0; j < kNavStates; ++j)
      EXPECT_NEAR(filter.covariance()(i, j), expected(i, j), 1e-10 * std::sqrt(expected(i, i) * expected(j, j)))
          << i << "," << j;
}

TEST(NavFilter, GateRejectsAnOutlierFix) {
  NavFilterConfig fc;
  fc.gnss_gate_chi2 = 33.11;  // 1e-5 tail of chi-square(6)
  NavInitialEstimate init;
  init.p_EBcm_E_m = Vec3(6378137.0, 0.0, 0.0);
  NavFilter filter(fc, init);
  GnssFix fix;
  fix.p_EBcm_E_m = init.p_EBcm_E_m + Vec3(1000.0, 0.0, 0.0);
  fix.R_p_E_m2 = Mat3::Identity();
  fix.sigma_v_mps = 0.05;
  EXPECT_EQ(filter.update_gnss(fix), GnssUpdateResult::gated);
  EXPECT_EQ(filter.estimate().p_EBcm_E_m, init.p_EBcm_E_m);
  fix.p_EBcm_E_m = init.p_EBcm_E_m + Vec3(2.0, 0.0, 0.0);
  EXPECT_EQ(filter.update_gnss(fix), GnssUpdateResult::applied);
  // Scalar Kalman gain on x: 3^2 / (3^2 + 1) of the 2 m innovation.
  constexpr double kTol_m = 1e-9;  // linear algebra round-off
  EXPECT_NEAR(filter.estimate().p_EBcm_E_m.x() - init.p_EBcm_E_m.x(), 2.0 * 9.0 / 10.0, kTol_m);
  EXPECT_EQ(filter.updates_rejected(), 1u);
  EXPECT_EQ(filter.updates_applied(), 1u);
}

TEST(NavFilter, GateLockOutRecoveryTakesTheFixAfterNRejectionsInARow) {
  // A filter that is sure of a position 1 km from where every fix puts it (its covariance far
  // below its real error): the gate rejects N fixes in a row, then the next one is taken with the
  // position and velocity variances raised by its innovation, and the estimate goes to the fix.
  NavFilterConfig fc;
  fc.gnss_gate_chi2 = 33.11;
  fc.gnss_gate_reset_fixes = 5;
  NavInitialEstimate init;
  init.p_EBcm_E_m = Vec3(6378137.0, 0.0, 0.0);
  init.sigma_p_E_m = Vec3::Constant(0.1);
  GnssFix fix;
  fix.p_EBcm_E_m = init.p_EBcm_E_m + Vec3(1000.0, 0.0, 0.0);
  fix.R_p_E_m2 = Mat3::Identity();
  fix.sigma_v_mps = 0.05;
  NavFilter filter(fc, init);
  for (int k = 0; k < 5; ++k) ASSERT_EQ(filter.update_gnss(fix), GnssUpdateResult::gated) << k;
  EXPECT_EQ(filter.estimate().p_EBcm_E_m, init.p_EBcm_E_m);
  ASSERT_EQ(filter.update_gnss(fix), GnssUpdateResult::reset);
  // Gain on x after the inflation: (0.01 + 1e6) / (0.01 + 1e6 + 1) of the 1000 m innovation.
  constexpr double kTol_m = 1e-6;  // linear algebra round-off on a 1e6 variance
  EXPECT_NEAR(filter.estimate().p_EBcm_E_m.x() - init.p_EBcm_E_m.x(), 1000.0 * (0.01 + 1e6) / (0.01 + 1e6 + 1.0), kTol_m);
  EXPECT_EQ(filter.gate_resets(), 1u);
  EXPECT_EQ(filter.updates_rejected(), 5u);
  EXPECT_EQ(filter.updates_applied(), 1u);
  // The filter now agrees with the fixes: the next one passes the gate.
  EXPECT_EQ(filter.update_gnss(fix), GnssUpdateResult::applied);

  // An applied fix starts the count again: outliers between good fixes never reach the reset.
  NavFilter again(fc, init);
  GnssFix good = fix;
  good.p_EBcm_E_m = init.p_EBcm_E_m;
  for (int round = 0; round < 3; ++round) {
    for (int k = 0; k < 5; ++k) EXPECT_EQ(again.update_gnss(fix), GnssUpdateResult::gated) << round << " " << k;
    EXPECT_EQ(again.update_gnss(good), GnssUpdateResult::applied) << round;
  }
  EXPECT_EQ(again.gate_resets(), 0u);

  // 0 turns the recovery off: a pure gate rejects them all.
  fc.gnss_gate_reset_fixes = 0;
  NavFilter pure(fc, init);
  for (int k = 0; k < 50; ++k) EXPECT_EQ(pure.update_gnss(fix), GnssUpdateResult::gated) << k;
  EXPECT_EQ(pure.gate_resets(), 0u);
}

TEST(NavFilter, RejectsFixesOlderThanItsHistory) {
  NavFilterConfig fc;
  NavInitialEstimate init;
  init.p_EBcm_E_m = Vec3(6378137.0, 0.0, 0.0);
  NavFilter filter(fc, init);
  ImuSample s;
  s.f_B_mps2 = Vec3(9.8, 0.0, 0.0);
  for (int k = 0; k < 100; ++k) filter.propagate(s, kDt_s);  // 1 s; the history holds the last 0.63 s
  GnssFix fix;
  fix.p_EBcm_E_m = filter.estimate().p_EBcm_E_m;
  fix.v_EBcm_E_mps = filter.estimate().v_EBcm_E_mps;
  fix.sigma_v_mps = 0.05;
  fix.t_valid_s = 0.2;
  EXPECT_EQ(filter.update_gnss(fix), GnssUpdateResult::too_old);
  fix.t_valid_s = 0.5;
  EXPECT_EQ(filter.update_gnss(fix), GnssUpdateResult::applied);
}

/// Bitwise equality of two estimates and covariances.
bool same_bits(const NavEstimate& a, const NavMatrix& Pa, const NavEstimate& b, const NavMatrix& Pb) {
  return a.t_s == b.t_s && a.p_EBcm_E_m == b.p_EBcm_E_m && a.v_EBcm_E_mps == b.v_EBcm_E_mps &&
         a.q_EB.coeffs() == b.q_EB.coeffs() && a.gyro_bias_radps == b.gyro_bias_radps &&
         a.accel_bias_mps2 == b.accel_bias_mps2 && a.w_IB_B_radps == b.w_IB_B_radps && a.f_B_mps2 == b.f_B_mps2 &&
         a.covariance_diag == b.covariance_diag && Pa == Pb;
}

TEST(NavFilterBatch, EveryLaneEqualsItsOwnOneLaneFilterBitForBit) {
  // 19 lanes (three blocks of 8, the last one partial), each with its own initial estimate and IMU
  // samples; lanes sit out propagation steps and take GNSS fixes on their own schedules, one lane
  // gets outliers that the gate rejects until its lock-out recovery takes one, one lane gets fixes
  // too old for its history, and some steps deliver two fixes to some lanes. Every lane must stay
  // bit for bit what a filter of its own (a batch of one lane) computes from the same inputs: a
  // lane's numbers do not depend on the lane count, its place in the batch or the other lanes.
  constexpr int kLanes = 19;
  NavFilterConfig fc;
  fc.gnss_gate_chi2 = 33.11;
  fc.gnss_gate_reset_fixes = 3;
  std::vector<NavInitialEstimate> init(kLanes);
  NavFilterBatch batch(fc, kLanes);
  std::vector<NavFilter> alone;
  alone.reserve(kLanes);
  for (int l = 0; l < kLanes; ++l) {
    const Truth truth;
    NavInitialEstimate& ie = init[static_cast<std::size_t>(l)];
    ie.p_EBcm_E_m = truth.p_E_m + Vec3(10.0 * l, -3.0 * l, 1.0);
    ie.v_EBcm_E_mps = truth.v_E_mps + Vec3(0.1 * l, 0.0, -0.05 * l);
    ie.q_EB = (exp_quat(Vec3(1e-3 * l, -2e-3, 5e-4 * l)) * truth.q_EB).normalized();
    ie.sigma_gyro_bias_radps = Vec3::Constant(fc.imu.gyro_bias_sigma_radps());
    ie.sigma_accel_bias_mps2 = Vec3::Constant(fc.imu.accel_bias_sigma_mps2());
    batch.reset(l, ie);
    alone.emplace_back(fc, ie);
  }
  std::vector<ImuSample> samples(kLanes);
  std::vector<std::uint8_t> active(kLanes);
  std::vector<GnssFix> fixes(kLanes);
  std::vector<const GnssFix*> ptr(kLanes);
  std::vector<GnssUpdateResult> results(kLanes);
  int n_updates = 0, n_gated = 0, n_resets = 0, n_too_old = 0;
  for (int k = 1; k <= 400; ++k) {
    const double t = k * kDt_s;
    for (int l = 0; l < kLanes; ++l) {
      const std::size_t ul = static_cast<std::size_t>(l);
      active[ul] = (k + 3 * l) % 11 != 0 ? 1 : 0;
      samples[ul].t_s = t;
      samples[ul].f_B_mps2 = profile_f_B_mps2(t) + Vec3(0.01 * l, 0.0, -0.002 * l);
      samples[ul].w_IB_B_radps = profile_w_IB_B_radps(t) + Vec3(0.0, 1e-4 * l, 0.0);
      if (active[ul]) alone[ul].propagate(samples[ul], kDt_s);
    }
    batch.propagate(samples.data(), active.data(), kDt_s);
    const int rounds = k % 20 == 0 ? 2 : 1;
    for (int round = 0; round < rounds; ++round) {
      for (int l = 0; l < kLanes; ++l) {
        const std::size_t ul = static_cast<std::size_t>(l);
        ptr[ul] = nullptr;
        if ((k + l) % 10 != 0 && !(round == 1 && l % 3 == 0)) continue;
        const NavEstimate& e = alone[ul].estimate();
        GnssFix& fix = fixes[ul];
        fix.t_valid_s = e.t_s - (l == 4 ? 5.0 : 0.03);  // lane 4: older than the history
        fix.p_EBcm_E_m = e.p_EBcm_E_m + Vec3(0.5 * std::sin(0.1 * k + l), -0.3, 0.2);
        if (l == 11 && k < 200) fix.p_EBcm_E_m += Vec3(500.0, 0.0, 0.0);  // outliers on lane 11
        fix.v_EBcm_E_mps = e.v_EBcm_E_mps + Vec3(0.01, -0.02 * std::cos(0.2 * k), 0.0);
        fix.R_p_E_m2 = Mat3::Identity() * (1.0 + 0.1 * l);
        fix.R_p_E_m2(0, 1) = fix.R_p_E_m2(1, 0) = 0.2;
        fix.sigma_v_mps = 0.05 + 0.001 * l;
        ptr[ul] = &fix;
      }
      batch.update_gnss(ptr.data(), results.data());
      for (int l = 0; l < kLanes; ++l) {
        const std::size_t ul = static_cast<std::size_t>(l);
        if (ptr[ul] == nullptr) {
          EXPECT_EQ(results[ul], GnssUpdateResult::ignored);
          continue;
        }
        const GnssUpdateResult expected = alone[ul].update_gnss(*ptr[ul]);
        ASSERT_EQ(results[ul], expected) << "lane " << l << " step " << k;
        ++n_updates;
        n_gated += expected == GnssUpdateResult::gated ? 1 : 0;
        n_resets += expected == GnssUpdateResult::reset ? 1 : 0;
        n_too_old += expected == GnssUpdateResult::too_old ? 1 : 0;
      }
    }
    for (int l = 0; l < kLanes; ++l) {
      const std::size_t ul = static_cast<std::size_t>(l);
      ASSERT_TRUE(same_bits(batch.estimate(l), batch.covariance(l), alone[ul].estimate(), alone[ul].covariance()))
          << "lane " << l << " step " << k;
      ASSERT_EQ(batch.last_innovation_nis(l), alone[ul].last_innovation_nis()) << l;
    }
  }
  // The schedule exercised what it was meant to.
  EXPECT_GT(n_updates, 600);
  EXPECT_GT(n_gated, 5);
  EXPECT_GT(n_resets, 0);
  EXPECT_GT(n_too_old, 20);
  EXPECT_EQ(batch.gate_resets(11), alone[11].gate_resets());
  EXPECT_EQ(batch.updates_rejected(4), alone[4].updates_rejected());
}

TEST(NavFilter, ParsesModeAndRejectsUnknownNames) {
  EXPECT_EQ(parse_nav_mode("filter", "x"), NavMode::filter);
  EXPECT_EQ(parse_nav_mode("perfect", "x"), NavMode::perfect);
  try {
    parse_nav_mode("kalman", "mission.toml: navigation.mode");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("mission.toml: navigation.mode: navigation mode 'kalman'"));
  }
}

TEST(NavFilter, AttitudeErrorMatchesItsDefinition) {
  const Quat q_est = exp_quat(Vec3(0.3, -0.2, 1.1));
  const Vec3 dtheta(1e-3, -2e-3, 5e-4);
  constexpr double kTol_rad = 1e-15;  // round-off of a quaternion product
  EXPECT_LT((attitude_error_E_rad(exp_quat(dtheta) * q_est, q_est) - dtheta).norm(), kTol_rad);
}

TEST(NavFilter, PrintsCostPerPropagateAndUpdate) {
  NavFilterConfig fc;
  NavInitialEstimate init;
  Truth truth;
  init.p_EBcm_E_m = truth.p_E_m;
  init.v_EBcm_E_mps = truth.v_E_mps;
  init.q_EB = truth.q_EB;
  NavFilter filter(fc, init);
  ImuSample s;
  s.f_B_mps2 = Vec3(9.8, 0.01, -0.02);
  s.w_IB_B_radps = Vec3(1e-3, 2e-3, -1e-3);
  // CPU time of this process (std::clock) as well as wall time: on a shared, loaded machine the wall
  // time includes waiting for a core.
  const int n = 20000;
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  for (int k = 0; k < n; ++k) filter.propagate(s, kDt_s);
  const auto t1 = std::chrono::steady_clock::now();
  const std::clock_t c1 = std::clock();
  GnssFix fix;
  fix.R_p_E_m2 = Mat3::Identity();
  fix.sigma_v_mps = 0.05;
  const int m = 4000;
  for (int k = 0; k < m; ++k) {
    fix.t_valid_s = filter.estimate().t_s;
    fix.p_EBcm_E_m = filter.estimate().p_EBcm_E_m;
    fix.v_EBcm_E_mps = filter.estimate().v_EBcm_E_mps;
    filter.update_gnss(fix);
  }
  const auto t2 = std::chrono::steady_clock::now();
  const std::clock_t c2 = std::clock();
  const double ns_prop = std::chrono::duration<double, std::nano>(t1 - t0).count() / n;
  const double ns_upd = std::chrono::duration<double, std::nano>(t2 - t1).count() / m;
  const double cpu_ns = 1e9 / CLOCKS_PER_SEC;
  std::printf("NavFilter cost per call (one lane): propagate %.0f ns wall, %.0f ns CPU; GNSS update %.0f ns wall, "
              "%.0f ns CPU\n",
              ns_prop, static_cast<double>(c1 - c0) * cpu_ns / n, ns_upd, static_cast<double>(c2 - c1) * cpu_ns / m);
  EXPECT_TRUE(filter.estimate().p_EBcm_E_m.allFinite());
}

}  // namespace
}  // namespace touchdown::core
