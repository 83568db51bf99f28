#include "core/imu_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <vector>

#include "common/error.h"

namespace touchdown::core {
namespace {

using ::testing::HasSubstr;

/// Width of every statistical acceptance band, in standard errors: a correct model fails a given
/// check with probability about 6e-7 (two-sided normal tail at 5 sigma); seeds are fixed anyway.
constexpr double kZ = 5.0;

/// Relative standard error of a sample variance of n independent normals: sqrt(2 / (n - 1)).
double variance_rel_se(double n) { return std::sqrt(2.0 / (n - 1.0)); }

struct Moments {
  double mean = 0.0, var = 0.0;
};
Moments moments(const std::vector<double>& x) {
  Moments m;
  for (double v : x) m.mean += v;
  m.mean /= static_cast<double>(x.size());
  for (double v : x) m.var += (v - m.mean) * (v - m.mean);
  m.var /= static_cast<double>(x.size() - 1);
  return m;
}

TEST(HashNormalSource, IsDeterministicAndStandardNormal) {
  const HashNormalSource a(42), b(42), c(43);
  EXPECT_EQ(a.standard_normal(3, 7, 11), b.standard_normal(3, 7, 11));
  EXPECT_NE(a.standard_normal(3, 7, 11), c.standard_normal(3, 7, 11));
  EXPECT_NE(a.standard_normal(3, 7, 11), a.standard_normal(4, 7, 11));
  EXPECT_NE(a.standard_normal(3, 7, 11), a.standard_normal(3, 8, 11));
  const int n = 200000;
  std::vector<double> x(n);
  for (int i = 0; i < n; ++i) x[static_cast<std::size_t>(i)] = a.standard_normal(1, 2, static_cast<std::uint64_t>(i));
  const Moments m = moments(x);
  EXPECT_NEAR(m.mean, 0.0, kZ / std::sqrt(n));
  EXPECT_NEAR(m.var, 1.0, kZ * variance_rel_se(n));
  // Fraction beyond 1.96: 5 % for a normal; binomial standard error sqrt(p (1 - p) / n).
  int beyond = 0;
  for (double v : x) beyond += std::abs(v) > 1.959964 ? 1 : 0;
  EXPECT_NEAR(beyond / static_cast<double>(n), 0.05, kZ * std::sqrt(0.05 * 0.95 / n));
}

TEST(ImuModel, AppliesBiasScaleFactorAndMisalignmentAsSpecified) {
  ImuConfig config;  // no random errors
  ImuErrors e;
  e.gyro_bias_turn_on_radps = Vec3(1e-5, -2e-5, 3e-5);
  e.gyro_scale_misalignment << 100e-6, 20e-6, -30e-6, 40e-6, -50e-6, 60e-6, -70e-6, 80e-6, 90e-6;
  e.accel_bias_turn_on_mps2 = Vec3(2e-3, 1e-3, -4e-3);
  e.accel_scale_misalignment << 300e-6, -10e-6, 5e-6, 15e-6, -200e-6, 25e-6, -35e-6, 45e-6, 150e-6;
  const ZeroNormalSource zero;
  ImuModel imu(config, e, zero, 0, 0, 0.01);
  const Vec3 f_B_mps2(29.4, -0.7, 1.3), w_IB_B_radps(0.05, -0.2, 0.4);
  const ImuSample s = imu.measure(1.25, f_B_mps2, w_IB_B_radps);
  // Groves eq. 4.16 with the elements spelled out: f~_i = b_i + f_i + sum_j M_ij f_j.
  constexpr double kTol = 1e-14;  // a few ulps of the ~30 m/s^2 inputs
  for (int i = 0; i < 3; ++i) {
    double f = e.accel_bias_turn_on_mps2(i) + f_B_mps2(i), w = e.gyro_bias_turn_on_radps(i) + w_IB_B_radps(i);
    for (int j = 0; j < 3; ++j) {
      f += e.accel_scale_misalignment(i, j) * f_B_mps2(j);
      w += e.gyro_scale_misalignment(i, j) * w_IB_B_radps(j);
    }
    EXPECT_NEAR(s.f_B_mps2(i), f, kTol * 30.0) << i;
    EXPECT_NEAR(s.w_IB_B_radps(i), w, kTol) << i;
  }
  EXPECT_EQ(s.t_s, 1.25);
  EXPECT_EQ(imu.accel_bias_mps2(), e.accel_bias_turn_on_mps2);
}

TEST(ImuModel, WhiteNoiseHasRandomWalkVarianceAndIsUncorrelated) {
  ImuConfig config;
  config.gyro.arw_radpsqrts = 1e-4;
  config.accel.vrw_mpspsqrts = 1e-3;
  const double dt_s = 0.01;
  const HashNormalSource noise(7);
  ImuModel imu(config, ImuErrors{}, noise, 5, 100, dt_s);
  const int n = 100000;
  std::vector<double> ef(n), ew(n);
  const Vec3 f_B(0.0, 0.0, -9.8), w_B(0.01, 0.0, 0.0);
  for (int k = 0; k < n; ++k) {
    const ImuSample s = imu.measure(k * dt_s, f_B, w_B);
    ef[static_cast<std::size_t>(k)] = s.f_B_mps2.z() - f_B.z();
    ew[static_cast<std::size_t>(k)] = s.w_IB_B_radps.x() - w_B.x();
  }
  // Rate sample = mean of white noise of density N over dt: sigma = N / sqrt(dt) (Groves sec. 4.4.3).
  const double var_f = config.accel.vrw_mpspsqrts * config.accel.vrw_mpspsqrts / dt_s;
  const double var_w = config.gyro.arw_radpsqrts * config.gyro.arw_radpsqrts / dt_s;
  EXPECT_NEAR(moments(ef).var / var_f, 1.0, kZ * variance_rel_se(n));
  EXPECT_NEAR(moments(ew).var / var_w, 1.0, kZ * variance_rel_se(n));
  // Lag-1 autocorrelation of white noise: standard error 1 / sqrt(n).
  double c = 0.0;
  for (int k = 1; k < n; ++k) c += ef[static_cast<std::size_t>(k)] * ef[static_cast<std::size_t>(k - 1)];
  EXPECT_NEAR(c / (n - 1) / var_f, 0.0, kZ / std::sqrt(n));
}

TEST(ImuModel, VelocityIncrementOverOneSecondHasVarianceVrwSquaredTimesT) {
  ImuConfig config;
  config.accel.vrw_mpspsqrts = 5e-4;  // 0.03 m/s/sqrt(h)
  const double dt_s = 0.01, t_s = 1.0;
  const int steps = 100, lanes = 4000;
  const HashNormalSource noise(11);
  std::vector<double> dv;
  for (int lane = 0; lane < lanes; ++lane) {
    ImuModel imu(config, ImuErrors{}, noise, static_cast<std::uint64_t>(lane), 0, dt_s);
    Vec3 sum = Vec3::Zero();
    for (int k = 0; k < steps; ++k) sum += imu.measure(k * dt_s, Vec3::Zero(), Vec3::Zero()).f_B_mps2 * dt_s;
    for (int i = 0; i < 3; ++i) dv.push_back(sum(i));
  }
  const double n = static_cast<double>(dv.size());
  EXPECT_NEAR(moments(dv).var / (config.accel.vrw_mpspsqrts * config.accel.vrw_mpspsqrts * t_s), 1.0,
              kZ * variance_rel_se(n));
}

class ImuGmUpdate : public ::testing::TestWithParam<double> {};

// Every sample, and held over 0.1 s (10 samples): the lags are whole update intervals, where the
// held process is the GM process itself.
INSTANTIATE_TEST_SUITE_P(EverySampleAndHeld, ImuGmUpdate, ::testing::Values(0.0, 0.1));

TEST_P(ImuGmUpdate, GaussMarkovBiasHasSteadyStateVarianceAndExponentialAutocorrelation) {
  ImuConfig config;
  config.bias_gm_update_s = GetParam();
  config.gyro.bias_gm_sigma_radps = 2e-6;
  config.gyro.bias_gm_tau_s = 1.0;
  config.accel.bias_gm_sigma_mps2 = 3e-4;
  config.accel.bias_gm_tau_s = 2.0;
  const double dt_s = 0.01;
  const int lanes = 4000;
  const int lag1 = 100, lag3 = 300;  // 1 s and 3 s
  const HashNormalSource noise(3);
  std::vector<double> g0, g1, g3, a0, a1;
  for (int lane = 0; lane < lanes; ++lane) {
    ImuModel imu(config, ImuErrors{}, noise, static_cast<std::uint64_t>(lane), 20, dt_s);
    for (int k = 0; k <= lag3; ++k) {
      const ImuSample s = imu.measure(k * dt_s, Vec3::Zero(), Vec3::Zero());
      for (int i = 0; i < 3; ++i) {
        if (k == 0) g0.push_back(s.w_IB_B_radps(i)), a0.push_back(s.f_B_mps2(i));
        if (k == lag1) g1.push_back(s.w_IB_B_radps(i)), a1.push_back(s.f_B_mps2(i));
        if (k == lag3) g3.push_back(s.w_IB_B_radps(i));
      }
    }
  }
  const double n = static_cast<double>(g0.size());
  const double sg2 = config.gyro.bias_gm_sigma_radps * config.gyro.bias_gm_sigma_radps;
  const double sa2 = config.accel.bias_gm_sigma_mps2 * config.accel.bias_gm_sigma_mps2;
  // Steady state from the first sample on, and still at the later samples.
  EXPECT_NEAR(moments(g0).var / sg2, 1.0, kZ * variance_rel_se(n));
  EXPECT_NEAR(moments(g3).var / sg2, 1.0, kZ * variance_rel_se(n));
  EXPECT_NEAR(moments(a1).var / sa2, 1.0, kZ * variance_rel_se(n));
  // Autocorrelation exp(-lag/tau); the standard error of a correlation estimate is (1 - rho^2)/sqrt(n)
  // (Fisher's large-sample result for bivariate normals).
  auto corr = [&](const std::vector<double>& x, const std::vector<double>& y, double var) {
    double c = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) c += x[i] * y[i];
    return c / static_cast<double>(x.size()) / var;
  };
  const double rho_g1 = std::exp(-lag1 * dt_s / config.gyro.bias_gm_tau_s);
  const double rho_g3 = std::exp(-lag3 * dt_s / config.gyro.bias_gm_tau_s);
  const double rho_a1 = std::exp(-lag1 * dt_s / config.accel.bias_gm_tau_s);
  EXPECT_NEAR(corr(g0, g1, sg2), rho_g1, kZ * (1.0 - rho_g1 * rho_g1) / std::sqrt(n));
  EXPECT_NEAR(corr(g0, g3, sg2), rho_g3, kZ * (1.0 - rho_g3 * rho_g3) / std::sqrt(n));
  EXPECT_NEAR(corr(a0, a1, sa2), rho_a1, kZ * (1.0 - rho_a1 * rho_a1) / std::sqrt(n));
}

/// Noise only in the initial GM states (counters 0-2 of streams s+2 and s+3), zero elsewhere: a
/// deterministic decay of the in-run biases.
class InitialBiasOnlySource final : public NormalSource {
 public:
  explicit InitialBiasOnlySource(std::uint64_t stream_base) : base_(stream_base) {}
  double standard_normal(std::uint64_t, std::uint64_t stream, std::uint64_t counter) const override {
    if ((stream == base_ + 2 || stream == base_ + 3) && counter < 3) return 1.0 + 0.5 * static_cast<double>(counter);
    return 0.0;
  }

