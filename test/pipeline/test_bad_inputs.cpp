// The bad-input corpus of issue 7 (test/data/bad/cases.yaml, described in its README.md): every
// case runs through the real gantrycal binary and must end with its exit code (never a signal)
// and a message holding its words; a failing `calibrate` must leave an earlier calibration.yaml
// in --out byte for byte and write nothing but report.json beside it.
#include "cli_runner.h"
#include "corpus.h"
#include "test_support.h"

#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/simulator.h>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;
using namespace gantrycal;
using namespace gantrycal::pipeline;

namespace {

const fs::path& corpusDir() {
  static const fs::path dir = test::sourceDir() / "test" / "data" / "bad";
  return dir;
}

/// One entry of cases.yaml: command validate | calibrate | inspect; `out` empty: a folder with a
/// calibration.yaml.
struct BadCase : test::CorpusCase {
  std::string input;   ///< static: relative to test/data/bad
  std::string recipe;  ///< generated at test time (recipes below)
};

const std::set<std::string> kRecipes{"unchanged",          "two_captures",  "collinear_moves",
                                     "tiny_moves",         "cloud_units_1000", "board_missing",
                                     "board_partly_out_of_view", "board_rotated", "board_mirrored",
                                     "contacts_in_metres", "contacts_disagree"};
const std::set<std::string> kOutSetups{"below_a_file", "is_a_file", "report_json_is_a_folder",
                                       "report_html_is_a_folder"};

std::vector<BadCase> loadCases() {
  return test::loadCorpus<BadCase>((corpusDir() / "cases.yaml").string(), "gantrycal-bad-inputs/1",
                                   [](const std::string& key, const YAML::Node& value, BadCase& c) {
                                     if (key == "input") {
                                       c.input = value.as<std::string>();
                                     } else if (key == "recipe") {
                                       c.recipe = value.as<std::string>();
                                     } else {
                                       return false;
                                     }
                                     return true;
                                   });
}


std::string readBytes(const fs::path& file) { return readFile(file); }

/// What a failing run must not touch.
const std::string kEarlierCalibration =
    "format: gantrycal-calibration/1\n"
    "# written by an earlier, successful run; a failing run must leave this file byte for byte\n"
    "rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n"
    "translation: [1.5, -2.25, 60.125]\n";

// ------------------------------------------------------------------------------------------------
// The simulated base and the recipes
// ------------------------------------------------------------------------------------------------

/// One simulated dataset, made once per test process, that every recipe mutates: the reference
/// stop, two 60 mm moves (x, y), a 30 mm move along x (x_half) and two 0.01 mm moves.
struct Base {
  Dataset dataset;  ///< all six captures, ids as named above
  Truth truth;
};

const Base& base() {
  static const Base b = [] {
    const fs::path dir = test::processScratchDir("bad_base");
    SimulatorOptions o = simulatorPreset("paper");
    o.seed = 7007;
    o.width_px = 400;
    o.height_px = 320;
    o.hole_radius_px = 4.0;
    o.cloud_colour = CloudColour::image;  // a PNG beside an x y z cloud: both can be mutated
    o.pcd_encoding = filters::PcdDataFormat::binary;
    o.moves_mm = {{60.0, 0.0, 0.0}, {0.0, 60.0, 0.0}, {30.0, 0.0, 0.0}, {0.01, 0.0, 0.0}, {0.0, 0.01, 0.0}};
    o.check_count = 4;
    const SimulationResult sim = simulateDataset(o, dir);
    Base out;
    out.dataset = loadDataset(sim.dataset_file);
    out.truth = sim.truth;
    const char* ids[] = {"origin", "x", "y", "x_half", "tiny_x", "tiny_y"};
    REQUIRE(out.dataset.captures.size() == 6);
    for (std::size_t k = 0; k < 6; ++k) out.dataset.captures[k].id = ids[k];
    return out;
  }();
  return b;
}

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

Dataset subset(const std::vector<int>& keep) {
  Dataset ds = base().dataset;
  ds.captures.clear();
  for (const int k : keep) ds.captures.push_back(base().dataset.captures[static_cast<std::size_t>(k)]);
  return ds;
}

/// Replaces capture `k` of `ds` by what `mutate` makes of its cloud and image (written to `dir`).
void mutateCapture(Dataset& ds, std::size_t k, const fs::path& dir, const std::function<void(Cloud&, cv::Mat&)>& mutate) {
  CaptureSpec& spec = ds.captures[k];
  REQUIRE(spec.image);
  Cloud cloud;
  REQUIRE(pcl::io::loadPCDFile(spec.cloud.string(), cloud) == 0);
  REQUIRE(cloud.height > 1);
  cv::Mat image = cv::imread(spec.image->string(), cv::IMREAD_UNCHANGED);
  REQUIRE(!image.empty());
  mutate(cloud, image);
  spec.cloud = dir / (spec.id + ".pcd");
  spec.image = dir / (spec.id + ".png");
  REQUIRE(pcl::io::savePCDFileBinary(spec.cloud.string(), cloud) == 0);
  REQUIRE(cv::imwrite(spec.image->string(), image));
}

/// Image positions of the markers of base capture `k` (truth), and the marker spacing in pixels.
std::vector<Eigen::Vector2d> markerPixels(std::size_t k, double* spacing_px) {
  const TruthCapture& tc = base().truth.captures[k];
  std::vector<Eigen::Vector2d> uv;
  for (const auto& m : tc.markers) uv.push_back(m.uv_px);
  *spacing_px = (uv[1] - uv[0]).norm();
  return uv;
}

/// Writes the dataset of `recipe` into `dir` and returns its dataset.yaml.
fs::path makeRecipe(const std::string& recipe, const fs::path& dir) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  Dataset ds = subset({0, 1, 2});
  if (recipe == "two_captures") {
    ds = subset({0, 1});
  } else if (recipe == "collinear_moves") {
    ds = subset({0, 1, 3});
  } else if (recipe == "tiny_moves") {
    ds = subset({0, 4, 5});
  } else if (recipe == "cloud_units_1000") {
    ds.cloud_units = filters::CloudUnits::mm;
    for (std::size_t k = 0; k < ds.captures.size(); ++k) {
      mutateCapture(ds, k, dir, [](Cloud& cloud, cv::Mat&) {
        for (auto& p : cloud) {
          p.x *= 0.001f;
          p.y *= 0.001f;
          p.z *= 0.001f;
        }
      });
    }
  } else if (recipe == "board_missing") {
    // Capture 'y': the board's region of the image painted one flat grey (the print is gone).
    double spacing = 0;
    const auto uv = markerPixels(2, &spacing);
    mutateCapture(ds, 2, dir, [&](Cloud&, cv::Mat& image) {
      double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
      for (const auto& p : uv) {
        u0 = std::min(u0, p.x()), v0 = std::min(v0, p.y()), u1 = std::max(u1, p.x()), v1 = std::max(v1, p.y());
      }
      const int m = static_cast<int>(std::ceil(1.5 * spacing));
      const cv::Rect box = cv::Rect(static_cast<int>(u0) - m, static_cast<int>(v0) - m, static_cast<int>(u1 - u0) + 2 * m,
                                    static_cast<int>(v1 - v0) + 2 * m) &
                           cv::Rect(0, 0, image.cols, image.rows);
      image(box).setTo(cv::mean(image(box)));
    });
  } else if (recipe == "board_partly_out_of_view") {
    // Capture 'x': the grid shifted sideways so that two marker columns at one end leave the
    // image (towards the nearer edge, the shorter shift).
    double spacing = 0;
    const auto uv = markerPixels(1, &spacing);
    const int cols = base().dataset.board.cols;
    double second_min = 1e9, second_max = -1e9;  // u of the columns one in from either end
    for (std::size_t i = 0; i < uv.size(); ++i) {
      if (static_cast<int>(i) % cols == 1) second_min = std::min(second_min, uv[i].x());
      if (static_cast<int>(i) % cols == cols - 2) second_max = std::max(second_max, uv[i].x());
    }
    mutateCapture(ds, 1, dir, [&](Cloud& cloud, cv::Mat& image) {
      const int w = static_cast<int>(cloud.width), h = static_cast<int>(cloud.height);
      const int right = static_cast<int>(std::ceil(w - second_max)) + 2;  // content moves right
      const int left = static_cast<int>(std::ceil(second_min)) + 2;       // content moves left
      const int shift = std::min(right, left);
      REQUIRE(shift > 0);
      REQUIRE(shift < w);
      const int sign = right <= left ? 1 : -1;
      Cloud moved = cloud;
      for (int v = 0; v < h; ++v) {
        for (int u = 0; u < w; ++u) {
          const int from = u - sign * shift;
          moved.at(u, v) = from >= 0 && from < w ? cloud.at(from, v) : pcl::PointXYZ(nan, nan, nan);
        }
      }
      cloud = moved;
      cv::Mat shifted = cv::Mat::zeros(image.size(), image.type());
      const cv::Rect kept(sign > 0 ? 0 : shift, 0, w - shift, h);
      image(kept).copyTo(shifted(cv::Rect(sign > 0 ? shift : 0, 0, w - shift, h)));
      image = shifted;
    });
  } else if (recipe == "board_rotated") {
    // Capture 'y' rotated 180 deg in the grid: point i -> N - 1 - i, the image alike.
    mutateCapture(ds, 2, dir, [](Cloud& cloud, cv::Mat& image) {
      std::reverse(cloud.points.begin(), cloud.points.end());
      cv::rotate(image, image, cv::ROTATE_180);
    });
  } else if (recipe == "board_mirrored") {
    // Capture 'x' mirrored left-right: column u -> W - 1 - u, the image alike.
    mutateCapture(ds, 1, dir, [](Cloud& cloud, cv::Mat& image) {
      for (std::uint32_t v = 0; v < cloud.height; ++v) {
        const auto row = cloud.points.begin() + static_cast<std::ptrdiff_t>(v * cloud.width);
        std::reverse(row, row + cloud.width);
      }
      cv::flip(image, image, 1);
    });
  } else if (recipe == "contacts_in_metres") {
    for (auto& c : ds.contacts) c.base_mm /= 1000.0;
  } else if (recipe == "contacts_disagree") {
    REQUIRE(ds.contacts.size() == 4);
    const Eigen::Vector3d offsets[4] = {{0.5, 0.5, 0.0}, {0.5, 0.0, -1.0}, {0.0, -1.0, 0.0}, {1.0, 0.0, 0.0}};
    for (std::size_t c = 0; c < 4; ++c) ds.contacts[c].base_mm += offsets[c];
  } else {
    REQUIRE(recipe == "unchanged");
  }
  ds.file = dir / "dataset.yaml";
  saveDataset(ds, ds.file);
  return ds.file;
}

