#include "core/imu_model.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/error.h"

namespace touchdown::core {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadPerDeg = kPi / 180.0;
constexpr double kSecondsPerHour = 3600.0;
constexpr double kSqrtSecondsPerHour = 60.0;  // sqrt(3600 s)
/// Standard gravity, used only to convert micro-g figures (CGPM 1901; ISO 80000-3).
constexpr double kG0_mps2 = 9.80665;

constexpr double deg_per_h(double x) { return x * kRadPerDeg / kSecondsPerHour; }        // -> rad/s
constexpr double deg_per_sqrt_h(double x) { return x * kRadPerDeg / kSqrtSecondsPerHour; }  // -> rad/sqrt(s)
constexpr double mps_per_sqrt_h(double x) { return x / kSqrtSecondsPerHour; }               // -> m/s/sqrt(s)
constexpr double micro_g(double x) { return x * 1e-6 * kG0_mps2; }                          // -> m/s^2

/// SplitMix64 finaliser (Steele, Lea & Flood 2014; constants from Vigna's splitmix64.c).
constexpr std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Largest off-diagonal / scale-factor sigma the small-error model is used for.
constexpr double kMaxSmallErrorSigma = 0.1;

void check_sigma(IssueList& issues, const std::string& key, double value) {
  if (!std::isfinite(value) || value < 0.0) {
    std::ostringstream out;
    out << key << " = " << value << ": must be finite and >= 0";
    issues.add(out.str());
  }
}
void check_tau(IssueList& issues, const std::string& key, double value) {
  if (!std::isfinite(value) || value <= 0.0) {
    std::ostringstream out;
    out << key << " = " << value << ": must be finite and > 0";
    issues.add(out.str());
  }
}
void check_small(IssueList& issues, const std::string& key, double value) {
  check_sigma(issues, key, value);
  if (std::isfinite(value) && value >= kMaxSmallErrorSigma) {
    std::ostringstream out;
    out << key << " = " << value << ": must be < " << kMaxSmallErrorSigma << " (small-error model)";
    issues.add(out.str());
  }
}

}  // namespace

