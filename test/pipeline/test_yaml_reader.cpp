// The strict YAML reading layer every gantrycal file goes through (pipeline/src/yaml_reader.h):
// messages name file, line and key; unknown and repeated keys are refused; each caller's
// exception type is kept.
#include "test_support.h"

#include "../../pipeline/src/yaml_reader.h"

#include <gantrycal/pipeline/file_io.h>
#include <gantrycal/pipeline/regression.h>

#include <stdexcept>

namespace fs = std::filesystem;
using namespace gantrycal::pipeline;
using Catch::Matchers::Contains;

namespace {

struct ProbeError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The message of the ProbeError `read` throws for `text`, or "no error".
template <typename Read>
std::string errorOf(const std::string& text, Read read) {
  const auto r = YamlReader::throwing<ProbeError>("probe.yaml", " (see the probe docs)");
  try {
    read(r, r.load(text));
  } catch (const ProbeError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("yaml reader: errors name file, line and key in the caller's exception", "[yaml_reader]") {
  const auto board = [](const YamlReader& r, const YAML::Node& root) {
    r.expectKeys(root, "", {"format", "board"});
    const YAML::Node b = r.required(root, "", "board");
    r.expectKeys(b, "board", {"rows", "spacing", "origin", "rotation", "flip", "seed"});
    r.integer(r.required(b, "board", "rows"), "board.rows");
    if (const YAML::Node n = b["spacing"]) r.number(n, "board.spacing");
    if (const YAML::Node n = b["origin"]) r.vector3(n, "board.origin", "mm");
    if (const YAML::Node n = b["rotation"]) r.matrix3(n, "board.rotation");
    if (const YAML::Node n = b["flip"]) r.boolean(n, "board.flip");
    if (const YAML::Node n = b["seed"]) r.unsignedInteger(n, "board.seed");
  };
  CHECK(errorOf("format: x\nboard:\n  rows: 7\n  spacing: 1.5\n  flip: false\n  seed: 42\n", board) == "no error");
  CHECK(errorOf("format: x\nboard:\n  rows: seven\n", board) ==
        "probe.yaml:3: 'board.rows': expected a whole number, got 'seven'");
  CHECK(errorOf("format: x\nunit: mm\nboard:\n  rows: 7\n", board) ==
        "probe.yaml:2: 'unit': unknown key; the keys allowed here are: board, format");
  CHECK(errorOf("format: x\nboard:\n  rows: 7\n  row: 7\n", board) ==
        "probe.yaml:4: 'board.row': unknown key; the keys allowed here are: flip, origin, rotation, rows, seed, "
        "spacing");
  CHECK(errorOf("format: x\nboard:\n  rows: 7\n  rows: 8\n", board) == "probe.yaml:4: 'board.rows': given twice; keep one");
  CHECK_THAT(errorOf("format: x\n", board),
             Contains("probe.yaml:1: 'board': missing; this key is required (see the probe docs)"));
  CHECK(errorOf("format: x\nboard:\n  rows: 7\n  spacing: .inf\n", board) ==
        "probe.yaml:4: 'board.spacing': expected a finite number, got '.inf'");
  CHECK(errorOf("format: x\nboard:\n  rows: 7\n  origin: [1, 2]\n", board) ==
        "probe.yaml:4: 'board.origin': expected a list of 3 numbers [x, y, z] in mm, got a list of 2");
  CHECK(errorOf("format: x\nboard:\n  rows: 7\n  rotation: [[1, 0, 0], [0, 1, 0], [0, 0, z]]\n", board) ==
        "probe.yaml:4: 'board.rotation[2][2]': expected a finite number, got 'z'");
  CHECK(errorOf("format: x\nboard:\n  rows: 7\n  flip: maybe\n", board) ==
        "probe.yaml:4: 'board.flip': expected true or false, got 'maybe'");
  CHECK(errorOf("format: x\nboard:\n  rows: 7\n  seed: -1\n", board) ==
        "probe.yaml:4: 'board.seed': expected a whole number >= 0, got '-1'");
  CHECK(errorOf("- a\n- b\n", board) == "probe.yaml:1: expected a mapping (key: value lines), got a list of 2");
  CHECK_THAT(errorOf("format: [\n", board), Contains("probe.yaml:") && Contains("not valid YAML") &&
                                                Contains("check the brackets"));
}

TEST_CASE("yaml reader: a file that cannot be read is named in the caller's exception", "[yaml_reader]") {
  const auto r = YamlReader::throwing<ProbeError>("/nonexistent/probe.yaml");
  CHECK_THROWS_AS(r.loadFile(), ProbeError);
  CHECK_THROWS_WITH(r.loadFile(), Contains("/nonexistent/probe.yaml"));
  CHECK(YamlReader::isEmpty(r.load("")));
  CHECK(YamlReader::isEmpty(r.load("~\n")));
  CHECK_THROWS_WITH(r.failFile("the file is empty"), "/nonexistent/probe.yaml: the file is empty");
}

TEST_CASE("expected.yaml is read strictly: unknown keys refused, file:line:key named", "[yaml_reader]") {
  const fs::path file = gantrycal::test::scratchDir("yaml_reader_expected") / "expected.yaml";
  auto errorOfFile = [&](const std::string& text) {
    writeFileAtomically(file, text);
    try {
      loadExpectation(file);
    } catch (const ExpectationError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  writeFileAtomically(file,
                      "format: gantrycal-expected/1\nexit_code: 1\nerror_contains: contact\nset: [\"solve.refine=false\"]\n"
                      "rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\ntranslation: [1, 2, 3]\ncheck_mean_mm:\n"
                      "tolerance:\n  rotation_deg: 0.5\ntruth:\n  translation_mm: 0.25\n");
  const Expectation e = loadExpectation(file);
  CHECK(e.exit_code == 1);
  CHECK(e.error_contains == "contact");
  CHECK(e.set == std::vector<std::string>{"solve.refine=false"});
  CHECK(e.rotation->isIdentity());
  CHECK(e.translation_mm->z() == 3.0);
  CHECK(!e.check_mean_mm);  // written with no value: left out
  CHECK(e.tolerance_rotation_deg == 0.5);
  CHECK(e.tolerance_translation_mm == 0.01);  // the default
  CHECK(!e.truth_rotation_deg);
  CHECK(e.truth_translation_mm == 0.25);

  const std::string f = file.string();
  CHECK(errorOfFile("format: gantrycal-expected/1\nexitcode: 0\n") ==
        f + ":2: 'exitcode': unknown key; the keys allowed here are: c_axis, check_max_mm, check_mean_mm, "
            "error_contains, exit_code, format, rotation, set, tolerance, translation, truth");
  // The C axis (regression.h): the axis's three values, or the TCP on it alone.
  writeFileAtomically(file,
                      "format: gantrycal-expected/1\nc_axis:\n  direction: [0, 0.6, 0.8]\n  tcp_offset: [20, 0, 0]\n"
                      "  encoder_scale: 1.002\ntolerance:\n  encoder_scale: 0.0001\ntruth:\n  c_axis_deg: 0.2\n");
  const Expectation axis = loadExpectation(file);
  REQUIRE(axis.c_axis);
  CHECK(axis.c_axis->direction.y() == 0.6);
  CHECK(axis.c_axis->tcp_offset_mm.x() == 20.0);
  CHECK(axis.c_axis->encoder_scale == 1.002);
  CHECK(axis.tolerance_encoder_scale == 0.0001);
  CHECK(axis.tolerance_c_axis_deg == 0.002);  // the default
  CHECK(axis.truth_c_axis_deg == 0.2);
  CHECK(!axis.truth_encoder_scale);
  writeFileAtomically(file, "format: gantrycal-expected/1\nc_axis: {tcp_on_axis: true}\n");
  CHECK(loadExpectation(file).c_axis->tcp_on_axis);
  // A direction rounded by hand is taken (made unit); one pointing down is the same turn as its
  // opposite with the scale's sign turned.
  writeFileAtomically(file, "format: gantrycal-expected/1\nc_axis:\n  sensor: after_c\n  direction: [0, 0, -0.9999]\n"
                            "  tcp_offset: [1, 0, 0]\n  encoder_scale: 1.001\n");
  const Expectation down = loadExpectation(file);
  CHECK(down.c_axis->sensor == "after_c");
  CHECK(down.c_axis->direction.isApprox(Eigen::Vector3d::UnitZ()));
  CHECK(down.c_axis->encoder_scale == -1.001);
  CHECK_THAT(errorOfFile("format: gantrycal-expected/1\nc_axis:\n  sensor: before\n  tcp_on_axis: true\n"),
             Contains("'c_axis.sensor': expected before_c or after_c, got 'before'"));
  // Without a C axis nothing of one is written: such an expected.yaml keeps its bytes.
  Expectation plain;
  plain.translation_mm = Eigen::Vector3d(1, 2, 3);
  saveExpectation(plain, file);
  CHECK(readFile(file).find("c_axis") == std::string::npos);
  CHECK(readFile(file).find("encoder_scale") == std::string::npos);
  CHECK(errorOfFile("format: gantrycal-expected/1\nc_axis:\n  direction: [0, 0, 2]\n  tcp_offset: [1, 0, 0]\n"
                    "  encoder_scale: 1\n") ==
        f + ":3: 'c_axis.direction': expected a unit vector (calibration.yaml's c_axis.direction), got one of length "
            "2.000000000");
  CHECK_THAT(errorOfFile("format: gantrycal-expected/1\nc_axis:\n  direction: [0, 0, 1]\n  tcp_offset: [1, 0, 0]\n"),
             Contains("'c_axis.encoder_scale': missing"));
  CHECK_THAT(errorOfFile("format: gantrycal-expected/1\nc_axis:\n  tcp_on_axis: true\n  encoder_scale: 1\n"),
             Contains(f + ":4: 'c_axis.encoder_scale': a run that found the TCP on the axis measured no axis"));
  CHECK_THAT(errorOfFile("format: gantrycal-expected/1\ntruth:\n  axis_deg: 1\n"),
             Contains("'truth.axis_deg': unknown key"));
  CHECK_THAT(errorOfFile("format: gantrycal-expected/1\ntolerance:\n  rotation: 1\n"),
             Contains(f + ":3: 'tolerance.rotation': unknown key"));
  CHECK(errorOfFile("format: gantrycal-expected/1\ntranslation: [1, 2]\n") ==
        f + ":2: 'translation': expected a list of 3 numbers [x, y, z] in mm, got a list of 2");
  CHECK_THAT(errorOfFile("format: gantrycal-expected/2\n"), Contains(f + ":1: 'format': expected 'gantrycal-expected/1'"));
  CHECK_THAT(errorOfFile("exit_code: 0\n"), Contains("'format': missing"));
  CHECK_THAT(errorOfFile(""), Contains("the file is empty"));
  CHECK_THAT(errorOfFile("format: gantrycal-expected/1\nexit_code: 0\nexit_code: 1\n"), Contains(":3: 'exit_code': given twice"));
}
