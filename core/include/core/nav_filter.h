#pragma once
/// Strapdown inertial navigation with a 15-state error-state (multiplicative) extended Kalman filter,
/// in ECEF, aided by GNSS position and velocity (loosely coupled). Its estimate is what guidance and
/// control use; a switch gives perfect navigation (estimate = truth) for comparison.
///
/// Nominal state: p_EBcm_E, v_EBcm_E, q_EB, gyro bias b_g, accelerometer bias b_a.
/// Error state (order of the covariance rows): dp_E [m] 0-2, dv_E [m/s] 3-5, dtheta_E [rad] 6-8,
/// db_g [rad/s] 9-11, db_a [m/s^2] 12-14, with x_true = x_est + dx for p, v, b and a *global*
/// (E-frame) small attitude error R_EB_true = Exp(dtheta_E) R_EB_est (Sola, "Quaternion kinematics
/// for the error-state Kalman filter", 2017, sec. 7 (global error); Groves, Principles of GNSS,
/// Inertial, and Multisensor Integrated Navigation Systems, 2nd ed., 2013, sec. 14.2.3, ECEF form).
///
/// Mechanisation over one IMU interval dt with f = f~ - b_a, w = w~ - b_g (ECEF, Groves sec. 5.2):
///   q_EB <- Exp_E(-w_IE dt) q_EB Exp_B(w dt)          (exact for constant rates)
///   a_E   = R_EB(t + dt/2) f + g(p) - 2 w_IE x v - w_IE x (w_IE x p)
///   v    <- v + a_E dt,   p <- p + (v_old + v_new) dt / 2
/// with R_EB(t + dt/2) the mid-interval attitude (second order for body-fixed f), g from
/// core/gravity.h.
/// Error dynamics (derived for this error definition; the ECEF form of Groves sec. 14.2.3 up to sign
/// conventions):
///   d(dp)/dt = dv
///   d(dv)/dt = (G - W W) dp - 2 W dv - [R f]x dtheta - R db_a - R n_a
///   d(dtheta)/dt = -W dtheta - R db_g - R n_g
///   d(db)/dt = n_b
/// with W = [w_IE]x, G = dg/dp (point-mass gradient GM/r^3 (3 u u^T - I); the J2 part is 1e-3 of it).
/// The bias (turn-on + Gauss-Markov in the sensor model) is modelled as a random constant plus a random
/// walk whose increment per step has the GM's driving variance sigma_gm^2 (1 - phi^2), phi =
/// exp(-dt/tau): exact for the constant part and, for flights much shorter than tau, slightly
/// conservative for the GM part (its variance grows as 2 sigma^2 t / tau instead of
/// 2 sigma^2 (1 - exp(-t/tau))); the estimate is therefore not decayed toward zero.
/// Transition Phi = I + F dt; Q = diag(N_a^2 dt, N_g^2 dt, sigma_gm^2 (1 - phi^2)) (isotropic white
/// noises, so R drops out of Q). Scale-factor and misalignment
/// errors are not states: the filter treats their effect M f as part of the bias and adds, per step,
/// the variance sigma_M^2 |f_k - f_{k-1}|^2 to the bias covariance (the change of M f when f changes;
/// conservative, since a bias that comes back when f does is treated as a random walk).
///
/// GNSS update: z = [p~; v~] (6), H = [I 0 0 0 0; 0 I 0 0 0], R = blockdiag(fix.R_p_E_m2, sigma_v^2 I)
/// (+ an optional extra position variance, NavFilterConfig::gnss_extra_position_sigma_m), Joseph
/// form, then injection (p, v, b added; q_EB <- Exp(dtheta) q_EB) and the covariance reset
/// P <- G P G^T with G_theta = I - [dtheta/2]x (Sola sec. 6.3, ESKF reset). Latency: the innovation is formed
/// against the *estimate at the fix's validity time*, interpolated from a ring buffer of past estimates
/// (kept consistent with every later correction: an entry is stored less the sum of the corrections
/// so far, which the lookup adds back), and the correction is applied at the current time with the
/// current covariance. This neglects the propagation of the error over the
/// latency (for 50 ms: dv * 0.05 s, millimetres); fixes older than the buffer are rejected.
/// An optional chi-square gate on the normalised innovation rejects outliers.
///
/// Validity: near-Earth flight (gravity model's range), IMU at the centre of mass, dt <= 0.02 s
/// and body rates up to about 1 rad/s (coning and sculling of the rate sample ignored), errors small
/// enough for the linearisation (attitude error < 0.1 rad). Attitude alone is weakly observable
/// without acceleration (yaw about the specific force), as in any GNSS/INS.
///
/// Cost: the filter runs over lanes (NavFilterBatch: every covariance element an array over the
/// lanes, in blocks of 8 lanes, one AVX-512 register), no allocation in propagate() or
/// update_gnss(). The mechanisation is one branch-free loop over lanes (core/simd_math.h sine and
/// cosine). Phi P Phi^T uses the block structure of Phi (the nonzeros of each row, with that row's
/// coefficients held in registers) and computes the upper triangle of the result only (mirrored:
/// P stays exactly symmetric); the blocks of Phi that depend only on dt are set once per dt; the
/// update uses H = [I 0] to form the Joseph product from 15x6 factors, row by row. The history
/// stores each estimate less the sum of the corrections so far, so an update does not rewrite it.
/// bench/nav_bench.cpp prints the cost per lane for 8, 32 and 128 lanes against the previous
/// one-lane implementation; tests/core/nav_filter_test.cpp prints the cost of a one-lane call.
#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>