 private:
  std::uint64_t base_;
};

TEST(ImuModel, MeanOfSamplesEqualsTheAverageOfMeasureWithoutNoise) {
  // Without driving and white noise, the mean over n samples of measure() is deterministic:
  // measure_mean must give it, and leave the GM biases where n measure() calls leave them.
  ImuConfig config;
  config.gyro.bias_gm_sigma_radps = 2e-6;
  config.gyro.bias_gm_tau_s = 0.3;  // short, so that the decay over 5 samples shows
  config.accel.bias_gm_sigma_mps2 = 3e-4;
  config.accel.bias_gm_tau_s = 0.5;
  ImuErrors errors;
  errors.gyro_bias_turn_on_radps = Vec3(1e-6, -2e-6, 3e-6);
  errors.accel_bias_turn_on_mps2 = Vec3(2e-4, 1e-4, -3e-4);
  errors.gyro_scale_misalignment << 1e-4, 2e-5, 0, -1e-5, 2e-4, 3e-5, 0, 1e-5, -1e-4;
  errors.accel_scale_misalignment << 3e-4, 0, 1e-5, 2e-5, -2e-4, 0, 0, -3e-5, 1e-4;
  const InitialBiasOnlySource noise(40);
  const double dt_s = 0.02;
  const Vec3 f_B(1.0, -0.5, -9.8), w0(0.02, -0.01, 0.005), w1(0.05, 0.02, -0.01);
  for (const int n : {1, 2, 5}) {
    ImuModel one(config, errors, noise, 0, 40, dt_s), mean(config, errors, noise, 0, 40, dt_s);
    Vec3 f_sum = Vec3::Zero(), w_sum = Vec3::Zero();
    for (int j = 0; j < n; ++j) {
      const Vec3 w_j = w0 + ((j + 0.5) / n) * (w1 - w0);
      const ImuSample s = one.measure(j * dt_s, f_B, w_j);
      f_sum += s.f_B_mps2;
      w_sum += s.w_IB_B_radps;
    }
    const ImuSample m = mean.measure_mean(0.0, n, f_B, w0 + 0.5 * (w1 - w0));
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(m.f_B_mps2(i), f_sum(i) / n, 1e-13) << "n = " << n << ", axis " << i;
      EXPECT_NEAR(m.w_IB_B_radps(i), w_sum(i) / n, 1e-15) << "n = " << n << ", axis " << i;
      EXPECT_NEAR(mean.gyro_bias_gm_radps()(i), one.gyro_bias_gm_radps()(i), 1e-19) << "n = " << n;
      EXPECT_NEAR(mean.accel_bias_gm_mps2()(i), one.accel_bias_gm_mps2()(i), 1e-17) << "n = " << n;
    }
    // The decay over the interval is visible at this tau (the check above is not vacuous).
    EXPECT_LT(one.accel_bias_gm_mps2().x(), 0.99 * config.accel.bias_gm_sigma_mps2);
  }
}

