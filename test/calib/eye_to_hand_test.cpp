// The eye-to-hand solve (eye_to_hand.h) on synthetic observations: a fixed sensor over a board on
// the table, markers touched with the TCP. Accuracy against the truth and against an oracle handed
// the true sensor-frame marker positions; the failure paths (too few touches, touches on a line or
// nearly, a bad touch, no consensus, metres, a board moved between captures, wrong checks).
#include "gantrycal/calib/eye_to_hand/eye_to_hand.h"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

using namespace gantrycal::calib;

namespace {

constexpr int kRows = 7, kCols = 9;
constexpr double kSpacing = 15.0;

int id(int row, int col) { return row * kCols + col; }

/// A cell: board 7 x 9 at 15 mm printed at `print_scale`, seen by a sensor ~400 mm above it.
struct Cell {
  Eigen::Matrix3d base_R_sensor;
  Eigen::Vector3d base_t_sensor;
  std::vector<Eigen::Vector3d> truth_sensor;  ///< true sensor-frame position per marker id
  std::vector<Eigen::Vector3d> truth_base;
  std::vector<Eigen::Vector2d> board;         ///< declared board positions
};

struct CellNoise {
  double sensor = 0.01;  ///< per observation, per axis
  double bias = 0.0;     ///< per marker, repeated in every capture
  double touch = 0.03;
  int captures = 3;
  double print_scale = 1.0;
};

Cell makeCell(std::mt19937& rng, double print_scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Cell c;
  // Looking down (sensor z = base -Z), tilted a few degrees, turned about Z.
  const Eigen::Matrix3d down = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  c.base_R_sensor = (Eigen::AngleAxisd(0.3 * u(rng), Eigen::Vector3d::UnitZ()) * down *
                     Eigen::AngleAxisd(0.05 * u(rng), Eigen::Vector3d::UnitX()) *
                     Eigen::AngleAxisd(0.05 * u(rng), Eigen::Vector3d::UnitY()));
  c.base_t_sensor = Eigen::Vector3d(300.0 + 20.0 * u(rng), 400.0 + 20.0 * u(rng), 420.0 + 10.0 * u(rng));
  // The board on the table (z = 3) below the sensor, turned in-plane.
  const double a = 0.2 * u(rng);
  const Eigen::Vector3d ex(std::cos(a), std::sin(a), 0.0), ey(std::sin(a), -std::cos(a), 0.0);
  const Eigen::Vector3d below = c.base_t_sensor + Eigen::Vector3d(5.0 * u(rng), 5.0 * u(rng), 0.0);
  const Eigen::Vector3d origin(below.x(), below.y(), 3.0);
  const Eigen::Vector3d corner = origin - 0.5 * kSpacing * print_scale * ((kCols - 1) * ex + (kRows - 1) * ey);
  for (int r = 0; r < kRows; ++r) {
    for (int col = 0; col < kCols; ++col) {
      const Eigen::Vector3d base = corner + kSpacing * print_scale * (col * ex + r * ey);
      c.truth_base.push_back(base);
      c.truth_sensor.push_back(c.base_R_sensor.transpose() * (base - c.base_t_sensor));
      c.board.emplace_back(col * kSpacing, r * kSpacing);
    }
  }
  return c;
}

std::vector<int> cornerMarkers() { return {id(6, 0), id(0, 8), id(0, 0), id(6, 8)}; }

/// Observations of every marker in every capture, the contacts and the checks.
EyeToHandProblem makeProblem(const Cell& cell, const CellNoise& n, std::mt19937& rng, const std::vector<int>& contacts,
                             const std::vector<int>& checks) {
  std::normal_distribution<double> g(0.0, 1.0);
  auto noise = [&](double s) { return Eigen::Vector3d(s * g(rng), s * g(rng), s * g(rng)); };
  EyeToHandProblem p;
  p.captures = n.captures;
  p.board_mm = cell.board;
  std::vector<Eigen::Vector3d> bias;
  for (std::size_t m = 0; m < cell.truth_sensor.size(); ++m) bias.push_back(noise(n.bias));
  for (int k = 0; k < n.captures; ++k) {
    for (std::size_t m = 0; m < cell.truth_sensor.size(); ++m) {
      p.observations.push_back({k, static_cast<int>(m), cell.truth_sensor[m] + bias[m] + noise(n.sensor), 1.0});
    }
  }
  for (const int m : contacts) p.contacts.push_back({m, cell.truth_base[static_cast<std::size_t>(m)] + noise(n.touch)});
  for (const int m : checks) p.checks.push_back({m, cell.truth_base[static_cast<std::size_t>(m)] + noise(n.touch)});
  return p;
}

EyeToHandOptions optionsFor(const CellNoise& n) {
  EyeToHandOptions o;
  o.noise.sensor_sigma_mm = n.sensor;
  o.noise.contact_sigma_mm = n.touch;
  return o;
}

std::vector<int> checkMarkers() {
  std::vector<int> c;
  for (int r = 1; r < kRows; r += 2) {
    for (int col = 1; col < kCols; col += 2) c.push_back(id(r, col));
  }
  return c;
}

double rotationErrorDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle() * 180.0 / M_PI;
}

