// Is the reported 1-sigma honest? The whole pipeline (simulated images -> markers -> solve) on
// independent simulated cells, each error against its own reported sigma (issue 12, part 9).
//
// For every run: the rotation's error angle against Uncertainty::rotation_deg (the RMS angle,
// sqrt of the trace of the theta block), each translation axis' error against its sigma, and
// the squared Mahalanobis distance of the 6-vector (theta, t) under the reported covariance
// (chi-square with 6 degrees of freedom when the covariance is right: mean 6). Over many seeds
// the RMS of error / sigma should be near 1: well above means a sigma too small (a confident
// wrong answer), well below a sigma too large (a user told to re-collect good data).
//
// The CI case asserts it on the demo's cell; "[.coverage]" prints the table of docs/accuracy.md
// (noise levels x move patterns x seeds).
#include "test_support.h"

#include <gantrycal/calib/eye_in_hand/synthetic.h>
#include <gantrycal/pipeline/runner.h>
#include <gantrycal/pipeline/simulator.h>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace gantrycal;
using namespace gantrycal::pipeline;

namespace {

struct Coverage {
  int runs = 0;
  int failed = 0;
  int warned = 0;  // runs whose stated 1 sigma rests on a noise measured from few dof (calib/common/noise.h)
  double rotation_z_sq = 0.0;     // sum of (angle / rotation_deg)^2
  double translation_z_sq = 0.0;  // sum over axes of (error / sigma)^2
  double mahalanobis_sq = 0.0;    // sum of d^2 (chi-square 6 each)
  double rotation_error_sq = 0.0;
  double rotation_sigma = 0.0;
  double translation_error_sq = 0.0;
  double translation_sigma_sq = 0.0;
  std::string first_failure;

  int ok() const { return runs - failed; }
  double rotationRms() const { return std::sqrt(rotation_z_sq / ok()); }
  double translationRms() const { return std::sqrt(translation_z_sq / (3.0 * ok())); }
  double mahalanobisMean() const { return mahalanobis_sq / (6.0 * ok()); }  // 1 when right
  double rotationErrorRmsDeg() const { return std::sqrt(rotation_error_sq / ok()); }
  double rotationSigmaMeanDeg() const { return rotation_sigma / ok(); }
  double translationErrorRmsMm() const { return std::sqrt(translation_error_sq / (3.0 * ok())); }
  double translationSigmaRmsMm() const { return std::sqrt(translation_sigma_sq / (3.0 * ok())); }
};

struct MovePattern {
  const char* name;
  std::vector<Eigen::Vector3d> moves_mm;
};

const std::vector<MovePattern>& patterns() {
  static const std::vector<MovePattern> p = {
      {"2 moves X, Y (the paper's)", {{60, 0, 0}, {0, 60, 0}}},
      {"3 moves X, Y, Z", {{60, 0, 0}, {0, 60, 0}, {0, 0, -60}}},
      {"5 moves X, Y, Z, XY, -X", {{60, 0, 0}, {0, 60, 0}, {0, 0, -60}, {60, 60, 0}, {-60, 0, 0}}},
  };
  return p;
}

/// The demo's cell (docs: samples/demo/README.md) with its noise scaled by `noise`.
SimulatorOptions cell(const MovePattern& pattern, double noise, std::uint64_t seed) {
  SimulatorOptions o = simulatorPreset("demo");
  o.seed = seed;
  o.clutter_count = 0;
  o.moves_mm = pattern.moves_mm;
  o.render.depth_noise_mm *= noise;
  o.render.image_noise_dn *= noise;
  o.robot_noise_mm *= noise;
  o.contact_noise_mm *= noise;
  return o;
}

/// `priors_from_cell`: the solve's noise priors set to the cell's (solve.robot_sigma_mm,
/// solve.contact_sigma_mm), as a user who knows the cell's noise would.
void addRun(const SimulatorOptions& o, const std::string& scratch, Coverage& c, bool priors_from_cell = false) {
  const fs::path dir = test::scratchDir(scratch);
  const SimulationResult sim = simulateDataset(o, dir);
  RunOptions options;
  options.thumbnails = false;
  PipelineConfig config;
  if (priors_from_cell) {
    config.solve.noise.robot_sigma_mm = o.robot_noise_mm;
    config.solve.noise.contact_sigma_mm = o.contact_noise_mm;
  }
  const CalibrationRun run = runCalibration(loadDataset(dir), config, options);
  ++c.runs;
  if (!run.ok || !run.eye_in_hand || !run.eye_in_hand->uncertainty) {
    ++c.failed;
    if (c.first_failure.empty()) c.first_failure = "seed " + std::to_string(o.seed) + ": " + run.error;
    return;
  }
  const calib::SolveResult& r = *run.eye_in_hand;
  const calib::Uncertainty& u = *r.uncertainty;
  // The warning reaches the run's warnings (CLI and report.json) as the solve words it.
  if (std::any_of(run.warnings.begin(), run.warnings.end(), [](const std::string& w) {
        return w.find("degrees of freedom and is above its prior") != std::string::npos;
      })) {
    ++c.warned;
  }
  // Refinement's convention: R_true = exp([theta]x) R (tool frame).
  const Eigen::AngleAxisd d(sim.truth.tool_R_sensor * r.rotation.transpose());
  const Eigen::Vector3d theta = d.angle() * d.axis();
  const Eigen::Vector3d dt = sim.truth.tool_t_sensor_mm - r.translation_mm;
  const double angle_deg = d.angle() * 180.0 / M_PI;
  c.rotation_z_sq += std::pow(angle_deg / u.rotation_deg, 2);
  c.rotation_error_sq += angle_deg * angle_deg;
  c.rotation_sigma += u.rotation_deg;
  for (int i = 0; i < 3; ++i) {
    c.translation_z_sq += std::pow(dt(i) / u.translation_mm(i), 2);
    c.translation_error_sq += dt(i) * dt(i);
    c.translation_sigma_sq += u.translation_mm(i) * u.translation_mm(i);
  }
  Eigen::Matrix<double, 6, 1> e;
  e << theta, dt;
  c.mahalanobis_sq += e.dot(u.covariance.fullPivLu().solve(e));
}

Coverage coverage(const MovePattern& pattern, double noise, int seeds, std::uint64_t first_seed,
                  bool priors_from_cell = false, const std::string& scratch_prefix = "coverage") {
  Coverage c;
  for (int s = 0; s < seeds; ++s) {
    // One scratch folder per pattern: the patterns' rows may run side by side.
    const std::string scratch = scratch_prefix + "_" + std::to_string(pattern.moves_mm.size());
    addRun(cell(pattern, noise, first_seed + static_cast<std::uint64_t>(s)), scratch, c, priors_from_cell);
  }
  return c;
}

}  // namespace

