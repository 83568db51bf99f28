// Whole-campaign throughput of the runner and the lock-step mission engine on this machine, printed
// as figures and ratios measured in one run (no assertions; PERF-NOTES.md asks for ratios from the
// same run because absolute times on these shared machines are noisy):
//   1. runs/s of the default campaign (data/campaigns/default.toml, full mission, navigation
//      filter on) through run_campaign on all threads, and the wall time 10,000 runs would take;
//   2. nanoseconds per vehicle per derivative evaluation for the whole mission step (dynamics,
//      effectors, sensors, navigation filter, GNC: everything a lane costs, divided by its RK4
//      derivative evaluations), one thread, one chunk;
//   3. batch vs one flight at a time on one core: the same runs as one chunk of the campaign
//      runner's default size (RunnerOptions::chunk_lanes, 128: the batch a campaign flies) and as
//      batches of one lane (thread CPU time), and whether their records are identical. Until
//      session 17 the batch was 8 lanes, whose per-step costs are shared by 8 lanes instead of
//      the campaign's 128 (798 against 637 ns per evaluation): the same build read 4.35x with 8
//      lanes and 5.3-5.7x with 128. Measured --repeat times, the median printed (session 18);
//   4. 2 threads vs 1 on the same runs (wall time), measured --repeat times in alternation, the
//      median printed (session 19; item 1 is the median's 2-thread run). The 1-thread run is flown
//      once pinned to each CPU the process may use and its wall time is their mean (session 23):
//      this host's two cores have differed in speed by up to a quarter, and an unpinned 1-thread
//      run on the faster or the slower one read 1.75x or 2.26x for the same build;
//   5. peak resident memory of a campaign process for two run counts (summary output only) on the
//      short test mission, to show that it does not grow with the run count;
//   6. the cost of one sensor-noise normal (RunNormalSource: Philox4x64-10 block + inverse CDF),
//      which the IMU draws 6 times per lane per mission step and 6 per GM update (every second),
//      and the GNSS 9 per epoch,
//      one at a time, in four-triad batches and in the two-triad batches the IMU draws per step
//      since its GM biases are held (the same values);
//   7. the GNC's landing-point predictions flown together, in batches of 8 and of 64, against one
//      at a time (the same results), session 21.
// Options: --runs N (default 512: two chunks per thread; with fewer, the two threads' last chunks
// end unequally and item 4 measures that: 1.76x at 256 runs where 512 gave 1.84-1.91x), --alone K
// (runs for item 3, default the runner's chunk size; flown alone they take about 55 ms each),
// --repeat R (items 3 and 4's measurements, default 3: the medians are printed), --rss-runs A,B (default
// 400,1600), --campaign FILE.
#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include "campaigns/campaign_runner.h"
#include "campaigns/run_noise.h"
#include "core/earth.h"
#include "core/mission.h"

namespace {

namespace fs = std::filesystem;
namespace tc = touchdown::campaigns;

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// User + system CPU time of the whole process [s] (every thread).
double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double wall_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

tc::RunnerSummary run(const tc::Campaign& c, const fs::path& out, int threads) {
  tc::RunnerOptions o;
  o.output = out;
  o.threads = threads;
  o.progress = tc::ProgressStyle::quiet;
  o.handle_signals = false;
  return tc::run_campaign(c, o);
}

/// The CPUs this thread may run on.
std::vector<int> allowed_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cpus;
  if (sched_getaffinity(0, sizeof(set), &set) != 0) return cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  return cpus;
}

/// Runs `f` with this thread pinned to `cpu`, then restores its affinity.
template <class F>
void pinned_to(int cpu, F f) {
  cpu_set_t old_set, one;
  CPU_ZERO(&one);
  CPU_SET(cpu, &one);
  const bool saved = sched_getaffinity(0, sizeof(old_set), &old_set) == 0;
  const bool pinned = saved && sched_setaffinity(0, sizeof(one), &one) == 0;
  f();
  if (pinned) sched_setaffinity(0, sizeof(old_set), &old_set);
}

/// Peak RSS [MiB] of a child process that runs `n_runs` of `campaign_file` on 2 threads.
double child_peak_rss_mib(const std::string& campaign_file, std::uint64_t n_runs, const fs::path& out) {
  const pid_t pid = fork();
  if (pid == 0) {
    tc::CampaignOverrides ov;
    ov.n_runs = n_runs;
    ov.trajectories = tc::TrajectorySelection{};
    try {
      const tc::Campaign c = tc::load_mission_campaign(campaign_file, ov);
      const tc::RunnerSummary s = run(c, out, 2);
      _exit(s.n_done == n_runs ? 0 : 1);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "campaign_bench: %s\n", e.what());
      _exit(1);
    }
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) std::fprintf(stderr, "campaign_bench: the RSS child failed\n");
  rusage usage{};
  getrusage(RUSAGE_CHILDREN, &usage);  // the largest of the children so far (they grow)
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