TEST(ImuModel, MeanOfOneSampleIsMeasureAndLaterSamplesKeepTheirCounters) {
  ImuConfig config = ImuConfig::tactical_grade();
  const HashNormalSource noise(21);
  const double dt_s = 0.02;
  const ImuErrors errors = sample_imu_errors(config, noise, 3, 60);
  ImuModel a(config, errors, noise, 3, 60, dt_s), b(config, errors, noise, 3, 60, dt_s);
  const Vec3 f_B(0.1, 0.2, -9.8), w_B(0.01, 0.02, 0.03);
  const ImuSample sa = a.measure(0.0, f_B, w_B), sb = b.measure_mean(0.0, 1, f_B, w_B);
  EXPECT_EQ(sa.f_B_mps2, sb.f_B_mps2);
  EXPECT_EQ(sa.w_IB_B_radps, sb.w_IB_B_radps);
  // After a mean of 4 samples, the next sample is sample 5 of the model: the same white noise as
  // the fifth measure() of a model that measured every sample (GM states differ, not the white).
  ImuConfig white_only;
  white_only.gyro.arw_radpsqrts = config.gyro.arw_radpsqrts;
  white_only.accel.vrw_mpspsqrts = config.accel.vrw_mpspsqrts;
  ImuModel c(white_only, ImuErrors{}, noise, 3, 60, dt_s), d(white_only, ImuErrors{}, noise, 3, 60, dt_s);
  (void)c.measure_mean(0.0, 4, f_B, w_B);
  for (int j = 0; j < 4; ++j) (void)d.measure(j * dt_s, f_B, w_B);
  const ImuSample sc = c.measure(4 * dt_s, f_B, w_B), sd = d.measure(4 * dt_s, f_B, w_B);
  EXPECT_EQ(sc.f_B_mps2, sd.f_B_mps2);
  EXPECT_EQ(sc.w_IB_B_radps, sd.w_IB_B_radps);
}

