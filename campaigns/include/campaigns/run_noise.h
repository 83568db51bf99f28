#pragma once
/// Sensor noise of one campaign run from the counter-based Philox generator (docs/campaign_runner.md,
/// "Random numbers of the sensors").
///
/// The IMU and GNSS models draw standard normals through core::NormalSource(lane, stream, counter)
/// (core/imu_model.h, core/gnss_model.h). RunNormalSource answers those calls from Philox4x64-10
/// (campaigns/rng.h) as a pure function of (master seed, run index, sensor stream, counter):
///   key     = {master_seed, sensor stream s}            (s as the sensor model numbers it, e.g. 100..104 IMU)
///   counter = {i_run, counter / 3, kSensorDomainTag, 0}
///   normal  = standard_normal_quantile(u01_open_53(word counter % 3))
/// The third counter word is a domain tag that the dispersion draws (which use {i_run, c, 0, 0})
/// never use, so sensor noise and dispersions are independent whatever the stream numbers. Three
/// consecutive counters share one Philox block (words 0-2 of its four), because the IMU and GNSS
/// models draw triads at counters 3 k + axis: a triad is one block. The models ask for a triad with
/// one standard_normals() call, which computes its block once. Single standard_normal() calls keep a
/// small per-thread cache of the last block of each stream (a memo of a pure function, so it changes
/// no value), so the second and third normal of a triad cost only the inverse CDF there too.
///
/// The source is built for one run and keyed by that run's index: the `lane` argument the sensor
/// models pass (they pass LaneInputs::run_index) is ignored, so noise never depends on the lane or
/// chunk a run happens to fly in. Thread-safe (no mutable state).
#include <array>
#include <cstdint>

#include "core/imu_model.h"

namespace touchdown::campaigns {

/// Counter word 2 of every sensor-noise block: ASCII "sens" (0x73656e73).
inline constexpr std::uint64_t kSensorDomainTag = 0x73656e73ULL;

/// Standard normals of one run's sensors: Philox4x64-10, see the file comment.
class RunNormalSource final : public core::NormalSource {
 public:
  RunNormalSource(std::uint64_t master_seed, std::uint64_t i_run) : master_seed_(master_seed), i_run_(i_run) {}

  /// N(0, 1) draw `counter` of sensor stream `stream` of this run; `lane` is ignored (see above).
  double standard_normal(std::uint64_t lane, std::uint64_t stream, std::uint64_t counter) const override;
  /// Draws counter0 .. counter0 + n - 1 of `stream` (the same values as standard_normal()): one Philox
  /// block per triad, no memo; what the sensor models call.
  void standard_normals(std::uint64_t lane, std::uint64_t stream, std::uint64_t counter0, int n,
                        double* out) const override;
  /// Triads (as NormalSource): block-aligned triads (counter0 a multiple of 3, as the sensor
  /// models draw them) have their blocks computed back to back and their inverse CDFs in one
  /// vectorised batch (standard_normal_quantiles); the same values as standard_normals().
  void standard_normal_triads(std::uint64_t lane, int n_triads, const std::uint64_t* streams,
                              const std::uint64_t* counter0, double* out) const override;
  /// The uniforms u01_open_53(word) behind standard_normal_triads() (whose normals are their
  /// standard_normal_quantile): true for block-aligned triads (counter0 a multiple of 3, as the
  /// sensor models draw them), false otherwise.
  bool uniform_triads(std::uint64_t lane, int n_triads, const std::uint64_t* streams, const std::uint64_t* counter0,
                      double* u) const override;

  std::uint64_t master_seed() const { return master_seed_; }
  std::uint64_t i_run() const { return i_run_; }

 private:
  /// Philox4x64-10 block `block` of `stream` (key and counter in the file comment).
  std::array<std::uint64_t, 4> block(std::uint64_t stream, std::uint64_t i_block) const;

  std::uint64_t master_seed_;
  std::uint64_t i_run_;
};

}  // namespace touchdown::campaigns
