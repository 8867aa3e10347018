// The pipeline configuration: registry defaults, files, --set, and their errors.
#include "test_support.h"

#include <gantrycal/filters/board_segmentation.h>
#include <gantrycal/filters/marker_interpolation.h>
#include <gantrycal/calib/hand_eye.h>
#include <gantrycal/pipeline/config.h>

using namespace gantrycal;
using namespace gantrycal::pipeline;
using Catch::Matchers::Contains;

TEST_CASE("the registry lists the stages in order, with the stage classes' own defaults", "[config]") {
  std::vector<std::string> names;
  for (const auto& s : stageRegistry()) names.push_back(s.name);
  CHECK(names == std::vector<std::string>{"load", "segment", "extract", "interpolate", "solve", "report"});
  const PipelineConfig config;
  const BoardSegmentation<pcl::PointXYZ> seg;
  const MarkerInterpolation<pcl::PointXYZ> interp;
  const calib::SolveOptions solve;
  CHECK(config.number("segment", "distance_threshold_mm") == Approx(seg.getDistanceThresholdMm()));
  CHECK(config.integer("segment", "max_iterations") == seg.getMaxIterations());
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
