// The given image against the cloud's own (image_registration.h).
#include <gantrycal/filters/image_registration.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace gantrycal::filters {
namespace {

/// Grey, float, at most `max_width` wide (halved `*halvings` times).
cv::Mat greyFloat(const cv::Mat& in, int max_width, int* halvings) {
  cv::Mat g;
  if (in.channels() == 3) {
    cv::cvtColor(in, g, cv::COLOR_BGR2GRAY);
  } else if (in.channels() == 4) {
    cv::cvtColor(in, g, cv::COLOR_BGRA2GRAY);
  } else {
    g = in;
  }
  cv::Mat f;
  g.convertTo(f, CV_32F);
  cv::patchNaNs(f, 0.0);
  *halvings = 0;
  while (f.cols > max_width && f.cols >= 2 && f.rows >= 2) {
    cv::pyrDown(f, f);
    ++*halvings;
  }
  return f;
}

/// The edges: gradient magnitude, blurred, zero mean, unit norm. Empty when there are none.
cv::Mat edges(const cv::Mat& grey) {
  cv::Mat gx, gy, mag;
  cv::Sobel(grey, gx, CV_32F, 1, 0, 3);
  cv::Sobel(grey, gy, CV_32F, 0, 1, 3);
  cv::magnitude(gx, gy, mag);
  cv::GaussianBlur(mag, mag, cv::Size(0, 0), 1.5);
  const cv::Scalar mean = cv::mean(mag);
  mag -= mean[0];
  const double norm = cv::norm(mag);
  if (!(norm > 1e-6)) return {};
  return mag / norm;
}

double correlation(const cv::Mat& a, const cv::Mat& b) { return a.dot(b); }

std::string num(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

}  // namespace

ImageRegistration checkImageRegistration(const cv::Mat& own, const cv::Mat& given, const std::string& own_name,
                                         const ImageRegistrationOptions& options) {
  ImageRegistration r;
  if (own.empty() || given.empty() || own.size() != given.size()) return r;
  int halvings = 0, unused = 0;
  const cv::Mat a = edges(greyFloat(own, options.max_width_px, &halvings));
  const cv::Mat b = edges(greyFloat(given, options.max_width_px, &unused));
  if (a.empty() || b.empty()) return r;
  r.checked = true;
  const double scale = std::pow(2.0, halvings);
  r.as_given = correlation(a, b);
  cv::Mat window;
  cv::createHanningWindow(window, a.size(), CV_32F);
  // Copies: phaseCorrelate may weight its inputs by the window in place.
  const cv::Point2d shift = cv::phaseCorrelate(a.clone(), b.clone(), window);
  r.shift_px = shift * scale;
  // The correlation at the whole-pixel shift found (the comparison image's pixels moved back).
  const cv::Mat back = (cv::Mat_<double>(2, 3) << 1, 0, -std::round(shift.x), 0, 1, -std::round(shift.y));
  cv::Mat b_back;
  cv::warpAffine(b, b_back, back, b.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0.0);
  r.shifted = correlation(a, b_back);
  cv::Mat flipped;
  cv::flip(b, flipped, 1);
  r.mirrored_lr = correlation(a, flipped);
  cv::flip(b, flipped, 0);
  r.mirrored_tb = correlation(a, flipped);
  cv::flip(b, flipped, -1);
  r.turned = correlation(a, flipped);

  // Clearly better: by min_gain, or (a small shift, where the edges still overlap) with at most
  // half the misfit 1 - c and a gain of a third of min_gain.
  const auto better = [&](double c) {
    return c >= options.min_match && (c >= r.as_given + options.min_gain ||
                                      (1.0 - c <= 0.5 * (1.0 - r.as_given) && c >= r.as_given + options.min_gain / 3));
  };
  const double shift_len = std::hypot(r.shift_px.x, r.shift_px.y);
  const std::string fix = "give the image taken with this cloud, pixel-aligned with it (or leave out 'image:' to use " +
                          own_name + ")";
  struct Flip {
    double c;
    const char* what;
  };
  const Flip flips[] = {{r.mirrored_lr, "mirrored left-right"}, {r.mirrored_tb, "mirrored top-bottom"},
                        {r.turned, "turned 180 deg"}};
  const Flip* best_flip = &flips[0];
  for (const Flip& f : flips) {
    if (f.c > best_flip->c) best_flip = &f;
  }
  if (better(best_flip->c) && best_flip->c >= r.shifted) {
    r.problem = std::string("the image is ") + best_flip->what + " against " + own_name + " (its edges match " +
                num(best_flip->c, 2) + " so, " + num(r.as_given, 2) +
                " as given): a flip or rotate setting applied to the image but not to the cloud; " + fix;
  } else if (shift_len >= options.min_shift_px && better(r.shifted)) {
    r.problem = "the image is " + num(shift_len, 1) + " px off " + own_name + " (it matches moved by [" +
                num(r.shift_px.x, 1) + ", " + num(r.shift_px.y, 1) + "] px: " + num(r.shifted, 2) + ", as given " +
                num(r.as_given, 2) + "), so every marker would be read from the cloud " + num(shift_len, 1) +
                " px from where it is: an image of another capture, or one cropped or registered another way; " + fix;
  }
  return r;
}

}  // namespace gantrycal::filters
