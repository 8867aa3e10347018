#include "gantrycal/calib/eye_in_hand/translation.h"

#include "common/procrustes.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace gantrycal::calib {
namespace {

using detail::skew;

// Mahalanobis distance between two contacts' estimates. Their difference has the covariance
// (s_c^2 + s_d^2) I + L Sigma_theta L^T: with R_true = exp([theta]x) R, (4) errs by
// -[R p]x theta, so the difference of two contacts by -[R (p_c - p_d)]x theta =: L theta.
double mahalanobis(const Eigen::Vector3d& diff, double var_sum, const Eigen::Vector3d& lever,
                   const Eigen::Matrix3d& rotation_covariance) {
  const Eigen::Matrix3d l = skew(lever);
  const Eigen::Matrix3d cov =
      var_sum * Eigen::Matrix3d::Identity() + l * rotation_covariance * l.transpose();
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(cov);
  return std::sqrt(std::max(0.0, diff.dot(ldlt.solve(diff))));
}

int popcount(std::uint64_t x) { return __builtin_popcountll(x); }

// Bron-Kerbosch with pivoting: every maximal clique; keeps the largest and how many there are.
void largestCliques(std::uint64_t r, std::uint64_t p, std::uint64_t x,
                    const std::vector<std::uint64_t>& adjacent, int& best,
                    std::vector<std::uint64_t>& best_sets) {
  if (p == 0 && x == 0) {
    const int size = popcount(r);
    if (size > best) {
      best = size;
      best_sets.assign(1, r);
    } else if (size == best) {
      best_sets.push_back(r);
    }
    return;
  }
  if (popcount(r) + popcount(p) < best) return;
  int pivot = -1, pivot_degree = -1;
  for (std::uint64_t px = p | x; px != 0; px &= px - 1) {
    const int u = __builtin_ctzll(px);
    const int degree = popcount(p & adjacent[u]);
    if (degree > pivot_degree) {
      pivot = u;
      pivot_degree = degree;
    }
  }
  for (std::uint64_t candidates = p & ~adjacent[pivot]; candidates != 0;
       candidates &= candidates - 1) {
    const int v = __builtin_ctzll(candidates);
    const std::uint64_t bit = std::uint64_t{1} << v;
    largestCliques(r | bit, p & adjacent[v], x & adjacent[v], adjacent, best, best_sets);
    p &= ~bit;
    x |= bit;
  }
}

}  // namespace

std::vector<ContactEstimate> estimateContactTranslations(const HandEyeProblem& problem,
                                                         const ObservationIndex& index,
                                                         const Eigen::Matrix3d& tool_R_sensor,
                                                         const std::vector<double>& weights,
                                                         const NoiseModel& noise) {
  const auto& obs = problem.observations;
  const Eigen::Matrix3d tool_R_base = problem.base_R_tool.transpose();
  std::vector<ContactEstimate> estimates(problem.contacts.size());
  for (std::size_t c = 0; c < problem.contacts.size(); ++c) {
    const TouchedMarker& contact = problem.contacts[c];
    ContactEstimate& e = estimates[c];
    e.contact = static_cast<int>(c);
    e.marker = contact.marker;
    const MarkerTrack* track = index.find(contact.marker);
    if (track == nullptr) continue;
    double w_sum = 0.0, sensor_factor = 0.0, robot_factor = 0.0;
    for (int i = track->begin; i < track->end; ++i) {
      const int o = index.order[i];
      const double w = weights[o];
      if (!(w > 0.0)) continue;
      const Eigen::Vector3d& robot = problem.robot_mm[obs[o].capture];
      // (4): t_ck = base_R_tool^T (base_q - robot_k) - R sensor_p_k
      const Eigen::Vector3d t = tool_R_base * (contact.base_mm - robot) - tool_R_sensor * obs[o].sensor_mm;
      e.per_capture.push_back({obs[o].capture, t});
      e.tool_t_sensor_mm += w * t;
      e.sensor_mean_mm += w * obs[o].sensor_mm;
      e.robot_mean_mm += w * robot;
      w_sum += w;
      sensor_factor += w * w / obs[o].weight;
      robot_factor += w * w;
    }
    if (!(w_sum > 0.0)) continue;
    e.usable = true;
    e.weight_sum = w_sum;
    e.tool_t_sensor_mm /= w_sum;
    e.sensor_mean_mm /= w_sum;
    e.robot_mean_mm /= w_sum;
    for (const CaptureTranslation& ct : e.per_capture) {
      e.spread_mm = std::max(e.spread_mm, (ct.tool_t_sensor_mm - e.tool_t_sensor_mm).norm());
    }
    const double s = noise.sensor_sigma_mm, r = noise.robot_sigma_mm, q = noise.contact_sigma_mm;
    e.sigma_mm = std::sqrt(q * q + extraTouchVariance(problem.contact_covariance_mm2, c) +
                           s * s * sensor_factor / (w_sum * w_sum) + r * r * robot_factor / (w_sum * w_sum));
  }
  return estimates;
}

