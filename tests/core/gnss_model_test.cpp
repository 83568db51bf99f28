#include "core/gnss_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/error.h"

namespace touchdown::core {
namespace {

using ::testing::HasSubstr;

/// Width of the statistical acceptance bands in standard errors (false failure ~6e-7 per check).
constexpr double kZ = 5.0;
double variance_rel_se(double n) { return std::sqrt(2.0 / (n - 1.0)); }

constexpr double kPi = 3.14159265358979323846;
/// A point near SLC-40 (28.5619 N, 80.5772 W), 1 km up.
Vec3 pad_point_E_m() { return ecef_from_geodetic(EarthModel{}, Geodetic{28.5619 * kPi / 180.0, -80.5772 * kPi / 180.0, 1000.0}); }

TEST(GnssReceiver, DeliversTenHertzFixesValidAtTheEpochAfterTheLatency) {
  GnssConfig c;
  c.latency_s = 0.05;
  const ZeroNormalSource zero;
  GnssReceiver rx(c, EarthModel{}, zero, 0, 0);
  const double dt_s = 0.01;
  const Vec3 p0 = pad_point_E_m(), v_E(100.0, -20.0, 300.0);
  std::vector<GnssFix> fixes;
  for (int k = 0; k <= 100; ++k) {
    const double t = k * dt_s;
    rx.observe(t, p0 + v_E * t, v_E);
    GnssFix fix;
    while (rx.poll(t, fix)) {
      // Delivered no earlier than its delivery time and within one step of it.
      EXPECT_LE(fix.t_delivery_s, t + 1e-9);
      EXPECT_GT(fix.t_delivery_s, t - dt_s);
      fixes.push_back(fix);
    }
  }
  // Epochs 0, 0.1, ..., 1.0 s; the one at 1.0 s is delivered at 1.05 s, after the loop.
  ASSERT_EQ(fixes.size(), 10u);
  constexpr double kTol_m = 1e-6;  // noise-free: the truth at the validity time, to rounding of 1e7 m
  for (std::size_t i = 0; i < fixes.size(); ++i) {
    const double t_valid = 0.1 * static_cast<double>(i);
    EXPECT_NEAR(fixes[i].t_valid_s, t_valid, 1e-12);
    EXPECT_NEAR(fixes[i].t_delivery_s, t_valid + c.latency_s, 1e-12);
    EXPECT_LT((fixes[i].p_EBcm_E_m - (p0 + v_E * t_valid)).norm(), kTol_m);
    EXPECT_LT((fixes[i].v_EBcm_E_mps - v_E).norm(), 1e-12);
  }
  EXPECT_EQ(rx.epochs(), 11u);
}

/// A receiver without latency whose position error has a Gauss-Markov part (1.5 m / 3 m, 2 s).
GnssConfig gauss_markov_no_latency() {
  GnssConfig c;
  c.latency_s = 0.0;
  c.gm_sigma_north_east_m = 1.5;
  c.gm_sigma_down_m = 3.0;
  c.gm_tau_s = 2.0;
  return c;
}

/// The fixes of a 10 Hz receiver (no latency) observed at every epoch 0..last at p_E, at rest: one
/// per epoch (the list stops short at an epoch without one).
std::vector<GnssFix> fix_at_every_epoch(GnssReceiver& rx, const Vec3& p_E, int last) {
  std::vector<GnssFix> fixes;
  GnssFix fix;
  for (int k = 0; k <= last; ++k) {
    rx.observe(0.1 * k, p_E, Vec3::Zero());
    if (!rx.poll(0.1 * k, fix)) break;
    fixes.push_back(fix);
  }
  return fixes;
}

TEST(GnssReceiver, AStepLongerThanTheEpochIntervalTakesTheLatestEpochWithItsOwnNoise) {
  // Observed every 0.3 s, a 10 Hz receiver gives one fix per step, that of the latest epoch (0.3,
  // 0.6, ... s: epochs 3, 6, ...), not the oldest unsampled one (it fell behind by two epochs per
  // step, and then gave a fix at every step of a later finer stretch until it caught up). Each
  // fix is the one the receiver gives for that epoch when observed every 0.1 s: the same white
  // noise, and the Gauss-Markov error advanced over the skipped epochs with their own draws.
  const GnssConfig c = gauss_markov_no_latency();
  const HashNormalSource noise(41);
  const EarthModel earth;
  const Vec3 p_E = pad_point_E_m();
  GnssReceiver fine(c, earth, noise, 3, 0), coarse(c, earth, noise, 3, 0);
  const std::vector<GnssFix> by_epoch = fix_at_every_epoch(fine, p_E, 30);
  ASSERT_EQ(by_epoch.size(), 31u);
  GnssFix fix;
  int n = 0;
  for (int k = 1; k <= 10; ++k) {
    const double t = 0.3 * k;
    coarse.observe(t, p_E, Vec3::Zero());
    ASSERT_TRUE(coarse.poll(t, fix)) << t;
    EXPECT_FALSE(coarse.poll(t, fix)) << "one fix per step";
    const GnssFix& same = by_epoch[static_cast<std::size_t>(3 * k)];
    EXPECT_NEAR(fix.t_valid_s, same.t_valid_s, 1e-12);
    EXPECT_EQ(fix.epoch, same.epoch);
    EXPECT_EQ(fix.epoch, static_cast<std::uint64_t>(3 * k));
    EXPECT_EQ(fix.p_EBcm_E_m, same.p_EBcm_E_m) << t;
    EXPECT_EQ(fix.v_EBcm_E_mps, same.v_EBcm_E_mps) << t;
    ++n;
  }
  EXPECT_EQ(n, 10);
  EXPECT_EQ(coarse.epochs(), 31u);
  // Back to 0.1 s steps: one fix per epoch again, no catching up.
  for (int k = 31; k <= 35; ++k) {
    coarse.observe(0.1 * k, p_E, Vec3::Zero());
    int got = 0;
    while (coarse.poll(0.1 * k, fix)) ++got;
    EXPECT_EQ(got, 1) << k;
    EXPECT_NEAR(fix.t_valid_s, 0.1 * k, 1e-12);
  }
}

TEST(GnssReceiver, KeepingOneEpochInTenGivesThoseEpochsFixesBitForBit) {
  // keep_every = 10 at 10 Hz: a fix at epochs 0, 10, 20, ... only, each the fix the receiver gives
  // for that epoch with keep_every = 1 (the same white noise and Gauss-Markov error), on 0.1 s,
  // 0.2 s and 0.4 s steps; back to 1, a fix at every epoch again. At 0.4 s the steps at 1.2 s and
  // 3.2 s pass epochs 10 and 30 without landing on them and give their fixes (until session 20 the
  // output epoch had to be the step's latest: 0.4 s steps took one fix in 2 s).
  const GnssConfig c = gauss_markov_no_latency();
  const HashNormalSource noise(43);
  const EarthModel earth;
  const Vec3 p_E = pad_point_E_m();
  GnssReceiver all(c, earth, noise, 5, 0);
  const std::vector<GnssFix> by_epoch = fix_at_every_epoch(all, p_E, 40);
  ASSERT_EQ(by_epoch.size(), 41u);
  GnssFix fix;
  for (const int steps_per_obs : {1, 2, 4}) {
    GnssReceiver sparse(c, earth, noise, 5, 0);
    std::vector<std::uint64_t> epochs;
    for (int k = 0; k <= 40; k += steps_per_obs) {
      sparse.observe(0.1 * k, p_E, Vec3::Zero(), 10);
      while (sparse.poll(0.1 * k, fix)) {
        epochs.push_back(fix.epoch);
        const GnssFix& same = by_epoch[static_cast<std::size_t>(fix.epoch)];
        EXPECT_EQ(fix.p_EBcm_E_m, same.p_EBcm_E_m) << fix.epoch;
        EXPECT_EQ(fix.v_EBcm_E_mps, same.v_EBcm_E_mps) << fix.epoch;
        EXPECT_NEAR(fix.t_valid_s, 0.1 * k, 1e-12) << "valid at the step that gives it";
      }
    }
    EXPECT_EQ(epochs, (std::vector<std::uint64_t>{0, 10, 20, 30, 40})) << steps_per_obs;
    EXPECT_EQ(sparse.gm_error_N_m(), all.gm_error_N_m()) << steps_per_obs;
    sparse.observe(4.1, p_E, Vec3::Zero());
    ASSERT_TRUE(sparse.poll(4.1, fix));
    EXPECT_EQ(fix.epoch, 41u);
  }
  EXPECT_THROW(all.observe(4.1, p_E, Vec3::Zero(), 0), std::logic_error);
}

TEST(GnssReceiver, DropoutIntervalsSuppressFixesAndFixesResumeAfter) {
  GnssConfig c;
  c.latency_s = 0.0;
  c.dropouts = {{0.25, 0.55}, {0.85, 0.95}};
  const HashNormalSource noise(1);
  GnssReceiver rx(c, EarthModel{}, noise, 0, 0);
  std::vector<double> valid;
  for (int k = 0; k <= 120; ++k) {
    const double t = k * 0.01;
    rx.observe(t, pad_point_E_m(), Vec3::Zero());
    GnssFix fix;
    while (rx.poll(t, fix)) valid.push_back(fix.t_valid_s);
  }
  // Epochs 0..1.2 s: 0.3, 0.4, 0.5 (in [0.25, 0.55)) and 0.9 (in [0.85, 0.95)) are lost.
  const std::vector<double> expected = {0.0, 0.1, 0.2, 0.6, 0.7, 0.8, 1.0, 1.1, 1.2};
  ASSERT_EQ(valid.size(), expected.size());
  for (std::size_t i = 0; i < valid.size(); ++i) EXPECT_NEAR(valid[i], expected[i], 1e-12);
  EXPECT_EQ(rx.dropped_epochs(), 4u);
}

TEST(GnssReceiver, PositionNoiseHasTheConfiguredNedSigmasAndReportsItsCovariance) {
  GnssConfig c;
  c.latency_s = 0.0;
  const HashNormalSource noise(17);
  const EarthModel earth;
  GnssReceiver rx(c, earth, noise, 4, 30);
  const Vec3 p_E = pad_point_E_m(), v_E(10.0, 20.0, 30.0);
  const Geodetic g = geodetic_from_ecef(earth, p_E);
  const Mat3 R_NE = R_EN(earth, g.lat_rad, g.lon_rad).transpose();
  const int n = 20000;
  Vec3 sum2_N = Vec3::Zero(), sum2_v = Vec3::Zero();
  double sum_ne = 0.0;
  GnssFix fix;
  for (int k = 0; k < n; ++k) {
    const double t = k * 0.1;
    rx.observe(t, p_E, v_E);
    ASSERT_TRUE(rx.poll(t, fix));
    const Vec3 e_N = R_NE * (fix.p_EBcm_E_m - p_E);
    const Vec3 e_v = fix.v_EBcm_E_mps - v_E;
    sum2_N += e_N.cwiseAbs2();
    sum2_v += e_v.cwiseAbs2();
    sum_ne += e_N.x() * e_N.y();
  }
  const Vec3 sigma_N(c.sigma_north_east_m, c.sigma_north_east_m, c.sigma_down_m);
  const double tol = kZ * variance_rel_se(n);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(sum2_N(i) / n / (sigma_N(i) * sigma_N(i)), 1.0, tol) << i;
    EXPECT_NEAR(sum2_v(i) / n / (c.sigma_velocity_mps * c.sigma_velocity_mps), 1.0, tol) << i;
  }
  // North and east errors are independent: correlation standard error 1/sqrt(n).
  EXPECT_NEAR(sum_ne / n / (c.sigma_north_east_m * c.sigma_north_east_m), 0.0, kZ / std::sqrt(n));
  // Reported covariance is diag(sigma^2) in NED, rotated to ECEF.
  const Mat3 R_N = R_NE * fix.R_p_E_m2 * R_NE.transpose();
  constexpr double kTol_m2 = 1e-12;  // rotation round-off
  EXPECT_TRUE(R_N.isApprox(Mat3(sigma_N.cwiseAbs2().asDiagonal()), kTol_m2)) << R_N;
  EXPECT_EQ(fix.sigma_v_mps, c.sigma_velocity_mps);
  // 95 % horizontal radius of the default: 2.4477 sigma (circular normal), i.e. about 2.4 m.
  EXPECT_NEAR(std::sqrt(-2.0 * std::log(0.05)) * c.sigma_north_east_m, 2.45, 0.01);
}

TEST(GnssReceiver, GaussMarkovErrorHasItsSigmaAndCorrelationTime) {
  GnssConfig c;
  c.latency_s = 0.0;
  c.sigma_north_east_m = c.sigma_down_m = c.sigma_velocity_mps = 0.0;
  c.gm_sigma_north_east_m = 1.5;
  c.gm_sigma_down_m = 3.0;
  c.gm_tau_s = 1.0;
  const HashNormalSource noise(23);
  const EarthModel earth;
  const Vec3 p_E = pad_point_E_m();
  const Geodetic g = geodetic_from_ecef(earth, p_E);
  const Mat3 R_NE = R_EN(earth, g.lat_rad, g.lon_rad).transpose();
  const int lanes = 4000;
  double v0 = 0.0, c01 = 0.0, vd = 0.0;
  for (int lane = 0; lane < lanes; ++lane) {
    GnssReceiver rx(c, earth, noise, static_cast<std::uint64_t>(lane), 0);
    Vec3 e0 = Vec3::Zero();
    GnssFix fix;
    for (int k = 0; k <= 10; ++k) {  // epochs 0 .. 1 s: lag = tau
      rx.observe(k * 0.1, p_E, Vec3::Zero());
      ASSERT_TRUE(rx.poll(k * 0.1, fix));
      const Vec3 e_N = R_NE * (fix.p_EBcm_E_m - p_E);
      if (k == 0) e0 = e_N;
      if (k == 10) {
        v0 += e0.x() * e0.x();
        c01 += e0.x() * e_N.x();
        vd += e_N.z() * e_N.z();
      }
    }
  }
  const double s2 = c.gm_sigma_north_east_m * c.gm_sigma_north_east_m;
  EXPECT_NEAR(v0 / lanes / s2, 1.0, kZ * variance_rel_se(lanes));
  EXPECT_NEAR(vd / lanes / (c.gm_sigma_down_m * c.gm_sigma_down_m), 1.0, kZ * variance_rel_se(lanes));
  const double rho = std::exp(-1.0);
  EXPECT_NEAR(c01 / lanes / s2, rho, kZ * (1.0 - rho * rho) / std::sqrt(lanes));
}

TEST(GnssConfig, ValidationListsEveryProblem) {
  GnssConfig c;
  c.rate_hz = 0.0;
  c.sigma_down_m = -1.0;
  c.dropouts = {{5.0, 3.0}, {1.0, 2.0}, {std::nan(""), 1.0}};
  try {
    validate_gnss_config(c, "mission.toml: navigation.gnss");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_THAT(m, HasSubstr("4 problems"));
    EXPECT_THAT(m, HasSubstr("navigation.gnss.rate_hz = 0: must be finite and > 0"));
    EXPECT_THAT(m, HasSubstr("navigation.gnss.sigma_down_m = -1"));
    EXPECT_THAT(m, HasSubstr("navigation.gnss.dropouts[0]: start_s = 5 >= end_s = 3: must be < end_s"));
    EXPECT_THAT(m, HasSubstr("navigation.gnss.dropouts[2]: start_s = nan"));
  }
  GnssConfig slow;
  slow.latency_s = 2.0;  // 20 fixes pending at 10 Hz
  EXPECT_THROW(validate_gnss_config(slow, "x"), InputError);
  EXPECT_NO_THROW(validate_gnss_config(GnssConfig{}, "defaults"));
}

}  // namespace
}  // namespace touchdown::core
