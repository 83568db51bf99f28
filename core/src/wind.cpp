#include "core/wind.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "common/error.h"

namespace touchdown::core {

WindProfile WindProfile::calm() { return steady(Eigen::Vector3d::Zero()); }

WindProfile WindProfile::steady(const Eigen::Vector3d& v_wind_N_mps) {
  WindProfile profile;
  profile.altitude_m = {0.0};
  profile.v_wind_N_mps = {v_wind_N_mps};
  return profile;
}

void WindProfile::validate(const std::string& where) const {
  IssueList issues(where + ": invalid wind profile");
  if (altitude_m.empty() && v_wind_N_mps.empty()) {
    issues.add(where + ": wind profile has no points: expected at least one (altitude_m, v_wind_N_mps) point");
  }
  if (altitude_m.size() != v_wind_N_mps.size()) {
    std::ostringstream out;
    out << where << ": altitude_m has " << altitude_m.size() << " entries but v_wind_N_mps has "
        << v_wind_N_mps.size() << ": expected the same number";
    issues.add(out.str());
  }
  for (std::size_t i = 0; i < altitude_m.size(); ++i) {
    if (!std::isfinite(altitude_m[i])) {
      std::ostringstream out;
      out << where << ": altitude_m[" << i << "] = " << altitude_m[i] << ": expected a finite number";
      issues.add(out.str());
    } else if (i > 0 && std::isfinite(altitude_m[i - 1]) && !(altitude_m[i] > altitude_m[i - 1])) {
      std::ostringstream out;
      out.precision(17);
      out << where << ": altitude_m[" << i << "] = " << altitude_m[i] << " is not greater than altitude_m["
          << i - 1 << "] = " << altitude_m[i - 1] << ": altitudes must be strictly increasing";
      issues.add(out.str());
    }
  }
  for (std::size_t i = 0; i < v_wind_N_mps.size(); ++i) {
    if (!v_wind_N_mps[i].allFinite()) {
      std::ostringstream out;
      out << where << ": v_wind_N_mps[" << i << "] = (" << v_wind_N_mps[i].x() << ", " << v_wind_N_mps[i].y()
          << ", " << v_wind_N_mps[i].z() << "): expected finite components";
      issues.add(out.str());
    }
  }
  issues.throw_if_any();
}

Eigen::Vector3d WindProfile::at(double altitude) const {
  TOUCHDOWN_CHECK(!altitude_m.empty() && altitude_m.size() == v_wind_N_mps.size(), altitude_m.size(),
                  v_wind_N_mps.size());
  if (std::isnan(altitude)) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  if (altitude_m.size() == 1 || altitude <= altitude_m.front()) return v_wind_N_mps.front();
  if (altitude >= altitude_m.back()) return v_wind_N_mps.back();
  // First point strictly above `altitude` (it exists and is not the first point here): its index is
  // the number of points at or below `altitude` (the altitudes ascend), std::upper_bound's answer,
  // counted without branches. The campaign's profiles have a dozen points, where the binary
  // search's unpredictable branches cost more than the count (this lookup runs per lane at every
  // derivative evaluation and every point of the impact predictor).
  std::size_t i = 0;
  for (const double z : altitude_m) i += z <= altitude ? 1 : 0;
  const double f = (altitude - altitude_m[i - 1]) / (altitude_m[i] - altitude_m[i - 1]);
  return v_wind_N_mps[i - 1] + f * (v_wind_N_mps[i] - v_wind_N_mps[i - 1]);
}

Eigen::Vector3d wind_N_from_meteorological(double speed_mps, double direction_from_deg) {
  TOUCHDOWN_CHECK(std::isfinite(speed_mps) && std::isfinite(direction_from_deg) && speed_mps >= 0.0, speed_mps,
                  direction_from_deg);
  const double direction_from_rad = direction_from_deg * (std::numbers::pi / 180.0);
  // The air moves toward direction_from + 180 deg.
  return {-speed_mps * std::cos(direction_from_rad), -speed_mps * std::sin(direction_from_rad), 0.0};
}

}  // namespace touchdown::core
