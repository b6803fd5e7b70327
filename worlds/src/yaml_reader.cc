#include "internal/yaml_reader.h"

#include <charconv>
#include <cmath>

#include "formation/core/format.h"

namespace formation::internal {

YamlReader::YamlReader(YAML::Node node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {
  if (!node_.IsMap()) {
    throw WorldError(file_ + ":" + std::to_string(line()) + ": " + (path_.empty() ? "document" : path_) +
                     ": expected a map of keys");
  }
}

void YamlReader::Fail(const std::string& key, const std::string& what) const {
  // At the key's own line when it is present, else at the map's.
  if (!key.empty()) {
    for (auto it = node_.begin(); it != node_.end(); ++it)
      if (it->first.Scalar() == key) FailAt(it->first, key, what);
  }
  FailAt(node_, key, what);
}

void YamlReader::FailAt(const YAML::Node& at, const std::string& key, const std::string& what) const {
  const int at_line = at.Mark().line >= 0 ? at.Mark().line + 1 : line();
  throw WorldError(file_ + ":" + std::to_string(at_line) + ": " + Key(key) + ": " + what);
}

bool YamlReader::Has(const std::string& key) const {
  read_.insert(key);
  return static_cast<bool>(node_[key]);
}

YAML::Node YamlReader::Required(const std::string& key) {
  read_.insert(key);
  YAML::Node value = node_[key];
  if (!value) Fail(key, "missing required key");
  return value;
}

double YamlReader::ToNumber(const YAML::Node& value, const std::string& key, const Range& range) const {
  if (!value.IsScalar()) FailAt(value, key, "expected a number");
  const std::string& text = value.Scalar();
  std::string why;
  auto number = ParseNumberText(text, &why);
  if (!number) FailAt(value, key, "expected a number, got '" + Excerpt(text) + "': " + why);
  if (!std::isfinite(*number)) FailAt(value, key, "expected a finite number, got '" + Excerpt(text) + "'");
  if (!range.Contains(*number))
    FailAt(value, key, "expected a value in " + range.Text() + ", got " + FormatNumber(*number));
  return *number;
}

double YamlReader::Number(const std::string& key, const Range& range) {
  return ToNumber(Required(key), key, range);
}

double YamlReader::Number(const std::string& key, double fallback, const Range& range) {
  return Has(key) ? ToNumber(node_[key], key, range) : fallback;
}

std::int64_t YamlReader::Integer(const std::string& key, std::int64_t fallback, const IntRange& range) {
  if (!Has(key)) return fallback;
  YAML::Node value = node_[key];
  if (!value.IsScalar()) FailAt(value, key, "expected a whole number in " + range.Text());
  std::string why;
  const auto result = ParseIntegerText(value.Scalar(), range, &why);
  if (!result) FailAt(value, key, why);
  return *result;
}

std::uint64_t YamlReader::Unsigned(const std::string& key, std::uint64_t fallback) {
  if (!Has(key)) return fallback;
  YAML::Node value = node_[key];
  const std::string text = value.IsScalar() ? value.Scalar() : "";
  std::uint64_t result = 0;
  auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), result);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size())
    FailAt(value, key, "expected a whole number in [0, 18446744073709551615], got '" + Excerpt(text) + "'");
  return result;
}

void YamlReader::CheckLength(const YAML::Node& value, const std::string& key, std::size_t max_items) const {
  if (value.size() > max_items)
    FailAt(value, key, "at most " + std::to_string(max_items) + " entries, got " + std::to_string(value.size()));
}

std::string YamlReader::String(const std::string& key) {
  YAML::Node value = Required(key);
  if (!value.IsScalar()) FailAt(value, key, "expected a string");
  return value.Scalar();
}

std::string YamlReader::String(const std::string& key, const std::string& fallback) {
  return Has(key) ? String(key) : fallback;
}

bool YamlReader::Bool(const std::string& key, bool fallback) {
  if (!Has(key)) return fallback;
  YAML::Node value = node_[key];
  bool result = false;
  if (!value.IsScalar() || !YAML::convert<bool>::decode(value, result))
    FailAt(value, key, "expected true or false, got '" + (value.IsScalar() ? value.Scalar() : "") + "'");
  return result;
}

