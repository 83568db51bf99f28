// Campaign results file: layout, SWMR streaming writer with a checksummed commit record, resume by
// copy, reader with validation, shard merge. The format is docs/results_format.md.
//
// The HDF5 calls for extendible datasets, hyperslab I/O, SWMR modes and enum/fixed-string types
// live here rather than in common/h5.h (which covers whole-dataset I/O): every return code is
// checked and a failure names the file and object, as there.
#include "campaigns/results_file.h"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <system_error>
#include <type_traits>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/h5.h"
#include "common/utc.h"

namespace touchdown::campaigns {

namespace fs = std::filesystem;
using h5::Id;

namespace {

// ---------------------------------------------------------------------------------------------
// Layout constants (docs/results_format.md).

constexpr const char* kRunsGroup = "runs";
constexpr const char* kTrajGroup = "trajectories";
constexpr const char* kCommitName = "commit";
constexpr const char* kSettingsGroup = "settings";
constexpr const char* kNotesGroup = "notes";
constexpr const char* kRunIndexName = "run_index";

constexpr std::uint64_t kCommitMagic = 0x74645f636f6d6d31ULL;  // "td_comm1"
constexpr hsize_t kCommitSlots = 2;
constexpr hsize_t kCommitWords = 8;  // magic, seq, n_rows, n_traj, n_samples, complete, reserved, check

constexpr std::size_t kChunkTargetBytes = 64 * 1024;  // HDF5 chunk size aim (HDF5 guide: 10 KiB - 1 MiB)
constexpr hsize_t kTrajIndexWidth = 3;                // run_index, first_sample, n_samples
constexpr std::uint64_t kCopyBlockRows = 16384;       // rows per block when copying/merging
constexpr std::size_t kMaxTextBytes = 4096;
constexpr std::size_t kMaxCategories = 255;
// Alignment of every file allocation: a metadata block smaller than a page then never straddles a
// page boundary, so a SIGKILL cannot tear it (Linux copies a write page by page and checks for a
// fatal signal between pages, mm/filemap.c: generic_perform_write).
constexpr hsize_t kAlignmentBytes = 4096;

void (*g_append_observer)(AppendPhase) = nullptr;

void observe(AppendPhase phase) {
  if (g_append_observer != nullptr) g_append_observer(phase);
}

// ---------------------------------------------------------------------------------------------
// Errors.

// The most specific message of HDF5's current error stack (then cleared), e.g. "truncated file:
// eof = 4096, sblock->base_addr = 0, stored_eof = 20480".
std::string hdf5_error_text() {
  std::string text;
  auto walk = [](unsigned n, const H5E_error2_t* err, void* data) -> herr_t {
    if (n == 0 && err != nullptr && err->desc != nullptr) *static_cast<std::string*>(data) = err->desc;
    return 0;
  };
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, walk, &text);
  H5Eclear2(H5E_DEFAULT);
  return text;
}

std::string with_hdf5_text(const std::string& what) {
  const std::string detail = hdf5_error_text();
  return detail.empty() ? what : what + " (HDF5: " + detail + ")";
}

[[noreturn]] void fail_read(const std::string& file, const std::string& object, const std::string& what) {
  throw InputError(file + ":" + object + ": " + what);
}

[[noreturn]] void fail_write(const std::string& file, const std::string& object, const std::string& what) {
  throw WorkError(file + ":" + object + ": " + what);
}

struct Loc {
  std::string file;
  std::string object;
  bool reading = true;
  [[noreturn]] void fail(const std::string& what) const {
    if (reading) fail_read(file, object, with_hdf5_text(what));
    fail_write(file, object, with_hdf5_text(what));
  }
  Loc child(const std::string& name) const { return Loc{file, (object == "/" ? "/" : object + "/") + name, reading}; }
};

hid_t checked(hid_t id, const Loc& loc, const char* what) {
  if (id < 0) loc.fail(what);
  return id;
}

void checked(herr_t status, const Loc& loc, const char* what, int) {
  if (status < 0) loc.fail(what);
}

// ---------------------------------------------------------------------------------------------
// Property lists and types.

Id file_access(bool writer) {
  Id fapl(H5Pcreate(H5P_FILE_ACCESS));
  // SWMR needs the 1.10 file format (superblock v3, extensible-array chunk index).
  H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
  if (writer) H5Pset_alignment(fapl.get(), 1, kAlignmentBytes);
  return fapl;
}

Id text_type(std::size_t bytes) {
  Id type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), bytes);
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  return type;
}

Id category_type(const std::vector<std::string>& names) {
  Id type(H5Tenum_create(H5T_STD_U8LE));
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto code = static_cast<std::uint8_t>(i);
    H5Tenum_insert(type.get(), names[i].c_str(), &code);
  }
  return type;
}

// File (and, on this little-endian platform, memory) type of a column.
Id column_type(const ResultColumn& column) {
  switch (column.type) {
    case ColumnType::float64: return Id(H5Tcopy(H5T_IEEE_F64LE));
    case ColumnType::int64: return Id(H5Tcopy(H5T_STD_I64LE));
    case ColumnType::category: return category_type(column.categories);
    case ColumnType::text: return text_type(column.text_bytes);
  }
  return Id();
}

Id memory_type(const ResultColumn& column) {
  switch (column.type) {
    case ColumnType::float64: return Id(H5Tcopy(H5T_NATIVE_DOUBLE));
    case ColumnType::int64: return Id(H5Tcopy(H5T_NATIVE_INT64));
    case ColumnType::category: return category_type(column.categories);
    case ColumnType::text: return text_type(column.text_bytes);
  }
  return Id();
}

std::size_t element_bytes(const ResultColumn& column) {
  switch (column.type) {
    case ColumnType::float64:
    case ColumnType::int64: return 8;
    case ColumnType::category: return 1;
    case ColumnType::text: return column.text_bytes;
  }
  return 0;
}

hsize_t chunk_rows_for(std::size_t row_bytes) {
  return std::clamp<hsize_t>(kChunkTargetBytes / std::max<std::size_t>(row_bytes, 1), 16, 8192);
}

Id no_time_tracking(hid_t plist_class) {
  Id plist(H5Pcreate(plist_class));
  // Object modification times would change object headers on every write (and make two runs'
  // files differ for no reason).
  H5Pset_obj_track_times(plist.get(), 0);
  return plist;
}

Id create_group(hid_t loc_id, const std::string& name, const Loc& loc) {
  Id gcpl = no_time_tracking(H5P_GROUP_CREATE);
  return Id(checked(H5Gcreate2(loc_id, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), loc.child(name),
                    "cannot create group"));
}

// An empty, extendible, chunked dataset: 1-D [0] (width 0) or 2-D [0, width].
Id create_extendible(hid_t loc_id, const std::string& name, hid_t type, hsize_t width, hsize_t chunk_rows,
                     const Loc& loc) {
  const int rank = width == 0 ? 1 : 2;
  const hsize_t dims[2] = {0, width};
  const hsize_t max_dims[2] = {H5S_UNLIMITED, width};
  const hsize_t chunk[2] = {chunk_rows, width};
  Id space(H5Screate_simple(rank, dims, max_dims));
  Id dcpl = no_time_tracking(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl.get(), rank, chunk);
  return Id(checked(H5Dcreate2(loc_id, name.c_str(), type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                    loc.child(name), "cannot create dataset"));
}

// Opens a dataset with a chunk cache of two chunks: a writer appending in order touches at most
// the current chunk and its successor, so HDF5's memory stays bounded per column (the default,
// 1 MiB per dataset, would hold up to 16 clean chunks of each column).
Id open_dataset(hid_t loc_id, const std::string& name, const Loc& loc) {
  if (H5Lexists(loc_id, name.c_str(), H5P_DEFAULT) <= 0) loc.child(name).fail("missing dataset");
  Id probe(checked(H5Dopen2(loc_id, name.c_str(), H5P_DEFAULT), loc.child(name), "cannot open dataset"));
  Id dcpl(H5Dget_create_plist(probe.get()));
  std::size_t chunk_bytes = kChunkTargetBytes;
  if (H5Pget_layout(dcpl.get()) == H5D_CHUNKED) {
    hsize_t chunk[2] = {1, 1};
    const int rank = H5Pget_chunk(dcpl.get(), 2, chunk);
    Id type(H5Dget_type(probe.get()));
    chunk_bytes = H5Tget_size(type.get()) * chunk[0] * (rank == 2 ? chunk[1] : 1);
  }
  // Close the probe first: while a dataset is open, opening it again shares the open object and
  // ignores the new access properties (the chunk cache would stay at 1 MiB).
  dcpl = Id();
  probe = Id();
  Id dapl(H5Pcreate(H5P_DATASET_ACCESS));
  H5Pset_chunk_cache(dapl.get(), 127, 2 * chunk_bytes + 1024, 1.0);
  return Id(checked(H5Dopen2(loc_id, name.c_str(), dapl.get()), loc.child(name), "cannot open dataset"));
}

std::vector<hsize_t> extent_of(hid_t dataset, const Loc& loc) {
  Id space(checked(H5Dget_space(dataset), loc, "cannot read dataset shape"));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) loc.fail("cannot read dataset shape");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

// Writes rows [first, first + n) of a 1-D (width 0) or 2-D dataset, extending it to first + n rows.
void write_rows(hid_t dataset, hid_t mem_type, std::uint64_t first, std::uint64_t n, hsize_t width, const void* data,
                const Loc& loc) {
  if (n == 0) return;
  const int rank = width == 0 ? 1 : 2;
  const hsize_t new_dims[2] = {first + n, width};
  checked(H5Dset_extent(dataset, new_dims), loc, "cannot extend dataset", 0);
  Id file_space(checked(H5Dget_space(dataset), loc, "cannot get dataspace"));
  const hsize_t start[2] = {first, 0};
  const hsize_t count[2] = {n, width};
  checked(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr), loc,
          "cannot select rows", 0);
  Id mem_space(H5Screate_simple(rank, count, nullptr));
  checked(H5Dwrite(dataset, mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, data), loc,
          ("cannot write rows " + std::to_string(first) + " to " + std::to_string(first + n - 1)).c_str(), 0);
}

void read_rows(hid_t dataset, hid_t mem_type, std::uint64_t first, std::uint64_t n, hsize_t width, void* data,
               const Loc& loc) {
  if (n == 0) return;
  const int rank = width == 0 ? 1 : 2;
  Id file_space(checked(H5Dget_space(dataset), loc, "cannot get dataspace"));
  const hsize_t start[2] = {first, 0};
  const hsize_t count[2] = {n, width};
  checked(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr), loc,
          "cannot select rows", 0);
  Id mem_space(H5Screate_simple(rank, count, nullptr));
  checked(H5Dread(dataset, mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, data), loc,
          ("cannot read rows " + std::to_string(first) + " to " + std::to_string(first + n - 1)).c_str(), 0);
}

// Reads the given rows (any order) of a 1-D dataset into `data`, in the order given.
void read_points(hid_t dataset, hid_t mem_type, const std::vector<hsize_t>& rows, void* data, const Loc& loc) {
  if (rows.empty()) return;
  Id file_space(checked(H5Dget_space(dataset), loc, "cannot get dataspace"));
  checked(H5Sselect_elements(file_space.get(), H5S_SELECT_SET, rows.size(), rows.data()), loc, "cannot select rows", 0);
  const hsize_t count = rows.size();
  Id mem_space(H5Screate_simple(1, &count, nullptr));
  checked(H5Dread(dataset, mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, data), loc, "cannot read rows", 0);
}

