// gantrycal::filters::MarkerExtraction: marker detection (independent of the point type) and the explicit
// instantiations for the common point types.
#include <gantrycal/filters/impl/marker_extraction.hpp>
#include <gantrycal/calib/angles.h>
#include <gantrycal/filters/charuco_board.h>

#include <pcl/point_types.h>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Core>
#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <map>
#include <numeric>
#include <optional>
#include <sstream>
#include <string>

namespace gantrycal::filters {

std::string_view toString(SquareShade shade) {
  switch (shade) {
    case SquareShade::unknown: return "unknown";
    case SquareShade::dark: return "dark";
    case SquareShade::light: return "light";
  }
  return "unknown";
}

namespace detail {
namespace {

/// The image types the extraction reads: toFloatGrey converts each of them, makeSearchImages
/// refuses any other naming this list.
constexpr int kImageTypes[] = {CV_8UC1, CV_16UC1, CV_32FC1, CV_8UC3, CV_16UC3, CV_8UC4, CV_16UC4};

bool supportedImageType(int type) {
  return std::find(std::begin(kImageTypes), std::end(kImageTypes), type) != std::end(kImageTypes);
}

/// "CV_8UC1, ... or CV_16UC4".
std::string supportedImageTypeNames() {
  std::string names;
  const std::size_t n = std::size(kImageTypes);
  for (std::size_t i = 0; i < n; ++i) {
    names += (i == 0 ? "" : i + 1 == n ? " or " : ", ") + cv::typeToString(kImageTypes[i]);
  }
  return names;
}

/// Float grey of each of kImageTypes; empty for another type.
cv::Mat toFloatGrey(const cv::Mat& image) {
  cv::Mat f;
  switch (image.type()) {
    case CV_8UC1:
    case CV_16UC1:
      image.convertTo(f, CV_32F);
      break;
    case CV_32FC1:
      f = image.clone();
      cv::patchNaNs(f, 0.0);
      break;
    case CV_8UC3: {
      // In one pass (no float copy of the three channels): OpenCV's BGR2GRAY weights for float.
      f.create(image.size(), CV_32FC1);
      for (int r = 0; r < image.rows; ++r) {
        const auto* in = image.ptr<cv::Vec3b>(r);
        auto* out = f.ptr<float>(r);
        for (int c = 0; c < image.cols; ++c)
          out[c] = 0.114f * static_cast<float>(in[c][0]) + 0.587f * static_cast<float>(in[c][1]) +
                   0.299f * static_cast<float>(in[c][2]);
      }
      break;
    }
    case CV_16UC3: {
      cv::Mat t;
      image.convertTo(t, CV_32F);
      cv::cvtColor(t, f, cv::COLOR_BGR2GRAY);
      break;
    }
    case CV_8UC4:
    case CV_16UC4: {
      cv::Mat t;
      image.convertTo(t, CV_32F);
      cv::cvtColor(t, f, cv::COLOR_BGRA2GRAY);
      break;
    }
    default:
      break;
  }
  return f;
}

/// 8-bit copy for OpenCV's detectors: the 0.5 % .. 99.5 % intensity range of the region is
/// stretched to 0 .. 255 (16-bit and float images rarely use their full range). Returns false when
/// the region has no contrast.
bool toDetectorImage(const cv::Mat& grey, cv::Mat& out) {
  std::vector<float> values;
  const int step = std::max(1, static_cast<int>(std::sqrt(grey.total() / 200000.0)));
  for (int r = 0; r < grey.rows; r += step) {
    const float* row = grey.ptr<float>(r);
    for (int c = 0; c < grey.cols; c += step) values.push_back(row[c]);
  }
  if (values.size() < 16) return false;
  auto at = [&](double q) {
    auto it = values.begin() + static_cast<long>(q * static_cast<double>(values.size() - 1));
    std::nth_element(values.begin(), it, values.end());
    return static_cast<double>(*it);
  };
  const double lo = at(0.005), hi = at(0.995);
  if (!(hi - lo > 1e-6 * std::max(1.0, std::abs(hi)))) return false;
  grey.convertTo(out, CV_8U, 255.0 / (hi - lo), -lo * 255.0 / (hi - lo));
  return true;
}

/// Bilinear sample of a CV_32FC1 image at (x, y) px (pixel centres at integers).
bool sampleBilinear(const cv::Mat& img, double x, double y, double& value) {
  if (!(x >= 0 && y >= 0 && x <= img.cols - 1 && y <= img.rows - 1)) return false;
  const int x0 = std::min(static_cast<int>(x), img.cols - 2), y0 = std::min(static_cast<int>(y), img.rows - 2);
  const double a = x - x0, b = y - y0;
  const float* r0 = img.ptr<float>(y0);
  const float* r1 = img.ptr<float>(y0 + 1);
  value = (1 - a) * (1 - b) * r0[x0] + a * (1 - b) * r0[x0 + 1] + (1 - a) * b * r1[x0] + a * b * r1[x0 + 1];
  return true;
}

Eigen::Vector2d applyH(const Eigen::Matrix3d& H, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = H * p.homogeneous();
  return q.hnormalized();
}

/// Homography src -> dst by least squares (cv::findHomography without robust loop).
bool fitHomography(const std::vector<Eigen::Vector2d>& src, const std::vector<Eigen::Vector2d>& dst, Eigen::Matrix3d& H) {
  if (src.size() < 4) return false;
  std::vector<cv::Point2d> s, d;
  for (std::size_t i = 0; i < src.size(); ++i) {
    s.emplace_back(src[i].x(), src[i].y());
    d.emplace_back(dst[i].x(), dst[i].y());
  }
  const cv::Mat h = cv::findHomography(s, d, 0);
  if (h.empty()) return false;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) H(r, c) = h.at<double>(r, c);
  return H.allFinite();
}

/// OpenCV's grid (row-major in its own order) re-ordered canonically: column index along image +u,
/// row index along image +v, so [0, 0] is the top-left marker (docs/dataset-format.md). Of the
/// index symmetries that keep the rows x cols shape (flips; transposes too for square symmetric
/// grids) the one whose column and row directions best agree with +u and +v is taken.
/// `*alignment`: the chosen order's cos(column direction, +u) + cos(row direction, +v), 2 for a
/// grid square to the image; below 1 the declared rows run along +u (rows and cols swapped).
/// `turned` (a view turned by a C axis, MarkerExtraction::setTurnedViews): the same directions
/// turned by 90 deg (column direction along +v, row direction along -u) are a second target,
/// the better of the two taken: a proper turn of the upright numbering either way.
std::vector<cv::Point2f> canonicalGrid(const std::vector<cv::Point2f>& pts, int rows, int cols, bool asymmetric,
                                       double* alignment, bool turned = false) {
  struct Map { bool transpose, flip_r, flip_c; };
  std::vector<Map> maps;
  for (int t = 0; t < ((rows == cols && !asymmetric) ? 2 : 1); ++t)
    for (int fr = 0; fr < 2; ++fr)
      for (int fc = 0; fc < 2; ++fc) maps.push_back({t == 1, fr == 1, fc == 1});
  const int row_step = asymmetric ? 2 : 1;  // rows of the same stagger phase
  // The targets (column direction, row direction): upright, and turned 90 deg.
  std::vector<std::pair<cv::Point2d, cv::Point2d>> targets = {{{1, 0}, {0, 1}}};
  if (turned && !asymmetric && rows != cols) targets.push_back({{0, 1}, {-1, 0}});
  double best_score = -1e30;
  std::vector<cv::Point2f> best;
  for (const auto& m : maps) {
    std::vector<cv::Point2f> g(pts.size());
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) {
        int sr = m.flip_r ? rows - 1 - r : r, sc = m.flip_c ? cols - 1 - c : c;
        if (m.transpose) std::swap(sr, sc);
        g[static_cast<std::size_t>(r * cols + c)] = pts[static_cast<std::size_t>(sr * cols + sc)];
      }
    cv::Point2d du(0, 0), dv(0, 0);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c + 1 < cols; ++c) du += cv::Point2d(g[r * cols + c + 1] - g[r * cols + c]);
    for (int r = 0; r + row_step < rows; ++r)
      for (int c = 0; c < cols; ++c) dv += cv::Point2d(g[(r + row_step) * cols + c] - g[r * cols + c]);
    for (const auto& [tu, tv] : targets) {
      const double score = du.dot(tu) / std::max(1e-9, cv::norm(du)) + dv.dot(tv) / std::max(1e-9, cv::norm(dv));
      if (score > best_score) {
        best_score = score;
        best = g;
      }
    }
  }
  if (alignment) *alignment = best_score;
  return best;
}