Eigen::Vector2d YamlReader::Pair(const std::string& key, const Range& range) {
  YAML::Node value = Required(key);
  if (value.IsScalar()) {
    const double x = ToNumber(value, key, range);
    return {x, x};
  }
  if (!value.IsSequence() || value.size() != 2) FailAt(value, key, "expected a number or a list of two numbers");
  return {ToNumber(value[0], key + "[0]", range), ToNumber(value[1], key + "[1]", range)};
}

Eigen::Vector2d YamlReader::Pair(const std::string& key, const Eigen::Vector2d& fallback, const Range& range) {
  return Has(key) ? Pair(key, range) : fallback;
}

std::vector<double> YamlReader::Numbers(const std::string& key, std::initializer_list<Range> ranges) {
  return Numbers(key, std::span<const Range>(ranges.begin(), ranges.size()));
}

std::vector<double> YamlReader::Numbers(const std::string& key, std::span<const Range> ranges) {
  YAML::Node value = Required(key);
  const std::size_t n = ranges.size();
  if (!value.IsSequence() || value.size() != n)
    FailAt(value, key, "expected a list of " + std::to_string(n) + " numbers");
  std::vector<double> numbers;
  std::size_t i = 0;
  for (const Range& range : ranges) {
    numbers.push_back(ToNumber(value[i], key + "[" + std::to_string(i) + "]", range));
    ++i;
  }
  return numbers;
}

std::vector<double> YamlReader::NumberList(const std::string& key, const Range& range, std::size_t max_items) {
  YAML::Node value = Required(key);
  if (value.IsScalar()) return {ToNumber(value, key, range)};
  if (!value.IsSequence()) FailAt(value, key, "expected a number or a list of numbers");
  CheckLength(value, key, max_items);
  std::vector<double> numbers;
  for (std::size_t i = 0; i < value.size(); ++i)
    numbers.push_back(ToNumber(value[i], key + "[" + std::to_string(i) + "]", range));
  return numbers;
}

YamlReader YamlReader::Map(const std::string& key) {
  YAML::Node value = Required(key);
  if (!value.IsMap()) FailAt(value, key, "expected a map of keys");
  return YamlReader(value, file_, Key(key));
}

std::optional<YamlReader> YamlReader::OptionalMap(const std::string& key) {
  if (!Has(key)) return std::nullopt;
  return Map(key);
}

std::vector<YamlReader> YamlReader::List(const std::string& key, std::size_t max_items) {
  YAML::Node value = Required(key);
  if (!value.IsSequence()) FailAt(value, key, "expected a list");
  CheckLength(value, key, max_items);
  std::vector<YamlReader> items;
  for (std::size_t i = 0; i < value.size(); ++i) {
    const std::string item_key = Key(key) + "[" + std::to_string(i) + "]";
    if (!value[i].IsMap()) {
      throw WorldError(file_ + ":" + std::to_string(value[i].Mark().line + 1) + ": " + item_key +
                       ": expected a map of keys");
    }
    items.emplace_back(value[i], file_, item_key);
  }
  return items;
}

std::vector<std::string> YamlReader::StringList(const std::string& key, std::size_t max_items) {
  YAML::Node value = Required(key);
  if (value.IsScalar()) return {value.Scalar()};
  if (!value.IsSequence()) FailAt(value, key, "expected a name or a list of names");
  CheckLength(value, key, max_items);
  std::vector<std::string> names;
  for (std::size_t i = 0; i < value.size(); ++i) {
    if (!value[i].IsScalar()) FailAt(value[i], key, "expected a name");
    names.push_back(value[i].Scalar());
  }
  return names;
}

void YamlReader::Finish() const {
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string key = it->first.Scalar();
    if (read_.count(key)) continue;
    std::string known;
    for (const std::string& k : read_) known += (known.empty() ? "" : ", ") + k;
    FailAt(it->first, key, "unknown key (known here: " + known + ")");
  }
}

}  // namespace formation::internal
