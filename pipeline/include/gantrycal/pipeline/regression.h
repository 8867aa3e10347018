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
#include <gantrycal/pipeline/runner.h>

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace gantrycal::pipeline {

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
