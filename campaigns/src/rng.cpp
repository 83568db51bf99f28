#include "campaigns/rng.h"

#include <Random123/philox.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "common/error.h"

namespace touchdown::campaigns {

std::array<std::uint64_t, 4> philox4x64_10(std::array<std::uint64_t, 4> counter, std::array<std::uint64_t, 2> key) {
  const r123::Philox4x64_R<10> philox;
  const r123::Philox4x64_R<10>::ctr_type c = {{counter[0], counter[1], counter[2], counter[3]}};
  const r123::Philox4x64_R<10>::key_type k = {{key[0], key[1]}};
  const auto r = philox(c, k);
  return {r.v[0], r.v[1], r.v[2], r.v[3]};
}

std::array<std::uint64_t, 4> RunRandom::block(std::uint64_t counter) const {
  return philox4x64_10({i_run_, counter, 0, 0}, {master_seed_, stream_});
}

std::size_t RunRandom::index(std::uint64_t counter, std::size_t n) const {
  TOUCHDOWN_CHECK(n >= 1, n);
  const auto i = static_cast<std::size_t>(uniform(counter) * static_cast<double>(n));
  return std::min(i, n - 1);  // u * n can round up to n for u = 1 - 2^-53 and large n
}

}  // namespace touchdown::campaigns
