// The one option table (option_table.h): its binders on a small options struct, and the two
// tables built on it (the stages' and the simulator's) read as their users read them.
#include "test_support.h"

#include <gantrycal/filters/pcd_writer.h>
#include <gantrycal/pipeline/config.h>
#include <gantrycal/pipeline/option_table.h>
#include <gantrycal/pipeline/simulator_options.h>

#include <algorithm>
#include <set>

using namespace gantrycal;
using namespace gantrycal::pipeline;

namespace {

enum class Shape { box, cylinder };

struct Probe {
  double size = 1.5;
  int count = 3;
  Shape shape = Shape::box;
  std::vector<int> ids{7};
};

struct Outer {
  Probe probe;
};

/// A syntax as small as a table needs: numbers as the stream prints them, refusals "NAME: why".
struct ProbeSyntax {
  static Refusal read(const std::string& name, const std::string& text, double& out) {
    try {
      out = std::stod(text);
      return std::nullopt;
    } catch (const std::exception&) {
      return name + ": '" + text + "' is not a number";
    }
  }
  static Refusal read(const std::string& name, const std::string& text, int& out) {
    double v = 0.0;
    if (Refusal why = read(name, text, v)) return why;
    out = static_cast<int>(v);
    return std::nullopt;
  }
  static std::string show(double v) { return std::to_string(v); }
  static std::string show(int v) { return std::to_string(v); }
  template <typename T>
  static std::string typeName(OptionKind kind, const std::vector<std::string>& choices) {
    return kind == OptionKind::choice ? joinNames(choices, "|", "|") : "VALUE";
  }
  static std::string refuseChoice(const std::string& name, const std::string& text, const std::vector<std::string>& names) {
    return name + ": '" + text + "' is none of " + joinNames(names, ", ", " or ");
  }
};

OptionTable<Probe, ProbeSyntax> probeTable() {
  OptionTable<Probe, ProbeSyntax> t;
  t.number("size", member(&Probe::size), "its size")
      .in("Shape")
      .checkValue([](double v, const std::string& name) { return v > 0 ? std::string() : name + " must be positive"; })
      .record("size_mm");
  t.integer("count", member(&Probe::count), "how many").record("count", RecordPresence::when_set);
  t.choice("shape", member(&Probe::shape), EnumNames<Shape>{{Shape::box, "box"}, {Shape::cylinder, "cylinder"}}, "which");
  t.list("id", member(&Probe::ids),
         [](const std::string& name, const std::string& text, const Probe&, int& id) {
           return ProbeSyntax::read(name, text, id);
         },
         "an id (repeat)");
  return t;
}

}  // namespace

TEST_CASE("option table: a name bound once gives the help, the default, the parser and the record", "[option_table]") {
  const auto table = probeTable();
  const auto& rows = table.options();
  REQUIRE(rows.size() == 4);
  CHECK(rows[0].name == "size");
  CHECK(rows[0].group == "Shape");
  CHECK(rows[0].type == OptionKind::number);
  CHECK(rows[0].type_name == "VALUE");
  CHECK(rows[0].default_value == std::to_string(1.5));
  CHECK(rows[2].choices == std::vector<std::string>{"box", "cylinder"});
  CHECK(rows[2].type_name == "box|cylinder");
  CHECK(rows[2].default_value == "box");
  CHECK(rows[3].repeatable);

  Probe p;
  CHECK_FALSE(rows[0].set(p, {"2.5"}));
  CHECK(p.size == 2.5);
  CHECK(*rows[0].set(p, {"big"}) == "size: 'big' is not a number");
  CHECK(p.size == 2.5);  // a refused text writes nothing
  CHECK(*rows[2].set(p, {"cone"}) == "shape: 'cone' is none of box or cylinder");
  CHECK_FALSE(rows[2].set(p, {"cylinder"}));
  CHECK(rows[2].get(p) == "cylinder");
  // The values of a repeatable option replace its default list.
  CHECK_FALSE(rows[3].set(p, {"1", "2"}));
  CHECK(p.ids == std::vector<int>{1, 2});

  p.size = -1.0;
  CHECK(rows[0].check(p) == "size must be positive");
  REQUIRE(rows[0].record);
  CHECK(rows[0].record->key == "size_mm");
  CHECK(rows[0].record->get(p) == std::vector<double>{-1.0});
  REQUIRE(rows[1].record);
  CHECK(rows[1].record->integer);
  CHECK(rows[1].record->optional);
  CHECK(rows[1].record->when_set);
  rows[1].record->set(p, {9.0});
  CHECK(p.count == 9);

  // A row of a struct held in another reads and writes it there.
  const Option<Outer> outer = within(rows[1], &Outer::probe);
  Outer o;
  CHECK_FALSE(outer.set(o, {"5"}));
  CHECK(o.probe.count == 5);
  CHECK(outer.get(o) == "5");
  CHECK(outer.record->get(o) == std::vector<double>{5.0});
}

