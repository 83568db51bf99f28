#pragma once
/// Inverting a lateral-force curve sampled at whole degrees of tilt: the engine-first booster's
/// lateral force is not monotone in its tilt to the airflow (the tilted axial force and the normal
/// force nearly cancel at a few degrees, and the sign changes near 8 deg for the default vehicle;
/// docs/gnc/mission_phases.md, "Descent guidance"), so the descent and landing-burn steering use
/// the curve's first rising branch from zero tilt instead of a slope.
#include <algorithm>

namespace touchdown::core::gnc {

/// [deg] The tilt on the first rising branch of `force` whose force reaches `need`: the curve is
/// `force(d)` at whole degrees d = 1 .. max_deg (any unit, the same as `need`) and 0 at d = 0;
/// linear between whole degrees. If the branch peaks (force(d) <= force(d - 1)) below `need`, the
/// peak's tilt d - 1; if it rises to max_deg below `need`, max_deg. need <= 0 (or NaN) gives 0.
/// Continuous in `need` and monotone up to the peak, so a steering command through it does not
/// jump. Cost: at most max_deg evaluations of `force`.
template <class Force>
double tilt_on_rising_branch_deg(Force&& force, int max_deg, double need) {
  if (!(need > 0.0)) return 0.0;
  double f_prev = 0.0;
  for (int d = 1; d <= max_deg; ++d) {
    const double f = force(d);
    if (f >= need) return (d - 1) + (need - f_prev) / std::max(f - f_prev, 1e-12);
    if (f <= f_prev) return d - 1;
    f_prev = f;
  }
  return std::max(max_deg, 0);
}

}  // namespace touchdown::core::gnc
