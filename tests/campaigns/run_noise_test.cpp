// The Philox-backed sensor noise source of a campaign run (campaigns/run_noise.h): a pure function
// of (seed, run, stream, counter) with the documented block layout, independent of the lane
// argument, and standard normal in distribution.
#include "campaigns/run_noise.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "campaigns/rng.h"
#include "core/imu_model.h"

namespace {

using touchdown::campaigns::RunNormalSource;

TEST(RunNormalSource, IsTheDocumentedPhiloxBlockWord) {
  const RunNormalSource noise(20261213, 41);
  for (std::uint64_t stream : {100ULL, 104ULL, 200ULL}) {
    for (std::uint64_t counter : {0ULL, 1ULL, 2ULL, 3ULL, 4ULL, 7ULL, 123457ULL, 5ULL, 2ULL}) {
      const auto block = touchdown::campaigns::philox4x64_10({41, counter / 3, touchdown::campaigns::kSensorDomainTag, 0},
                                                             {20261213, stream});
      const double expected =
          touchdown::campaigns::standard_normal_quantile(touchdown::campaigns::u01_open_53(block[counter % 3]));
      EXPECT_EQ(noise.standard_normal(41, stream, counter), expected) << stream << " " << counter;
    }
  }
}

TEST(RunNormalSource, TheBlockMemoNeverChangesAValue) {
  // Interleaved runs and seeds, streams that share a memo slot (100 and 116), counters revisited
  // out of order: every value equals the documented formula evaluated afresh.
  auto formula = [](std::uint64_t seed, std::uint64_t run, std::uint64_t stream, std::uint64_t counter) {
    const auto block =
        touchdown::campaigns::philox4x64_10({run, counter / 3, touchdown::campaigns::kSensorDomainTag, 0}, {seed, stream});
    return touchdown::campaigns::standard_normal_quantile(touchdown::campaigns::u01_open_53(block[counter % 3]));
  };
  const RunNormalSource a(1, 2), b(1, 3), c(2, 2);
  for (std::uint64_t counter = 0; counter < 40; ++counter)
    for (const RunNormalSource* s : {&a, &b, &c})
      for (std::uint64_t stream : {100ULL, 116ULL})
        for (std::uint64_t k : {counter, counter / 2, 39 - counter})
          EXPECT_EQ(s->standard_normal(0, stream, k), formula(s->master_seed(), s->i_run(), stream, k));
}

TEST(RunNormalSource, BatchDrawsEqualSingleDrawsAtEveryOffsetAndLength) {
  // standard_normals() (what the sensor models call) against standard_normal() counter by counter:
  // starts inside a block (counter0 % 3 = 1, 2), runs across block boundaries, lengths 0 .. 25.
  const RunNormalSource noise(20261213, 7);
  for (std::uint64_t stream : {100ULL, 203ULL}) {
    for (std::uint64_t counter0 : {0ULL, 1ULL, 2ULL, 3ULL, 301ULL, 3000002ULL}) {
      for (int n = 0; n <= 25; ++n) {
        std::vector<double> batch(static_cast<std::size_t>(n) + 1, -99.0);
        noise.standard_normals(3, stream, counter0, n, batch.data());
        for (int i = 0; i < n; ++i)
          EXPECT_EQ(batch[static_cast<std::size_t>(i)], noise.standard_normal(3, stream, counter0 + static_cast<std::uint64_t>(i)))
              << stream << " " << counter0 << " " << n << " " << i;
        EXPECT_EQ(batch[static_cast<std::size_t>(n)], -99.0) << "wrote past n";
      }
    }
  }
}

TEST(RunNormalSource, TriadBatchesEqualTriadByTriadDraws) {
  // standard_normal_triads() (the IMU's four triads per sample) against standard_normals() per
  // triad: block-aligned counters (the vectorised path, 1 .. 5 triads) and unaligned ones (the
  // fallback), distinct streams and counters per triad, nothing written past 3 n.
  const RunNormalSource noise(20261213, 1995);
  const std::uint64_t streams[5] = {100, 101, 102, 103, 200};
  for (const std::uint64_t base : {0ULL, 3ULL, 30000ULL, 1ULL, 4ULL}) {
    const std::uint64_t counters[5] = {base, base + 3, base + 6, base, base + 300};
    for (int n = 1; n <= 5; ++n) {
      std::vector<double> batch(static_cast<std::size_t>(3 * n) + 1, -99.0);
      noise.standard_normal_triads(3, n, streams, counters, batch.data());
      for (int j = 0; j < n; ++j) {
        double one[3];
        noise.standard_normals(3, streams[j], counters[j], 3, one);
        for (int a = 0; a < 3; ++a)
          EXPECT_EQ(batch[static_cast<std::size_t>(3 * j + a)], one[a]) << base << " " << n << " " << j << " " << a;
      }
      EXPECT_EQ(batch[static_cast<std::size_t>(3 * n)], -99.0) << "wrote past 3 n";
    }
  }
}

TEST(RunNormalSource, DependsOnTheRunNotOnTheLaneArgument) {
  const RunNormalSource a(5, 17);
  EXPECT_EQ(a.standard_normal(0, 100, 9), a.standard_normal(255, 100, 9));
  const RunNormalSource b(5, 18);
  const RunNormalSource c(6, 17);
  EXPECT_NE(a.standard_normal(0, 100, 9), b.standard_normal(0, 100, 9));
  EXPECT_NE(a.standard_normal(0, 100, 9), c.standard_normal(0, 100, 9));
  EXPECT_NE(a.standard_normal(0, 100, 9), a.standard_normal(0, 101, 9));
}

TEST(RunNormalSource, DiffersFromTheDispersionDrawOfTheSameKey) {
  // The domain tag keeps sensor noise apart from a dispersion stream with the same id.
  const RunNormalSource noise(3, 2);
  const touchdown::campaigns::RunRandom draws(3, 2, 100);
  EXPECT_NE(noise.standard_normal(2, 100, 0), draws.normal(0));
}

TEST(RunNormalSource, IsStandardNormalInDistribution) {
  // 200 000 draws over runs, streams and counters: mean and variance within 5-sigma bounds of
  // their sampling distributions (sd of the mean 1/sqrt(n); of the variance sqrt(2/n)), and the
  // lag-1 correlation of consecutive counters (words of one block) within 5/sqrt(n).
  constexpr int kN = 200000;
  double sum = 0, sum2 = 0, lag = 0, previous = 0;
  for (int k = 0; k < kN; ++k) {
    const RunNormalSource noise(99, static_cast<std::uint64_t>(k / 1000));
    const double z = noise.standard_normal(0, 100 + static_cast<std::uint64_t>(k % 5), static_cast<std::uint64_t>(k % 1000));
    sum += z;
    sum2 += z * z;
    if (k > 0) lag += z * previous;
    previous = z;
  }
  const double n = kN;
  const double mean = sum / n;
  const double var = sum2 / n - mean * mean;
  EXPECT_LT(std::fabs(mean), 5.0 / std::sqrt(n));
  EXPECT_LT(std::fabs(var - 1.0), 5.0 * std::sqrt(2.0 / n));
  EXPECT_LT(std::fabs(lag / (n - 1)), 5.0 / std::sqrt(n));
}

TEST(RunNormalSource, DrivesTheImuModelReproducibly) {
  // Two IMUs of the same run built from separate source objects give identical samples.
  const touchdown::core::ImuConfig config = touchdown::core::ImuConfig::navigation_grade();
  const RunNormalSource n1(8, 4), n2(8, 4);
  const auto e1 = touchdown::core::sample_imu_errors(config, n1, 4, 100);
  const auto e2 = touchdown::core::sample_imu_errors(config, n2, 4, 100);
  touchdown::core::ImuModel imu1(config, e1, n1, 4, 100, 0.01), imu2(config, e2, n2, 7, 100, 0.01);
  for (int k = 0; k < 50; ++k) {
    const touchdown::core::Vec3 f(0.1 * k, 9.8, -0.3), w(0.01, -0.02, 0.003 * k);
    const auto s1 = imu1.measure(0.01 * k, f, w);
    const auto s2 = imu2.measure(0.01 * k, f, w);
    EXPECT_EQ(s1.f_B_mps2, s2.f_B_mps2);
    EXPECT_EQ(s1.w_IB_B_radps, s2.w_IB_B_radps);
  }
}

TEST(RunNormalSource, ImuWhiteNoiseFromGivenNormalsIsTheNoiseTheImuDraws) {
  // The mission takes the inverse CDFs of all lanes' IMU white noise in one batch (session 21):
  // next_white_uniforms() gives the uniforms of the next sample's two white triads, and
  // measure_mean() with their standard_normal_quantile gives exactly the sample and leaves exactly
  // the state of a measure_mean() that draws them itself: here over 60 steps of 1 to 12 samples
  // (held GM biases updated every 100 samples: the steps straddle updates), bit for bit. With the
  // GM driven every sample the IMU gives no uniforms (its samples draw four triads), and a source
  // that does not give uniforms (HashNormalSource: Box-Muller) gives none either.
  using touchdown::core::ImuConfig;
  using touchdown::core::ImuModel;
  using touchdown::core::ImuSample;
  using touchdown::core::Vec3;
  ImuConfig config = ImuConfig::navigation_grade();
  config.bias_gm_update_s = 1.0;
  touchdown::core::validate_imu_config(config, "test");
  const RunNormalSource noise(2026, 12);
  const auto errors = touchdown::core::sample_imu_errors(config, noise, 12, 100);
  ImuModel drawn(config, errors, noise, 12, 100, 0.01), given(config, errors, noise, 12, 100, 0.01);
  double t = 0.0;
  for (int k = 0; k < 60; ++k) {
    const int n = 1 + (k * 7) % 12;
    const Vec3 f(0.2 * k, 9.8, -0.1), w(0.01 * k, -0.02, 0.003);
    double u[6], z[6];
    ASSERT_TRUE(given.next_white_uniforms(u)) << k;
    touchdown::core::standard_normal_quantiles(u, z, 6);
    const ImuSample a = drawn.measure_mean(t, n, f, w);
    const ImuSample b = given.measure_mean(t, n, f, w, z);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(a.f_B_mps2(i), b.f_B_mps2(i)) << k;
      EXPECT_EQ(a.w_IB_B_radps(i), b.w_IB_B_radps(i)) << k;
    }
    EXPECT_EQ(drawn.gyro_bias_gm_radps(), given.gyro_bias_gm_radps()) << k;
    t += 0.01 * n;
  }
  double u[6];
  ASSERT_TRUE(given.next_white_uniforms(u));
  ImuConfig every_sample = config;
  every_sample.bias_gm_update_s = 0.0;
  touchdown::core::validate_imu_config(every_sample, "test");
  const ImuModel per_sample(every_sample, errors, noise, 12, 100, 0.01);
  EXPECT_FALSE(per_sample.next_white_uniforms(u));
  const touchdown::core::HashNormalSource hash(3);
  const ImuModel hashed(config, errors, hash, 12, 100, 0.01);
  EXPECT_FALSE(hashed.next_white_uniforms(u));
}

}  // namespace