// ---------------------------------------------------------------------------------------------
// Commit record: two slots of kCommitWords uint64; the valid slot with the higher sequence number
// is current. The writer overwrites the older slot, so a torn write leaves the other one intact.

struct CommitRecord {
  std::uint64_t seq = 0;
  std::uint64_t n_rows = 0;
  std::uint64_t n_trajectories = 0;
  std::uint64_t n_samples = 0;
  bool complete = false;
};

std::uint64_t commit_check(const std::uint64_t* words) {
  // FNV-1a 64 over the first kCommitWords - 1 words (little-endian bytes).
  std::uint64_t hash = 14695981039346656037ULL;
  for (hsize_t w = 0; w + 1 < kCommitWords; ++w)
    for (int b = 0; b < 8; ++b) {
      hash ^= (words[w] >> (8 * b)) & 0xffU;
      hash *= 1099511628211ULL;
    }
  return hash;
}

std::array<std::uint64_t, kCommitWords> encode(const CommitRecord& r) {
  const std::uint64_t complete = r.complete ? 1U : 0U;
  std::array<std::uint64_t, kCommitWords> w{kCommitMagic, r.seq, r.n_rows, r.n_trajectories, r.n_samples, complete, 0, 0};
  w[kCommitWords - 1] = commit_check(w.data());
  return w;
}

bool decode(const std::uint64_t* w, CommitRecord& r) {
  if (w[0] != kCommitMagic || w[kCommitWords - 1] != commit_check(w) || w[5] > 1) return false;
  r = CommitRecord{w[1], w[2], w[3], w[4], w[5] == 1};
  return true;
}

void write_commit(hid_t dataset, const CommitRecord& record, const Loc& loc) {
  const auto words = encode(record);
  Id file_space(H5Dget_space(dataset));
  const hsize_t start[2] = {record.seq % kCommitSlots, 0};
  const hsize_t count[2] = {1, kCommitWords};
  H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr);
  Id mem_space(H5Screate_simple(2, count, nullptr));
  checked(H5Dwrite(dataset, H5T_NATIVE_UINT64, mem_space.get(), file_space.get(), H5P_DEFAULT, words.data()), loc,
          "cannot write commit record", 0);
}

// ---------------------------------------------------------------------------------------------
// Validation of what the runner passes (code, not user input: TOUCHDOWN_CHECK).

bool is_column_name(std::string_view name) {
  if (name.empty() || name.size() > 200) return false;
  int depth = 0;
  for (const char c : name) {
    if (c == '[') {
      if (++depth > 1) return false;
    } else if (c == ']') {
      if (--depth < 0) return false;
    } else if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) {
      return false;
    }
  }
  return depth == 0 && name.front() != '[';
}