/// Otsu split of samples: the means of the two classes.
void twoLevels(std::vector<double> values, double& lo, double& hi) {
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  std::vector<double> prefix(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + values[i];
  double best = -1;
  lo = values.front();
  hi = values.back();
  for (std::size_t k = 1; k < n; ++k) {
    const double m0 = prefix[k] / static_cast<double>(k), m1 = (prefix[n] - prefix[k]) / static_cast<double>(n - k);
    const double between = static_cast<double>(k) * static_cast<double>(n - k) * (m1 - m0) * (m1 - m0);
    if (between > best) {
      best = between;
      lo = m0;
      hi = m1;
    }
  }
}

/// Perspective-correct centre of one circle (ours). `H` maps board coordinates around the circle's
/// nominal centre (mm, origin at the centre) to image px. The image of a circle is an ellipse
/// whose centre is not the image of the circle's centre (the offset grows with radius^2 and
/// tilt); the centroid taken on the board plane is. Samples on the board plane in a disc around
/// the current centre, weights w = clamp((I - bg) / (fg - bg), 0, 1) (the coverage of an edge
/// pixel, so anti-aliased edges count by their area), centroid, re-centre, shrink the disc to the
/// measured radius plus a margin, repeat until it moves less than 1e-4 mm.
bool refineCircle(const cv::Mat& grey, const Eigen::Matrix3d& H, double window_mm, bool light,
                  Eigen::Vector2d& centre_image) {
  // Local scale, px per mm, from the homography's Jacobian at the centre.
  const Eigen::Vector3d h0 = H * Eigen::Vector3d(0, 0, 1);
  const double eps = 1e-3;
  const Eigen::Vector2d p0 = h0.hnormalized();
  const Eigen::Vector2d px = applyH(H, {eps, 0}), py = applyH(H, {0, eps});
  Eigen::Matrix2d J;
  J.col(0) = (px - p0) / eps;
  J.col(1) = (py - p0) / eps;
  const double px_per_mm = std::sqrt(std::abs(J.determinant()));
  if (!(px_per_mm > 0)) return false;
  const double mm_per_px = 1.0 / px_per_mm;

  Eigen::Vector2d q(0, 0);
  double radius_window = window_mm;
  double bg = 0, fg = 0, radius = -1;
  for (int iter = 0; iter < 12; ++iter) {
    const double step = std::max(0.4 * mm_per_px, radius_window / 40.0);
    std::vector<Eigen::Vector3d> samples;  // x, y (mm), intensity
    const int n = static_cast<int>(std::ceil(radius_window / step));
    for (int iy = -n; iy <= n; ++iy)
      for (int ix = -n; ix <= n; ++ix) {
        const Eigen::Vector2d d(ix * step, iy * step);
        if (d.squaredNorm() > radius_window * radius_window) continue;
        const Eigen::Vector2d b = q + d;
        const Eigen::Vector2d im = applyH(H, b);
        double value = 0;
        if (!sampleBilinear(grey, im.x(), im.y(), value)) return false;
        samples.emplace_back(b.x(), b.y(), light ? value : -value);
      }
    if (samples.size() < 16) return false;
    if (iter == 0) {
      std::vector<double> values;
      values.reserve(samples.size());
      for (const auto& s : samples) values.push_back(s.z());
      twoLevels(values, bg, fg);
      if (!(fg - bg > 1e-6)) return false;
    }
    Eigen::Vector2d sum(0, 0);
    double wsum = 0;
    for (const auto& s : samples) {
      const double w = std::clamp((s.z() - bg) / (fg - bg), 0.0, 1.0);
      sum += w * s.head<2>();
      wsum += w;
    }
    if (!(wsum > 0)) return false;
    const Eigen::Vector2d q_new = sum / wsum;
    radius = std::sqrt(wsum * step * step / calib::kPi);
    const double moved = (q_new - q).norm();
    q = q_new;
    const double next_window = std::min(window_mm, radius + 3.0 * mm_per_px + 0.1 * radius);
    if (moved < 1e-4 && std::abs(next_window - radius_window) < 0.5 * mm_per_px && iter > 0) break;
    radius_window = next_window;
  }
  centre_image = applyH(H, q);
  return centre_image.allFinite();
}

/// Chessboard corner refinement by point symmetry (ours). Around an inner corner the print is
/// point-symmetric: I(c + d) = I(c - d) (opposite squares have the same colour), and so is its
/// image under any affine map and any point-symmetric blur, i.e. locally under perspective. The
/// corner c minimizes E(c) = sum_d w(d) (I(c + d) - I(c - d))^2 over a disc of radius_px with
/// Gaussian weights; Gauss-Newton with J_d = grad I(c + d) - grad I(c - d). Unlike gradient-
/// orthogonality (cornerSubPix), the estimate is unbiased on blurred, anti-aliased edges.
bool refineCornerSymmetric(const cv::Mat& grey, double radius_px, Eigen::Vector2d& c) {
  const double sigma = 0.5 * radius_px;
  const int n = static_cast<int>(std::ceil(radius_px));
  auto sample = [&](double x, double y, double& v, Eigen::Vector2d& g) {
    double xm = 0, xp = 0, ym = 0, yp = 0;
    if (!sampleBilinear(grey, x, y, v) || !sampleBilinear(grey, x - 0.5, y, xm) || !sampleBilinear(grey, x + 0.5, y, xp) ||
        !sampleBilinear(grey, x, y - 0.5, ym) || !sampleBilinear(grey, x, y + 0.5, yp))
      return false;
    g = Eigen::Vector2d(xp - xm, yp - ym);
    return true;
  };
  for (int iter = 0; iter < 20; ++iter) {
    Eigen::Matrix2d JtJ = Eigen::Matrix2d::Zero();
    Eigen::Vector2d Jtr = Eigen::Vector2d::Zero();
    for (int dy = -n; dy <= n; ++dy)
      for (int dx = 0; dx <= n; ++dx) {
        if (dx == 0 && dy <= 0) continue;  // each pair (d, -d) once
        const double r2 = dx * dx + dy * dy;
        if (r2 > radius_px * radius_px) continue;
        const double w = std::exp(-r2 / (2 * sigma * sigma));
        double a = 0, b = 0;
        Eigen::Vector2d ga, gb;
        if (!sample(c.x() + dx, c.y() + dy, a, ga) || !sample(c.x() - dx, c.y() - dy, b, gb)) return false;
        const double r = a - b;
        const Eigen::Vector2d J = ga - gb;
        JtJ.noalias() += w * J * J.transpose();
        Jtr += w * J * r;
      }
    if (!(std::abs(JtJ.determinant()) > 1e-12)) return false;
    const Eigen::Vector2d step = -JtJ.ldlt().solve(Jtr);
    if (!step.allFinite() || step.norm() > radius_px) return false;
    c += step;
    if (step.norm() < 1e-5) break;
  }
  return c.allFinite();
}

/// The shade of the chessboard square diagonally outside corner [0, 0] (MarkerExtractionResult::
/// corner_square), from the canonical corners `pts` on `grey`. Square S(i, j) spans corners
/// [i, j] to [i + 1, j + 1] (i, j from -1, the board's outer corners taking the indices beyond
/// the grid), so S(-1, -1) is the one outside [0, 0]; neighbouring squares alternate, so S(i, j)
/// has S(-1, -1)'s colour when i + j is even. Around corner [r, c] the squares S(r - 1, c - 1)
/// (up-left) and S(r, c) (down-right) therefore have S(-1, -1)'s colour when r + c is even, and
/// the other two squares the other colour. Each corner votes with
/// the sign of (mean of its diagonal squares - mean of the other two), flipped for odd r + c;
/// intensity is compared only within a corner, so vignetting and uneven light do not matter.
SquareShade chessboardCornerSquare(const cv::Mat& grey, const std::vector<cv::Point2f>& pts, int rows, int cols) {
  auto at = [&](int r, int c) { return Eigen::Vector2d(pts[r * cols + c].x, pts[r * cols + c].y); };
  // The local grid step along a row / a column: central differences, one-sided at the border.
  auto step = [&](int r, int c, bool along_row) {
    const int n = along_row ? cols : rows, i = along_row ? c : r;
    auto p = [&](int k) { return along_row ? at(r, k) : at(k, c); };
    if (i == 0) return Eigen::Vector2d(p(1) - p(0));
    if (i == n - 1) return Eigen::Vector2d(p(n - 1) - p(n - 2));
    return Eigen::Vector2d(0.5 * (p(i + 1) - p(i - 1)));
  };
  // Mean intensity of a square around its centre, sampled within +-0.2 of its side (away from
  // the blurred edges).
  auto squareMean = [&](const Eigen::Vector2d& centre, const Eigen::Vector2d& du, const Eigen::Vector2d& dv,
                        double& mean) {
    double sum = 0;
    for (int i = -1; i <= 1; ++i)
      for (int j = -1; j <= 1; ++j) {
        const Eigen::Vector2d q = centre + 0.2 * i * du + 0.2 * j * dv;
        double value = 0;
        if (!sampleBilinear(grey, q.x(), q.y(), value)) return false;
        sum += value;
      }
    mean = sum / 9.0;
    return true;
  };
  int light = 0, dark = 0;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const Eigen::Vector2d p = at(r, c), du = step(r, c, true), dv = step(r, c, false);
      double toward = 0, away = 0, across1 = 0, across2 = 0;  // S(r-1, c-1), S(r, c), S(r-1, c), S(r, c-1)
      if (!squareMean(p - 0.5 * du - 0.5 * dv, du, dv, toward) || !squareMean(p + 0.5 * du + 0.5 * dv, du, dv, away) ||
          !squareMean(p + 0.5 * du - 0.5 * dv, du, dv, across1) || !squareMean(p - 0.5 * du + 0.5 * dv, du, dv, across2))
        continue;
      double contrast = (toward + away) - (across1 + across2);
      if ((r + c) % 2 == 1) contrast = -contrast;
      if (contrast > 0) ++light;
      if (contrast < 0) ++dark;
    }
  // A clear majority of all corners, so a few corners under glare or holes cannot decide it.
  const int needed = (3 * rows * cols + 3) / 4;
  if (light >= needed) return SquareShade::light;
  if (dark >= needed) return SquareShade::dark;
  return SquareShade::unknown;
}

