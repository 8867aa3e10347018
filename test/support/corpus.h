#pragma once
// The manifests of the two corpora of wrong inputs, test/data/bad/cases.yaml (bad input files and
// datasets) and test/data/mistakes/cases.yaml (a user's mistakes in a simulated dataset): the keys
// they share, how a case's output is held against its words, and pending cases.
#include <catch2/catch.hpp>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace gantrycal::test {

/// What every case of either manifest has.
struct CorpusCase {
  int line = 0;  ///< of the entry in its manifest
  std::string manifest = "cases.yaml";  ///< the manifest's file name
  std::string name;
  std::string what;
  std::string command;
  std::vector<std::string> args;
  std::string out;  ///< how --out is prepared (calibrate only); each corpus names its own setups
  int exit_code = -1;
  std::vector<std::string> words;   ///< substrings the output must contain (case-insensitive)
  std::vector<std::string> absent;  ///< substrings the output must not contain
  std::string pending;              ///< non-empty: not checked yet, and why

  std::string where() const { return manifest + ":" + std::to_string(line) + " '" + name + "'"; }
};

inline std::vector<std::string> stringList(const YAML::Node& node) {
  std::vector<std::string> out;
  for (const auto& item : node) out.push_back(item.as<std::string>());
  return out;
}

/// Reads one of the shared keys into `c`; false for a key of the corpus's own.
inline bool readCommonKey(const std::string& key, const YAML::Node& value, CorpusCase& c) {
  if (key == "name") {
    c.name = value.as<std::string>();
  } else if (key == "what") {
    c.what = value.as<std::string>();
  } else if (key == "command") {
    c.command = value.as<std::string>();
  } else if (key == "args") {
    c.args = stringList(value);
  } else if (key == "out") {
    c.out = value.as<std::string>();
  } else if (key == "exit") {
    c.exit_code = value.as<int>();
  } else if (key == "words") {
    c.words = stringList(value);
  } else if (key == "absent") {
    c.absent = stringList(value);
  } else if (key == "pending") {
    c.pending = value.as<std::string>();
  } else {
    return false;
  }
  return true;
}

/// The cases of the manifest `manifest` (whose `format:` must be `format`): each entry's shared
/// keys through readCommonKey, the corpus's own through `own_key(key, value, case)` (false: an
/// unknown key, which fails the test naming its line).
template <typename Case, typename OwnKey>
std::vector<Case> loadCorpus(const std::string& manifest, const std::string& format, OwnKey own_key) {
  const YAML::Node root = YAML::LoadFile(manifest);
  REQUIRE(root["format"].as<std::string>() == format);
  std::vector<Case> cases;
  for (const auto& entry : root["cases"]) {
    Case c;
    c.line = entry.Mark().line + 1;
    c.manifest = std::filesystem::path(manifest).filename().string();
    for (const auto& kv : entry) {
      const std::string key = kv.first.as<std::string>();
      if (!readCommonKey(key, kv.second, c) && !own_key(key, kv.second, c)) {
        FAIL(c.manifest << ":" << c.line << ": unknown key '" << key << "'");
      }
    }
    cases.push_back(c);
  }
  return cases;
}

/// What every case of either manifest must have: a name not used before (collected in `names`),
/// what it is, an exit code of 0, 1 or 2 and its words (two or more for a failure).
inline void checkCommonFields(const CorpusCase& c, std::set<std::string>& names) {
  CHECK(names.insert(c.name).second);
  CHECK(!c.what.empty());
  CHECK((c.exit_code == 0 || c.exit_code == 1 || c.exit_code == 2));
  CHECK(c.words.size() >= (c.exit_code == 0 ? 1u : 2u));
}

inline std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  return s;
}

/// The case's words are in `output`, its absent ones not (case-insensitive).
inline void checkWords(const CorpusCase& c, const std::string& output) {
  const std::string said = lower(output);
  for (const auto& w : c.words) {
    INFO("the message must contain: " << w);
    CHECK(said.find(lower(w)) != std::string::npos);
  }
  for (const auto& w : c.absent) {
    INFO("the message must not contain: " << w);
    CHECK(said.find(lower(w)) == std::string::npos);
  }
}

/// A pending case is skipped with a loud warning, unless the environment variable `check_all`
/// is 1 and asks to check it like any other (to see whether what it waits for has landed).
inline bool skipPending(const CorpusCase& c, const char* check_all) {
  if (c.pending.empty()) return false;
  const char* check_pending = std::getenv(check_all);
  if (check_pending != nullptr && std::string(check_pending) == "1") {
    WARN("checking pending " << c.where() << " (" << check_all << "=1)");
    return false;
  }
  WARN("PENDING " << c.where() << ": skipped, " << c.pending << " (expects exit " << c.exit_code
                  << " and the words of the manifest)");
  return true;
}

}  // namespace gantrycal::test
