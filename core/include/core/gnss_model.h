#pragma once
/// GNSS receiver model: position and velocity fixes of Bcm in ECEF with noise, a fixed output rate,
/// latency and dropouts.
///
/// Fix epochs are t = k / rate_hz (k = 0, 1, ...). The receiver is driven with the true state at every
/// simulation step (observe()); the first step at or after an epoch time produces a fix *valid* at that
/// step's time t_v from the truth at t_v, queued for *delivery* at t_v + latency_s (poll()). So the
/// measurement a filter receives at time t describes the vehicle at t - latency.
///
/// Error model per fix (local NED axes N at the true position; position-domain fixes with their
/// covariance, as loosely coupled GNSS/INS integration uses them: Groves, Principles of GNSS,
/// Inertial, and Multisensor Integrated Navigation Systems, 2nd ed., ch. 14):
///   p~_E = p_E + R_EN (e_white + e_gm),   e_white ~ N(0, diag(s_ne^2, s_ne^2, s_d^2))
///   v~_E = v_E + e_v,                      e_v ~ N(0, s_v^2 I)
/// with an optional slowly varying component e_gm, a first-order Gauss-Markov process per NED axis
/// (steady-state sigma gm_sigma_*, correlation time gm_tau_s; exact discretisation over one epoch,
/// started in steady state) standing for the correlated ionosphere/troposphere/ephemeris errors.
/// Each fix carries the receiver's own white-noise covariance (R_p_E_m2, sigma_v_mps), as a receiver
/// reports its accuracy.
///
/// Default figures (1-sigma per axis): horizontal 1.0 m, vertical 2.0 m, velocity 0.05 m/s, 10 Hz,
/// latency 50 ms, no Gauss-Markov part. 1.0 m per horizontal axis is 2.45 m horizontal 95 % (the
/// 95 % radius of a circular normal is 2.4477 sigma), 2.0 m vertical is 3.9 m vertical 95 %: the order
/// of the measured civil GPS SPS performance in the FAA William J. Hughes Technical Center's GPS SPS
/// Performance Analysis Reports (horizontal 95 % about 2-3 m, vertical 95 % about 4-5 m), well inside
/// the GPS SPS Performance Standard's guaranteed global averages (4th ed., Sept. 2008, sec. 3.8:
/// <= 9 m horizontal, <= 15 m vertical 95 %; the 5th ed., April 2020, keeps bounds of that order).
/// See docs/gnc/navigation.md. Velocity: typical receiver
/// data sheets quote 0.05 m/s (e.g. u-blox ZED-F9P, 50 %). Latency: an assumption of the order of
/// receiver output delays (tens of ms).
///
/// Validity: open sky, no multipath, no receiver dynamics stress; no COCOM altitude/speed limits
/// (a booster needs a receiver without them). Noise is independent of the vehicle's speed.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/earth.h"
#include "core/fast_geodesy.h"
#include "core/frames.h"
#include "core/imu_model.h"

