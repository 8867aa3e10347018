#pragma once
// The one strict YAML reading layer of gantrycal (pipeline-internal): every file gantrycal reads
// (dataset.yaml, pipeline files, truth.yaml, expected.yaml) goes through YamlReader, so every
// error names the file, the line and the key's path the same way:
//
//   /data/cell3/dataset.yaml:23: 'contacts[0].marker': what is wrong and what to do
//
// Usage (each file keeps its own exception type; it must derive from std::exception):
//
//   const auto r = YamlReader::throwing<TruthError>(file);      // or (file, " (see docs/x.md)")
//   const YAML::Node root = r.loadFile();                      // or r.load(text); const on purpose:
//                                                              // a look-up must not insert keys
//   if (r.isEmpty(root)) r.failFile("the file is empty");
//   r.expectKeys(root, "", {"format", "seed", "board"});     // unknown or repeated keys refused
//   const YAML::Node board = r.required(root, "", "board");
//   r.expectKeys(board, "board", {"rows", "spacing"});
//   const int rows = r.integer(r.required(board, "board", "rows"), "board.rows");
//   if (const YAML::Node n = board["spacing"]) spacing = r.number(n, "board.spacing");
//   if (rows < 2) r.fail(board["rows"], "board.rows", "must be at least 2");
//
// `key` arguments are the full path of the value in the file ("captures[2].robot"), as the
// message shows it; `path` arguments are the path of the enclosing mapping ("" at the root).
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>

namespace gantrycal::pipeline {

class YamlReader {
 public:
  /// Throws the caller's exception carrying `message`; must not return.
  using Raise = void (*)(const std::string& message);

  /// `missing_hint` is appended to "missing; this key is required", e.g. " (see docs/x.md)".
  YamlReader(std::filesystem::path file, Raise raise_fn, std::string missing_hint = {});

  /// A reader whose errors are thrown as `Error(message)`.
  template <typename Error>
  static YamlReader throwing(std::filesystem::path file, std::string missing_hint = {}) {
    return YamlReader(std::move(file), &raiseAs<Error>, std::move(missing_hint));
  }

  /// Parses `text`; bad YAML fails with "file:line: not valid YAML: ...".
  YAML::Node load(const std::string& text) const;
  /// Reads and parses the reader's file; a file that cannot be read fails naming it.
  YAML::Node loadFile() const;
  /// True for an empty document (or one holding only `null`).
  static bool isEmpty(const YAML::Node& root) { return !root.IsDefined() || root.IsNull(); }

  /// Fails with "file:line: 'key': what" (line of `at` when it has one; no key part when empty).
  [[noreturn]] void fail(const YAML::Node& at, const std::string& key, const std::string& what) const;
  /// Fails with "file: what" (no line, no key).
  [[noreturn]] void failFile(const std::string& what) const;

  /// `map` must be a mapping whose keys are plain words, all in `allowed`, each given once.
  void expectKeys(const YAML::Node& map, const std::string& path, const std::set<std::string>& allowed) const;
  /// `map` must be a mapping whose keys are plain words, each given once (any names).
  void expectUniqueKeys(const YAML::Node& map, const std::string& path) const;
  /// `node` must be a list; `what` says what its entries are, e.g. "captures".
  void expectSequence(const YAML::Node& node, const std::string& key, const std::string& what) const;

  /// map[key], which must be given and not null.
  YAML::Node required(const YAML::Node& map, const std::string& path, const std::string& key) const;

  std::string string(const YAML::Node& node, const std::string& key) const;
  double number(const YAML::Node& node, const std::string& key) const;  ///< finite
  /// A finite number whose magnitude is at most `max_abs`: beyond it, "file:line: 'key': 1e+300
  /// px is beyond any <beyond> (<limit>); check the value" (a typo: an exponent, a missing decimal
  /// point). `unit` is named after the value ("px", "mm"; may be empty).
  double boundedNumber(const YAML::Node& node, const std::string& key, double max_abs, const std::string& unit,
                       const std::string& beyond) const;
  int integer(const YAML::Node& node, const std::string& key) const;    ///< within +-1e9
  std::uint64_t unsignedInteger(const YAML::Node& node, const std::string& key) const;
  bool boolean(const YAML::Node& node, const std::string& key) const;  ///< true/false (yes/no, on/off)
  /// [x, y]; `unit` (e.g. "mm", "px") is named in the message.
  Eigen::Vector2d vector2(const YAML::Node& node, const std::string& key, const std::string& unit = {}) const;
  /// [x, y, z]; `unit` (e.g. "mm") is named in the message.
  Eigen::Vector3d vector3(const YAML::Node& node, const std::string& key, const std::string& unit = {}) const;
  /// 3 rows of 3 numbers, [[r00, r01, r02], [...], [...]].
  Eigen::Matrix3d matrix3(const YAML::Node& node, const std::string& key) const;

  /// "path.key" ("key" at the root).
  static std::string join(const std::string& path, const std::string& key);
  /// What a node holds, for messages: "nothing", "'text'", "a list of 3", "a mapping".
  static std::string describe(const YAML::Node& node);

  const std::filesystem::path& file() const { return file_; }

 private:
  [[noreturn]] void raise(const std::string& message) const;

  template <typename Error>
  static void raiseAs(const std::string& message) {
    throw Error(message);
  }

  std::filesystem::path file_;
  Raise raise_;
  std::string missing_hint_;
};

}  // namespace gantrycal::pipeline
