// The option table's non-template part (option_table.h).
#include <gantrycal/pipeline/option_table.h>

namespace gantrycal::pipeline {

std::string joinNames(const std::vector<std::string>& names, std::string_view separator, std::string_view last) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += i + 1 == names.size() ? last : separator;
    out += names[i];
  }
  return out;
}

}  // namespace gantrycal::pipeline