// ------------------------------------------------------------------------------------------------
// Running one case
// ------------------------------------------------------------------------------------------------

/// --out of a calibrate or inspect case, prepared as the case says; the scratch folder `dir`.
struct OutFolder {
  fs::path path;              ///< given as --out
  bool has_calibration = false;  ///< a known calibration.yaml was put there
  std::set<std::string> placed;  ///< names put there before the run
};

OutFolder prepareOut(const BadCase& c, const fs::path& dir) {
  OutFolder out;
  out.path = dir / "out";
  if (c.out == "below_a_file") {
    writeFileAtomically(dir / "blocker", "x");
    out.path = dir / "blocker" / "out";
    return out;
  }
  if (c.out == "is_a_file") {
    out.path = dir / "out_file";
    writeFileAtomically(out.path, "x");
    return out;
  }
  fs::create_directories(out.path);
  if (c.command != "calibrate") return out;
  writeFileAtomically(out.path / "calibration.yaml", kEarlierCalibration);
  out.has_calibration = true;
  out.placed.insert("calibration.yaml");
  if (c.out == "report_json_is_a_folder" || c.out == "report_html_is_a_folder") {
    const std::string name = c.out == "report_json_is_a_folder" ? "report.json" : "report.html";
    fs::create_directory(out.path / name);
    out.placed.insert(name);
  }
  return out;
}