#include "core/batch_state.h"
#include "core/earth.h"
#include "core/frames.h"
#include "core/gnss_model.h"
#include "core/gravity.h"
#include "core/imu_model.h"

namespace touchdown::core {

/// Number of error states.
inline constexpr int kNavStates = 15;
using NavVector = Eigen::Matrix<double, kNavStates, 1>;
using NavMatrix = Eigen::Matrix<double, kNavStates, kNavStates>;

/// Offsets of the error-state blocks (3 each).
enum NavStateIndex : int { kNavPos = 0, kNavVel = 3, kNavAtt = 6, kNavGyroBias = 9, kNavAccelBias = 12 };

/// Navigation mode.
enum class NavMode {
  filter,   ///< GNSS/INS error-state EKF
  perfect,  ///< the estimate is the truth passed to set_truth()
};

/// Parses "filter" | "perfect". `where` names the input for the message (e.g.
/// "mission.toml: navigation.mode"). Throws InputError naming `where`, the value and the accepted names.
NavMode parse_nav_mode(const std::string& name, const std::string& where);

/// Configuration of the navigation filter (its model of the sensors and of the Earth).
struct NavFilterConfig {
  NavMode mode = NavMode::filter;
  ImuConfig imu = ImuConfig::navigation_grade();  ///< the filter's IMU error model (noise, GM biases, M)
  GravityField gravity = GravityField::jgm3(GravityModel::zonal_j2_j6);
  EarthModel earth;                               ///< rotation rate used by the mechanisation
  /// [m] extra 1-sigma per axis added to the position measurement noise (0 by default). Inflation only:
  /// a correlated (Gauss-Markov) GNSS error is not a state, so with one the position covariance is
  /// optimistic by up to that error's sigma (docs/gnc/navigation.md).
  double gnss_extra_position_sigma_m = 0.0;
  /// Chi-square gate on the 6-dof normalised innovation; 0 disables the gate. Reference points of
  /// chi-square(6), from its closed-form tail P(X > x) = exp(-x/2) (1 + x/2 + x^2/8): 22.46 (1e-3),
  /// 27.86 (1e-4), 33.11 (1e-5).
  double gnss_gate_chi2 = 0.0;
  /// Gate lock-out recovery: after this many consecutive gated fixes, the next fix the gate would
  /// reject is applied, with the position and velocity variances first raised by its innovation
  /// (y_i^2 added to each diagonal element), so that it is about a 1-sigma fix for the filter. A
  /// filter whose covariance has fallen below its real error (an accelerometer scale-factor error
  /// under sustained thrust is not a state: docs/gnc/navigation.md) otherwise rejects every later
  /// fix and coasts on the IMU for the rest of the flight. 0: never (a pure gate).
  int gnss_gate_reset_fixes = 0;
  /// Whether the bias covariance grows with the change of f and w by the M sigmas (see header).
  bool model_scale_misalignment = true;
};

/// Initial estimate and its uncertainty (initial alignment given by the caller).
struct NavInitialEstimate {
  double t_s = 0.0;                           ///< [s] time of the estimate
  Vec3 p_EBcm_E_m = Vec3::Zero();             ///< [m] position of Bcm, ECEF
  Vec3 v_EBcm_E_mps = Vec3::Zero();           ///< [m/s] velocity relative to E, ECEF axes
  Quat q_EB = Quat::Identity();               ///< attitude (unit)
  Vec3 gyro_bias_radps = Vec3::Zero();        ///< [rad/s] initial gyro bias estimate
  Vec3 accel_bias_mps2 = Vec3::Zero();        ///< [m/s^2] initial accelerometer bias estimate
  Vec3 sigma_p_E_m = Vec3::Constant(3.0);     ///< [m] 1-sigma per ECEF axis
  Vec3 sigma_v_E_mps = Vec3::Constant(0.1);   ///< [m/s] 1-sigma per ECEF axis
  Vec3 sigma_att_E_rad = Vec3::Constant(1e-3);  ///< [rad] 1-sigma of dtheta_E per axis
  Vec3 sigma_gyro_bias_radps = Vec3::Zero();  ///< [rad/s] 1-sigma per axis (e.g. ImuConfig::gyro_bias_sigma_radps)
  Vec3 sigma_accel_bias_mps2 = Vec3::Zero();  ///< [m/s^2] 1-sigma per axis
};

/// Navigation output used by guidance and control.
struct NavEstimate {
  double t_s = 0.0;                       ///< [s] time of the estimate
  Vec3 p_EBcm_E_m = Vec3::Zero();         ///< [m] position of Bcm, ECEF
  Vec3 v_EBcm_E_mps = Vec3::Zero();       ///< [m/s] velocity of Bcm relative to E, ECEF axes
  Quat q_EB = Quat::Identity();           ///< attitude, x_E = q_EB * x_B
  Vec3 w_IB_B_radps = Vec3::Zero();       ///< [rad/s] gyro rate corrected for the estimated bias
  Vec3 f_B_mps2 = Vec3::Zero();           ///< [m/s^2] specific force corrected for the estimated bias
  Vec3 gyro_bias_radps = Vec3::Zero();    ///< [rad/s] estimated gyro bias
  Vec3 accel_bias_mps2 = Vec3::Zero();    ///< [m/s^2] estimated accelerometer bias
  NavVector covariance_diag = NavVector::Zero();  ///< variances of the error state (order above), SI^2
};

/// Truth passed in perfect-navigation mode.
struct NavTruth {
  double t_s = 0.0;                   ///< [s]
  Vec3 p_EBcm_E_m = Vec3::Zero();     ///< [m]
  Vec3 v_EBcm_E_mps = Vec3::Zero();   ///< [m/s]
  Quat q_EB = Quat::Identity();       ///< unit
  Vec3 w_IB_B_radps = Vec3::Zero();   ///< [rad/s]
  Vec3 f_B_mps2 = Vec3::Zero();       ///< [m/s^2]
};

/// Result of one GNSS update.
enum class GnssUpdateResult {
  applied,      ///< the fix corrected the estimate
  gated,        ///< rejected by the chi-square gate
  reset,        ///< applied after gnss_gate_reset_fixes gated fixes in a row, covariance raised first
  too_old,      ///< validity time older than the estimate history
  ignored,      ///< perfect-navigation mode
};

/// Error-state EKF of many lanes at once (or the perfect-navigation pass-through), one
/// configuration for all lanes. Structure of arrays: every element of a lane's covariance,
/// transition and gain is an array over the lanes (padded to a multiple of 8), and every step of
/// the covariance propagation and of the GNSS update is a loop over lanes that the compiler
/// vectorises; only the mechanisation (a few rotations and the gravity of each lane) and the
/// bookkeeping run lane by lane. Lanes are independent: a lane's numbers depend only on its own
/// inputs, never on the lane count, its place in the batch or what the other lanes do (every lane
/// runs the same full-width instructions; tests/core/nav_filter_test.cpp checks this bit for bit).
/// Typical loop per simulation step: propagate(samples, active, dt); update_gnss(fixes, results)
/// once per fix a lane has (nullptr for the lanes without one); set_truth(lane, truth) in perfect
/// mode; then estimate(lane). No allocation after construction.
class NavFilterBatch {
 public:
  /// `n_lanes` lanes (>= 1), each initialised by reset(). Throws InputError (validate_imu_config) if
  /// config.imu is invalid; preconditions (TOUCHDOWN_CHECK): gnss_extra_position_sigma_m and
  /// gnss_gate_chi2 finite and >= 0.
  NavFilterBatch(const NavFilterConfig& config, int n_lanes);