bool is_key(std::string_view key) {
  return !key.empty() &&
         std::all_of(
             key.begin(), key.end(),
             [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-'; }) &&
         key != "." && key != "..";
}

void check_schema(const ResultsSchema& schema) {
  std::set<std::string> names{kRunIndexName};
  for (const auto& c : schema.columns) {
    TOUCHDOWN_CHECK(is_column_name(c.name), "column name", c.name);
    TOUCHDOWN_CHECK(names.insert(c.name).second, "duplicate or reserved column name", c.name);
    if (c.type == ColumnType::category) {
      TOUCHDOWN_CHECK(!c.categories.empty() && c.categories.size() <= kMaxCategories, c.name, c.categories.size());
      std::set<std::string> seen;
      for (const auto& n : c.categories) TOUCHDOWN_CHECK(!n.empty() && seen.insert(n).second, c.name, n);
    } else {
      TOUCHDOWN_CHECK(c.categories.empty(), "categories only for category columns", c.name);
    }
    if (c.type == ColumnType::text) {
      TOUCHDOWN_CHECK(c.text_bytes >= 1 && c.text_bytes <= kMaxTextBytes, c.name, c.text_bytes);
    } else {
      TOUCHDOWN_CHECK(c.text_bytes == 0, "text_bytes only for text columns", c.name);
    }
  }
  std::set<std::string> traj;
  for (const auto& c : schema.trajectory_columns) {
    TOUCHDOWN_CHECK(is_column_name(c.name), "trajectory column name", c.name);
    TOUCHDOWN_CHECK(traj.insert(c.name).second, "duplicate trajectory column", c.name);
  }
}

void check_pairs(const std::vector<std::pair<std::string, std::string>>& pairs, const char* what) {
  std::set<std::string> keys;
  for (const auto& [k, v] : pairs) TOUCHDOWN_CHECK(is_key(k) && keys.insert(k).second, what, k);
}

void check_metadata(const ResultsMetadata& m) {
  constexpr auto kMaxInt64 = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  TOUCHDOWN_CHECK(m.n_runs >= 1 && m.n_runs <= kMaxInt64, m.n_runs);
  TOUCHDOWN_CHECK(m.master_seed <= kMaxInt64, m.master_seed);
  TOUCHDOWN_CHECK(m.shard_count >= 1 && m.shard_index < m.shard_count && m.shard_count <= kMaxInt64, m.shard_index,
                  m.shard_count);
  check_pairs(m.settings, "setting key");
  check_pairs(m.notes, "note key");
}

// ---------------------------------------------------------------------------------------------
// Comparing campaigns.

// Where two texts first differ, for messages: "line 3: 'n_runs = 20' vs 'n_runs = 30'".
std::string first_difference(const std::string& a, const std::string& b) {
  std::istringstream sa(a);
  std::istringstream sb(b);
  std::string la;
  std::string lb;
  for (int line = 1;; ++line) {
    const bool ha = static_cast<bool>(std::getline(sa, la));
    const bool hb = static_cast<bool>(std::getline(sb, lb));
    if (!ha && !hb) return "whitespace at the end";
    if (!ha) la = "<end of text>";
    if (!hb) lb = "<end of text>";
    if (!ha || !hb || la != lb) {
      auto cut = [](std::string s) { return s.size() > 60 ? s.substr(0, 57) + "..." : s; };
      return "line " + std::to_string(line) + ": '" + cut(la) + "' vs '" + cut(lb) + "'";
    }
  }
}

std::string join(const std::vector<std::string>& items, const char* sep = ", ") {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? sep : "") + items[i];
  return out;
}

std::string pairs_text(std::vector<std::pair<std::string, std::string>> pairs) {
  std::sort(pairs.begin(), pairs.end());
  std::vector<std::string> items;
  for (const auto& [k, v] : pairs) items.push_back(k + "=" + v);
  return "{" + join(items) + "}";
}

// Differences of identity (and, with `with_shard`, the shard index) between metadata `a` (of
// `a_name`) and `b` (of `b_name`).
std::vector<std::string> identity_differences(const ResultsMetadata& a, const std::string& a_name,
                                              const ResultsMetadata& b, const std::string& b_name, bool with_shard) {
  std::vector<std::string> out;
  auto text = [&](const char* field, const std::string& x, const std::string& y) {
    if (x != y)
      out.push_back(std::string(field) + " differs (" + a_name + " vs " + b_name + ", " + first_difference(x, y) + ")");
  };
  auto value = [&](const char* field, const std::string& x, const std::string& y) {
    if (x != y) out.push_back(std::string(field) + ": '" + x + "' in " + a_name + ", '" + y + "' in " + b_name);
  };
  text("campaign TOML", a.campaign_toml, b.campaign_toml);
  text("mission TOML", a.mission_toml, b.mission_toml);
  text("vehicle TOML", a.vehicle_toml, b.vehicle_toml);
  value("aero_db_sha256", a.aero_db_sha256, b.aero_db_sha256);
  value("software_version", a.software_version, b.software_version);
  value("git_sha", a.git_sha, b.git_sha);
  value("master_seed", std::to_string(a.master_seed), std::to_string(b.master_seed));
  value("n_runs", std::to_string(a.n_runs), std::to_string(b.n_runs));
  value("shard_count", std::to_string(a.shard_count), std::to_string(b.shard_count));
  value("outcome_classes", "[" + join(a.outcome_classes) + "]", "[" + join(b.outcome_classes) + "]");
  value("settings", pairs_text(a.settings), pairs_text(b.settings));
  if (with_shard) value("shard_index", std::to_string(a.shard_index), std::to_string(b.shard_index));
  return out;
}

std::string describe(const ResultColumn& c) {
  std::string s = c.name + " (" + to_string(c.type);
  if (c.type == ColumnType::category) s += " [" + join(c.categories) + "]";
  if (c.type == ColumnType::text) s += "[" + std::to_string(c.text_bytes) + "]";
  s += ", units '" + c.unit + "', frame '" + c.frame + "')";
  return s;
}

std::vector<std::string> schema_differences(const ResultsSchema& a, const std::string& a_name, const ResultsSchema& b,
                                            const std::string& b_name) {
  std::vector<std::string> out;
  const std::size_t n = std::max(a.columns.size(), b.columns.size());
  for (std::size_t i = 0; i < n; ++i) {
    const std::string x = i < a.columns.size() ? describe(a.columns[i]) : "<none>";
    const std::string y = i < b.columns.size() ? describe(b.columns[i]) : "<none>";
    if (x != y ||
        (i < a.columns.size() && i < b.columns.size() && a.columns[i].description != b.columns[i].description))
      out.push_back("column " + std::to_string(i) + ": " + x + " in " + a_name + ", " + y + " in " + b_name);
  }
  auto traj = [](const ResultsSchema& s) {
    std::vector<std::string> items;
    for (const auto& c : s.trajectory_columns) items.push_back(c.name + " [" + c.units + "]");
    return "[" + join(items) + "]";
  };
  if (traj(a) != traj(b))
    out.push_back("trajectory columns: " + traj(a) + " in " + a_name + ", " + traj(b) + " in " + b_name);
  return out;
}

// "0-9, 15, 20-29" (at most `max_ranges` ranges, then a count).
std::string run_ranges(const std::vector<std::uint64_t>& runs, std::size_t max_ranges = 20) {
  std::string out;
  std::size_t n_ranges = 0;
  for (std::size_t i = 0; i < runs.size();) {
    std::size_t j = i;
    while (j + 1 < runs.size() && runs[j + 1] == runs[j] + 1) ++j;
    if (n_ranges == max_ranges) {
      out += ", ...";
      break;
    }
    out += (n_ranges ? ", " : "") + std::to_string(runs[i]) + (j > i ? "-" + std::to_string(runs[j]) : "");
    ++n_ranges;
    i = j + 1;
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Files on disk: locks, fsync, rename.

// An fcntl open-file-description lock on a whole file: held while a writer owns the file,
// released by the kernel when the descriptor closes or the process dies (kill -9 included).
// Independent of the flock(2) locks HDF5 takes itself.
class FileLock {
 public:
  FileLock() = default;
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  FileLock(FileLock&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  FileLock& operator=(FileLock&& o) noexcept {
    if (this != &o) {
      release();
      fd_ = o.fd_;
      o.fd_ = -1;
    }
    return *this;
  }
  ~FileLock() { release(); }

  // Locks `path`; InputError if another writer holds it, WorkError if it cannot be opened.
  static FileLock acquire(const fs::path& path) {
    FileLock lock;
    lock.fd_ = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
    if (lock.fd_ < 0) throw WorkError(path.string() + ": cannot open for writing: " + std::strerror(errno));
    struct flock request {};
    request.l_type = F_WRLCK;
    request.l_whence = SEEK_SET;
    if (::fcntl(lock.fd_, F_OFD_SETLK, &request) != 0) {
      const int error = errno;
      // A file system without lock support (some network mounts): go on unprotected.
      if (error == ENOLCK || error == EINVAL || error == ENOSYS || error == EOPNOTSUPP) return lock;
      if (error == EAGAIN || error == EACCES)
        throw InputError(path.string() +
                         ": is being written by another touchdown process (its results writer holds "
                         "the file's lock); wait for it or stop it first");
      throw WorkError(path.string() + ": cannot lock: " + std::strerror(error));
    }
    return lock;
  }
  void release() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
};

void fsync_path(const fs::path& path, bool directory) {
  const int fd = ::open(path.c_str(), (directory ? O_RDONLY | O_DIRECTORY : O_RDWR) | O_CLOEXEC);
  if (fd < 0) throw WorkError(path.string() + ": cannot open to sync: " + std::strerror(errno));
  const int status = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (status != 0) throw WorkError(path.string() + ": fsync failed: " + std::strerror(error));
}

fs::path parent_or_dot(const fs::path& path) { return path.has_parent_path() ? path.parent_path() : fs::path("."); }

// Renames `tmp` over `target` and makes the rename durable.
void replace_file(const fs::path& tmp, const fs::path& target, bool sync) {
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw WorkError("cannot rename " + tmp.string() + " to " + target.string() + ": " + ec.message());
  }
  if (sync) fsync_path(parent_or_dot(target), true);
}

// ---------------------------------------------------------------------------------------------
// An open results file for writing: the datasets of the layout, in schema order.

struct OpenLayout {
  std::string file;  // for messages
  Id fid;
  Id run_index;
  std::vector<Id> columns;
  std::vector<Id> memory_types;
  Id traj_samples;  // invalid when the schema has no trajectory columns
  Id traj_index;
  Id commit;

  Loc loc(const std::string& object) const { return Loc{file, object, false}; }
  Loc column_loc(std::size_t i, const ResultsSchema& schema) const {
    return loc(std::string("/") + kRunsGroup + "/" + schema.columns[i].name);
  }

  void flush(bool sync) {
    checked(H5Fflush(fid.get(), H5F_SCOPE_GLOBAL), loc("/"), "cannot flush", 0);
    if (!sync) return;
    int* fd = nullptr;
    checked(H5Fget_vfd_handle(fid.get(), H5P_DEFAULT, reinterpret_cast<void**>(&fd)), loc("/"),
            "cannot get the file descriptor", 0);
    if (fd == nullptr || ::fsync(*fd) != 0) fail_write(file, "/", std::string("fsync failed: ") + std::strerror(errno));
  }

  // Flushes (errors reported) and closes the file with every dataset of it.
  void close() {
    if (!fid.valid()) return;
    flush(false);
    run_index = Id();
    columns.clear();
    traj_samples = Id();
    traj_index = Id();
    commit = Id();
    fid = Id();
  }
};

std::vector<std::string> names_of(const std::vector<core::ColumnSpec>& columns, std::string core::ColumnSpec::*field) {
  std::vector<std::string> out;
  for (const auto& c : columns) out.push_back(c.*field);
  return out;
}

void write_pairs_group(hid_t fid, const char* group_name, const std::vector<std::pair<std::string, std::string>>& pairs,
                       const std::string& file) {
  const Loc loc{file, "/", false};
  h5::Group group(create_group(fid, group_name, loc), h5::Where{file, std::string("/") + group_name, false});
  for (const auto& [k, v] : pairs) group.set_attribute(k, v);
}

// Creates `path` with the full layout, empty, and a commit record {seq 1, 0 rows}; returns it open.
OpenLayout create_layout(const fs::path& path, const ResultsSchema& schema, const ResultsMetadata& meta,
                         const std::vector<std::string>& history) {
  h5::silence_hdf5_errors();
  OpenLayout out;
  out.file = path.string();
  const Loc root_loc{out.file, "/", false};
  Id fapl = file_access(true);
  Id fcpl(H5Pcreate(H5P_FILE_CREATE));
  out.fid =
      Id(checked(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get()), root_loc, "cannot create HDF5 file"));

  h5::Group root(Id(checked(H5Gopen2(out.fid.get(), "/", H5P_DEFAULT), root_loc, "cannot open root group")),
                 h5::Where{out.file, "/", false});
  root.set_attribute("filetype", std::string(kResultsFiletype));
  root.set_attribute("format_version", std::vector<std::int64_t>{kResultsFormatMajor, kResultsFormatMinor});
  root.set_attribute("software_version", meta.software_version);
  root.set_attribute("git_sha", meta.git_sha);
  root.set_attribute("created_utc", meta.created_utc);
  root.set_attribute("config", meta.campaign_toml);
  root.set_attribute("mission_toml", meta.mission_toml);
  root.set_attribute("vehicle_toml", meta.vehicle_toml);
  root.set_attribute("aero_db_sha256", meta.aero_db_sha256);
  root.set_attribute("campaign_seed", static_cast<std::int64_t>(meta.master_seed));
  root.set_attribute("n_runs", static_cast<std::int64_t>(meta.n_runs));
  root.set_attribute("shard", std::vector<std::int64_t>{static_cast<std::int64_t>(meta.shard_index),
                                                        static_cast<std::int64_t>(meta.shard_count)});
  root.set_attribute("outcome_classes", meta.outcome_classes);
  root.set_attribute("history", history);
  write_pairs_group(out.fid.get(), kSettingsGroup, meta.settings, out.file);
  write_pairs_group(out.fid.get(), kNotesGroup, meta.notes, out.file);

  // /runs
  Id runs = create_group(out.fid.get(), kRunsGroup, root_loc);
  const Loc runs_loc = root_loc.child(kRunsGroup);
  {
    h5::Group runs_group(Id(H5Gopen2(out.fid.get(), kRunsGroup, H5P_DEFAULT)), h5::Where{out.file, "/runs", false});
    std::vector<std::string> names;
    for (const auto& c : schema.columns) names.push_back(c.name);
    runs_group.set_attribute("columns", names);
  }
  {
    Id ds = create_extendible(runs.get(), kRunIndexName, H5T_STD_U64LE, 0, chunk_rows_for(8), runs_loc);
    h5::Dataset d(std::move(ds), h5::Where{out.file, "/runs/run_index", false});
    d.set_attribute("units", std::string("1"));
    d.set_attribute("frame", std::string(""));
    d.set_attribute("description",
                    std::string("run index i_run (0-based); draws are a pure function of (seed, i_run)"));
  }
  for (const auto& c : schema.columns) {
    Id type = column_type(c);
    Id ds = create_extendible(runs.get(), c.name, type.get(), 0, chunk_rows_for(element_bytes(c)), runs_loc);
    h5::Dataset d(std::move(ds), h5::Where{out.file, "/runs/" + c.name, false});
    d.set_attribute("units", c.unit);
    d.set_attribute("frame", c.frame);
    d.set_attribute("description", c.description);
  }

  // /trajectories
  if (!schema.trajectory_columns.empty()) {
    Id traj = create_group(out.fid.get(), kTrajGroup, root_loc);
    const Loc traj_loc = root_loc.child(kTrajGroup);
    {
      h5::Group g(Id(H5Gopen2(out.fid.get(), kTrajGroup, H5P_DEFAULT)), h5::Where{out.file, "/trajectories", false});
      g.set_attribute("columns", names_of(schema.trajectory_columns, &core::ColumnSpec::name));
      g.set_attribute("units", names_of(schema.trajectory_columns, &core::ColumnSpec::units));
      g.set_attribute("descriptions", names_of(schema.trajectory_columns, &core::ColumnSpec::description));
    }
    const hsize_t width = schema.trajectory_columns.size();
    Id samples = create_extendible(traj.get(), "samples", H5T_IEEE_F64LE, width, chunk_rows_for(8 * width), traj_loc);
    Id index = create_extendible(traj.get(), "index", H5T_STD_U64LE, kTrajIndexWidth, 1024, traj_loc);
    h5::Dataset(std::move(index), h5::Where{out.file, "/trajectories/index", false})
        .set_attribute("columns", std::vector<std::string>{"run_index", "first_sample", "n_samples"});
  }

  // /commit: fixed [2, 8] uint64, contiguous, allocated now.
  {
    const hsize_t dims[2] = {kCommitSlots, kCommitWords};
    Id space(H5Screate_simple(2, dims, nullptr));
    Id dcpl = no_time_tracking(H5P_DATASET_CREATE);
    H5Pset_alloc_time(dcpl.get(), H5D_ALLOC_TIME_EARLY);
    Id ds(checked(
        H5Dcreate2(out.fid.get(), kCommitName, H5T_STD_U64LE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
        root_loc.child(kCommitName), "cannot create dataset"));
    write_commit(ds.get(), CommitRecord{0, 0, 0, 0, false}, root_loc.child(kCommitName));
    write_commit(ds.get(), CommitRecord{1, 0, 0, 0, false}, root_loc.child(kCommitName));
  }
  runs = Id();

  // Re-open the datasets the writer streams into.
  const Loc rl{out.file, "/runs", false};
  Id runs_again(checked(H5Gopen2(out.fid.get(), kRunsGroup, H5P_DEFAULT), rl, "cannot open group"));
  out.run_index = open_dataset(runs_again.get(), kRunIndexName, rl);
  for (const auto& c : schema.columns) {
    out.columns.push_back(open_dataset(runs_again.get(), c.name, rl));
    out.memory_types.push_back(memory_type(c));
  }
  if (!schema.trajectory_columns.empty()) {
    const Loc tl{out.file, "/trajectories", false};
    Id traj(checked(H5Gopen2(out.fid.get(), kTrajGroup, H5P_DEFAULT), tl, "cannot open group"));
    out.traj_samples = open_dataset(traj.get(), "samples", tl);
    out.traj_index = open_dataset(traj.get(), "index", tl);
  }
  out.commit = open_dataset(out.fid.get(), kCommitName, root_loc);
  return out;
}

// Opens an existing results file (layout already checked by a reader) for SWMR writing.
OpenLayout open_layout_swmr(const fs::path& path, const ResultsSchema& schema) {
  h5::silence_hdf5_errors();
  OpenLayout out;
  out.file = path.string();
  const Loc root_loc{out.file, "/", false};
  Id fapl = file_access(true);
  out.fid = Id(checked(H5Fopen(path.c_str(), H5F_ACC_RDWR | H5F_ACC_SWMR_WRITE, fapl.get()), root_loc,
                       "cannot open HDF5 file for SWMR writing"));
  const Loc rl{out.file, "/runs", false};
  Id runs(checked(H5Gopen2(out.fid.get(), kRunsGroup, H5P_DEFAULT), rl, "cannot open group"));
  out.run_index = open_dataset(runs.get(), kRunIndexName, rl);
  for (const auto& c : schema.columns) {
    out.columns.push_back(open_dataset(runs.get(), c.name, rl));
    out.memory_types.push_back(memory_type(c));
  }
  if (!schema.trajectory_columns.empty()) {
    const Loc tl{out.file, "/trajectories", false};
    Id traj(checked(H5Gopen2(out.fid.get(), kTrajGroup, H5P_DEFAULT), tl, "cannot open group"));
    out.traj_samples = open_dataset(traj.get(), "samples", tl);
    out.traj_index = open_dataset(traj.get(), "index", tl);
  }
  out.commit = open_dataset(out.fid.get(), kCommitName, root_loc);
  return out;
}

// Text cut to `width` bytes at a UTF-8 character boundary, NUL-padded, into `out`.
void put_text(const std::string& text, std::size_t width, char* out) {
  std::size_t n = std::min(text.size(), width);
  if (n < text.size())
    while (n > 0 && (static_cast<unsigned char>(text[n]) & 0xC0U) == 0x80U) --n;  // do not split a character
  std::memcpy(out, text.data(), n);
  std::memset(out + n, 0, width - n);
}

}  // namespace

// =============================================================================================
// Public small types.

const char* to_string(ColumnType type) {
  switch (type) {
    case ColumnType::float64: return "float64";
    case ColumnType::int64: return "int64";
    case ColumnType::category: return "category";
    case ColumnType::text: return "text";
  }
  return "?";
}

ResultColumn float64_column(std::string name, std::string unit, std::string description, std::string frame) {
  return ResultColumn{
      std::move(name), std::move(unit), std::move(frame), std::move(description), ColumnType::float64, {}, 0};
}

ResultColumn int64_column(std::string name, std::string unit, std::string description) {
  return ResultColumn{std::move(name), std::move(unit), "", std::move(description), ColumnType::int64, {}, 0};
}

ResultColumn category_column(std::string name, std::vector<std::string> categories, std::string description) {
  return ResultColumn{std::move(name), "", "", std::move(description), ColumnType::category, std::move(categories), 0};
}

ResultColumn text_column(std::string name, std::size_t text_bytes, std::string description) {
  return ResultColumn{std::move(name), "", "", std::move(description), ColumnType::text, {}, text_bytes};
}

// The bitmap grows with the largest run inserted, so a set sized from a (possibly corrupt)
// n_runs in a file allocates nothing up front.
RunSet::RunSet(std::uint64_t n_runs) : n_runs_(n_runs) {}

bool RunSet::contains(std::uint64_t i_run) const {
  return i_run / 64 < words_.size() && ((words_[i_run / 64] >> (i_run % 64)) & 1U) != 0;
}

bool RunSet::subset_of(const RunSet& other) const {
  for (std::size_t w = 0; w < words_.size(); ++w) {
    const std::uint64_t theirs = w < other.words_.size() ? other.words_[w] : 0;
    if ((words_[w] & ~theirs) != 0) return false;
  }
  return true;
}

bool RunSet::insert(std::uint64_t i_run) {
  TOUCHDOWN_CHECK(i_run < n_runs_, "run index out of range", i_run, n_runs_);
  if (i_run / 64 >= words_.size()) words_.resize(i_run / 64 + 1, 0);
  std::uint64_t& word = words_[i_run / 64];
  const std::uint64_t bit = std::uint64_t{1} << (i_run % 64);
  if ((word & bit) != 0) return false;
  word |= bit;
  ++count_;
  return true;
}

std::vector<std::uint64_t> RunSet::missing() const {
  std::vector<std::uint64_t> out;
  for (std::uint64_t i = 0; i < n_runs_; ++i) {
    if (i % 64 == 0 && i / 64 < words_.size() && words_[i / 64] == ~std::uint64_t{0} && i + 64 <= n_runs_) {
      i += 63;
      continue;
    }
    if (!contains(i)) out.push_back(i);
  }
  return out;
}

ResultsChunk::ResultsChunk(std::vector<ResultColumn> columns, std::size_t capacity) : columns_(std::move(columns)) {
  for (const auto& c : columns_) {
    switch (c.type) {
      case ColumnType::float64:
        slot_.push_back(f64_.size());
        f64_.emplace_back();
        break;
      case ColumnType::int64:
        slot_.push_back(i64_.size());
        i64_.emplace_back();
        break;
      case ColumnType::category:
        slot_.push_back(u8_.size());
        u8_.emplace_back();
        break;
      case ColumnType::text:
        slot_.push_back(text_.size());
        text_.emplace_back();
        break;
    }
  }
  run_index_.reserve(capacity);
  for (auto& v : f64_) v.reserve(capacity);
  for (auto& v : i64_) v.reserve(capacity);
  for (auto& v : u8_) v.reserve(capacity);
  for (auto& v : text_) v.reserve(capacity);
}

void ResultsChunk::resize(std::size_t n_rows) {
  run_index_.resize(n_rows, 0);
  for (auto& v : f64_) v.resize(n_rows, std::numeric_limits<double>::quiet_NaN());
  for (auto& v : i64_) v.resize(n_rows, 0);
  for (auto& v : u8_) v.resize(n_rows, 0);
  for (auto& v : text_) v.resize(n_rows);
}

std::size_t ResultsChunk::column_index(std::string_view name) const {
  for (std::size_t i = 0; i < columns_.size(); ++i)
    if (columns_[i].name == name) return i;
  TOUCHDOWN_CHECK(false, "no such column", std::string(name));
}

std::span<double> ResultsChunk::float64(std::size_t i) {
  TOUCHDOWN_CHECK(i < columns_.size() && columns_[i].type == ColumnType::float64, i);
  return f64_[slot_[i]];
}
std::span<std::int64_t> ResultsChunk::int64(std::size_t i) {
  TOUCHDOWN_CHECK(i < columns_.size() && columns_[i].type == ColumnType::int64, i);
  return i64_[slot_[i]];
}
std::span<std::uint8_t> ResultsChunk::category(std::size_t i) {
  TOUCHDOWN_CHECK(i < columns_.size() && columns_[i].type == ColumnType::category, i);
  return u8_[slot_[i]];
}
std::span<std::string> ResultsChunk::text(std::size_t i) {
  TOUCHDOWN_CHECK(i < columns_.size() && columns_[i].type == ColumnType::text, i);
  return text_[slot_[i]];
}

std::vector<ColumnValues> ResultsChunk::values() const {
  std::vector<ColumnValues> out;
  out.reserve(columns_.size());
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    switch (columns_[i].type) {
      case ColumnType::float64: out.emplace_back(std::span<const double>(f64_[slot_[i]])); break;
      case ColumnType::int64: out.emplace_back(std::span<const std::int64_t>(i64_[slot_[i]])); break;
      case ColumnType::category: out.emplace_back(std::span<const std::uint8_t>(u8_[slot_[i]])); break;
      case ColumnType::text: out.emplace_back(std::span<const std::string>(text_[slot_[i]])); break;
    }
  }
  return out;
}

void set_append_observer_for_testing(void (*observer)(AppendPhase phase)) { g_append_observer = observer; }

// =============================================================================================
// Reader.

struct TrajectoryEntry {
  std::uint64_t run = 0;
  std::uint64_t first_sample = 0;
  std::uint64_t n_samples = 0;
  bool operator<(const TrajectoryEntry& o) const { return run < o.run; }
};

struct ResultsReader::Impl {
  fs::path path;
  std::string file;
  Id fid;
  bool clean = true;
  std::array<std::int64_t, 2> version{0, 0};
  ResultsMetadata meta;
  ResultsSchema schema;
  std::vector<std::string> history;
  CommitRecord commit;
  Id run_index;
  std::vector<Id> columns;  // schema order
  Id traj_samples;
  std::vector<TrajectoryEntry> trajectories;  // committed, of committed runs, sorted by run
  RunSet runs;                                // committed runs

  Loc loc(const std::string& object) const { return Loc{file, object, true}; }
  Loc column_loc(std::size_t i) const { return loc("/runs/" + schema.columns[i].name); }

  std::size_t column_number(std::string_view name) const {
    for (std::size_t i = 0; i < schema.columns.size(); ++i)
      if (schema.columns[i].name == name) return i;
    std::vector<std::string> names;
    for (const auto& c : schema.columns) names.push_back(c.name);
    fail_read(file, "/runs", "no column '" + std::string(name) + "' (columns: " + join(names) + ")");
  }

  std::size_t typed_column(std::string_view name, ColumnType type) const {
    const std::size_t i = column_number(name);
    if (schema.columns[i].type != type)
      fail_read(file, "/runs/" + std::string(name),
                std::string("column is ") + to_string(schema.columns[i].type) + ", not " + to_string(type));
    return i;
  }

  void check_range(std::uint64_t first, std::uint64_t n) const {
    if (first > commit.n_rows || n > commit.n_rows - first)
      fail_read(file, "/runs",
                "rows " + std::to_string(first) + " + " + std::to_string(n) + " pass the " +
                    std::to_string(commit.n_rows) + " committed rows");
  }

  // Raw rows of column i (element type of the column's memory type) into `out`.
  void read_column_rows(std::size_t i, std::uint64_t first, std::uint64_t n, void* out) const {
    Id mem = memory_type(schema.columns[i]);
    read_rows(columns[i].get(), mem.get(), first, n, 0, out, column_loc(i));
  }

  std::vector<std::uint64_t> run_rows(std::uint64_t first, std::uint64_t n) const {
    std::vector<std::uint64_t> out(n);
    read_rows(run_index.get(), H5T_NATIVE_UINT64, first, n, 0, out.data(), loc("/runs/run_index"));
    return out;
  }

  std::vector<std::uint8_t> category_rows(std::size_t i, std::uint64_t first, std::uint64_t n) const {
    std::vector<std::uint8_t> out(n);
    read_column_rows(i, first, n, out.data());
    const std::size_t k = schema.columns[i].categories.size();
    for (std::uint64_t r = 0; r < n; ++r)
      if (out[r] >= k)
        fail_read(file, "/runs/" + schema.columns[i].name,
                  "row " + std::to_string(first + r) + ": code " + std::to_string(out[r]) +
                      " is not a category (0 to " + std::to_string(k - 1) + ")");
    return out;
  }

  std::vector<std::string> text_rows(std::size_t i, std::uint64_t first, std::uint64_t n) const {
    const std::size_t width = schema.columns[i].text_bytes;
    std::vector<char> raw(n * width + 1, '\0');
    read_column_rows(i, first, n, raw.data());
    std::vector<std::string> out;
    out.reserve(n);
    for (std::uint64_t r = 0; r < n; ++r) {
      const char* begin = raw.data() + r * width;
      out.emplace_back(begin, strnlen(begin, width));
    }
    return out;
  }

  void open_file();
  void read_metadata();
  void read_schema();
  void read_commit();
  void validate_runs();
  void read_trajectory_index();
  void check_within_file(hid_t dataset, std::uint64_t n_rows, const std::string& object) const;
};

namespace {

std::vector<std::string> attribute_names(hid_t object) {
  std::vector<std::string> names;
  auto visit = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    return 0;
  };
  H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_INC, nullptr, visit, &names);
  return names;
}

