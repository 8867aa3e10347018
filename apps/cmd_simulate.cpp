// gantrycal simulate OUT: renders a dataset with its ground truth (docs/simulator.md).
#include "commands.h"

#include <gantrycal/pipeline/simulator.h>

#include <spdlog/spdlog.h>

#include <functional>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace gantrycal::app {
namespace {

using pipeline::SimulatorOptions;

/// Parses "X,Y,Z" (or with `n` numbers); throws std::invalid_argument naming `what`.
std::vector<double> parseNumbers(const std::string& text, std::size_t n, const std::string& what) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      std::size_t used = 0;
      values.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw std::invalid_argument(what + " '" + text + "': '" + item + "' is not a number");
    }
  }
  if (values.size() != n) {
    throw std::invalid_argument(what + " '" + text + "': expected " + std::to_string(n) +
                                " numbers separated by commas");
  }
  return values;
}

Eigen::Vector3d parseVector3(const std::string& text, const std::string& what) {
  const auto v = parseNumbers(text, 3, what);
  return {v[0], v[1], v[2]};
}

/// "R,C" for grids, "ID" for ChArUco (an integer also names a grid marker by row * cols + col).
pipeline::MarkerRef parseMarker(const std::string& text, const SimulatorOptions& o, const std::string& what) {
  pipeline::MarkerRef m;
  const bool charuco = o.pattern == pipeline::Pattern::charuco;
  if (text.find(',') != std::string::npos) {
    if (charuco) throw std::invalid_argument(what + " '" + text + "': ChArUco markers are corner ids, e.g. 17");
    const auto v = parseNumbers(text, 2, what);
    m.row = static_cast<int>(v[0]);
    m.col = static_cast<int>(v[1]);
    if (m.row != v[0] || m.col != v[1]) throw std::invalid_argument(what + " '" + text + "': expected integers");
    return m;
  }
  const auto v = parseNumbers(text, 1, what);
  const int index = static_cast<int>(v[0]);
  if (index != v[0] || index < 0) throw std::invalid_argument(what + " '" + text + "': expected an integer >= 0");
  if (charuco) {
    m.id = index;
  } else {
    const int cols = o.cols;
    m.row = index / cols;
    m.col = index % cols;
  }
  return m;
}

/// "MARKER:DX,DY,DZ" or "#N:DX,DY,DZ" (the N-th contact, 1-based).
pipeline::ContactOffset parseOffset(const std::string& text, const SimulatorOptions& o) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) {
    throw std::invalid_argument("--contact-offset '" + text +
                                "': expected MARKER:DX,DY,DZ, e.g. 6,0:0,1,0 or #4:0,1,0");
  }
  pipeline::ContactOffset off;
  const std::string who = text.substr(0, colon);
  off.offset_mm = parseVector3(text.substr(colon + 1), "--contact-offset");
  if (!who.empty() && who[0] == '#') {
    off.contact_number = static_cast<int>(parseNumbers(who.substr(1), 1, "--contact-offset contact number")[0]);
  } else {
    off.marker = parseMarker(who, o, "--contact-offset marker");
  }
  return off;
}

/// Options bound to fields of SimulatorOptions: each given one overrides the preset's value.
class Binder {
 public:
  explicit Binder(CLI::App* app) : app_(app) {}

  template <typename T, typename Field>
  CLI::Option* value(const std::string& flags, Field field, const std::string& help) {
    auto holder = std::make_shared<T>(field(defaults_));
    CLI::Option* opt = app_->add_option(flags, *holder, help)->capture_default_str()->group(group_);
    appliers_.push_back([opt, holder, field](SimulatorOptions& o) {
      if (opt->count() > 0) field(o) = *holder;
    });
    return opt;
  }

  /// An option whose text is turned into the field by `apply` (may throw std::invalid_argument).
  CLI::Option* text(const std::string& flags, const std::string& shown_default, const std::string& help,
                    std::function<void(SimulatorOptions&, const std::string&)> apply) {
    auto holder = std::make_shared<std::string>();
    CLI::Option* opt = app_->add_option(flags, *holder, help)->group(group_);
    if (!shown_default.empty()) opt->default_str(shown_default);
    appliers_.push_back([opt, holder, apply](SimulatorOptions& o) {
      if (opt->count() > 0) apply(o, *holder);
    });
    return opt;
  }