  int n_lanes() const { return n_; }
  const NavFilterConfig& config() const { return config_; }

  /// (Re)initialises lane `lane`: the estimate and P0 = diag(sigma^2) from `initial` (zero in perfect
  /// mode). Preconditions (TOUCHDOWN_CHECK): q_EB nonzero; sigmas finite and >= 0.
  void reset(int lane, const NavInitialEstimate& initial);

  /// Propagates every lane with active[lane] != 0 over [t, t + dt_s) with samples[lane] (rates and
  /// specific force, body axes, held over the interval); the other lanes are left as they are.
  /// Perfect mode: only advances the active lanes' time.
  /// Precondition (TOUCHDOWN_CHECK): 0 < dt_s <= 1 and finite (first-order transition matrix and
  /// gravity over the step: the drone ship flies its coast at 1 s and its ascent at 0.4 s;
  /// docs/gnc/navigation.md, validity).
  void propagate(const ImuSample* samples, const std::uint8_t* active, double dt_s);

  /// Corrects each lane with fixes[lane] (nullptr: no fix for that lane this call), valid at its
  /// t_valid_s (<= the lane's current time; latency handling in the file comment) and writes what was
  /// done to results[lane] (`ignored` for the lanes without a fix). A lane with several fixes
  /// takes them in several calls, in order.
  void update_gnss(const GnssFix* const* fixes, GnssUpdateResult* results);