double HashNormalSource::standard_normal(std::uint64_t lane, std::uint64_t stream, std::uint64_t counter) const {
  // Chain the words through the mixer so that every input bit affects both outputs.
  std::uint64_t h = mix64(seed_ + 0x9e3779b97f4a7c15ULL);
  h = mix64(h ^ lane);
  h = mix64(h ^ (stream * 0x9e3779b97f4a7c15ULL));
  const std::uint64_t a = mix64(h ^ counter);
  const std::uint64_t b = mix64(a + 0x9e3779b97f4a7c15ULL);
  // u1 in (0, 1] so log(u1) is finite; u2 in [0, 1).
  const double u1 = (static_cast<double>(a >> 11) + 1.0) * 0x1.0p-53;
  const double u2 = static_cast<double>(b >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

ImuConfig ImuConfig::navigation_grade() {
  ImuConfig c;
  // Honeywell HG9900 brochure (N61-1638-000-000): gyro bias 0.0035 deg/h, ARW 0.002 deg/sqrt(h),
  // gyro scale factor 5 ppm, accel bias 25 micro-g, accel scale factor 100 ppm (1 sigma).
  c.gyro.bias_turn_on_sigma_radps = deg_per_h(0.0035);
  c.gyro.bias_gm_sigma_radps = 0.5 * deg_per_h(0.0035);  // assumption: in-run half the turn-on
  c.gyro.bias_gm_tau_s = 3600.0;                          // assumption (not in the brochure)
  c.gyro.arw_radpsqrts = deg_per_sqrt_h(0.002);
  c.gyro.scale_factor_sigma = 5e-6;
  c.gyro.misalignment_sigma_rad = 10e-6;  // assumption, order of Groves sec. 4.4 for nav grade
  c.accel.bias_turn_on_sigma_mps2 = micro_g(25.0);
  c.accel.bias_gm_sigma_mps2 = 0.5 * micro_g(25.0);
  c.accel.bias_gm_tau_s = 3600.0;
  c.accel.vrw_mpspsqrts = mps_per_sqrt_h(0.03);  // assumption (not in the brochure), Groves sec. 4.4
  c.accel.scale_factor_sigma = 100e-6;
  c.accel.misalignment_sigma_rad = 10e-6;
  c.bias_gm_update_s = 1.0;
  return c;
}

ImuConfig ImuConfig::tactical_grade() {
  ImuConfig c;
  // Order of the Northrop Grumman LN-200 data sheet figures (fibre-optic gyro tactical IMU).
  c.gyro.bias_turn_on_sigma_radps = deg_per_h(1.0);
  c.gyro.bias_gm_sigma_radps = 0.5 * deg_per_h(1.0);
  c.gyro.bias_gm_tau_s = 600.0;
  c.gyro.arw_radpsqrts = deg_per_sqrt_h(0.07);
  c.gyro.scale_factor_sigma = 100e-6;
  c.gyro.misalignment_sigma_rad = 100e-6;
  c.accel.bias_turn_on_sigma_mps2 = micro_g(300.0);
  c.accel.bias_gm_sigma_mps2 = 0.5 * micro_g(300.0);
  c.accel.bias_gm_tau_s = 600.0;
  c.accel.vrw_mpspsqrts = mps_per_sqrt_h(0.05);
  c.accel.scale_factor_sigma = 300e-6;
  c.accel.misalignment_sigma_rad = 100e-6;
  c.bias_gm_update_s = 1.0;
  return c;
}

double ImuConfig::gyro_bias_sigma_radps() const { return std::hypot(gyro.bias_turn_on_sigma_radps, gyro.bias_gm_sigma_radps); }
double ImuConfig::accel_bias_sigma_mps2() const {
  return std::hypot(accel.bias_turn_on_sigma_mps2, accel.bias_gm_sigma_mps2);
}

void validate_imu_config(const ImuConfig& config, const std::string& where) {
  IssueList issues(where + ": invalid IMU configuration");
  const std::string g = where + ".gyro.", a = where + ".accel.";
  check_sigma(issues, g + "bias_turn_on_sigma_radps", config.gyro.bias_turn_on_sigma_radps);
  check_sigma(issues, g + "bias_gm_sigma_radps", config.gyro.bias_gm_sigma_radps);
  check_tau(issues, g + "bias_gm_tau_s", config.gyro.bias_gm_tau_s);
  check_sigma(issues, g + "arw_radpsqrts", config.gyro.arw_radpsqrts);
  check_small(issues, g + "scale_factor_sigma", config.gyro.scale_factor_sigma);
  check_small(issues, g + "misalignment_sigma_rad", config.gyro.misalignment_sigma_rad);
  check_sigma(issues, a + "bias_turn_on_sigma_mps2", config.accel.bias_turn_on_sigma_mps2);
  check_sigma(issues, a + "bias_gm_sigma_mps2", config.accel.bias_gm_sigma_mps2);
  check_tau(issues, a + "bias_gm_tau_s", config.accel.bias_gm_tau_s);
  check_sigma(issues, a + "vrw_mpspsqrts", config.accel.vrw_mpspsqrts);
  check_small(issues, a + "scale_factor_sigma", config.accel.scale_factor_sigma);
  check_small(issues, a + "misalignment_sigma_rad", config.accel.misalignment_sigma_rad);
  check_sigma(issues, where + ".bias_gm_update_s", config.bias_gm_update_s);
  const double tau_min = std::min(config.gyro.bias_gm_tau_s, config.accel.bias_gm_tau_s);
  if (std::isfinite(config.bias_gm_update_s) && std::isfinite(tau_min) && tau_min > 0.0 &&
      config.bias_gm_update_s > 0.1 * tau_min) {
    std::ostringstream out;
    out << where << ".bias_gm_update_s = " << config.bias_gm_update_s
        << ": must be at most a tenth of the shorter GM correlation time (" << tau_min << " s)";
    issues.add(out.str());
  }
  issues.throw_if_any();
}

ImuErrors sample_imu_errors(const ImuConfig& config, const NormalSource& noise, std::uint64_t lane,
                            std::uint64_t stream_base) {
  // Counters 0..23 of stream s+4 in one call: gyro bias 0-2, gyro M 3-11, accel bias 12-14, accel M 15-23.
  double n[24];
  noise.standard_normals(lane, stream_base + 4, 0, 24, n);
  ImuErrors e;
  auto fill_m = [&](Mat3& m, int counter0, double sf_sigma, double mis_sigma) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) m(i, j) = (i == j ? sf_sigma : mis_sigma) * n[counter0 + 3 * i + j];
    }
  };
  for (int i = 0; i < 3; ++i) {
    e.gyro_bias_turn_on_radps(i) = config.gyro.bias_turn_on_sigma_radps * n[i];
    e.accel_bias_turn_on_mps2(i) = config.accel.bias_turn_on_sigma_mps2 * n[12 + i];
  }
  fill_m(e.gyro_scale_misalignment, 3, config.gyro.scale_factor_sigma, config.gyro.misalignment_sigma_rad);
  fill_m(e.accel_scale_misalignment, 15, config.accel.scale_factor_sigma, config.accel.misalignment_sigma_rad);
  return e;
}

