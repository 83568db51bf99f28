#include "core/flight.h"

#include <cmath>
#include <numbers>

#include "core/air_data.h"
#include "core/arkode_integrator.h"
#include "core/frames.h"
#include "core/rk4.h"

namespace touchdown::core {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

/// Records one output row of lane 0 of `x` at time t. `dyn` is evaluated once for the air data.
class RowWriter {
 public:
  RowWriter(const ScenarioConfig& scenario, RigidBodyDynamics& dyn, int n_lanes)
      : scenario_(scenario), dyn_(dyn), dx_(n_lanes, kNumRigidStates) {}

  void record(double t_s, const StateView& x, TrajectoryRecorder& out) {
    StateView dx = dx_.view();
    dx.n = x.n;
    dyn_.derivative(t_s, x, dx);
    const EarthModel& earth = scenario_.earth;
    const Vec3 p_E(x.at(kPx, 0), x.at(kPy, 0), x.at(kPz, 0));
    const Vec3 v_E(x.at(kVx, 0), x.at(kVy, 0), x.at(kVz, 0));
    const Quat q_EB = normalized_positive(Quat(x.at(kQw, 0), x.at(kQx, 0), x.at(kQy, 0), x.at(kQz, 0)));
    const Geodetic g = geodetic_from_ecef(earth, p_E);
    const Mat3 R_EN_ = R_EN(earth, g.lat_rad, g.lon_rad);
    const Vec3 v_N = R_EN_.transpose() * v_E;
    const Mat3 R_EB = dcm_from_quat(q_EB);
    const EulerAngles e = euler_from_R_NB(R_EN_.transpose() * R_EB);
    // Air data for alpha/beta (the derivative evaluation gives Mach and qbar).
    const Vec3 wind_E = R_EN_ * scenario_.wind.at(g.alt_m);
    const Vec3 v_air_B = R_EB.transpose() * (v_E - wind_E);
    const AtmosphereSample atm = scenario_.atmosphere == AtmosphereChoice::us76
                                     ? us76(std::fmin(std::fmax(g.alt_m, kUs76MinAltitude_m), kUs76MaxAltitude_m))
                                     : AtmosphereSample{0, 0, 0, 1, 0, false};
    const AirData air = air_data(v_air_B, atm.density_kgpm3, atm.speed_of_sound_mps);
    const double row[] = {t_s,
                          g.lat_rad * kRadToDeg,
                          g.lon_rad * kRadToDeg,
                          g.alt_m,
                          v_N.x(),
                          v_N.y(),
                          v_N.z(),
                          e.yaw_rad * kRadToDeg,
                          e.pitch_rad * kRadToDeg,
                          e.roll_rad * kRadToDeg,
                          x.at(kWx, 0),
                          x.at(kWy, 0),
                          x.at(kWz, 0),
                          x.at(kMass, 0),
                          dyn_.mach()[0],
                          dyn_.qbar_pa()[0],
                          p_E.x(),
                          p_E.y(),
                          p_E.z(),
                          v_E.x(),
                          v_E.y(),
                          v_E.z(),
                          q_EB.w(),
                          q_EB.x(),
                          q_EB.y(),
                          q_EB.z(),
                          air.alpha_rad * kRadToDeg,
                          air.beta_rad * kRadToDeg,
                          air.airspeed_mps};
    out.append(row);
  }

