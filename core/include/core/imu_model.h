#pragma once
/// Strapdown IMU error model: accelerometer triad measuring specific force and gyro triad measuring
/// the inertial angular rate, both in body axes B, sampled at the simulation rate.
///
/// Measurement equations (Groves, Principles of GNSS, Inertial, and Multisensor Integrated
/// Navigation Systems, 2nd ed., 2013, sec. 4.4 (IMU error characteristics and error model), without
/// the g-dependent and quantisation terms):
///   f~_B = b_a + (I + M_a) f_B + w_a,      f_B = a_I - g (specific force of Bcm, body axes)
///   w~_B = b_g + (I + M_g) w_IB_B + w_g
/// - b = b_turn_on + b_gm: a turn-on bias (constant over a run, drawn once) plus an in-run bias that is a
///   first-order Gauss-Markov process per axis, db/dt = -b/tau + white noise, steady-state sigma
///   sigma_gm (Maybeck, Stochastic Models, Estimation and Control, vol. 1, 1979, ch. 4).
///   It is discretised exactly: b_{k+1} = phi b_k + sigma_gm sqrt(1 - phi^2) n_k, phi = exp(-dt/tau),
///   and started in steady state, b_0 = sigma_gm n (so its variance is sigma_gm^2 at every sample).
/// - M: scale-factor errors on the diagonal, misalignment (non-orthogonality, small angles) off the
///   diagonal (Groves sec. 4.4). Constant over a run.
/// - w: white noise. The output is a *rate* sample (m/s^2, rad/s): the mean over one sample interval
///   dt of a white-noise process with density N (the velocity / angle random walk coefficient, in
///   m/s/sqrt(s) and rad/sqrt(s)), i.e. a zero-mean normal with sigma = N / sqrt(dt) (Groves sec. 4.4).
///   Multiplying a sample by dt gives the velocity / angle increment with sigma N sqrt(dt).
///
/// Timing: sample k is taken at t_k from the *instantaneous* true specific force and rate the caller
/// passes (the simulator holds its actuator commands, so body-axis specific force and rate are nearly
/// constant over one step); a navigation filter treats it as constant over [t_k, t_k + dt).
/// The IMU is assumed at the centre of mass (no lever arm, no size effect, no vibration/coning).
///
/// Noise is a plug-in (NormalSource) that returns standard normals from (lane, stream, counter), so a
/// campaign can supply its counter-based Philox generator and results do not depend on the thread
/// schedule (STYLE.md sec. 4). Streams used by an ImuModel with base stream s:
///   s+0 gyro white noise, s+1 accel white noise, s+2 gyro GM driving noise, s+3 accel GM driving
///   noise; sample_imu_errors uses stream s+4. Counter = 3 k + axis (k = draw index). The model asks
///   for each triad with one NormalSource::standard_normals() call (the values are those of
///   standard_normal() at the same counters).
///
/// Validity: linear error model; errors small (|M| << 1); no g-sensitivity, quantisation,
/// saturation, temperature or vibration effects. Good for navigation- and tactical-grade units within
/// their measurement range (a booster: a few g, a few tens of deg/s).
#include <cstdint>
#include <string>

#include "core/frames.h"