ImuModel::ImuModel(const ImuConfig& config, const ImuErrors& errors, const NormalSource& noise, std::uint64_t lane,
                   std::uint64_t stream_base, double dt_s)
    : errors_(errors), noise_(&noise), lane_(lane), stream_base_(stream_base), dt_s_(dt_s) {
  TOUCHDOWN_CHECK(std::isfinite(dt_s) && dt_s > 0.0, dt_s);
  TOUCHDOWN_CHECK(config.gyro.bias_gm_tau_s > 0.0 && config.accel.bias_gm_tau_s > 0.0, config.gyro.bias_gm_tau_s,
                  config.accel.bias_gm_tau_s);
  gyro_gm_sigma_radps_ = config.gyro.bias_gm_sigma_radps;
  accel_gm_sigma_mps2_ = config.accel.bias_gm_sigma_mps2;
  gyro_tau_s_ = config.gyro.bias_gm_tau_s;
  accel_tau_s_ = config.accel.bias_gm_tau_s;
  gyro_phi_ = std::exp(-dt_s / config.gyro.bias_gm_tau_s);
  accel_phi_ = std::exp(-dt_s / config.accel.bias_gm_tau_s);
  gyro_gm_drive_radps_ = config.gyro.bias_gm_sigma_radps * std::sqrt(1.0 - gyro_phi_ * gyro_phi_);
  accel_gm_drive_mps2_ = config.accel.bias_gm_sigma_mps2 * std::sqrt(1.0 - accel_phi_ * accel_phi_);
  if (config.bias_gm_update_s > 0.0) {
    gm_every_ = static_cast<std::uint64_t>(std::max(1.0, std::round(config.bias_gm_update_s / dt_s)));
    const double hold_s = static_cast<double>(gm_every_) * dt_s;
    gyro_phi_hold_ = std::exp(-hold_s / config.gyro.bias_gm_tau_s);
    accel_phi_hold_ = std::exp(-hold_s / config.accel.bias_gm_tau_s);
    gyro_drive_hold_ = config.gyro.bias_gm_sigma_radps * std::sqrt(1.0 - gyro_phi_hold_ * gyro_phi_hold_);
    accel_drive_hold_ = config.accel.bias_gm_sigma_mps2 * std::sqrt(1.0 - accel_phi_hold_ * accel_phi_hold_);
  }
  const double inv_sqrt_dt = 1.0 / std::sqrt(dt_s);
  gyro_white_radps_ = config.gyro.arw_radpsqrts * inv_sqrt_dt;
  accel_white_mps2_ = config.accel.vrw_mpspsqrts * inv_sqrt_dt;
  // Steady-state start (draw index 0 of the GM streams).
  double n_g[3], n_a[3];
  noise_->standard_normals(lane_, stream_base_ + 2, 0, 3, n_g);
  noise_->standard_normals(lane_, stream_base_ + 3, 0, 3, n_a);
  for (int i = 0; i < 3; ++i) {
    gyro_bias_gm_radps_(i) = config.gyro.bias_gm_sigma_radps * n_g[i];
    accel_bias_gm_mps2_(i) = config.accel.bias_gm_sigma_mps2 * n_a[i];
  }
}

void ImuModel::advance_held_gm(std::uint64_t sample) {
  const std::uint64_t due = sample / gm_every_;
  while (gm_updates_ < due) {
    ++gm_updates_;
    const std::uint64_t c = 3 * gm_updates_;  // GM draw index 0 is the initial state
    const std::uint64_t streams[2] = {stream_base_ + 2, stream_base_ + 3};
    const std::uint64_t counters[2] = {c, c};
    double n6[6];
    noise_->standard_normal_triads(lane_, 2, streams, counters, n6);
    for (int i = 0; i < 3; ++i) {
      gyro_bias_gm_radps_(i) = gyro_phi_hold_ * gyro_bias_gm_radps_(i) + gyro_drive_hold_ * n6[i];
      accel_bias_gm_mps2_(i) = accel_phi_hold_ * accel_bias_gm_mps2_(i) + accel_drive_hold_ * n6[3 + i];
    }
  }
}