 private:
  const ScenarioConfig& scenario_;
  RigidBodyDynamics& dyn_;
  BatchState dx_;
};

bool finite_lane(const StateView& x, int lane) {
  for (int k = 0; k < kNumRigidStates; ++k)
    if (!std::isfinite(x.at(k, lane))) return false;
  return true;
}

[[noreturn]] void non_finite(double t_s) {
  throw WorkError("the state became non-finite at t = " + std::to_string(t_s) + " s (numerical failure)");
}

FlightResult fly_rk4(const ScenarioConfig& scenario) {
  FlightResult result;
  result.trajectory = TrajectoryRecorder(flight_columns());
  RigidBodyDynamics dyn(rigid_body_model(scenario), kLaneAlign);
  BatchState x(1, kNumRigidStates), x_prev(1, kNumRigidStates), x_try(1, kNumRigidStates);
  initial_state(scenario, x.view(), 0);
  x.fill_padding_from(0);
  Rk4Batch rk4(1, kNumRigidStates);
  auto f = [&](double t, const StateView& xs, const StateView& dxs) { dyn.derivative(t, xs, dxs); };
  RowWriter writer(scenario, dyn, 1);

  // The step divides the output interval exactly, and is at most the requested step.
  const double interval_s = 1.0 / scenario.output_rate_hz;
  const long steps_per_output = std::max(1L, static_cast<long>(std::ceil(interval_s / scenario.rk4_step_s - 1e-9)));
  const double h = interval_s / static_cast<double>(steps_per_output);
  result.step_s = h;
  const long n_outputs = static_cast<long>(std::floor(scenario.duration_s * scenario.output_rate_hz + 1e-9));
  const double t_final = scenario.duration_s;

  auto altitude = [&](const StateView& xs) {
    return geodetic_from_ecef(scenario.earth, Vec3(xs.at(kPx, 0), xs.at(kPy, 0), xs.at(kPz, 0))).alt_m;
  };
  writer.record(0.0, x.view(), result.trajectory);
  long step = 0;
  const long total_steps = n_outputs * steps_per_output;
  double t = 0.0;
  while (true) {
    const bool last_partial = step >= total_steps;
    const double h_step = last_partial ? t_final - t : h;
    if (last_partial && h_step <= 1e-12) break;
    x_prev.copy_from(x);
    rk4.step(f, t, h_step, x.view(), nullptr);
    ++step;
    const double t_next = last_partial ? t_final : static_cast<double>(step) * h;
    result.integrator_steps += 1;
    result.derivative_evaluations += 4;
    if (!finite_lane(x.view(), 0)) non_finite(t_next);
    if (scenario.stop_at_ground && altitude(x.view()) <= 0.0) {
      // Ground contact inside this step: secant iterations on the sub-step length tau with
      // alt(tau) = altitude after an RK4 step of length tau from the state at t.
      double tau_lo = 0.0, alt_lo = altitude(x_prev.view());
      double tau_hi = h_step, alt_hi = altitude(x.view());
      double tau = h_step;
      for (int iter = 0; iter < 30 && std::abs(alt_hi) > 1e-6; ++iter) {
        tau = tau_hi - alt_hi * (tau_hi - tau_lo) / (alt_hi - alt_lo);
        tau = std::fmin(std::fmax(tau, 0.0), h_step);
        x_try.copy_from(x_prev);
        rk4.step(f, t, tau, x_try.view(), nullptr);
        result.derivative_evaluations += 4;
        const double alt_tau = altitude(x_try.view());
        if (alt_tau > 0.0) {
          tau_lo = tau;
          alt_lo = alt_tau;
        } else {
          tau_hi = tau;
          alt_hi = alt_tau;
        }
        if (std::abs(alt_tau) <= 1e-6) {
          tau_hi = tau;
          alt_hi = alt_tau;
          break;
        }
      }
      x_try.copy_from(x_prev);
      rk4.step(f, t, tau_hi, x_try.view(), nullptr);
      result.end = FlightEnd::ground_contact;
      result.t_end_s = t + tau_hi;
      writer.record(result.t_end_s, x_try.view(), result.trajectory);
      result.aero_clamped_queries = dyn.clamped_queries();
      return result;
    }
    t = t_next;
    if (!last_partial && step % steps_per_output == 0) writer.record(t, x.view(), result.trajectory);
    if (last_partial) {
      writer.record(t, x.view(), result.trajectory);
      break;
    }
  }
  result.end = FlightEnd::duration;
  result.t_end_s = t;
  result.aero_clamped_queries = dyn.clamped_queries();
  return result;
}

FlightResult fly_arkode(const ScenarioConfig& scenario) {
  FlightResult result;
  result.trajectory = TrajectoryRecorder(flight_columns());
  RigidBodyDynamics dyn(rigid_body_model(scenario), 1);
  const FastEllipsoid el = fast_ellipsoid(scenario.earth);
  ArkodeIntegrator::Options options;
  options.rtol = scenario.arkode_rtol;
  options.atol = scenario.arkode_atol;
  const int n_roots = scenario.stop_at_ground ? 1 : 0;
  ArkodeIntegrator ark(
      1, kNumRigidStates, [&](double t, const StateView& xs, const StateView& dxs) { dyn.derivative(t, xs, dxs); },
      options, n_roots, [&](double, const StateView& xs, double* g) {
        double sl, cl, so, co, alt;
        fast_geodetic(el, xs.at(kPx, 0), xs.at(kPy, 0), xs.at(kPz, 0), sl, cl, so, co, alt);
        g[0] = alt;
      });
  // ARKODE stores its one lane contiguously (stride 1).
  std::vector<double> packed(kNumRigidStates);
  StateView pv{packed.data(), 1, 1, kNumRigidStates};
  initial_state(scenario, pv, 0);
  ark.reset(0.0, packed.data());
  RowWriter writer(scenario, dyn, 1);
  writer.record(0.0, ark.view(), result.trajectory);
  const long n_outputs = static_cast<long>(std::floor(scenario.duration_s * scenario.output_rate_hz + 1e-9));
  for (long k = 1; k <= n_outputs + 1; ++k) {
    const double t_out = k <= n_outputs ? static_cast<double>(k) / scenario.output_rate_hz : scenario.duration_s;
    if (k == n_outputs + 1 && t_out - static_cast<double>(n_outputs) / scenario.output_rate_hz <= 1e-12) break;
    const auto r = ark.advance_to(t_out);
    if (!finite_lane(ark.view(), 0)) non_finite(r.t_s);
    writer.record(r.t_s, ark.view(), result.trajectory);
    result.t_end_s = r.t_s;
    if (r.root_found) {
      result.end = FlightEnd::ground_contact;
      break;
    }
  }
  result.integrator_steps = ark.steps();
  result.derivative_evaluations = ark.rhs_evals();
  result.aero_clamped_queries = dyn.clamped_queries();
  return result;
}

}  // namespace

