#include "internal/yaml_reader.h"

#include <charconv>
#include <cmath>
#include <numbers>
#include <regex>

namespace formation::internal {

std::optional<double> ParseNumberOrPi(const std::string& text) {
  auto parse = [](const std::string& s) -> std::optional<double> {
    double value = 0.0;
    const char* end = s.data() + s.size();
    auto [ptr, ec] = std::from_chars(s.data(), end, value);
    if (ec != std::errc() || ptr != end) return std::nullopt;
    return value;
  };
  if (auto plain = parse(text)) return plain;
  static const std::regex kPi(R"(^\s*(-)?\s*([0-9.]+)?\s*\*?\s*pi\s*(?:/\s*([0-9.]+))?\s*$)");
  std::smatch m;
  if (!std::regex_match(text, m, kPi)) return std::nullopt;
  double value = std::numbers::pi;
  if (m[2].matched) {
    auto factor = parse(m[2].str());
    if (!factor) return std::nullopt;
    value *= *factor;
  }
  if (m[3].matched) {
    auto divisor = parse(m[3].str());
    if (!divisor || *divisor == 0.0) return std::nullopt;
    value /= *divisor;
  }
  return m[1].matched ? -value : value;
}

YamlReader::YamlReader(YAML::Node node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {
  if (!node_.IsMap()) {
    throw WorldError(file_ + ":" + std::to_string(line()) + ": " + (path_.empty() ? "document" : path_) +
                     ": expected a map of keys");
  }
}

void YamlReader::Fail(const std::string& key, const std::string& what) const { FailAt(node_, key, what); }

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

double YamlReader::ToNumber(const YAML::Node& value, const std::string& key) const {
  if (!value.IsScalar()) FailAt(value, key, "expected a number");
  const std::string text = value.Scalar();
  auto number = ParseNumberOrPi(text);
  if (!number) FailAt(value, key, "expected a number, got '" + text + "'");
  if (!std::isfinite(*number)) FailAt(value, key, "expected a finite number, got '" + text + "'");
  return *number;
}

double YamlReader::Number(const std::string& key) { return ToNumber(Required(key), key); }

double YamlReader::Number(const std::string& key, double fallback) {
  return Has(key) ? ToNumber(node_[key], key) : fallback;
}

std::uint64_t YamlReader::Unsigned(const std::string& key, std::uint64_t fallback) {
  if (!Has(key)) return fallback;
  YAML::Node value = node_[key];
  const std::string text = value.IsScalar() ? value.Scalar() : "";
  std::uint64_t result = 0;
  auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), result);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size())
    FailAt(value, key, "expected a non-negative integer, got '" + text + "'");
  return result;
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

Eigen::Vector2d YamlReader::Pair(const std::string& key) {
  YAML::Node value = Required(key);
  if (value.IsScalar()) {
    const double x = ToNumber(value, key);
    return {x, x};
  }
  if (!value.IsSequence() || value.size() != 2) FailAt(value, key, "expected a number or a list of two numbers");
  return {ToNumber(value[0], key + "[0]"), ToNumber(value[1], key + "[1]")};
}

Eigen::Vector2d YamlReader::Pair(const std::string& key, const Eigen::Vector2d& fallback) {
  return Has(key) ? Pair(key) : fallback;
}

std::vector<double> YamlReader::Numbers(const std::string& key, std::size_t n) {
  YAML::Node value = Required(key);
  if (!value.IsSequence() || value.size() != n)
    FailAt(value, key, "expected a list of " + std::to_string(n) + " numbers");
  std::vector<double> numbers;
  for (std::size_t i = 0; i < n; ++i) numbers.push_back(ToNumber(value[i], key + "[" + std::to_string(i) + "]"));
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

std::vector<YamlReader> YamlReader::List(const std::string& key) {
  YAML::Node value = Required(key);
  if (!value.IsSequence()) FailAt(value, key, "expected a list");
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

std::vector<std::string> YamlReader::StringList(const std::string& key) {
  YAML::Node value = Required(key);
  if (value.IsScalar()) return {value.Scalar()};
  if (!value.IsSequence()) FailAt(value, key, "expected a name or a list of names");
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
