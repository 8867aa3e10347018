// Every refusal has a stable code (issue 26): the table in refusal.h, docs/refusals.md's headings
// and the solver's statuses name the same codes with the same exit codes. The mistakes and
// bad-input corpora check that each refusal of `calibrate` prints a listed code.
#include "test_support.h"

#include <gantrycal/pipeline/exit_codes.h>
#include <gantrycal/pipeline/refusal.h>

#include <map>
#include <string>

using namespace gantrycal;
using namespace gantrycal::pipeline;

namespace {

/// docs/refusals.md's entries: heading -> the exit code its "Exit N." line gives (-1: none).
std::map<std::string, int> documentedExits() {
  std::ifstream in(test::sourceDir() / "docs" / "refusals.md");
  REQUIRE(in);
  std::map<std::string, int> out;
  std::string current;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("### ", 0) == 0) {
      current = line.substr(4);
      out[current] = -1;
    } else if (!current.empty() && out[current] < 0 && line.rfind("Exit ", 0) == 0 && line.size() > 5) {
      out[current] = line[5] - '0';
    }
  }
  return out;
}

}  // namespace

TEST_CASE("refusal codes: docs/refusals.md lists every code with its exit code, and no other", "[refusals]") {
  const std::map<std::string, int> documented = documentedExits();
  CHECK(test::refusalsDocumented().size() == documented.size());
  for (const RefusalCode& r : kRefusalCodes) {
    INFO(r.code);
    REQUIRE(documented.count(r.code) == 1);
    CHECK(documented.at(r.code) == r.exit_code);
    CHECK(findRefusal(r.code) == &r);
  }
  for (const auto& [code, exit_code] : documented) {
    INFO("docs/refusals.md lists " << code << ", which gantrycal never emits");
    CHECK(findRefusal(code) != nullptr);
  }
  CHECK(findRefusal("no_such_code") == nullptr);
  CHECK(refusalLine("board_not_found") == "  code: board_not_found (docs/refusals.md#board_not_found)");
  CHECK(test::refusalCodeIn("x\nerror: y\n" + refusalLine("board_not_found") + "\n") == "board_not_found");
  CHECK(test::refusalCodeIn("error: the code: is not a code line\n").empty());
}

TEST_CASE("refusal codes: a failed solve's status is its code, with the exit code isBadInput gives", "[refusals]") {
  using calib::Status;
  for (const Status s :
       {Status::invalid_input, Status::insufficient_data, Status::units_mismatch, Status::degenerate_motion,
        Status::collinear_touches, Status::no_contact_consensus, Status::sensor_scale_mismatch,
        Status::checks_disagree, Status::inconsistent_moves, Status::board_moved, Status::mirrored_frame}) {
    INFO(calib::statusName(s));
    CHECK(std::string(refusalOf(s)) == calib::statusName(s));
    REQUIRE(findRefusal(refusalOf(s)) != nullptr);
    CHECK(findRefusal(refusalOf(s))->exit_code == (calib::isBadInput(s) ? kExitBadInput : kExitNotPossible));
  }
  CHECK(std::string(refusalOf(Status::ok)) == "internal_error");  // ok is no refusal: a caller's bug
}
