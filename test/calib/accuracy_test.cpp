// Accuracy on synthetic cells (Monte Carlo with fixed seeds): against the oracle that knows the
// true marker positions, side by side with the published method, and as the data grow.
#include "gantrycal/calib/eye_in_hand/hand_eye.h"
#include "gantrycal/calib/eye_in_hand/synthetic.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <vector>

using namespace gantrycal::calib;

namespace {

struct Stats {
  int draws = 0;
  int failures = 0;
  double check_mean = 0.0;  // mean over draws of the draw's mean check error
  double check_max = 0.0;   // mean over draws of the draw's max check error
  double volume_mean = 0.0;
  double volume_max = 0.0;
  double rotation_deg_sq = 0.0;
  Eigen::Vector3d translation_sq = Eigen::Vector3d::Zero();
  double reported_rotation_deg = 0.0;
  Eigen::Vector3d reported_translation = Eigen::Vector3d::Zero();
  double expected_check = 0.0;

  void add(const SolveResult& r, const SyntheticScene& scene) {
    ++draws;
    if (!r.ok()) {
      ++failures;
      return;
    }
    check_mean += r.check_mean_mm;
    check_max += r.check_max_mm;
    const VolumeError v = workingVolumeError(r.rotation, r.translation_mm, scene.tool_R_sensor,
                                             scene.tool_t_sensor_mm);
    volume_mean += v.mean_mm;
    volume_max += v.max_mm;
    const double angle = rotationErrorDeg(r.rotation, scene.tool_R_sensor);
    rotation_deg_sq += angle * angle;
    translation_sq += (r.translation_mm - scene.tool_t_sensor_mm).cwiseAbs2();
    if (r.uncertainty) {
      reported_rotation_deg += r.uncertainty->rotation_deg;
      reported_translation += r.uncertainty->translation_mm;
    }
    expected_check += r.check_expected_mm;
  }
  Stats finished() const {
    Stats s = *this;
    const int n = draws - failures;
    s.check_mean /= n;
    s.check_max /= n;
    s.volume_mean /= n;
    s.volume_max /= n;
    s.rotation_deg_sq = std::sqrt(rotation_deg_sq / n);       // RMS
    s.translation_sq = (translation_sq / n).cwiseSqrt();        // RMS per axis
    s.reported_rotation_deg /= n;
    s.reported_translation /= n;
    s.expected_check /= n;
    return s;
  }
};

Stats monteCarlo(const SyntheticScene& scene, int draws, std::uint32_t first_seed, const SolveOptions& options,
                 bool exact_markers = false) {
  Stats s;
  for (int i = 0; i < draws; ++i) {
    s.add(solveHandEye(makeSyntheticProblem(scene, first_seed + i, exact_markers), options), scene);
  }
  return s.finished();
}

SolveOptions cellOptions(const SyntheticScene& scene) {
  SolveOptions o;
  o.noise.sensor_sigma_mm = scene.sensor_sigma_mm;
  o.noise.robot_sigma_mm = scene.robot_sigma_mm;
  o.noise.contact_sigma_mm = scene.contact_sigma_mm;
  return o;
}

void print(const char* name, const Stats& s) {
  std::printf("| %-34s | %.4f | %.4f | %.4f | %.4f | %.5f | %.4f %.4f %.4f |\n", name, s.check_mean, s.check_max,
              s.volume_mean, s.volume_max, s.rotation_deg_sq, s.translation_sq.x(), s.translation_sq.y(),
              s.translation_sq.z());
}

SolveOptions jointOptions(const SyntheticScene& scene) {
  SolveOptions o = cellOptions(scene);
  o.contacts_inform_rotation = true;
  return o;
}

void requireWithinOracle(const Stats& ours, const Stats& oracle, double factor) {
  INFO("ours   " << ours.check_mean << " " << ours.check_max << " " << ours.volume_mean << " " << ours.volume_max);
  INFO("oracle " << oracle.check_mean << " " << oracle.check_max << " " << oracle.volume_mean << " " << oracle.volume_max);
  CHECK(ours.failures == 0);
  CHECK(ours.check_mean <= factor * oracle.check_mean);
  CHECK(ours.check_max <= factor * oracle.check_max);
  CHECK(ours.volume_mean <= factor * oracle.volume_mean);
  CHECK(ours.volume_max <= factor * oracle.volume_max);
}

constexpr int kDraws = 200;
constexpr std::uint32_t kSeed = 5000;

}  // namespace

