#pragma once
// Deprecated: BoardSegmentation is now PlaneSegmentation (plane_segmentation.h). The stage no
// longer decides where the board is -- the markers found in the image do, and
// BoardPlaneEstimation fits the board's plane there -- it proposes the planar segments of the
// cloud as candidate regions and cross-checks. The old names stay as aliases so that programs
// written against them keep compiling; they will be removed in a later minor version.
#include <gantrycal/filters/plane_segmentation.h>

namespace gantrycal::filters {

template <typename PointT>
using BoardSegmentation [[deprecated("renamed gantrycal::filters::PlaneSegmentation (plane_segmentation.h)")]] =
    PlaneSegmentation<PointT>;
using BoardSegmentationResult [[deprecated("renamed gantrycal::filters::PlaneSegmentationResult")]] =
    PlaneSegmentationResult;
using BoardSegmentationOptions [[deprecated("renamed gantrycal::filters::PlaneSegmentationOptions")]] =
    PlaneSegmentationOptions;

}  // namespace gantrycal::filters
