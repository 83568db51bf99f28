#pragma once
/// Landing-burn guidance for a booster that cannot hover (thrust at minimum throttle may exceed
/// its weight), and the ignition predictor that decides when to light the landing engine.
/// Point-mass (3-DOF) formulation in the pad frame G (North-East-Down, origin at the touchdown
/// point of the centre of mass, see core/frames.h). Method, derivations and sources:
/// docs/gnc/landing_guidance.md.
///
/// Law (per lane, every guidance step, closed loop):
///  - Vertical channel ("hoverslam"): constant-deceleration profile that reaches the pad altitude
///    with the target touchdown descent rate v_td: required net deceleration
///    a_net = (s^2 - v_td^2) / (2 h), time-to-go t_go = 2 h / (s + v_td) (s = downward speed,
///    h = height above the touchdown point). With this t_go the vertical zero-effort-miss /
///    zero-effort-velocity (ZEM/ZEV) command 6 ZEM/t_go^2 - 2 ZEV/t_go equals a_net exactly
///    (constant optimal acceleration), so the vertical and lateral channels are one ZEM/ZEV law
///    (Ebrahimi, Bahrami & Roshanian 2008; Guo, Hawkins & Wie, JGCD 36(3), 2013) with the
///    time-to-go fixed by the vertical hoverslam solve instead of a free quartic.
///    Aerodynamic drag (input a_ext) enters the plan with a weight 0.5: drag ~ s^2, and under
///    constant deceleration s^2 is linear in height, so the mean drag over the remaining path is
///    half of the present drag.
///  - Lateral channel: ZEM/ZEV to zero horizontal position and velocity at
///    t_lat = max(t_go - lateral_lead_s, lateral_min_tgo_s), i.e. the divert ends
///    lateral_lead_s before touchdown and the last seconds are flown upright.
///  - Glide slope: one-sided clip of the outward radial component of the commanded lateral
///    acceleration so that the position predicted glide_slope_horizon_s ahead stays inside the
///    cone |r_horizontal| <= h / tan(glide_slope_rad) (apex at the pad).
///  - Saturation with vertical priority: the vertical thrust acceleration is clipped to the
///    throttle range first; the lateral acceleration then gets what is left inside the tilt limit
///    and the maximum thrust (its direction kept, magnitude scaled). The tilt limit is scheduled
///    on height: tilt_max_rad above blend_altitude_m, tilt_terminal_rad below
///    terminal_altitude_m, linear in between ("upright in the last seconds").
///  Every lane runs the same instructions (selects only, no data-dependent branches), no
///  allocation, no exceptions.
///
/// Ignition predictor: closed-form constant-throttle burn model (exact speed-squared solution of a
/// 1-D burn with constant thrust acceleration and quadratic drag, with the distance-weighted mean
/// mass) for the throttle needed if the engine were lit now, a lateral-divert time estimate that
/// can ask for an earlier, lower-throttle ignition, and a fixed-step ballistic coast (gravity +
/// drag, US76 troposphere density) to the point where that throttle reaches the nominal value.
///
/// Validity: flat Earth, constant gravity, height up to 11 km (troposphere density law), speeds
/// of a landing burn (subsonic to low supersonic, drag as an input coefficient), descent mostly
/// vertical (horizontal speed small against vertical speed; the predictor is vertical-only and
/// the lateral divert costs cos(tilt) of the vertical thrust, which the throttle margin covers).
#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>

