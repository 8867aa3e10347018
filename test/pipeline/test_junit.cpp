// The JUnit XML that batch --junit and regress --junit write (pipeline/junit.h).
#include <gantrycal/pipeline/junit.h>

#include <catch2/catch.hpp>

using namespace gantrycal::pipeline;
using Catch::Matchers::Contains;

TEST_CASE("junit: counts, one test case per dataset, names unique, text escaped", "[junit]") {
  std::vector<JunitCase> cases;
  cases.push_back({"cells/a", 1.25, std::nullopt, {}, std::nullopt});
  cases.push_back({"cells/a", 0.5, std::string("exit 1: \"moves\" <too> short & more\x01"), "exit code 1", std::nullopt});
  cases.push_back({"cells/a (2)", 0.1, std::nullopt, {}, std::nullopt});
  cases.push_back({"b", 0.2, std::nullopt, {}, std::string("NOT VERIFIED: no checks")});
  const std::string x = junitXml("gantrycal batch", "gantrycal.calibrate", cases, 2.0);
  CHECK(x.rfind("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n", 0) == 0);
  CHECK_THAT(x, Contains("<testsuite name=\"gantrycal batch\" tests=\"4\" failures=\"1\" skipped=\"1\" time=\"2.000\">"));
  // The repeated name becomes "cells/a (2)"; the case already called so then "cells/a (2) (2)".
  CHECK_THAT(x, Contains("name=\"cells/a\" time=\"1.250\"/>"));
  CHECK_THAT(x, Contains("name=\"cells/a (2)\" time=\"0.500\">"));
  CHECK_THAT(x, Contains("name=\"cells/a (2) (2)\" time=\"0.100\"/>"));
  CHECK_THAT(x, Contains("<failure message=\"exit 1: &quot;moves&quot; &lt;too&gt; short &amp; more \">exit code 1</failure>"));
  CHECK_THAT(x, Contains("<skipped message=\"NOT VERIFIED: no checks\"/>"));
  CHECK_THAT(x, Contains("</testsuite>\n"));
}
