#include "gantrycal/calib/refinement.h"

#include "model.h"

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

// Covariance of (theta, t) of the estimator chosen by options, at the given state.
std::optional<Matrix6d> covarianceAt(const HandEyeProblem& problem,
                                     const std::vector<detail::PairTerm>& pairs,
                                     const std::vector<detail::ContactTerm>& contact_terms,
                                     const Eigen::Matrix3d& tool_R_sensor, const Eigen::Vector3d& t,
                                     const std::vector<Eigen::Vector3d>& d, const NoiseModel& noise,
                                     const RefineOptions& options, double threshold) {
  const bool with_translation = !contact_terms.empty();
  const auto active = detail::capturesInTerms(static_cast<int>(problem.robot_mm.size()), pairs, contact_terms);
  if (with_translation && !options.contacts_inform_rotation) {
    return detail::separableCovariance(pairs, contact_terms, active, problem.base_R_tool, tool_R_sensor, t, d,
                                       noise.robot_sigma_mm, options.loss, threshold);
  }
  const Eigen::MatrixXd normal =
      detail::normalMatrix(pairs, contact_terms, active, problem.base_R_tool, tool_R_sensor, t, d,
                           noise.robot_sigma_mm, with_translation, options.loss, threshold);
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

}  // namespace

std::optional<Refinement> refineHandEye(const HandEyeProblem& problem,
                                        const ObservationIndex& index,
                                        const std::vector<char>& use,
                                        const std::vector<int>& contacts,
                                        const Eigen::Matrix3d& tool_R_sensor,
                                        const Eigen::Vector3d& tool_t_sensor_mm,
                                        const NoiseModel& noise, const RefineOptions& options) {
  const auto pairs = detail::buildPairTerms(problem, index, use, noise.sensor_sigma_mm);
  const auto contact_terms = detail::buildContactTerms(problem, index, use, contacts, noise);
  const bool with_translation = !contact_terms.empty();
  // Two-stage: the Ceres problem holds the pairs and priors only; t follows by least squares.
  const bool joint = with_translation && options.contacts_inform_rotation;
  const auto active = detail::capturesInTerms(index.captures, pairs,
                                              joint ? contact_terms : std::vector<detail::ContactTerm>{});
  if (pairs.empty()) return std::nullopt;
  const double threshold = options.loss_threshold_sigma > 0.0 ? options.loss_threshold_sigma
                                                              : defaultLossThreshold(options.loss);

  Eigen::Quaterniond q(tool_R_sensor);
  q.normalize();
  Eigen::Vector3d t = tool_t_sensor_mm;
  std::vector<Eigen::Vector3d> d(index.captures, Eigen::Vector3d::Zero());

  // Declared before the problem, so that it outlives it (the problem does not own it).
  const std::unique_ptr<ceres::LossFunction> base_loss =
      makeLoss(options.loss, threshold);
  ceres::Problem::Options problem_options;
  problem_options.enable_fast_removal = false;
  ceres::Problem ceres_problem(problem_options);
  ceres_problem.AddParameterBlock(q.coeffs().data(), 4, new ceres::EigenQuaternionManifold);
  if (joint) ceres_problem.AddParameterBlock(t.data(), 3);
  for (int k = 0; k < index.captures; ++k) {
    if (!active[k]) continue;
    ceres_problem.AddParameterBlock(d[k].data(), 3);
    ceres_problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<PriorCost, 3, 3>(new PriorCost(1.0 / noise.robot_sigma_mm)),
        nullptr, d[k].data());
  }
  for (const detail::PairTerm& p : pairs) {
    ceres_problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<PairCost, 3, 4, 3, 3>(new PairCost(p, problem.base_R_tool)),
        new ceres::ScaledLoss(base_loss.get(), p.scale, ceres::DO_NOT_TAKE_OWNERSHIP),
        q.coeffs().data(), d[p.capture_a].data(), d[p.capture_b].data());
  }
  for (const detail::ContactTerm& c : joint ? contact_terms : std::vector<detail::ContactTerm>{}) {
    auto* cost = new ceres::DynamicAutoDiffCostFunction<ContactCost, 4>(
        new ContactCost(c, problem.base_R_tool));
    std::vector<double*> blocks = {q.coeffs().data(), t.data()};
    cost->AddParameterBlock(4);
    cost->AddParameterBlock(3);
    for (const auto& cw : c.capture_weights) {
      cost->AddParameterBlock(3);
      blocks.push_back(d[cw.first].data());
    }
    cost->SetNumResiduals(3);
    ceres_problem.AddResidualBlock(
        cost, new ceres::ScaledLoss(base_loss.get(), 1.0, ceres::DO_NOT_TAKE_OWNERSHIP), blocks);
  }

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;  // whitened: well conditioned
  solver_options.max_num_iterations = options.max_iterations;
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
    t = detail::contactTranslation(contact_terms, problem.base_R_tool, result.tool_R_sensor, d);
  }
  result.tool_t_sensor_mm = t;
  result.translation_estimated = with_translation;
  result.robot_correction_mm = d;
  result.iterations = static_cast<int>(summary.iterations.size());
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  result.converged = summary.termination_type == ceres::CONVERGENCE;

  const auto covariance = covarianceAt(problem, pairs, contact_terms, result.tool_R_sensor, t, d,
                                       noise, options, threshold);
  if (!covariance) return std::nullopt;
  result.covariance = *covariance;
  return result;
}

std::optional<Matrix6d> handEyeCovariance(const HandEyeProblem& problem,
                                          const ObservationIndex& index,
                                          const std::vector<char>& use,
                                          const std::vector<int>& contacts,
                                          const Eigen::Matrix3d& tool_R_sensor,
                                          const Eigen::Vector3d& tool_t_sensor_mm,
                                          const NoiseModel& noise, const RefineOptions& options) {
  const auto pairs = detail::buildPairTerms(problem, index, use, noise.sensor_sigma_mm);
  const auto contact_terms = detail::buildContactTerms(problem, index, use, contacts, noise);
  if (pairs.empty()) return std::nullopt;
  return covarianceAt(problem, pairs, contact_terms, tool_R_sensor, tool_t_sensor_mm, {}, noise, options,
                      options.loss_threshold_sigma > 0.0 ? options.loss_threshold_sigma
                                                         : defaultLossThreshold(options.loss));
}

std::optional<Eigen::Matrix3d> displacementRotationCovariance(const HandEyeProblem& problem,
                                                              const ObservationIndex& index,
                                                              const std::vector<char>& use,
                                                              const Eigen::Matrix3d& tool_R_sensor,
                                                              const NoiseModel& noise) {
  const auto pairs = detail::buildPairTerms(problem, index, use, noise.sensor_sigma_mm);
  if (pairs.empty()) return std::nullopt;
  const auto active = detail::capturesInTerms(index.captures, pairs, {});
  const Eigen::MatrixXd normal = detail::normalMatrix(
      pairs, {}, active, problem.base_R_tool, tool_R_sensor, Eigen::Vector3d::Zero(), {},
      noise.robot_sigma_mm, false, RobustLoss::none, 1.0);
  const auto covariance = detail::marginalCovariance(normal, 3);
  if (!covariance) return std::nullopt;
  return Eigen::Matrix3d(*covariance);
}

}  // namespace gantrycal::calib
