// The translation from contacts and the consensus among them: the published interference
// table, one contact, two contacts, ambiguous groups, unseen contacts.
#include "gantrycal/calib/eye_in_hand/hand_eye.h"
#include "gantrycal/calib/eye_in_hand/synthetic.h"
#include "gantrycal/calib/eye_in_hand/translation.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace gantrycal::calib;

namespace {

// The interference cases of the paper: contacts 1-4 (indices 0-3) perturbed in base, mm.
struct Interference {
  const char* name;
  std::vector<std::pair<int, Eigen::Vector3d>> perturbed;  // (contact index, offset)
};

const std::vector<Interference>& interferenceTable() {
  static const std::vector<Interference> table = {
      {"4: Y+1", {{3, {0.0, 1.0, 0.0}}}},
      {"3, 4: X-1, Y+1", {{2, {-1.0, 0.0, 0.0}}, {3, {0.0, 1.0, 0.0}}}},
      {"1, 3, 4: X+0.5Y+0.5, Y-1, X+1",
       {{0, {0.5, 0.5, 0.0}}, {2, {0.0, -1.0, 0.0}}, {3, {1.0, 0.0, 0.0}}}},
      {"1, 2, 3, 4: X+0.5Y+0.5, X+0.5Z-1, Y-1, X+1",
       {{0, {0.5, 0.5, 0.0}}, {1, {0.5, 0.0, -1.0}}, {2, {0.0, -1.0, 0.0}}, {3, {1.0, 0.0, 0.0}}}},
  };
  return table;
}

HandEyeProblem perturb(HandEyeProblem problem, const Interference& case_) {
  for (const auto& [contact, offset] : case_.perturbed) problem.contacts[contact].base_mm += offset;
  return problem;
}

std::vector<int> perturbedContacts(const Interference& case_) {
  std::vector<int> ids;
  for (const auto& p : case_.perturbed) ids.push_back(p.first);
  return ids;
}

}  // namespace

TEST_CASE("interference table: 1 or 2 of 4 contacts off by 1 mm move t by <= 0.03 mm and are named",
          "[calib][translation][interference]") {
  // The cell's marker and robot noise; exact touches, so that the only change is the perturbation.
  SyntheticScene scene = goodCellScene();
  scene.contact_sigma_mm = 0.0;
  for (const std::uint32_t seed : {11u, 12u, 13u}) {
    const HandEyeProblem problem = makeSyntheticProblem(scene, seed);
    const SolveResult clean = solveHandEye(problem);
    REQUIRE(clean.ok());
    REQUIRE(clean.outlier_contacts.empty());
    for (int i = 0; i < 2; ++i) {
      const Interference& c = interferenceTable()[i];
      const SolveResult r = solveHandEye(perturb(problem, c));
      INFO("seed " << seed << ", contacts " << c.name << ": " << r.message);
      REQUIRE(r.ok());
      CHECK((r.translation_mm - clean.translation_mm).norm() <= 0.03);
      CHECK(r.outlier_contacts == perturbedContacts(c));
      for (const int k : perturbedContacts(c)) {
        CHECK_FALSE(r.contacts[k].inlier);
        CHECK(r.contacts[k].disagreement_mm > 0.9);
      }
      CHECK(r.translation_redundant);
      CHECK_FALSE(r.best_effort);
    }
  }
}

TEST_CASE("interference table with the cell's touch noise: perturbed contacts are always named",
          "[calib][translation][interference]") {
  // Touch noise 0.03 mm per axis: leaving 1 (2) of 4 contacts out moves t by 0.0087 (0.015) mm
  // per axis RMS by statistics alone; measured over 100 draws against that.
  const SyntheticScene scene = goodCellScene();
  double sq[2] = {0.0, 0.0}, max[2] = {0.0, 0.0};
  const int draws = 100;
  for (int seed = 0; seed < draws; ++seed) {
    const HandEyeProblem problem = makeSyntheticProblem(scene, 1000 + seed);
    const SolveResult clean = solveHandEye(problem);
    REQUIRE(clean.ok());
    for (int i = 0; i < 2; ++i) {
      const Interference& c = interferenceTable()[i];
      const SolveResult r = solveHandEye(perturb(problem, c));
      INFO("seed " << seed << ", contacts " << c.name << ": " << r.message);
      REQUIRE(r.ok());
      CHECK(r.outlier_contacts == perturbedContacts(c));
      const double shift = (r.translation_mm - clean.translation_mm).norm();
      sq[i] += shift * shift;
      max[i] = std::max(max[i], shift);
    }
  }
  const double rms1 = std::sqrt(sq[0] / draws), rms2 = std::sqrt(sq[1] / draws);
  // Theory (3D RMS): sqrt(3 / 12) * 0.03 = 0.015 and sqrt(3 / 4) * 0.03 = 0.026 mm.
  CHECK(rms1 < 0.02);
  CHECK(rms2 < 0.034);
  CHECK(max[0] < 0.05);
  CHECK(max[1] < 0.1);
}

