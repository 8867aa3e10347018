#pragma once
// A given image against the cloud's own intensity or colour (issue 25): the markers are found in
// the image and read from the cloud at the same pixels, so an image that is not pixel-aligned with
// the cloud measures every marker somewhere else on the board -- millimetres off, and on the
// board's plane, where no check can see it. When the cloud carries an image of its own, the given
// one must show the same scene at the same pixels.
//
// Compared on edges (the gradient magnitude of each image, blurred by 1.5 px, normalised), which
// a board shows alike in an IR intensity and in a colour image and whichever way its print's
// contrast runs: the normalised correlation as given, the shift of the best match (OpenCV's phase
// correlation) and the correlation there, and the correlation of the given image mirrored
// left-right, top-bottom and turned 180 deg. A shift of 1.5 px or more, or a mirror, that matches
// clearly better (by 0.15 in correlation, or with half the misfit 1 - c and by 0.05; to at least
// 0.3) than the image as given is a problem.
// An image of the same scene at the same pixels (another capture of a fixed sensor whose board
// did not move, a registered image of another camera) cannot be told from the cloud's own here.
#include <opencv2/core.hpp>

#include <string>

namespace gantrycal::filters {

struct ImageRegistrationOptions {
  double min_shift_px = 1.5;     ///< a best match this far off or farther is a misregistration,
  double min_match = 0.3;        ///< when it correlates at least this well,
  double min_gain = 0.15;        ///< and this much better than the image as given (a third of it with half the misfit)
  int max_width_px = 800;        ///< compared at most this wide (halved until it is), for speed
};

struct ImageRegistration {
  bool checked = false;        ///< both images had edges to compare
  double as_given = 0.0;       ///< correlation of the edges at the same pixels
  cv::Point2d shift_px;        ///< where the given image matches best: given(p) ~ own(p - shift)
  double shifted = 0.0;        ///< correlation there
  double mirrored_lr = 0.0, mirrored_tb = 0.0, turned = 0.0;  ///< correlations of the given image flipped
  std::string problem;         ///< set: what is wrong and what to do (the caller names the files)
};

/// Compares `given` (the capture's image file) with `own` (the cloud's own intensity or colour):
/// both of one size, 8/16-bit or float, grey or BGR. `own_name` says what `own` is (e.g. "the
/// cloud's rgb").
ImageRegistration checkImageRegistration(const cv::Mat& own, const cv::Mat& given, const std::string& own_name,
                                         const ImageRegistrationOptions& options = {});

}  // namespace gantrycal::filters
