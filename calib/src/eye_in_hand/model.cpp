#include "eye_in_hand/model.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <cmath>

namespace gantrycal::calib::detail {

std::vector<PairTerm> buildPairTerms(const HandEyeProblem& problem, const ObservationIndex& index,
                                     const std::vector<char>& use, double sensor_sigma_mm) {
  const auto& obs = problem.observations;
  std::vector<PairTerm> terms;
  terms.reserve(obs.size() * 2);
  for (const MarkerTrack& track : index.tracks) {
    double w_sum = 0.0;
    int count = 0;
    for (int i = track.begin; i < track.end; ++i) {
      const int o = index.order[i];
      if (!use[o]) continue;
      w_sum += obs[o].weight;
      ++count;
    }
    if (count < 2) continue;
    forEachUsedPair(track, index, use, [&](int a, int b) {
      PairTerm t;
      t.capture_a = obs[a].capture;
      t.capture_b = obs[b].capture;
      t.sensor_delta = obs[b].sensor_mm - obs[a].sensor_mm;
      t.robot_delta = problem.robot_mm[t.capture_b] - problem.robot_mm[t.capture_a];
      t.inv_sigma = 1.0 / (sensor_sigma_mm * std::sqrt(1.0 / obs[a].weight + 1.0 / obs[b].weight));
      t.scale = (obs[a].weight + obs[b].weight) / w_sum;
      terms.push_back(t);
    });
  }
  return terms;
}

std::vector<ContactTerm> buildContactTerms(const HandEyeProblem& problem,
                                           const ObservationIndex& index,
                                           const std::vector<char>& use,
                                           const std::vector<int>& contacts,
                                           const NoiseModel& noise) {
  const auto& obs = problem.observations;
  std::vector<ContactTerm> terms;
  for (const int c : contacts) {
    const TouchedMarker& contact = problem.contacts[c];
    const MarkerTrack* track = index.find(contact.marker);
    if (track == nullptr) continue;
    ContactTerm t;
    t.contact = c;
    t.base_q = contact.base_mm;
    double w_sum = 0.0;
    for (int i = track->begin; i < track->end; ++i) {
      const int o = index.order[i];
      if (!use[o]) continue;
      const double w = obs[o].weight;
      w_sum += w;
      t.sensor_mean += w * obs[o].sensor_mm;
      t.robot_mean += w * problem.robot_mm[obs[o].capture];
      t.capture_weights.emplace_back(obs[o].capture, w);
    }
    if (!(w_sum > 0.0)) continue;
    t.sensor_mean /= w_sum;
    t.robot_mean /= w_sum;
    for (auto& cw : t.capture_weights) cw.second /= w_sum;
    // The marker's base position eliminated: contact noise plus its mean's sensor noise (the
    // robot's part is modelled by the d_k).
    const double s = noise.sensor_sigma_mm;
    t.inv_sigma = 1.0 / std::sqrt(noise.contact_sigma_mm * noise.contact_sigma_mm +
                                  extraTouchVariance(problem.contact_covariance_mm2, static_cast<std::size_t>(c)) +
                                  s * s / w_sum);
    terms.push_back(std::move(t));
  }
  return terms;
}

std::vector<char> capturesInTerms(int captures, const std::vector<PairTerm>& pairs,
                                  const std::vector<ContactTerm>& contacts) {
  std::vector<char> active(captures, 0);
  for (const PairTerm& p : pairs) active[p.capture_a] = active[p.capture_b] = 1;
  for (const ContactTerm& c : contacts) {
    for (const auto& cw : c.capture_weights) active[cw.first] = 1;
  }
  return active;
}

Eigen::MatrixXd normalMatrix(const std::vector<PairTerm>& pairs, const std::vector<ContactTerm>& contacts,
                             const std::vector<char>& active, const Linearisation& at, bool with_translation) {
  const Eigen::Matrix3d& base_R_tool = at.base_R_tool;
  const Eigen::Matrix3d& tool_R_sensor = at.tool_R_sensor;
  const std::vector<Eigen::Vector3d>& robot_correction = at.robot_correction;
  const int captures = static_cast<int>(active.size());
  std::vector<int> column(captures, -1);
  int size = with_translation ? 6 : 3;
  for (int k = 0; k < captures; ++k) {
    if (active[k]) {
      column[k] = size;
      size += 3;
    }
  }
  Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(size, size);
  const Eigen::Matrix3d identity = Eigen::Matrix3d::Identity();
  auto correction = [&](int k) -> Eigen::Vector3d {
    return robot_correction.empty() ? Eigen::Vector3d::Zero() : robot_correction[k];
  };

  // Pairs: J_theta = -k B [v]x with v = R dp, J_db = k I, J_da = -k I (R = exp([theta]x) R_hat).
  // With w' = scale rho' k^2 and B orthonormal, a pair adds w' (|v|^2 I - v v^T) to
  // (theta, theta), w' [v]x B^T to (theta, b), minus that to (theta, a), and +-w' I to the
  // (a, b) blocks: accumulated per pair of captures in fixed-size sums, then placed.
  struct Accumulator {
    double w = 0.0;
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    Eigen::Matrix3d q = Eigen::Matrix3d::Zero();
  };
  std::vector<Accumulator> acc(static_cast<std::size_t>(captures) * captures);
  for (const PairTerm& p : pairs) {
    const Eigen::Vector3d v = tool_R_sensor * p.sensor_delta;
    const Eigen::Vector3d r = p.inv_sigma * (base_R_tool * v + p.robot_delta +
                                             correction(p.capture_b) - correction(p.capture_a));
    const double w = p.scale * robustWeight(at.loss, r.norm(), at.loss_threshold_sigma) * p.inv_sigma * p.inv_sigma;
    Accumulator& a = acc[static_cast<std::size_t>(p.capture_a) * captures + p.capture_b];
    a.w += w;
    a.v += w * v;
    a.q += w * (v.squaredNorm() * identity - v * v.transpose());
  }
  for (int ca = 0; ca < captures; ++ca) {
    for (int cb = 0; cb < captures; ++cb) {
      const Accumulator& a = acc[static_cast<std::size_t>(ca) * captures + cb];
      if (a.w == 0.0) continue;
      const int ia = column[ca], ib = column[cb];
      const Eigen::Matrix3d cross = skew(a.v) * base_R_tool.transpose();
      normal.block<3, 3>(0, 0) += a.q;
      normal.block<3, 3>(0, ib) += cross;
      normal.block<3, 3>(0, ia) -= cross;
      normal.block<3, 3>(ib, ib) += a.w * identity;
      normal.block<3, 3>(ia, ia) += a.w * identity;
      normal.block<3, 3>(ia, ib) -= a.w * identity;
      normal.block<3, 3>(ib, ia) -= a.w * identity;
    }
  }
  // Contacts: J_theta = -B [R p]x / s, J_t = B / s, J_dk = alpha_k I / s.
  if (with_translation) {
    for (const ContactTerm& c : contacts) {
      const Eigen::Vector3d rotated = tool_R_sensor * c.sensor_mean;
      Eigen::Vector3d r = base_R_tool * (rotated + at.tool_t_sensor) + c.robot_mean - c.base_q;
      for (const auto& [k, alpha] : c.capture_weights) r += alpha * correction(k);
      r *= c.inv_sigma;
      const double w = robustWeight(at.loss, r.norm(), at.loss_threshold_sigma) * c.inv_sigma * c.inv_sigma;
      Eigen::MatrixXd j = Eigen::MatrixXd::Zero(3, size);
      j.block<3, 3>(0, 0) = -base_R_tool * skew(rotated);
      j.block<3, 3>(0, 3) = base_R_tool;
      for (const auto& [k, alpha] : c.capture_weights) j.block<3, 3>(0, column[k]) += alpha * identity;
      normal.noalias() += w * j.transpose() * j;
    }
  }
  // Robot priors d_k / sigma_r.
  const double prior = 1.0 / (at.robot_sigma_mm * at.robot_sigma_mm);
  for (int k = 0; k < captures; ++k) {
    if (column[k] >= 0) normal.block<3, 3>(column[k], column[k]) += prior * identity;
  }
  // The pair terms filled only the upper/lower blocks symmetric by construction above.
  normal.block(3, 0, size - 3, 3) = normal.block(0, 3, 3, size - 3).transpose();
  return normal;
}

std::optional<Eigen::MatrixXd> marginalCovariance(const Eigen::MatrixXd& normal, int size) {
  const int n = static_cast<int>(normal.rows());
  const int rest = n - size;
  Eigen::MatrixXd schur = normal.topLeftCorner(size, size);
  if (rest > 0) {
    // The nuisance block (robot errors, with their priors) is positive definite.
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(normal.bottomRightCorner(rest, rest));
    if (ldlt.info() != Eigen::Success) return std::nullopt;
    schur -= normal.topRightCorner(size, rest) * ldlt.solve(normal.bottomLeftCorner(rest, size));
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(schur);
  if (eig.info() != Eigen::Success) return std::nullopt;
  const Eigen::VectorXd& values = eig.eigenvalues();
  if (!(values(0) > 1e-12 * std::max(values(size - 1), 1e-300))) return std::nullopt;
  return Eigen::MatrixXd(eig.eigenvectors() * values.cwiseInverse().asDiagonal() *
                         eig.eigenvectors().transpose());
}

std::optional<Eigen::Matrix<double, 6, 6>> separableCovariance(const std::vector<PairTerm>& pairs,
                                                               const std::vector<ContactTerm>& contacts,
                                                               const std::vector<char>& active,
                                                               const Linearisation& at) {
  const Eigen::Matrix3d& base_R_tool = at.base_R_tool;
  const Eigen::Matrix3d& tool_R_sensor = at.tool_R_sensor;
  const std::vector<Eigen::Vector3d>& robot_correction = at.robot_correction;
  // Stage 1: x = (theta, d) over the captures in the pairs.
  std::vector<char> pair_active(active.size(), 0);
  for (const PairTerm& p : pairs) pair_active[p.capture_a] = pair_active[p.capture_b] = 1;
  const Eigen::MatrixXd h1 = normalMatrix(pairs, {}, pair_active, at, false);
  const int size = static_cast<int>(h1.rows());
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(h1);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return std::nullopt;
  const Eigen::MatrixXd cov_x = ldlt.solve(Eigen::MatrixXd::Identity(size, size));
  std::vector<int> column(active.size(), -1);
  for (std::size_t k = 0, c = 3; k < active.size(); ++k) {
    if (pair_active[k]) {
      column[k] = static_cast<int>(c);
      c += 3;
    }
  }
  // Stage 2: H2 = sum w J_t^T J_t, A = sum w J_t^T J_x.
  Eigen::Matrix3d h2 = Eigen::Matrix3d::Zero();
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(3, size);
  for (const ContactTerm& c : contacts) {
    const Eigen::Vector3d rotated = tool_R_sensor * c.sensor_mean;
    Eigen::Vector3d r = base_R_tool * (rotated + at.tool_t_sensor) + c.robot_mean - c.base_q;
    for (const auto& [k, alpha] : c.capture_weights) {
      if (!robot_correction.empty()) r += alpha * robot_correction[k];
    }
    r *= c.inv_sigma;
    const double w = robustWeight(at.loss, r.norm(), at.loss_threshold_sigma) * c.inv_sigma * c.inv_sigma;
    const Eigen::Matrix3d jt = base_R_tool;
    h2 += w * jt.transpose() * jt;
    a.leftCols<3>() += w * jt.transpose() * (-base_R_tool * skew(rotated));
    for (const auto& [k, alpha] : c.capture_weights) {
      if (column[k] >= 0) a.block<3, 3>(0, column[k]) += w * alpha * jt.transpose();
    }
  }
  const Eigen::LDLT<Eigen::Matrix3d> h2_ldlt(h2);
  if (h2_ldlt.info() != Eigen::Success || !(h2_ldlt.vectorD().minCoeff() > 0.0)) return std::nullopt;
  const Eigen::Matrix3d h2_inv = h2_ldlt.solve(Eigen::Matrix3d::Identity());
  const Eigen::MatrixXd l = h2_inv * a;
  Eigen::Matrix<double, 6, 6> cov;
  cov.topLeftCorner<3, 3>() = cov_x.topLeftCorner(3, 3);
  cov.block<3, 3>(0, 3) = -cov_x.topRows(3) * l.transpose();
  cov.block<3, 3>(3, 0) = cov.block<3, 3>(0, 3).transpose();
  cov.bottomRightCorner<3, 3>() = h2_inv + l * cov_x * l.transpose();
  return cov;
}

Eigen::Vector3d contactTranslation(const std::vector<ContactTerm>& contacts,
                                   const Eigen::Matrix3d& base_R_tool,
                                   const Eigen::Matrix3d& tool_R_sensor,
                                   const std::vector<Eigen::Vector3d>& robot_correction) {
  // Residual B (R p + t) + robot_mean + sum alpha d - q is linear in t with Jacobian B:
  // t = B^T sum w (q - robot_mean - sum alpha d - B R p) / sum w.
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double w_sum = 0.0;
  for (const ContactTerm& c : contacts) {
    Eigen::Vector3d base = c.base_q - c.robot_mean - base_R_tool * (tool_R_sensor * c.sensor_mean);
    for (const auto& [k, alpha] : c.capture_weights) {
      if (!robot_correction.empty()) base -= alpha * robot_correction[k];
    }
    const double w = c.inv_sigma * c.inv_sigma;
    sum += w * base;
    w_sum += w;
  }
  return base_R_tool.transpose() * sum / w_sum;
}

}  // namespace gantrycal::calib::detail