bool ImuModel::next_white_uniforms(double* u6) const {
  if (gm_every_ <= 1) return false;  // GM driven every sample: four triads per sample, drawn by measure()
  const std::uint64_t c_white = 3 * k_;
  const std::uint64_t streams[2] = {stream_base_ + 0, stream_base_ + 1};
  const std::uint64_t counters[2] = {c_white, c_white};
  return noise_->uniform_triads(lane_, 2, streams, counters, u6);
}

void ImuModel::add_white(ImuSample& s, int n_samples, const double* white6) const {
  double n6[6];
  if (white6 != nullptr) {
    for (int i = 0; i < 6; ++i) n6[i] = white6[i];
  } else {
    const std::uint64_t c_white = 3 * k_;
    const std::uint64_t streams[2] = {stream_base_ + 0, stream_base_ + 1};
    const std::uint64_t counters[2] = {c_white, c_white};
    noise_->standard_normal_triads(lane_, 2, streams, counters, n6);
  }
  const double white_scale = n_samples == 1 ? 1.0 : 1.0 / std::sqrt(static_cast<double>(n_samples));
  for (int i = 0; i < 3; ++i) {
    s.w_IB_B_radps(i) += white_scale * gyro_white_radps_ * n6[i];
    s.f_B_mps2(i) += white_scale * accel_white_mps2_ * n6[3 + i];
  }
}

ImuSample ImuModel::measure(double t_s, const Vec3& f_B_mps2, const Vec3& w_IB_B_radps) {
  return measure_impl(t_s, f_B_mps2, w_IB_B_radps, nullptr);
}

ImuSample ImuModel::measure_impl(double t_s, const Vec3& f_B_mps2, const Vec3& w_IB_B_radps, const double* white6) {
  ImuSample s;
  s.t_s = t_s;
  s.f_B_mps2 = f_B_mps2 + errors_.accel_scale_misalignment * f_B_mps2 + errors_.accel_bias_turn_on_mps2 +
               accel_bias_gm_mps2_;
  s.w_IB_B_radps = w_IB_B_radps + errors_.gyro_scale_misalignment * w_IB_B_radps + errors_.gyro_bias_turn_on_radps +
                   gyro_bias_gm_radps_;
  if (gm_every_ > 1) {  // held GM biases: white noise only, then the update due at the next sample
    add_white(s, 1, white6);
    ++k_;
    advance_held_gm(k_);
    return s;
  }
  const std::uint64_t c_white = 3 * k_;
  const std::uint64_t c_gm = 3 * (k_ + 1);  // GM draw index 0 is the initial state
  // One triad per stream, all four in one call: gyro white, accel white, gyro GM, accel GM.
  const std::uint64_t streams[4] = {stream_base_ + 0, stream_base_ + 1, stream_base_ + 2, stream_base_ + 3};
  const std::uint64_t counters[4] = {c_white, c_white, c_gm, c_gm};
  double n12[12];
  noise_->standard_normal_triads(lane_, 4, streams, counters, n12);
  const double* n_wg = n12;
  const double* n_wa = n12 + 3;
  const double* n_gg = n12 + 6;
  const double* n_ga = n12 + 9;
  for (int i = 0; i < 3; ++i) {
    s.w_IB_B_radps(i) += gyro_white_radps_ * n_wg[i];
    s.f_B_mps2(i) += accel_white_mps2_ * n_wa[i];
    gyro_bias_gm_radps_(i) = gyro_phi_ * gyro_bias_gm_radps_(i) + gyro_gm_drive_radps_ * n_gg[i];
    accel_bias_gm_mps2_(i) = accel_phi_ * accel_bias_gm_mps2_(i) + accel_gm_drive_mps2_ * n_ga[i];
  }
  ++k_;
  return s;
}

ImuSample ImuModel::measure_mean(double t_s, int n_samples, const Vec3& f_B_mps2, const Vec3& w_mean_IB_B_radps) {
  return measure_mean(t_s, n_samples, f_B_mps2, w_mean_IB_B_radps, nullptr);
}