std::vector<std::pair<std::string, std::string>> read_pairs_group(const h5::Group& root, const char* name) {
  std::vector<std::pair<std::string, std::string>> out;
  const h5::Group group = root.open_group(name);
  for (const auto& key : attribute_names(group.id())) out.emplace_back(key, group.string_attribute(key));
  return out;
}

std::uint64_t non_negative(std::int64_t value, const std::string& file, const std::string& what) {
  if (value < 0) fail_read(file, "/", what + " = " + std::to_string(value) + ": must be >= 0");
  return static_cast<std::uint64_t>(value);
}

}  // namespace

void ResultsReader::Impl::open_file() {
  h5::silence_hdf5_errors();
  std::error_code ec;
  if (!fs::exists(path, ec)) fail_read(file, "/", "no such file");
  if (fs::is_directory(path, ec)) fail_read(file, "/", "is a directory, not a results file");
  const htri_t is_hdf5 = H5Fis_hdf5(path.c_str());
  H5Eclear2(H5E_DEFAULT);
  if (is_hdf5 < 0) fail_read(file, "/", "cannot read the file");
  if (is_hdf5 == 0) fail_read(file, "/", "not an HDF5 file (no HDF5 signature); expected a touchdown results file");
  fid = Id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (fid.valid()) return;
  const std::string plain_error = hdf5_error_text();
  // A writer in SWMR mode, running or killed, leaves the superblock's write flags set: only a
  // SWMR reader may open the file then (HDF5 1.10 H5F_open: "file is already open for write").
  Id fapl = file_access(false);
  fid = Id(H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, fapl.get()));
  if (fid.valid()) {
    clean = false;
    return;
  }
  hdf5_error_text();
  fail_read(
      file, "/",
      "cannot open as HDF5: the file is truncated, corrupt or held by another writer (HDF5: " + plain_error + ")");
}