TEST_CASE("option table: an enum's names, listed once, read back and in order", "[option_table]") {
  const auto names = EnumNames<filters::PcdDataFormat>::of(
      {filters::PcdDataFormat::ascii, filters::PcdDataFormat::binary, filters::PcdDataFormat::binary_compressed},
      [](filters::PcdDataFormat f) { return filters::toString(f); });
  CHECK(names.names() == std::vector<std::string>{"ascii", "binary", "binary_compressed"});
  CHECK(names.parse("binary") == filters::PcdDataFormat::binary);
  CHECK_FALSE(names.parse("Binary"));
  CHECK(names.name(filters::PcdDataFormat::binary_compressed) == "binary_compressed");
  // A subset read by the enum's own parser: only the values listed are taken.
  const auto print = EnumNames<calib::Polarity>::of({calib::Polarity::dark_on_light, calib::Polarity::light_on_dark},
                                                    [](calib::Polarity v) { return calib::toString(v); })
                         .parsedBy(calib::parsePolarity);
  CHECK(print.parse("light-on-dark") == calib::Polarity::light_on_dark);
  CHECK_FALSE(print.parse("auto"));
  CHECK(joinNames({"a", "b", "c"}, ", ", " or ") == "a, b or c");
  CHECK(joinNames({"a"}, ", ", " or ") == "a");
}

TEST_CASE("option table: the simulator's flags, sections and truth.yaml keys each appear once", "[option_table]") {
  const auto& groups = simulatorParameterGroups();
  std::set<std::string> flags, keys;
  for (const auto& p : simulatorParameters()) {
    CAPTURE(p.name);
    CHECK(flags.insert(p.name).second);
    CHECK(std::find(groups.begin(), groups.end(), p.group) != groups.end());
    CHECK_FALSE(p.help.empty());
    if (p.record) CHECK(keys.insert(p.record->key).second);
  }
  CHECK(keys.count("depth_noise_mm") == 1);
  CHECK(keys.count("plate") == 1);

  // Refusals name the flag and the value, as the command line prints them.
  auto refusal = [](const std::string& flag, const std::vector<std::string>& values) {
    for (const auto& p : simulatorParameters()) {
      if (p.name != flag) continue;
      SimulatorOptions o;
      const Refusal why = p.set(o, values);
      return why ? *why : std::string("accepted");
    }
    return std::string("no such flag");
  };
  CHECK(refusal("--pcd", {"zip"}) == "--pcd 'zip': use ascii, binary or binary_compressed");
  CHECK(refusal("--pcd", {"ascii"}) == "accepted");
  CHECK(refusal("--mounting", {"robot"}) == "--mounting: use eye_in_hand or eye_to_hand, got 'robot'");
  CHECK(refusal("--move", {"60,0,0", "1,2"}) == "--move '1,2': expected 3 numbers separated by commas");
  CHECK(refusal("--width", {"12.5"}) == "--width '12.5': expected an integer");
  CHECK(refusal("--contact-offset", {"#x:0,1,0"}) == "--contact-offset contact number 'x': 'x' is not a number");

  SimulatorOptions o;
  for (const auto& p : simulatorParameters()) {
    if (p.name == "--pcd") CHECK_FALSE(p.set(o, {"ascii"}));
    if (p.name == "--move") CHECK_FALSE(p.set(o, {"0,0,40"}));
  }
  CHECK(o.pcd_encoding == filters::PcdDataFormat::ascii);
  CHECK(o.moves_mm.size() == 1);  // the moves given replace the default two
}

TEST_CASE("option table: the stages' parameters are rows of it, bound to PipelineConfig", "[option_table]") {
  const ParamSpec* method = findStage("interpolate")->param("method");
  REQUIRE(method);
  CHECK(method->type == ParamType::choice);
  CHECK(method->type_name == "ray_plane|area_ratio");
  PipelineConfig config;
  CHECK(*method->set(config, {"nearest"}) == "expected one of ray_plane, area_ratio");
  CHECK_FALSE(method->set(config, {"area_ratio"}));
  CHECK(config.interpolate.method == filters::InterpolationMethod::area_ratio);
}