TEST_CASE("Monte Carlo on the good cell: ours stays within 1.25x of the oracle with the true markers",
          "[calib][accuracy]") {
  const SyntheticScene scene = goodCellScene();
  for (const SolveOptions& options : {cellOptions(scene), jointOptions(scene)}) {
    INFO("contacts_inform_rotation " << options.contacts_inform_rotation);
    const Stats ours = monteCarlo(scene, kDraws, kSeed, options);
    const Stats oracle = monteCarlo(scene, kDraws, kSeed, options, true);
    requireWithinOracle(ours, oracle, 1.25);
  }
}

TEST_CASE("Monte Carlo side by side with the published method on the same draws", "[calib][accuracy][paper]") {
  const SyntheticScene scene = goodCellScene();
  SolveOptions paper = cellOptions(scene);
  paper.method = Method::paper;
  const Stats ours = monteCarlo(scene, kDraws, kSeed, cellOptions(scene));
  const Stats joint = monteCarlo(scene, kDraws, kSeed, jointOptions(scene));
  const Stats published = monteCarlo(scene, kDraws, kSeed, paper);
  CHECK(published.failures == 0);
  CHECK(ours.volume_mean < published.volume_mean);
  CHECK(ours.rotation_deg_sq < published.rotation_deg_sq);
  CHECK(joint.volume_mean < 0.9 * published.volume_mean);
  CHECK(ours.check_mean <= published.check_mean);
}

TEST_CASE("errors shrink as moves, captures and contacts are added", "[calib][accuracy]") {
  const int draws = 100;
  const SyntheticScene base = goodCellScene(3, 60.0, 4);
  const SyntheticScene longer = goodCellScene(3, 120.0, 4);
  const SyntheticScene more_captures = goodCellScene(6, 60.0, 4);
  const SyntheticScene more_contacts = goodCellScene(3, 60.0, 12);
  const Stats b = monteCarlo(base, draws, kSeed, cellOptions(base));
  const Stats l = monteCarlo(longer, draws, kSeed, cellOptions(longer));
  const Stats m = monteCarlo(more_captures, draws, kSeed, cellOptions(more_captures));
  const Stats c = monteCarlo(more_contacts, draws, kSeed, cellOptions(more_contacts));
  // Rotation error ~ robot noise / move length: halves with twice the move.
  CHECK(l.rotation_deg_sq < 0.6 * b.rotation_deg_sq);
  CHECK(l.volume_mean < 0.75 * b.volume_mean);
  // More captures: more moves average the robot noise.
  CHECK(m.rotation_deg_sq < 0.8 * b.rotation_deg_sq);
  CHECK(m.volume_mean < 0.9 * b.volume_mean);
  // More contacts: the contact part of t falls as 1 / sqrt(contacts); the checks' own touch
  // noise stays (it is the floor of the check error).
  CHECK(c.volume_mean < 0.95 * b.volume_mean);
  CHECK(c.check_mean < b.check_mean);
}

TEST_CASE("the reported 1-sigma uncertainty matches the Monte Carlo spread", "[calib][accuracy][uncertainty]") {
  const SyntheticScene scene = goodCellScene();
  for (const SolveOptions& options : {cellOptions(scene), jointOptions(scene)}) {
    INFO("contacts_inform_rotation " << options.contacts_inform_rotation);
    const Stats s = monteCarlo(scene, kDraws, kSeed, options);
    INFO("rotation: reported " << s.reported_rotation_deg << " deg, RMS " << s.rotation_deg_sq);
    CHECK(s.reported_rotation_deg / s.rotation_deg_sq > 0.8);
    CHECK(s.reported_rotation_deg / s.rotation_deg_sq < 1.4);
    for (int i = 0; i < 3; ++i) {
      INFO("t axis " << i << ": reported " << s.reported_translation(i) << " mm, RMS " << s.translation_sq(i));
      CHECK(s.reported_translation(i) / s.translation_sq(i) > 0.8);
      CHECK(s.reported_translation(i) / s.translation_sq(i) < 1.4);
    }
  }
}

