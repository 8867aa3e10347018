#include <gantrycal/filters/units.h>

namespace gantrycal::filters {

std::string_view toString(CloudUnits units) {
  switch (units) {
    case CloudUnits::mm: return "mm";
    case CloudUnits::m: return "m";
    case CloudUnits::automatic: return "auto";
  }
  return "?";
}

std::optional<CloudUnits> parseCloudUnits(std::string_view text) {
  if (text == "mm") return CloudUnits::mm;
  if (text == "m") return CloudUnits::m;
  if (text == "auto") return CloudUnits::automatic;
  return std::nullopt;
}

}  // namespace gantrycal::filters