/// RMS over a working volume in the sensor frame (x +-120, y +-100, z 300..500 mm) of the base
/// position error, mm.
double workingVolumeRms(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const Cell& cell) {
  double ss = 0.0;
  int n = 0;
  for (double x = -120.0; x <= 120.0; x += 60.0) {
    for (double y = -100.0; y <= 100.0; y += 50.0) {
      for (double z = 300.0; z <= 500.0; z += 50.0) {
        const Eigen::Vector3d p(x, y, z);
        ss += (R * p + t - (cell.base_R_sensor * p + cell.base_t_sensor)).squaredNorm();
        ++n;
      }
    }
  }
  return std::sqrt(ss / n);
}

/// Check error RMS (predicted - touched) of a transform with the given sensor positions.
double checkRms(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const EyeToHandProblem& p,
                const std::vector<Eigen::Vector3d>& sensor) {
  double ss = 0.0;
  for (const TouchedMarker& c : p.checks) ss += (R * sensor[static_cast<std::size_t>(c.marker)] + t - c.base_mm).squaredNorm();
  return std::sqrt(ss / static_cast<double>(p.checks.size()));
}

}  // namespace

TEST_CASE("weighted absolute orientation recovers an exact rigid transform", "[calib][eye_to_hand]") {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(10.0, -20.0, 30.0);
  std::vector<Eigen::Vector3d> from{{0, 0, 0}, {100, 0, 0}, {0, 80, 0}, {50, 50, 5}}, to;
  for (const auto& f : from) to.push_back(R * f + t);
  const RigidFit fit = fitRigidWeighted(from, to, {1.0, 2.0, 0.5, 1.0});
  CHECK(rotationErrorDeg(fit.R, R) < 1e-9);
  CHECK((fit.t - t).norm() < 1e-9);
  CHECK(fit.R.determinant() == Approx(1.0));
  // Spread: three points on a line have no second direction.
  CHECK(std::isinf(spreadCondition({{0, 0, 0}, {1, 0, 0}, {3, 0, 0}})));
  CHECK(spreadCondition({{0, 0, 0}, {100, 0, 0}, {0, 100, 0}, {100, 100, 0}}) == Approx(1.0));
}

