#pragma once
/// 6-DOF variable-mass rigid-body equations of motion over a rotating Earth, evaluated for a batch
/// of lanes in structure-of-arrays form.
///
/// Translational motion of the centre of mass Bcm relative to the Earth, in ECEF components
/// (Stevens, Lewis & Johnson, Aircraft Control and Simulation, 3rd ed., 2016, eq. 1.7-17 / the
/// thesis's eq. 2.17 expressed in E instead of B axes; both are the same law):
///   dv_EBcm_E/dt = R_EB F_B / m + g_E(p) - 2 w_IE x v_EBcm_E - w_IE x (w_IE x p_EBcm_E)
/// Rotational motion with a time-varying inertia tensor (thesis eq. 2.18, the variable-mass form
/// without jet damping, i.e. d(I w)/dt = M - w x (I w)):
///   I dw_IB_B/dt = M_B - w_IB_B x (I w_IB_B) - (dI/dt) w_IB_B
/// Attitude kinematics: d(q_EB)/dt = 0.5 q_EB (x) [0, w_EB_B], w_EB_B = w_IB_B - R_BE w_IE_E.
/// Mass: dm/dt = -mdot (flow out through engines, set by the propulsion model; 0 for a ballistic body).
///
/// Forces and moments are summed in body axes about Bcm: gravity is applied as an acceleration;
/// aerodynamics is built in (constant coefficients, or an aero database looked up in one batched call
/// per evaluation); further models (engines, RCS, fins) add into the per-lane external force/moment
/// arrays before each step, including a part proportional to the ambient pressure (the thrust
/// equation's -A_e p_a term), which is evaluated at every stage with the lane's own pressure.
///
/// Aero database modes: a table whose beta axis is the single value 0 is an axisymmetric body's
/// table over the total angle of attack alpha_t = acos(u / V) in [0, 180 deg]; its CN and Cm act in
/// the plane of alpha_t and are resolved into body axes with the aerodynamic roll angle
/// phi_a = atan2(v, w) (Zipfel, Modeling and Simulation of Aerospace Vehicle Dynamics, 2nd ed.,
/// sec. 3.2.3): CS = -CN sin(phi_a), CN_z = CN cos(phi_a), Cm_y = Cm cos(phi_a), Cn = -Cm sin(phi_a);
/// Cnr = Cmq (which needs ref_length = ref_span). The vehicle file declares this use explicitly
/// (`[aero] symmetry = "axisymmetric"`, checked in vehicle_config.cpp). Any other table is looked up at alpha = atan2(w, u), beta = asin(v / V) and its
/// body-axis coefficients are used directly. Out-of-range queries are clamped to the table's edge and
/// counted (clamped_queries()). Moments are transferred from the table's moment reference point to
/// the lane's centre of mass: M_Bcm = M_MRP + (p_MRP - p_Bcm) x F.
///
/// Validity: rigid body; inertia linear in mass; the atmosphere's range (-5 km to 1000 km; above the
/// top the density is that of 1000 km, effectively vacuum); the gravity model's (outside the Earth).
#include <Eigen/Core>

#include <memory>
#include <vector>

#include "aerodb/aero_table.h"

#include "core/atmosphere.h"
#include "core/batch_state.h"
#include "core/earth.h"
#include "core/fast_geodesy.h"
#include "core/gravity.h"
#include "core/vehicle_config.h"
#include "core/wind.h"

namespace touchdown::core {

/// Everything the rigid-body derivative needs that is the same for all lanes.
struct RigidBodyModel {
  EarthModel earth;
  GravityField gravity = GravityField::jgm3(GravityModel::zonal_j2_j6);
  bool atmosphere = true;                 ///< false: vacuum (no aerodynamic force)
  WindProfile wind = WindProfile::calm();
  /// Initial mass properties of every lane: inertia [kg m^2] about Bcm at mass.mass_kg, cg [m];
  /// per-lane values can be changed later (set_mass_properties, or the per-lane arrays).
  MassProperties mass;
  Eigen::Matrix3d dinertia_dmass_m2 = Eigen::Matrix3d::Zero();  ///< [m^2] dI/dm (inertia linear in mass)
  bool has_aero = false;
  ConstantAero aero;                                  ///< used when aero_table is null
  std::shared_ptr<const aerodb::AeroTable> aero_table;  ///< aero database (see the modes above)
  /// Dimensional rate derivatives [Cl_p, Cm_q, Cn_r] per rad/s (Earth-relative body rates), added
  /// to the coefficients: Cl += p Cl_p etc. (the thesis's linear model); zero by default.
  Eigen::Vector3d rate_derivatives_per_radps = Eigen::Vector3d::Zero();
};

/// Derivative evaluator with its own per-lane workspace (allocated once, reused every call).
class RigidBodyDynamics {
 public:
  /// `max_lanes` bounds the lane count of every view passed to derivative().
  RigidBodyDynamics(RigidBodyModel model, int max_lanes);

  /// dx = f(t, x) for the lanes of `x` (components kPx..kMass; other components untouched).
  /// Also stores per-lane air data (altitude, Mach, dynamic pressure) of this evaluation.
  void derivative(double t_s, const StateView& x, const StateView& dx);

