// The pipeline configuration: registry defaults, files, --set, and their errors.
#include "cli_runner.h"
#include "test_support.h"

#include <gantrycal/filters/board_plane_estimation.h>
#include <gantrycal/filters/plane_segmentation.h>
#include <gantrycal/filters/marker_interpolation.h>
#include <gantrycal/calib/eye_in_hand/hand_eye.h>
#include <gantrycal/pipeline/config.h>

using namespace gantrycal;
using namespace gantrycal::pipeline;
using Catch::Matchers::Contains;

TEST_CASE("the registry lists the stages in order, with the stage classes' own defaults", "[config]") {
  std::vector<std::string> names;
  for (const auto& s : stageRegistry()) names.push_back(s.name);
  CHECK(names == std::vector<std::string>{"load", "segment", "extract", "plane", "interpolate", "solve", "report"});
  const PipelineConfig config;
  const filters::PlaneSegmentation<pcl::PointXYZ> seg;
  const filters::BoardPlaneEstimation<pcl::PointXYZ> plane;
  const filters::MarkerInterpolation<pcl::PointXYZ> interp;
  const calib::SolveOptions solve;
  CHECK(config.number("segment", "distance_threshold_mm") == Approx(seg.getDistanceThresholdMm()));
  CHECK(config.integer("segment", "max_iterations") == seg.getMaxIterations());
  CHECK(config.number("plane", "noise_sigmas") == Approx(plane.getNoiseSigmas()));
  CHECK(config.number("plane", "min_threshold_mm") == Approx(plane.getMinThresholdMm()));
  CHECK(config.number("plane", "area_margin") == Approx(plane.getAreaMargin()));
  CHECK(config.integer("plane", "min_points") == plane.getMinPoints());
  CHECK(config.text("interpolate", "method") == "ray_plane");
  CHECK(config.number("interpolate", "ray_radius_px") == Approx(interp.getRayRadiusPx()));
  CHECK(config.text("solve", "method") == "procrustes");
  CHECK(config.flag("solve", "refine") == solve.refine);
  CHECK(config.number("solve", "contact_sigma_mm") == Approx(solve.noise.contact_sigma_mm));
  CHECK(config.text("load", "cloud_units") == "dataset");
  CHECK(config.flag("report", "html"));
}

TEST_CASE("set overrides one parameter (stage.param=value), checking its type", "[config]") {
  PipelineConfig config;
  config.set("interpolate.method=area_ratio");
  config.set("segment.distance_threshold_mm=1.5");
  config.set("solve.accept_best_effort=yes");
  CHECK(config.text("interpolate", "method") == "area_ratio");
  CHECK(config.number("segment", "distance_threshold_mm") == Approx(1.5));
  CHECK(config.flag("solve", "accept_best_effort"));

  CHECK_THROWS_WITH(config.set("interp.method=x"), Contains("unknown stage 'interp'") && Contains("interpolate"));
  CHECK_THROWS_WITH(config.set("interpolate.mode=x"), Contains("has no parameter 'mode'") && Contains("method"));
  CHECK_THROWS_WITH(config.set("interpolate.method=nearest"), Contains("expected one of ray_plane, area_ratio"));
  CHECK_THROWS_WITH(config.set("segment.max_iterations=1.5"), Contains("whole number"));
  CHECK_THROWS_WITH(config.set("segment.distance_threshold_mm=abc"), Contains("expected a number"));
  CHECK_THROWS_WITH(config.set("solve.refine=maybe"), Contains("true or false"));
  // Absurd numbers (a typo's exponent, issue 26) are refused by what the parameter is: a noise, a
  // length, a number of pixels, anything else; the edges themselves are accepted.
  CHECK_THROWS_WITH(config.set("solve.robot_sigma_mm=1e300"), Contains("beyond any sensor's or robot's noise (100 mm)"));
  CHECK_THROWS_WITH(config.set("solve.sensor_sigma_mm=101"), Contains("check the value"));
  CHECK_NOTHROW(config.set("solve.sensor_sigma_mm=100"));
  CHECK_THROWS_WITH(config.set("segment.distance_threshold_mm=2e6"), Contains("beyond any gantry cell (1e6 mm, 1 km)"));
  CHECK_NOTHROW(config.set("segment.min_board_size_mm=1e6"));
  CHECK_THROWS_WITH(config.set("interpolate.ray_radius_px=1e300"), Contains("beyond any image (100000 px)"));
  CHECK_THROWS_WITH(config.set("extract.coarse_max_pixels=1e300"), Contains("beyond any value this parameter can take"));
  CHECK_NOTHROW(config.set("extract.coarse_max_pixels=1e12"));
  CHECK_THROWS_WITH(config.set("segment.distance_threshold_mm"), Contains("stage.param=value"));
}