TEST_CASE("eye_to_hand: a good cell gives base_T_sensor within its stated uncertainty", "[calib][eye_to_hand]") {
  const CellNoise n;
  double z_ss = 0.0;
  int z_n = 0;
  for (std::uint32_t seed = 1; seed <= 50; ++seed) {
    std::mt19937 rng(seed);
    const Cell cell = makeCell(rng, 1.0);
    const EyeToHandProblem p = makeProblem(cell, n, rng, cornerMarkers(), checkMarkers());
    const EyeToHandResult r = solveEyeToHand(p, optionsFor(n));
    INFO("seed " << seed << ": " << r.message);
    REQUIRE(r.ok());
    REQUIRE(r.uncertainty);
    CHECK(r.outlier_contacts.empty());
    CHECK(r.translation_redundant);
    CHECK(r.board.fitted);
    CHECK(r.board.pitch_ratio == Approx(1.0).margin(1e-3));
    CHECK(rotationErrorDeg(r.rotation, cell.base_R_sensor) < 4.0 * r.uncertainty->rotation_deg);
    CHECK((r.translation_mm - cell.base_t_sensor).norm() < 0.5);
    for (int i = 0; i < 3; ++i) {
      z_ss += std::pow((r.translation_mm(i) - cell.base_t_sensor(i)) / r.uncertainty->translation_mm(i), 2);
      ++z_n;
    }
    REQUIRE(r.check_gate);
    CHECK(r.check_gate->pass());
    CHECK(r.checks.size() == p.checks.size());
    CHECK(r.check_mean_mm < 0.15);
  }
  // The stated 1 sigma is the real one: the normalised errors have an RMS near 1.
  const double z_rms = std::sqrt(z_ss / z_n);
  CHECK(z_rms > 0.7);
  CHECK(z_rms < 1.4);
}

TEST_CASE("eye_to_hand: within 1.25x of an oracle handed the true marker positions", "[calib][eye_to_hand][accuracy]") {
  struct Case {
    const char* name;
    CellNoise noise;
  };
  CellNoise noisy;
  noisy.sensor = 0.05;
  CellNoise biased;
  biased.bias = 0.01;
  CellNoise single;
  single.captures = 1;
  single.sensor = 0.03;
  CellNoise printed;
  printed.print_scale = 0.99;
  const Case cases[] = {{"good cell (sensor 0.01, touch 0.03, 3 captures)", CellNoise{}},
                        {"noisy sensor (0.05)", noisy},
                        {"marker bias 0.01", biased},
                        {"one capture, sensor 0.03", single},
                        {"board printed at 99 %", printed}};
  for (const Case& c : cases) {
    double ours_check = 0.0, oracle_check = 0.0, ours_vol = 0.0, oracle_vol = 0.0, own_check = 0.0, own_vol = 0.0;
    const int draws = 200;
    for (int seed = 1; seed <= draws; ++seed) {
      std::mt19937 rng(static_cast<std::uint32_t>(1000 + seed));
      const Cell cell = makeCell(rng, c.noise.print_scale);
      const EyeToHandProblem p = makeProblem(cell, c.noise, rng, cornerMarkers(), checkMarkers());
      const EyeToHandResult r = solveEyeToHand(p, optionsFor(c.noise));
      INFO(c.name << " seed " << seed << ": " << r.message);
      REQUIRE(r.ok());
      std::vector<Eigen::Vector3d> estimated(cell.truth_sensor.size());
      for (const auto& m : r.markers) estimated[static_cast<std::size_t>(m.marker)] = m.sensor_mm;
      ours_check += std::pow(checkRms(r.rotation, r.translation_mm, p, estimated), 2);
      ours_vol += std::pow(workingVolumeRms(r.rotation, r.translation_mm, cell), 2);
      // The oracle: the true sensor-frame positions of the touched markers fitted to the same touches.
      std::vector<Eigen::Vector3d> from, to;
      for (const auto& t : p.contacts) {
        from.push_back(cell.truth_sensor[static_cast<std::size_t>(t.marker)]);
        to.push_back(t.base_mm);
      }
      const RigidFit o = fitRigidWeighted(from, to, std::vector<double>(from.size(), 1.0));
      oracle_check += std::pow(checkRms(o.R, o.t, p, cell.truth_sensor), 2);
      oracle_vol += std::pow(workingVolumeRms(o.R, o.t, cell), 2);
      // Without the board model: each marker's own average.
      EyeToHandOptions own_options = optionsFor(c.noise);
      own_options.use_board_model = false;
      const EyeToHandResult own = solveEyeToHand(p, own_options);
      REQUIRE(own.ok());
      std::vector<Eigen::Vector3d> own_markers(cell.truth_sensor.size());
      for (const auto& m : own.markers) own_markers[static_cast<std::size_t>(m.marker)] = m.sensor_mm;
      own_check += std::pow(checkRms(own.rotation, own.translation_mm, p, own_markers), 2);
      own_vol += std::pow(workingVolumeRms(own.rotation, own.translation_mm, cell), 2);
    }
    const double check_ratio = std::sqrt(ours_check / oracle_check);
    const double vol_ratio = std::sqrt(ours_vol / oracle_vol);
    if (std::getenv("GANTRYCAL_PRINT_FIGURES")) {
      std::printf("FIGURE eye_to_hand %s: check RMS ours %.4f oracle %.4f (%.3fx), own averages %.4f; volume RMS ours "
                  "%.4f oracle %.4f (%.3fx), own averages %.4f\n",
                  c.name, std::sqrt(ours_check / draws), std::sqrt(oracle_check / draws), check_ratio,
                  std::sqrt(own_check / draws), std::sqrt(ours_vol / draws), std::sqrt(oracle_vol / draws), vol_ratio,
                  std::sqrt(own_vol / draws));
    }
    INFO(c.name << ": check ratio " << check_ratio << ", volume ratio " << vol_ratio);
    CHECK(check_ratio <= 1.25);
    CHECK(vol_ratio <= 1.25);
    // The board model is what makes the noisy case good: each marker's own average is worse there.
    if (c.noise.sensor >= 0.05) CHECK(std::sqrt(own_vol / ours_vol) > 1.2);
  }
}

