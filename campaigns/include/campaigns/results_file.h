#pragma once
/// The campaign results file (HDF5; the contract is docs/results_format.md): a per-run table whose
/// columns the campaign runner chooses, optional decimated trajectories, and the campaign's
/// metadata (input files verbatim, aero DB SHA-256, software version, seed, shard).
///
/// Streaming and crash safety. ResultsWriter appends chunks of finished runs to extendible,
/// chunked datasets in HDF5 SWMR-write mode (single writer / multiple readers, file format v110),
/// so the file on disk is a consistent HDF5 file at every instant, even right after `kill -9`.
/// On top of that every append ends with a commit: all data is flushed (and fsync'ed), then a
/// checksummed commit record (two alternating slots) stores the row and trajectory counts, and is
/// flushed again. Readers use only committed rows, so rows of a chunk that was being written when
/// the process died are invisible. resume() copies the committed part into a fresh file (written
/// beside the target, then renamed over it) and continues from there. The writer keeps no per-run
/// data in memory except two bitmaps (1 bit per planned run); HDF5's caches are bounded per dataset.
///
/// Row order on disk is the order of append() calls (completion order); every record carries its
/// run index, and ResultsReader gives run-ordered views (RowOrder::by_run), which are identical for
/// any chunking, append order, thread count, shard split or interruption. merge_results() writes
/// shards of one campaign into one file sorted by run index.
///
/// Errors: reading a file (ResultsReader, resume, merge inputs) is user input: InputError naming
/// the file, the object and what was expected (exit 2). Failing to write is WorkError (exit 1).
/// Misuse of the API by the runner (wrong column count, duplicate run index) is a programmer
/// error: std::logic_error via TOUCHDOWN_CHECK.
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "common/error.h"
#include "common/version.h"
#include "core/trajectory_output.h"

namespace touchdown::campaigns {

struct ResultsFileAccess;  // internal (results_file.cpp)

/// Root attribute `filetype` of a results file.
inline constexpr const char* kResultsFiletype = "touchdown_results";
/// Root attribute `format_version` = [major, minor]. Readers refuse another major version and
/// accept any minor version of their major (minor versions only add objects or attributes).
inline constexpr std::int64_t kResultsFormatMajor = 1;
inline constexpr std::int64_t kResultsFormatMinor = 1;

/// Storage type of a per-run column.
enum class ColumnType {
  float64,   ///< IEEE double; NaN means "no value" (e.g. no touchdown)
  int64,     ///< signed 64-bit integer (counts, codes)
  category,  ///< uint8 code with names: an HDF5 enum type (outcome class, phase)
  text,      ///< fixed-width UTF-8 text, NUL-padded (failure message)
};

/// "float64", "int64", "category" or "text".
const char* to_string(ColumnType type);

/// One per-run column. Names are identifiers with their unit suffix (STYLE.md section 3), made of
/// [A-Za-z0-9_] plus "[i]" element suffixes ("engine_thrust_scale[3]"); "run_index" is implicit.
struct ResultColumn {
  std::string name;
  std::string unit;         ///< units attribute: "m", "m/s", "rad", "1" (dimensionless); "" for category/text
  std::string frame;        ///< frame letters of a vector component ("T" target frame), "" if none
  std::string description;  ///< one line
  ColumnType type = ColumnType::float64;
  std::vector<std::string> categories;  ///< category: names of codes 0 .. size-1 (1 to 255 names)
  std::size_t text_bytes = 0;           ///< text: width in bytes, 1 to 4096 (longer text is cut)

