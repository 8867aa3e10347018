#pragma once
// Implementation of gantrycal::filters::MarkerInterpolation.
#include <gantrycal/filters/marker_interpolation.h>
#include <gantrycal/filters/impl/stage_input.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <vector>
#include <algorithm>

namespace gantrycal::filters {

template <typename PointT>
bool MarkerInterpolation<PointT>::initCompute() {
  error_.clear();
  // PCLBase::initCompute only for indices a caller gave: without them it would build a list of
  // every point (20 MB at 5 MP) that this stage never reads.
  std::ostringstream os;
  if (const std::string bad = detail::cloudAndMarkersProblem(class_name_, input_, markers_, true); !bad.empty()) {
    os << bad;
  } else if (method_ == InterpolationMethod::ray_plane && !plane_) {
    os << class_name_ << ": ray_plane needs the board plane; call setBoardPlane() with "
       << "PlaneSegmentation's plane, or setMethod(area_ratio)";
  } else if (plane_tolerance_mm_ > 0 && !plane_) {
    os << class_name_ << ": a plane tolerance needs the board plane; call setBoardPlane() with "
       << "BoardPlaneEstimation's plane, or setPlaneToleranceMm(0)";
  } else if (plane_ && !(std::abs(plane_->normal.norm() - 1.0) < 1e-6 && std::isfinite(plane_->offset_mm))) {
    os << class_name_ << ": the board plane's normal is not a unit vector";
  } else if (this->indices_ && !this->fake_indices_ && !pcl::PCLBase<PointT>::initCompute()) {
    os << class_name_ << ": the indices do not fit the input cloud";
  }
  error_ = os.str();
  return error_.empty();
}

// The seed paper's area ratio: with (u0, v0) = floor(u, v), a = u - u0, b = v - v0,
// P = (1-a)(1-b) P(u0,v0) + a(1-b) P(u0+1,v0) + (1-a) b P(u0,v0+1) + a b P(u0+1,v0+1).
template <typename PointT>
MarkerStatus MarkerInterpolation<PointT>::areaRatio(float u, float v, Eigen::Vector3d& p) const {
  const int w = static_cast<int>(input_->width), h = static_cast<int>(input_->height);
  if (!(u >= 0 && v >= 0)) return MarkerStatus::outside_cloud;
  const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
  if (u0 + 1 >= w || v0 + 1 >= h) {
    // On the last column/row exactly: the neighbour beyond has weight 0.
    if (!(u0 < w && v0 < h)) return MarkerStatus::outside_cloud;
  }
  const double a = u - u0, b = v - v0;
  const double weights[4] = {(1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b};
  const int du[4] = {0, 1, 0, 1}, dv[4] = {0, 0, 1, 1};
  p.setZero();
  for (int k = 0; k < 4; ++k) {
    if (weights[k] == 0.0) continue;
    if (u0 + du[k] >= w || v0 + dv[k] >= h) return MarkerStatus::outside_cloud;
    const PointT& q = input_->at(u0 + du[k], v0 + dv[k]);
    if (!(std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z))) return MarkerStatus::nan_neighbour;
    p += weights[k] * q.getVector3fMap().template cast<double>();
  }
  return plane_ ? onPlane(plane_->signedDistanceMm(p)) : MarkerStatus::ok;
}

template <typename PointT>
MarkerStatus MarkerInterpolation<PointT>::onPlane(double distance_mm) const {
  return plane_tolerance_mm_ > 0 && !(std::abs(distance_mm) <= plane_tolerance_mm_) ? MarkerStatus::off_plane
                                                                                      : MarkerStatus::ok;
}

// Ours: the ray through (u, v) from an affine model of the points' normalized coordinates,
// x = X/Z = a0 + a1 (u' ) + a2 (v'), y = Y/Z = b0 + b1 u' + b2 v' with (u', v') relative to the
// marker (so a0, b0 are the ray at the marker), fitted by least squares to the valid points of a
// disc around it; then the plane n.p + d = 0 is met at p = t r, r = (x, y, 1), t = -d / (n.r).
// The disc's points must lie on the plane (their median distance to it within the tolerance): the
// ray would meet the plane anyway, and a marker over another surface would be measured there.
template <typename PointT>
MarkerStatus MarkerInterpolation<PointT>::rayPlane(float u, float v, Eigen::Vector3d& p, int& points_used) const {
  const int w = static_cast<int>(input_->width), h = static_cast<int>(input_->height);
  points_used = 0;
  if (!(u >= -0.5f && v >= -0.5f && u <= w - 0.5f && v <= h - 0.5f)) return MarkerStatus::outside_cloud;
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 3, 2> atb = Eigen::Matrix<double, 3, 2>::Zero();
  const bool test_plane = plane_tolerance_mm_ > 0;
  std::vector<float> distances;
  const Eigen::Vector3f normal = plane_->normal.cast<float>();
  const auto offset = static_cast<float>(plane_->offset_mm);
  for (double radius = ray_radius_px_; ; radius = std::min(max_ray_radius_px_, radius * 1.5)) {
    ata.setZero();
    atb.setZero();
    distances.clear();
    int n = 0;
    double su = 0, sv = 0, suu = 0, svv = 0;
    const int r = static_cast<int>(std::ceil(radius));
    const int uc = static_cast<int>(std::lround(u)), vc = static_cast<int>(std::lround(v));
    for (int y = std::max(0, vc - r); y <= std::min(h - 1, vc + r); ++y)
      for (int x = std::max(0, uc - r); x <= std::min(w - 1, uc + r); ++x) {
        const double dx = x - static_cast<double>(u), dy = y - static_cast<double>(v);
        if (dx * dx + dy * dy > radius * radius) continue;
        const PointT& q = input_->at(x, y);
        if (!(std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z)) || !(q.z > 0)) continue;
        const Eigen::Vector3d row(1.0, dx, dy);
        ata.noalias() += row * row.transpose();
        atb.col(0) += row * (static_cast<double>(q.x) / q.z);
        atb.col(1) += row * (static_cast<double>(q.y) / q.z);
        su += dx; sv += dy; suu += dx * dx; svv += dy * dy;
        if (test_plane) distances.push_back(normal.dot(q.getVector3fMap()) + offset);
        ++n;
      }
    // Enough points, spread in both directions (not a single line of them).
    const double var_u = n ? suu / n - (su / n) * (su / n) : 0, var_v = n ? svv / n - (sv / n) * (sv / n) : 0;
    const bool enough = n >= std::max(3, min_ray_points_) && var_u > 0.25 && var_v > 0.25;
    if (enough) {
      const Eigen::LDLT<Eigen::Matrix3d> ldlt(ata);
      if (ldlt.info() == Eigen::Success) {
        const Eigen::Matrix<double, 3, 2> coef = ldlt.solve(atb);
        // A sensor's rays turn with the pixel (by 1 / f per pixel, f <= 1e6 px for any camera, in
        // whatever orientation the cloud's axes have against the grid): points whose rays do not
        // (every point the same) are no sensor's grid, and every marker would be measured at one
        // point. The ray's Jacobian over (u, v) is then singular.
        const double jacobian = coef(1, 0) * coef(2, 1) - coef(2, 0) * coef(1, 1);
        if (!(std::abs(jacobian) > 1e-14)) return MarkerStatus::no_valid_rays;
        const Eigen::Vector3d ray(coef(0, 0), coef(0, 1), 1.0);
        const double nr = plane_->normal.dot(ray);
        if (!(std::abs(nr) > 1e-9 * ray.norm())) return MarkerStatus::ray_misses_plane;
        const double t = -plane_->offset_mm / nr;
        if (!(t > 0)) return MarkerStatus::ray_misses_plane;
        p = t * ray;
        points_used = n;
        if (!test_plane) return MarkerStatus::ok;
        const auto mid = distances.begin() + static_cast<long>(distances.size() / 2);
        std::nth_element(distances.begin(), mid, distances.end());
        return onPlane(*mid);
      }
    }
    if (radius >= max_ray_radius_px_) break;
  }
  return MarkerStatus::no_valid_rays;
}