TEST_CASE("eye_to_hand: a bad touch among 4 is named and left out", "[calib][eye_to_hand]") {
  const CellNoise n;
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    std::mt19937 rng(seed);
    const Cell cell = makeCell(rng, 1.0);
    EyeToHandProblem p = makeProblem(cell, n, rng, cornerMarkers(), checkMarkers());
    p.contacts[3].base_mm += Eigen::Vector3d(0.0, 1.0, 0.0);  // contact 4 by Y + 1 mm
    const EyeToHandResult r = solveEyeToHand(p, optionsFor(n));
    INFO("seed " << seed << ": " << r.message);
    REQUIRE(r.ok());
    REQUIRE(r.outlier_contacts == std::vector<int>{3});
    CHECK_FALSE(r.contacts[3].inlier);
    CHECK(r.contacts[3].residual_norm_mm == Approx(1.0).margin(0.2));
    CHECK((r.translation_mm - cell.base_t_sensor).norm() < 0.5);
    bool named = false;
    for (const std::string& w : r.warningMessages()) named = named || w.find("contact 3 (marker " + std::to_string(id(6, 8)) + ")") != std::string::npos;
    CHECK(named);
    CHECK_FALSE(r.translation_redundant);
  }
}

TEST_CASE("eye_to_hand: touches that do not agree give no consensus", "[calib][eye_to_hand]") {
  const CellNoise n;
  std::mt19937 rng(7);
  const Cell cell = makeCell(rng, 1.0);
  SECTION("a bad touch among 3 cannot be named") {
    EyeToHandProblem p = makeProblem(cell, n, rng, {id(6, 0), id(0, 8), id(0, 0)}, {});
    p.contacts[1].base_mm += Eigen::Vector3d(1.0, 0.0, 0.0);
    const EyeToHandResult r = solveEyeToHand(p, optionsFor(n));
    CHECK(r.status == Status::no_contact_consensus);
    CHECK_THAT(r.message, Catch::Contains("4 or more"));
  }
  SECTION("two bad touches among 4") {
    EyeToHandProblem p = makeProblem(cell, n, rng, cornerMarkers(), {});
    p.contacts[1].base_mm += Eigen::Vector3d(1.0, 0.0, 0.0);
    p.contacts[2].base_mm += Eigen::Vector3d(0.0, -1.5, 0.0);
    const EyeToHandResult r = solveEyeToHand(p, optionsFor(n));
    CHECK(r.status == Status::no_contact_consensus);
    CHECK(r.concerns.contacts.size() == 4);
  }
}