TEST(ImuModel, MeanOfSamplesHasTheWhiteNoiseVarianceOfTheLongerIntervalAndKeepsTheGmSteadyState) {
  ImuConfig config;
  config.gyro.arw_radpsqrts = 1e-4;
  config.accel.vrw_mpspsqrts = 1e-3;
  config.accel.bias_gm_sigma_mps2 = 3e-4;
  config.accel.bias_gm_tau_s = 0.5;  // 5 samples of 0.02 s: phi^5 = 0.82
  const double dt_s = 0.02;
  const int n_samples = 5, lanes = 20000;
  const HashNormalSource noise(17);
  std::vector<double> ew, b0, b1;
  for (int lane = 0; lane < lanes; ++lane) {
    ImuModel imu(config, ImuErrors{}, noise, static_cast<std::uint64_t>(lane), 80, dt_s);
    b0.push_back(imu.accel_bias_gm_mps2().y());
    const ImuSample s = imu.measure_mean(0.0, n_samples, Vec3::Zero(), Vec3::Zero());
    ew.push_back(s.w_IB_B_radps.z());
    b1.push_back(imu.accel_bias_gm_mps2().y());
  }
  const double n = lanes;
  // The mean of n samples of sigma N / sqrt(dt): N^2 / (n dt).
  const double var_w = config.gyro.arw_radpsqrts * config.gyro.arw_radpsqrts / (n_samples * dt_s);
  EXPECT_NEAR(moments(ew).var / var_w, 1.0, kZ * variance_rel_se(n));
  const double sa2 = config.accel.bias_gm_sigma_mps2 * config.accel.bias_gm_sigma_mps2;
  EXPECT_NEAR(moments(b1).var / sa2, 1.0, kZ * variance_rel_se(n));
  // The sample correlation of the bias before and after: phi^n (standard error (1 - rho^2) / sqrt(n)).
  double c = 0.0, s0 = 0.0, s1 = 0.0;
  for (std::size_t i = 0; i < b0.size(); ++i) c += b0[i] * b1[i], s0 += b0[i] * b0[i], s1 += b1[i] * b1[i];
  const double rho = std::exp(-n_samples * dt_s / config.accel.bias_gm_tau_s);
  EXPECT_NEAR(c / std::sqrt(s0 * s1), rho, kZ * (1.0 - rho * rho) / std::sqrt(n));
}