  /// A repeatable option; `apply` gets every value given.
  CLI::Option* list(const std::string& flags, const std::string& help,
                    std::function<void(SimulatorOptions&, const std::vector<std::string>&)> apply) {
    auto holder = std::make_shared<std::vector<std::string>>();
    CLI::Option* opt = app_->add_option(flags, *holder, help)->group(group_)->expected(1)->take_all();
    appliers_.push_back([opt, holder, apply](SimulatorOptions& o) {
      if (opt->count() > 0) apply(o, *holder);
    });
    return opt;
  }

  void group(const std::string& name) { group_ = name; }

  /// The preset, then every option given, in the order they were declared.
  void apply(SimulatorOptions& o) const {
    for (const auto& a : appliers_) a(o);
  }

  const SimulatorOptions& defaults() const { return defaults_; }

 private:
  CLI::App* app_;
  SimulatorOptions defaults_;
  std::string group_ = "Options";
  std::vector<std::function<void(SimulatorOptions&)>> appliers_;
};

std::string vectorText(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s << v.x() << "," << v.y() << "," << v.z();
  return s.str();
}

std::string quoteIfNeeded(const std::string& s) {
  if (!s.empty() && s.find_first_of(" \t'\"\\$`!*?;&|<>()[]{}#~") == std::string::npos) return s;
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// The command line as parsed: "gantrycal simulate OUT --name value ..." (options in declaration order).
std::string commandLine(const CLI::App* cmd) {
  std::string line = "gantrycal simulate";
  for (const CLI::Option* opt : cmd->get_options()) {
    if (opt->count() == 0 || opt->nonpositional()) continue;
    for (const auto& r : opt->results()) line += " " + quoteIfNeeded(r);
  }
  for (const CLI::Option* opt : cmd->get_options()) {
    // --force changes nothing in the files, so it is left out: regenerating gives the same bytes.
    if (opt->count() == 0 || !opt->nonpositional() || opt->get_name() == "--help" || opt->get_name() == "--force") {
      continue;
    }
    const std::string name = opt->get_name();
    if (opt->get_expected_min() == 0) {
      line += " " + name;
      continue;
    }
    for (const auto& r : opt->results()) line += " " + name + " " + quoteIfNeeded(r);
  }
  return line;
}

}  // namespace