const char* to_string(FlightEnd end) {
  switch (end) {
    case FlightEnd::duration: return "duration";
    case FlightEnd::ground_contact: return "ground_contact";
  }
  return "unknown";
}

RigidBodyModel rigid_body_model(const ScenarioConfig& scenario) {
  RigidBodyModel m;
  m.earth = scenario.earth;
  const GravityModel g = scenario.gravity;
  m.gravity = scenario.gravity_constants == "wgs84" ? GravityField::wgs84(g) : GravityField::jgm3(g);
  m.atmosphere = scenario.atmosphere == AtmosphereChoice::us76;
  m.wind = scenario.wind;
  m.mass = scenario.vehicle.mass;
  m.has_aero = scenario.vehicle.has_aero;
  m.aero = scenario.vehicle.aero;
  m.aero_table = scenario.vehicle.aero_table;
  m.rate_derivatives_per_radps = scenario.vehicle.aero_rate_derivatives_per_radps;
  return m;
}

void initial_state(const ScenarioConfig& scenario, const StateView& x, int lane) {
  const InitialConditions& ic = scenario.initial;
  const EarthModel& earth = scenario.earth;
  const Vec3 p_E = ecef_from_geodetic(earth, Geodetic{ic.lat_rad, ic.lon_rad, ic.alt_m});
  const Mat3 R_EN_ = R_EN(earth, ic.lat_rad, ic.lon_rad);
  const Vec3 v_E = R_EN_ * ic.v_EBcm_N_mps;
  const Mat3 R_EB = R_EN_ * R_NB_from_euler(ic.euler);
  const Quat q_EB = quat_from_dcm(R_EB);
  // w_IB_B = w_EB_B + R_BE w_IE_E.
  const Vec3 w_IE_E(0.0, 0.0, earth.omega_radps());
  const Vec3 w_IB_B = ic.rates_relative_to_earth ? Vec3(ic.w_B_radps + R_EB.transpose() * w_IE_E) : ic.w_B_radps;
  for (int k = 0; k < 3; ++k) {
    x.at(kPx + k, lane) = p_E[k];
    x.at(kVx + k, lane) = v_E[k];
    x.at(kWx + k, lane) = w_IB_B[k];
  }
  x.at(kQw, lane) = q_EB.w();
  x.at(kQx, lane) = q_EB.x();
  x.at(kQy, lane) = q_EB.y();
  x.at(kQz, lane) = q_EB.z();
  x.at(kMass, lane) = scenario.vehicle.mass.mass_kg;
}

std::vector<ColumnSpec> flight_columns() {
  std::vector<ColumnSpec> c = TrajectoryRecorder::standard_columns();
  const std::vector<ColumnSpec> extra = {
      {"x_ecef_m", "m", "ECEF x of Bcm"},
      {"y_ecef_m", "m", "ECEF y of Bcm"},
      {"z_ecef_m", "m", "ECEF z of Bcm"},
      {"vx_ecef_mps", "m/s", "Earth-relative velocity of Bcm, ECEF x"},
      {"vy_ecef_mps", "m/s", "Earth-relative velocity of Bcm, ECEF y"},
      {"vz_ecef_mps", "m/s", "Earth-relative velocity of Bcm, ECEF z"},
      {"q_eb_w", "1", "body-to-ECEF quaternion q_EB, scalar part"},
      {"q_eb_x", "1", "body-to-ECEF quaternion q_EB, x"},
      {"q_eb_y", "1", "body-to-ECEF quaternion q_EB, y"},
      {"q_eb_z", "1", "body-to-ECEF quaternion q_EB, z"},
      {"alpha_deg", "deg", "angle of attack atan2(w, u) of the air-relative velocity"},
      {"beta_deg", "deg", "sideslip asin(v / V) of the air-relative velocity"},
      {"airspeed_mps", "m/s", "speed relative to the air"},
  };
  c.insert(c.end(), extra.begin(), extra.end());
  return c;
}

FlightResult fly(const ScenarioConfig& scenario) {
  return scenario.integrator == IntegratorChoice::arkode ? fly_arkode(scenario) : fly_rk4(scenario);
}

}  // namespace touchdown::core