  /// Perfect mode: the lane's estimate becomes `truth` (covariance zero). Filter mode: no effect.
  void set_truth(int lane, const NavTruth& truth);

  /// Current estimate of a lane (valid after reset()).
  const NavEstimate& estimate(int lane) const { return lanes_[static_cast<std::size_t>(lane)].estimate; }
  /// Full error-state covariance of a lane (order in the file comment), gathered from the lane arrays.
  NavMatrix covariance(int lane) const;
  /// Error-state transition matrix Phi of the lane's last propagate() (identity before the first
  /// one); the covariance was propagated as Phi P Phi^T + Q with Q diagonal (diagnostics and tests).
  NavMatrix transition_matrix(int lane) const;
  /// Last normalised innovation squared (chi-square(6) if consistent) of an applied/gated update.
  double last_innovation_nis(int lane) const { return lanes_[static_cast<std::size_t>(lane)].last_nis; }
  /// Counts of a lane's GNSS updates by result.
  std::uint64_t updates_applied(int lane) const { return lanes_[static_cast<std::size_t>(lane)].n_applied; }
  std::uint64_t updates_rejected(int lane) const { return lanes_[static_cast<std::size_t>(lane)].n_rejected; }
  /// Fixes applied by the gate lock-out recovery (GnssUpdateResult::reset; also counted as applied).
  std::uint64_t gate_resets(int lane) const { return lanes_[static_cast<std::size_t>(lane)].n_gate_resets; }

 private:
  struct HistoryEntry {
    double t_s;
    Vec3 p_E_m;
    Vec3 v_E_mps;
  };
  static constexpr int kHistory = 64;  ///< past estimates kept for latency handling (0.64 s at 100 Hz)
  /// Everything of a lane that is not vectorised over lanes.
  struct Lane {
    NavEstimate estimate;                ///< copy of the lane arrays (refresh_estimate) for the lane's readers
    bool propagated = false;             ///< transition_matrix() is the identity until the first propagate
    /// Past estimates less the sum of the corrections applied up to their time (history_at adds the
    /// sum up to now back: each entry then carries every later correction without being rewritten).
    std::array<HistoryEntry, kHistory> history{};
    Vec3 correction_p_E_m = Vec3::Zero(), correction_v_E_mps = Vec3::Zero();  ///< sums of the applied dp, dv
    int history_head = 0;  ///< index of the newest entry
    int history_size = 0;
    double last_nis = 0.0;
    std::uint64_t n_applied = 0, n_rejected = 0, n_gate_resets = 0;
    int consecutive_gated = 0;  ///< gated fixes since the last applied one
  };

