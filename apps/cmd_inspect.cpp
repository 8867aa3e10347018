// gantrycal inspect DATASET|CAPTURE.pcd --out DIR: the per-capture stages, with annotated images.
#include "commands.h"

#include <gantrycal/filters/image_io.h>
#include <gantrycal/pipeline/dataset.h>
#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/report.h>
#include <gantrycal/pipeline/runner.h>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <iostream>
#include <memory>

namespace gantrycal::app {
namespace fs = std::filesystem;

namespace {

struct InspectArgs {
  std::string input;
  std::string out;
  std::string image;
  pipeline::SingleCaptureOptions single;  ///< the board of a lone .pcd, as given
  std::vector<std::string> sets;
};

}  // namespace

Command addInspectCommand(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "inspect",
      "Run the per-capture stages only and draw what they found: the board region, every marker with\n"
      "its index ([row, col] or ChArUco id) and the NaN holes. This is how to see which marker is\n"
      "[0, 0] before touching it. Writes DIR/report.json (the captures array) and DIR/<capture>.png.\n"
      "Examples:\n"
      "  gantrycal inspect samples/demo --out /tmp/inspect\n"
      "  gantrycal inspect scan.pcd --image scan.png --pattern chessboard --rows 7 --cols 9 --spacing 20 --out /tmp/i");
  auto a = std::make_shared<InspectArgs>();
  cmd->add_option("INPUT", a->input, "Dataset folder, its dataset.yaml, or one organized .pcd")->required();
  cmd->add_option("-o,--out", a->out, "Output folder (default: DATASET/inspect, or beside the .pcd)");
  cmd->add_option("--image", a->image, "Single capture: its pixel-aligned image");
  cmd->add_option("--pattern", a->single.pattern, "Single capture: chessboard | circles | asymmetric_circles");
  cmd->add_option("--rows", a->single.rows, "Single capture: markers per column, as seen in the image");
  cmd->add_option("--cols", a->single.cols, "Single capture: markers per row, as seen in the image");
  cmd->add_option("--spacing", a->single.spacing_mm, "Single capture: distance between neighbouring markers, mm");
  cmd->add_option("--cloud-units", a->single.cloud_units, "Single capture: mm | m | auto (default auto)");
  cmd->add_option("-s,--set", a->sets, "Override one parameter: stage.param=value (repeatable; listed below)");
  cmd->footer(pipeline::parameterHelp());

  auto run = [a]() -> int {
    pipeline::Dataset ds;
    pipeline::PipelineConfig config;
    const bool single = fs::path(a->input).extension() == ".pcd";
    try {
      if (single) {
        a->single.cloud = a->input;
        if (!a->image.empty()) a->single.image = fs::path(a->image);
        ds = pipeline::singleCaptureDataset(a->single);
      } else {
        ds = pipeline::loadDataset(a->input);
      }
      for (const auto& s : a->sets) config.set(s);
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      return kExitBadInput;
    }
    const fs::path out = !a->out.empty() ? fs::path(a->out)
                         : single         ? fs::path(a->input).parent_path() / "inspect"
                                          : ds.file.parent_path() / "inspect";
    pipeline::RunOptions options;
    options.annotate = true;
    options.thumbnails = false;
    const auto captures = pipeline::runCaptureStages(ds, config, options);

    int code = kExitOk;
    std::string first_error;
    std::vector<std::pair<fs::path, std::string>> files;
    for (const auto& c : captures) {
      spdlog::info("capture {:<10} {}", c.id,
                   c.ok ? fmt::format("{}/{} markers, {} measured, plane RMS {:.3f} mm", c.markers_found,
                                      c.markers_expected, c.markers_valid, c.plane_rms_mm)
                        : "FAILED: " + c.error);
      if (!c.ok && code == kExitOk) {
        code = c.exit_code;
        first_error = c.error;
      }
      if (!c.annotated.empty()) {
        try {
          const std::vector<std::uint8_t> png = gantrycal::filters::encodePng(c.annotated);
          files.emplace_back(out / fmt::format("{:02d}_{}.png", c.index, c.id), std::string(png.begin(), png.end()));
        } catch (const gantrycal::filters::ImageIoError& e) {
          spdlog::warn("capture {}: annotated image not written: {}", c.id, e.reason());
        }
      }
    }
    // The board's pitch against the declared one: without the robot's moves it cannot tell a
    // print scale from the sensor's own scale, and says so (calib/common/board_pitch.h).
    calib::BoardPitch pitch;
    std::vector<std::string> warnings;
    if (auto wrong = pipeline::checkBoardSpacing(ds, captures, &pitch); wrong && code == kExitOk) {
      code = kExitBadInput;
      first_error = *wrong;
    }
    nlohmann::json scales = {{"sensor_vs_robot", nullptr}, {"sensor_vs_robot_sigma", nullptr},
                             {"board_vs_declared", nullptr}, {"board_vs_declared_sigma", nullptr},
                             {"board_vs_declared_after_sensor_correction", false}};
    if (pitch.measured) {
      const double declared = ds.board.pattern == calib::Pattern::charuco ? ds.board.square_mm : ds.board.spacing_mm;
      spdlog::info("board pitch {:.3f} mm against the declared {:g} mm (ratio {:.5f}, 1 sigma {:.5f}; in the sensor's "
                   "own scale: without robot moves a print scale and a sensor scale look the same)",
                   pitch.ratio * declared, declared, pitch.ratio, pitch.sigma);
      scales["board_vs_declared"] = pitch.ratio;
      scales["board_vs_declared_sigma"] = pitch.sigma;
      if (auto w = pipeline::printScaleWarning(ds.board, pitch, false)) {
        warnings.push_back(*w);
        spdlog::warn("warning: {}", *w);
      }
    }
    nlohmann::json report = {{"format", "gantrycal-report/1"},
                             {"ok", code == kExitOk},
                             {"exit_code", code},
                             {"dataset", ds.file.string()},
                             {"captures", pipeline::capturesJson(ds, captures, std::nullopt)},
                             {"diagnostics", {{"scales", scales}}},
                             {"warnings", warnings}};
    if (code != kExitOk) report["error"] = first_error;
    files.emplace_back(out / "report.json", pipeline::jsonText(report) + "\n");
    try {
      std::error_code ec;
      fs::create_directories(out, ec);
      if (ec) throw std::runtime_error("cannot create the output folder " + out.string() + ": " + ec.message());
      pipeline::writeFilesAtomically(files);
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      return kExitBadInput;
    }
    spdlog::info("wrote {} ({} annotated images)", (out / "report.json").string(), files.size() - 1);
    if (code != kExitOk) std::cerr << "error: " << first_error << "\n";
    return code;
  };
  return {cmd, run};
}

}  // namespace gantrycal::app