namespace touchdown::core {

/// Source of standard normal variates indexed by (lane, stream, counter): the same triple always
/// gives the same value. Implementations must be thread-safe for concurrent const calls.
class NormalSource {
 public:
  virtual ~NormalSource() = default;
  /// A standard normal N(0, 1) variate for run/lane `lane`, random stream `stream`, draw `counter`.
  virtual double standard_normal(std::uint64_t lane, std::uint64_t stream, std::uint64_t counter) const = 0;
  /// Draws counter0 .. counter0 + n - 1 of (lane, stream) into out[0 .. n-1]: exactly the values of
  /// standard_normal() for those counters (the default calls it n times). Sources override it to
  /// amortise work shared by consecutive counters (one virtual call per triad for the sensor models).
  virtual void standard_normals(std::uint64_t lane, std::uint64_t stream, std::uint64_t counter0, int n,
                                double* out) const {
    for (int i = 0; i < n; ++i) out[i] = standard_normal(lane, stream, counter0 + static_cast<std::uint64_t>(i));
  }
  /// Several triads in one call: triad j is counters counter0[j] .. counter0[j] + 2 of stream
  /// streams[j], written to out[3 j .. 3 j + 2]; exactly the values of standard_normals() (the
  /// default calls it per triad). The IMU asks for its four triads of a sample at once, so that a
  /// source can compute their blocks and inverse CDFs together.
  virtual void standard_normal_triads(std::uint64_t lane, int n_triads, const std::uint64_t* streams,
                                      const std::uint64_t* counter0, double* out) const {
    for (int j = 0; j < n_triads; ++j) standard_normals(lane, streams[j], counter0[j], 3, out + 3 * j);
  }
  /// For sources whose normals are standard_normal_quantile(u) of a uniform u (core/normal_quantile.h):
  /// writes the uniforms behind standard_normal_triads() with the same arguments to u[0 .. 3
  /// n_triads - 1] and returns true, so that a caller can take the inverse CDFs of many lanes' draws
  /// in one vectorised batch (the same values). The default returns false (the caller then draws).
  virtual bool uniform_triads(std::uint64_t /*lane*/, int /*n_triads*/, const std::uint64_t* /*streams*/,
                              const std::uint64_t* /*counter0*/, double* /*u*/) const {
    return false;
  }
};

/// Simple deterministic NormalSource for tests and single flights: SplitMix64 finaliser (Steele, Lea &
/// Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014) hashes (seed, lane, stream,
/// counter) into two 53-bit uniforms, Box-Muller transform (Box & Muller 1958) into a normal. Not a
/// campaign generator (use the campaign's Philox source there); its statistics are good enough for
/// tests of variance and correlation at the 1e-3 level.
class HashNormalSource final : public NormalSource {
 public:
  explicit HashNormalSource(std::uint64_t seed) : seed_(seed) {}
  double standard_normal(std::uint64_t lane, std::uint64_t stream, std::uint64_t counter) const override;

 private:
  std::uint64_t seed_;
};

/// NormalSource that always returns 0 (noise-free sensors; deterministic tests).
class ZeroNormalSource final : public NormalSource {
 public:
  double standard_normal(std::uint64_t, std::uint64_t, std::uint64_t) const override { return 0.0; }
  void standard_normals(std::uint64_t, std::uint64_t, std::uint64_t, int n, double* out) const override {
    for (int i = 0; i < n; ++i) out[i] = 0.0;
  }
};

/// Error statistics of a gyro triad (same for each axis; all 1-sigma).
struct GyroErrorSpec {
  double bias_turn_on_sigma_radps = 0.0;  ///< [rad/s] turn-on bias, constant over a run
  double bias_gm_sigma_radps = 0.0;       ///< [rad/s] steady-state sigma of the Gauss-Markov in-run bias
  double bias_gm_tau_s = 3600.0;          ///< [s] correlation time of the in-run bias (> 0)
  double arw_radpsqrts = 0.0;             ///< [rad/sqrt(s)] angle random walk (white-noise density)
  double scale_factor_sigma = 0.0;        ///< [-] scale-factor error per axis
  double misalignment_sigma_rad = 0.0;    ///< [rad] each off-diagonal element of M_g
};

/// Error statistics of an accelerometer triad (same for each axis; all 1-sigma).
struct AccelErrorSpec {
  double bias_turn_on_sigma_mps2 = 0.0;  ///< [m/s^2] turn-on bias, constant over a run
  double bias_gm_sigma_mps2 = 0.0;       ///< [m/s^2] steady-state sigma of the Gauss-Markov in-run bias
  double bias_gm_tau_s = 3600.0;         ///< [s] correlation time of the in-run bias (> 0)
  double vrw_mpspsqrts = 0.0;            ///< [m/s/sqrt(s)] velocity random walk (white-noise density)
  double scale_factor_sigma = 0.0;       ///< [-] scale-factor error per axis
  double misalignment_sigma_rad = 0.0;   ///< [rad] each off-diagonal element of M_a
};

/// Error statistics of an IMU (gyro and accelerometer triads).
struct ImuConfig {
  GyroErrorSpec gyro;
  AccelErrorSpec accel;
  /// [s] Interval of the Gauss-Markov biases' updates (0: every sample). With an interval, both
  /// in-run biases are a GM process sampled every round(bias_gm_update_s / dt) samples with the
  /// exact transition over it and held in between (a zero-order hold of the same process, not an
  /// approximation of its statistics at the update times). For correlation times of hundreds to
  /// thousands of seconds a 1 s hold changes a bias by about sigma_gm sqrt(2 s / tau) (2.4 % of
  /// sigma_gm at tau = 3600 s) between updates instead of in 50 steps, and saves the two GM triads
  /// of the other samples (half the IMU's normals).
  double bias_gm_update_s = 0.0;