Eigen::Vector3d combineContactTranslations(const std::vector<ContactEstimate>& estimates,
                                           const std::vector<int>& contacts) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double w_sum = 0.0;
  for (const int c : contacts) {
    const ContactEstimate& e = estimates[c];
    const double w = 1.0 / (e.sigma_mm * e.sigma_mm);
    sum += w * e.tool_t_sensor_mm;
    w_sum += w;
  }
  return w_sum > 0.0 ? Eigen::Vector3d(sum / w_sum) : Eigen::Vector3d::Zero();
}

namespace {

/// What the consensus steps share: the usable contacts (at most 64, one bit each) and the
/// rotation's uncertainty that couples their estimates.
struct ConsensusInput {
  const std::vector<ContactEstimate>& estimates;
  const std::vector<int>& usable;
  const Eigen::Matrix3d& tool_R_sensor;
  const Eigen::Matrix3d& rotation_covariance;
  int size() const { return static_cast<int>(usable.size()); }
  const ContactEstimate& operator[](int i) const { return estimates[usable[i]]; }
};

/// Mahalanobis distances between the usable contacts; `extra_var` is added to each contact's
/// variance per axis (the touch noise above its prior).
Eigen::MatrixXd pairDistances(const ConsensusInput& in, double extra_var) {
  const int m = in.size();
  Eigen::MatrixXd z = Eigen::MatrixXd::Zero(m, m);
  for (int i = 0; i < m; ++i) {
    for (int j = i + 1; j < m; ++j) {
      z(i, j) = z(j, i) = mahalanobis(in[i].tool_t_sensor_mm - in[j].tool_t_sensor_mm,
                                      in[i].sigma_mm * in[i].sigma_mm + in[j].sigma_mm * in[j].sigma_mm + 2.0 * extra_var,
                                      in.tool_R_sensor * (in[i].sensor_mean_mm - in[j].sensor_mean_mm),
                                      in.rotation_covariance);
    }
  }
  return z;
}

/// The contacts' robust scatter: the median over contacts of each one's median squared distance
/// to the others (the median of medians ignores one bad contact among 4).
double medianScatter(const Eigen::MatrixXd& z) {
  const int m = static_cast<int>(z.rows());
  std::vector<double> per_contact;
  for (int i = 0; i < m; ++i) {
    std::vector<double> z2;
    for (int j = 0; j < m; ++j) {
      if (j != i) z2.push_back(z(i, j) * z(i, j));
    }
    std::nth_element(z2.begin(), z2.begin() + static_cast<std::ptrdiff_t>(z2.size() / 2), z2.end());
    per_contact.push_back(z2[z2.size() / 2]);
  }
  std::nth_element(per_contact.begin(), per_contact.begin() + static_cast<std::ptrdiff_t>(per_contact.size() / 2),
                   per_contact.end());
  return per_contact[per_contact.size() / 2];
}

/// Touches somewhat worse than their prior (a hand-jogged TCP) must not split good contacts
/// into "disagreeing" groups: with >= 4 contacts the touch noise is raised, in steps up to
/// max_scatter_factor times the prior, until the contacts' robust scatter is what it predicts
/// (medianScatter at most chi-square(3)'s median 2.366). Only the touch noise is raised, at most
/// 3x: a gross touch (~1 mm against 0.03) still stands out. Returns the factor (1: not raised)
/// and leaves the distances it gives in `z`.
double raiseTouchNoise(const ConsensusInput& in, const ConsensusOptions& options, Eigen::MatrixXd& z) {
  const double q = options.contact_sigma_mm;
  double factor = 1.0;
  if (in.size() < 4 || !(q > 0.0) || !(options.max_scatter_factor > 1.0)) return factor;
  constexpr int kSteps = 16;
  for (int step = 1; step <= kSteps && medianScatter(z) > 2.366; ++step) {
    factor = 1.0 + (options.max_scatter_factor - 1.0) * step / kSteps;
    z = pairDistances(in, (factor * factor - 1.0) * q * q);
  }
  return factor;
}

/// Fills the n x n tables of `result` for the usable contacts and returns the "agree" graph
/// (bit j of entry i: usable[i] and usable[j] within threshold_sigma).
std::vector<std::uint64_t> agreeGraph(const ConsensusInput& in, const Eigen::MatrixXd& z, double threshold_sigma,
                                      ContactConsensus& result) {
  const int m = in.size();
  std::vector<std::uint64_t> adjacent(m, 0);
  for (int i = 0; i < m; ++i) {
    const int a = in.usable[i];
    result.distance_mm(a, a) = 0.0;
    result.distance_sigma(a, a) = 0.0;
    for (int j = i + 1; j < m; ++j) {
      const int b = in.usable[j];
      result.distance_mm(a, b) = result.distance_mm(b, a) = (in[i].tool_t_sensor_mm - in[j].tool_t_sensor_mm).norm();
      result.distance_sigma(a, b) = result.distance_sigma(b, a) = z(i, j);
      if (z(i, j) <= threshold_sigma) {
        adjacent[i] |= std::uint64_t{1} << j;
        adjacent[j] |= std::uint64_t{1} << i;
      }
    }
  }
  return adjacent;
}

/// Contacts outside the clique `member` that still agree with its combined estimate join it
/// (a chain near the threshold): one pass, against the clique's estimate; they are marked 2.
void joinClique(const ConsensusInput& in, double extra_var, double threshold_sigma, std::vector<char>& member) {
  const int m = in.size();
  std::vector<int> clique;
  for (int i = 0; i < m; ++i) {
    if (member[i]) clique.push_back(in.usable[i]);
  }
  const Eigen::Vector3d clique_t = combineContactTranslations(in.estimates, clique);
  double clique_info = 0.0;
  Eigen::Vector3d clique_p = Eigen::Vector3d::Zero();
  for (const int c : clique) {
    const double w = 1.0 / (in.estimates[c].sigma_mm * in.estimates[c].sigma_mm);
    clique_info += w;
    clique_p += w * in.estimates[c].sensor_mean_mm;
  }
  clique_p /= clique_info;
  for (int i = 0; i < m; ++i) {
    if (member[i]) continue;
    const ContactEstimate& e = in[i];
    const double joins = mahalanobis(e.tool_t_sensor_mm - clique_t, e.sigma_mm * e.sigma_mm + extra_var + 1.0 / clique_info,
                                     in.tool_R_sensor * (e.sensor_mean_mm - clique_p), in.rotation_covariance);
    if (joins <= threshold_sigma) member[i] = 2;
  }
}

}  // namespace