ImuSample ImuModel::measure_mean(double t_s, int n_samples, const Vec3& f_B_mps2, const Vec3& w_mean_IB_B_radps,
                                 const double* white6) {
  TOUCHDOWN_CHECK(n_samples >= 1, n_samples);
  TOUCHDOWN_CHECK(white6 == nullptr || gm_every_ > 1, gm_every_);  // given normals: held GM biases only
  if (n_samples == 1) return measure_impl(t_s, f_B_mps2, w_mean_IB_B_radps, white6);
  const double n = static_cast<double>(n_samples);
  if (gm_every_ > 1) {
    // Held GM biases: each held value weighted by its samples in [k, k + n), the updates applied
    // where they fall (after the loop the bias is the next sample's).
    Vec3 sum_g = Vec3::Zero(), sum_a = Vec3::Zero();
    const std::uint64_t end = k_ + static_cast<std::uint64_t>(n_samples);
    for (std::uint64_t j = k_; j < end;) {
      const std::uint64_t seg_end = std::min(end, (j / gm_every_ + 1) * gm_every_);
      const double count = static_cast<double>(seg_end - j);
      sum_g += count * gyro_bias_gm_radps_;
      sum_a += count * accel_bias_gm_mps2_;
      j = seg_end;
      advance_held_gm(j);
    }
    ImuSample s;
    s.t_s = t_s;
    s.f_B_mps2 = f_B_mps2 + errors_.accel_scale_misalignment * f_B_mps2 + errors_.accel_bias_turn_on_mps2 + sum_a / n;
    s.w_IB_B_radps = w_mean_IB_B_radps + errors_.gyro_scale_misalignment * w_mean_IB_B_radps +
                     errors_.gyro_bias_turn_on_radps + sum_g / n;
    add_white(s, n_samples, white6);
    k_ = end;
    return s;
  }
  // Mean of phi^j over j = 0 .. n-1 (the GM bias each sample applies, without the driving noise
  // inside the interval) and the exact n-interval transition; kept for the last n (a window's
  // steps all use the same n).
  if (n_samples != mean_n_) {
    auto gm = [&](double phi, double tau_s, double sigma, double& mean_factor, double& phi_n, double& drive) {
      phi_n = std::exp(-n * dt_s_ / tau_s);
      mean_factor = phi < 1.0 ? (1.0 - phi_n) / (n * (1.0 - phi)) : 1.0;
      drive = sigma * std::sqrt(std::max(0.0, 1.0 - phi_n * phi_n));
    };
    gm(gyro_phi_, gyro_tau_s_, gyro_gm_sigma_radps_, mean_gyro_[0], mean_gyro_[1], mean_gyro_[2]);
    gm(accel_phi_, accel_tau_s_, accel_gm_sigma_mps2_, mean_accel_[0], mean_accel_[1], mean_accel_[2]);
    mean_n_ = n_samples;
  }
  const double g_mean = mean_gyro_[0], g_phi_n = mean_gyro_[1], g_drive = mean_gyro_[2];
  const double a_mean = mean_accel_[0], a_phi_n = mean_accel_[1], a_drive = mean_accel_[2];
  ImuSample s;
  s.t_s = t_s;
  s.f_B_mps2 = f_B_mps2 + errors_.accel_scale_misalignment * f_B_mps2 + errors_.accel_bias_turn_on_mps2 +
               a_mean * accel_bias_gm_mps2_;
  s.w_IB_B_radps = w_mean_IB_B_radps + errors_.gyro_scale_misalignment * w_mean_IB_B_radps +
                   errors_.gyro_bias_turn_on_radps + g_mean * gyro_bias_gm_radps_;
  const std::uint64_t c_white = 3 * k_;
  const std::uint64_t c_gm = 3 * (k_ + 1);
  const std::uint64_t streams[4] = {stream_base_ + 0, stream_base_ + 1, stream_base_ + 2, stream_base_ + 3};
  const std::uint64_t counters[4] = {c_white, c_white, c_gm, c_gm};
  double n12[12];
  noise_->standard_normal_triads(lane_, 4, streams, counters, n12);
  const double white_scale = 1.0 / std::sqrt(n);
  for (int i = 0; i < 3; ++i) {
    s.w_IB_B_radps(i) += white_scale * gyro_white_radps_ * n12[i];
    s.f_B_mps2(i) += white_scale * accel_white_mps2_ * n12[3 + i];
    gyro_bias_gm_radps_(i) = g_phi_n * gyro_bias_gm_radps_(i) + g_drive * n12[6 + i];
    accel_bias_gm_mps2_(i) = a_phi_n * accel_bias_gm_mps2_(i) + a_drive * n12[9 + i];
  }
  k_ += static_cast<std::uint64_t>(n_samples);
  return s;
}

}  // namespace touchdown::core