namespace touchdown::core {

/// One interval without fixes: fixes valid at t in [start_s, end_s) are not produced.
struct GnssDropout {
  double start_s = 0.0;  ///< [s] first time without fixes
  double end_s = 0.0;    ///< [s] first time with fixes again (> start_s)
};

/// Configuration of a GNSS receiver (all sigmas 1-sigma per axis).
struct GnssConfig {
  double rate_hz = 10.0;                  ///< [Hz] fix rate (> 0)
  double latency_s = 0.05;                ///< [s] delivery delay after the validity time (>= 0)
  double sigma_north_east_m = 1.0;        ///< [m] white position noise, each horizontal axis
  double sigma_down_m = 2.0;              ///< [m] white position noise, vertical
  double sigma_velocity_mps = 0.05;       ///< [m/s] white velocity noise, each axis
  double gm_sigma_north_east_m = 0.0;     ///< [m] Gauss-Markov position error, each horizontal axis
  double gm_sigma_down_m = 0.0;           ///< [m] Gauss-Markov position error, vertical
  double gm_tau_s = 300.0;                ///< [s] correlation time of the Gauss-Markov error (> 0)
  std::vector<GnssDropout> dropouts;      ///< intervals without fixes (from the scenario/campaign)
};

/// Fixes that can wait for delivery at once: latency_s * rate_hz must be < kGnssMaxPendingFixes - 1.
inline constexpr int kGnssMaxPendingFixes = 16;

/// Checks every field of `config`: rate finite and > 0, latency finite, >= 0 and with
/// latency * rate < kGnssMaxPendingFixes - 1, sigmas finite and >= 0, gm_tau_s > 0, every dropout
/// finite with start < end. `where` names the input (e.g. "mission.toml: navigation.gnss"); problems
/// read "<where>.dropouts[2]: start_s = 5 >= end_s = 3: must be < end_s". Throws InputError listing all.
void validate_gnss_config(const GnssConfig& config, const std::string& where);

/// One GNSS fix.
struct GnssFix {
  std::uint64_t epoch = 0;                 ///< epoch index k (epoch time k / rate_hz, at or before t_valid_s)
  double t_valid_s = 0.0;                  ///< [s] time the measurement describes
  double t_delivery_s = 0.0;               ///< [s] time it becomes available (t_valid_s + latency)
  Vec3 p_EBcm_E_m = Vec3::Zero();          ///< [m] measured position of Bcm, ECEF
  Vec3 v_EBcm_E_mps = Vec3::Zero();        ///< [m/s] measured velocity of Bcm relative to E, ECEF axes
  Mat3 R_p_E_m2 = Mat3::Identity();        ///< [m^2] reported white position-noise covariance, ECEF axes
  double sigma_v_mps = 0.0;                ///< [m/s] reported velocity noise per axis
};

/// GNSS receiver of one lane. No allocation after construction. The NormalSource must outlive it.
/// Streams (base s): s+0 position white noise, s+1 velocity noise, s+2 Gauss-Markov driving noise;
/// counter 3 k + axis with k the epoch index (GM: k + 1, index 0 is its initial state), so the noise
/// of epoch k does not depend on dropouts or on the step size.
class GnssReceiver {
 public:
  /// Precondition (TOUCHDOWN_CHECK): config valid (validate_gnss_config).
  GnssReceiver(const GnssConfig& config, const EarthModel& earth, const NormalSource& noise, std::uint64_t lane,
               std::uint64_t stream_base);

  /// Feeds the true position p_EBcm_E_m [m] and velocity v_EBcm_E_mps [m/s] (ECEF) at time t_s [s]
  /// (non-decreasing between calls). If t_s is at or after the next epoch time (within 1e-9 s), a fix
  /// of the latest epoch at or before t_s, valid at t_s, is created (unless t_s is in a dropout) and
  /// queued; the Gauss-Markov error is advanced over the epochs a longer step skipped, with their
  /// own draws. With `keep_every` > 1 only epochs whose index is a multiple of it give a fix (a
  /// receiver set to output at rate_hz / keep_every): a step gives the fix of the latest such epoch
  /// it passed (since the previous call), valid at t_s; the others only advance the Gauss-Markov
  /// error (and count a dropout), their white noise is not drawn, and the fixes given are those of
  /// keep_every = 1 bit for bit (each epoch's draws have their own counters). Preconditions
  /// (TOUCHDOWN_CHECK): queue not full, keep_every >= 1.
  void observe(double t_s, const Vec3& p_EBcm_E_m, const Vec3& v_EBcm_E_mps, std::uint64_t keep_every = 1);

  /// Takes the oldest queued fix whose delivery time is <= t_s (+1e-9 s) into `fix`; false if none.
  bool poll(double t_s, GnssFix& fix);

  /// Epochs passed so far, including the ones lost to dropouts.
  std::uint64_t epochs() const { return k_; }
  /// Epochs lost to dropouts so far.
  std::uint64_t dropped_epochs() const { return dropped_; }
  /// [m] current Gauss-Markov position error, NED axes at the vehicle (zero if disabled).
  const Vec3& gm_error_N_m() const { return gm_error_N_m_; }

 private:
  bool in_dropout(double t_s) const;

  GnssConfig config_;
  EarthModel earth_;
  FastEllipsoid ellipsoid_;  ///< earth_'s shape for the per-epoch NED frame (fast_geodetic)
  const NormalSource* noise_;
  std::uint64_t lane_;
  std::uint64_t stream_base_;
  double gm_phi_;
  Vec3 gm_drive_N_m_;
  Vec3 gm_error_N_m_ = Vec3::Zero();
  std::uint64_t k_ = 0;
  std::uint64_t dropped_ = 0;
  std::array<GnssFix, kGnssMaxPendingFixes> queue_{};
  int head_ = 0;  ///< index of the oldest pending fix
  int size_ = 0;  ///< pending fixes
};

}  // namespace touchdown::core