  void push_history(Lane& lane);
  bool history_at(const Lane& lane, double t_s, Vec3& p_E_m, Vec3& v_E_mps) const;
  /// Recomputes everything that depends only on dt (and the configuration) for step dt_s.
  void set_step(double dt_s);
  /// Strapdown mechanisation of the active lanes and their entries of Phi and Q (one loop over lanes).
  void mechanise();
  /// Copies lane `l`'s nominal state, corrected rates and covariance diagonal into its NavEstimate.
  void refresh_estimate(int l);
  /// S = P_pp,vv + R for the lanes in use_ (the identity elsewhere), then its Cholesky factor over
  /// lanes: chol_ok_[l] = 1 where every pivot was positive.
  void factor_innovation_covariance();
  /// The gain, state correction and Joseph-form covariance update of the lanes in use_ for the
  /// block of lanes [b, b + 8).
  void update_block(int b);
  /// `elements` values for each of w_ lanes, block-major: for each block of 8 lanes its elements are
  /// contiguous, 8 lanes each ([block][element][lane], 64-byte aligned), so that the kernels work on
  /// one block's matrices as on small dense arrays (no cache-set conflicts between the elements).
  struct LaneArrays {
    AlignedDoubles data_;
    std::size_t elements = 0;
    void assign(std::size_t n_elements, std::size_t lanes, double value) {
      elements = n_elements;
      data_ = make_aligned_doubles(n_elements * lanes);
      for (std::size_t i = 0; i < n_elements * lanes; ++i) data_[i] = value;
    }
    double* data() { return data_.get(); }
    const double* data() const { return data_.get(); }
    /// Lane i of a one-element array (its layout is the lane index).
    double& operator[](std::size_t i) { return data_[i]; }
    double operator[](std::size_t i) const { return data_[i]; }
  };
  /// The 8 lanes [b, b + 8) of element `index` (b a multiple of 8).
  double* blk(LaneArrays& a, int index, int b) {
    return a.data() + (static_cast<std::size_t>(b / 8) * a.elements + static_cast<std::size_t>(index)) * 8;
  }
  const double* blk(const LaneArrays& a, int index, int b) const {
    return a.data() + (static_cast<std::size_t>(b / 8) * a.elements + static_cast<std::size_t>(index)) * 8;
  }
  /// Element `index` of lane `l`.
  double& at_lane(LaneArrays& a, int index, int l) { return blk(a, index, l & ~7)[l & 7]; }
  double at_lane(const LaneArrays& a, int index, int l) const { return blk(a, index, l & ~7)[l & 7]; }