/// The measurement with the median `ratio` of `ms` (repeated measurements of one item), and the
/// ratios of all of them in measurement order, comma-separated, in `listed`.
template <class M, class Ratio>
M median_by(const std::vector<M>& ms, Ratio ratio, std::string& listed) {
  listed.clear();
  for (const M& m : ms) listed += (listed.empty() ? "" : ", ") + std::to_string(ratio(m)).substr(0, 4);
  std::vector<M> sorted = ms;
  std::sort(sorted.begin(), sorted.end(), [&](const M& a, const M& b) { return ratio(a) < ratio(b); });
  return sorted[sorted.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t n_runs = 512, n_alone = tc::RunnerOptions{}.chunk_lanes, rss_a = 400, rss_b = 1600;
  int repeat = 3;
  std::string campaign_file = std::string(TOUCHDOWN_SOURCE_DIR) + "/data/campaigns/default.toml";
  const std::string short_campaign = std::string(TOUCHDOWN_SOURCE_DIR) + "/tests/data/campaigns/short.toml";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--runs")) n_runs = std::strtoull(argv[i + 1], nullptr, 10);
    else if (!std::strcmp(argv[i], "--alone")) n_alone = std::strtoull(argv[i + 1], nullptr, 10);
    else if (!std::strcmp(argv[i], "--repeat")) repeat = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--campaign")) campaign_file = argv[i + 1];
    else if (!std::strcmp(argv[i], "--rss-runs")) std::sscanf(argv[i + 1], "%lu,%lu", &rss_a, &rss_b);
  }
  const fs::path dir = fs::temp_directory_path() / ("touchdown_campaign_bench_" + std::to_string(::getpid()));
  fs::create_directories(dir);

  // 5 first: the children must fork before this process starts OpenMP threads.
  const double rss_small = child_peak_rss_mib(short_campaign, rss_a, dir / "rss_a.h5");
  const double rss_large = child_peak_rss_mib(short_campaign, rss_b, dir / "rss_b.h5");

  tc::CampaignOverrides ov;
  ov.n_runs = n_runs;
  ov.trajectories = tc::TrajectorySelection{};  // summary output: trajectories would be I/O, not flight
  const tc::Campaign c = tc::load_mission_campaign(campaign_file, ov);

  // 1 and 4: the same runs on 2 threads and on 1, after an untimed warm-up campaign, so that the
  // first timed run does not alone pay the process's first campaign (fresh memory's page faults,
  // OpenMP's thread start): timed again after the 1-thread run, the 2-thread run was 1-2.5 %
  // faster (session 17).
  {
    tc::Campaign warm = c;  // the same campaign, its first 64 runs
    warm.n_runs = 64;
    (void)run(warm, dir / "warm.h5", 2);
  }
  // Measured `repeat` times in alternation (2 threads, then 1), the median ratio printed with the
  // others and item 1 from the median's 2-thread run: one measurement moved by +-5 %, like item 3's
  // (session 19).
  struct Item4 {
    double wall_two = 0, cpu_two = 0, wall_one = 0, cpu_one = 0;
    std::string wall_one_per_cpu;  // the 1-thread runs' wall times [s], one per CPU
  };
  std::vector<Item4> item4;
  tc::RunnerSummary two;
  for (int r = 0; r < std::max(repeat, 1); ++r) {
    Item4 m;
    const double t0 = wall_s(), c0 = process_cpu_s();
    two = run(c, dir / "two.h5", 2);
    m.wall_two = wall_s() - t0;
    m.cpu_two = process_cpu_s() - c0;
    // One thread on each CPU in turn (a 1-thread campaign runs on the calling thread), the mean.
    const std::vector<int> cpus = allowed_cpus();
    for (int cpu : cpus.empty() ? std::vector<int>{-1} : cpus) {
      double w = 0, cpu_s = 0;
      auto one = [&] {
        const double t1 = wall_s(), c1 = process_cpu_s();
        (void)run(c, dir / "one.h5", 1);
        w = wall_s() - t1;
        cpu_s = process_cpu_s() - c1;
      };
      if (cpu >= 0) pinned_to(cpu, one);
      else one();
      m.wall_one += w / static_cast<double>(std::max<std::size_t>(cpus.size(), 1));
      m.cpu_one += cpu_s / static_cast<double>(std::max<std::size_t>(cpus.size(), 1));
      m.wall_one_per_cpu += (m.wall_one_per_cpu.empty() ? "" : " / ") + std::to_string(w).substr(0, 4);
    }
    item4.push_back(m);
  }
  std::string speedups;
  const Item4 median4 = median_by(item4, [](const Item4& m) { return m.wall_one / m.wall_two; }, speedups);
  const double wall_two = median4.wall_two, cpu_two = median4.cpu_two;
  const double wall_one = median4.wall_one, cpu_one = median4.cpu_one;

  // 2 and 3: one chunk of n_alone lanes vs n_alone batches of one lane, this thread only, measured
  // `repeat` times back to back (batch, then the flights alone): the median ratio is printed with
  // the others. On these shared machines one measurement moved by +-5 % between bench runs (5.24x
  // to 5.76x for the same build, session 18), more than most changes measured with it.
  std::vector<touchdown::core::LaneInputs> lanes;
  for (std::uint64_t i = 0; i < n_alone; ++i) lanes.push_back(c.dispersions->lane_inputs(i));
  struct Item3 {
    double cpu_batch = 0, cpu_alone = 0, evals_batch = 0, evals_alone = 0;
  };
  std::vector<Item3> item3;
  bool identical = true;
  for (int r = 0; r < std::max(repeat, 1); ++r) {
    Item3 m;
    double cpu0 = thread_cpu_s();
    touchdown::core::MissionBatch batch(c.mission, lanes);
    batch.run();
    m.cpu_batch = thread_cpu_s() - cpu0;
    m.evals_batch = static_cast<double>(batch.derivative_evaluations()) * static_cast<double>(n_alone);
    cpu0 = thread_cpu_s();
    for (std::uint64_t i = 0; i < n_alone; ++i) {
      touchdown::core::MissionBatch single(c.mission, {lanes[i]});
      single.run();
      m.evals_alone += static_cast<double>(single.derivative_evaluations());
      const touchdown::core::MissionRecord& a = single.record(0);
      const touchdown::core::MissionRecord& b = batch.record(static_cast<int>(i));
      identical = identical && a.outcome == b.outcome && std::memcmp(&a.t_end_s, &b.t_end_s, sizeof(double)) == 0 &&
                  std::memcmp(&a.touchdown_north_m, &b.touchdown_north_m, sizeof(double)) == 0 &&
                  std::memcmp(&a.propellant_left_kg, &b.propellant_left_kg, sizeof(double)) == 0;
    }
    m.cpu_alone = thread_cpu_s() - cpu0;
    item3.push_back(m);
  }
  std::string ratios;
  const Item3 median = median_by(item3, [](const Item3& m) { return m.cpu_alone / m.cpu_batch; }, ratios);
  const double cpu_batch = median.cpu_batch, cpu_alone = median.cpu_alone;
  const double evals_batch = median.evals_batch, evals_alone = median.evals_alone;

  // 6: the IMU's access pattern: per step, triads (counter 3 k + axis) of streams 100..103.
  const tc::RunNormalSource noise(c.seed, 3);
  constexpr std::uint64_t kNormals = 6000000;
  double sink = 0;
  double cpu0 = thread_cpu_s();
  for (std::uint64_t k = 0; k < kNormals / 12; ++k)
    for (std::uint64_t stream = 100; stream < 104; ++stream)
      for (std::uint64_t axis = 0; axis < 3; ++axis) sink += noise.standard_normal(3, stream, 3 * k + axis);
  const double ns_normal = 1e9 * (thread_cpu_s() - cpu0) / static_cast<double>(kNormals);
  // The same normals as the IMU draws them since session 7: four triads per call, blocks back to back
  // and the inverse CDFs in one vectorised batch (the same values: checked below).
  double sink_triads = 0;
  cpu0 = thread_cpu_s();
  for (std::uint64_t k = 0; k < kNormals / 12; ++k) {
    const std::uint64_t streams[4] = {100, 101, 102, 103};
    const std::uint64_t counters[4] = {3 * k, 3 * k, 3 * k, 3 * k};
    double n12[12];
    noise.standard_normal_triads(3, 4, streams, counters, n12);
    for (double z : n12) sink_triads += z;
  }
  const double ns_normal_triads = 1e9 * (thread_cpu_s() - cpu0) / static_cast<double>(kNormals);
  // Two triads per call: the IMU's white noise per step since its GM biases are held
  // (imu.bias_gm_update_s), the same normals again.
  double sink_pairs = 0;
  cpu0 = thread_cpu_s();
  for (std::uint64_t k = 0; k < kNormals / 12; ++k) {
    for (std::uint64_t pair = 0; pair < 2; ++pair) {
      const std::uint64_t streams[2] = {100 + 2 * pair, 101 + 2 * pair};
      const std::uint64_t counters[2] = {3 * k, 3 * k};
      double n6[6];
      noise.standard_normal_triads(3, 2, streams, counters, n6);
      for (int a = 0; a < 3; ++a) sink_pairs += n6[a];
      for (int a = 0; a < 3; ++a) sink_pairs += n6[3 + a];
    }
  }
  const double ns_normal_pairs = 1e9 * (thread_cpu_s() - cpu0) / static_cast<double>(kNormals);

  rusage self{};
  getrusage(RUSAGE_SELF, &self);
  fs::remove_all(dir);

  std::printf("campaign_bench: %s, %llu runs (summary output)\n", campaign_file.c_str(),
              static_cast<unsigned long long>(n_runs));
  std::printf("1. throughput, 2 threads: %.2f runs/s (%.1f s wall, item 4's median run); 10,000 runs would take "
              "%.0f s wall (issue goal <= 30 s, at most 60 s)\n",
              static_cast<double>(n_runs) / wall_two, wall_two, 10000.0 * wall_two / static_cast<double>(n_runs));
  std::printf("   outcomes: %s\n", tc::summary_line(two).c_str());
  std::printf("2. whole mission step per vehicle per derivative evaluation (1 thread, %llu-lane chunk): %.0f ns "
              "(JSBSim: about 6,700 ns for one evaluation of a simpler model; bench/derivative_bench gives the "
              "derivative alone)\n",
              static_cast<unsigned long long>(n_alone), 1e9 * cpu_batch / evals_batch);
  std::printf("3. batch vs one flight at a time, one core: %.2fx, the median of %zu (%s; the median's %.2f s vs %.2f s "
              "thread CPU for %llu runs, %.0f vs %.0f ns per vehicle-evaluation); records identical: %s; issue goal "
              ">= 6x\n",
              cpu_alone / cpu_batch, item3.size(), ratios.c_str(), cpu_batch, cpu_alone,
              static_cast<unsigned long long>(n_alone), 1e9 * cpu_batch / evals_batch, 1e9 * cpu_alone / evals_alone,
              identical ? "yes" : "NO");
  std::printf("4. 2 threads vs 1 on the same %llu runs: %.2fx, the median of %zu (%s; the median's %.2f s vs %.2f s "
              "wall, 1 thread the mean of one run pinned to each CPU: %s s; issue goal >= 1.9x); CPU time / wall "
              "time %.2f and %.2f (below 2 and 1: other processes held the cores, the ratio is not the code's)\n",
              static_cast<unsigned long long>(n_runs), wall_one / wall_two, item4.size(), speedups.c_str(), wall_two,
              wall_one, median4.wall_one_per_cpu.c_str(), cpu_two / wall_two, cpu_one / wall_one);
  std::printf("5. peak RSS of a campaign process (short test mission, summary output, 2 threads): %.0f MiB for "
              "%llu runs, %.0f MiB for %llu runs (flat in the run count; issue: < 1 GiB for 100,000 runs); "
              "this process: %.0f MiB\n",
              rss_small, static_cast<unsigned long long>(rss_a), rss_large, static_cast<unsigned long long>(rss_b),
              static_cast<double>(self.ru_maxrss) / 1024.0);
  // Draws of a 540 s flight: 6 white per IMU measurement, one per step of the mission's schedule (a
  // step window's coarse step draws its samples' mean at once), 6 GM per update (every step, or every
  // imu.bias_gm_update_s), and 9 per 10 Hz GNSS epoch.
  const double step_s = c.mission.run.step_s;
  double steps = 540.0 / step_s;
  for (const touchdown::core::StepWindow& w : c.mission.run.step_windows) {
    const double span = std::max(0.0, std::min(w.until_s, 540.0) - w.from_s);
    steps -= span / step_s - span / w.step_s;
  }
  const double gm_update_s = c.mission.navigation.imu.bias_gm_update_s;
  const double draws = 6.0 * steps + 6.0 * (gm_update_s > 0.0 ? 540.0 / gm_update_s : steps) + 9.0 * 10.0 * 540.0;
  std::printf("6. sensor noise: %.1f ns per standard normal one at a time (Philox4x64-10 + AS 241), %.1f ns in "
              "four-triad batches (%.2fx) and %.1f ns in the IMU's two-triad batches (%.2fx; same values: %s); a 540 s "
              "flight of this schedule (%.0f steps) draws %.0f: %.1f ms per run (checksum %.3f)\n",
              ns_normal, ns_normal_triads, ns_normal / ns_normal_triads, ns_normal_pairs, ns_normal / ns_normal_pairs,
              sink == sink_triads && sink == sink_pairs ? "yes" : "NO", steps, draws, draws * ns_normal_pairs * 1e-6,
              sink);

  // 7. The GNC's landing-point predictions flown together (MissionBatch::predict_landing_points,
  // as the mission flies the periodic ones a GNC pass collects: docs/gnc/mission_phases.md, "When
  // predictions are flown") against one at a time (predict_landing_point), on the default mission:
  // 32 descents from 12 km and 32 from the coast at 70-100 km with the entry burn ahead (the
  // entry burn's and the descent's predictions), in batches of 8 (about a GNC step's requests
  // in a 128-lane chunk) and of all 64. Best of `repeat` x 10 passes each.
  {
    namespace tcore = touchdown::core;
    const tcore::MissionBatch pred(c.mission, {c.dispersions->lane_inputs(0)});
    const tcore::EarthModel earth;
    const auto& tgt = c.mission.target;
    const tcore::Mat3 R = tcore::R_EN(earth, tgt.lat_rad, tgt.lon_rad);
    std::vector<tcore::MissionBatch::LandingPointQuery> q;
    for (int k = 0; k < 64; ++k) {
      tcore::MissionBatch::LandingPointQuery x;
      const bool high = k % 2 == 1;
      const double height = high ? 70000.0 + 1000.0 * k / 2 : 12000.0 - 50.0 * k;
      x.p_E_m = tcore::ecef_from_geodetic(earth, {tgt.lat_rad, tgt.lon_rad - (high ? 0.02 : 0.0), tgt.alt_m + height});
      x.v_E_mps = R * (high ? tcore::Vec3(0.0, 1100.0, 1200.0) : tcore::Vec3(0.0, 25.0 + 0.5 * k, 300.0));
      x.mass_kg = high ? 65000.0 : 30000.0;
      x.stop_alt_m = tgt.alt_m + 10.0;
      x.with_entry_burn = high;
      q.push_back(x);
    }
    double best_one = 1e300, best_8 = 1e300, best_64 = 1e300, sum = 0.0;
    bool same = true;
    for (int r = 0; r < 10 * std::max(repeat, 1); ++r) {
      double t0 = thread_cpu_s();
      std::vector<tcore::MissionBatch::LandingPointResult> one(q.size());
      for (std::size_t k = 0; k < q.size(); ++k)
        one[k].ok = pred.predict_landing_point(q[k].lane, q[k].p_E_m, q[k].v_E_mps, q[k].mass_kg, q[k].stop_alt_m,
                                               one[k].point_E_m, one[k].tof_s, q[k].with_entry_burn);
      best_one = std::min(best_one, thread_cpu_s() - t0);
      t0 = thread_cpu_s();
      std::vector<tcore::MissionBatch::LandingPointResult> eights;
      for (std::size_t k = 0; k < q.size(); k += 8) {
        const std::vector<tcore::MissionBatch::LandingPointQuery> part(q.begin() + static_cast<long>(k),
                                                                        q.begin() + static_cast<long>(k + 8));
        const auto res = pred.predict_landing_points(part);
        eights.insert(eights.end(), res.begin(), res.end());
      }
      best_8 = std::min(best_8, thread_cpu_s() - t0);
      t0 = thread_cpu_s();
      const auto all = pred.predict_landing_points(q);
      best_64 = std::min(best_64, thread_cpu_s() - t0);
      for (std::size_t k = 0; k < q.size(); ++k) {
        same = same && one[k].ok == all[k].ok && one[k].ok == eights[k].ok &&
               std::memcmp(one[k].point_E_m.data(), all[k].point_E_m.data(), 3 * sizeof(double)) == 0 &&
               std::memcmp(one[k].point_E_m.data(), eights[k].point_E_m.data(), 3 * sizeof(double)) == 0 &&
               std::memcmp(&one[k].tof_s, &all[k].tof_s, sizeof(double)) == 0;
        sum += one[k].tof_s;
      }
    }
    const double per = 1e6 / static_cast<double>(q.size());
    std::printf("7. landing-point predictions (64: 32 descents from 12 km, 32 from 70-100 km with the entry burn): "
                "%.1f us each one at a time, %.1f us in batches of 8 (%.2fx), %.1f us all 64 together (%.2fx); same "
                "results: %s (checksum %.3f)\n",
                best_one * per, best_8 * per, best_one / best_8, best_64 * per, best_one / best_64, same ? "yes" : "NO",
                sum);
  }
  return 0;
}
