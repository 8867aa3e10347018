#include "gantrycal/calib/eye_in_hand/refinement.h"

#include "eye_in_hand/model.h"

#include <ceres/autodiff_cost_function.h>
#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <Eigen/Geometry>

#include <memory>

namespace gantrycal::calib {
namespace {

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;

// Pair residual (refinement.h): k (B R dp + dr + d_b - d_a). Parameters: q (Eigen order
// x, y, z, w), d_a, d_b.
struct PairCost {
  PairCost(const detail::PairTerm& term, const Eigen::Matrix3d& base_R_tool)
      : sensor_delta(term.sensor_delta), robot_delta(term.robot_delta), base_R_tool(base_R_tool),
        inv_sigma(term.inv_sigma) {}
  template <typename T>
  bool operator()(const T* q, const T* d_a, const T* d_b, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> rotation(q);
    const Vec3<T> moved = base_R_tool.cast<T>() * (rotation * sensor_delta.cast<T>());
    Eigen::Map<Vec3<T>> r(residual);
    r = T(inv_sigma) * (moved + robot_delta.cast<T>() + Eigen::Map<const Vec3<T>>(d_b) -
                        Eigen::Map<const Vec3<T>>(d_a));
    return true;
  }
  Eigen::Vector3d sensor_delta, robot_delta;
  Eigen::Matrix3d base_R_tool;
  double inv_sigma;
};

// Contact residual: (B (R p + t) + robot_mean + sum_k alpha_k d_k - q) / s. Parameters: q, t,
// then d_k of each capture in term.capture_weights.
struct ContactCost {
  ContactCost(const detail::ContactTerm& term, const Eigen::Matrix3d& base_R_tool)
      : term(term), base_R_tool(base_R_tool) {}
  template <typename T>
  bool operator()(T const* const* parameters, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> rotation(parameters[0]);
    const Eigen::Map<const Vec3<T>> t(parameters[1]);
    Vec3<T> r = base_R_tool.cast<T>() * (rotation * term.sensor_mean.cast<T>() + t) +
                (term.robot_mean - term.base_q).cast<T>();
    for (std::size_t i = 0; i < term.capture_weights.size(); ++i) {
      r += T(term.capture_weights[i].second) * Eigen::Map<const Vec3<T>>(parameters[2 + i]);
    }
    Eigen::Map<Vec3<T>> out(residual);
    out = T(term.inv_sigma) * r;
    return true;
  }
  detail::ContactTerm term;
  Eigen::Matrix3d base_R_tool;
};

struct PriorCost {
  explicit PriorCost(double inv_sigma) : inv_sigma(inv_sigma) {}
  template <typename T>
  bool operator()(const T* d, T* residual) const {
    Eigen::Map<Vec3<T>> out(residual);
    out = T(inv_sigma) * Eigen::Map<const Vec3<T>>(d);
    return true;
  }
  double inv_sigma;
};

std::unique_ptr<ceres::LossFunction> makeLoss(RobustLoss loss, double c) {
  switch (loss) {
    case RobustLoss::none: return nullptr;
    case RobustLoss::huber: return std::make_unique<ceres::HuberLoss>(c);
    case RobustLoss::tukey: return std::make_unique<ceres::TukeyLoss>(c);
  }
  return nullptr;
}

// The terms of the joint model over the input's observations and contacts, and the loss threshold.
struct Terms {
  std::vector<detail::PairTerm> pairs;
  std::vector<detail::ContactTerm> contacts;
  double threshold = 1.0;
};

Terms buildTerms(const RefinementInput& in) {
  Terms terms;
  terms.pairs = detail::buildPairTerms(in.problem, in.index, in.use, in.noise.sensor_sigma_mm);
  terms.contacts = detail::buildContactTerms(in.problem, in.index, in.use, in.contacts, in.noise);
  terms.threshold = in.options.loss_threshold_sigma > 0.0 ? in.options.loss_threshold_sigma
                                                          : defaultLossThreshold(in.options.loss);
  return terms;
}

// Covariance of (theta, t) of the estimator chosen by in.options, at the given state.
std::optional<Matrix6d> covarianceAt(const RefinementInput& in, const Terms& terms,
                                     const Eigen::Matrix3d& tool_R_sensor, const Eigen::Vector3d& t,
                                     const std::vector<Eigen::Vector3d>& d) {
  const bool with_translation = !terms.contacts.empty();
  const auto active =
      detail::capturesInTerms(static_cast<int>(in.problem.robot_mm.size()), terms.pairs, terms.contacts);
  const detail::Linearisation at{in.problem.base_R_tool, tool_R_sensor, t, d,
                                 in.noise.robot_sigma_mm, in.options.loss, terms.threshold};
  if (with_translation && !in.options.contacts_inform_rotation) {
    return detail::separableCovariance(terms.pairs, terms.contacts, active, at);
  }
  const Eigen::MatrixXd normal = detail::normalMatrix(terms.pairs, terms.contacts, active, at, with_translation);
  const auto covariance = detail::marginalCovariance(normal, with_translation ? 6 : 3);
  if (!covariance) return std::nullopt;
  Matrix6d result = Matrix6d::Zero();
  if (with_translation) {
    result = *covariance;
  } else {
    result.topLeftCorner<3, 3>() = *covariance;
  }
  return result;
}

// Adds the residual blocks of the estimator (refinement.h) on the parameters q, t (joint only)
// and d to `ceres_problem`: robot priors, pairs, and with `joint` the contacts.
void addResiduals(const RefinementInput& in, const Terms& terms, bool joint, const std::vector<char>& active,
                  ceres::LossFunction* base_loss, Eigen::Quaterniond& q, Eigen::Vector3d& t,
                  std::vector<Eigen::Vector3d>& d, ceres::Problem& ceres_problem) {
  ceres_problem.AddParameterBlock(q.coeffs().data(), 4, new ceres::EigenQuaternionManifold);
  if (joint) ceres_problem.AddParameterBlock(t.data(), 3);
  for (int k = 0; k < in.index.captures; ++k) {
    if (!active[k]) continue;
    ceres_problem.AddParameterBlock(d[k].data(), 3);
    ceres_problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<PriorCost, 3, 3>(new PriorCost(1.0 / in.noise.robot_sigma_mm)),
        nullptr, d[k].data());
  }
  for (const detail::PairTerm& p : terms.pairs) {
    ceres_problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<PairCost, 3, 4, 3, 3>(new PairCost(p, in.problem.base_R_tool)),
        new ceres::ScaledLoss(base_loss, p.scale, ceres::DO_NOT_TAKE_OWNERSHIP),
        q.coeffs().data(), d[p.capture_a].data(), d[p.capture_b].data());
  }
  if (!joint) return;
  for (const detail::ContactTerm& c : terms.contacts) {
    auto* cost = new ceres::DynamicAutoDiffCostFunction<ContactCost, 4>(
        new ContactCost(c, in.problem.base_R_tool));
    std::vector<double*> blocks = {q.coeffs().data(), t.data()};
    cost->AddParameterBlock(4);
    cost->AddParameterBlock(3);
    for (const auto& cw : c.capture_weights) {
      cost->AddParameterBlock(3);
      blocks.push_back(d[cw.first].data());
    }
    cost->SetNumResiduals(3);
    ceres_problem.AddResidualBlock(
        cost, new ceres::ScaledLoss(base_loss, 1.0, ceres::DO_NOT_TAKE_OWNERSHIP), blocks);
  }
}

}  // namespace