Command addSimulateCommand(CLI::App& root) {
  auto* cmd = root.add_subcommand(
      "simulate",
      "Render a dataset of a structured-light sensor on a gantry head, with its ground truth.\n"
      "Writes OUT/dataset.yaml, OUT/captures/NN_<id>.pcd (+ .png), OUT/truth.yaml. Deterministic for a\n"
      "seed. A preset sets every option first (defaults shown below are preset 'good'); any option\n"
      "given overrides it. Exit code 0 when written, 2 on bad options or an unwritable OUT.\n"
      "Presets: good (a realistic good cell, clutter on the table), paper (noise like the paper's\n"
      "cell, a clear table), demo (paper at 640 x 512, as samples/demo), ideal (no noise, no blur,\n"
      "no clutter).\n"
      "Examples:\n"
      "  gantrycal simulate /tmp/sim\n"
      "  gantrycal simulate /tmp/sim --preset paper --seed 7 --pattern circles --print light_on_dark\n"
      "  gantrycal simulate /tmp/sim --move 60,0,0 --move 0,60,0 --move 0,0,40 --gantry-scale-ppm 200,0,0\n"
      "  gantrycal simulate /tmp/sim --contact-offset '#4:0,1,0' --holes-on-markers 2 --cloud-units m\n"
      "  gantrycal simulate /tmp/sim --pattern charuco --squares-x 8 --squares-y 6 --field image --pcd ascii");
  struct State {
    std::string out;
    std::string preset = "good";
    bool force = false;
  };
  auto state = std::make_shared<State>();
  auto binder = std::make_shared<Binder>(cmd);
  Binder& b = *binder;
  const SimulatorOptions& d = b.defaults();

  cmd->add_option("OUT", state->out, "Folder to write (new or empty; see --force)")->required();
  std::string preset_names;
  for (const auto& n : pipeline::simulatorPresetNames()) preset_names += (preset_names.empty() ? "" : "|") + n;
  cmd->add_option("--preset", state->preset, "Start from this preset: " + preset_names)
      ->capture_default_str()
      ->check(CLI::IsMember(pipeline::simulatorPresetNames()));
  cmd->add_flag("--force", state->force, "Write into a non-empty OUT, replacing the dataset files in it");
  b.value<std::uint64_t>("--seed", [](SimulatorOptions& o) -> std::uint64_t& { return o.seed; },
                         "Seed of every random draw (same seed, same bytes)");

  b.group("Sensor");
  b.value<int>("--width", [](SimulatorOptions& o) -> int& { return o.width_px; }, "Image width, px");
  b.value<int>("--height", [](SimulatorOptions& o) -> int& { return o.height_px; }, "Image height, px");
  b.text("--fx", "1.328125 * width", "Focal length x, px",
         [](SimulatorOptions& o, const std::string& s) { o.fx_px = parseNumbers(s, 1, "--fx")[0]; });
  b.text("--fy", "fx", "Focal length y, px",
         [](SimulatorOptions& o, const std::string& s) { o.fy_px = parseNumbers(s, 1, "--fy")[0]; });
  b.text("--cx", "(width - 1) / 2", "Principal point x, px (pixel centres at integers)",
         [](SimulatorOptions& o, const std::string& s) { o.cx_px = parseNumbers(s, 1, "--cx")[0]; });
  b.text("--cy", "(height - 1) / 2", "Principal point y, px",
         [](SimulatorOptions& o, const std::string& s) { o.cy_px = parseNumbers(s, 1, "--cy")[0]; });
  b.value<double>("--k1", [](SimulatorOptions& o) -> double& { return o.k1; }, "Radial distortion k1 (OpenCV model)");
  b.value<double>("--k2", [](SimulatorOptions& o) -> double& { return o.k2; }, "Radial distortion k2");
  b.text("--tilt", vectorText(d.sensor_tilt_deg), "RX,RY,RZ: tilt from looking straight down, deg about sensor x, y, z",
         [](SimulatorOptions& o, const std::string& s) { o.sensor_tilt_deg = parseVector3(s, "--tilt"); });
  b.text("--sensor-offset", vectorText(d.tool_t_sensor_mm), "TX,TY,TZ: the sensor origin in the tool frame, mm",
         [](SimulatorOptions& o, const std::string& s) { o.tool_t_sensor_mm = parseVector3(s, "--sensor-offset"); });

  b.group("Board");
  b.text("--pattern", "chessboard", "chessboard | circles | asymmetric_circles | charuco",
         [](SimulatorOptions& o, const std::string& s) {
           const auto p = pipeline::parsePattern(s);
           if (!p) {
             throw std::invalid_argument("--pattern '" + s +
                                         "': use chessboard, circles, asymmetric_circles or charuco");
           }
           o.pattern = *p;
         });
  b.value<int>("--rows", [](SimulatorOptions& o) -> int& { return o.rows; },
               "Markers per column as seen in the image (inner corners / circles)");
  b.value<int>("--cols", [](SimulatorOptions& o) -> int& { return o.cols; }, "Markers per row as seen in the image");
  b.value<double>("--spacing", [](SimulatorOptions& o) -> double& { return o.spacing_mm; },
                  "Between neighbouring markers, mm (asymmetric circles: within a row)");
  b.value<double>("--circle-diameter", [](SimulatorOptions& o) -> double& { return o.circle_diameter_mm; },
                  "Circle diameter, mm; 0: half the spacing (asymmetric: 0.35 of it)");
  b.value<int>("--squares-x", [](SimulatorOptions& o) -> int& { return o.squares_x; }, "ChArUco squares along +u");
  b.value<int>("--squares-y", [](SimulatorOptions& o) -> int& { return o.squares_y; }, "ChArUco squares along +v");
  b.value<double>("--square", [](SimulatorOptions& o) -> double& { return o.square_mm; }, "ChArUco square, mm");
  b.value<double>("--marker", [](SimulatorOptions& o) -> double& { return o.marker_mm; }, "ChArUco marker, mm");
  b.value<std::string>("--dictionary", [](SimulatorOptions& o) -> std::string& { return o.dictionary; },
                       "ChArUco dictionary (OpenCV name)");
  b.text("--print", "dark_on_light", "dark_on_light | light_on_dark", [](SimulatorOptions& o, const std::string& s) {
    const auto p = pipeline::parsePrintPolarity(s);
    if (!p) throw std::invalid_argument("--print '" + s + "': use dark_on_light or light_on_dark");
    o.print = *p;
  });
  b.value<double>("--dark-reflectance", [](SimulatorOptions& o) -> double& { return o.dark_reflectance; },
                  "Reflectance of dark print, 0..1");
  b.value<double>("--light-reflectance", [](SimulatorOptions& o) -> double& { return o.light_reflectance; },
                  "Reflectance of light print, 0..1");
  b.value<double>("--board-thickness", [](SimulatorOptions& o) -> double& { return o.board_thickness_mm; },
                  "Board top above the table, mm");
  b.value<double>("--board-margin", [](SimulatorOptions& o) -> double& { return o.board_margin_mm; },
                  "Plain print around the pattern, mm");
  b.value<double>("--board-rotation", [](SimulatorOptions& o) -> double& { return o.board_rotation_deg; },
                  "In-plane rotation of the board about base Z, deg (|r| <= 30)");
  b.text("--board-offset", "0,0", "DX,DY: board centre from the centre of the views, mm",
         [](SimulatorOptions& o, const std::string& s) {
           const auto v = parseNumbers(s, 2, "--board-offset");
           o.board_offset_mm = Eigen::Vector2d(v[0], v[1]);
         });
  b.value<double>("--table-z", [](SimulatorOptions& o) -> double& { return o.table_z_mm; }, "Table top, base z mm");
  b.value<double>("--table-reflectance", [](SimulatorOptions& o) -> double& { return o.table_reflectance; },
                  "Reflectance of the table, 0..1");
  b.value<int>("--clutter", [](SimulatorOptions& o) -> int& { return o.clutter_count; },
               "Boxes and cylinders on the table");

  b.group("Image");
  b.value<int>("--supersample", [](SimulatorOptions& o) -> int& { return o.supersample; },
               "Rays per pixel along each axis (anti-aliasing)");
  b.value<double>("--blur", [](SimulatorOptions& o) -> double& { return o.blur_sigma_px; }, "Optical blur sigma, px");
  b.value<double>("--vignetting", [](SimulatorOptions& o) -> double& { return o.vignetting; },
                  "Brightness lost in the image corners, 0..0.9");
  b.value<double>("--image-noise", [](SimulatorOptions& o) -> double& { return o.image_noise_dn; },
                  "Image noise sigma, 8-bit grey levels");
  b.value<double>("--brightness", [](SimulatorOptions& o) -> double& { return o.brightness_dn; },
                  "Grey level of light print at the image centre (8-bit)");
  b.value<int>("--image-bits", [](SimulatorOptions& o) -> int& { return o.image_bits; }, "8 or 16");

  b.group("Depth");
  b.value<double>("--depth-noise", [](SimulatorOptions& o) -> double& { return o.depth_noise_mm; },
                  "Depth noise sigma along the viewing ray on light print, mm");
  b.value<double>("--dark-depth-noise-factor", [](SimulatorOptions& o) -> double& { return o.dark_depth_noise_factor; },
                  "Depth noise multiplier on dark print");
  b.value<double>("--dropouts", [](SimulatorOptions& o) -> double& { return o.dropout_fraction; },
                  "Fraction of pixels with no point");
  b.value<double>("--dark-dropouts", [](SimulatorOptions& o) -> double& { return o.dark_dropout_fraction; },
                  "Extra dropout fraction on dark print");
  b.value<int>("--holes", [](SimulatorOptions& o) -> int& { return o.holes_per_capture; },
               "NaN hole blobs per capture, at random places");
  b.value<int>("--holes-on-markers", [](SimulatorOptions& o) -> int& { return o.holes_on_markers_per_capture; },
               "NaN hole blobs per capture over random markers");
  b.value<double>("--hole-radius", [](SimulatorOptions& o) -> double& { return o.hole_radius_px; },
                  "Mean hole radius, px");
  b.value<double>("--flying-pixels", [](SimulatorOptions& o) -> double& { return o.flying_pixel_fraction; },
                  "Fraction of depth-edge pixels that mix fore- and background");
  b.value<double>("--flying-step", [](SimulatorOptions& o) -> double& { return o.flying_pixel_min_step_mm; },
                  "Depth step within a pixel that makes an edge, mm");

  b.group("Robot");
  b.text("--robot-origin", vectorText(d.robot_origin_mm), "X,Y,Z: reported TCP of the first capture, mm",
         [](SimulatorOptions& o, const std::string& s) { o.robot_origin_mm = parseVector3(s, "--robot-origin"); });
  b.list("--move", "X,Y,Z: one more capture, translated from the origin, mm (repeat; default 60,0,0 and 0,60,0)",
         [](SimulatorOptions& o, const std::vector<std::string>& all) {
           o.moves_mm.clear();
           for (const auto& s : all) o.moves_mm.push_back(parseVector3(s, "--move"));
         });
  b.value<double>("--robot-noise", [](SimulatorOptions& o) -> double& { return o.robot_noise_mm; },
                  "Positioning noise sigma per axis, mm");
  b.text("--gantry-scale-ppm", "0,0,0", "SX,SY,SZ: scale errors of the gantry's axes, ppm",
         [](SimulatorOptions& o, const std::string& s) {
           o.gantry_scale_error_ppm = parseVector3(s, "--gantry-scale-ppm");
         });
  b.text("--gantry-nonortho-deg", "0,0,0", "XY,XZ,YZ: non-orthogonality of the gantry's axes, deg",
         [](SimulatorOptions& o, const std::string& s) {
           o.gantry_nonorthogonality_deg = parseVector3(s, "--gantry-nonortho-deg");
         });

  b.group("Contacts");
  b.value<int>("--contacts", [](SimulatorOptions& o) -> int& { return o.contact_count; },
               "Number of contacts chosen spread over the board (when no --contact)");
  b.list("--contact", "R,C (or a ChArUco id): a marker touched to solve (repeat)",
         [](SimulatorOptions& o, const std::vector<std::string>& all) {
           for (const auto& s : all) o.contact_markers.push_back(parseMarker(s, o, "--contact"));
         });
  b.value<int>("--checks", [](SimulatorOptions& o) -> int& { return o.check_count; },
               "Number of checks drawn among the other markers (when no --check)");
  b.list("--check", "R,C (or a ChArUco id): a marker touched only to check (repeat)",
         [](SimulatorOptions& o, const std::vector<std::string>& all) {
           for (const auto& s : all) o.check_markers.push_back(parseMarker(s, o, "--check"));
         });
  b.value<double>("--contact-noise", [](SimulatorOptions& o) -> double& { return o.contact_noise_mm; },
                  "Contact noise sigma per axis, mm");
  b.list("--contact-offset",
         "MARKER:DX,DY,DZ or #N:DX,DY,DZ: add an offset (mm) to what the robot reports when touching that "
         "marker, or the N-th contact (repeat; e.g. '#4:0,1,0' = contact 4 by Y+1 mm)",
         [](SimulatorOptions& o, const std::vector<std::string>& all) {
           for (const auto& s : all) o.contact_offsets.push_back(parseOffset(s, o));
         });

  b.group("Output");
  b.text("--cloud-units", "mm", "mm | m: unit of x y z in the PCD files",
         [](SimulatorOptions& o, const std::string& s) {
           if (s == "mm") {
             o.cloud_units = CloudUnits::mm;
           } else if (s == "m") {
             o.cloud_units = CloudUnits::m;
           } else {
             throw std::invalid_argument("--cloud-units '" + s + "': use mm or m");
           }
         });
  b.text("--pcd", "binary_compressed", "ascii | binary | binary_compressed",
         [](SimulatorOptions& o, const std::string& s) {
           const auto e = pipeline::parsePcdEncoding(s);
           if (!e) throw std::invalid_argument("--pcd '" + s + "': use ascii, binary or binary_compressed");
           o.pcd_encoding = *e;
         });
  b.text("--field", "rgb", "rgb | rgba | intensity | image (x y z cloud + separate PNG)",
         [](SimulatorOptions& o, const std::string& s) {
           const auto c = pipeline::parseCloudColour(s);
           if (!c) throw std::invalid_argument("--field '" + s + "': use rgb, rgba, intensity or image");
           o.cloud_colour = *c;
         });
  b.text("--view-margin", "0.008 * width", "Every marker must project this far inside every image, px",
         [](SimulatorOptions& o, const std::string& s) { o.view_margin_px = parseNumbers(s, 1, "--view-margin")[0]; });

  auto run = [cmd, state, binder]() -> int {
    SimulatorOptions options;
    try {
      options = pipeline::simulatorPreset(state->preset);
      // In declaration order: the board options come before the markers read according to them.
      binder->apply(options);
      options.overwrite = state->force;
      options.command_line = commandLine(cmd);
      const auto result = pipeline::simulateDataset(options, state->out);
      for (const auto& w : result.warnings) spdlog::warn("warning: {}", w);
      spdlog::info("wrote {}: {} captures of {} x {}, {} {} markers, {} contacts, {} checks, in {:.2f} s",
                   result.dataset_file.parent_path().string(), result.dataset.captures.size(), options.width_px,
                   options.height_px, result.dataset.board.markerCount(),
                   pipeline::toString(result.dataset.board.pattern), result.dataset.contacts.size(),
                   result.dataset.checks.size(), result.seconds);
      return kExitOk;
    } catch (const std::invalid_argument& e) {
      std::cerr << "error: " << e.what() << "\n";
      return kExitBadInput;
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      return kExitBadInput;
    }
  };
  return {cmd, run};
}

}  // namespace gantrycal::app