/// After a failing calibrate: the earlier calibration.yaml byte for byte, nothing but report.json
/// ("ok": false, the refusal's code) and the refusal's report.html beside it, no temporary left behind.
void checkNothingLost(const BadCase& c, const OutFolder& out) {
  if (c.out == "is_a_file" || c.out == "below_a_file") {
    const fs::path file = c.out == "is_a_file" ? out.path : out.path.parent_path();
    INFO("the regular file in the way of --out must stay as it was");
    CHECK(readBytes(file) == "x");
    return;
  }
  if (!fs::is_directory(out.path)) return;
  if (out.has_calibration) {
    INFO("calibration.yaml in --out must survive a failing run byte for byte");
    CHECK(readBytes(out.path / "calibration.yaml") == kEarlierCalibration);
  }
  for (const auto& entry : fs::directory_iterator(out.path)) {
    const std::string name = entry.path().filename().string();
    INFO("--out holds " << name);
    CHECK((out.placed.count(name) > 0 || name == "report.json" || name == "report.html"));
  }
  if (fs::is_regular_file(out.path / "report.json") && !out.placed.count("report.json")) {
    const auto report = nlohmann::json::parse(readBytes(out.path / "report.json"));
    CHECK(report["ok"] == false);
    CHECK(report["exit_code"] == c.exit_code);
    CHECK(test::refusalsDocumented().count(report["refusal"]["code"].get<std::string>()) == 1);
    if (!out.placed.count("report.html")) {
      CHECK(readBytes(out.path / "report.html").find("<p class='big'>REFUSED</p>") != std::string::npos);
    }
  }
}

/// One case ready to run: its command line and its --out.
struct Prepared {
  const BadCase* c = nullptr;
  std::string cmd;
  OutFolder out;
};

Prepared prepare(const BadCase& c, const fs::path& input) {
  Prepared p;
  p.c = &c;
  const fs::path dir = test::scratchDir("bad_case_" + c.name);
  p.cmd = c.command + " " + test::shellQuote(input.string());
  for (const auto& a : c.args) p.cmd += " " + test::shellQuote(a);
  if (c.command == "calibrate" || c.command == "inspect") {
    p.out = prepareOut(c, dir);
    p.cmd += " --out " + test::shellQuote(p.out.path.string());
  }
  return p;
}

