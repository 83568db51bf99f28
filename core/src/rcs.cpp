#include "core/rcs.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace touchdown::core {
namespace {
// Slack on the minimum on-time comparison: the on-time is a sum of step lengths, so a pulse of
// exactly min_on_time_s / dt steps must not gain an extra step from rounding (1 ns).
constexpr double kOnTimeSlack_s = 1e-9;
}  // namespace

std::vector<RcsThrusterConfig> RcsConfig::thesis_blocks(double x_m, double radius_m) {
  constexpr double kPi = 3.14159265358979323846;
  std::vector<RcsThrusterConfig> out;
  for (const double az_deg : {0.0, -90.0, 180.0, 90.0}) {
    const double az = az_deg * kPi / 180.0;
    // Round to exact zeros so the positions read as in the thesis table.
    const double c = std::round(std::cos(az)), s = std::round(std::sin(az));
    const Eigen::Vector3d p(x_m, radius_m * c, radius_m * s);
    const Eigen::Vector3d t(0.0, -s, c);  // x_B x radial
    out.push_back({p, t});
    out.push_back({p, -t});
  }
  return out;
}

Rcs::Rcs(RcsConfig config, int n_lanes)
    : config_(std::move(config)),
      n_thrusters_(static_cast<int>(config_.thrusters.size())),
      state_(n_lanes, kNumFields * std::max(n_thrusters_, 1)),
      lane_(n_lanes, kNumLaneCols) {
  TOUCHDOWN_CHECK(n_thrusters_ > 0 && config_.thrust_n > 0 && config_.isp_s > 0 && config_.min_on_time_s >= 0 &&
                      config_.propellant_kg >= 0,
                  n_thrusters_, config_.thrust_n, config_.isp_s, config_.min_on_time_s, config_.propellant_kg);
  for (const auto& t : config_.thrusters) TOUCHDOWN_CHECK(std::fabs(t.direction_B.norm() - 1.0) < 1e-9, t.direction_B.norm());
  std::fill(propellant_kg(), propellant_kg() + n_padded(), config_.propellant_kg);
}

void Rcs::set_command(int lane, int j, bool on) {
  TOUCHDOWN_CHECK(lane >= 0 && lane < n_padded() && j >= 0 && j < n_thrusters_, lane, j);
  col(kCommand, j)[lane] = on ? 1.0 : 0.0;
}

void Rcs::step(double dt_s, const CgArrays& cg, const BodyLoadsView& out) {
  TOUCHDOWN_CHECK(dt_s > 0 && out.n <= n_padded(), dt_s, out.n, n_padded());
  const int n = n_padded();
  const double flow_one = thruster_mass_flow_kgps();
  double* __restrict gas = lane_.col(kPropellant);
  double* __restrict flow = lane_.col(kFlow);

  // Pass 1: each thruster's on-time over the step as a fraction of it (`fire`), and the gas demand.
  // The command is the fraction of the step it asks for (1: the whole step). A pulse lasts at
  // least the minimum on-time: a new one is lengthened to it, and one that ran through the end of
  // the last step (on_time > 0) keeps firing for the rest of it. A pulse that ends inside the step
  // leaves on_time at 0; one that runs to the step's end adds the step to it.
  std::fill(flow, flow + n, 0.0);
  for (int j = 0; j < n_thrusters_; ++j) {
    const double* __restrict cmd = col(kCommand, j);
    double* __restrict fire = col(kFiring, j);
    double* __restrict on_time = col(kOnTime, j);
#pragma omp simd
    for (int i = 0; i < n; ++i) {
      const double c = std::clamp(cmd[i], 0.0, 1.0);
      const double running = on_time[i] > 0.0 ? 1.0 : 0.0;
      // Time the minimum on-time still asks for: the rest of a running pulse, or all of it for a
      // new commanded one.
      const double need = running > 0.0 ? config_.min_on_time_s - on_time[i] : (c > 0.0 ? config_.min_on_time_s : 0.0);
      const double need_frac = need > dt_s - kOnTimeSlack_s ? 1.0 : (need > kOnTimeSlack_s ? need / dt_s : 0.0);
      const double d = std::max(c, need_frac);
      const double through = d >= 1.0 ? 1.0 : 0.0;  // fires to the step's end
      on_time[i] = through * (running * on_time[i] + dt_s);
      fire[i] = d;
      flow[i] += d * flow_one;
    }
  }
  // Pass 2: the fraction of the demand the tank can supply this step (1 unless nearly empty).
  // `flow` holds the demand [kg/s] here and the flow actually drawn after this pass.
  double* __restrict f = lane_.col(kFraction);
#pragma omp simd
  for (int i = 0; i < n; ++i) {
    const double demand = flow[i] * dt_s;
    f[i] = demand > 0.0 ? std::min(1.0, gas[i] / demand) : 0.0;
    gas[i] = std::max(0.0, gas[i] - f[i] * demand);
    flow[i] *= f[i];
  }
  // Pass 3: loads.
  const double* __restrict cgx = cg[0];
  const double* __restrict cgy = cg[1];
  const double* __restrict cgz = cg[2];
  double* __restrict fx = out.force_B_n[0];
  double* __restrict fy = out.force_B_n[1];
  double* __restrict fz = out.force_B_n[2];
  double* __restrict mx = out.moment_B_nm[0];
  double* __restrict my = out.moment_B_nm[1];
  double* __restrict mz = out.moment_B_nm[2];
  double* __restrict flow_out = out.mass_flow_out_kgps;
  const int n_out = out.n;
  for (int j = 0; j < n_thrusters_; ++j) {
    double* __restrict fire = col(kFiring, j);
    double* __restrict on_time = col(kOnTime, j);
    const RcsThrusterConfig& t = config_.thrusters[static_cast<std::size_t>(j)];
    const double ux = t.direction_B.x() * config_.thrust_n, uy = t.direction_B.y() * config_.thrust_n,
                 uz = t.direction_B.z() * config_.thrust_n;
    const double px = t.p_BoThruster_B_m.x(), py = t.p_BoThruster_B_m.y(), pz = t.p_BoThruster_B_m.z();
#pragma omp simd
    for (int i = 0; i < n; ++i) {
      fire[i] *= f[i];
      on_time[i] *= f[i] > 0.0 ? 1.0 : 0.0;  // an empty tank ends the pulse
    }
#pragma omp simd
    for (int i = 0; i < n_out; ++i) {
      const double k = fire[i];
      const double rx = px - cgx[i], ry = py - cgy[i], rz = pz - cgz[i];
      fx[i] += k * ux;
      fy[i] += k * uy;
      fz[i] += k * uz;
      mx[i] += k * (ry * uz - rz * uy);
      my[i] += k * (rz * ux - rx * uz);
      mz[i] += k * (rx * uy - ry * ux);
    }
  }
#pragma omp simd
  for (int i = 0; i < n_out; ++i) flow_out[i] += flow[i];
}

}  // namespace touchdown::core
