#pragma once
/// Earth shape and rotation: WGS-84 constants and geodetic <-> ECEF conversion.
///
/// Source: NIMA TR8350.2, "Department of Defense World Geodetic System 1984", 3rd ed. (amended
/// 2000), table 3.1 (defining parameters a, 1/f, GM, omega). The ellipsoidal conversions use
/// GeographicLib 2.1's Geocentric::WGS84() (forward: closed form; reverse: Vermeille, J. Geodesy 76
/// (2002) 451-454, with Karney's changes, arXiv:1102.1215 app. B): error below 7 nm within 5000 km
/// of the ellipsoid, close to round-off beyond. The spherical option is a closed form. Valid for
/// every finite position; at the Earth's centre and on the polar axis longitude is undefined and 0
/// is returned.
///
/// Frames and points: see core/frames.h. `p_EP_E_m` is the position of a point P relative to the
/// Earth's centre (origin of E), in E components.
#include "core/fast_geodesy.h"
#include "core/frames.h"

namespace touchdown::core {

/// WGS-84 defining parameters (NIMA TR8350.2, 3rd ed., table 3.1).
namespace wgs84 {
inline constexpr double kA_m = 6378137.0,    ///< [m] semi-major axis
    kF = 1.0 / 298.257223563,                ///< flattening (defining 1/f = 298.257223563)
    kGM_m3ps2 = 3.986004418e14,              ///< [m^3/s^2] gravitational constant incl. atmosphere
    kOmega_radps = 7.292115e-5;              ///< [rad/s] nominal mean angular velocity of the Earth
}  // namespace wgs84

/// Shape of the Earth used for geodesy and altitude.
enum class EarthShape {
  wgs84_ellipsoid,  ///< WGS-84 ellipsoid; latitude is geodetic, altitude is height above the ellipsoid
  sphere,           ///< sphere of EarthModel::sphere_radius_m; latitude is geocentric, altitude |r| - R
};

/// Earth used by a simulation: shape for geodesy/altitude and whether it rotates.
struct EarthModel {
  EarthShape shape = EarthShape::wgs84_ellipsoid;  ///< geodesy and altitude reference
  bool rotating = true;                           ///< false: E is treated as inertial (omega = 0)
  double sphere_radius_m = wgs84::kA_m;           ///< [m] used when shape == sphere
  /// [rad/s] Earth rotation rate about E z: wgs84::kOmega_radps if rotating, else 0.
  double omega_radps() const;
};

/// The shape of `earth` in the form of the closed-form conversion (core/fast_geodesy.h): the
/// WGS-84 ellipsoid, or the sphere (flattening 0: geocentric latitude, as geodetic_from_ecef).
inline FastEllipsoid fast_ellipsoid(const EarthModel& earth) {
  return earth.shape == EarthShape::sphere ? FastEllipsoid::from_a_f(earth.sphere_radius_m, 0.0)
                                           : FastEllipsoid::from_a_f(wgs84::kA_m, wgs84::kF);
}

/// Geodetic coordinates (geocentric latitude for EarthShape::sphere).
struct Geodetic {
  double lat_rad;  ///< [rad] latitude, positive north, in [-pi/2, pi/2]
  double lon_rad;  ///< [rad] longitude, positive east (outputs in (-pi, pi])
  double alt_m;    ///< [m] height above the ellipsoid (or the sphere)
};

/// ECEF position p_EP_E_m [m] of the point with coordinates `g` on `earth`.
/// Precondition (TOUCHDOWN_CHECK): g finite, |lat| <= pi/2 (+1e-12 rad rounding slack).
Vec3 ecef_from_geodetic(const EarthModel& earth, const Geodetic& g);

/// Geodetic coordinates of the ECEF position `p_E_m` [m] on `earth` (inverse of ecef_from_geodetic
/// to within 7 nm near the Earth). Longitude in (-pi, pi]; on the polar axis longitude is 0.
/// Precondition (TOUCHDOWN_CHECK): p_E_m finite.
Geodetic geodetic_from_ecef(const EarthModel& earth, const Vec3& p_E_m);

/// Rotation from the local NED frame N at (lat, lon) to E: x_E = R_EN * x_N. For the ellipsoid,
/// `lat_rad` is geodetic and N's down is the ellipsoid normal; for the sphere, `lat_rad` is
/// geocentric and down is -r (geocentric NED). Same matrix as R_EN_from_geodetic(lat, lon).
Mat3 R_EN(const EarthModel& earth, double lat_rad, double lon_rad);

}  // namespace touchdown::core
