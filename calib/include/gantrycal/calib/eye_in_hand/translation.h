#pragma once
// Translation tool_t_sensor from touched markers ("contacts"), and the consensus among them.
//
// From (1), a contact c on marker m, touched at base_q, seen in capture k at sensor_p_k, gives
//
//   t_ck = base_R_tool^T (base_q - robot_k) - R * sensor_p_k                              (4)
//
// (the published method's estimate, with base_R_tool = I). Each contact's estimates over the
// captures where its marker is seen are averaged to t_c; the contacts then have to agree.
#include "gantrycal/calib/common/noise.h"
#include "gantrycal/calib/eye_in_hand/observation_index.h"
#include "gantrycal/calib/eye_in_hand/problem.h"

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace gantrycal::calib {

/// The estimate (4) of one capture.
struct CaptureTranslation {
  int capture = 0;
  Eigen::Vector3d tool_t_sensor_mm = Eigen::Vector3d::Zero();
};

/// What one contact says about the translation.
struct ContactEstimate {
  int contact = 0;  ///< index into HandEyeProblem::contacts
  int marker = 0;
  bool usable = false;  ///< false: its marker is seen in no capture (then nothing else is set)
  std::vector<CaptureTranslation> per_capture;  ///< (4) in every capture where it is seen
  Eigen::Vector3d tool_t_sensor_mm = Eigen::Vector3d::Zero();  ///< t_c, weighted mean
  double spread_mm = 0.0;  ///< largest |t_ck - t_c|
  /// 1 sigma per axis of t_c: contact, sensor (averaged over the captures) and robot noise.
  double sigma_mm = 0.0;
  Eigen::Vector3d sensor_mean_mm = Eigen::Vector3d::Zero();  ///< weighted mean sensor_p
  Eigen::Vector3d robot_mean_mm = Eigen::Vector3d::Zero();   ///< weighted mean robot_k
  double weight_sum = 0.0;  ///< sum of the observation weights used
};

/// The estimates (4) of every contact. `weights` are per observation (0 leaves one out, e.g. an
/// outlier of the rotation fit; a marker seen once keeps its own weight).
std::vector<ContactEstimate> estimateContactTranslations(const HandEyeProblem& problem,
                                                         const ObservationIndex& index,
                                                         const Eigen::Matrix3d& tool_R_sensor,
                                                         const std::vector<double>& weights,
                                                         const NoiseModel& noise);

struct ConsensusOptions {
  /// Two contacts agree when their difference, in units of its own covariance (both contacts'
  /// noise and the rotation's uncertainty times their lever arm), is at most this (Mahalanobis
  /// distance in 3D; 4.5 sigma: chi-square(3) tail 1.1e-4).
  double threshold_sigma = 4.5;
  /// The touch noise's prior (1 sigma per axis, mm; the part of each estimate's sigma that is the
  /// touch's). With >= 4 contacts it is raised up to max_scatter_factor times when the contacts'
  /// robust scatter says so (ContactConsensus::touch_noise_factor). 0 or a factor 1: never.
  double contact_sigma_mm = 0.0;
  double max_scatter_factor = 3.0;
};

/// How the contacts agree with each other.
struct ContactConsensus {
  bool found = false;        ///< a unique largest set of >= 2 mutually agreeing contacts, or 1 contact
  std::vector<int> inliers;  ///< contact indices (into HandEyeProblem::contacts) in the consensus
  std::vector<int> outliers; ///< usable contacts outside it (empty when !found)
  /// Pairwise |t_c - t_d| (mm) and its Mahalanobis distance, indexed by position in `estimates`.
  Eigen::MatrixXd distance_mm;
  Eigen::MatrixXd distance_sigma;
  Eigen::Vector3d tool_t_sensor_mm = Eigen::Vector3d::Zero();  ///< combined inliers (when found)
  int largest_agreeing = 0;  ///< size of the largest set of mutually agreeing contacts
  int groups_of_that_size = 0;  ///< > 1: ambiguous (two groups say different things)
  /// The touch noise the agreement tests used, over its prior (1: the prior; see
  /// ConsensusOptions::contact_sigma_mm). `distance_sigma` is measured with it.
  double touch_noise_factor = 1.0;
};

/// The largest set of mutually agreeing contacts (maximum clique of the "agree" graph, exact;
/// at most 64 usable contacts). Consensus needs that set to have >= 2 members and to be the only
/// one of its size: one contact agreeing with nobody, or two groups of equal size, cannot say
/// which contact is right. Contacts not in the set but agreeing with its combined estimate are
/// added to it. `tool_rotation_covariance` is the rotation's 3x3 covariance (rad^2, tool frame:
/// R_true = exp([theta]x) R); `estimates` are those of estimateContactTranslations.
ContactConsensus findContactConsensus(const std::vector<ContactEstimate>& estimates,
                                      const Eigen::Matrix3d& tool_R_sensor,
                                      const Eigen::Matrix3d& tool_rotation_covariance,
                                      const ConsensusOptions& options = {});

/// Inverse-variance weighted mean of the estimates of the listed contacts (indices into
/// HandEyeProblem::contacts).
Eigen::Vector3d combineContactTranslations(const std::vector<ContactEstimate>& estimates,
                                           const std::vector<int>& contacts);

/// Geometric median (Weiszfeld's iteration) of points; nullopt for an empty set or no
/// convergence in `max_iterations`.
std::optional<Eigen::Vector3d> geometricMedian(const std::vector<Eigen::Vector3d>& points,
                                               int max_iterations = 200,
                                               double tolerance_mm = 1e-10);

}  // namespace gantrycal::calib