ContactConsensus findContactConsensus(const std::vector<ContactEstimate>& estimates,
                                      const Eigen::Matrix3d& tool_R_sensor,
                                      const Eigen::Matrix3d& tool_rotation_covariance,
                                      const ConsensusOptions& options) {
  const int n = static_cast<int>(estimates.size());
  ContactConsensus result;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  result.distance_mm = Eigen::MatrixXd::Constant(n, n, nan);
  result.distance_sigma = Eigen::MatrixXd::Constant(n, n, nan);

  std::vector<int> usable;
  for (int c = 0; c < n; ++c) {
    if (estimates[c].usable) usable.push_back(c);
  }
  const int m = static_cast<int>(usable.size());
  if (m == 0 || m > 64) return result;
  const ConsensusInput in{estimates, usable, tool_R_sensor, tool_rotation_covariance};

  Eigen::MatrixXd z = pairDistances(in, 0.0);
  result.touch_noise_factor = raiseTouchNoise(in, options, z);
  const double q = options.contact_sigma_mm;
  const double extra_var = (result.touch_noise_factor * result.touch_noise_factor - 1.0) * q * q;
  const std::vector<std::uint64_t> adjacent = agreeGraph(in, z, options.threshold_sigma, result);

  int best = 0;
  std::vector<std::uint64_t> best_sets;
  const std::uint64_t all = m == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << m) - 1;
  largestCliques(0, all, 0, adjacent, best, best_sets);
  result.largest_agreeing = best;
  result.groups_of_that_size = static_cast<int>(best_sets.size());

  // One contact is the minimum: it is its own consensus (with no redundancy).
  const bool single = m == 1;
  if (!single && best < 2) return result;
  // Several largest sets that share at least two contacts are one group whose edge members sit
  // near the threshold (e.g. {1, 2, 3} and {2, 3, 4} when only 1 and 4 are a little too far
  // apart): their common core is the consensus, and the others may join it below. Largest sets
  // that share fewer than two contacts say different things: no consensus.
  std::uint64_t core = best_sets.empty() ? 0 : best_sets[0];
  for (const std::uint64_t set : best_sets) core &= set;
  if (!single && __builtin_popcountll(core) < 2) return result;

  std::vector<char> member(m, 0);
  for (int i = 0; i < m; ++i) member[i] = (core >> i) & 1;
  joinClique(in, extra_var, options.threshold_sigma, member);
  result.found = true;
  for (int i = 0; i < m; ++i) {
    (member[i] ? result.inliers : result.outliers).push_back(usable[i]);
  }
  result.tool_t_sensor_mm = combineContactTranslations(estimates, result.inliers);
  return result;
}

std::optional<Eigen::Vector3d> geometricMedian(const std::vector<Eigen::Vector3d>& points,
                                               int max_iterations, double tolerance_mm) {
  if (points.empty()) return std::nullopt;
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  for (const auto& p : points) x += p;
  x /= static_cast<double>(points.size());
  for (int it = 0; it < max_iterations; ++it) {
    Eigen::Vector3d num = Eigen::Vector3d::Zero();
    double den = 0.0;
    for (const auto& p : points) {
      const double d = (p - x).norm();
      if (d < 1e-12) return x;  // on a data point: Weiszfeld's fixed point there
      num += p / d;
      den += 1.0 / d;
    }
    const Eigen::Vector3d next = num / den;
    const double step = (next - x).norm();
    x = next;
    if (step < tolerance_mm) return x;
  }
  return std::nullopt;
}

}  // namespace gantrycal::calib
