#include <gantrycal/pipeline/junit.h>
#include <gantrycal/pipeline/report.h>

#include <fmt/format.h>

#include <set>
#include <sstream>

namespace gantrycal::pipeline {
namespace {

/// XML-escaped, and the control characters XML 1.0 cannot hold (all below 0x20 but tab, line
/// feed and carriage return) as spaces.
std::string xml(const std::string& text) {
  std::string clean = text;
  for (char& ch : clean) {
    const auto u = static_cast<unsigned char>(ch);
    if (u < 0x20 && ch != '\t' && ch != '\n' && ch != '\r') ch = ' ';
  }
  return htmlEscape(clean);
}

}  // namespace

std::string junitXml(const std::string& suite, const std::string& classname, const std::vector<JunitCase>& cases,
                     double wall_seconds) {
  std::size_t failures = 0, skipped = 0;
  for (const auto& c : cases) {
    failures += c.failure_message ? 1 : 0;
    skipped += !c.failure_message && c.skipped_message ? 1 : 0;
  }
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuite name=\"" << xml(suite) << "\" tests=\""
    << cases.size() << "\" failures=\"" << failures << "\" skipped=\"" << skipped << "\" time=\""
    << fmt::format("{:.3f}", wall_seconds) << "\">\n";
  std::set<std::string> used;
  for (const auto& c : cases) {
    std::string name = c.name;
    for (int n = 2; used.count(name); ++n) name = fmt::format("{} ({})", c.name, n);
    used.insert(name);
    x << "  <testcase classname=\"" << xml(classname) << "\" name=\"" << xml(name) << "\" time=\""
      << fmt::format("{:.3f}", c.seconds) << "\"";
    if (c.failure_message) {
      x << ">\n    <failure message=\"" << xml(*c.failure_message) << "\">" << xml(c.failure_text)
        << "</failure>\n  </testcase>\n";
    } else if (c.skipped_message) {
      x << ">\n    <skipped message=\"" << xml(*c.skipped_message) << "\"/>\n  </testcase>\n";
    } else {
      x << "/>\n";
    }
  }
  x << "</testsuite>\n";
  return x.str();
}

}  // namespace gantrycal::pipeline