  bool operator==(const ResultColumn&) const = default;
};

/// Convenience constructors for the four column kinds.
ResultColumn float64_column(std::string name, std::string unit, std::string description, std::string frame = "");
ResultColumn int64_column(std::string name, std::string unit, std::string description);
ResultColumn category_column(std::string name, std::vector<std::string> categories, std::string description);
ResultColumn text_column(std::string name, std::size_t text_bytes, std::string description);

/// What a results file holds: the per-run columns (in order) and, optionally, the columns of the
/// decimated trajectories (all float64, e.g. core::TrajectoryRecorder::standard_columns()).
/// Trajectory columns must be declared up front because SWMR mode cannot create datasets later.
struct ResultsSchema {
  std::vector<ResultColumn> columns;
  std::vector<core::ColumnSpec> trajectory_columns;  ///< empty: the file has no trajectories
};

/// Campaign metadata. The identity fields define the campaign: resume() refuses a file whose
/// identity (or schema, or shard) differs from the caller's, and merge_results() refuses shards
/// whose identity differs (the shard index may differ there, of course).
struct ResultsMetadata {
  // --- identity ---
  std::string campaign_toml;                        ///< the campaign file verbatim (root attribute `config`)
  std::string mission_toml;                         ///< the mission file verbatim
  std::string vehicle_toml;                         ///< the vehicle file verbatim
  std::string aero_db_sha256;                       ///< SHA-256 (hex) of the aero database flown
  std::string software_version = kSoftwareVersion;  ///< touchdown version
  std::string git_sha = kGitSha;                    ///< source revision
  std::uint64_t master_seed = 0;                    ///< 0 ... 2^63 - 1
  /// Planned runs of the whole campaign (every shard), >= 1. Run indices are < n_runs. With an
  /// adaptive stopping rule this is the cap; finish() may then be called with fewer runs.
  std::uint64_t n_runs = 0;
  std::uint64_t shard_count = 1;             ///< N of "--shard K/N"; 1 = not sharded
  std::vector<std::string> outcome_classes;  ///< names of the outcome classes, in code order
  /// Further settings that change the records (effective CLI overrides such as trajectories or
  /// decimate_hz), compared like the fields above. Keys are identifiers, unique.
  std::vector<std::pair<std::string, std::string>> settings;
  // --- per file, not identity ---
  std::uint64_t shard_index = 0;  ///< K of "--shard K/N", 0 <= K < N (resume compares it)
  std::string created_utc;        ///< ISO 8601; create() fills it when empty, resume() keeps the file's
  /// Free notes (host, command line, campaign file path); resume() and merge keep the file's.
  std::vector<std::pair<std::string, std::string>> notes;
};

/// A set of run indices in [0, n_runs) as a bitmap (at most n_runs / 8 bytes, growing with the
/// largest run inserted).
class RunSet {
 public:
  RunSet() = default;
  explicit RunSet(std::uint64_t n_runs);
  std::uint64_t capacity() const { return n_runs_; }  ///< the n_runs it was made for
  std::uint64_t count() const { return count_; }      ///< number of runs in the set
  bool contains(std::uint64_t i_run) const;           ///< false for i_run >= capacity()
  /// Adds `i_run` (< capacity(), TOUCHDOWN_CHECK); returns false if it was already there.
  bool insert(std::uint64_t i_run);
  /// Runs of [0, capacity()) not in the set, ascending (O(missing) memory).
  std::vector<std::uint64_t> missing() const;
  /// Whether every run of this set is in `other`.
  bool subset_of(const RunSet& other) const;

 private:
  std::uint64_t n_runs_ = 0;
  std::uint64_t count_ = 0;
  std::vector<std::uint64_t> words_;
};

/// Values of one column for the rows of a chunk: the span type matches the column type
/// (float64: double, int64: int64_t, category: uint8_t codes, text: std::string).
using ColumnValues = std::variant<std::span<const double>, std::span<const std::int64_t>, std::span<const std::uint8_t>,
                                  std::span<const std::string>>;

/// A reusable column-major buffer for one chunk of runs, shaped by a schema: the runner fills
/// run_index() and the columns (SoA, one array per column) and passes it to ResultsWriter::append.
/// resize() sets new float64 cells to NaN, int64 and category cells to 0, text cells to "".
class ResultsChunk {
 public:
  explicit ResultsChunk(std::vector<ResultColumn> columns, std::size_t capacity = 0);
  const std::vector<ResultColumn>& columns() const { return columns_; }
  std::size_t size() const { return run_index_.size(); }
  void resize(std::size_t n_rows);
  void clear() { resize(0); }
  /// Index of the column called `name` (TOUCHDOWN_CHECK that it exists).
  std::size_t column_index(std::string_view name) const;