struct Attempt {
  bool ok = false;
  std::vector<cv::Point2f> points;  // OpenCV's order, coarse-image coordinates
  Polarity polarity = Polarity::automatic;
};

std::string gridName(const calib::Board& b) {
  std::ostringstream os;
  os << b.rows << " x " << b.cols << " (rows x cols) " << toString(b.pattern);
  return os.str();
}

/// The images the detectors work on: the search area of the image as float grey at full
/// resolution, and an 8-bit copy downscaled by `k` for the detectors themselves (pixel centres:
/// full = k * coarse + (k - 1) / 2).
struct SearchImages {
  cv::Rect roi;                // the search area in the image, px
  cv::Mat grey;                // float grey of the search area, full resolution
  cv::Mat coarse8;             // 8-bit grey downscaled by k
  cv::Mat coarse8_inverted;    // 255 - coarse8: a light-on-dark print seen as dark on light
  int k = 1;
  bool try_dark = true;        // the polarities to try (ExtractionSettings::polarity)
  bool try_light = true;

  cv::Point2f toFull(cv::Point2f p) const {
    return cv::Point2f(static_cast<float>(k) * p.x + 0.5f * static_cast<float>(k - 1),
                       static_cast<float>(k) * p.y + 0.5f * static_cast<float>(k - 1));
  }
};