TEST_CASE("the reported 1-sigma of the demo's cell is honest over 24 independent simulated cells",
          "[pipeline][uncertainty]") {
  const Coverage c = coverage(patterns()[0], 1.0, 24, 7100, false, "coverage_ci");
  INFO("first failure: " << c.first_failure);
  REQUIRE(c.failed == 0);
  INFO("rotation: error RMS " << c.rotationErrorRmsDeg() << " deg, sigma mean " << c.rotationSigmaMeanDeg()
                              << " deg; RMS(error/sigma) " << c.rotationRms());
  INFO("translation: error RMS " << c.translationErrorRmsMm() << " mm, sigma RMS " << c.translationSigmaRmsMm()
                                 << " mm; RMS(error/sigma) " << c.translationRms());
  INFO("Mahalanobis^2 / 6: " << c.mahalanobisMean());
  // 24 draws: RMS(z) of a right sigma lies within about +-0.15 of 1 (2 sigma); a sigma 1.6x too
  // large or too small falls outside these bounds.
  CHECK(c.rotationRms() > 0.65);
  CHECK(c.rotationRms() < 1.5);
  CHECK(c.translationRms() > 0.65);
  CHECK(c.translationRms() < 1.5);
  CHECK(c.mahalanobisMean() > 0.5);
  CHECK(c.mahalanobisMean() < 2.0);
}

// Prints the coverage table of docs/accuracy.md: test_pipeline "[.coverage]" (~25 min here;
// GANTRYCAL_COVERAGE_SEEDS=10 for a quick look, GANTRYCAL_COVERAGE_PATTERN=i for one pattern).
TEST_CASE("uncertainty coverage table for docs/accuracy.md", "[.coverage]") {
  const char* seeds_env = std::getenv("GANTRYCAL_COVERAGE_SEEDS");
  const int kSeeds = seeds_env ? std::max(1, std::atoi(seeds_env)) : 40;
  std::printf("\n%d seeds per row (first 7100), the demo's cell (640 x 512, chessboard 7 x 9 x 15 mm, 4 contacts), "
              "noise x the demo's (depth 0.1 mm, image 2 DN, robot 0.02 mm, touch 0.05 mm)\n",
              kSeeds);
  std::printf("| moves | noise | failed | rotation error RMS / sigma (deg) | RMS(err/sigma) rotation | translation error RMS / sigma (mm) "
              "| RMS(err/sigma) translation | Mahalanobis^2 / 6 | warned |\n|---|---|---|---|---|---|---|---|---|\n");
  // GANTRYCAL_COVERAGE_PATTERN=i: only the i-th pattern's rows (0-based), to run them side by side.
  const char* only_env = std::getenv("GANTRYCAL_COVERAGE_PATTERN");
  const int only = only_env ? std::atoi(only_env) : -1;
  for (std::size_t i = 0; i < patterns().size(); ++i) {
    if (only >= 0 && static_cast<std::size_t>(only) != i) continue;
    const MovePattern& p = patterns()[i];
    for (const auto& [noise, priors] : {std::pair{0.5, false}, {1.0, false}, {2.0, false}, {2.0, true}}) {
      const Coverage c = coverage(p, noise, kSeeds, 7100, priors);
      std::printf("| %s | x%.1f%s | %d | %.4f / %.4f | %.2f | %.4f / %.4f | %.2f | %.2f | %d / %d |\n", p.name, noise,
                  priors ? ", priors set" : "", c.failed, c.rotationErrorRmsDeg(), c.rotationSigmaMeanDeg(), c.rotationRms(), c.translationErrorRmsMm(),
                  c.translationSigmaRmsMm(), c.translationRms(), c.mahalanobisMean(), c.warned, c.ok());
      std::fflush(stdout);
    }
  }
}