TEST_CASE("eye_to_hand: fewer than 3 touched markers are not enough", "[calib][eye_to_hand]") {
  const CellNoise n;
  std::mt19937 rng(3);
  const Cell cell = makeCell(rng, 1.0);
  const EyeToHandProblem p = makeProblem(cell, n, rng, {id(6, 0), id(0, 8)}, {});
  const EyeToHandResult r = solveEyeToHand(p, optionsFor(n));
  CHECK(r.status == Status::insufficient_data);
  CHECK_THAT(r.message, Catch::Contains("at least 3"));
  // A touched marker the sensor does not see does not count.
  EyeToHandProblem unseen = makeProblem(cell, n, rng, {id(6, 0), id(0, 8), id(0, 0)}, {});
  unseen.observations.erase(std::remove_if(unseen.observations.begin(), unseen.observations.end(),
                                           [](const MarkerObservation& o) { return o.marker == id(0, 0); }),
                            unseen.observations.end());
  const EyeToHandResult r2 = solveEyeToHand(unseen, optionsFor(n));
  CHECK(r2.status == Status::insufficient_data);
}

TEST_CASE("eye_to_hand: touches on one line are refused, naming markers to touch instead", "[calib][eye_to_hand]") {
  const CellNoise n;
  std::mt19937 rng(5);
  const Cell cell = makeCell(rng, 1.0);
  SECTION("exactly on a row") {
    const EyeToHandProblem p = makeProblem(cell, n, rng, {id(3, 0), id(3, 4), id(3, 8), id(3, 2)}, {});
    const EyeToHandResult r = solveEyeToHand(p, optionsFor(n));
    REQUIRE(r.status == Status::collinear_touches);
    CHECK(r.touch_condition > 1e3);  // on one line up to the sensor's noise
    REQUIRE(r.suggested_markers.size() == 2);
    // The markers offered lie off row 3, on both sides of it.
    const int row_a = r.suggested_markers[0] / kCols, row_b = r.suggested_markers[1] / kCols;
    CHECK(row_a != 3);
    CHECK(row_b != 3);
    CHECK((row_a - 3) * (row_b - 3) < 0);
    CHECK_THAT(r.message, Catch::Contains("one line") && Catch::Contains("touch also marker"));
  }
  SECTION("nearly on a line: the condition number is reported") {
    // A long row and one marker a single spacing off it at the row's end.
    const EyeToHandProblem p = makeProblem(cell, n, rng, {id(3, 0), id(3, 8), id(3, 4), id(2, 8)}, {});
    CHECK(solveEyeToHand(p, optionsFor(n)).touch_condition == Approx(9.0).epsilon(0.05));
    EyeToHandOptions o = optionsFor(n);
    const EyeToHandResult r = solveEyeToHand(p, o);
    REQUIRE(r.status == Status::collinear_touches);
    CHECK(std::isfinite(r.touch_condition));
    CHECK(r.touch_condition > o.max_touch_condition);
    CHECK_THAT(r.message, Catch::Contains("nearly on one line (condition number"));
    // Accepted when the user allows that condition.
    o.max_touch_condition = 100.0;
    CHECK(solveEyeToHand(p, o).ok());
  }
}

TEST_CASE("eye_to_hand: contacts in metres are a units mismatch", "[calib][eye_to_hand]") {
  const CellNoise n;
  std::mt19937 rng(11);
  const Cell cell = makeCell(rng, 1.0);
  EyeToHandProblem p = makeProblem(cell, n, rng, cornerMarkers(), {});
  for (auto& c : p.contacts) c.base_mm *= 0.001;
  const EyeToHandResult r = solveEyeToHand(p, optionsFor(n));
  CHECK(r.status == Status::units_mismatch);
  CHECK_THAT(r.message, Catch::Contains("metres") && Catch::Contains("multiply by 1000"));
}

