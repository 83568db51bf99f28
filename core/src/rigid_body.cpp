#include "core/rigid_body.h"

#include <cmath>

#include "core/simd_math.h"

namespace touchdown::core {
namespace {

/// R_EB from a possibly unnormalised q_EB (w, x, y, z), normalised first; inline for the lane loops.
/// Recomputed in each pass rather than stored: 9 arrays per lane cost more memory traffic than
/// ~30 flops.
inline void dcm_from_unnormalised_quaternion(double qw, double qx, double qy, double qz, double& r00, double& r01,
                                             double& r02, double& r10, double& r11, double& r12, double& r20,
                                             double& r21, double& r22) {
  const double inv_qn = 1.0 / std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
  const double q0 = qw * inv_qn, q1 = qx * inv_qn, q2 = qy * inv_qn, q3 = qz * inv_qn;
  r00 = 1.0 - 2.0 * (q2 * q2 + q3 * q3);
  r01 = 2.0 * (q1 * q2 - q0 * q3);
  r02 = 2.0 * (q1 * q3 + q0 * q2);
  r10 = 2.0 * (q1 * q2 + q0 * q3);
  r11 = 1.0 - 2.0 * (q1 * q1 + q3 * q3);
  r12 = 2.0 * (q2 * q3 - q0 * q1);
  r20 = 2.0 * (q1 * q3 - q0 * q2);
  r21 = 2.0 * (q2 * q3 + q0 * q1);
  r22 = 1.0 - 2.0 * (q1 * q1 + q2 * q2);
}

}  // namespace

RigidBodyDynamics::RigidBodyDynamics(RigidBodyModel model, int max_lanes)
    : model_(std::move(model)),
      ellipsoid_(fast_ellipsoid(model_.earth)),
      calm_(model_.wind.altitude_m.empty() ||
            [&] {
              for (const auto& v : model_.wind.v_wind_N_mps)
                if (v.squaredNorm() != 0.0) return false;
              return true;
            }()),
      ext_(max_lanes, kNumExt),
      mass_(max_lanes, kNumMass),
      wind_(max_lanes, 3),
      air_(max_lanes, kNumAir),
      coef_(max_lanes, kNumCoef),
      table_out_(max_lanes, static_cast<int>(aerodb::AeroTable::kMaxCoefficients)),
      scale_(max_lanes, kNumScale) {
  for (int i = 0; i < mass_.n_padded(); ++i) set_mass_properties(i, model_.mass, model_.dinertia_dmass_m2);
  for (int c = 0; c < kNumScale; ++c)
    for (int i = 0; i < scale_.n_padded(); ++i) scale_.at(c, i) = 1.0;
  if (model_.aero_table) {
    const aerodb::AeroTable& t = *model_.aero_table;
    const aerodb::AeroMetadata& md = t.metadata();
    s_ref_m2_ = md.ref_area_m2;
    c_ref_m_ = md.ref_length_m;
    b_ref_m_ = md.ref_span_m;
    if (md.mrp_B_m) p_BoMrp_B_m_ = Eigen::Vector3d((*md.mrp_B_m)[0], (*md.mrp_B_m)[1], (*md.mrp_B_m)[2]);
    axisymmetric_table_ = t.axes().size() >= 3 && t.axes()[2].values.size() == 1 && t.axes()[2].values[0] == 0.0;
    static const char* kNames[kNumCoef] = {"CA", "CS", "CN", "Cl", "Cm", "Cn", "Clp", "Cmq", "Cnr"};
    for (const std::string& name : t.coefficient_names()) {
      int slot = -1;
      for (int c = 0; c < kNumCoef; ++c)
        if (name == kNames[c]) slot = c;
      table_slot_.push_back(slot);
    }
    TOUCHDOWN_CHECK(table_slot_.size() <= aerodb::AeroTable::kMaxCoefficients);
    for (std::size_t c = 0; c < table_slot_.size(); ++c) table_outputs_.push_back(table_out_.col(static_cast<int>(c)));
    // Checked when the vehicle is read (vehicle_config.cpp); here a programmer error.
    TOUCHDOWN_CHECK(t.axes().size() == 3 || t.axes()[3].name == "altitude_m", "fourth aero axis", t.axes()[3].name);
  } else {
    const ConstantAero& a = model_.aero;
    s_ref_m2_ = a.ref_area_m2;
    c_ref_m_ = a.ref_length_m;
    b_ref_m_ = a.ref_span_m;
    p_BoMrp_B_m_ = a.p_BoMrp_B_m;
    const double values[kNumCoef] = {a.CA, a.CS, a.CN, a.Cl, a.Cm, a.Cn, a.Clp, a.Cmq, a.Cnr};
    for (int c = 0; c < kNumCoef; ++c)
      for (int i = 0; i < coef_.n_padded(); ++i) coef_.at(c, i) = values[c];
  }
}

void RigidBodyDynamics::set_mass_properties(int lane, const MassProperties& mass, const Eigen::Matrix3d& di) {
  const Eigen::Matrix3d& i = mass.inertia_kgm2;
  const double inertia[6] = {i(0, 0), i(1, 1), i(2, 2), i(0, 1), i(0, 2), i(1, 2)};
  const double rate[6] = {di(0, 0), di(1, 1), di(2, 2), di(0, 1), di(0, 2), di(1, 2)};
  for (int c = 0; c < 6; ++c) {
    mass_.at(kMassInertia + c, lane) = inertia[c];
    mass_.at(kMassInertiaRate + c, lane) = rate[c];
  }
  mass_.at(kMassRef, lane) = mass.mass_kg;
  for (int k = 0; k < 3; ++k) mass_.at(kMassCg + k, lane) = mass.p_BoBcm_B_m[k];
}

void RigidBodyDynamics::set_lane_wind(int lane, const WindProfile& wind) {
  TOUCHDOWN_CHECK(lane >= 0 && lane < wind_.n_padded(), lane);
  TOUCHDOWN_CHECK(!wind.altitude_m.empty() && wind.altitude_m.size() == wind.v_wind_N_mps.size());
  if (lane_wind_.empty()) lane_wind_.assign(static_cast<std::size_t>(wind_.n_padded()), model_.wind);
  lane_wind_[static_cast<std::size_t>(lane)] = wind;
  calm_ = false;
}

void RigidBodyDynamics::lookup_coefficients(int n) {
  const aerodb::AeroTable& table = *model_.aero_table;
  const double* u = air_.col(kAirU);
  const double* v = air_.col(kAirV);
  const double* w = air_.col(kAirW);
  const double* speed = air_.col(kAirSpeed);
  double* alpha = air_.col(kAirAlpha);
  double* beta = air_.col(kAirBeta);
  // simd_math::atan2 is inline arithmetic, not a library call (glibc's is); within 2 ulp of
  // std::atan2 (core/simd_math.h; g++ 12 does not vectorise it yet).
  if (axisymmetric_table_) {
#pragma omp simd
    for (int i = 0; i < n; ++i) {
      alpha[i] = simd_math::atan2(std::sqrt(v[i] * v[i] + w[i] * w[i]), u[i]);  // total angle of attack
      beta[i] = 0.0;
    }
  } else {
    for (int i = 0; i < n; ++i) {
      alpha[i] = simd_math::atan2(w[i], u[i]);
      beta[i] = speed[i] > 0.0 ? std::asin(std::fmin(1.0, std::fmax(-1.0, v[i] / speed[i]))) : 0.0;
    }
  }
  const std::vector<double*>& outputs = table_outputs_;
  // A table with a fourth axis (altitude) is looked up at the lane's altitude.
  const double* fourth = table.axes().size() > 3 ? air_.col(kAirAltitude) : nullptr;
  clamped_queries_ += static_cast<long>(table.lookup(static_cast<std::size_t>(n), air_.col(kAirMach), alpha, beta,
                                                     fourth, outputs, aerodb::OutOfRange::kClamp));
  for (int c = 0; c < kNumCoef; ++c) {
    double* dst = coef_.col(c);
    for (int i = 0; i < n; ++i) dst[i] = 0.0;
  }
  for (std::size_t c = 0; c < table_slot_.size(); ++c) {
    if (table_slot_[c] < 0) continue;
    const double* src = outputs[c];
    double* dst = coef_.col(table_slot_[c]);
    for (int i = 0; i < n; ++i) dst[i] = src[i];
  }
  if (axisymmetric_table_) {
    // Resolve the plane-of-alpha_t coefficients into body axes with phi_a = atan2(v, w).
    double* cs = coef_.col(kCS);
    double* cn = coef_.col(kCN);
    double* cm = coef_.col(kCm);
    double* cyaw = coef_.col(kCn);
    double* cnr = coef_.col(kCnr);
    const double* cmq = coef_.col(kCmq);
#pragma omp simd
    for (int i = 0; i < n; ++i) {
      const double cross = std::sqrt(v[i] * v[i] + w[i] * w[i]);
      const double inv = cross > 1e-12 ? 1.0 / cross : 0.0;
      const double sin_phi = v[i] * inv;
      const double cos_phi = cross > 1e-12 ? w[i] * inv : 1.0;
      const double cn_total = cn[i], cm_total = cm[i];
      cs[i] = -cn_total * sin_phi;
      cn[i] = cn_total * cos_phi;
      cm[i] = cm_total * cos_phi;
      cyaw[i] = -cm_total * sin_phi;
      cnr[i] = cmq[i];
    }
  }
}

void RigidBodyDynamics::derivative(double /*t_s*/, const StateView& x, const StateView& dx) {
  const int n = x.n;
  TOUCHDOWN_CHECK(n <= ext_.n_padded() && dx.n == n, n, ext_.n_padded(), dx.n);

  const double* __restrict px = x.col(kPx);
  const double* __restrict py = x.col(kPy);
  const double* __restrict pz = x.col(kPz);
  const double* __restrict vx = x.col(kVx);
  const double* __restrict vy = x.col(kVy);
  const double* __restrict vz = x.col(kVz);
  const double* __restrict qw = x.col(kQw);
  const double* __restrict qx = x.col(kQx);
  const double* __restrict qy = x.col(kQy);
  const double* __restrict qz = x.col(kQz);
  const double* __restrict wx = x.col(kWx);
  const double* __restrict wy = x.col(kWy);
  const double* __restrict wz = x.col(kWz);
  const double* __restrict mass = x.col(kMass);

  const FastEllipsoid el = ellipsoid_;
  const double omega = model_.earth.omega_radps();
  const GravityField grav = model_.gravity;
  const Us76TableView atm = us76_table().view();  // loop-invariant copy, see atmosphere.h
  const double atm_on = model_.atmosphere ? 1.0 : 0.0;
  const double* __restrict density_scale = scale_.col(kScaleDensity);

  double* __restrict wind_n = wind_.col(0);
  double* __restrict wind_e = wind_.col(1);
  double* __restrict wind_d = wind_.col(2);
  // Wind is a table lookup by altitude with a search: done in its own (scalar) pass, only when
  // there is wind, so that the loops below stay branch-free. The altitudes come first, in a
  // vectorised loop (into the wind's north column, overwritten by the lookup).
  if (!calm_) {
#pragma omp simd
    for (int i = 0; i < n; ++i) {
      double sl, cl, so, co;
      fast_geodetic(el, px[i], py[i], pz[i], sl, cl, so, co, wind_n[i]);
    }
    for (int i = 0; i < n; ++i) {
      const double h = wind_n[i];
      const Eigen::Vector3d w = lane_wind_.empty() ? model_.wind.at(h) : lane_wind_[static_cast<std::size_t>(i)].at(h);
      wind_n[i] = w.x();
      wind_e[i] = w.y();
      wind_d[i] = w.z();
    }
  } else {
    for (int i = 0; i < n; ++i) wind_n[i] = wind_e[i] = wind_d[i] = 0.0;
  }

  // ---- Pass 1: attitude, position, atmosphere, air-relative velocity and rates -----------------
  double* __restrict air_alt = air_.col(kAirAltitude);
  double* __restrict air_rho = air_.col(kAirDensity);
  double* __restrict air_p = air_.col(kAirPressure);
  double* __restrict air_mach = air_.col(kAirMach);
  double* __restrict air_qbar = air_.col(kAirQbar);
  double* __restrict air_speed = air_.col(kAirSpeed);
  double* __restrict air_u = air_.col(kAirU);
  double* __restrict air_v = air_.col(kAirV);
  double* __restrict air_w = air_.col(kAirW);
  double* __restrict rate_p = air_.col(kAirP);
  double* __restrict rate_q = air_.col(kAirQ);
  double* __restrict rate_r = air_.col(kAirR);
#pragma omp simd
  for (int i = 0; i < n; ++i) {
    double r00, r01, r02, r10, r11, r12, r20, r21, r22;
    dcm_from_unnormalised_quaternion(qw[i], qx[i], qy[i], qz[i], r00, r01, r02, r10, r11, r12, r20, r21, r22);
    double sin_lat, cos_lat, sin_lon, cos_lon, alt;
    fast_geodetic(el, px[i], py[i], pz[i], sin_lat, cos_lat, sin_lon, cos_lon, alt);
    double temp_k, pres_pa, rho, a_sound;
    atm.eval(alt, temp_k, pres_pa, rho, a_sound);
    rho *= atm_on * density_scale[i];
    pres_pa *= atm_on;
    // v_air_E = v_EBcm_E - R_EN v_wind_N, then body axes with R_BE = R_EB^T.
    const double wn = wind_n[i], we = wind_e[i], wd = wind_d[i];
    const double wind_x = -sin_lat * cos_lon * wn - sin_lon * we - cos_lat * cos_lon * wd;
    const double wind_y = -sin_lat * sin_lon * wn + cos_lon * we - cos_lat * sin_lon * wd;
    const double wind_z = cos_lat * wn - sin_lat * wd;
    const double ax_e = vx[i] - wind_x, ay_e = vy[i] - wind_y, az_e = vz[i] - wind_z;
    const double u = r00 * ax_e + r10 * ay_e + r20 * az_e;
    const double v = r01 * ax_e + r11 * ay_e + r21 * az_e;
    const double w = r02 * ax_e + r12 * ay_e + r22 * az_e;
    const double speed = std::sqrt(u * u + v * v + w * w);
    air_alt[i] = alt;
    air_rho[i] = rho;
    air_p[i] = pres_pa;
    air_speed[i] = speed;
    air_mach[i] = speed / a_sound;
    air_qbar[i] = 0.5 * rho * speed * speed;
    air_u[i] = u;
    air_v[i] = v;
    air_w[i] = w;
    // Body rates relative to the Earth (the air mass co-rotates): w_EB_B = w_IB_B - R_BE w_IE_E.
    rate_p[i] = wx[i] - omega * r20;
    rate_q[i] = wy[i] - omega * r21;
    rate_r[i] = wz[i] - omega * r22;
  }

  // ---- Pass 2: aerodynamic coefficients (one batched table lookup) -------------------------------
  const bool aero_on = model_.has_aero && model_.atmosphere;
  if (aero_on && model_.aero_table) lookup_coefficients(n);

  // ---- Pass 3: forces, moments and the equations of motion --------------------------------------
  const double* __restrict c_a = coef_.col(kCA);
  const double* __restrict c_s = coef_.col(kCS);
  const double* __restrict c_n = coef_.col(kCN);
  const double* __restrict c_l = coef_.col(kCl);
  const double* __restrict c_m = coef_.col(kCm);
  const double* __restrict c_yaw = coef_.col(kCn);
  const double* __restrict c_lp = coef_.col(kClp);
  const double* __restrict c_mq = coef_.col(kCmq);
  const double* __restrict c_nr = coef_.col(kCnr);
  const double* __restrict fx_ext = ext_.col(kExtForce);
  const double* __restrict fy_ext = ext_.col(kExtForce + 1);
  const double* __restrict fz_ext = ext_.col(kExtForce + 2);
  const double* __restrict mx_ext = ext_.col(kExtMoment);
  const double* __restrict my_ext = ext_.col(kExtMoment + 1);
  const double* __restrict mz_ext = ext_.col(kExtMoment + 2);
  const double* __restrict mdot_out = ext_.col(kExtMassFlow);
  const double* __restrict pax = ext_.col(kExtPressureArea);
  const double* __restrict pay = ext_.col(kExtPressureArea + 1);
  const double* __restrict paz = ext_.col(kExtPressureArea + 2);
  const double* __restrict pmx = ext_.col(kExtPressureMoment);
  const double* __restrict pmy = ext_.col(kExtPressureMoment + 1);
  const double* __restrict pmz = ext_.col(kExtPressureMoment + 2);
  const double* __restrict i_xx0 = mass_.col(kMassInertia), *__restrict i_yy0 = mass_.col(kMassInertia + 1);
  const double* __restrict i_zz0 = mass_.col(kMassInertia + 2), *__restrict i_xy0 = mass_.col(kMassInertia + 3);
  const double* __restrict i_xz0 = mass_.col(kMassInertia + 4), *__restrict i_yz0 = mass_.col(kMassInertia + 5);
  const double* __restrict di_xx = mass_.col(kMassInertiaRate), *__restrict di_yy = mass_.col(kMassInertiaRate + 1);
  const double* __restrict di_zz = mass_.col(kMassInertiaRate + 2), *__restrict di_xy = mass_.col(kMassInertiaRate + 3);
  const double* __restrict di_xz = mass_.col(kMassInertiaRate + 4), *__restrict di_yz = mass_.col(kMassInertiaRate + 5);
  const double* __restrict m_ref = mass_.col(kMassRef);
  const double* __restrict cg_x = mass_.col(kMassCg), *__restrict cg_y = mass_.col(kMassCg + 1);
  const double* __restrict cg_z = mass_.col(kMassCg + 2);

  double* __restrict dpx = dx.col(kPx);
  double* __restrict dpy = dx.col(kPy);
  double* __restrict dpz = dx.col(kPz);
  double* __restrict dvx = dx.col(kVx);
  double* __restrict dvy = dx.col(kVy);
  double* __restrict dvz = dx.col(kVz);
  double* __restrict dqw = dx.col(kQw);
  double* __restrict dqx = dx.col(kQx);
  double* __restrict dqy = dx.col(kQy);
  double* __restrict dqz = dx.col(kQz);
  double* __restrict dwx = dx.col(kWx);
  double* __restrict dwy = dx.col(kWy);
  double* __restrict dwz = dx.col(kWz);
  double* __restrict dmass = dx.col(kMass);

  const double* __restrict ca_scale = scale_.col(kScaleCa);
  const double* __restrict cn_scale = scale_.col(kScaleCn);
  const double* __restrict cm_scale = scale_.col(kScaleCm);
  double* __restrict sf_x = air_.col(kAirFx);
  double* __restrict sf_y = air_.col(kAirFy);
  double* __restrict sf_z = air_.col(kAirFz);
  const double aero_gain = aero_on ? 1.0 : 0.0;
  const double s_ref = s_ref_m2_, c_ref = c_ref_m_, b_ref = b_ref_m_;
  const double cd = model_.aero_table ? 0.0 : model_.aero.CD;
  const double mrp_x = p_BoMrp_B_m_.x(), mrp_y = p_BoMrp_B_m_.y(), mrp_z = p_BoMrp_B_m_.z();
  const double k_p = model_.rate_derivatives_per_radps.x(), k_q = model_.rate_derivatives_per_radps.y();
  const double k_r = model_.rate_derivatives_per_radps.z();

#pragma omp simd
  for (int i = 0; i < n; ++i) {
    double r00, r01, r02, r10, r11, r12, r20, r21, r22;
    dcm_from_unnormalised_quaternion(qw[i], qx[i], qy[i], qz[i], r00, r01, r02, r10, r11, r12, r20, r21, r22);
    const double rho = air_rho[i], speed = air_speed[i], pamb = air_p[i];
    const double u = air_u[i], v = air_v[i], w = air_w[i];
    const double p = rate_p[i], q = rate_q[i], r = rate_r[i];

    // Aerodynamic force (body axes): body coefficients plus drag along -v_air.
    // Drag: qbar S CD v/|v| = 0.5 rho S CD |v| v (no division at zero airspeed).
    const double qs = air_qbar[i] * s_ref * aero_gain;
    const double drag_k = 0.5 * rho * s_ref * cd * speed * aero_gain;
    const double ka = ca_scale[i], kn = cn_scale[i];
    const double fa_x = -qs * c_a[i] * ka - drag_k * u;
    const double fa_y = qs * c_s[i] * kn - drag_k * v;
    const double fa_z = -qs * c_n[i] * kn - drag_k * w;
    // Moment about the MRP: static plus damping, with qbar (p b / 2V) = 0.25 rho V p b.
    const double damp = 0.25 * rho * speed * s_ref * aero_gain;
    // Dimensional rate derivatives (thesis form) add qbar S b (p Cl_p) etc.
    const double ma_x = qs * b_ref * (c_l[i] * kn + k_p * p) + damp * b_ref * b_ref * c_lp[i] * p;
    const double km = kn * cm_scale[i];
    const double ma_y = qs * c_ref * (c_m[i] * km + k_q * q) + damp * c_ref * c_ref * c_mq[i] * q;
    const double ma_z = qs * b_ref * (c_yaw[i] * km + k_r * r) + damp * b_ref * b_ref * c_nr[i] * r;
    // Transfer to Bcm: M_Bcm = M_MRP + (p_MRP - p_Bcm) x F; add external and pressure terms.
    const double arm_x = mrp_x - cg_x[i], arm_y = mrp_y - cg_y[i], arm_z = mrp_z - cg_z[i];
    const double f_x = fa_x + fx_ext[i] - pamb * pax[i];
    const double f_y = fa_y + fy_ext[i] - pamb * pay[i];
    const double f_z = fa_z + fz_ext[i] - pamb * paz[i];
    const double m_x = ma_x + arm_y * fa_z - arm_z * fa_y + mx_ext[i] - pamb * pmx[i];
    const double m_y = ma_y + arm_z * fa_x - arm_x * fa_z + my_ext[i] - pamb * pmy[i];
    const double m_z = ma_z + arm_x * fa_y - arm_y * fa_x + mz_ext[i] - pamb * pmz[i];

    // Gravitation and translational acceleration in ECEF.
    double gx, gy, gz;
    gravitation_E(grav, px[i], py[i], pz[i], gx, gy, gz);
    const double inv_m = 1.0 / mass[i];
    sf_x[i] = f_x * inv_m;
    sf_y[i] = f_y * inv_m;
    sf_z[i] = f_z * inv_m;
    const double fe_x = r00 * f_x + r01 * f_y + r02 * f_z;
    const double fe_y = r10 * f_x + r11 * f_y + r12 * f_z;
    const double fe_z = r20 * f_x + r21 * f_y + r22 * f_z;
    dpx[i] = vx[i];
    dpy[i] = vy[i];
    dpz[i] = vz[i];
    dvx[i] = fe_x * inv_m + gx + 2.0 * omega * vy[i] + omega * omega * px[i];
    dvy[i] = fe_y * inv_m + gy - 2.0 * omega * vx[i] + omega * omega * py[i];
    dvz[i] = fe_z * inv_m + gz;

    // Rotational dynamics with inertia linear in mass about the lane's reference point.
    const double mdot = -mdot_out[i];
    const double dm = mass[i] - m_ref[i];
    const double jxx = i_xx0[i] + di_xx[i] * dm, jyy = i_yy0[i] + di_yy[i] * dm, jzz = i_zz0[i] + di_zz[i] * dm;
    const double jxy = i_xy0[i] + di_xy[i] * dm, jxz = i_xz0[i] + di_xz[i] * dm, jyz = i_yz0[i] + di_yz[i] * dm;
    const double o1 = wx[i], o2 = wy[i], o3 = wz[i];
    const double h1 = jxx * o1 + jxy * o2 + jxz * o3;
    const double h2 = jxy * o1 + jyy * o2 + jyz * o3;
    const double h3 = jxz * o1 + jyz * o2 + jzz * o3;
    // Right-hand side M - w x H - (dI/dm mdot) w.
    const double b1 = m_x - (o2 * h3 - o3 * h2) - mdot * (di_xx[i] * o1 + di_xy[i] * o2 + di_xz[i] * o3);
    const double b2 = m_y - (o3 * h1 - o1 * h3) - mdot * (di_xy[i] * o1 + di_yy[i] * o2 + di_yz[i] * o3);
    const double b3 = m_z - (o1 * h2 - o2 * h1) - mdot * (di_xz[i] * o1 + di_yz[i] * o2 + di_zz[i] * o3);
    // Solve the symmetric 3x3 system by its adjugate.
    const double c00 = jyy * jzz - jyz * jyz, c01 = jxz * jyz - jxy * jzz, c02 = jxy * jyz - jxz * jyy;
    const double c11 = jxx * jzz - jxz * jxz, c12 = jxy * jxz - jxx * jyz, c22 = jxx * jyy - jxy * jxy;
    const double inv_det = 1.0 / (jxx * c00 + jxy * c01 + jxz * c02);
    dwx[i] = (c00 * b1 + c01 * b2 + c02 * b3) * inv_det;
    dwy[i] = (c01 * b1 + c11 * b2 + c12 * b3) * inv_det;
    dwz[i] = (c02 * b1 + c12 * b2 + c22 * b3) * inv_det;

    // Quaternion kinematics with Earth-relative body rates (on the stored, unnormalised q, so that
    // the norm is conserved by the exact flow and its drift is only integrator error).
    dqw[i] = 0.5 * (-qx[i] * p - qy[i] * q - qz[i] * r);
    dqx[i] = 0.5 * (qw[i] * p + qy[i] * r - qz[i] * q);
    dqy[i] = 0.5 * (qw[i] * q + qz[i] * p - qx[i] * r);
    dqz[i] = 0.5 * (qw[i] * r + qx[i] * q - qy[i] * p);
    dmass[i] = mdot;
  }
}

}  // namespace touchdown::core
