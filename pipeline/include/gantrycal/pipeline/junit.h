#pragma once
// JUnit XML for CI systems (GitLab, Jenkins, GitHub's test reporters): one <testsuite> of one
// <testcase> per dataset, as `gantrycal batch --junit` and `gantrycal regress --junit` write it
// (docs/outputs.md, docs/large-runs.md).
#include <optional>
#include <string>
#include <vector>

namespace gantrycal::pipeline {

struct JunitCase {
  std::string name;       ///< the dataset as the run names it; made unique in the suite
  double seconds = 0.0;
  std::optional<std::string> failure_message;  ///< set: a failure (message attribute)
  std::string failure_text;                    ///< the failure's body (e.g. the rows that failed)
  std::optional<std::string> skipped_message;  ///< set: skipped (ran, but nothing measured it)
};

/// The document: `<testsuite name="SUITE" tests= failures= skipped= time=>` with each case's
/// `<testcase classname="CLASSNAME" name= time=>`. Names that repeat (two datasets whose names
/// are the same, e.g. one folder given twice) get " (2)", " (3)", ... so that every test case is
/// reported on its own; everything is XML-escaped.
std::string junitXml(const std::string& suite, const std::string& classname, const std::vector<JunitCase>& cases,
                     double wall_seconds);

}  // namespace gantrycal::pipeline
