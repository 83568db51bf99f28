#pragma once
/// The body's aerodynamic force and moment as the GNC models them: the vehicle's axisymmetric
/// table (CA, CN, Cm against the total angle of attack, at beta = 0) resolved into body axes the
/// way RigidBodyDynamics does (core/rigid_body.h), without the per-run dispersion scales the GNC
/// does not know, and without the grid fins. Used for the attitude loop's feedforward and gain
/// schedule, the holdable cone and the in-flight wind estimate (core/src/mission.cpp).
/// Validity: the table's range (clamped outside it); quasi-steady (no rate damping).
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <vector>

#include "aerodb/aero_table.h"

namespace touchdown::core {

/// Indices of CA, CN and Cm in the vehicle's body table (-1 where absent), looked up once per batch:
/// the GNC asks for them several times per lane and step, and a name search per call was 1 % of a
/// campaign's CPU (string compares).
struct BodyCoefficients {
  int ca = -1, cn = -1, cm = -1;
};
BodyCoefficients body_coefficients(const aerodb::AeroTable& table);

/// Body-axis pitching-moment slope about the CG [N m / rad] at the total angle of attack
/// `alpha_t_rad` from two table lookups (positive: statically unstable), for the gain schedule.
double aero_stiffness_nmprad(const aerodb::AeroTable& table, const BodyCoefficients& ix, double mach,
                             double alpha_t_rad, double qbar_pa, double cg_x_m);

/// [N m] Aerodynamic moment about the CG `cg_B_m`, body axes, of the body for the velocity
/// relative to the air `v_air_B` [m/s] (zero below 1 m/s or without dynamic pressure).
Eigen::Vector3d body_aero_moment_B_nm(const aerodb::AeroTable& table, const BodyCoefficients& ix, double mach,
                                      const Eigen::Vector3d& v_air_B, double qbar_pa, const Eigen::Vector3d& cg_B_m);

/// Work arrays of body_aero_moments_B_nm and aero_stiffnesses_nmprad (reused across calls; not
/// shared across threads).
struct BodyAeroScratch {
  std::vector<int> lanes;
  std::vector<double> mach, alpha, zero, sin_phi, cos_phi;
  std::array<std::vector<double>, aerodb::AeroTable::kMaxCoefficients> coef, coef_hi;
};

/// aero_stiffness_nmprad for the lanes i < n with `on[i] != 0`, into out[i] (other lanes are not
/// written), with the table lookups of all of them in two batches: the same bits lane by lane
/// (test BodyAero.TheBatchedStiffnessIsTheOneLaneStiffnessBitForBit).
void aero_stiffnesses_nmprad(const aerodb::AeroTable& table, const BodyCoefficients& ix, int n, const std::uint8_t* on,
                             const double* mach, const double* alpha_t_rad, const double* qbar_pa, const double* cg_x_m,
                             double* out, BodyAeroScratch& scratch);

/// body_aero_moment_B_nm for lanes 0..n-1 of structure-of-arrays inputs, with one batched table
/// lookup: the same bits as the one-lane function, lane by lane (test
/// BodyAero.TheBatchedMomentIsTheOneLaneMomentBitForBit). Lanes with `on[i] == 0` get zero.
void body_aero_moments_B_nm(const aerodb::AeroTable& table, const BodyCoefficients& ix, int n, const std::uint8_t* on,
                            const double* mach, const std::array<const double*, 3>& v_air_B_mps, const double* qbar_pa,
                            const std::array<const double*, 3>& cg_B_m, const std::array<double*, 3>& moment_B_nm,
                            BodyAeroScratch& scratch);

/// body_aero_force_B_n for lanes 0..n-1 of structure-of-arrays inputs, with one batched table
/// lookup: the same bits as the one-lane function, lane by lane (test
/// BodyAero.TheBatchedForceIsTheOneLaneForceBitForBit). Lanes with `on[i] == 0` get zero.
void body_aero_forces_B_n(const aerodb::AeroTable& table, const BodyCoefficients& ix, int n, const std::uint8_t* on,
                          const double* mach, const std::array<const double*, 3>& v_air_B_mps, const double* qbar_pa,
                          const std::array<double*, 3>& force_B_n, BodyAeroScratch& scratch);

/// [N] Aerodynamic force of the body, body axes, for the velocity relative to the air `v_air_B`.
/// The normal force lies in the plane of x_B and the crossflow, against the crossflow for CN > 0:
/// (-q S CA, -q S CN sin(phi), -q S CN cos(phi)) with phi = atan2(v_y, v_z), as in the dynamics.
Eigen::Vector3d body_aero_force_B_n(const aerodb::AeroTable& table, const BodyCoefficients& ix, double mach,
                                    const Eigen::Vector3d& v_air_B, double qbar_pa);

}  // namespace touchdown::core
