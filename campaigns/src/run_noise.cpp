#include "campaigns/run_noise.h"

#include <Random123/philox.h>

#include <algorithm>
#include <array>

#include "campaigns/rng.h"

namespace touchdown::campaigns {
namespace {

/// Last Philox block of a stream, per thread: slot = stream % kSlots (the IMU uses streams
/// 100..104 and the GNSS 200..202, so a triad's three calls hit one slot).
struct BlockMemo {
  std::uint64_t seed = 0, run = 0, stream = 0, block = 0;
  bool valid = false;
  std::array<std::uint64_t, 4> words{};
};
constexpr std::size_t kSlots = 16;
thread_local std::array<BlockMemo, kSlots> t_memo;

}  // namespace

std::array<std::uint64_t, 4> RunNormalSource::block(std::uint64_t stream, std::uint64_t i_block) const {
  // Random123 inline here (not through philox4x64_10) so the block is computed without a call.
  const r123::Philox4x64_R<10> philox;
  const r123::Philox4x64_R<10>::ctr_type c = {{i_run_, i_block, kSensorDomainTag, 0}};
  const r123::Philox4x64_R<10>::key_type k = {{master_seed_, stream}};
  const auto r = philox(c, k);
  return {r.v[0], r.v[1], r.v[2], r.v[3]};
}

void RunNormalSource::standard_normals(std::uint64_t /*lane*/, std::uint64_t stream, std::uint64_t counter0, int n,
                                       double* out) const {
  // One Philox block per three consecutive counters, computed once; no memo look-up. Inverse CDFs
  // in batches (standard_normal_quantiles: the same bits as one at a time).
  std::uint64_t counter = counter0;
  std::uint64_t b = counter / 3;
  std::array<std::uint64_t, 4> words = block(stream, b);
  double u[kMaxQuantileBatch];
  for (int done = 0; done < n;) {
    const int m = std::min(n - done, kMaxQuantileBatch);
    for (int i = 0; i < m; ++i, ++counter) {
      if (counter / 3 != b) {
        b = counter / 3;
        words = block(stream, b);
      }
      u[i] = u01_open_53(words[counter - 3 * b]);
    }
    standard_normal_quantiles(u, out + done, m);
    done += m;
  }
}

void RunNormalSource::standard_normal_triads(std::uint64_t lane, int n_triads, const std::uint64_t* streams,
                                             const std::uint64_t* counter0, double* out) const {
  // Independent blocks back to back (their multiply chains overlap), then one quantile batch.
  constexpr int kMaxTriads = kMaxQuantileBatch / 3;
  double u[kMaxQuantileBatch];
  if (n_triads <= kMaxTriads && uniform_triads(lane, n_triads, streams, counter0, u)) {
    standard_normal_quantiles(u, out, 3 * n_triads);
    return;
  }
  NormalSource::standard_normal_triads(lane, n_triads, streams, counter0, out);
}

bool RunNormalSource::uniform_triads(std::uint64_t /*lane*/, int n_triads, const std::uint64_t* streams,
                                     const std::uint64_t* counter0, double* u) const {
  for (int j = 0; j < n_triads; ++j)
    if (counter0[j] % 3 != 0) return false;
  for (int j = 0; j < n_triads; ++j) {
    const std::array<std::uint64_t, 4> w = block(streams[j], counter0[j] / 3);
    for (int a = 0; a < 3; ++a) u[3 * j + a] = u01_open_53(w[static_cast<std::size_t>(a)]);
  }
  return true;
}

double RunNormalSource::standard_normal(std::uint64_t /*lane*/, std::uint64_t stream, std::uint64_t counter) const {
  const std::uint64_t i_block = counter / 3;
  BlockMemo& m = t_memo[stream % kSlots];
  if (!(m.valid && m.block == i_block && m.stream == stream && m.run == i_run_ && m.seed == master_seed_)) {
    m = {master_seed_, i_run_, stream, i_block, true, block(stream, i_block)};
  }
  return standard_normal_quantile(u01_open_53(m.words[counter - 3 * i_block]));
}

}  // namespace touchdown::campaigns