void ResultsReader::Impl::read_metadata() {
  const h5::Group root(Id(checked(H5Gopen2(fid.get(), "/", H5P_DEFAULT), loc("/"), "cannot open root group")),
                       h5::Where{file, "/", true});
  if (!root.has_attribute("filetype"))
    fail_read(file, "/", "not a touchdown results file (HDF5 without a 'filetype' attribute)");
  const std::string filetype = root.string_attribute("filetype");
  if (filetype != kResultsFiletype)
    fail_read(file, "/",
              "not a touchdown results file: filetype is '" + filetype + "', expected '" + kResultsFiletype + "'");
  const auto v = root.int_array_attribute("format_version");
  if (v.size() != 2) fail_read(file, "/", "format_version must hold [major, minor]");
  version = {v[0], v[1]};
  if (v[0] != kResultsFormatMajor)
    fail_read(file, "/",
              "results format version " + std::to_string(v[0]) + "." + std::to_string(v[1]) +
                  " is not supported: this touchdown reads version " + std::to_string(kResultsFormatMajor) +
                  ".x (up to " + std::to_string(kResultsFormatMajor) + "." + std::to_string(kResultsFormatMinor) +
                  " written)");
  meta.software_version = root.string_attribute("software_version");
  meta.git_sha = root.string_attribute("git_sha");
  meta.created_utc = root.string_attribute("created_utc");
  meta.campaign_toml = root.string_attribute("config");
  meta.mission_toml = root.string_attribute("mission_toml");
  meta.vehicle_toml = root.string_attribute("vehicle_toml");
  meta.aero_db_sha256 = root.string_attribute("aero_db_sha256");
  meta.master_seed = non_negative(root.int_attribute("campaign_seed"), file, "campaign_seed");
  meta.n_runs = non_negative(root.int_attribute("n_runs"), file, "n_runs");
  if (meta.n_runs == 0) fail_read(file, "/", "n_runs = 0: must be >= 1");
  const auto shard = root.int_array_attribute("shard");
  if (shard.size() != 2 || shard[0] < 0 || shard[1] < 1 || shard[0] >= shard[1])
    fail_read(file, "/", "shard must be [K, N] with 0 <= K < N");
  meta.shard_index = static_cast<std::uint64_t>(shard[0]);
  meta.shard_count = static_cast<std::uint64_t>(shard[1]);
  meta.outcome_classes = root.string_array_attribute("outcome_classes");
  history = root.string_array_attribute("history");
  meta.settings = read_pairs_group(root, kSettingsGroup);
  meta.notes = read_pairs_group(root, kNotesGroup);
}

void ResultsReader::Impl::read_schema() {
  const h5::Group root(Id(H5Gopen2(fid.get(), "/", H5P_DEFAULT)), h5::Where{file, "/", true});
  const h5::Group runs_group = root.open_group(kRunsGroup);
  const auto names = runs_group.string_array_attribute("columns");
  const Loc rl = loc("/runs");
  run_index = open_dataset(runs_group.id(), kRunIndexName, rl);
  {
    Id type(H5Dget_type(run_index.get()));
    if (H5Tget_class(type.get()) != H5T_INTEGER || H5Tget_size(type.get()) != 8 ||
        H5Tget_sign(type.get()) != H5T_SGN_NONE)
      fail_read(file, "/runs/run_index", "must be uint64");
  }
  for (const auto& name : names) {
    if (!is_column_name(name)) fail_read(file, "/runs", "bad column name '" + name + "'");
    Id ds = open_dataset(runs_group.id(), name, rl);
    const std::string object = "/runs/" + name;
    const h5::Dataset attrs(Id(H5Dopen2(runs_group.id(), name.c_str(), H5P_DEFAULT)), h5::Where{file, object, true});
    ResultColumn c;
    c.name = name;
    c.unit = attrs.string_attribute("units");
    c.frame = attrs.string_attribute("frame");
    c.description = attrs.string_attribute("description");
    Id type(H5Dget_type(ds.get()));
    const H5T_class_t cls = H5Tget_class(type.get());
    const std::size_t size = H5Tget_size(type.get());
    if (cls == H5T_FLOAT && size == 8) {
      c.type = ColumnType::float64;
    } else if (cls == H5T_INTEGER && size == 8 && H5Tget_sign(type.get()) == H5T_SGN_2) {
      c.type = ColumnType::int64;
    } else if (cls == H5T_ENUM && size == 1) {
      c.type = ColumnType::category;
      const int n = H5Tget_nmembers(type.get());
      if (n < 1 || n > static_cast<int>(kMaxCategories)) fail_read(file, object, "category type needs 1 to 255 names");
      for (int m = 0; m < n; ++m) {
        std::uint8_t code = 0;
        H5Tget_member_value(type.get(), static_cast<unsigned>(m), &code);
        char* member = H5Tget_member_name(type.get(), static_cast<unsigned>(m));
        const std::string member_name = member ? member : "";
        H5free_memory(member);
        if (code != m) fail_read(file, object, "category codes must be 0, 1, ... in order");
        c.categories.push_back(member_name);
      }
    } else if (cls == H5T_STRING && H5Tis_variable_str(type.get()) == 0 && size >= 1 && size <= kMaxTextBytes) {
      c.type = ColumnType::text;
      c.text_bytes = size;
    } else {
      fail_read(file, object, "unsupported datatype: expected float64, int64, uint8 enum or fixed-length string");
    }
    columns.push_back(std::move(ds));
    schema.columns.push_back(std::move(c));
  }
  if (root.has(kTrajGroup)) {
    const h5::Group traj = root.open_group(kTrajGroup);
    const auto tn = traj.string_array_attribute("columns");
    const auto tu = traj.string_array_attribute("units");
    const auto td = traj.string_array_attribute("descriptions");
    if (tn.empty() || tu.size() != tn.size() || td.size() != tn.size())
      fail_read(file, "/trajectories", "attributes columns, units and descriptions must have the same, nonzero length");
    for (std::size_t i = 0; i < tn.size(); ++i) schema.trajectory_columns.push_back({tn[i], tu[i], td[i]});
    traj_samples = open_dataset(traj.id(), "samples", loc("/trajectories"));
    const auto dims = extent_of(traj_samples.get(), loc("/trajectories/samples"));
    if (dims.size() != 2 || dims[1] != tn.size())
      fail_read(file, "/trajectories/samples", "must be [n_samples, " + std::to_string(tn.size()) + "]");
  }
}

void ResultsReader::Impl::read_commit() {
  const Loc cl = loc("/commit");
  Id ds = open_dataset(fid.get(), kCommitName, loc("/"));
  const auto dims = extent_of(ds.get(), cl);
  if (dims != std::vector<hsize_t>{kCommitSlots, kCommitWords}) fail_read(file, "/commit", "must be uint64 [2, 8]");
  std::array<std::uint64_t, kCommitSlots * kCommitWords> words{};
  checked(H5Dread(ds.get(), H5T_NATIVE_UINT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, words.data()), cl, "cannot read", 0);
  bool found = false;
  for (hsize_t s = 0; s < kCommitSlots; ++s) {
    CommitRecord r;
    if (decode(words.data() + s * kCommitWords, r) && (!found || r.seq > commit.seq)) {
      commit = r;
      found = true;
    }
  }
  if (!found)
    fail_read(file, "/commit", "no valid commit record (both slots fail their checksum): the file is corrupt");
  auto check_extent = [&](hid_t d, std::uint64_t n, const std::string& object) {
    const auto e = extent_of(d, loc(object));
    if (e.empty() || e[0] < n)
      fail_read(file, object,
                "holds " + std::to_string(e.empty() ? 0 : e[0]) + " rows but " + std::to_string(n) +
                    " are committed: the file is corrupt");
    if (!clean) check_within_file(d, n, object);
  };
  check_extent(run_index.get(), commit.n_rows, "/runs/run_index");
  for (std::size_t i = 0; i < columns.size(); ++i)
    check_extent(columns[i].get(), commit.n_rows, "/runs/" + schema.columns[i].name);
  if (traj_samples.valid()) {
    check_extent(traj_samples.get(), commit.n_samples, "/trajectories/samples");
  } else if (commit.n_trajectories != 0 || commit.n_samples != 0) {
    fail_read(file, "/commit", "counts trajectories but the file has no /trajectories group");
  }
}

// For a file whose writer died (SWMR read): HDF5 skips its end-of-file check, and reads past the
// end return zeros, so check that every chunk holding committed rows lies inside the file.
void ResultsReader::Impl::check_within_file(hid_t dataset, std::uint64_t n_rows, const std::string& object) const {
  if (n_rows == 0) return;
  std::error_code ec;
  const auto file_size = fs::file_size(path, ec);
  if (ec) fail_read(file, object, "cannot get the file size: " + ec.message());
  Id dcpl(H5Dget_create_plist(dataset));
  hsize_t chunk[2] = {1, 1};
  const int rank = H5Pget_chunk(dcpl.get(), 2, chunk);
  if (rank < 1) fail_read(file, object, "is not chunked");
  for (hsize_t row = 0; row < n_rows; row += chunk[0]) {
    const hsize_t offset[2] = {row, 0};
    unsigned filter_mask = 0;
    haddr_t address = HADDR_UNDEF;
    hsize_t size = 0;
    if (H5Dget_chunk_info_by_coord(dataset, offset, &filter_mask, &address, &size) < 0 || address == HADDR_UNDEF ||
        address + size > file_size)
      fail_read(file, object,
                with_hdf5_text("committed rows from " + std::to_string(row) + " lie beyond the end of the file (" +
                               std::to_string(file_size) + " bytes): the file is truncated"));
  }
}

void ResultsReader::Impl::validate_runs() {
  runs = RunSet(meta.n_runs);
  for (std::uint64_t first = 0; first < commit.n_rows; first += kCopyBlockRows) {
    const std::uint64_t n = std::min(kCopyBlockRows, commit.n_rows - first);
    const auto block = run_rows(first, n);
    for (std::uint64_t r = 0; r < n; ++r) {
      if (block[r] >= meta.n_runs)
        fail_read(file, "/runs/run_index",
                  "row " + std::to_string(first + r) + ": run " + std::to_string(block[r]) +
                      " is not below n_runs = " + std::to_string(meta.n_runs));
      if (!runs.insert(block[r]))
        fail_read(file, "/runs/run_index",
                  "row " + std::to_string(first + r) + ": run " + std::to_string(block[r]) +
                      " appears twice: the file is corrupt");
    }
  }
}