  std::span<std::uint64_t> run_index() { return run_index_; }
  std::span<const std::uint64_t> run_index() const { return run_index_; }
  /// The column's values; TOUCHDOWN_CHECK that the column has that type.
  std::span<double> float64(std::size_t i_column);
  std::span<std::int64_t> int64(std::size_t i_column);
  std::span<std::uint8_t> category(std::size_t i_column);
  std::span<std::string> text(std::size_t i_column);
  /// Views of every column in schema order, for ResultsWriter::append.
  std::vector<ColumnValues> values() const;

 private:
  std::vector<ResultColumn> columns_;
  std::vector<std::uint64_t> run_index_;
  std::vector<std::vector<double>> f64_;
  std::vector<std::vector<std::int64_t>> i64_;
  std::vector<std::vector<std::uint8_t>> u8_;
  std::vector<std::vector<std::string>> text_;
  std::vector<std::size_t> slot_;  // per column: index into the vector of its type
};

/// Writer options.
struct ResultsWriterOptions {
  /// fsync(2) the file at each commit, so committed chunks also survive a power loss or kernel
  /// crash (kill -9 safety needs no fsync: the kernel keeps what was written).
  bool sync_to_disk = true;
};

/// Phases of ResultsWriter::append, reported to the test observer (set_append_observer_for_testing).
enum class AppendPhase {
  data_written,    ///< rows written to HDF5 (in HDF5's caches, not yet flushed)
  data_flushed,    ///< rows flushed (and synced) to the file; commit record not yet written
  commit_written,  ///< commit record written, not yet flushed
  committed,       ///< commit record flushed: the chunk is durable
};

/// Streams a campaign's results into one HDF5 file (see the file comment for the guarantees).
/// Only one writer may have a file open: a second create() or resume() on the same file (any
/// process) throws InputError while the first one is alive (an fcntl OFD lock, released by the
/// kernel when the writer dies). Not thread-safe (HDF5 is the serial build): one thread writes.
/// A reader in the writer's own process (or a fork of it) shares HDF5's in-memory view of the
/// open file; other processes see exactly the committed rows.
class ResultsWriter {
 public:
  /// Creates `path` and opens it for SWMR writing. An existing results file there (finished,
  /// interrupted or damaged) or an empty file is replaced atomically: the new, empty results file
  /// is built beside it and renamed over it; any other existing file is refused (InputError), so
  /// a mistyped output path cannot destroy an aero database. Checks the schema and metadata with
  /// TOUCHDOWN_CHECK (they are code: unique valid names, 1..255 categories, text width,
  /// n_runs >= 1, shard_index < shard_count, unique setting keys). Fills created_utc when empty.
  /// Throws WorkError if the file cannot be written, InputError if another writer has it.
  static ResultsWriter create(const std::filesystem::path& path, ResultsSchema schema, ResultsMetadata meta,
                              ResultsWriterOptions options = {});

  /// Re-opens an interrupted file (stopped cleanly, or killed): checks that it is a results file
  /// of the same campaign (identity fields of `meta`, the shard, and `schema` all equal; otherwise
  /// InputError listing every difference), copies its committed records and trajectories into a
  /// fresh file that replaces it atomically, and continues writing there. Trajectories of runs
  /// without a committed record are dropped (their runs are not complete and will be flown
  /// again). completed() then tells which runs are done. A file already finished is not
  /// rewritten: the writer is returned finished. Throws InputError (missing or bad file,
  /// different campaign, file in use) or WorkError (cannot write).
  static ResultsWriter resume(const std::filesystem::path& path, const ResultsSchema& schema,
                              const ResultsMetadata& meta, ResultsWriterOptions options = {});