TEST(ImuModel, SampledConstantErrorsHaveTheConfiguredSigmas) {
  const ImuConfig config = ImuConfig::tactical_grade();
  const HashNormalSource noise(99);
  const int lanes = 20000;
  std::vector<double> bg, ba, sfa, misg;
  for (int lane = 0; lane < lanes; ++lane) {
    const ImuErrors e = sample_imu_errors(config, noise, static_cast<std::uint64_t>(lane), 0);
    bg.push_back(e.gyro_bias_turn_on_radps.y());
    ba.push_back(e.accel_bias_turn_on_mps2.z());
    sfa.push_back(e.accel_scale_misalignment(0, 0));
    misg.push_back(e.gyro_scale_misalignment(2, 1));
  }
  const double tol = kZ * variance_rel_se(lanes);
  EXPECT_NEAR(moments(bg).var / std::pow(config.gyro.bias_turn_on_sigma_radps, 2), 1.0, tol);
  EXPECT_NEAR(moments(ba).var / std::pow(config.accel.bias_turn_on_sigma_mps2, 2), 1.0, tol);
  EXPECT_NEAR(moments(sfa).var / std::pow(config.accel.scale_factor_sigma, 2), 1.0, tol);
  EXPECT_NEAR(moments(misg).var / std::pow(config.gyro.misalignment_sigma_rad, 2), 1.0, tol);
}

TEST(ImuModel, SameLaneAndStreamReproduceOutputsOthersDiffer) {
  const ImuConfig config = ImuConfig::navigation_grade();
  const HashNormalSource noise(5);
  const ImuErrors e = sample_imu_errors(config, noise, 2, 0);
  ImuModel a(config, e, noise, 2, 0, 0.01), b(config, e, noise, 2, 0, 0.01), c(config, e, noise, 3, 0, 0.01);
  ImuModel d(config, e, noise, 2, 10, 0.01);
  for (int k = 0; k < 10; ++k) {
    const Vec3 f(0.0, 0.0, -9.8), w(0.0, 0.0, 0.0);
    const ImuSample sa = a.measure(k * 0.01, f, w), sb = b.measure(k * 0.01, f, w);
    const ImuSample sc = c.measure(k * 0.01, f, w), sd = d.measure(k * 0.01, f, w);
    EXPECT_EQ(sa.f_B_mps2, sb.f_B_mps2);
    EXPECT_EQ(sa.w_IB_B_radps, sb.w_IB_B_radps);
    EXPECT_NE(sa.f_B_mps2, sc.f_B_mps2);
    EXPECT_NE(sa.w_IB_B_radps, sd.w_IB_B_radps);
  }
}