/// The search images of `image`; empty `message` when they could be made, otherwise why not.
SearchImages makeSearchImages(const cv::Mat& image, const ExtractionSettings& settings, std::string& message) {
  SearchImages s;
  s.roi = settings.roi.area() > 0 ? settings.roi & cv::Rect(0, 0, image.cols, image.rows)
                                  : cv::Rect(0, 0, image.cols, image.rows);
  if (!supportedImageType(image.type())) {
    message = settings.label + ": unsupported image type " + cv::typeToString(image.type()) + "; give " +
              supportedImageTypeNames();
    return s;
  }
  // Only the search area is converted (the board's region, not the whole image).
  if (s.roi.area() > 0) s.grey = toFloatGrey(image(s.roi));
  cv::Mat grey8;
  if (!toDetectorImage(s.grey, grey8)) {
    message = settings.label + ": the image has no contrast in the board region (uniform); check the exposure";
    return s;
  }
  // Coarse pass: the detector on a copy downscaled by k.
  while (static_cast<double>(s.roi.area()) / (s.k * s.k) > settings.coarse_max_pixels && s.k < 16) s.k *= 2;
  if (s.k > 1)
    cv::resize(grey8, s.coarse8, cv::Size(grey8.cols / s.k, grey8.rows / s.k), 0, 0, cv::INTER_AREA);
  else
    s.coarse8 = grey8;
  s.coarse8_inverted = 255 - s.coarse8;
  s.try_dark = settings.polarity != Polarity::light_on_dark;
  s.try_light = settings.polarity != Polarity::dark_on_light;
  return s;
}

