// gantrycal::MarkerInterpolation: explicit instantiations for the common point types.
#include <gantrycal/filters/impl/marker_interpolation.hpp>

#include <pcl/point_types.h>

namespace gantrycal {

std::string_view toString(InterpolationMethod method) {
  switch (method) {
    case InterpolationMethod::area_ratio: return "area_ratio";
    case InterpolationMethod::ray_plane: return "ray_plane";
  }
  return "unknown";
}

}  // namespace gantrycal

template class gantrycal::MarkerInterpolation<pcl::PointXYZ>;
template class gantrycal::MarkerInterpolation<pcl::PointXYZI>;
template class gantrycal::MarkerInterpolation<pcl::PointXYZRGB>;
template class gantrycal::MarkerInterpolation<pcl::PointXYZRGBA>;