TEST(NormalSource, BatchDrawsEqualSingleDraws) {
  // The default standard_normals() (HashNormalSource) and ZeroNormalSource's override: the value at
  // each counter is the one standard_normal() gives, whatever the start and length.
  const HashNormalSource hash(9);
  const ZeroNormalSource zero;
  for (std::uint64_t counter0 : {0ULL, 1ULL, 2ULL, 1000001ULL}) {
    double out[7];
    hash.standard_normals(4, 102, counter0, 7, out);
    for (int i = 0; i < 7; ++i) EXPECT_EQ(out[i], hash.standard_normal(4, 102, counter0 + static_cast<std::uint64_t>(i)));
    zero.standard_normals(4, 102, counter0, 7, out);
    for (int i = 0; i < 7; ++i) EXPECT_EQ(out[i], 0.0);
  }
}

/// The IMU of the draw-by-draw tests: white noise on both sensors and GM biases with short
/// correlation times, so that every draw shows in the output.
ImuConfig draws_test_config() {
  ImuConfig config;
  config.gyro.arw_radpsqrts = 1e-4;
  config.gyro.bias_gm_sigma_radps = 2e-5;
  config.gyro.bias_gm_tau_s = 0.5;
  config.accel.vrw_mpspsqrts = 3e-3;
  config.accel.bias_gm_sigma_mps2 = 4e-4;
  config.accel.bias_gm_tau_s = 0.7;
  return config;
}

/// The initial (steady-state) GM biases recomputed from their documented draws: counters 0..2 of
/// streams s+2 (gyro) and s+3 (accel).
void initial_gm_biases(const ImuConfig& config, const NormalSource& noise, std::uint64_t lane, std::uint64_t s, Vec3& bg,
                       Vec3& ba) {
  for (int i = 0; i < 3; ++i) {
    const auto ui = static_cast<std::uint64_t>(i);
    bg(i) = config.gyro.bias_gm_sigma_radps * noise.standard_normal(lane, s + 2, ui);
    ba(i) = config.accel.bias_gm_sigma_mps2 * noise.standard_normal(lane, s + 3, ui);
  }
}

/// Sample k of an IMU without constant errors is truth + GM bias + white noise, the white noise
/// recomputed from its documented draws: counters 3 k + axis of streams s+0 (gyro) and s+1 (accel).
void expect_sample(const ImuSample& m, const Vec3& f, const Vec3& w, const Vec3& bg, const Vec3& ba,
                   const ImuConfig& config, const NormalSource& noise, std::uint64_t lane, std::uint64_t s,
                   std::uint64_t k, double dt) {
  for (int i = 0; i < 3; ++i) {
    const auto ui = static_cast<std::uint64_t>(i);
    const double wg = config.gyro.arw_radpsqrts / std::sqrt(dt) * noise.standard_normal(lane, s + 0, 3 * k + ui);
    const double wa = config.accel.vrw_mpspsqrts / std::sqrt(dt) * noise.standard_normal(lane, s + 1, 3 * k + ui);
    EXPECT_NEAR(m.w_IB_B_radps(i), w(i) + bg(i) + wg, 1e-15) << k << " " << i;
    EXPECT_NEAR(m.f_B_mps2(i), f(i) + ba(i) + wa, 1e-14) << k << " " << i;
  }
}

TEST(ImuModel, DrawsTheDocumentedStreamsAndCounters) {
  // White noise and GM biases recomputed from the header's formulas with single standard_normal()
  // calls at streams s+0..s+3, counters 3 k + axis (GM: 3 (k + 1) + axis, 0..2 its initial state).
  const ImuConfig config = draws_test_config();
  const HashNormalSource noise(77);
  const std::uint64_t lane = 5, s = 100;
  const double dt = 0.01;
  ImuModel imu(config, ImuErrors{}, noise, lane, s, dt);
  const double phi_g = std::exp(-dt / config.gyro.bias_gm_tau_s), phi_a = std::exp(-dt / config.accel.bias_gm_tau_s);
  Vec3 bg, ba;
  initial_gm_biases(config, noise, lane, s, bg, ba);
  const Vec3 f(1.0, -2.0, 9.0), w(0.1, 0.0, -0.2);
  for (std::uint64_t k = 0; k < 50; ++k) {
    expect_sample(imu.measure(static_cast<double>(k) * dt, f, w), f, w, bg, ba, config, noise, lane, s, k, dt);
    for (int i = 0; i < 3; ++i) {
      const auto ui = static_cast<std::uint64_t>(i);
      bg(i) = phi_g * bg(i) + config.gyro.bias_gm_sigma_radps * std::sqrt(1.0 - phi_g * phi_g) *
                                  noise.standard_normal(lane, s + 2, 3 * (k + 1) + ui);
      ba(i) = phi_a * ba(i) + config.accel.bias_gm_sigma_mps2 * std::sqrt(1.0 - phi_a * phi_a) *
                                  noise.standard_normal(lane, s + 3, 3 * (k + 1) + ui);
    }
  }
}