template <typename PointT>
MarkerInterpolationResult MarkerInterpolation<PointT>::compute(MarkerCloud& output) {
  const detail::QuietPclConsole quiet;  // never PCL's console output (initCompute's included)
  MarkerInterpolationResult result;
  if (!initCompute()) {
    output.clear();
    result.message = error_;
    return result;
  }
  output = *markers_;
  output.header = input_->header;
  result.markers_in = static_cast<int>(output.size());
  for (auto& m : output) {
    Eigen::Vector3d p;
    int used = 0;
    const MarkerStatus status =
        method_ == InterpolationMethod::area_ratio ? areaRatio(m.u, m.v, p) : rayPlane(m.u, m.v, p, used);
    m.status = static_cast<std::int32_t>(status);
    if (status == MarkerStatus::off_plane) ++result.markers_off_plane;
    if (status == MarkerStatus::ok) {
      m.x = static_cast<float>(p.x());
      m.y = static_cast<float>(p.y());
      m.z = static_cast<float>(p.z());
      m.weight = 1.0f;
      ++result.markers_valid;
    } else {
      m.x = m.y = m.z = std::numeric_limits<float>::quiet_NaN();
      m.weight = 0.0f;
      std::ostringstream os;
      char uv[64];
      std::snprintf(uv, sizeof uv, "(%.2f, %.2f)", static_cast<double>(m.u), static_cast<double>(m.v));
      os << "marker ";
      if (m.row >= 0 && m.col >= 0)
        os << "[" << m.row << ", " << m.col << "]";
      else
        os << "id " << m.id;
      os << " at " << uv << " px: " << toString(status);
      switch (status) {
        case MarkerStatus::nan_neighbour: os << " (a NaN among the 4 organized points around it; ray_plane does not need them)"; break;
        case MarkerStatus::outside_cloud: os << " (outside the organized grid)"; break;
        case MarkerStatus::no_valid_rays: os << " (fewer than " << min_ray_points_ << " valid points within " << max_ray_radius_px_ << " px, or points whose rays do not turn with the pixel: not a sensor's grid)"; break;
        case MarkerStatus::ray_misses_plane: os << " (its ray does not meet the board plane in front of the sensor)"; break;
        case MarkerStatus::off_plane: os << " (the cloud around it lies more than " << plane_tolerance_mm_ << " mm off the board's plane: another surface in front of or behind the board, or the board bent there)"; break;
        default: break;
      }
      result.unusable.push_back(os.str());
    }
  }
  if (result.markers_valid < min_valid_markers_) {
    std::ostringstream os;
    os << class_name_ << " (" << toString(method_) << "): " << result.markers_valid << " of " << result.markers_in
       << " markers usable, at least " << min_valid_markers_ << " needed";
    if (!result.unusable.empty()) os << "; first: " << result.unusable.front();
    result.message = os.str();
    return result;
  }
  result.ok = true;
  return result;
}

}  // namespace gantrycal::filters