TEST_CASE("interference table: 3 or 4 of 4 contacts off stop with no_contact_consensus and a table",
          "[calib][translation][interference]") {
  const SyntheticScene scene = goodCellScene();
  const HandEyeProblem problem = makeSyntheticProblem(scene, 21);
  for (int i = 2; i < 4; ++i) {
    const Interference& c = interferenceTable()[i];
    const HandEyeProblem bad = perturb(problem, c);
    const SolveResult r = solveHandEye(bad);
    INFO("contacts " << c.name << ": " << r.message);
    CHECK(r.status == Status::no_contact_consensus);
    CHECK_FALSE(r.ok());
    CHECK(r.translation_mm.isZero());
    CHECK_FALSE(r.uncertainty.has_value());
    // The table: every contact, its disagreement, and that it agrees with no other.
    REQUIRE(r.contacts.size() == 4);
    for (int k = 0; k < 4; ++k) {
      CHECK(r.contacts[k].agrees_with == 0);
      CHECK(r.contacts[k].nearest_mm > 0.5);
      CHECK_FALSE(r.contacts[k].inlier);
      CHECK(r.message.find("contact " + std::to_string(k) + " (marker " +
                           std::to_string(bad.contacts[k].marker) + ")") != std::string::npos);
    }
    CHECK(r.message.find("no two of the 4 contacts agree") != std::string::npos);

    // The user may accept a best effort; the result says so.
    SolveOptions accept;
    accept.accept_best_effort = true;
    const SolveResult best = solveHandEye(bad, accept);
    REQUIRE(best.ok());
    CHECK(best.best_effort);
    CHECK_FALSE(best.translation_redundant);
    REQUIRE(best.uncertainty.has_value());
    CHECK(best.uncertainty->translation_mm.maxCoeff() > 0.1);  // honest about its spread
    CHECK_FALSE(best.warnings.empty());
    CHECK(best.warnings.back().message.find("best effort") != std::string::npos);

    // The published method returns a number without a word.
    SolveOptions paper;
    paper.method = Method::paper;
    const SolveResult published = solveHandEye(bad, paper);
    REQUIRE(published.ok());
    CHECK((published.translation_mm - scene.tool_t_sensor_mm).norm() > 0.3);
  }
}

TEST_CASE("one contact is the minimum: ok, with no redundancy said", "[calib][translation]") {
  SyntheticScene scene = goodCellScene(3, 60.0, 1);
  const HandEyeProblem problem = makeSyntheticProblem(scene, 31);
  const SolveResult r = solveHandEye(problem);
  INFO(r.message);
  REQUIRE(r.ok());
  CHECK_FALSE(r.translation_redundant);
  CHECK(r.contacts.size() == 1);
  CHECK(r.contacts[0].inlier);
  bool said = false;
  for (const std::string& w : r.warningMessages()) said |= w.find("no redundancy") != std::string::npos;
  CHECK(said);
  CHECK((r.translation_mm - scene.tool_t_sensor_mm).norm() < 0.15);
}

TEST_CASE("two contacts: agreeing ones are a consensus, disagreeing ones cannot be resolved",
          "[calib][translation]") {
  SyntheticScene scene = goodCellScene(3, 60.0, 2);
  HandEyeProblem problem = makeSyntheticProblem(scene, 41);
  const SolveResult agree = solveHandEye(problem);
  REQUIRE(agree.ok());
  CHECK(agree.translation_redundant);
  problem.contacts[1].base_mm.x() += 1.0;
  const SolveResult disagree = solveHandEye(problem);
  CHECK(disagree.status == Status::no_contact_consensus);
  CHECK(disagree.message.find("the 2 contacts disagree") != std::string::npos);
}

TEST_CASE("two groups of two agreeing contacts are ambiguous", "[calib][translation]") {
  HandEyeProblem problem = makeSyntheticProblem(goodCellScene(), 51);
  problem.contacts[2].base_mm.y() += 1.0;
  problem.contacts[3].base_mm.y() += 1.0;
  const SolveResult r = solveHandEye(problem);
  CHECK(r.status == Status::no_contact_consensus);
  CHECK(r.message.find("2 groups of 2 contacts agree") != std::string::npos);
}

TEST_CASE("a contact on a marker no capture sees is reported and left out", "[calib][translation]") {
  const SyntheticScene scene = goodCellScene();
  HandEyeProblem problem = makeSyntheticProblem(scene, 61);
  problem.contacts.push_back({999, Eigen::Vector3d(1, 2, 3)});
  const SolveResult r = solveHandEye(problem);
  REQUIRE(r.ok());
  CHECK(r.contacts.back().captures == 0);
  CHECK_FALSE(r.contacts.back().inlier);
  problem.contacts = {{999, Eigen::Vector3d(1, 2, 3)}};
  const SolveResult none = solveHandEye(problem);
  CHECK(none.status == Status::insufficient_data);
}