namespace touchdown::core::gnc {

/// Bits of the per-lane landing-guidance status word.
namespace landing_flag {
inline constexpr std::uint32_t kThrottleHigh = 1u << 0;        ///< needed throttle > throttle_max: the pad cannot be reached with v_td (hard landing ahead)
inline constexpr std::uint32_t kThrottleLow = 1u << 1;         ///< needed throttle < throttle_min: will stop above the pad (non-hover)
inline constexpr std::uint32_t kTiltLimited = 1u << 2;         ///< lateral command clipped by the tilt or thrust limit
inline constexpr std::uint32_t kGlideSlopeClipped = 1u << 3;   ///< lateral command clipped by the glide-slope constraint
inline constexpr std::uint32_t kGlideSlopeViolated = 1u << 4;  ///< the present position is outside the glide-slope cone
inline constexpr std::uint32_t kTerminal = 1u << 5;            ///< below blend_altitude_m: tilt limit being reduced toward upright
inline constexpr std::uint32_t kNotDescending = 1u << 6;       ///< downward speed <= 0: the law has no hoverslam solution
inline constexpr std::uint32_t kAtOrBelowPad = 1u << 7;        ///< height <= 0: touchdown reached, command is upright at minimum throttle
inline constexpr std::uint32_t kInvalidInput = 1u << 8;        ///< non-finite input, mass <= 0 or thrust <= 0: outputs are NaN
}  // namespace landing_flag

/// Parameters of the landing-burn law, shared by all lanes. Defaults: Falcon-9-like booster on one
/// Merlin-like engine (40 % minimum throttle, booster_parameters.md); tilt, glide slope and
/// terminal values are design choices documented in docs/gnc/landing_guidance.md.
struct LandingGuidanceConfig {
  double gravity_mps2 = 9.80665;        ///< [m/s^2] constant gravity (standard gravity, CGPM 1901)
  double throttle_min = 0.4;            ///< [-] minimum throttle (fraction of thrust_max_n)
  double throttle_max = 1.0;            ///< [-] maximum throttle
  double tilt_max_rad = 0.3490658503988659;        ///< [rad] thrust tilt limit from vertical (20 deg)
  double tilt_terminal_rad = 0.017453292519943295; ///< [rad] tilt limit near touchdown (1 deg)
  double terminal_altitude_m = 5.0;     ///< [m] below: tilt limit = tilt_terminal_rad
  double blend_altitude_m = 30.0;       ///< [m] above: tilt limit = tilt_max_rad; linear between
  double lateral_lead_s = 3.0;          ///< [s] lateral divert completes this long before touchdown
  double lateral_min_tgo_s = 1.5;       ///< [s] floor of the lateral time-to-go (bounds ZEM/ZEV gains)
  /// [m/s^2] braking budget of the lateral speed command (0: off). The lateral law is
  /// a = k_v (v_ref - v) - a_ext with v_ref = -(k_r / k_v) r (the ZEM/ZEV law unchanged); with a
  /// budget > 0, |v_ref| <= lateral_brake_mps2 * max(t_go - lateral_brake_lag_s, 0): the law never
  /// asks for a speed toward the target that the tilt schedule cannot take out before touchdown
  /// (it gives up position, of which the deck has plenty, for touchdown speed).
  double lateral_brake_mps2 = 0.0;
  double lateral_brake_lag_s = 0.0;     ///< [s] attitude response time taken off t_go in the cap above
  double touchdown_speed_mps = 0.75;    ///< [m/s] target downward speed at h = 0 (> 0: never stops above the pad)
  double glide_slope_rad = 0.7853981633974483;  ///< [rad] minimum elevation of the vehicle seen from the pad (45 deg)
  double glide_slope_horizon_s = 2.0;   ///< [s] look-ahead of the glide-slope clip
  double drag_plan_weight = 0.5;        ///< [-] weight of the vertical a_ext in the plan (0.5: drag ~ s^2, see above)
  double min_height_m = 0.05;           ///< [m] floor of h in the t_go/a_net formulas (avoids 0/0 at touchdown)
  /// true: the height schedule of the tilt limit (tilt_terminal_rad near the pad) bounds only the
  /// divert (ZEM/ZEV) part of the lateral acceleration; the part that cancels the external lateral
  /// acceleration (a cross wind on the body) is bounded by tilt_max_rad alone, so the vehicle leans
  /// into a steady wind down to the pad instead of drifting with it. false: the schedule bounds the
  /// sum (the law as published in docs/gnc/landing_guidance.md).
  bool schedule_bounds_divert_only = false;
};

/// Checks a configuration; throws touchdown::InputError listing every bad field as
/// "<context>.<field> = <value>: must be ..." (all problems at once). `context` names the config
/// source, e.g. "mission.toml: landing_guidance".
void validate(const LandingGuidanceConfig& config, const std::string& context);

/// Non-owning per-lane inputs, structure of arrays. All pointers valid for `n` lanes.
struct LandingGuidanceInput {
  std::array<const double*, 3> p_PBcm_G_m{};     ///< [m] position of Bcm relative to the touchdown point P, G (NED) components
  std::array<const double*, 3> v_EBcm_G_mps{};   ///< [m/s] velocity of Bcm relative to Earth, G components
  /// [m/s^2] estimate of the non-gravity, non-thrust acceleration (aerodynamic drag), G components;
  /// all three nullptr = none (vacuum).
  std::array<const double*, 3> a_ext_G_mps2{};
  const double* mass_kg = nullptr;        ///< [kg] vehicle mass
  const double* thrust_max_n = nullptr;   ///< [N] thrust of the landing engine at full throttle at the present ambient pressure
  int n = 0;                              ///< number of lanes
};

/// Non-owning per-lane outputs. All pointers valid for `n` lanes of the input.
struct LandingGuidanceOutput {
  std::array<double*, 3> u_thrust_G{};  ///< [-] unit vector of the commanded thrust force on the vehicle, G components (upright = (0, 0, -1))
  double* throttle = nullptr;           ///< [-] commanded throttle, always in [throttle_min, throttle_max] (NaN for invalid input)
  double* t_go_s = nullptr;             ///< [s] time to touchdown of the vertical plan
  double* tilt_rad = nullptr;           ///< [rad] angle of u_thrust_G from vertical (may be nullptr)
  std::uint32_t* flags = nullptr;       ///< landing_flag bits
};

/// Landing-burn guidance over all lanes (see the file comment for the law). No allocation, no
/// exceptions (noexcept); lanes are independent, so the loop can run over any chunk or thread.
/// Precondition (checked by `validate`, not here): a valid config.
void landing_guidance(const LandingGuidanceConfig& config, const LandingGuidanceInput& input,
                      const LandingGuidanceOutput& output) noexcept;

/// Result of the one-vehicle convenience wrapper.
struct LandingCommand {
  Eigen::Vector3d u_thrust_G;  ///< [-] unit thrust direction, G components
  double throttle;             ///< [-] in [throttle_min, throttle_max]
  double t_go_s;               ///< [s] time to touchdown
  double tilt_rad;             ///< [rad] tilt of u_thrust_G from vertical
  std::uint32_t flags;         ///< landing_flag bits
};

/// One vehicle: the same law as `landing_guidance` (a batch of one lane).
/// p_PBcm_G_m [m], v_EBcm_G_mps [m/s], a_ext_G_mps2 [m/s^2] in G; mass_kg [kg]; thrust_max_n [N].
LandingCommand landing_guidance_one(const LandingGuidanceConfig& config, const Eigen::Vector3d& p_PBcm_G_m,
                                    const Eigen::Vector3d& v_EBcm_G_mps, const Eigen::Vector3d& a_ext_G_mps2,
                                    double mass_kg, double thrust_max_n) noexcept;

/// [m] Distance along the thrust axis, forward of the centre of mass, of the centre of percussion
/// of the gimbal point: d = I / (m L), with I [kg m^2] the pitch/yaw inertia about the centre of
/// mass, m [kg] the mass and L [m] the distance from the gimbal point to the centre of mass. A
/// lateral force F at the gimbal accelerates the centre of mass by F / m and turns the body at
/// F L / I, so a point d forward of the centre of mass does not move at first: its lateral
/// acceleration is (T/m) times the thrust axis's tilt alone, without the gimbal angle delta. For
/// the centre of mass, a(s) = (T/m) delta (T L - I s^2) / (I s^2) has a right-half-plane zero at
/// sqrt(T L / I) (1.4 rad/s for the booster in its landing burn), which bounds a lateral loop
/// closed on the centre of mass to about half of that; a loop closed on this point has no such
/// zero (e.g. Greensite, Analysis and Design of Space Vehicle Flight Control Systems, 1970, on the
/// instantaneous centre of rotation of a thrust-vector-controlled vehicle). Returns 0 for
/// non-positive or non-finite inputs.
double percussion_distance_m(double inertia_kgm2, double mass_kg, double gimbal_to_cg_m) noexcept;

// ---------------------------------------------------------------------------------------------
// Ignition predictor
// ---------------------------------------------------------------------------------------------

/// Bits of the per-lane ignition-predictor status word.
namespace ignition_flag {
inline constexpr std::uint32_t kIgniteNow = 1u << 0;     ///< throttle_now >= throttle_nominal: light the engine at this step
inline constexpr std::uint32_t kLate = 1u << 1;          ///< throttle_now > throttle_late: feasible but with reduced upward margin
inline constexpr std::uint32_t kInfeasible = 1u << 2;    ///< throttle_now > throttle_max: cannot stop at the pad even at full throttle
inline constexpr std::uint32_t kNoIgnitionInHorizon = 1u << 3;  ///< the nominal ignition point is not reached within horizon_s
inline constexpr std::uint32_t kNotDescending = 1u << 4; ///< downward speed <= 0 (or height <= 0): no burn prediction
inline constexpr std::uint32_t kInvalidInput = 1u << 5;  ///< non-finite input, mass/thrust/flow <= 0: outputs are NaN
inline constexpr std::uint32_t kDivertLimited = 1u << 6; ///< ignite now because the lateral divert needs a longer burn (throttle_now < throttle_nominal)
inline constexpr std::uint32_t kDivertShort = 1u << 7;   ///< divert_ratio > divert_short_ratio: the divert exceeds the estimated capability of the burn
}  // namespace ignition_flag

/// Parameters of the ignition predictor, shared by all lanes.
struct IgnitionPredictorConfig {
  double gravity_mps2 = 9.80665;      ///< [m/s^2] constant gravity
  double throttle_nominal = 0.75;     ///< [-] planned constant throttle of the burn (margin both ways)
  double throttle_late = 0.9;         ///< [-] above: flagged kLate
  double throttle_max = 1.0;          ///< [-] above: flagged kInfeasible
  double touchdown_speed_mps = 0.75;  ///< [m/s] downward speed at h = 0 (same as the law's)
  double drag_area_m2 = 0.0;          ///< [m^2] drag coefficient times reference area during coast and burn (0: vacuum)
  double density_pad_kgpm3 = 1.225;   ///< [kg/m^3] air density at the pad (US76 sea level 1.225)
  double temperature_pad_kelvin = 288.15;  ///< [K] air temperature at the pad (US76 sea level)
  double throttle_min_ignite = 0.55;  ///< [-] earliest ignition a divert may ask for (downward throttle margin)
  double tilt_max_rad = 0.3490658503988659;  ///< [rad] tilt limit of the law (20 deg), for the divert capability
  double lateral_lead_s = 3.0;        ///< [s] the law's lateral lead (divert must end this long before touchdown)
  double divert_efficiency = 0.65;    ///< [-] fraction of the bang-bang lateral capability credited to the closed-loop law
  double divert_short_ratio = 1.1;    ///< [-] divert_ratio above which kDivertShort is set (1 + a trigger step's worth)
  double coast_step_s = 0.5;          ///< [s] step of the fixed-step coast propagation
  double horizon_s = 30.0;            ///< [s] longest coast searched for the ignition point
};

/// Checks a configuration; throws touchdown::InputError listing every bad field (as `validate`).
void validate(const IgnitionPredictorConfig& config, const std::string& context);

/// Non-owning per-lane inputs of the predictor (vehicle coasting, engine off).
struct IgnitionPredictorInput {
  std::array<const double*, 3> p_PBcm_G_m{};    ///< [m] position relative to the touchdown point, G (NED)
  std::array<const double*, 3> v_EBcm_G_mps{};  ///< [m/s] velocity relative to Earth, G
  const double* mass_kg = nullptr;              ///< [kg] mass at ignition (coast does not change it)
  const double* thrust_max_n = nullptr;         ///< [N] full-throttle thrust of the landing engine near the pad
  const double* mass_flow_max_kgps = nullptr;   ///< [kg/s] full-throttle mass flow (flow scales with throttle)
  int n = 0;                                    ///< number of lanes
};

/// Non-owning per-lane outputs of the predictor.
struct IgnitionPredictorOutput {
  double* throttle_now = nullptr;         ///< [-] constant throttle that would null the velocity at the pad if lit now (may be < 0 or > 1)
  double* time_to_ignition_s = nullptr;   ///< [s] coast time until throttle_now reaches throttle_nominal (0 if already there; NaN if not in horizon)
  double* height_ignition_m = nullptr;    ///< [m] predicted height of the nominal ignition point
  double* speed_ignition_mps = nullptr;   ///< [m/s] predicted downward speed at the nominal ignition point
  double* burn_time_s = nullptr;          ///< [s] predicted duration of the nominal burn
  /// [-] (lateral divert time + lateral_lead_s) / (burn time if lit now); > 1: the divert needs an
  /// earlier ignition. Divert time: null the horizontal velocity, then a rest-to-rest bang-bang
  /// move, at divert_efficiency * throttle_nominal * T/m * sin(tilt_max).
  double* divert_ratio = nullptr;
  std::uint32_t* flags = nullptr;         ///< ignition_flag bits
};

/// Ignition predictor over all lanes. Ignition rule (kIgniteNow): throttle_now >= throttle_nominal,
/// or divert_ratio >= 1 and throttle_now >= throttle_min_ignite. No allocation, no exceptions; at
/// most horizon_s / coast_step_s coast steps per lane (a lane stops at its ignition point or the
/// pad). Vectorised over blocks of 8 lanes (a block's search ends when all of its lanes have; a
/// short block is padded), with simd_math's exp, log and atan2: a lane's result is the same bits
/// in any batch, at any position, and from predict_ignition_one. Precondition: a valid config.
void predict_ignition(const IgnitionPredictorConfig& config, const IgnitionPredictorInput& input,
                      const IgnitionPredictorOutput& output) noexcept;

/// Result of the one-vehicle predictor wrapper (fields as in IgnitionPredictorOutput).
struct IgnitionPrediction {
  double throttle_now;
  double time_to_ignition_s;
  double height_ignition_m;
  double speed_ignition_mps;
  double burn_time_s;
  double divert_ratio;
  std::uint32_t flags;
};

/// One vehicle: the same predictor as `predict_ignition` (a batch of one lane).
IgnitionPrediction predict_ignition_one(const IgnitionPredictorConfig& config, const Eigen::Vector3d& p_PBcm_G_m,
                                        const Eigen::Vector3d& v_EBcm_G_mps, double mass_kg, double thrust_max_n,
                                        double mass_flow_max_kgps) noexcept;

/// [kg/m^3] Air density at height `height_m` above a pad with density `density_pad_kgpm3` and
/// temperature `temperature_pad_kelvin`: US76 troposphere law rho = rho_P (1 - L h / T_P)^(g0 M0/(R* L) - 1),
/// L = 6.5 K/km (US76, NOAA-S/T 76-1562, eq. 33c with Table 4). Valid below 11 km above sea level.
double troposphere_density_kgpm3(double height_m, double density_pad_kgpm3, double temperature_pad_kelvin) noexcept;

}  // namespace touchdown::core::gnc
