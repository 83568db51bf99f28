#include "core/gnss_model.h"

#include <cmath>
#include <sstream>

#include "common/error.h"

namespace touchdown::core {
namespace {

/// Time tolerance [s] for epoch and delivery comparisons: far below any step (>= 1e-4 s) and far
/// above the rounding of t accumulated over a flight (1e-12 s per step, 1e5 steps).
constexpr double kTimeTol_s = 1e-9;

void check_nonnegative(IssueList& issues, const std::string& key, double value) {
  if (!std::isfinite(value) || value < 0.0) {
    std::ostringstream out;
    out << key << " = " << value << ": must be finite and >= 0";
    issues.add(out.str());
  }
}
void check_positive(IssueList& issues, const std::string& key, double value) {
  if (!std::isfinite(value) || value <= 0.0) {
    std::ostringstream out;
    out << key << " = " << value << ": must be finite and > 0";
    issues.add(out.str());
  }
}

}  // namespace

void validate_gnss_config(const GnssConfig& c, const std::string& where) {
  IssueList issues(where + ": invalid GNSS configuration");
  check_positive(issues, where + ".rate_hz", c.rate_hz);
  check_nonnegative(issues, where + ".latency_s", c.latency_s);
  if (std::isfinite(c.rate_hz) && c.rate_hz > 0.0 && std::isfinite(c.latency_s) && c.latency_s >= 0.0 &&
      c.latency_s * c.rate_hz >= kGnssMaxPendingFixes - 1) {
    std::ostringstream out;
    out << where << ".latency_s = " << c.latency_s << ": latency_s * rate_hz = " << c.latency_s * c.rate_hz
        << " must be < " << kGnssMaxPendingFixes - 1 << " (fixes pending delivery)";
    issues.add(out.str());
  }
  check_nonnegative(issues, where + ".sigma_north_east_m", c.sigma_north_east_m);
  check_nonnegative(issues, where + ".sigma_down_m", c.sigma_down_m);
  check_nonnegative(issues, where + ".sigma_velocity_mps", c.sigma_velocity_mps);
  check_nonnegative(issues, where + ".gm_sigma_north_east_m", c.gm_sigma_north_east_m);
  check_nonnegative(issues, where + ".gm_sigma_down_m", c.gm_sigma_down_m);
  check_positive(issues, where + ".gm_tau_s", c.gm_tau_s);
  for (std::size_t i = 0; i < c.dropouts.size(); ++i) {
    const GnssDropout& d = c.dropouts[i];
    const std::string key = where + ".dropouts[" + std::to_string(i) + "]";
    if (!std::isfinite(d.start_s) || !std::isfinite(d.end_s)) {
      std::ostringstream out;
      out << key << ": start_s = " << d.start_s << ", end_s = " << d.end_s << ": must be finite";
      issues.add(out.str());
    } else if (!(d.start_s < d.end_s)) {
      std::ostringstream out;
      out << key << ": start_s = " << d.start_s << " >= end_s = " << d.end_s << ": must be < end_s";
      issues.add(out.str());
    }
  }
  issues.throw_if_any();
}

GnssReceiver::GnssReceiver(const GnssConfig& config, const EarthModel& earth, const NormalSource& noise,
                           std::uint64_t lane, std::uint64_t stream_base)
    : config_(config),
      earth_(earth),
      ellipsoid_(fast_ellipsoid(earth)),
      noise_(&noise),
      lane_(lane),
      stream_base_(stream_base) {
  TOUCHDOWN_CHECK(config.rate_hz > 0.0 && config.latency_s >= 0.0 && config.gm_tau_s > 0.0, config.rate_hz,
                  config.latency_s, config.gm_tau_s);
  TOUCHDOWN_CHECK(config.latency_s * config.rate_hz < kGnssMaxPendingFixes - 1, config.latency_s, config.rate_hz);
  // Exact discretisation of the Gauss-Markov error over one epoch (Maybeck vol. 1, ch. 4).
  gm_phi_ = std::exp(-1.0 / (config.rate_hz * config.gm_tau_s));
  const double drive = std::sqrt(1.0 - gm_phi_ * gm_phi_);
  const Vec3 gm_sigma_N_m(config.gm_sigma_north_east_m, config.gm_sigma_north_east_m, config.gm_sigma_down_m);
  gm_drive_N_m_ = drive * gm_sigma_N_m;
  double n_gm[3];
  noise_->standard_normals(lane_, stream_base_ + 2, 0, 3, n_gm);
  for (int i = 0; i < 3; ++i) gm_error_N_m_(i) = gm_sigma_N_m(i) * n_gm[i];
}

bool GnssReceiver::in_dropout(double t_s) const {
  for (const GnssDropout& d : config_.dropouts) {
    if (t_s >= d.start_s && t_s < d.end_s) return true;
  }
  return false;
}

void GnssReceiver::observe(double t_s, const Vec3& p_EBcm_E_m, const Vec3& v_EBcm_E_mps, std::uint64_t keep_every) {
  TOUCHDOWN_CHECK(keep_every >= 1, keep_every);
  const double t_epoch_s = static_cast<double>(k_) / config_.rate_hz;
  if (t_s < t_epoch_s - kTimeTol_s) return;
  // The latest epoch at or before t_s: a step longer than the epoch interval skips the epochs in
  // between (a receiver at rate_hz produced them, the simulation does not sample them). Each fix
  // keeps its epoch's noise counters, so the fix of an epoch is the same at any step. With steps
  // no longer than 1 / rate_hz this is always k_ itself.
  const std::uint64_t k_latest = static_cast<std::uint64_t>(std::floor((t_s + kTimeTol_s) * config_.rate_hz));
  // With keep_every > 1 the fix is the latest output epoch (a multiple of keep_every) among the
  // epochs this step passes, k_ .. k_latest: a step longer than the output interval's remainder
  // (the drone ship's ascent at 0.4 s against fixes at 1 Hz) would otherwise skip it. (Until
  // session 20 only k_latest itself could give a fix: 0.4 s steps took one fix in 2 s.)
  const std::uint64_t k_fix = k_latest / keep_every * keep_every;
  const bool deliver = k_fix >= k_;
  const bool gm_on = gm_drive_N_m_.x() != 0.0 || gm_drive_N_m_.y() != 0.0 || gm_drive_N_m_.z() != 0.0;
  Vec3 gm_N_m = gm_error_N_m_;  // the Gauss-Markov error at the fix's epoch, before its step
  for (; k_ < k_latest; ++k_) {  // the skipped epochs' Gauss-Markov steps, with their own draws
    if (!gm_on) continue;
    if (k_ == k_fix) gm_N_m = gm_error_N_m_;
    double n_gm[3];
    noise_->standard_normals(lane_, stream_base_ + 2, 3 * (k_ + 1), 3, n_gm);
    for (int i = 0; i < 3; ++i) gm_error_N_m_(i) = gm_phi_ * gm_error_N_m_(i) + gm_drive_N_m_(i) * n_gm[i];
  }
  const std::uint64_t k = k_++;
  // The latest epoch's three triads in one call (the values of standard_normals() at these
  // counters): GM driving noise, then the white position and velocity noise (unused in a
  // dropout). Without a GM part (sigma 0, the default) its error stays exactly 0 and its triad is
  // not drawn (the white triads keep their streams and counters, so the values are the same either
  // way). A fix of an earlier epoch draws that epoch's white triads.
  if (!deliver || k_fix != k) {  // no fix at the latest epoch: its Gauss-Markov step only
    if (gm_on) {
      double n_gm[3];
      noise_->standard_normals(lane_, stream_base_ + 2, 3 * (k + 1), 3, n_gm);
      for (int i = 0; i < 3; ++i) gm_error_N_m_(i) = gm_phi_ * gm_error_N_m_(i) + gm_drive_N_m_(i) * n_gm[i];
    }
    if (!deliver) {
      if (in_dropout(t_s)) ++dropped_;
      return;
    }
  }
  const std::uint64_t streams[3] = {stream_base_ + 2, stream_base_ + 0, stream_base_ + 1};
  const std::uint64_t counters[3] = {3 * (k + 1), 3 * k_fix, 3 * k_fix};
  double n9[9] = {};
  if (k_fix != k) {
    noise_->standard_normal_triads(lane_, 2, streams + 1, counters + 1, n9 + 3);
  } else {
    gm_N_m = gm_error_N_m_;
    if (gm_on) noise_->standard_normal_triads(lane_, 3, streams, counters, n9);
    else noise_->standard_normal_triads(lane_, 2, streams + 1, counters + 1, n9 + 3);
  }
  const double* n_gm = n9;
  const double* n_p = n9 + 3;
  const double* n_v = n9 + 6;
  // The slowly varying error evolves at every epoch, also in a dropout.
  if (gm_on && k_fix == k)
    for (int i = 0; i < 3; ++i) gm_error_N_m_(i) = gm_phi_ * gm_error_N_m_(i) + gm_drive_N_m_(i) * n_gm[i];
  if (in_dropout(t_s)) {
    ++dropped_;
    return;
  }
  TOUCHDOWN_CHECK(size_ < kGnssMaxPendingFixes, size_, t_s);
  // NED at the fix (geodetic latitude; geocentric on a sphere, as R_EN): Bowring's closed form,
  // within 1e-9 rad of geodetic_from_ecef (core/fast_geodesy.h).
  double sl, cl, so, co, alt_m;
  fast_geodetic(ellipsoid_, p_EBcm_E_m.x(), p_EBcm_E_m.y(), p_EBcm_E_m.z(), sl, cl, so, co, alt_m);
  Mat3 R_EN_at_fix;
  R_EN_at_fix << -sl * co, -so, -cl * co,  //
      -sl * so, co, -cl * so,              //
      cl, 0.0, -sl;
  const Vec3 sigma_N_m(config_.sigma_north_east_m, config_.sigma_north_east_m, config_.sigma_down_m);
  Vec3 e_white_N_m, e_v_E_mps;
  for (int i = 0; i < 3; ++i) {
    e_white_N_m(i) = sigma_N_m(i) * n_p[i];
    e_v_E_mps(i) = config_.sigma_velocity_mps * n_v[i];
  }
  GnssFix& fix = queue_[static_cast<std::size_t>((head_ + size_) % kGnssMaxPendingFixes)];
  ++size_;
  fix.epoch = k_fix;
  fix.t_valid_s = t_s;
  fix.t_delivery_s = t_s + config_.latency_s;
  fix.p_EBcm_E_m = p_EBcm_E_m + R_EN_at_fix * (e_white_N_m + gm_N_m);
  fix.v_EBcm_E_mps = v_EBcm_E_mps + e_v_E_mps;
  fix.R_p_E_m2 = R_EN_at_fix * sigma_N_m.cwiseAbs2().asDiagonal() * R_EN_at_fix.transpose();
  fix.sigma_v_mps = config_.sigma_velocity_mps;
}

bool GnssReceiver::poll(double t_s, GnssFix& fix) {
  if (size_ == 0) return false;
  const GnssFix& oldest = queue_[static_cast<std::size_t>(head_)];
  if (oldest.t_delivery_s > t_s + kTimeTol_s) return false;
  fix = oldest;
  head_ = (head_ + 1) % kGnssMaxPendingFixes;
  --size_;
  return true;
}

}  // namespace touchdown::core