TEST_CASE("eye_to_hand: a capture whose board had moved is named", "[calib][eye_to_hand]") {
  const CellNoise n;
  std::mt19937 rng(13);
  const Cell cell = makeCell(rng, 1.0);
  SECTION("one of three") {
    EyeToHandProblem p = makeProblem(cell, n, rng, cornerMarkers(), {});
    const Eigen::AngleAxisd turn(0.002, Eigen::Vector3d::UnitZ());
    for (auto& o : p.observations) {
      if (o.capture == 2) o.sensor_mm = turn * o.sensor_mm + Eigen::Vector3d(0.3, 0.0, 0.0);
    }
    const EyeToHandResult r = solveEyeToHand(p, optionsFor(n));
    REQUIRE(r.status == Status::board_moved);
    CHECK(r.concerns.captures == std::vector<int>{2});
    CHECK_THAT(r.message, Catch::Contains("capture 2") && Catch::Contains("moved"));
    CHECK(r.captures[2].moved);
    CHECK_FALSE(r.captures[0].moved);
  }
  SECTION("two captures apart") {
    CellNoise two = n;
    two.captures = 2;
    EyeToHandProblem p = makeProblem(cell, two, rng, cornerMarkers(), {});
    for (auto& o : p.observations) {
      if (o.capture == 1) o.sensor_mm += Eigen::Vector3d(0.0, 0.4, 0.0);
    }
    const EyeToHandResult r = solveEyeToHand(p, optionsFor(two));
    CHECK(r.status == Status::board_moved);
  }
  SECTION("two of three left after one capture lost its markers upstream") {
    // The runner drops a capture whose board was not found: it has no observations, and the
    // two that remain compare as two (with 3 counted, their median is their mean and the robust
    // scatter grows with the move, so no move was ever seen).
    EyeToHandProblem p = makeProblem(cell, n, rng, cornerMarkers(), {});
    std::vector<MarkerObservation> kept;
    for (auto& o : p.observations) {
      if (o.capture == 1) continue;
      if (o.capture == 2) o.sensor_mm += Eigen::Vector3d(0.0, 0.4, 0.0);
      kept.push_back(o);
    }
    p.observations = kept;
    const EyeToHandResult r = solveEyeToHand(p, optionsFor(n));
    REQUIRE(r.status == Status::board_moved);
    // Two captures 0.4 mm apart along one axis: 0.23 mm RMS per axis apart.
    CHECK_THAT(r.message, Catch::Contains("different places (up to 0.2"));
  }
  SECTION("captures that agree within the noise pass") {
    const EyeToHandProblem p = makeProblem(cell, n, rng, cornerMarkers(), {});
    const EyeToHandResult r = solveEyeToHand(p, optionsFor(n));
    REQUIRE(r.ok());
    for (const auto& c : r.captures) CHECK(c.sigma < 3.0);
  }
}

TEST_CASE("eye_to_hand: checks on the wrong marker fail the gate, or warn when accepted", "[calib][eye_to_hand]") {
  const CellNoise n;
  std::mt19937 rng(17);
  const Cell cell = makeCell(rng, 1.0);
  EyeToHandProblem p = makeProblem(cell, n, rng, cornerMarkers(), checkMarkers());
  p.checks[2].marker = p.checks[2].marker + 1;  // the touched marker's neighbour written down
  EyeToHandOptions o = optionsFor(n);
  const EyeToHandResult r = solveEyeToHand(p, o);
  REQUIRE(r.status == Status::checks_disagree);
  REQUIRE(r.check_gate);
  CHECK(r.check_gate->verdict == CheckVerdict::few_checks_off);
  CHECK(r.concerns.checks == std::vector<int>{2});
  CHECK(r.checks[2].error_norm_mm == Approx(kSpacing).margin(0.5));
  o.accept_check_failures = true;
  const EyeToHandResult accepted = solveEyeToHand(p, o);
  CHECK(accepted.ok());
  CHECK_FALSE(accepted.warnings.empty());
}