TEST_CASE("a pipeline file overrides the defaults, and its errors name the file and line", "[config]") {
  const std::string text =
      "format: gantrycal-pipeline/1\n"
      "stages:\n"
      "  - stage: segment\n"
      "    distance_threshold_mm: 2.5\n"
      "  - stage: solve\n"
      "    method: paper\n";
  const PipelineConfig config = PipelineConfig::fromYaml(text, "p.yaml");
  CHECK(config.number("segment", "distance_threshold_mm") == Approx(2.5));
  CHECK(config.text("solve", "method") == "paper");
  CHECK(config.text("interpolate", "method") == "ray_plane");

  auto error = [](const std::string& t) {
    try {
      PipelineConfig::fromYaml(t, "p.yaml");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK_THAT(error("format: gantrycal-pipeline/1\nstages:\n  - stage: segmentation\n"),
             Contains("p.yaml:3") && Contains("unknown stage 'segmentation'"));
  CHECK_THAT(error("format: gantrycal-pipeline/1\nstages:\n  - stage: segment\n    threshold: 1\n"),
             Contains("p.yaml:4") && Contains("has no parameter 'threshold'"));
  CHECK_THAT(error("format: gantrycal-pipeline/1\nstages:\n  - stage: solve\n  - stage: segment\n"),
             Contains("p.yaml:4") && Contains("out of order"));
  CHECK_THAT(error("format: gantrycal-pipeline/1\nsteps: []\n"), Contains("p.yaml:2") && Contains("unknown key 'steps'"));
  CHECK_THAT(error("stages: []\n"), Contains("gantrycal-pipeline/1"));
  CHECK_THAT(error("format: gantrycal-pipeline/1\nstages:\n  - stage: solve\n    refine: [1]\n"),
             Contains("p.yaml:4") && Contains("single value"));
  CHECK_THAT(error("format: [\n"), Contains("not valid YAML"));
}

TEST_CASE("the configuration written into a report reads back the same", "[config]") {
  PipelineConfig config;
  config.set("extract.polarity=light_on_dark");
  config.set("solve.sensor_sigma_mm=0.03");
  const PipelineConfig back = PipelineConfig::fromYaml(config.toYaml(), "report");
  CHECK(back.values() == config.values());
}

TEST_CASE("unknown parameters and choices are errors naming the key and what is allowed", "[config]") {
  PipelineConfig config;
  CHECK_THROWS_AS(config.set("segment.threshold=1"), ConfigError);
  CHECK_THROWS_WITH(config.set("segment.threshold=1"),
                    Contains("--set segment.threshold=1") && Contains("'segment' has no parameter 'threshold'") &&
                        Contains("distance_threshold_mm, max_iterations, max_depth_jump_mm, max_planes, min_board_size_mm"));
  CHECK_THROWS_WITH(config.set("solve.loss=cauchy"),
                    Contains("'solve.loss' = 'cauchy'") && Contains("expected one of huber, tukey, none"));
  CHECK_THROWS_WITH(config.set("extract.polarity=inverted"),
                    Contains("'extract.polarity'") && Contains("expected one of auto, dark_on_light, light_on_dark"));
  CHECK_THROWS_WITH(config.set("load.cloud_units=cm"), Contains("expected one of dataset, mm, m, auto"));
  CHECK_THROWS_WITH(config.set("segment.max_planes=99999999999"), Contains("must be at most"));
  // A failed set leaves the configuration as it was.
  CHECK(config.values() == PipelineConfig().values());
  // By name, an unknown parameter is a ConfigError too (never a std::logic_error).
  CHECK_THROWS_AS(config.text("solve", "iterations"), ConfigError);

  const std::string file =
      "format: gantrycal-pipeline/1\n"
      "stages:\n"
      "  - stage: interpolate\n"
      "    method: nearest\n";
  try {
    PipelineConfig::fromYaml(file, "p.yaml");
    FAIL("no error");
  } catch (const ConfigError& e) {
    CHECK_THAT(e.what(), Contains("p.yaml:4") && Contains("nearest") && Contains("expected one of ray_plane, area_ratio"));
  }
}

TEST_CASE("the typed fields are what the names set and read", "[config]") {
  PipelineConfig config;
  config.set("load.cloud_units=m");
  config.set("segment.min_board_size_mm=120");
  config.set("extract.polarity=light_on_dark");
  config.set("extract.region_margin_px=40");
  config.set("interpolate.method=area_ratio");
  config.set("solve.loss=tukey");
  config.set("solve.method=paper");
  config.set("solve.robot_sigma_mm=0.02");
  config.set("report.html=false");
  CHECK(config.load.cloud_units == filters::CloudUnits::m);
  CHECK(config.segment.min_board_size_mm == 120.0);
  CHECK(config.extract.polarity == calib::Polarity::light_on_dark);
  CHECK(config.extract.region_margin_px == 40);
  CHECK(config.interpolate.method == filters::InterpolationMethod::area_ratio);
  CHECK(config.solve.loss == calib::RobustLoss::tukey);
  CHECK(config.solve.method == calib::Method::paper);
  CHECK(config.solve.noise.robot_sigma_mm == 0.02);
  CHECK_FALSE(config.report.html);
  config.set("load.cloud_units=dataset");
  CHECK_FALSE(config.load.cloud_units.has_value());
  // Numbers are kept as they are echoed ({:g}), so a report's configuration reruns the same.
  config.set("solve.sensor_sigma_mm=0.0123456789");
  CHECK(config.text("solve", "sensor_sigma_mm") == "0.0123457");
  CHECK(config.solve.noise.sensor_sigma_mm == 0.0123457);
}

TEST_CASE("every field of every table round-trips through its text and the pipeline file", "[config]") {
  const PipelineConfig defaults;
  for (const auto& stage : stageRegistry()) {
    for (const auto& p : stage.params) {
      CAPTURE(stage.name, p.name);
      CHECK(p.get(defaults) == p.default_value);
      std::vector<std::string> values = p.choices;
      if (p.type == ParamType::boolean) values = {"true", "false"};
      if (p.type == ParamType::integer) values = {"0", "7"};
      if (p.type == ParamType::number) values = {"0", "2.5", "1.6e-05", "12.5"};  // within every bound
      for (const auto& v : values) {
        PipelineConfig config;
        config.set(stage.name, p.name, v, "test");
        CHECK(config.text(stage.name, p.name) == v);
        const PipelineConfig back = PipelineConfig::fromYaml(config.toYaml(), "echo");
        CHECK(back.values() == config.values());
      }
    }
  }
}

TEST_CASE("--help lists every parameter with its default and allowed values", "[config]") {
  const std::string help = parameterHelp();
  for (const auto& stage : stageRegistry()) {
    CHECK_THAT(help, Contains("  " + stage.name + ": " + stage.help));
    for (const auto& p : stage.params) {
      CHECK_THAT(help, Contains(stage.name + "." + p.name + " = " + p.default_value + "  [" + p.type_name + "]"));
      CHECK_THAT(help, Contains(p.help));
    }
  }
  CHECK_THAT(help, Contains("interpolate.method = ray_plane  [ray_plane|area_ratio]"));
  for (const char* command : {"calibrate", "inspect", "batch"}) {
    const auto cli = test::runCli(std::string(command) + " --help");
    CAPTURE(command);
    CHECK(cli.code == 0);
    // --pipeline is named only where it exists (calibrate's).
    const std::string own = std::string(command) == "calibrate" ? parameterHelp(true) : help;
    CHECK_THAT(cli.output, Contains(own.substr(0, own.find('\n'))));
    CHECK((cli.output.find("--pipeline") != std::string::npos) == (std::string(command) == "calibrate"));
    for (const auto& stage : stageRegistry()) {
      for (const auto& p : stage.params) CHECK_THAT(cli.output, Contains(stage.name + "." + p.name + " = "));
    }
  }
}