// ------------------------------------------------------------------------------------ ChArUco

/// The offset of OpenCV's ChArUco corners from the integer-centre convention, px of the image
/// they were detected in (see detectCharuco).
#if CV_VERSION_MAJOR > 4 || (CV_VERSION_MAJOR == 4 && (CV_VERSION_MINOR > 5 || (CV_VERSION_MINOR == 5 && CV_VERSION_REVISION >= 4)))
constexpr float kOpenCvCharucoShiftPx = 0.5f;
#else
constexpr float kOpenCvCharucoShiftPx = 0.0f;
#endif

/// ChArUco corners (integer-centre convention, full resolution) refined in place as chessboard
/// corners are (refineChessboardCorners): cornerSubPix, then the point-symmetry refinement.
/// Around a ChArUco corner the print is point-symmetric only inside the white rim of the two
/// marker squares: the markers themselves differ. The rim is (square - marker) / 2 wide, so the
/// nearest marker point is rim x sqrt(2) from the corner; both windows stay within 0.9 of that,
/// scaled by the corner's own square size in px (the distance to its nearest detected corner,
/// which follows perspective; `square_px` when it has no neighbour or one farther than 1.5 x it).
void refineCharucoCorners(const cv::Mat& grey, const calib::Board& board, double square_px,
                          std::vector<cv::Point2f>& pts) {
  const double rim = 0.5 * (1.0 - board.marker_mm / board.square_mm);  // of the square
  const std::vector<cv::Point2f> start = pts;
  const int win = std::clamp(static_cast<int>(0.9 * rim * square_px), 2, 15);  // half side: corners at win sqrt(2)
  cv::cornerSubPix(grey, pts, cv::Size(win, win), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-5));
  for (std::size_t i = 0; i < pts.size(); ++i) {
    // cornerSubPix may wander off when the window holds no corner (a hidden one): keep OpenCV's.
    if (!(cv::norm(pts[i] - start[i]) < 2.0)) pts[i] = start[i];
    double nearest = 1e30;
    for (std::size_t j = 0; j < pts.size(); ++j)
      if (j != i) nearest = std::min(nearest, static_cast<double>(cv::norm(pts[j] - pts[i])));
    const double local = nearest < 1.5 * square_px && nearest > 0.5 * square_px ? nearest : square_px;
    Eigen::Vector2d corner(pts[i].x, pts[i].y);
    const Eigen::Vector2d before = corner;
    if (refineCornerSymmetric(grey, std::clamp(0.9 * std::sqrt(2.0) * rim * local, 2.0, 40.0), corner) &&
        (corner - before).norm() < 1.0)
      pts[i] = cv::Point2f(static_cast<float>(corner.x()), static_cast<float>(corner.y()));
  }
}

/// ChArUco corners (OpenCV aruco), named by their corner id, in id order.
void detectCharuco(const cv::Mat& image, const ExtractionSettings& settings, const SearchImages& s,
                   MarkerExtractionResult& result, std::vector<DetectedMarker>& markers) {
  const calib::Board& board = settings.board;
  const auto charuco = makeCharucoBoard(board);
  if (!charuco) {
    result.message = settings.label + ": unknown ArUco dictionary '" + board.dictionary +
                     "'; use an OpenCV name such as DICT_6X6_250 or DICT_5X5_100";
    return;
  }
  const auto& dictionary = charuco->dictionary;
  const auto params = cv::aruco::DetectorParameters::create();
  std::vector<cv::Point2f> best_corners;
  std::vector<int> best_ids;
  double best_square_px = 0;
  int markers_seen = 0;
  // The ArUco detector's thresholds are tuned to ordinary 8-bit photos: an 8-bit image is
  // also tried as it is (unstretched), and the attempt with the most corners is kept.
  std::vector<cv::Mat> plain;
  if (image.depth() == CV_8U) {
    cv::Mat p8;
    s.grey.convertTo(p8, CV_8U);
    if (s.k > 1) cv::resize(p8, p8, s.coarse8.size(), 0, 0, cv::INTER_AREA);
    plain.push_back(p8);
  }
  plain.push_back(s.coarse8);
  for (int pass = 0; pass < 2 * static_cast<int>(plain.size()); ++pass) {
    const bool inverted = pass % 2 == 1;
    if ((inverted && !s.try_light) || (!inverted && !s.try_dark)) continue;
    if (static_cast<int>(best_ids.size()) == board.markerCount()) break;
    const cv::Mat& base = plain[static_cast<std::size_t>(pass / 2)];
    const cv::Mat img = inverted ? cv::Mat(255 - base) : base;
    std::vector<std::vector<cv::Point2f>> marker_corners;
    std::vector<int> marker_ids;
    cv::aruco::detectMarkers(img, dictionary, marker_corners, marker_ids, params);
    if (marker_ids.empty()) continue;
    std::vector<cv::Point2f> corners;
    std::vector<int> ids;
    cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, img, charuco, corners, ids);
    if (ids.size() > best_ids.size()) {
      best_corners = corners;
      best_ids = ids;
      markers_seen = static_cast<int>(marker_ids.size());
      result.polarity = inverted ? Polarity::light_on_dark : Polarity::dark_on_light;
      double side = 0;
      for (const auto& mc : marker_corners) side += cv::norm(mc[1] - mc[0]);
      best_square_px = s.k * side / static_cast<double>(marker_corners.size()) * board.square_mm / board.marker_mm;
    }
  }
  if (static_cast<int>(best_ids.size()) < std::max(1, settings.min_charuco_corners)) {
    std::ostringstream os;
    os << settings.label << ": found " << best_ids.size() << " ChArUco corners (" << markers_seen
       << " ArUco markers of " << board.dictionary << "), at least " << std::max(1, settings.min_charuco_corners)
       << " needed; check the dictionary, squares_x x squares_y (" << board.squares_x << " x " << board.squares_y
       << ") and that the board is in view";
    result.message = os.str();
    return;
  }
  // Pixel centres at integers, as everywhere else here (issue 12 part 11): OpenCV's own
  // cornerSubPix and findChessboardCorners, projectPoints, and the organized cloud, whose point
  // (u, v) is measured through the centre of pixel (u, v). OpenCV's ChArUco corners are not: since
  // 4.5.4 (opencv_contrib PR 3024) interpolateCornersCharuco refines at p - (0.5, 0.5) and returns
  // the result + (0.5, 0.5), i.e. in the pixel-corner convention (pixel (i, j) spans [i, i + 1)),
  // half a pixel down-right of the saddle cornerSubPix finds (measured on the real ChArUco photos
  // and on area-sampled synthetic boards: docs/accuracy.md). Undo that shift in the image OpenCV
  // worked on, then refine at full resolution as chessboard corners are refined, so the result
  // does not rest on the shift's exact value.
  for (auto& c : best_corners) c = s.toFull(c - cv::Point2f(kOpenCvCharucoShiftPx, kOpenCvCharucoShiftPx));
  refineCharucoCorners(s.grey, board, best_square_px, best_corners);
  std::vector<std::size_t> order(best_ids.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return best_ids[a] < best_ids[b]; });
  for (const auto i : order) {
    DetectedMarker m;
    m.u = best_corners[i].x + s.roi.x;
    m.v = best_corners[i].y + s.roi.y;
    m.id = best_ids[i];  // ChArUco markers are named by their corner id alone
    markers.push_back(m);
  }
  result.markers_found = static_cast<int>(markers.size());
  result.ok = true;
}