  ResultsWriter(ResultsWriter&&) noexcept;
  ResultsWriter& operator=(ResultsWriter&&) noexcept;
  /// Closes the file without finishing it: committed runs stay, and resume() continues.
  ~ResultsWriter();

  const std::filesystem::path& path() const;
  const ResultsSchema& schema() const;
  const ResultsMetadata& metadata() const;
  /// Runs whose records are committed (after resume: those found in the file).
  const RunSet& completed() const;
  /// Runs with a trajectory written (committed or pending).
  const RunSet& with_trajectory() const;
  /// Number of committed rows.
  std::uint64_t n_rows() const;
  bool finished() const;

  /// Appends one chunk of finished runs and commits it before returning (durable on return).
  /// `run_index`: any order, each < n_runs, not completed before and unique within the chunk;
  /// `columns`: one ColumnValues per schema column, in schema order, each of run_index.size()
  /// values of the column's type; category codes < number of categories. Text longer than the
  /// column width is cut at a UTF-8 character boundary. Also commits the trajectories added since
  /// the previous append. TOUCHDOWN_CHECK on misuse (also after finish()); WorkError if writing
  /// fails, after which the writer refuses further appends (resume() recovers the file).
  void append(std::span<const std::uint64_t> run_index, std::span<const ColumnValues> columns);
  void append(const ResultsChunk& chunk);

  /// Writes the decimated trajectory of run `i_run`: `n_samples` rows of the schema's
  /// trajectory columns, row-major (row_major.size() == n_samples * columns). Add it *before*
  /// the append() that carries the run's record: it is committed with that append, and a run
  /// that was not committed when the writer died loses its trajectory together with its record.
  /// TOUCHDOWN_CHECK: the schema has trajectory columns, i_run < n_runs, the run is not completed
  /// and has no trajectory yet, the sizes match. WorkError if writing fails.
  void add_trajectory(std::uint64_t i_run, std::span<const double> row_major, std::size_t n_samples);
  /// Same from a recorder whose columns equal the schema's trajectory columns (names and units).
  void add_trajectory(std::uint64_t i_run, const core::TrajectoryRecorder& recorder);

  /// Commits pending trajectories, marks the campaign complete and closes the file (idempotent).
  /// TOUCHDOWN_CHECK that every trajectory belongs to a completed run. WorkError on failure.
  void finish();

 private:
  friend struct ResultsFileAccess;
  struct Impl;
  explicit ResultsWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Row order of columns read back: as stored (completion order) or sorted by run index.
enum class RowOrder { file, by_run };

/// One run's decimated trajectory as read back.
struct RunTrajectory {
  std::uint64_t run_index = 0;
  std::size_t n_samples = 0;
  std::size_t n_columns = 0;
  std::vector<double> row_major;  ///< [n_samples x n_columns]
  double at(std::size_t i_sample, std::size_t i_column) const { return row_major[i_sample * n_columns + i_column]; }
};

/// Reads a results file, also one whose writer is still running or was killed (opened in SWMR
/// read mode then; only committed rows are visible). Memory: metadata, the trajectory index and
/// what the caller asks for.
class ResultsReader {
 public:
  /// Opens and validates `path`. Throws InputError naming the file for: no such file, not an
  /// HDF5 file, truncated or corrupt HDF5 file, HDF5 but not a touchdown results file (wrong or
  /// missing filetype), another major format version (both versions printed), missing or
  /// mistyped attributes or datasets, an invalid commit record, committed rows beyond a dataset's
  /// extent or the file's end, duplicate or out-of-range run indices.
  static ResultsReader open(const std::filesystem::path& path);

  ResultsReader(ResultsReader&&) noexcept;
  ResultsReader& operator=(ResultsReader&&) noexcept;
  ~ResultsReader();