  /// Navigation grade, after the Honeywell HG9900 IMU brochure (N61-1638-000-000), 1-sigma: gyro bias
  /// 0.0035 deg/h, ARW 0.002 deg/sqrt(h), gyro scale factor 5 ppm; accel bias 25 micro-g, accel scale
  /// factor 100 ppm. The brochure lists no VRW, no bias correlation time and no misalignment; those are
  /// assumptions of the order Groves (2nd ed., sec. 4.4) gives for navigation grade: VRW
  /// 0.03 m/s/sqrt(h), tau 3600 s, misalignment 10 micro-rad. The listed bias is taken as the turn-on
  /// sigma and half of it as the in-run Gauss-Markov sigma.
  /// Both presets update their GM biases every second (bias_gm_update_s = 1; tau 3600 / 600 s).
  static ImuConfig navigation_grade();
  /// Tactical grade (for tests and comparisons; order of the Northrop Grumman LN-200 data sheet): gyro
  /// bias 1 deg/h, ARW 0.07 deg/sqrt(h), scale factor 100 ppm; accel bias 300 micro-g, VRW
  /// 0.05 m/s/sqrt(h), scale factor 300 ppm; misalignment 100 micro-rad; tau 600 s; in-run sigma half
  /// the turn-on sigma.
  static ImuConfig tactical_grade();
  /// Error-free IMU (all zero).
  static ImuConfig perfect() { return ImuConfig{}; }