// -------------------------------------------------------------------------------------- grids

/// OpenCV's chessboard detectors, in the coarse image.
Attempt findChessboard(const calib::Board& board, const SearchImages& s) {
  const cv::Size pattern_size(board.cols, board.rows);  // OpenCV: points per row, rows
  const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;
  Attempt found;
  std::vector<cv::Point2f> corners;
  // Dark-on-light first, then the inverted image (a light-on-dark print), with OpenCV's fast
  // check (a quick refusal when there is no board: the exhaustive quad search can take minutes
  // on a textured image without one). Then the sector-based detector (findChessboardCornersSB)
  // on a copy of at most ~0.5 Mpx, which finds boards under strong perspective or blur; the
  // full-resolution refinement afterwards makes up for the resolution.
  for (int inv = 0; inv < 2 && !found.ok; ++inv) {
    if ((inv == 1 && !s.try_light) || (inv == 0 && !s.try_dark)) continue;
    found.ok = cv::findChessboardCorners(inv ? s.coarse8_inverted : s.coarse8, pattern_size, corners,
                                         flags | cv::CALIB_CB_FAST_CHECK);
    if (found.ok) found.polarity = inv ? Polarity::light_on_dark : Polarity::dark_on_light;
  }
  if (!found.ok) {
    int k_sb = 1;
    while (static_cast<double>(s.coarse8.total()) / (k_sb * k_sb) > 0.5e6 && k_sb < 16) k_sb *= 2;
    cv::Mat small = s.coarse8;
    if (k_sb > 1) cv::resize(s.coarse8, small, cv::Size(s.coarse8.cols / k_sb, s.coarse8.rows / k_sb), 0, 0, cv::INTER_AREA);
    for (int inv = 0; inv < 2 && !found.ok; ++inv) {
      if ((inv == 1 && !s.try_light) || (inv == 0 && !s.try_dark)) continue;
      const cv::Mat img = inv ? cv::Mat(255 - small) : small;
      // Exhaustive rather than with NORMALIZE_IMAGE: on real IR images (a Kinect v2's, with bright
      // highlights and boards at 1-2 m) the histogram equalisation loses boards it finds without,
      // and the exhaustive search finds the rest, for about the same time (docs/accuracy.md).
      found.ok = cv::findChessboardCornersSB(img, pattern_size, corners, cv::CALIB_CB_EXHAUSTIVE);
      if (found.ok) {
        found.polarity = inv ? Polarity::light_on_dark : Polarity::dark_on_light;
        for (auto& p : corners)
          p = cv::Point2f(static_cast<float>(k_sb) * p.x + 0.5f * static_cast<float>(k_sb - 1),
                          static_cast<float>(k_sb) * p.y + 0.5f * static_cast<float>(k_sb - 1));
      }
    }
  }
  if (found.ok) found.points = corners;
  return found;
}

