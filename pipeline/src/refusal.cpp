// The refusal codes (refusal.h).
#include <gantrycal/pipeline/refusal.h>

namespace gantrycal::pipeline {

const RefusalCode* findRefusal(std::string_view code) {
  for (const RefusalCode& r : kRefusalCodes) {
    if (code == r.code) return &r;
  }
  return nullptr;
}

const char* refusalOf(calib::Status status) {
  // Status names are the codes: one vocabulary in report.json's solve.status and its refusal.
  const RefusalCode* r = status == calib::Status::ok ? nullptr : findRefusal(calib::statusName(status));
  return r ? r->code : "internal_error";
}

std::string refusalLine(std::string_view code) {
  const std::string c(code);
  return "  code: " + c + " (docs/refusals.md#" + c + ")";
}

}  // namespace gantrycal::pipeline