void ResultsReader::Impl::read_trajectory_index() {
  if (!traj_samples.valid()) return;
  Id group(checked(H5Gopen2(fid.get(), kTrajGroup, H5P_DEFAULT), loc("/trajectories"), "cannot open group"));
  Id index = open_dataset(group.get(), "index", loc("/trajectories"));
  const auto dims = extent_of(index.get(), loc("/trajectories/index"));
  if (dims.size() != 2 || dims[1] != kTrajIndexWidth || dims[0] < commit.n_trajectories)
    fail_read(file, "/trajectories/index", "must be uint64 [n >= " + std::to_string(commit.n_trajectories) + ", 3]");
  if (!clean) check_within_file(index.get(), commit.n_trajectories, "/trajectories/index");
  std::vector<std::uint64_t> raw(commit.n_trajectories * kTrajIndexWidth);
  read_rows(index.get(), H5T_NATIVE_UINT64, 0, commit.n_trajectories, kTrajIndexWidth, raw.data(),
            loc("/trajectories/index"));
  RunSet seen(meta.n_runs);
  for (std::uint64_t t = 0; t < commit.n_trajectories; ++t) {
    const TrajectoryEntry e{raw[3 * t], raw[3 * t + 1], raw[3 * t + 2]};
    const std::string row = "row " + std::to_string(t) + ": ";
    if (e.run >= meta.n_runs)
      fail_read(file, "/trajectories/index", row + "run " + std::to_string(e.run) + " >= n_runs");
    if (e.first_sample > commit.n_samples || e.n_samples > commit.n_samples - e.first_sample)
      fail_read(file, "/trajectories/index",
                row + "samples pass the " + std::to_string(commit.n_samples) + " committed");
    if (!seen.insert(e.run))
      fail_read(file, "/trajectories/index", row + "run " + std::to_string(e.run) + " appears twice");
    // A trajectory committed before its run's record: the run is not complete, so hide it.
    if (runs.contains(e.run)) trajectories.push_back(e);
  }
  std::sort(trajectories.begin(), trajectories.end());
}

ResultsReader::ResultsReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ResultsReader::ResultsReader(ResultsReader&&) noexcept = default;
ResultsReader& ResultsReader::operator=(ResultsReader&&) noexcept = default;
ResultsReader::~ResultsReader() = default;

ResultsReader ResultsReader::open(const fs::path& path) {
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->file = path.string();
  impl->open_file();
  impl->read_metadata();
  impl->read_schema();
  impl->read_commit();
  impl->validate_runs();
  impl->read_trajectory_index();
  return ResultsReader(std::move(impl));
}

const fs::path& ResultsReader::path() const { return impl_->path; }
std::array<std::int64_t, 2> ResultsReader::format_version() const { return impl_->version; }
const ResultsMetadata& ResultsReader::metadata() const { return impl_->meta; }
const ResultsSchema& ResultsReader::schema() const { return impl_->schema; }
const std::vector<std::string>& ResultsReader::history() const { return impl_->history; }
bool ResultsReader::is_complete() const { return impl_->commit.complete; }
bool ResultsReader::was_closed_cleanly() const { return impl_->clean; }
std::uint64_t ResultsReader::n_rows() const { return impl_->commit.n_rows; }

bool ResultsReader::has_column(std::string_view name) const {
  return std::any_of(impl_->schema.columns.begin(), impl_->schema.columns.end(),
                     [&](const ResultColumn& c) { return c.name == name; });
}

const ResultColumn& ResultsReader::column(std::string_view name) const {
  return impl_->schema.columns[impl_->column_number(name)];
}

std::vector<std::uint64_t> ResultsReader::run_order() const {
  const auto runs = run_index();
  std::vector<std::uint64_t> order(runs.size());
  std::iota(order.begin(), order.end(), std::uint64_t{0});
  std::sort(order.begin(), order.end(), [&](std::uint64_t a, std::uint64_t b) { return runs[a] < runs[b]; });
  return order;
}

namespace {
template <typename T>
std::vector<T> ordered(std::vector<T> values, RowOrder order, const ResultsReader& reader) {
  if (order == RowOrder::file) return values;
  const auto perm = reader.run_order();
  std::vector<T> out;
  out.reserve(values.size());
  for (const auto row : perm) out.push_back(std::move(values[row]));
  return out;
}
}  // namespace

std::vector<std::uint64_t> ResultsReader::run_index(RowOrder order) const {
  auto runs = impl_->run_rows(0, impl_->commit.n_rows);
  if (order == RowOrder::by_run) std::sort(runs.begin(), runs.end());
  return runs;
}

std::vector<double> ResultsReader::float64(std::string_view name, RowOrder order) const {
  return ordered(float64_rows(name, 0, impl_->commit.n_rows), order, *this);
}
std::vector<std::int64_t> ResultsReader::int64(std::string_view name, RowOrder order) const {
  return ordered(int64_rows(name, 0, impl_->commit.n_rows), order, *this);
}
std::vector<std::uint8_t> ResultsReader::category(std::string_view name, RowOrder order) const {
  return ordered(category_rows(name, 0, impl_->commit.n_rows), order, *this);
}
std::vector<std::string> ResultsReader::text(std::string_view name, RowOrder order) const {
  return ordered(text_rows(name, 0, impl_->commit.n_rows), order, *this);
}

std::vector<std::uint64_t> ResultsReader::run_index_rows(std::uint64_t first, std::uint64_t n) const {
  impl_->check_range(first, n);
  return impl_->run_rows(first, n);
}
std::vector<double> ResultsReader::float64_rows(std::string_view name, std::uint64_t first, std::uint64_t n) const {
  const std::size_t i = impl_->typed_column(name, ColumnType::float64);
  impl_->check_range(first, n);
  std::vector<double> out(n);
  impl_->read_column_rows(i, first, n, out.data());
  return out;
}
std::vector<std::int64_t> ResultsReader::int64_rows(std::string_view name, std::uint64_t first, std::uint64_t n) const {
  const std::size_t i = impl_->typed_column(name, ColumnType::int64);
  impl_->check_range(first, n);
  std::vector<std::int64_t> out(n);
  impl_->read_column_rows(i, first, n, out.data());
  return out;
}
std::vector<std::uint8_t> ResultsReader::category_rows(std::string_view name, std::uint64_t first,
                                                       std::uint64_t n) const {
  const std::size_t i = impl_->typed_column(name, ColumnType::category);
  impl_->check_range(first, n);
  return impl_->category_rows(i, first, n);
}
std::vector<std::string> ResultsReader::text_rows(std::string_view name, std::uint64_t first, std::uint64_t n) const {
  const std::size_t i = impl_->typed_column(name, ColumnType::text);
  impl_->check_range(first, n);
  return impl_->text_rows(i, first, n);
}

std::vector<std::uint64_t> ResultsReader::trajectory_runs() const {
  std::vector<std::uint64_t> out;
  out.reserve(impl_->trajectories.size());
  for (const auto& e : impl_->trajectories) out.push_back(e.run);
  return out;
}

bool ResultsReader::has_trajectory(std::uint64_t i_run) const {
  return std::binary_search(impl_->trajectories.begin(), impl_->trajectories.end(), TrajectoryEntry{i_run, 0, 0});
}

RunTrajectory ResultsReader::trajectory(std::uint64_t i_run) const {
  const auto it =
      std::lower_bound(impl_->trajectories.begin(), impl_->trajectories.end(), TrajectoryEntry{i_run, 0, 0});
  if (it == impl_->trajectories.end() || it->run != i_run)
    fail_read(impl_->file, "/trajectories", "no trajectory for run " + std::to_string(i_run));
  RunTrajectory out;
  out.run_index = i_run;
  out.n_samples = it->n_samples;
  out.n_columns = impl_->schema.trajectory_columns.size();
  out.row_major.resize(out.n_samples * out.n_columns);
  read_rows(impl_->traj_samples.get(), H5T_NATIVE_DOUBLE, it->first_sample, it->n_samples, out.n_columns,
            out.row_major.data(), impl_->loc("/trajectories/samples"));
  return out;
}

// =============================================================================================
// Writer.

struct ResultsWriter::Impl {
  fs::path path;
  ResultsSchema schema;
  ResultsMetadata meta;
  ResultsWriterOptions options;
  FileLock lock;
  OpenLayout layout;
  CommitRecord commit;               // last committed
  std::uint64_t n_traj_written = 0;  // trajectories written (committed + pending)
  std::uint64_t n_samples_written = 0;
  RunSet completed;
  RunSet with_trajectory;
  bool failed = false;
  bool finished = false;
  std::vector<char> bytes;  // reused conversion buffer

  void check_usable() const {
    TOUCHDOWN_CHECK(!finished, "the results writer is finished", path.string());
    if (failed)
      throw WorkError(path.string() +
                      ": an earlier write failed; the writer refuses further writes (resume the "
                      "campaign to continue from the last commit)");
  }

  // The commit protocol: flush (and sync) everything written, then write the commit record
  // into the older slot, flush (and sync) again. `report` tells the test observer.
  void commit_with(const CommitRecord& next, bool report) {
    layout.flush(options.sync_to_disk);
    if (report) observe(AppendPhase::data_flushed);
    write_commit(layout.commit.get(), next, layout.loc("/commit"));
    if (report) observe(AppendPhase::commit_written);
    layout.flush(options.sync_to_disk);
    commit = next;
  }
};

ResultsWriter::ResultsWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ResultsWriter::ResultsWriter(ResultsWriter&&) noexcept = default;
ResultsWriter& ResultsWriter::operator=(ResultsWriter&&) noexcept = default;

ResultsWriter::~ResultsWriter() {
  if (!impl_) return;
  try {
    impl_->layout.close();
  } catch (const std::exception&) {
    // Closing without finishing: committed data is safe either way; nothing to report here.
  }
}

namespace {

// Builds a fresh results file at temporary_path_for(target): `fill(layout)` writes its content;
// then it is closed, synced, locked, renamed over `target` and re-opened for SWMR writing.
struct Installed {
  FileLock lock;
  OpenLayout layout;
};

template <typename Fill>
Installed install_new_file(const fs::path& target, const ResultsSchema& schema, const ResultsMetadata& meta,
                           const std::vector<std::string>& history, bool sync, Fill&& fill) {
  const fs::path tmp = temporary_path_for(target);
  Installed out;
  try {
    OpenLayout layout = create_layout(tmp, schema, meta, history);
    fill(layout);
    layout.close();
    if (sync) fsync_path(tmp, false);
    out.lock = FileLock::acquire(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  replace_file(tmp, target, sync);
  out.layout = open_layout_swmr(target, schema);
  return out;
}

}  // namespace

namespace {

// Whether `path` may be replaced by a new results file: an empty file, or an HDF5 file whose
// filetype says it is a results file (even an interrupted or damaged one).
bool replaceable(const fs::path& path, std::string& why_not) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    why_not = "it is not a regular file";
    return false;
  }
  if (fs::file_size(path, ec) == 0) return true;
  h5::silence_hdf5_errors();
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    why_not = "it is not an HDF5 file";
    return false;
  }
  Id fid(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!fid.valid()) {
    Id fapl = file_access(false);
    fid = Id(H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, fapl.get()));
  }
  std::string filetype;
  if (fid.valid() && H5Aexists(fid.get(), "filetype") > 0) {
    try {
      const h5::Group root(Id(H5Gopen2(fid.get(), "/", H5P_DEFAULT)), h5::Where{path.string(), "/", true});
      filetype = root.string_attribute("filetype");
    } catch (const InputError&) {
    }
  }
  H5Eclear2(H5E_DEFAULT);
  if (filetype == kResultsFiletype) return true;
  why_not = filetype.empty() ? "it is not a touchdown results file" : "it is a '" + filetype + "' file";
  return false;
}

}  // namespace