TEST_CASE("each contact gives an estimate in every capture where its marker is seen", "[calib][translation]") {
  const SyntheticScene scene = goodCellScene(4, 60.0, 4);
  HandEyeProblem problem = makeSyntheticProblem(scene, 71);
  // Contact 0's marker is not seen in capture 2.
  const int marker = problem.contacts[0].marker;
  problem.observations.erase(std::remove_if(problem.observations.begin(), problem.observations.end(),
                                            [&](const MarkerObservation& o) {
                                              return o.marker == marker && o.capture == 2;
                                            }),
                             problem.observations.end());
  const ObservationIndex index = indexObservations(problem);
  std::vector<double> weights(problem.observations.size(), 1.0);
  const auto estimates =
      estimateContactTranslations(problem, index, scene.tool_R_sensor, weights, NoiseModel{});
  REQUIRE(estimates.size() == 4);
  CHECK(estimates[0].per_capture.size() == 3);
  CHECK(estimates[1].per_capture.size() == 4);
  for (const auto& e : estimates) {
    CHECK(e.usable);
    CHECK((e.tool_t_sensor_mm - scene.tool_t_sensor_mm).norm() < 0.15);
    CHECK(e.spread_mm < 0.1);
  }
}

TEST_CASE("geometric median resists one far point", "[calib][translation]") {
  const std::vector<Eigen::Vector3d> points = {
      {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {100, 100, 0}};
  const auto m = geometricMedian(points);
  REQUIRE(m.has_value());
  CHECK(m->norm() < 1.6);
  CHECK_FALSE(geometricMedian({}).has_value());
}

TEST_CASE("touches noisier than their prior are not split into disagreeing groups, a 1 mm touch still is named",
          "[calib][translation][touch_noise]") {
  // Hand-jogged touches: 0.08 mm per axis against the default prior of 0.03, 6 contacts.
  SyntheticScene scene = goodCellScene(3, 60.0, 6);
  scene.contact_sigma_mm = 0.08;
  SolveOptions prior_only;
  prior_only.noise.contact_sigma_mm = 0.03;
  int split_before = 0, raised = 0, named = 0;
  std::vector<double> factors;
  const int draws = 40;
  for (int seed = 0; seed < draws; ++seed) {
    HandEyeProblem problem = makeSyntheticProblem(scene, 3000 + seed);
    problem.checks.clear();  // the contacts' consensus alone (the checks' gate has its own test)
    const SolveResult r = solveHandEye(problem, prior_only);
    INFO("seed " << seed << ": " << r.message);
    // Good data: a consensus of every contact (or all but one at the 4.5-sigma edge), never a refusal.
    REQUIRE(r.ok());
    CHECK(r.outlier_contacts.size() <= 1);
    // The same contacts tested against the prior alone (the raise turned off) split more often.
    ContactConsensus fixed = findContactConsensus(
        estimateContactTranslations(problem, indexObservations(problem), r.rotation,
                                    std::vector<double>(problem.observations.size(), 1.0), prior_only.noise),
        r.rotation, Eigen::Matrix3d::Zero(), ConsensusOptions{4.5, 0.03, 1.0});
    split_before += !fixed.found || !fixed.outliers.empty() ? 1 : 0;
    const ContactConsensus raised_consensus = findContactConsensus(
        estimateContactTranslations(problem, indexObservations(problem), r.rotation,
                                    std::vector<double>(problem.observations.size(), 1.0), prior_only.noise),
        r.rotation, Eigen::Matrix3d::Zero(), ConsensusOptions{4.5, 0.03, 3.0});
    CHECK(raised_consensus.touch_noise_factor >= 1.0);
    CHECK(raised_consensus.touch_noise_factor <= 3.0);
    raised += raised_consensus.touch_noise_factor > 1.0 ? 1 : 0;
    factors.push_back(raised_consensus.touch_noise_factor);
    // One touch 1 mm off among them: still named and left out (3x the prior is 0.09 mm).
    HandEyeProblem bad = problem;
    bad.contacts[2].base_mm.y() += 1.0;
    const SolveResult rb = solveHandEye(bad, prior_only);
    INFO("bad: " << rb.message);
    REQUIRE(rb.ok());
    named += rb.outlier_contacts == std::vector<int>{2} ? 1 : 0;
  }
  CHECK(raised >= draws / 2);
  CHECK(split_before > 0);
  CHECK(named == draws);
  // The raise finds the touches' real noise: 0.08 / 0.03 = 2.7x the prior (median over the draws;
  // one draw of 6 contacts scatters widely; each factor is at most 3, checked above).
  std::nth_element(factors.begin(), factors.begin() + draws / 2, factors.end());
  const double median_factor = factors[static_cast<std::size_t>(draws / 2)];
  INFO("median touch-noise factor " << median_factor);
  CHECK(median_factor > 2.0);
}