  NavFilterConfig config_;
  int n_ = 0;
  int w_ = 0;  ///< lane arrays' length: n_ rounded up to a multiple of 8
  Vec3 w_IE_E_radps_;
  // Per-dt constants (set_step):
  double dt_s_ = -1.0;
  double q_v_ = 0.0, q_att_ = 0.0;     ///< white-noise variances per step, N^2 dt
  double q_bg_ = 0.0, q_ba_ = 0.0;     ///< GM driving variances per step, sigma^2 (1 - phi^2)
  Quat q_ie_half_ = Quat::Identity();  ///< Exp_E(-w_IE dt / 2)
  Quat q_ie_full_ = Quat::Identity();  ///< Exp_E(-w_IE dt)
  Mat3 ww_dt_ = Mat3::Zero();          ///< [w_IE]x [w_IE]x dt (centrifugal part of Phi_vp)
  Mat3 phi_vv_ = Mat3::Identity();     ///< I - 2 dt [w_IE]x
  Mat3 phi_aa_ = Mat3::Identity();     ///< I - dt [w_IE]x
  std::vector<Lane> lanes_;
  // Lane arrays (LaneArrays: block-major, w_ lanes). 15x15 matrices column-major: element (r, c) at
  // index c * 15 + r; 6x6 and 15x6 ones likewise (el6, el15x6 in nav_filter.cpp).
  /// Nominal state of the lanes: p_E 0-2, v_E 3-5, q_EB (w, x, y, z) 6-9, gyro bias 10-12, accel bias 13-15.
  static constexpr int kXp = 0, kXv = 3, kXq = 6, kXbg = 10, kXba = 13, kXCount = 16;
  LaneArrays x_;
  LaneArrays imu_;       ///< this step's IMU sample: f 0-2, w 3-5
  LaneArrays last_imu_;  ///< the previous sample (M noise model): f 0-2, w 3-5, 6: 1 if there is one
  LaneArrays P_;        ///< covariance
  LaneArrays A_, B_;    ///< workspaces (P Phi^T or M; the updated P)
  LaneArrays phi_;      ///< rows 3-8 of Phi (velocity, attitude), 6 x 15 row-major: (row - 3) * 15 + c
  LaneArrays q_extra_;  ///< per-lane bias variances from the change of M f, M w: 0-2 gyro, 3-5 accel
  LaneArrays active_;   ///< 1 for the lanes being propagated, else 0
  LaneArrays use_;      ///< 1 for the lanes taking a fix in this update, else 0
  /// GNSS update: innovation (6), R and S (6x6), Cholesky factor and inverse pivots, gain K and
  /// K R - M H^T (15x6), correction dx (15), NIS, factor success.
  LaneArrays y_, R_, S_, L_, inv_d_, K_, N_, dx_, nis_, chol_ok_;
};

/// One lane's filter: a NavFilterBatch of one lane (the same code path as the campaigns').
class NavFilter {
 public:
  /// Initialises the estimate and the covariance P0 = diag(sigma^2) from `initial` (zero in perfect mode).
  /// Preconditions (TOUCHDOWN_CHECK): q_EB nonzero; sigmas, gnss_extra_position_sigma_m and
  /// gnss_gate_chi2 finite and >= 0. Throws InputError (validate_imu_config) if config.imu is invalid.
  NavFilter(const NavFilterConfig& config, const NavInitialEstimate& initial);

  /// Propagates the estimate and covariance over [t, t + dt_s) with one IMU sample (rates, body axes,
  /// held constant over the interval). Perfect mode: only advances the time.
  /// Precondition (TOUCHDOWN_CHECK): 0 < dt_s <= 1 and finite (first-order transition matrix and
  /// gravity over the step: the drone ship flies its coast at 1 s and its ascent at 0.4 s;
  /// docs/gnc/navigation.md, validity).
  void propagate(const ImuSample& imu, double dt_s);

  /// Corrects the estimate with a GNSS fix valid at fix.t_valid_s (<= current time; see the header
  /// comment for the latency handling). Returns what was done.
  GnssUpdateResult update_gnss(const GnssFix& fix);

  /// Perfect mode: the estimate becomes `truth` (covariance zero). Filter mode: no effect.
  void set_truth(const NavTruth& truth) { batch_.set_truth(0, truth); }

  /// Current estimate (valid after construction).
  const NavEstimate& estimate() const { return batch_.estimate(0); }
  /// Full error-state covariance (order in the header comment).
  NavMatrix covariance() const { return batch_.covariance(0); }
  /// Error-state transition matrix Phi of the last propagate() (identity before the first one).
  NavMatrix transition_matrix() const { return batch_.transition_matrix(0); }
  double last_innovation_nis() const { return batch_.last_innovation_nis(0); }
  std::uint64_t updates_applied() const { return batch_.updates_applied(0); }
  std::uint64_t updates_rejected() const { return batch_.updates_rejected(0); }
  std::uint64_t gate_resets() const { return batch_.gate_resets(0); }
  const NavFilterConfig& config() const { return batch_.config(); }

 private:
  NavFilterBatch batch_;
};

/// Attitude error dtheta_E [rad] with R_EB_true = Exp(dtheta_E) R_EB_est (the filter's convention).
Vec3 attitude_error_E_rad(const Quat& q_EB_true, const Quat& q_EB_est);

}  // namespace touchdown::core