// Prints the figures of docs/accuracy.md: test_calib "[.report]"
TEST_CASE("accuracy report for docs/accuracy.md", "[.report]") {
  const SyntheticScene scene = goodCellScene();
  SolveOptions paper = cellOptions(scene);
  paper.method = Method::paper;
  SolveOptions closed = cellOptions(scene);
  closed.refine = false;
  std::printf("\n%d draws, seeds %u.., good cell (markers %.2f, robot %.2f, contacts %.2f mm; 3 captures, 60 mm moves, 4 contacts, 16 checks)\n",
              kDraws, kSeed, scene.sensor_sigma_mm, scene.robot_sigma_mm, scene.contact_sigma_mm);
  std::printf("| method | check mean | check max | volume mean | volume max | rotation RMS (deg) | t RMS x y z |\n");
  print("ours (default, two-stage)", monteCarlo(scene, kDraws, kSeed, cellOptions(scene)));
  print("oracle of ours", monteCarlo(scene, kDraws, kSeed, cellOptions(scene), true));
  print("ours, closed form only", monteCarlo(scene, kDraws, kSeed, closed));
  print("ours, joint", monteCarlo(scene, kDraws, kSeed, jointOptions(scene)));
  print("oracle of joint", monteCarlo(scene, kDraws, kSeed, jointOptions(scene), true));
  print("paper", monteCarlo(scene, kDraws, kSeed, paper));
  print("oracle of paper", monteCarlo(scene, kDraws, kSeed, paper, true));

  std::printf("\nscaling (ours, 100 draws)\n");
  struct Config { const char* name; int captures; double move; int contacts; };
  for (const Config& c : {Config{"3 captures, 60 mm, 4 contacts", 3, 60, 4}, Config{"3 captures, 120 mm, 4 contacts", 3, 120, 4},
                          Config{"6 captures, 60 mm, 4 contacts", 6, 60, 4}, Config{"3 captures, 60 mm, 8 contacts", 3, 60, 8},
                          Config{"3 captures, 60 mm, 12 contacts", 3, 60, 12}, Config{"6 captures, 120 mm, 12 contacts", 6, 120, 12}}) {
    const SyntheticScene s = goodCellScene(c.captures, c.move, c.contacts);
    print(c.name, monteCarlo(s, 100, kSeed, cellOptions(s)));
    SolveOptions j = jointOptions(s);
    const std::string joint_name = std::string(c.name) + " (joint)";
    print(joint_name.c_str(), monteCarlo(s, 100, kSeed, j));
  }

  std::printf("\nuncertainty (reported mean vs Monte Carlo RMS)\n");
  for (const SolveOptions& o : {cellOptions(scene), jointOptions(scene)}) {
    const Stats s = monteCarlo(scene, kDraws, kSeed, o);
    std::printf("%s: rotation %.4f vs %.4f deg; t x %.4f vs %.4f, y %.4f vs %.4f, z %.4f vs %.4f mm; expected check RMS %.4f, "
                "measured check mean %.4f\n",
                o.contacts_inform_rotation ? "joint" : "two-stage", s.reported_rotation_deg, s.rotation_deg_sq,
                s.reported_translation.x(), s.translation_sq.x(), s.reported_translation.y(), s.translation_sq.y(),
                s.reported_translation.z(), s.translation_sq.z(), s.expected_check, s.check_mean);
  }

  // Interference: shift of t when contacts are perturbed, exact touches and touch noise 0.03.
  SyntheticScene exact_touch = scene;
  exact_touch.contact_sigma_mm = 0.0;
  for (const SyntheticScene* cell : {static_cast<const SyntheticScene*>(&exact_touch), &scene}) {
  std::printf("\ninterference (100 draws, touch noise %.2f): |t - t_clean| RMS / max\n", cell->contact_sigma_mm);
  for (const SolveOptions& o : {cellOptions(scene), jointOptions(scene)}) {
    double sq[2] = {0, 0}, mx[2] = {0, 0};
    for (int seed = 0; seed < 100; ++seed) {
      const HandEyeProblem problem = makeSyntheticProblem(*cell, 1000 + seed);
      const SolveResult clean = solveHandEye(problem, o);
      HandEyeProblem one = problem, two = problem;
      one.contacts[3].base_mm.y() += 1.0;
      two.contacts[2].base_mm.x() -= 1.0;
      two.contacts[3].base_mm.y() += 1.0;
      const double d1 = (solveHandEye(one, o).translation_mm - clean.translation_mm).norm();
      const double d2 = (solveHandEye(two, o).translation_mm - clean.translation_mm).norm();
      sq[0] += d1 * d1;
      sq[1] += d2 * d2;
      mx[0] = std::max(mx[0], d1);
      mx[1] = std::max(mx[1], d2);
    }
    std::printf("%s: contact 4 off: %.4f / %.4f mm; contacts 3, 4 off: %.4f / %.4f mm\n",
                o.contacts_inform_rotation ? "joint" : "two-stage", std::sqrt(sq[0] / 100), mx[0], std::sqrt(sq[1] / 100), mx[1]);
  }
  }

  // No consensus (3 or 4 of 4 off): what the published method and a best effort return.
  std::printf("\nno consensus (100 draws): |t - t_true| mean / max, mm\n");
  const std::vector<std::vector<std::pair<int, Eigen::Vector3d>>> cases = {
      {{0, {0.5, 0.5, 0.0}}, {2, {0.0, -1.0, 0.0}}, {3, {1.0, 0.0, 0.0}}},
      {{0, {0.5, 0.5, 0.0}}, {1, {0.5, 0.0, -1.0}}, {2, {0.0, -1.0, 0.0}}, {3, {1.0, 0.0, 0.0}}}};
  for (std::size_t c = 0; c < cases.size(); ++c) {
    double paper_sum = 0, paper_max = 0, best_sum = 0, best_max = 0;
    int refused = 0;
    for (int seed = 0; seed < 100; ++seed) {
      HandEyeProblem problem = makeSyntheticProblem(scene, 2000 + seed);
      for (const auto& [k, offset] : cases[c]) problem.contacts[k].base_mm += offset;
      SolveOptions po = cellOptions(scene), bo = cellOptions(scene);
      po.method = Method::paper;
      bo.accept_best_effort = true;
      refused += solveHandEye(problem, cellOptions(scene)).status == Status::no_contact_consensus ? 1 : 0;
      const double pe = (solveHandEye(problem, po).translation_mm - scene.tool_t_sensor_mm).norm();
      const double be = (solveHandEye(problem, bo).translation_mm - scene.tool_t_sensor_mm).norm();
      paper_sum += pe;
      best_sum += be;
      paper_max = std::max(paper_max, pe);
      best_max = std::max(best_max, be);
    }
    std::printf("%zu of 4 off: ours refused %d / 100; paper %.3f / %.3f; best effort %.3f / %.3f\n", cases[c].size(),
                refused, paper_sum / 100, paper_max, best_sum / 100, best_max);
  }

  // Speed: 3 captures x 63 markers, 4 contacts, 16 checks; thread CPU time (the machine is shared).
  const HandEyeProblem problem = makeSyntheticProblem(scene, 1);
  const auto cpu_us = [] {
    timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec * 1e6 + t.tv_nsec * 1e-3;
  };
  for (const bool refine : {false, true}) {
    SolveOptions o = cellOptions(scene);
    o.refine = refine;
    const int runs = refine ? 300 : 3000;
    const double start = cpu_us();
    double sink = 0.0;
    for (int i = 0; i < runs; ++i) sink += solveHandEye(problem, o).translation_mm.x();
    std::printf("solve %s: %.1f us CPU per solve (checksum %.3f)\n", refine ? "with refinement" : "closed form",
                (cpu_us() - start) / runs, sink / runs);
  }
}