  /// [rad/s] total gyro bias sigma per axis, sqrt(turn_on^2 + gm^2).
  double gyro_bias_sigma_radps() const;
  /// [m/s^2] total accelerometer bias sigma per axis, sqrt(turn_on^2 + gm^2).
  double accel_bias_sigma_mps2() const;
};

/// Checks every field of `config` (sigmas finite and >= 0, correlation times finite and > 0, the GM
/// update interval finite, >= 0 and at most a tenth of either correlation time,
/// scale factor and misalignment sigmas < 0.1, i.e. inside the small-error model's range). `where`
/// names the input (e.g. "mission.toml: navigation.imu"); each problem is reported as
/// "<where>.gyro.bias_gm_tau_s = -1: must be > 0". Throws InputError listing all problems.
void validate_imu_config(const ImuConfig& config, const std::string& where);

/// Constant (per-run) errors of one IMU: turn-on biases and the scale-factor/misalignment matrices
/// M (diagonal: scale-factor error, off-diagonal: misalignment), as in f~ = b + (I + M) f + w.
struct ImuErrors {
  Vec3 gyro_bias_turn_on_radps = Vec3::Zero();   ///< [rad/s] per body axis
  Mat3 gyro_scale_misalignment = Mat3::Zero();   ///< [-] M_g
  Vec3 accel_bias_turn_on_mps2 = Vec3::Zero();   ///< [m/s^2] per body axis
  Mat3 accel_scale_misalignment = Mat3::Zero();  ///< [-] M_a
};

/// Draws the constant errors of lane `lane` from `config` using stream `stream_base + 4` of `noise`
/// (counters 0..23: gyro bias 0-2, gyro M 3-11 row-major, accel bias 12-14, accel M 15-23).
ImuErrors sample_imu_errors(const ImuConfig& config, const NormalSource& noise, std::uint64_t lane,
                            std::uint64_t stream_base);

/// One IMU output sample (rates, not increments; see the header comment).
struct ImuSample {
  double t_s = 0.0;                      ///< [s] sample time t_k
  Vec3 f_B_mps2 = Vec3::Zero();          ///< [m/s^2] measured specific force, body axes
  Vec3 w_IB_B_radps = Vec3::Zero();      ///< [rad/s] measured angular rate of B relative to I, body axes
};

/// IMU of one lane: holds the constant errors and the Gauss-Markov bias states, and turns true
/// specific force and rate into measurements at a fixed sample interval. No allocation after
/// construction. The NormalSource must outlive the model.
class ImuModel {
 public:
  /// `dt_s` [s] sample interval (> 0, e.g. 0.01 for 100 Hz); `lane` and `stream_base` select the
  /// noise (see the header comment). Draws the initial (steady-state) GM biases.
  /// Precondition (TOUCHDOWN_CHECK): dt_s > 0 and finite; config valid (validate_imu_config).
  ImuModel(const ImuConfig& config, const ImuErrors& errors, const NormalSource& noise, std::uint64_t lane,
           std::uint64_t stream_base, double dt_s);

  /// Measurement at time t_s from the true specific force f_B_mps2 [m/s^2] (a_I - g of Bcm, body axes)
  /// and the true rate w_IB_B_radps [rad/s]; then advances the GM biases by one sample interval.
  /// Call once per sample interval.
  ImuSample measure(double t_s, const Vec3& f_B_mps2, const Vec3& w_IB_B_radps);

  /// The mean of the `n_samples` consecutive samples from t_s on, for a caller that holds the
  /// specific force over them and passes the mean true rate over them (`w_mean_IB_B_radps`; the
  /// scale factor and misalignment are linear, so the mean of (I + M_g) w_j is (I + M_g) w_mean):
  /// what a filter stepping n_samples sample intervals at once sees. One draw per triad instead of
  /// n_samples:
  /// - white noise: the mean of n iid samples is one normal with sigma N / sqrt(n dt) (exact);
  /// - GM bias: its end value after n intervals is drawn exactly, b_n = phi^n b_0 +
  ///   sigma_gm sqrt(1 - phi^(2n)) n_k; the mean over the samples is b_0 (1 / n) sum_j phi^j, which
  ///   leaves out the driving noise inside the interval: a standard deviation of about
  ///   sigma_gm sqrt(n dt / (3 tau)) (0.4 % of sigma_gm for 5 samples of 0.02 s and tau = 3600 s).
  /// Draws with the counters of the first sample (white 3 k, GM 3 (k + 1)) and then advances the
  /// sample index by n_samples, so the draws of the skipped samples are never used. n_samples = 1 is
  /// measure(). With a GM update interval of K > 1 samples (ImuConfig::bias_gm_update_s) the GM
  /// biases are the held values instead: their mean over the samples is exact (each held value
  /// weighted by its samples), the update that takes effect at sample j K (j >= 1) draws GM counters
  /// 3 j, whichever call's interval contains it. Precondition (TOUCHDOWN_CHECK): n_samples >= 1.
  ImuSample measure_mean(double t_s, int n_samples, const Vec3& f_B_mps2, const Vec3& w_mean_IB_B_radps);
  /// The uniforms behind the white noise the next measure_mean() draws (two triads: gyro, accel),
  /// for a caller that takes many lanes' inverse CDFs in one batch: true with u[0..5] written when
  /// the GM biases are held (ImuConfig::bias_gm_update_s > 0: the white triads are the sample's only
  /// per-sample draws) and the noise source gives uniforms (NormalSource::uniform_triads).
  bool next_white_uniforms(double* u6) const;
  /// measure_mean() with the white-noise normals given: white6 = standard_normal_quantile of
  /// next_white_uniforms()'s u6 (the values measure_mean() would draw itself); null: it draws.
  ImuSample measure_mean(double t_s, int n_samples, const Vec3& f_B_mps2, const Vec3& w_mean_IB_B_radps,
                         const double* white6);