/// OpenCV's circle-grid detector (blobs of either shade, then with clustering), in the coarse image.
Attempt findCircleGrid(const calib::Board& board, const SearchImages& s) {
  const cv::Size pattern_size(board.cols, board.rows);  // OpenCV: points per row, rows
  cv::SimpleBlobDetector::Params params;
  params.minArea = 6;
  params.maxArea = static_cast<float>(s.coarse8.total()) / static_cast<float>(board.markerCount());
  params.minDistBetweenBlobs = 3;
  const int flags =
      board.pattern == calib::Pattern::asymmetric_circles ? cv::CALIB_CB_ASYMMETRIC_GRID : cv::CALIB_CB_SYMMETRIC_GRID;
  Attempt found;
  for (int pass = 0; pass < 2 && !found.ok; ++pass) {
    for (int light = 0; light < 2 && !found.ok; ++light) {
      if ((light == 1 && !s.try_light) || (light == 0 && !s.try_dark)) continue;
      params.blobColor = light ? 255 : 0;
      const auto detector = cv::SimpleBlobDetector::create(params);
      std::vector<cv::Point2f> centres;
      found.ok = cv::findCirclesGrid(s.coarse8, pattern_size, centres,
                                     flags | (pass == 1 ? cv::CALIB_CB_CLUSTERING : 0), detector);
      if (found.ok) {
        found.points = centres;
        found.polarity = light ? Polarity::light_on_dark : Polarity::dark_on_light;
      }
    }
  }
  return found;
}

std::string gridNotFoundMessage(const ExtractionSettings& settings, const SearchImages& s) {
  const calib::Board& board = settings.board;
  std::ostringstream os;
  os << settings.label << ": the " << gridName(board) << " board was not found in the image (tried "
     << (s.try_dark && s.try_light ? "both polarities" : std::string(toString(settings.polarity)))
     << (settings.searched.empty() ? "" : "; " + settings.searched) << "); check that the whole board is in view and not hidden, and that rows x cols count the markers as seen"
     << (board.pattern == calib::Pattern::chessboard ? " (inner corners of a chessboard)" : " (circles)");
  return os.str();
}

/// Chessboard corners in `pts` (canonical order, full resolution) refined in place: OpenCV's
/// cornerSubPix, then the point-symmetry refinement.
void refineChessboardCorners(const cv::Mat& grey, int rows, int cols, std::vector<cv::Point2f>& pts) {
  // Local marker spacing in px (median over grid neighbours along rows).
  std::vector<double> spacing;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c + 1 < cols; ++c) spacing.push_back(cv::norm(pts[r * cols + c + 1] - pts[r * cols + c]));
  std::nth_element(spacing.begin(), spacing.begin() + static_cast<long>(spacing.size() / 2), spacing.end());
  const double spacing_px = spacing[spacing.size() / 2];  // between neighbours of a row

  // Sub-pixel saddle points (OpenCV cornerSubPix) at full resolution on the float image; the
  // half window (0.35 x the corner spacing) never reaches the next corner.
  const int win = std::clamp(static_cast<int>(0.35 * spacing_px), 2, 25);
  cv::cornerSubPix(grey, pts, cv::Size(win, win), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-5));
  // Then the point-symmetry refinement, with a disc inside the corner's four squares (the
  // smallest distance to a grid neighbour bounds it under perspective).
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      double nearest = 1e30;
      const cv::Point2f& p = pts[r * cols + c];
      const int nb[4][2] = {{r - 1, c}, {r + 1, c}, {r, c - 1}, {r, c + 1}};
      for (const auto& q : nb)
        if (q[0] >= 0 && q[0] < rows && q[1] >= 0 && q[1] < cols) nearest = std::min(nearest, cv::norm(pts[q[0] * cols + q[1]] - p));
      Eigen::Vector2d corner(p.x, p.y);
      const Eigen::Vector2d start = corner;
      if (refineCornerSymmetric(grey, std::clamp(0.45 * nearest, 2.0, 40.0), corner) && (corner - start).norm() < 2.0)
        pts[r * cols + c] = cv::Point2f(static_cast<float>(corner.x()), static_cast<float>(corner.y()));
    }
}

/// Circle centres in `pts` (canonical order, full resolution) refined in place: two rounds of the
/// perspective-correct centroid, each with a homography fitted to the marker's grid neighbourhood
/// (within 2 grid steps; 3 rows for staggered grids), which follows lens distortion better than
/// one homography for the whole board.
void refineCircleCentres(const cv::Mat& grey, const calib::Board& board, int shift, bool light,
                         std::vector<cv::Point2f>& pts) {
  const bool asymmetric = board.pattern == calib::Pattern::asymmetric_circles;
  const int rows = board.rows, cols = board.cols;
  auto boardPos = [&](int r, int c) { return board.position(calib::MarkerRef{r, c, -1}, shift); };
  const double nn_mm = asymmetric ? board.spacing_mm / std::sqrt(2.0) : board.spacing_mm;
  const double window_mm = 0.45 * nn_mm;
  const int reach_r = asymmetric ? 3 : 2, reach_c = 2;
  for (int round = 0; round < 2; ++round) {
    std::vector<cv::Point2f> refined = pts;
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) {
        const Eigen::Vector2d b0 = boardPos(r, c);
        std::vector<Eigen::Vector2d> src, dst;
        for (int rr = std::max(0, r - reach_r); rr <= std::min(rows - 1, r + reach_r); ++rr)
          for (int cc = std::max(0, c - reach_c); cc <= std::min(cols - 1, c + reach_c); ++cc) {
            src.push_back(boardPos(rr, cc) - b0);
            const cv::Point2f& p = pts[rr * cols + cc];
            dst.emplace_back(p.x, p.y);
          }
        Eigen::Matrix3d H;
        Eigen::Vector2d centre;
        if (fitHomography(src, dst, H) && refineCircle(grey, H, window_mm, light, centre))
          refined[r * cols + c] = cv::Point2f(static_cast<float>(centre.x()), static_cast<float>(centre.y()));
      }
    pts = refined;
  }
}