ResultsWriter ResultsWriter::create(const fs::path& path, ResultsSchema schema, ResultsMetadata meta,
                                    ResultsWriterOptions options) {
  check_schema(schema);
  check_metadata(meta);
  if (meta.created_utc.empty()) meta.created_utc = utc_timestamp_now();
  FileLock old;
  std::error_code ec;
  if (fs::exists(path, ec)) {
    std::string why_not;
    if (!replaceable(path, why_not))
      throw InputError(path.string() + ": refusing to replace it with a results file: " + why_not +
                       " (choose another output path or delete it first)");
    // A live writer on the existing file must not be replaced under it.
    old = FileLock::acquire(path);
  }

  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->options = options;
  impl->completed = RunSet(meta.n_runs);
  impl->with_trajectory = RunSet(meta.n_runs);
  Installed installed =
      install_new_file(path, schema, meta, {"created " + meta.created_utc}, options.sync_to_disk, [](OpenLayout&) {});
  impl->lock = std::move(installed.lock);
  impl->layout = std::move(installed.layout);
  impl->commit = CommitRecord{1, 0, 0, 0, false};
  impl->schema = std::move(schema);
  impl->meta = std::move(meta);
  return ResultsWriter(std::move(impl));
}

struct ResultsFileAccess {
  static const ResultsReader::Impl& reader(const ResultsReader& r) { return *r.impl_; }
  static void close_reader(ResultsReader& r) { r.impl_.reset(); }
};

namespace {

// Copies raw rows [first, first + n) of a 1-D column dataset between files, through `buffer`.
void copy_column_rows(hid_t from, const Loc& from_loc, hid_t to, const Loc& to_loc, hid_t mem_type,
                      std::size_t elem_bytes, std::uint64_t first, std::uint64_t n, std::uint64_t to_first,
                      std::vector<char>& buffer) {
  buffer.resize(n * elem_bytes);
  read_rows(from, mem_type, first, n, 0, buffer.data(), from_loc);
  write_rows(to, mem_type, to_first, n, 0, buffer.data(), to_loc);
}

}  // namespace

ResultsWriter ResultsWriter::resume(const fs::path& path, const ResultsSchema& schema, const ResultsMetadata& meta,
                                    ResultsWriterOptions options) {
  check_schema(schema);
  check_metadata(meta);
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw InputError(path.string() + ": no such file to resume (start the campaign without resuming to create it)");
  FileLock old = FileLock::acquire(path);
  ResultsReader source = ResultsReader::open(path);
  const auto& src = ResultsFileAccess::reader(source);
  {
    IssueList issues(path.string() + ": cannot resume: not the same campaign");
    for (auto& d : identity_differences(src.meta, "the file", meta, "this run", true)) issues.add(std::move(d));
    for (auto& d : schema_differences(src.schema, "the file", schema, "this run")) issues.add(std::move(d));
    issues.throw_if_any();
  }

  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->options = options;
  impl->schema = src.schema;
  impl->meta = src.meta;
  impl->completed = src.runs;
  impl->with_trajectory = RunSet(src.meta.n_runs);
  for (const auto& e : src.trajectories) impl->with_trajectory.insert(e.run);
  if (src.commit.complete) {
    // Nothing to do; keep the file as it is.
    impl->finished = true;
    impl->commit = src.commit;
    return ResultsWriter(std::move(impl));
  }

  std::vector<std::string> history = src.history;
  history.push_back("resumed " + utc_timestamp_now() + " with " + std::to_string(src.commit.n_rows) + " of " +
                    std::to_string(src.meta.n_runs) + " runs committed" +
                    (src.clean ? "" : " (the previous writer did not close the file)"));
  std::uint64_t n_traj = 0;
  std::uint64_t n_samples = 0;
  const std::uint64_t n_rows = src.commit.n_rows;
  // impl->schema and impl->meta, not src's: the fill closes the source reader.
  Installed installed =
      install_new_file(path, impl->schema, impl->meta, history, options.sync_to_disk, [&](OpenLayout& dst) {
        std::vector<char> buffer;
        for (std::uint64_t first = 0; first < n_rows; first += kCopyBlockRows) {
          const std::uint64_t n = std::min(kCopyBlockRows, n_rows - first);
          Id u64(H5Tcopy(H5T_NATIVE_UINT64));
          copy_column_rows(src.run_index.get(), src.loc("/runs/run_index"), dst.run_index.get(),
                           dst.loc("/runs/run_index"), u64.get(), 8, first, n, first, buffer);
          for (std::size_t i = 0; i < src.schema.columns.size(); ++i)
            copy_column_rows(src.columns[i].get(), src.column_loc(i), dst.columns[i].get(),
                             dst.column_loc(i, src.schema), dst.memory_types[i].get(),
                             element_bytes(src.schema.columns[i]), first, n, first, buffer);
        }
        // Trajectories of committed runs, in the order they were written.
        std::vector<TrajectoryEntry> in_file_order = src.trajectories;
        std::sort(in_file_order.begin(), in_file_order.end(),
                  [](const TrajectoryEntry& a, const TrajectoryEntry& b) { return a.first_sample < b.first_sample; });
        const std::size_t width = src.schema.trajectory_columns.size();
        std::vector<double> samples;
        for (const auto& e : in_file_order) {
          samples.resize(e.n_samples * width);
          read_rows(src.traj_samples.get(), H5T_NATIVE_DOUBLE, e.first_sample, e.n_samples, width, samples.data(),
                    src.loc("/trajectories/samples"));
          write_rows(dst.traj_samples.get(), H5T_NATIVE_DOUBLE, n_samples, e.n_samples, width, samples.data(),
                     dst.loc("/trajectories/samples"));
          const std::uint64_t entry[3] = {e.run, n_samples, e.n_samples};
          write_rows(dst.traj_index.get(), H5T_NATIVE_UINT64, n_traj, 1, kTrajIndexWidth, entry,
                     dst.loc("/trajectories/index"));
          n_samples += e.n_samples;
          ++n_traj;
        }
        write_commit(dst.commit.get(), CommitRecord{2, n_rows, n_traj, n_samples, false}, dst.loc("/commit"));
        ResultsFileAccess::close_reader(source);  // before the rename replaces its file
      });
  impl->lock = std::move(installed.lock);
  impl->layout = std::move(installed.layout);
  impl->commit = CommitRecord{2, n_rows, n_traj, n_samples, false};
  impl->n_traj_written = n_traj;
  impl->n_samples_written = n_samples;
  return ResultsWriter(std::move(impl));
}

const fs::path& ResultsWriter::path() const { return impl_->path; }
const ResultsSchema& ResultsWriter::schema() const { return impl_->schema; }
const ResultsMetadata& ResultsWriter::metadata() const { return impl_->meta; }
const RunSet& ResultsWriter::completed() const { return impl_->completed; }
const RunSet& ResultsWriter::with_trajectory() const { return impl_->with_trajectory; }
std::uint64_t ResultsWriter::n_rows() const { return impl_->commit.n_rows; }
bool ResultsWriter::finished() const { return impl_->finished; }

void ResultsWriter::append(const ResultsChunk& chunk) {
  TOUCHDOWN_CHECK(chunk.columns() == impl_->schema.columns, "chunk built for another schema");
  const auto values = chunk.values();
  append(chunk.run_index(), values);
}

void ResultsWriter::append(std::span<const std::uint64_t> run_index, std::span<const ColumnValues> columns) {
  Impl& w = *impl_;
  w.check_usable();
  const auto& schema = w.schema.columns;
  const std::size_t n = run_index.size();
  TOUCHDOWN_CHECK(columns.size() == schema.size(), "one ColumnValues per column", columns.size(), schema.size());
  {
    RunSet in_chunk(w.meta.n_runs);
    for (const auto i_run : run_index) {
      TOUCHDOWN_CHECK(i_run < w.meta.n_runs, "run index must be below n_runs", i_run, w.meta.n_runs);
      TOUCHDOWN_CHECK(!w.completed.contains(i_run), "run already has a record", i_run);
      TOUCHDOWN_CHECK(in_chunk.insert(i_run), "run twice in one chunk", i_run);
    }
  }
  for (std::size_t c = 0; c < schema.size(); ++c) {
    const ColumnValues& v = columns[c];
    std::size_t size = 0;
    bool type_ok = false;
    switch (schema[c].type) {
      case ColumnType::float64:
        type_ok = std::holds_alternative<std::span<const double>>(v);
        if (type_ok) size = std::get<std::span<const double>>(v).size();
        break;
      case ColumnType::int64:
        type_ok = std::holds_alternative<std::span<const std::int64_t>>(v);
        if (type_ok) size = std::get<std::span<const std::int64_t>>(v).size();
        break;
      case ColumnType::category:
        type_ok = std::holds_alternative<std::span<const std::uint8_t>>(v);
        if (type_ok) {
          const auto codes = std::get<std::span<const std::uint8_t>>(v);
          size = codes.size();
          for (const auto code : codes)
            TOUCHDOWN_CHECK(code < schema[c].categories.size(), "category code out of range", schema[c].name,
                            int{code});
        }
        break;
      case ColumnType::text:
        type_ok = std::holds_alternative<std::span<const std::string>>(v);
        if (type_ok) size = std::get<std::span<const std::string>>(v).size();
        break;
    }
    TOUCHDOWN_CHECK(type_ok, "values of another type than the column", schema[c].name, to_string(schema[c].type));
    TOUCHDOWN_CHECK(size == n, "column length differs from the number of runs", schema[c].name, size, n);
  }
  if (n == 0) return;

  try {
    const std::uint64_t first = w.commit.n_rows;
    OpenLayout& f = w.layout;
    write_rows(f.run_index.get(), H5T_NATIVE_UINT64, first, n, 0, run_index.data(), f.loc("/runs/run_index"));
    for (std::size_t c = 0; c < schema.size(); ++c) {
      const Loc loc = f.column_loc(c, w.schema);
      const hid_t mem = f.memory_types[c].get();
      std::visit(
          [&](const auto& values) {
            using T = typename std::decay_t<decltype(values)>::value_type;
            if constexpr (std::is_same_v<T, std::string>) {
              const std::size_t width = schema[c].text_bytes;
              w.bytes.resize(n * width);
              for (std::size_t r = 0; r < n; ++r) put_text(values[r], width, w.bytes.data() + r * width);
              write_rows(f.columns[c].get(), mem, first, n, 0, w.bytes.data(), loc);
            } else {
              write_rows(f.columns[c].get(), mem, first, n, 0, values.data(), loc);
            }
          },
          columns[c]);
    }
    observe(AppendPhase::data_written);
    CommitRecord next = w.commit;
    next.seq = w.commit.seq + 1;
    next.n_rows = first + n;
    next.n_trajectories = w.n_traj_written;
    next.n_samples = w.n_samples_written;
    w.commit_with(next, true);
  } catch (...) {
    w.failed = true;
    throw;
  }
  for (const auto i_run : run_index) w.completed.insert(i_run);
  observe(AppendPhase::committed);
}

void ResultsWriter::add_trajectory(std::uint64_t i_run, std::span<const double> row_major, std::size_t n_samples) {
  Impl& w = *impl_;
  w.check_usable();
  const std::size_t width = w.schema.trajectory_columns.size();
  TOUCHDOWN_CHECK(width > 0, "the schema has no trajectory columns");
  TOUCHDOWN_CHECK(i_run < w.meta.n_runs, "run index must be below n_runs", i_run, w.meta.n_runs);
  TOUCHDOWN_CHECK(!w.completed.contains(i_run), "add a trajectory before the run's record", i_run);
  TOUCHDOWN_CHECK(!w.with_trajectory.contains(i_run), "run already has a trajectory", i_run);
  TOUCHDOWN_CHECK(row_major.size() == n_samples * width, "samples x columns", row_major.size(), n_samples, width);
  try {
    OpenLayout& f = w.layout;
    write_rows(f.traj_samples.get(), H5T_NATIVE_DOUBLE, w.n_samples_written, n_samples, width, row_major.data(),
               f.loc("/trajectories/samples"));
    const std::uint64_t entry[3] = {i_run, w.n_samples_written, n_samples};
    write_rows(f.traj_index.get(), H5T_NATIVE_UINT64, w.n_traj_written, 1, kTrajIndexWidth, entry,
               f.loc("/trajectories/index"));
  } catch (...) {
    w.failed = true;
    throw;
  }
  w.n_samples_written += n_samples;
  ++w.n_traj_written;
  w.with_trajectory.insert(i_run);
}

