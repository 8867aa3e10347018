#pragma once
// Regression checks on stored datasets: each dataset folder holding an `expected.yaml`
// (format gantrycal-expected/1) is calibrated and compared with it — and with its truth.yaml
// when the dataset is simulated.
//
//   format: gantrycal-expected/1
//   exit_code: 0                      # what calibrate must end with
//   error_contains: "..."             # optional, for failing datasets: words of the error
//   set: ["solve.accept_best_effort=true"]   # optional pipeline overrides
//   rotation: [[...], [...], [...]]   # the stored result (exit_code 0)
//   translation: [x, y, z]
//   check_mean_mm: 0.031
//   check_max_mm: 0.052
//   tolerance:                        # how far the result may move from the stored one
//     rotation_deg: 0.002
//     translation_mm: 0.01
//     check_mm: 0.005                 # check mean/max may grow by this much
//   truth:                            # optional: bounds against truth.yaml
//     rotation_deg: 0.01
//     translation_mm: 0.05
//
// A dataset with a C axis (dataset.yaml's c_axis) whose run measured one also stores it: the
// sensor's side and calibration.yaml's c_axis direction, tcp_offset and encoder_scale (both
// mountings), and its tolerances and truth bounds:
//
//   c_axis:                           # or c_axis: {sensor: before_c, tcp_on_axis: true} (nothing measured)
//     sensor: before_c                # or after_c (optional when read: then not compared)
//     direction: [ux, uy, uz]         # the axis in base, unit (within 1e-3; one with z < 0 is
//                                     # read as -direction with -encoder_scale, the same turn)
//     tcp_offset: [x, y, z]           # the TCP from the axis at C = 0, base, mm
//     encoder_scale: 1.0002
//   tolerance:
//     c_axis_deg: 0.002               # the direction's turn from the stored one
//     tcp_offset_mm: 0.01             # the offsets' difference across the run's axis
//     encoder_scale: 0.00001
//   truth:
//     c_axis_deg: 0.2
//     tcp_offset_mm: 0.3
//     encoder_scale: 0.001
#include <gantrycal/pipeline/runner.h>

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace gantrycal::pipeline {

/// expected.yaml's c_axis: the C axis a run measured (calibration.yaml's c_axis).
struct ExpectedCAxis {
  std::string sensor;        ///< "before_c" or "after_c"; empty: not compared
  bool tcp_on_axis = false;  ///< the run found the TCP on the axis: nothing else is stored
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  ///< unit, base
  Eigen::Vector3d tcp_offset_mm = Eigen::Vector3d::Zero();
  double encoder_scale = 1.0;
};

struct Expectation {
  int exit_code = 0;
  std::string error_contains;
  std::vector<std::string> set;
  std::optional<Eigen::Matrix3d> rotation;
  std::optional<Eigen::Vector3d> translation_mm;
  std::optional<double> check_mean_mm;
  std::optional<double> check_max_mm;
  double tolerance_rotation_deg = 0.002;
  double tolerance_translation_mm = 0.01;
  double tolerance_check_mm = 0.005;
  std::optional<double> truth_rotation_deg;
  std::optional<double> truth_translation_mm;
  /// Unset: not stored (no C axis, or an expected.yaml written before gantrycal 0.2.10).
  std::optional<ExpectedCAxis> c_axis;
  double tolerance_c_axis_deg = 0.002;
  double tolerance_tcp_offset_mm = 0.01;
  double tolerance_encoder_scale = 1e-5;
  std::optional<double> truth_c_axis_deg;
  std::optional<double> truth_tcp_offset_mm;
  std::optional<double> truth_encoder_scale;
};

/// An expected.yaml that cannot be read: the message names the file, the line and the key.
class ExpectationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reads an expected.yaml strictly (unknown or repeated keys, wrong types: ExpectationError).
Expectation loadExpectation(const std::filesystem::path& file);
void saveExpectation(const Expectation& expectation, const std::filesystem::path& file);

/// One compared quantity.
struct RegressionRow {
  std::string quantity;  ///< e.g. "translation vs expected (mm)"
  std::string expected;
  std::string actual;
  std::string limit;
  bool ok = true;
};

struct RegressionResult {
  std::filesystem::path dataset;
  bool ok = false;
  bool updated = false;
  std::string error;  ///< the run's error, if it failed
  std::vector<RegressionRow> rows;
  double seconds = 0.0;
};

/// Every folder below `root` (and `root` itself) holding both dataset.yaml and expected.yaml, sorted.
std::vector<std::filesystem::path> findRegressionDatasets(const std::filesystem::path& root);

/// Calibrates `dataset_dir` in memory (nothing is written into it) and compares. With `update`,
/// rewrites expected.yaml from this run (keeping its tolerances) instead of failing.
RegressionResult runRegression(const std::filesystem::path& dataset_dir, bool update, int threads = 2);

/// One share of a long list of datasets, for spreading a batch or regression run over machines
/// (`--shard K/N`: shard K of N, numbered from 1).
struct Shard {
  int index = 1;  ///< K, 1..count
  int count = 1;  ///< N
};

/// Parses "K/N" (whole numbers, 1 <= K <= N <= 100000). On failure returns nullopt and, when
/// `error` is given, says what is wrong and what to write instead.
std::optional<Shard> parseShard(const std::string& text, std::string* error = nullptr);
/// For a CLI11 check: empty when `text` is a shard, else parseShard's message.
std::string checkShardText(const std::string& text);

/// The positions in `keys` of the datasets that belong to `shard`, in the order of `keys`. The
/// keys are sorted (byte order; equal keys by position) and the i-th of them (from 0) belongs
/// to shard K when i % N == K - 1: every dataset is in exactly one shard, shard sizes differ by
/// at most one, and the split does not depend on the order the datasets are listed or found.
std::vector<std::size_t> shardSelection(const std::vector<std::string>& keys, const Shard& shard);

/// The key a dataset is sharded by: its path as given, lexically normalised, without a trailing
/// '/' or a final "dataset.yaml" (so "d", "d/" and "d/dataset.yaml" are one dataset); for regress
/// the path relative to the searched folder.
std::string shardKey(const std::filesystem::path& dataset);

/// Angle of the rotation between two rotation matrices, degrees.
double rotationAngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace gantrycal::pipeline