  /// [rad/s] true total gyro bias (turn-on + GM) that the next measure() call applies.
  Vec3 gyro_bias_radps() const { return errors_.gyro_bias_turn_on_radps + gyro_bias_gm_radps_; }
  /// [m/s^2] true total accelerometer bias (turn-on + GM) that the next measure() call applies.
  Vec3 accel_bias_mps2() const { return errors_.accel_bias_turn_on_mps2 + accel_bias_gm_mps2_; }
  /// [rad/s] GM part of the gyro bias for the next sample.
  const Vec3& gyro_bias_gm_radps() const { return gyro_bias_gm_radps_; }
  /// [m/s^2] GM part of the accelerometer bias for the next sample.
  const Vec3& accel_bias_gm_mps2() const { return accel_bias_gm_mps2_; }
  const ImuErrors& errors() const { return errors_; }
  double dt_s() const { return dt_s_; }

 private:
  ImuErrors errors_;
  const NormalSource* noise_;
  std::uint64_t lane_;
  std::uint64_t stream_base_;
  double dt_s_;
  double gyro_phi_, accel_phi_;                  ///< exp(-dt/tau)
  double gyro_gm_drive_radps_, accel_gm_drive_mps2_;  ///< sigma_gm sqrt(1 - phi^2)
  double gyro_white_radps_, accel_white_mps2_;   ///< N / sqrt(dt)
  double gyro_gm_sigma_radps_, accel_gm_sigma_mps2_;  ///< steady-state sigma_gm
  double gyro_tau_s_, accel_tau_s_;              ///< GM correlation times
  int mean_n_ = 0;                               ///< n_samples of the factors below (0: none yet)
  double mean_gyro_[3] = {}, mean_accel_[3] = {};  ///< measure_mean(): mean factor, phi^n, drive
  Vec3 gyro_bias_gm_radps_ = Vec3::Zero();
  Vec3 accel_bias_gm_mps2_ = Vec3::Zero();
  std::uint64_t k_ = 0;  ///< index of the next sample
  std::uint64_t gm_every_ = 1;    ///< samples per GM update (1: every sample)
  std::uint64_t gm_updates_ = 0;  ///< held GM updates done (gm_every_ > 1)
  double gyro_phi_hold_ = 1, accel_phi_hold_ = 1;      ///< exp(-K dt / tau)
  double gyro_drive_hold_ = 0, accel_drive_hold_ = 0;  ///< sigma_gm sqrt(1 - phi_K^2)
  /// gm_every_ > 1: applies the held updates due up to sample `sample` (its bias is then the held one).
  void advance_held_gm(std::uint64_t sample);
  /// gm_every_ > 1: the white noise of a mean over n samples from k_ (n = 1: one sample) added to `s`.
  /// measure() with the white normals given (white6, held GM biases) or drawn (null).
  ImuSample measure_impl(double t_s, const Vec3& f_B_mps2, const Vec3& w_IB_B_radps, const double* white6);
  /// Adds the white noise of n_samples averaged samples; white6: its normals given (null: drawn).
  void add_white(ImuSample& s, int n_samples, const double* white6 = nullptr) const;
};

}  // namespace touchdown::core