TEST_CASE("eye_to_hand: malformed problems are invalid input", "[calib][eye_to_hand]") {
  const CellNoise n;
  std::mt19937 rng(19);
  const Cell cell = makeCell(rng, 1.0);
  EyeToHandProblem p = makeProblem(cell, n, rng, cornerMarkers(), {});
  SECTION("a NaN position") {
    p.observations[5].sensor_mm.x() = std::nan("");
    CHECK(solveEyeToHand(p, optionsFor(n)).status == Status::invalid_input);
  }
  SECTION("a capture index out of range") {
    p.observations[5].capture = 7;
    CHECK(solveEyeToHand(p, optionsFor(n)).status == Status::invalid_input);
  }
  SECTION("a marker touched twice") {
    p.contacts.push_back(p.contacts.front());
    CHECK(solveEyeToHand(p, optionsFor(n)).status == Status::invalid_input);
  }
  SECTION("no capture") {
    p.captures = 0;
    p.observations.clear();
    CHECK(solveEyeToHand(p, optionsFor(n)).status == Status::insufficient_data);
  }
}

TEST_CASE("eye_to_hand: the sensor's scale is measured against the touches and named when off",
          "[calib][eye_to_hand]") {
  const CellNoise n;
  std::mt19937 rng(23);
  const Cell cell = makeCell(rng, 1.0);
  SECTION("a good sensor: 1 within its sigma") {
    const EyeToHandProblem p = makeProblem(cell, n, rng, cornerMarkers(), {});
    const EyeToHandResult r = solveEyeToHand(p, optionsFor(n));
    REQUIRE(r.ok());
    REQUIRE(r.scale_measured);
    CHECK(std::abs(r.sensor_vs_touches - 1.0) < 4.0 * r.sensor_vs_touches_sigma);
    CHECK(r.sensor_vs_touches_sigma < 5e-4);
  }
  for (const double scale : {0.995, 1.004}) {
    DYNAMIC_SECTION("a sensor measuring every length times " << scale) {
      EyeToHandProblem p = makeProblem(cell, n, rng, cornerMarkers(), {});
      for (auto& o : p.observations) o.sensor_mm *= scale;
      const EyeToHandResult r = solveEyeToHand(p, optionsFor(n));
      INFO(r.message);
      const std::string words = scale < 1.0 ? "% short against" : "% long against";
      if (r.ok()) {
        std::string all;
        for (const std::string& w : r.warningMessages()) all += w;
        CHECK_THAT(all, Catch::Contains(words));
        CHECK(r.sensor_vs_touches == Approx(scale).margin(1e-3));
      } else {
        CHECK(r.status == Status::no_contact_consensus);
        CHECK_THAT(r.message, Catch::Contains(words) && Catch::Contains("sensor's calibration") &&
                                  Catch::Contains(scale < 1.0 ? "measures 0.5" : "measures 0.3"));
      }
    }
  }
}

TEST_CASE("eye_to_hand: a contact carrying a correction's covariance (a C axis's offset) weighs by it",
          "[calib][eye_to_hand][c_axis]") {
  const CellNoise n;
  int left_out_plain = 0;
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    std::mt19937 rng(seed);
    const Cell cell = makeCell(rng, 1.0);
    EyeToHandProblem p = makeProblem(cell, n, rng, cornerMarkers(), checkMarkers());
    p.contacts[3].base_mm += Eigen::Vector3d(0.0, 1.0, 0.0);  // moved by a correction of 0.5 mm sigma
    const EyeToHandResult plain = solveEyeToHand(p, optionsFor(n));
    left_out_plain += plain.ok() && !plain.contacts[3].inlier ? 1 : 0;
    p.contact_covariance_mm2.assign(p.contacts.size(), Eigen::Matrix3d::Zero());
    p.contact_covariance_mm2[3] = Eigen::Matrix3d::Identity() * 0.25;
    const EyeToHandResult r = solveEyeToHand(p, optionsFor(n));
    INFO("seed " << seed << ": " << r.message);
    REQUIRE(r.ok());
    CHECK(r.contacts[3].inlier);
    CHECK(r.outlier_contacts.empty());
    // Its 1 mm lies at 2 of its 0.5 mm sigma: the touch noise measured stays near the touches' own
    // (0.4 mm when its residual was set against the marker's variance alone).
    CHECK(r.noise.contact.measured_mm < 3.0 * n.touch);
  }
  CHECK(left_out_plain >= 8);
}
