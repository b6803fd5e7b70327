#include "internal/yaml_reader.h"

#include <charconv>
#include <cmath>
#include <numbers>
#include <regex>

namespace formation::internal {

namespace {

std::optional<double> ParsePlain(const std::string& s) {
  double value = 0.0;
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, value);
  if (ec != std::errc() || ptr != end) return std::nullopt;
  return value;
}

// One term: a number, or a multiple of pi: "pi", "2pi", "2*pi", "pi/3", "2*pi/3".
std::optional<double> ParseTerm(const std::string& term) {
  if (auto plain = ParsePlain(term)) return plain;
  static const std::regex kPi(R"(^([0-9.]+)?\s*\*?\s*pi\s*(?:/\s*([0-9.]+))?$)");
  std::smatch m;
  if (!std::regex_match(term, m, kPi)) return std::nullopt;
  double value = std::numbers::pi;
  if (m[1].matched) {
    auto factor = ParsePlain(m[1].str());
    if (!factor) return std::nullopt;
    value *= *factor;
  }
  if (m[2].matched) {
    auto divisor = ParsePlain(m[2].str());
    if (!divisor || *divisor == 0.0) return std::nullopt;
    value /= *divisor;
  }
  return value;
}

std::string Trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t");
  if (begin == std::string::npos) return "";
  return s.substr(begin, s.find_last_not_of(" \t") - begin + 1);
}

}  // namespace

std::optional<double> ParseNumberOrPi(const std::string& text) {
  if (auto plain = ParsePlain(text)) return plain;
  // A sum of signed terms: "2*pi/3 - 0.05", "-pi/2", "pi + 1".
  double total = 0.0;
  std::size_t start = 0;
  double sign = 1.0;
  const std::string t = Trim(text);
  if (t.empty()) return std::nullopt;
  std::size_t i = 0;
  if (t[0] == '-' || t[0] == '+') {
    sign = t[0] == '-' ? -1.0 : 1.0;
    i = start = 1;
  }
  for (;; ++i) {
    const bool at_end = i == t.size();
    // A + or - splits terms unless it is an exponent's sign (1e-3).
    const bool split = !at_end && (t[i] == '+' || t[i] == '-') && i > start &&
                       !(t[i - 1] == 'e' || t[i - 1] == 'E');
    if (!at_end && !split) continue;
    auto term = ParseTerm(Trim(t.substr(start, i - start)));
    if (!term) return std::nullopt;
    total += sign * *term;
    if (at_end) break;
    sign = t[i] == '-' ? -1.0 : 1.0;
    start = i + 1;
  }
  return total;
}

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