TEST(ImuModel, HeldGmBiasesChangeOnlyAtTheUpdatesWithTheDocumentedDraws) {
  // bias_gm_update_s = 0.05 s at 0.01 s samples: K = 5. Between updates the bias is constant; the
  // update taking effect at sample 5 j draws counters 3 j of streams s+2 (gyro) and s+3 (accel)
  // with the exact 5-sample transition; the white noise keeps its per-sample counters 3 k.
  ImuConfig config = draws_test_config();
  config.bias_gm_update_s = 0.05;
  validate_imu_config(config, "test");
  const HashNormalSource noise(78);
  const std::uint64_t lane = 2, s = 100;
  const double dt = 0.01;
  ImuModel imu(config, ImuErrors{}, noise, lane, s, dt);
  const double phi_g = std::exp(-5 * dt / config.gyro.bias_gm_tau_s), phi_a = std::exp(-5 * dt / config.accel.bias_gm_tau_s);
  Vec3 bg, ba;
  initial_gm_biases(config, noise, lane, s, bg, ba);
  const Vec3 f(1.0, -2.0, 9.0), w(0.1, 0.0, -0.2);
  for (std::uint64_t k = 0; k < 40; ++k) {
    if (k > 0 && k % 5 == 0) {
      for (int i = 0; i < 3; ++i) {
        const auto c = 3 * (k / 5) + static_cast<std::uint64_t>(i);
        bg(i) = phi_g * bg(i) + config.gyro.bias_gm_sigma_radps * std::sqrt(1.0 - phi_g * phi_g) * noise.standard_normal(lane, s + 2, c);
        ba(i) = phi_a * ba(i) + config.accel.bias_gm_sigma_mps2 * std::sqrt(1.0 - phi_a * phi_a) * noise.standard_normal(lane, s + 3, c);
      }
    }
    ASSERT_EQ(imu.gyro_bias_gm_radps(), bg) << k;  // the next sample's bias, updated eagerly
    expect_sample(imu.measure(static_cast<double>(k) * dt, f, w), f, w, bg, ba, config, noise, lane, s, k, dt);
  }
}

TEST(ImuModel, HeldGmMeanOverSamplesIsTheAverageOfMeasureAcrossUpdates) {
  // Without white noise, measure_mean over n samples equals the average of n measure() calls, and
  // leaves the same GM state, also when its interval straddles one or two updates (K = 7 samples,
  // intervals of 3 and 9).
  ImuConfig config = ImuConfig::tactical_grade();
  config.gyro.arw_radpsqrts = 0.0;
  config.accel.vrw_mpspsqrts = 0.0;
  config.gyro.bias_gm_tau_s = config.accel.bias_gm_tau_s = 2.0;  // visible change per update
  config.bias_gm_update_s = 0.14;
  validate_imu_config(config, "test");
  const HashNormalSource noise(5);
  const double dt = 0.02;
  const ImuErrors errors = sample_imu_errors(config, noise, 1, 40);
  ImuModel a(config, errors, noise, 1, 40, dt), b(config, errors, noise, 1, 40, dt);
  const Vec3 f(0.3, -0.1, 9.7), w(0.02, -0.01, 0.005);
  int k = 0;
  for (int n : {3, 3, 9, 3, 9, 9, 3}) {
    const ImuSample m = a.measure_mean(k * dt, n, f, w);
    Vec3 sum_f = Vec3::Zero(), sum_w = Vec3::Zero();
    for (int j = 0; j < n; ++j) {
      const ImuSample one = b.measure((k + j) * dt, f, w);
      sum_f += one.f_B_mps2;
      sum_w += one.w_IB_B_radps;
    }
    k += n;
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(m.f_B_mps2(i), sum_f(i) / n, 1e-13) << k;  // a few ulp of 9.7 m/s^2; the held values differ by ~1e-4
      EXPECT_NEAR(m.w_IB_B_radps(i), sum_w(i) / n, 1e-16) << k;
    }
    EXPECT_EQ(a.accel_bias_gm_mps2(), b.accel_bias_gm_mps2()) << k;
    EXPECT_EQ(a.gyro_bias_gm_radps(), b.gyro_bias_gm_radps()) << k;
  }
  EXPECT_NE(a.accel_bias_gm_mps2(), ImuModel(config, errors, noise, 1, 40, dt).accel_bias_gm_mps2());  // it moved
}