std::optional<Refinement> refineHandEye(const RefinementInput& input) {
  const Terms terms = buildTerms(input);
  const bool with_translation = !terms.contacts.empty();
  // Two-stage: the Ceres problem holds the pairs and priors only; t follows by least squares.
  const bool joint = with_translation && input.options.contacts_inform_rotation;
  const auto active = detail::capturesInTerms(input.index.captures, terms.pairs,
                                              joint ? terms.contacts : std::vector<detail::ContactTerm>{});
  if (terms.pairs.empty()) return std::nullopt;

  Eigen::Quaterniond q(input.tool_R_sensor);
  q.normalize();
  Eigen::Vector3d t = input.tool_t_sensor_mm;
  std::vector<Eigen::Vector3d> d(input.index.captures, Eigen::Vector3d::Zero());

  // Declared before the problem, so that it outlives it (the problem does not own it).
  const std::unique_ptr<ceres::LossFunction> base_loss = makeLoss(input.options.loss, terms.threshold);
  ceres::Problem::Options problem_options;
  problem_options.enable_fast_removal = false;
  ceres::Problem ceres_problem(problem_options);
  addResiduals(input, terms, joint, active, base_loss.get(), q, t, d, ceres_problem);

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;  // whitened: well conditioned
  solver_options.max_num_iterations = input.options.max_iterations;
  solver_options.function_tolerance = 1e-14;
  solver_options.gradient_tolerance = 1e-14;
  solver_options.parameter_tolerance = 1e-13;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  solver_options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &ceres_problem, &summary);
  if (!summary.IsSolutionUsable()) return std::nullopt;

  Refinement result;
  q.normalize();
  result.tool_R_sensor = q.toRotationMatrix();
  if (with_translation && !joint) {
    t = detail::contactTranslation(terms.contacts, input.problem.base_R_tool, result.tool_R_sensor, d);
  }
  result.tool_t_sensor_mm = t;
  result.translation_estimated = with_translation;
  result.robot_correction_mm = d;
  result.iterations = static_cast<int>(summary.iterations.size());
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  result.converged = summary.termination_type == ceres::CONVERGENCE;

  const auto covariance = covarianceAt(input, terms, result.tool_R_sensor, t, d);
  if (!covariance) return std::nullopt;
  result.covariance = *covariance;
  return result;
}

std::optional<Matrix6d> handEyeCovariance(const RefinementInput& input) {
  const Terms terms = buildTerms(input);
  if (terms.pairs.empty()) return std::nullopt;
  return covarianceAt(input, terms, input.tool_R_sensor, input.tool_t_sensor_mm, {});
}

std::optional<Eigen::Matrix3d> displacementRotationCovariance(const HandEyeProblem& problem,
                                                              const ObservationIndex& index,
                                                              const std::vector<char>& use,
                                                              const Eigen::Matrix3d& tool_R_sensor,
                                                              const NoiseModel& noise) {
  const auto pairs = detail::buildPairTerms(problem, index, use, noise.sensor_sigma_mm);
  if (pairs.empty()) return std::nullopt;
  const auto active = detail::capturesInTerms(index.captures, pairs, {});
  const detail::Linearisation at{problem.base_R_tool, tool_R_sensor, Eigen::Vector3d::Zero(), {},
                                 noise.robot_sigma_mm, RobustLoss::none, 1.0};
  const Eigen::MatrixXd normal = detail::normalMatrix(pairs, {}, active, at, false);
  const auto covariance = detail::marginalCovariance(normal, 3);
  if (!covariance) return std::nullopt;
  return Eigen::Matrix3d(*covariance);
}

}  // namespace gantrycal::calib