void check(const Prepared& p, const test::CliResult& r) {
  const BadCase& c = *p.c;
  INFO(c.where() << ": " << c.what);
  INFO("gantrycal " << p.cmd << "\n--- exit " << r.code << ", output:\n" << r.output << "---");
  CHECK(r.signal == 0);  // never a crash
  CHECK((r.code == 0 || r.code == 1 || r.code == 2));
  CHECK(r.code == c.exit_code);
  test::checkWords(c, r.output);
  if (c.exit_code != 0) {
    CHECK(r.output.find("error: ") != std::string::npos);
    if (c.command == "calibrate") {
      INFO("the refusal's code line, listed in docs/refusals.md");
      CHECK(test::refusalsDocumented().count(test::refusalCodeIn(r.output)) == 1);
      checkNothingLost(c, p.out);
    }
  } else if (c.command == "calibrate") {
    CHECK(readBytes(p.out.path / "calibration.yaml") != kEarlierCalibration);
  }
}

/// Runs every prepared case, two gantrycal processes at a time (each run is mostly the
/// program's start-up and the per-capture stages), then checks them in manifest order.
void runAll(const std::vector<Prepared>& prepared) {
  std::vector<test::CliResult> results(prepared.size());
  std::atomic<std::size_t> next{0};
  auto worker = [&]() {
    for (std::size_t i = next++; i < prepared.size(); i = next++) results[i] = test::runCliUnchecked(prepared[i].cmd);
  };
  std::thread other(worker);
  worker();
  other.join();
  for (std::size_t i = 0; i < prepared.size(); ++i) {
    INFO(prepared[i].c->where());
    REQUIRE(results[i].code != -1);  // the process started
    check(prepared[i], results[i]);
  }
}

/// A pending case is skipped with a warning, unless GANTRYCAL_BAD_PENDING=1 asks to check it.
bool skipPending(const BadCase& c) { return test::skipPending(c, "GANTRYCAL_BAD_PENDING"); }

}  // namespace

TEST_CASE("bad inputs: the manifest is well formed and covers the list of issue 7", "[bad]") {
  const auto cases = loadCases();
  std::set<std::string> names;
  for (const auto& c : cases) {
    INFO(c.where());
    test::checkCommonFields(c, names);
    CHECK((c.command == "validate" || c.command == "calibrate" || c.command == "inspect"));
    CHECK(c.input.empty() != c.recipe.empty());  // exactly one
    if (!c.input.empty()) CHECK(fs::exists(corpusDir() / c.input));
    if (!c.recipe.empty()) CHECK(kRecipes.count(c.recipe) == 1);
    if (!c.out.empty()) {
      CHECK(c.command == "calibrate");
      CHECK(kOutSetups.count(c.out) == 1);
    }
  }
  for (const char* required :
       {"file_missing", "file_empty", "file_not_a_pcd", "file_truncated_binary", "file_truncated_compressed",
        "file_size_count", "file_type_unknown", "file_count_count", "file_points_mismatch", "file_gigabytes",
        "file_height1", "file_all_nan", "file_no_colour_no_image", "image_wrong_size", "image_16bit",
        "file_infinities", "yaml_syntax_error", "unknown_key", "wrong_type", "duplicate_ids",
        "marker_outside_grid", "two_captures", "collinear_moves", "tiny_moves", "cloud_units_1000",
        "board_missing", "board_partly_out_of_view", "board_rotated", "board_mirrored", "contacts_in_metres",
        "contacts_disagree", "out_below_a_file", "out_is_a_file"}) {
    INFO("issue 7 lists a case the manifest lacks: " << required);
    CHECK(names.count(required) == 1);
  }
}

TEST_CASE("bad inputs: static files and dataset.yaml files", "[bad]") {
  const auto cases = loadCases();
  std::vector<Prepared> prepared;
  for (const auto& c : cases) {
    if (c.input.empty() || skipPending(c)) continue;
    prepared.push_back(prepare(c, corpusDir() / c.input));
  }
  runAll(prepared);
}

TEST_CASE("bad inputs: mutated simulated datasets and the output folder", "[bad]") {
  const auto cases = loadCases();
  std::vector<Prepared> prepared;
  for (const auto& c : cases) {
    if (c.recipe.empty() || skipPending(c)) continue;
    const fs::path dir = test::scratchDir("bad_recipe_" + c.name);
    fs::path input;
    {
      INFO(c.where() << ": making recipe " << c.recipe);
      input = makeRecipe(c.recipe, dir);
    }
    prepared.push_back(prepare(c, input));
  }
  runAll(prepared);
}