/// Consistency: RMS distance of the markers to one homography of the board model, px; nullopt
/// when no homography could be fitted.
std::optional<double> homographyRmsPx(const calib::Board& board, int shift, const std::vector<cv::Point2f>& pts) {
  std::vector<Eigen::Vector2d> src, dst;
  for (int r = 0; r < board.rows; ++r)
    for (int c = 0; c < board.cols; ++c) {
      src.push_back(board.position(calib::MarkerRef{r, c, -1}, shift));
      dst.emplace_back(pts[r * board.cols + c].x, pts[r * board.cols + c].y);
    }
  Eigen::Matrix3d H;
  if (!fitHomography(src, dst, H)) return std::nullopt;
  double ss = 0;
  for (std::size_t i = 0; i < src.size(); ++i) ss += (applyH(H, src[i]) - dst[i]).squaredNorm();
  return std::sqrt(ss / static_cast<double>(src.size()));
}

/// Chessboards and circle grids: OpenCV's detector on the coarse image, the canonical order,
/// then the sub-pixel refinement at full resolution.
void detectGrid(const ExtractionSettings& settings, const SearchImages& s, MarkerExtractionResult& result,
                std::vector<DetectedMarker>& markers) {
  const calib::Board& board = settings.board;
  const bool asymmetric = board.pattern == calib::Pattern::asymmetric_circles;
  const Attempt found = board.pattern == calib::Pattern::chessboard ? findChessboard(board, s) : findCircleGrid(board, s);
  if (!found.ok || static_cast<int>(found.points.size()) != board.markerCount()) {
    result.message = gridNotFoundMessage(settings, s);
    return;
  }
  result.polarity = found.polarity;
  std::vector<cv::Point2f> full = found.points;
  for (auto& p : full) p = s.toFull(p);
  double alignment = 2.0;
  std::vector<cv::Point2f> pts = canonicalGrid(full, board.rows, board.cols, asymmetric, &alignment, settings.turned_views);
  if (board.rows != board.cols && alignment < 1.0) {
    // The grid's rows run along +u: the image shows a cols x rows board (issue 12, part 4).
    result.board_definition_wrong = true;
    result.message = settings.label + ": the board's " + std::to_string(board.cols) + " columns run down the image (along +v) and its " +
                     std::to_string(board.rows) +
                     " rows across it: markers are numbered as the image shows them, columns to the right, so swap "
                     "rows and cols in dataset.yaml (rows: " + std::to_string(board.cols) + ", cols: " +
                     std::to_string(board.rows) + ")";
    return;
  }

  // Row shift of an asymmetric grid: does row 1 start right (+1) or left (-1) of row 0?
  int shift = +1;
  if (asymmetric) {
    const cv::Point2f du = pts[static_cast<std::size_t>(board.cols - 1)] - pts[0];
    const cv::Point2f d = pts[static_cast<std::size_t>(board.cols)] - pts[0];
    shift = (d.x * du.x + d.y * du.y) >= 0 ? +1 : -1;
  }
  result.row_shift_sign = shift;

  if (board.pattern == calib::Pattern::chessboard) {
    refineChessboardCorners(s.grey, board.rows, board.cols, pts);
    result.corner_square = chessboardCornerSquare(s.grey, pts, board.rows, board.cols);
  } else {
    refineCircleCentres(s.grey, board, shift, found.polarity == Polarity::light_on_dark, pts);
  }
  if (const auto rms = homographyRmsPx(board, shift, pts)) result.homography_rms_px = *rms;

  for (int r = 0; r < board.rows; ++r)
    for (int c = 0; c < board.cols; ++c) {
      DetectedMarker m;
      m.u = static_cast<double>(pts[r * board.cols + c].x) + s.roi.x;
      m.v = static_cast<double>(pts[r * board.cols + c].y) + s.roi.y;
      m.row = r;
      m.col = c;
      m.id = r * board.cols + c;
      markers.push_back(m);
    }
  result.markers_found = static_cast<int>(markers.size());
  result.ok = true;
}

}  // namespace

MarkerExtractionResult detectMarkers(const cv::Mat& image, const ExtractionSettings& settings,
                                     std::vector<DetectedMarker>& markers) {
  markers.clear();
  MarkerExtractionResult result;
  result.markers_expected = settings.board.markerCount();
  std::string message;
  const SearchImages search = makeSearchImages(image, settings, message);
  if (!message.empty()) {
    result.message = message;
    return result;
  }
  result.coarse_factor = search.k;
  if (settings.board.pattern == calib::Pattern::charuco) {
    detectCharuco(image, settings, search, result, markers);
  } else {
    detectGrid(settings, search, result, markers);
  }
  return result;
}

}  // namespace detail
}  // namespace gantrycal::filters

template class gantrycal::filters::MarkerExtraction<pcl::PointXYZ>;
template class gantrycal::filters::MarkerExtraction<pcl::PointXYZI>;
template class gantrycal::filters::MarkerExtraction<pcl::PointXYZRGB>;
template class gantrycal::filters::MarkerExtraction<pcl::PointXYZRGBA>;