void ResultsWriter::add_trajectory(std::uint64_t i_run, const core::TrajectoryRecorder& recorder) {
  const auto& want = impl_->schema.trajectory_columns;
  const auto& have = recorder.columns();
  TOUCHDOWN_CHECK(have.size() == want.size(), "recorder columns", have.size(), want.size());
  for (std::size_t c = 0; c < want.size(); ++c)
    TOUCHDOWN_CHECK(have[c].name == want[c].name && have[c].units == want[c].units, "recorder column", c, have[c].name);
  const std::size_t n = recorder.rows();
  std::vector<double> row_major(n * want.size());
  for (std::size_t c = 0; c < want.size(); ++c) {
    const auto& col = recorder.column(c);
    for (std::size_t r = 0; r < n; ++r) row_major[r * want.size() + c] = col[r];
  }
  add_trajectory(i_run, row_major, n);
}

void ResultsWriter::finish() {
  Impl& w = *impl_;
  if (w.finished) return;
  w.check_usable();
  TOUCHDOWN_CHECK(w.with_trajectory.subset_of(w.completed),
                  "trajectory without a record: add each run's trajectory "
                  "before the append of its record");
  try {
    CommitRecord next = w.commit;
    next.seq = w.commit.seq + 1;
    next.n_trajectories = w.n_traj_written;
    next.n_samples = w.n_samples_written;
    next.complete = true;
    w.commit_with(next, false);
    w.layout.close();
  } catch (...) {
    w.failed = true;
    throw;
  }
  w.lock.release();
  w.finished = true;
}

// =============================================================================================
// Merge.

MergeSummary merge_results(const std::vector<fs::path>& inputs, const fs::path& output) {
  if (inputs.empty()) throw InputError("merge: no input files");
  std::error_code exists_ec;
  if (fs::exists(output, exists_ec)) {
    std::string why_not;
    if (!replaceable(output, why_not))
      throw InputError(output.string() + ": refusing to replace it with the merged results: " + why_not +
                       " (choose another output path or delete it first)");
  }
  std::vector<ResultsReader> readers;
  readers.reserve(inputs.size());
  for (const auto& p : inputs) readers.push_back(ResultsReader::open(p));

  std::error_code ec;
  IssueList issues("merge into " + output.string());
  for (const auto& p : inputs)
    if (fs::exists(output, ec) && fs::equivalent(p, output, ec))
      issues.add(output.string() + ": the output is one of the inputs");
  const auto& first = ResultsFileAccess::reader(readers.front());
  const std::uint64_t n_runs = first.meta.n_runs;
  std::map<std::uint64_t, std::string> shard_files;
  for (std::size_t s = 0; s < readers.size(); ++s) {
    const auto& r = ResultsFileAccess::reader(readers[s]);
    if (s > 0) {
      for (auto& d : identity_differences(first.meta, first.file, r.meta, r.file, false))
        issues.add(r.file + ": not the same campaign as " + first.file + ": " + d);
      for (auto& d : schema_differences(first.schema, first.file, r.schema, r.file))
        issues.add(r.file + ": not the same schema as " + first.file + ": " + d);
    }
    if (!r.commit.complete)
      issues.add(r.file + ": shard " + std::to_string(r.meta.shard_index) + "/" + std::to_string(r.meta.shard_count) +
                 " is not complete (" + std::to_string(r.commit.n_rows) + " runs committed); resume it first");
    const auto [it, inserted] = shard_files.emplace(r.meta.shard_index, r.file);
    if (!inserted) issues.add(r.file + ": shard " + std::to_string(r.meta.shard_index) + " is also " + it->second);
  }
  issues.throw_if_any();  // the run map below needs one campaign

  // Which input holds each run (12 bytes per run: the only per-run memory of the merge).
  constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> source_of(n_runs, kNone);
  std::vector<std::uint64_t> row_of(n_runs, 0);
  std::uint64_t n_duplicates = 0;
  for (std::size_t s = 0; s < readers.size(); ++s) {
    const auto& r = ResultsFileAccess::reader(readers[s]);
    for (std::uint64_t row0 = 0; row0 < r.commit.n_rows; row0 += kCopyBlockRows) {
      const auto block = r.run_rows(row0, std::min(kCopyBlockRows, r.commit.n_rows - row0));
      for (std::size_t k = 0; k < block.size(); ++k) {
        const std::uint64_t run = block[k];
        if (source_of[run] != kNone) {
          if (++n_duplicates <= 10)
            issues.add("run " + std::to_string(run) + " is in both " + inputs[source_of[run]].string() + " and " +
                       r.file);
          continue;
        }
        source_of[run] = static_cast<std::uint32_t>(s);
        row_of[run] = row0 + k;
      }
    }
  }
  if (n_duplicates > 10) issues.add("... " + std::to_string(n_duplicates - 10) + " more runs are in two inputs");
  // An adaptive campaign (--until-ci on MPI ranks) that the rule stopped holds the runs [0, E) with E
  // at the end of a round of ci_check_runs runs: the shards are complete and end there together.
  std::uint64_t n_out = n_runs;
  {
    const auto until = std::find_if(first.meta.settings.begin(), first.meta.settings.end(),
                                    [](const auto& kv) { return kv.first == "until_ci"; });
    const auto check = std::find_if(first.meta.settings.begin(), first.meta.settings.end(),
                                    [](const auto& kv) { return kv.first == "ci_check_runs"; });
    if (until != first.meta.settings.end() && until->second != "none" && check != first.meta.settings.end()) {
      std::uint64_t end = 0;
      for (std::uint64_t run = 0; run < n_runs; ++run)
        if (source_of[run] != kNone) end = run + 1;
      const std::uint64_t round = std::stoull(check->second);
      if (round > 0 && (end % round == 0 || end == n_runs)) n_out = end;
    }
  }
  std::vector<std::uint64_t> missing;
  for (std::uint64_t run = 0; run < n_out; ++run)
    if (source_of[run] == kNone) missing.push_back(run);
  if (!missing.empty()) {
    std::vector<std::string> absent_shards;
    for (std::uint64_t k = 0; k < first.meta.shard_count; ++k)
      if (!shard_files.count(k)) absent_shards.push_back(std::to_string(k));
    issues.add(std::to_string(missing.size()) + " of " + std::to_string(n_runs) +
               " runs are in no input: " + run_ranges(missing) +
               (absent_shards.empty() ? ""
                                      : " (shards not given: " + join(absent_shards) + " of " +
                                            std::to_string(first.meta.shard_count) + ")"));
  }
  issues.throw_if_any();

  ResultsMetadata meta = first.meta;
  meta.shard_index = 0;
  meta.shard_count = 1;
  const std::string now = utc_timestamp_now();
  std::vector<std::string> shard_names;
  for (const auto& p : inputs) shard_names.push_back(p.filename().string());
  std::vector<std::string> history = first.history;
  history.push_back("merged " + now + " from " + std::to_string(inputs.size()) + " shards: " + join(shard_names));

  // Trajectories of every input, in run order.
  struct TrajSource {
    std::uint64_t run;
    std::size_t source;
    TrajectoryEntry entry;
  };
  std::vector<TrajSource> trajectories;
  for (std::size_t s = 0; s < readers.size(); ++s)
    for (const auto& e : ResultsFileAccess::reader(readers[s]).trajectories) trajectories.push_back({e.run, s, e});
  std::sort(trajectories.begin(), trajectories.end(),
            [](const TrajSource& a, const TrajSource& b) { return a.run < b.run; });

  MergeSummary summary{n_out, trajectories.size(), first.meta.shard_count};
  const ResultsSchema& schema = first.schema;
  write_atomically(output, [&](const fs::path& tmp) {
    OpenLayout dst = create_layout(tmp, schema, meta, history);
    std::vector<char> block_bytes;
    std::vector<char> gathered;
    std::vector<std::vector<hsize_t>> rows(readers.size());
    std::vector<std::vector<std::size_t>> slots(readers.size());
    std::vector<std::uint64_t> run_block;
    for (std::uint64_t first_run = 0; first_run < n_out; first_run += kCopyBlockRows) {
      const std::uint64_t n = std::min(kCopyBlockRows, n_out - first_run);
      for (auto& r : rows) r.clear();
      for (auto& s : slots) s.clear();
      run_block.resize(n);
      for (std::uint64_t k = 0; k < n; ++k) {
        const std::uint64_t run = first_run + k;
        run_block[k] = run;
        rows[source_of[run]].push_back(row_of[run]);
        slots[source_of[run]].push_back(k);
      }
      write_rows(dst.run_index.get(), H5T_NATIVE_UINT64, first_run, n, 0, run_block.data(), dst.loc("/runs/run_index"));
      for (std::size_t c = 0; c < schema.columns.size(); ++c) {
        const std::size_t bytes = element_bytes(schema.columns[c]);
        block_bytes.resize(n * bytes);
        for (std::size_t s = 0; s < readers.size(); ++s) {
          if (rows[s].empty()) continue;
          const auto& r = ResultsFileAccess::reader(readers[s]);
          gathered.resize(rows[s].size() * bytes);
          read_points(r.columns[c].get(), dst.memory_types[c].get(), rows[s], gathered.data(), r.column_loc(c));
          for (std::size_t k = 0; k < rows[s].size(); ++k)
            std::memcpy(block_bytes.data() + slots[s][k] * bytes, gathered.data() + k * bytes, bytes);
        }
        write_rows(dst.columns[c].get(), dst.memory_types[c].get(), first_run, n, 0, block_bytes.data(),
                   dst.column_loc(c, schema));
      }
    }
    const std::size_t width = schema.trajectory_columns.size();
    std::uint64_t n_samples = 0;
    std::vector<double> samples;
    for (std::size_t t = 0; t < trajectories.size(); ++t) {
      const auto& ts = trajectories[t];
      const auto& r = ResultsFileAccess::reader(readers[ts.source]);
      samples.resize(ts.entry.n_samples * width);
      read_rows(r.traj_samples.get(), H5T_NATIVE_DOUBLE, ts.entry.first_sample, ts.entry.n_samples, width,
                samples.data(), r.loc("/trajectories/samples"));
      write_rows(dst.traj_samples.get(), H5T_NATIVE_DOUBLE, n_samples, ts.entry.n_samples, width, samples.data(),
                 dst.loc("/trajectories/samples"));
      const std::uint64_t entry[3] = {ts.run, n_samples, ts.entry.n_samples};
      write_rows(dst.traj_index.get(), H5T_NATIVE_UINT64, t, 1, kTrajIndexWidth, entry, dst.loc("/trajectories/index"));
      n_samples += ts.entry.n_samples;
    }
    write_commit(dst.commit.get(), CommitRecord{2, n_out, trajectories.size(), n_samples, true}, dst.loc("/commit"));
    dst.close();
    fsync_path(tmp, false);
  });
  fsync_path(parent_or_dot(output), true);
  return summary;
}

}  // namespace touchdown::campaigns
