// gantrycal::filters::MarkerInterpolation: explicit instantiations for the common point types.
#include <gantrycal/filters/impl/marker_interpolation.hpp>

#include <pcl/point_types.h>

namespace gantrycal::filters {

std::string_view toString(InterpolationMethod method) {
  switch (method) {
    case InterpolationMethod::area_ratio: return "area_ratio";
    case InterpolationMethod::ray_plane: return "ray_plane";
  }
  return "unknown";
}

std::string_view toString(MarkerStatus status) {
  switch (status) {
    case MarkerStatus::ok: return "ok";
    case MarkerStatus::not_measured: return "not_measured";
    case MarkerStatus::nan_neighbour: return "nan_neighbour";
    case MarkerStatus::outside_cloud: return "outside_cloud";
    case MarkerStatus::no_valid_rays: return "no_valid_rays";
    case MarkerStatus::ray_misses_plane: return "ray_misses_plane";
    case MarkerStatus::off_plane: return "off_plane";
  }
  return "unknown";
}

}  // namespace gantrycal::filters

template class gantrycal::filters::MarkerInterpolation<pcl::PointXYZ>;
template class gantrycal::filters::MarkerInterpolation<pcl::PointXYZI>;
template class gantrycal::filters::MarkerInterpolation<pcl::PointXYZRGB>;
template class gantrycal::filters::MarkerInterpolation<pcl::PointXYZRGBA>;