  const std::filesystem::path& path() const;
  std::array<std::int64_t, 2> format_version() const;
  const ResultsMetadata& metadata() const;
  const ResultsSchema& schema() const;
  /// Events in the file's life, oldest first ("created 2026-...Z", "resumed ...Z with 120 runs").
  const std::vector<std::string>& history() const;
  /// True when finish() was called.
  bool is_complete() const;
  /// False when the writer is still running or died (the file was opened in SWMR read mode).
  bool was_closed_cleanly() const;
  std::uint64_t n_rows() const;

  bool has_column(std::string_view name) const;
  /// The column called `name`; InputError naming the file and listing the columns if absent.
  const ResultColumn& column(std::string_view name) const;

  std::vector<std::uint64_t> run_index(RowOrder order = RowOrder::file) const;
  /// Row numbers in run order: row_of[k] is the file row of the k-th smallest run index.
  std::vector<std::uint64_t> run_order() const;
  /// A whole column (InputError if absent or of another type; the message names file and type).
  std::vector<double> float64(std::string_view name, RowOrder order = RowOrder::file) const;
  std::vector<std::int64_t> int64(std::string_view name, RowOrder order = RowOrder::file) const;
  std::vector<std::uint8_t> category(std::string_view name, RowOrder order = RowOrder::file) const;
  std::vector<std::string> text(std::string_view name, RowOrder order = RowOrder::file) const;
  /// Rows [first_row, first_row + n) in file order (bounded-memory streaming); InputError when
  /// the range passes n_rows().
  std::vector<std::uint64_t> run_index_rows(std::uint64_t first_row, std::uint64_t n) const;
  std::vector<double> float64_rows(std::string_view name, std::uint64_t first_row, std::uint64_t n) const;
  std::vector<std::int64_t> int64_rows(std::string_view name, std::uint64_t first_row, std::uint64_t n) const;
  std::vector<std::uint8_t> category_rows(std::string_view name, std::uint64_t first_row, std::uint64_t n) const;
  std::vector<std::string> text_rows(std::string_view name, std::uint64_t first_row, std::uint64_t n) const;

  /// Runs with a committed trajectory, ascending.
  std::vector<std::uint64_t> trajectory_runs() const;
  bool has_trajectory(std::uint64_t i_run) const;
  /// The trajectory of run `i_run` (InputError naming the file if it has none).
  RunTrajectory trajectory(std::uint64_t i_run) const;

 private:
  friend struct ResultsFileAccess;
  struct Impl;
  explicit ResultsReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// What merge_results() wrote.
struct MergeSummary {
  std::uint64_t n_runs = 0;
  std::uint64_t n_trajectories = 0;
  std::uint64_t shard_count = 0;
};

/// Merges the shard files of one campaign into `output`, sorted by run index, as the file a
/// single unsharded run writes: same metadata with shard 0 of 1, the same records and
/// trajectories. `output` is written beside its final path and renamed over it (atomic). Throws
/// InputError, before writing anything, for: an unreadable input (as ResultsReader::open), an
/// input that is not complete (named, with its run count), inputs of different campaigns or
/// schemas (each difference named with both files), shard counts that differ, the same shard
/// twice, a run present in two inputs (the first such runs listed with their files), runs of
/// [0, n_runs) in no input (listed as ranges), output equal to an input or an existing file that
/// is not a results file, no inputs. WorkError if the output cannot be written. Memory: 12 bytes
/// per run plus one block of rows; every input is open at once (one file descriptor each).
MergeSummary merge_results(const std::vector<std::filesystem::path>& inputs, const std::filesystem::path& output);

/// Test hook: `observer` (nullptr to remove) is called at each AppendPhase of every append of
/// this process. The crash-safety tests kill the process from it at exact points of the commit
/// protocol; production code never sets it.
void set_append_observer_for_testing(void (*observer)(AppendPhase phase));

}  // namespace touchdown::campaigns