TEST(ImuModel, PrintsCostPerSample) {
  const ImuConfig config = ImuConfig::navigation_grade();
  const HashNormalSource noise(1);
  ImuModel imu(config, sample_imu_errors(config, noise, 0, 0), noise, 0, 0, 0.01);
  const int n = 100000;
  Vec3 sum = Vec3::Zero();
  const std::clock_t c0 = std::clock();
  for (int k = 0; k < n; ++k) sum += imu.measure(k * 0.01, Vec3(9.8, 0.0, 0.0), Vec3(0.0, 0.01, 0.0)).f_B_mps2;
  const std::clock_t c1 = std::clock();
  std::printf("ImuModel::measure with HashNormalSource: %.0f ns CPU per sample (12 normals)\n",
              static_cast<double>(c1 - c0) * 1e9 / CLOCKS_PER_SEC / n);
  EXPECT_TRUE(sum.allFinite());
}

TEST(ImuConfig, NavigationGradeDefaultsMatchTheCitedFigures) {
  const ImuConfig c = ImuConfig::navigation_grade();
  constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;
  constexpr double kRel = 1e-12;  // unit conversions only
  EXPECT_NEAR(c.gyro.bias_turn_on_sigma_radps, 0.0035 * kRadPerDeg / 3600.0, kRel * 1e-8);  // 1.70e-8 rad/s
  EXPECT_NEAR(c.gyro.arw_radpsqrts, 0.002 * kRadPerDeg / 60.0, kRel * 1e-6);                // 5.82e-7 rad/sqrt(s)
  EXPECT_NEAR(c.accel.bias_turn_on_sigma_mps2, 25e-6 * 9.80665, kRel * 1e-3);              // 2.45e-4 m/s^2
  EXPECT_NEAR(c.accel.vrw_mpspsqrts, 0.03 / 60.0, kRel * 1e-3);                            // 5e-4 m/s/sqrt(s)
  EXPECT_EQ(c.accel.scale_factor_sigma, 100e-6);
  EXPECT_EQ(c.gyro.scale_factor_sigma, 5e-6);
  EXPECT_NO_THROW(validate_imu_config(c, "nav"));
  EXPECT_NO_THROW(validate_imu_config(ImuConfig::tactical_grade(), "tac"));
}

TEST(ImuConfig, ValidationListsEveryBadFieldWithItsValue) {
  ImuConfig c = ImuConfig::navigation_grade();
  c.gyro.bias_gm_tau_s = -1.0;
  c.accel.vrw_mpspsqrts = std::nan("");
  c.accel.scale_factor_sigma = 0.5;
  try {
    validate_imu_config(c, "mission.toml: navigation.imu");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_THAT(m, HasSubstr("3 problems"));
    EXPECT_THAT(m, HasSubstr("mission.toml: navigation.imu.gyro.bias_gm_tau_s = -1: must be finite and > 0"));
    EXPECT_THAT(m, HasSubstr("navigation.imu.accel.vrw_mpspsqrts = nan"));
    EXPECT_THAT(m, HasSubstr("navigation.imu.accel.scale_factor_sigma = 0.5: must be < 0.1"));
  }
  ImuConfig hold = ImuConfig::navigation_grade();
  hold.bias_gm_update_s = -1.0;
  EXPECT_THROW(validate_imu_config(hold, "x"), InputError);
  hold.bias_gm_update_s = 400.0;  // tau 3600 s: at most 360 s
  try {
    validate_imu_config(hold, "imu");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("imu.bias_gm_update_s = 400: must be at most a tenth of the shorter GM correlation time (3600 s)"));
  }
}

}  // namespace
}  // namespace touchdown::core
