// A strict reader over yaml-cpp nodes: every access names its key path, every
// error names file, line and key, every number and integer is checked against
// its valid range, every list against its length limit, and Finish() rejects
// keys nobody read.
#pragma once

#include <yaml-cpp/yaml.h>

#include <optional>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "formation/worlds/input.h"
#include "formation/worlds/world_file.h"

namespace formation::internal {

class YamlReader {
 public:
  YamlReader(YAML::Node node, std::string file, std::string path);

  bool Has(const std::string& key) const;
  double Number(const std::string& key, const Range& range);
  double Number(const std::string& key, double fallback, const Range& range);
  std::int64_t Integer(const std::string& key, std::int64_t fallback, const IntRange& range);
  std::uint64_t Unsigned(const std::string& key, std::uint64_t fallback);
  std::string String(const std::string& key);
  std::string String(const std::string& key, const std::string& fallback);
  bool Bool(const std::string& key, bool fallback);
  // A two-element list of numbers, or a single number applied to both.
  Eigen::Vector2d Pair(const std::string& key, const Range& range);
  Eigen::Vector2d Pair(const std::string& key, const Eigen::Vector2d& fallback, const Range& range);
  // A list of numbers, one per range (a pose: {position, position, angle}).
  std::vector<double> Numbers(const std::string& key, std::initializer_list<Range> ranges);
  std::vector<double> Numbers(const std::string& key, std::span<const Range> ranges);
  // A number or a list of at most max_items numbers.
  std::vector<double> NumberList(const std::string& key, const Range& range, std::size_t max_items);
  YamlReader Map(const std::string& key);
  std::optional<YamlReader> OptionalMap(const std::string& key);
  std::vector<YamlReader> List(const std::string& key, std::size_t max_items);  // a list of maps
  std::vector<std::string> StringList(const std::string& key, std::size_t max_items);
  // Rejects every key present in the map but never read.
  void Finish() const;

  int line() const { return node_.Mark().line + 1; }
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const;
  [[noreturn]] void FailAt(const YAML::Node& at, const std::string& key, const std::string& what) const;

 private:
  YAML::Node Required(const std::string& key);
  std::string Key(const std::string& key) const {
    if (key.empty()) return path_.empty() ? "document" : path_;
    return path_.empty() ? key : path_ + "." + key;
  }
  double ToNumber(const YAML::Node& value, const std::string& key, const Range& range) const;
  void CheckLength(const YAML::Node& value, const std::string& key, std::size_t max_items) const;

  YAML::Node node_;
  std::string file_;
  std::string path_;
  mutable std::set<std::string> read_;
};

}  // namespace formation::internal