  /// Per-lane external force [N] (body axes), moment about Bcm [N m] (body axes) and mass flow out
  /// [kg/s], added by the caller's force models; zero unless set. Index: axis 0..2, lane.
  double* external_force_B_n(int axis) { return ext_.col(kExtForce + axis); }
  double* external_moment_B_nm(int axis) { return ext_.col(kExtMoment + axis); }
  double* mass_flow_out_kgps() { return ext_.col(kExtMassFlow); }
  /// Per-lane pressure area [m^2] and pressure moment [m^3] (body axes, about Bcm): the derivative
  /// adds F += -p_ambient * area and M += -p_ambient * moment at every stage.
  double* pressure_area_B_m2(int axis) { return ext_.col(kExtPressureArea + axis); }
  double* pressure_moment_B_m3(int axis) { return ext_.col(kExtPressureMoment + axis); }

  /// Per-lane mass properties: I(m) = I_ref + dI/dm (m - m_ref), dI/dt = dI/dm dm/dt; component c of
  /// the tensors is 0..5 = xx, yy, zz, xy, xz, yz (tensor elements, not products of inertia).
  double* inertia_ref_kgm2(int c) { return mass_.col(kMassInertia + c); }
  double* dinertia_dmass_m2(int c) { return mass_.col(kMassInertiaRate + c); }
  double* mass_ref_kg() { return mass_.col(kMassRef); }
  double* cg_B_m(int axis) { return mass_.col(kMassCg + axis); }
  /// Sets one lane's mass properties (reference point and linear dI/dm).
  void set_mass_properties(int lane, const MassProperties& mass, const Eigen::Matrix3d& dinertia_dmass_m2);

  /// Air data of the last derivative() call, per lane.
  const double* altitude_m() const { return air_.col(kAirAltitude); }
  const double* mach() const { return air_.col(kAirMach); }
  const double* qbar_pa() const { return air_.col(kAirQbar); }
  const double* pressure_pa() const { return air_.col(kAirPressure); }

  /// [m/s] velocity of Bcm relative to the air, body axes, and [kg/m^3] density, of the last call.
  const double* air_velocity_B_mps(int axis) const { return air_.col(kAirU + axis); }
  const double* density_kgpm3() const { return air_.col(kAirDensity); }
  /// [m/s^2] specific force (all non-gravitational forces / mass, body axes) of the last call: what
  /// an accelerometer at Bcm measures.
  const double* specific_force_B_mps2(int axis) const { return air_.col(kAirFx + axis); }

  /// Per-lane dispersion factors (default 1): axial-force coefficient scale, normal-force scale
  /// (applied to CS, CN and the static moment coefficients Cl, Cm, Cn), and air-density scale.
  double* ca_scale() { return scale_.col(kScaleCa); }
  double* cn_scale() { return scale_.col(kScaleCn); }
  double* density_scale() { return scale_.col(kScaleDensity); }
  /// Per-lane factor on the static pitch and yaw moment coefficients (on top of cn_scale: a shift
  /// of the centre of pressure), 1 nominal.
  double* cm_scale() { return scale_.col(kScaleCm); }
  /// Gives lane `lane` its own wind profile (instead of the model's); the profile must be valid.
  void set_lane_wind(int lane, const WindProfile& wind);

  /// Aero database queries clamped to the table edge since construction (all lanes).
  long clamped_queries() const { return clamped_queries_; }

  const RigidBodyModel& model() const { return model_; }

 private:
  enum Ext { kExtForce = 0, kExtMoment = 3, kExtMassFlow = 6, kExtPressureArea = 7, kExtPressureMoment = 10, kNumExt = 13 };
  enum Mass { kMassInertia = 0, kMassInertiaRate = 6, kMassRef = 12, kMassCg = 13, kNumMass = 16 };
  enum Air {
    kAirAltitude = 0, kAirDensity, kAirPressure, kAirMach, kAirQbar, kAirSpeed, kAirU, kAirV, kAirW,
    kAirP, kAirQ, kAirR, kAirAlpha, kAirBeta, kAirFx, kAirFy, kAirFz, kNumAir
  };
  enum Scale { kScaleCa = 0, kScaleCn, kScaleDensity, kScaleCm, kNumScale };
  enum Coef { kCA = 0, kCS, kCN, kCl, kCm, kCn, kClp, kCmq, kCnr, kNumCoef };

  /// Fills the body-axis coefficient arrays for lanes [0, n) from the aero database.
  void lookup_coefficients(int n);

  RigidBodyModel model_;
  FastEllipsoid ellipsoid_;
  bool calm_;
  bool axisymmetric_table_ = false;
  std::vector<int> table_slot_;  ///< for each table coefficient, its Coef slot (or -1: unused)
  std::vector<double*> table_outputs_;  ///< output column per table coefficient (built once)
  double s_ref_m2_ = 0, c_ref_m_ = 0, b_ref_m_ = 0;
  Eigen::Vector3d p_BoMrp_B_m_ = Eigen::Vector3d::Zero();
  long clamped_queries_ = 0;
  BatchState ext_;    ///< external force/moment/flow/pressure terms
  BatchState mass_;   ///< per-lane mass properties
  BatchState wind_;   ///< wind NED (3), filled per evaluation when the wind is not calm
  BatchState air_;    ///< per-evaluation air data
  BatchState coef_;   ///< per-lane body-axis aero coefficients (constant, or looked up each evaluation)
  BatchState table_out_;  ///< raw table outputs, one column per table coefficient
  BatchState scale_;      ///< per-lane dispersion factors
  std::vector<WindProfile> lane_wind_;  ///< per-lane wind profiles (empty: the model's for all)
};

}  // namespace touchdown::core
