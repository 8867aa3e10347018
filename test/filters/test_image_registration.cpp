// A given image against the cloud's own intensity or colour (filters/image_registration.h, issue
// 25): shifted, mirrored or turned images are named; an aligned image of another look (inverted
// contrast, another gamma, noise) is not; on a real structured-light capture, its own image passes
// and the same image moved by a few pixels does not.
#include "test_support.h"

#include <gantrycal/filters/capture_loader.h>
#include <gantrycal/filters/image_io.h>
#include <gantrycal/filters/image_registration.h>

#include <catch2/catch.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <string>

namespace fs = std::filesystem;
using namespace gantrycal;
using Catch::Matchers::Contains;

namespace {

/// A board-like scene: a 9 x 7 chessboard of 24 px squares, off centre, on a textured table.
cv::Mat scene(int w = 400, int h = 320) {
  cv::Mat img(h, w, CV_8UC1);
  cv::RNG rng(7);
  rng.fill(img, cv::RNG::UNIFORM, 60, 110);
  cv::GaussianBlur(img, img, cv::Size(0, 0), 3.0);
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 10; ++c) {
      const cv::Rect sq(70 + 24 * c, 50 + 24 * r, 24, 24);
      img(sq).setTo((r + c) % 2 ? 30 : 220);
    }
  cv::GaussianBlur(img, img, cv::Size(0, 0), 0.8);
  return img;
}

cv::Mat moved(const cv::Mat& img, double dx, double dy) {
  cv::Mat out;
  const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, dy);
  cv::warpAffine(img, out, m, img.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out;
}

}  // namespace

TEST_CASE("image registration: aligned images pass however they look, shifted and mirrored ones are named",
          "[image_registration]") {
  const cv::Mat own = scene();
  // The same pixels: as given, inverted (the other print polarity or an IR image), another gamma
  // and noise, or in colour.
  cv::Mat inverted = 255 - own;
  cv::Mat gamma;
  own.convertTo(gamma, CV_32F, 1.0 / 255);
  cv::pow(gamma, 2.2, gamma);
  cv::Mat noisy = own.clone();
  cv::Mat noise(own.size(), CV_8SC1);
  cv::RNG(3).fill(noise, cv::RNG::NORMAL, 0, 6);
  cv::add(noisy, noise, noisy, cv::noArray(), CV_8U);
  cv::Mat colour;
  cv::cvtColor(own, colour, cv::COLOR_GRAY2BGR);
  for (const cv::Mat& given : {own, inverted, gamma, noisy, colour}) {
    const filters::ImageRegistration r = filters::checkImageRegistration(own, given, "the cloud's own");
    CHECK(r.checked);
    CHECK(r.problem.empty());
    CHECK(r.as_given > 0.8);
  }
  // A sub-pixel shift is within the pixel the marker finder reads anyway.
  CHECK(filters::checkImageRegistration(own, moved(own, 0.6, -0.4), "own").problem.empty());

  for (const auto& [dx, dy] : {std::pair{8.0, 0.0}, {0.0, -3.0}, {2.0, 2.0}, {-40.0, 15.0}}) {
    const filters::ImageRegistration r = filters::checkImageRegistration(own, moved(inverted, dx, dy), "own");
    INFO(dx << ", " << dy << ": " << r.problem);
    CHECK(r.shift_px.x == Approx(dx).margin(0.3));
    CHECK(r.shift_px.y == Approx(dy).margin(0.3));
    CHECK(r.shifted > r.as_given);
    CHECK_THAT(r.problem, Contains("px off own") && Contains("give the image taken with this cloud"));
  }
  struct Flip {
    int code;
    const char* what;
  };
  for (const Flip& f : {Flip{1, "mirrored left-right"}, Flip{0, "mirrored top-bottom"}, Flip{-1, "turned 180 deg"}}) {
    cv::Mat flipped;
    cv::flip(own, flipped, f.code);
    CHECK_THAT(filters::checkImageRegistration(own, flipped, "own").problem, Contains(f.what));
  }
  // Nothing to compare: a blank image, or sizes that differ.
  CHECK_FALSE(filters::checkImageRegistration(own, cv::Mat(own.size(), CV_8UC1, cv::Scalar(9)), "own").checked);
  CHECK_FALSE(filters::checkImageRegistration(own, cv::Mat(160, 200, CV_8UC1, cv::Scalar(9)), "own").checked);
}

TEST_CASE("image registration: a real capture's own image passes, the same moved 5 px is refused when loaded",
          "[image_registration][real]") {
  GANTRYCAL_REQUIRE_REAL_DATA("open3dv_eye_to_hand/pos0.pcd");
  const fs::path real = test::realDataDir() / "open3dv_eye_to_hand";
  filters::CaptureLoadOptions given;
  given.image_file = real / "pos0.bmp";
  const filters::Capture aligned = filters::loadCapture(real / "pos0.pcd", given);
  CHECK(aligned.image_problem.empty());
  CHECK(aligned.refusal().empty());

  const fs::path dir = test::scratchDir("image_registration_real");
  cv::Mat image = filters::readImage(real / "pos0.bmp");
  filters::writeImage(dir / "pos0_moved.png", moved(image, 5, 0));
  given.image_file = dir / "pos0_moved.png";
  const filters::Capture refused = filters::loadCapture(real / "pos0.pcd", given);
  CHECK_THAT(refused.image_problem, Contains("pos0_moved.png") && Contains("px off the cloud's own rgb") &&
                                        Contains("pos0.pcd") && Contains("load.verify_image=false"));
  CHECK(refused.refusal() == refused.image_problem);
  given.verify_image = false;
  CHECK(filters::loadCapture(real / "pos0.pcd", given).image_problem.empty());
}
