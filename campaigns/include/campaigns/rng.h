#pragma once
/// Counter-based random numbers for dispersion campaigns (docs/campaign_format.md, "Random
/// numbers").
///
/// Every random number is a pure function of (master seed, run index, stream, counter): there is
/// no generator state to share, so a run's draws do not depend on thread count, batch size, chunk
/// order, shard split or MPI rank, and a run re-flown alone reproduces them exactly.
///
/// Generator: Philox4x64-10 (Salmon, Moraes, Dror, Shaw, "Parallel random numbers: as easy as
/// 1, 2, 3", SC'11), from the Random123 1.14 headers (/usr/include/Random123/philox.h):
///   key     = {master_seed, stream_id}
///   counter = {i_run, counter, 0, 0}
/// One call gives one block of four 64-bit words. Draw number `counter` of a stream uses block
/// `counter` (one block per draw, whatever the draw's kind), so a draw's value never depends on
/// which other draws were made before it.
///
/// Streams: a parameter's stream id is the 64-bit FNV-1a hash of its name (see stream_id()), so
/// adding, removing or reordering parameters never changes the draws of the others.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/normal_quantile.h"

namespace touchdown::campaigns {

/// Identifies one independent random stream within a run (FNV-1a 64 hash of a name).
using StreamId = std::uint64_t;

/// 64-bit FNV-1a hash of `text` (Fowler, Noll, Vo; IETF draft-eastlake-fnv, offset basis
/// 14695981039346656037, prime 1099511628211), over the bytes of `text` as given (UTF-8).
constexpr std::uint64_t fnv1a_64(std::string_view text) {
  std::uint64_t hash = 14695981039346656037ULL;
  for (const char c : text) {
    hash ^= static_cast<std::uint64_t>(static_cast<unsigned char>(c));
    hash *= 1099511628211ULL;
  }
  return hash;
}

/// Stable stream id of a named quantity: fnv1a_64(name). Names are those of
/// docs/campaign_format.md ("dry_mass_kg", "engine_thrust_scale[3]", "events.engine_out").
constexpr StreamId stream_id(std::string_view name) { return fnv1a_64(name); }

/// Raw Philox4x64-10 block for key {k0, k1} and counter {c0, c1, c2, c3} (Random123's
/// philox4x64_R(10, ...), exposed for the known-answer test).
std::array<std::uint64_t, 4> philox4x64_10(std::array<std::uint64_t, 4> counter, std::array<std::uint64_t, 2> key);

/// Maps a 64-bit word to a double in the open interval (0, 1) with 53-bit resolution: with
/// k = word >> 11 (the top 53 bits), returns k * 2^-53 for k >= 1 and 2^-54 for k = 0. Every
/// result is exact; the smallest is 2^-54, the largest 1 - 2^-53; 0 and 1 never occur.
constexpr double u01_open_53(std::uint64_t word) {
  const std::uint64_t k = word >> 11;
  constexpr double kTwoPowMinus53 = 1.0 / 9007199254740992.0;  // 2^-53, exact
  return k == 0 ? 0.5 * kTwoPowMinus53 : static_cast<double>(k) * kTwoPowMinus53;
}

// standard_normal_quantile, standard_normal_quantiles, kMaxQuantileBatch and standard_normal_cdf
// live in core/normal_quantile.h (the sensor models' batched draws use them too).
using core::kMaxQuantileBatch;
using core::standard_normal_cdf;
using core::standard_normal_quantile;
using core::standard_normal_quantiles;

/// The random numbers of one stream of one run: every member function is a pure function of
/// (master seed, run index, stream, counter). Cheap to construct (three words); copy freely.
class RunRandom {
 public:
  /// Stream `stream` of run `i_run` of a campaign with seed `master_seed`.
  RunRandom(std::uint64_t master_seed, std::uint64_t i_run, StreamId stream)
      : master_seed_(master_seed), i_run_(i_run), stream_(stream) {}

  /// Philox4x64-10 block number `counter`: key {master_seed, stream}, counter {i_run, counter, 0, 0}.
  std::array<std::uint64_t, 4> block(std::uint64_t counter) const;

  /// Draw `counter` as a uniform double in (0, 1): u01_open_53 of word 0 of block `counter`.
  double uniform(std::uint64_t counter) const { return u01_open_53(block(counter)[0]); }

  /// Draw `counter` as a uniform double in (lo, hi) (affine map of uniform(counter); may equal
  /// lo or hi after rounding when hi - lo is large relative to the bounds).
  double uniform(std::uint64_t counter, double lo, double hi) const { return lo + (hi - lo) * uniform(counter); }

  /// Draw `counter` as a standard normal: standard_normal_quantile(uniform(counter)) (inverse
  /// CDF, one uniform per normal; |z| <= 8.3 because uniform() is in [2^-54, 1 - 2^-53]).
  double normal(std::uint64_t counter) const { return standard_normal_quantile(uniform(counter)); }

  /// Draw `counter` as an event that happens with probability `p` (uniform(counter) < p):
  /// never for p <= 0, always for p >= 1.
  bool bernoulli(std::uint64_t counter, double p) const { return uniform(counter) < p; }

  /// Draw `counter` as an index in [0, n), floor(uniform(counter) * n); n >= 1. The bias from the
  /// 53-bit resolution is below n * 2^-53.
  std::size_t index(std::uint64_t counter, std::size_t n) const;

  std::uint64_t master_seed() const { return master_seed_; }
  std::uint64_t i_run() const { return i_run_; }
  StreamId stream() const { return stream_; }

 private:
  std::uint64_t master_seed_;
  std::uint64_t i_run_;
  StreamId stream_;
};

}  // namespace touchdown::campaigns
