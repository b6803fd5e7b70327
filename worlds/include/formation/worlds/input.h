// Untrusted input, read within stated bounds: files (regular, below a size
// limit), YAML text (no duplicate keys, bounded scalars, depth and alias
// expansion), numbers (plain or an arithmetic expression with pi) and the
// valid range of a value. Every failure is a WorldError of one line.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

namespace formation {

// A world or sweep file (a sweep's base world too): at most 1 MiB.
inline constexpr std::size_t kMaxInputFileBytes = std::size_t{1} << 20;
// Any YAML scalar (a name, a path, a number): at most 4096 bytes.
inline constexpr std::size_t kMaxScalarBytes = 4096;
// A number or expression (`2*pi/3 - 0.05`): at most 256 characters.
inline constexpr std::size_t kMaxExpressionLength = 256;
// Nesting of lists and maps: at most 200 levels.
inline constexpr int kMaxYamlDepth = 200;
// A document with its aliases expanded: at most 1,000,000 nodes and 16 MiB of scalar text.
inline constexpr std::size_t kMaxExpandedNodes = 1'000'000;
inline constexpr std::size_t kMaxExpandedBytes = std::size_t{16} << 20;

// Whether a symbolic link at the path itself is read through: yes for a file
// the user names (users link their own world files), no for a file of a
// folder from someone else (a run folder's summary.json, log.csv, ...).
enum class InputLinks { kFollow, kRefuse };

// The bytes of a regular file of at most `max_bytes`. A missing file, a
// folder, a FIFO, a device or a larger file is a WorldError
// "PATH: cannot open the WHAT (why)"; nothing is read beyond max_bytes + 1,
// and a FIFO or device is never opened. With InputLinks::kRefuse a symbolic
// link is one too ("it is a symbolic link; refusing to read through it"),
// and is never opened (O_NOFOLLOW).
std::string ReadInputFile(const std::string& path, const std::string& what,
                          std::size_t max_bytes = kMaxInputFileBytes, InputLinks links = InputLinks::kFollow);
// The same, returning nullopt and the reason ("it is a FIFO (named pipe), not
// a regular file", "it is larger than the limit of 1 MiB", "No such file or
// directory") instead of throwing.
std::optional<std::string> TryReadInputFile(const std::string& path, std::size_t max_bytes, std::string* why,
                                            InputLinks links = InputLinks::kFollow);

// Reads YAML text event by event, without building it, and throws WorldError
// "SOURCE:LINE: key.path: what" on: text that is not YAML; a key given twice
// in one map (naming both lines); a scalar longer than kMaxScalarBytes;
// nesting deeper than kMaxYamlDepth; a document whose aliases would expand
// beyond kMaxExpandedNodes or kMaxExpandedBytes (naming the anchor).
// Cost: linear in the text, whatever its aliases.
void CheckYamlText(const std::string& text, const std::string& source);

// A number: plain (`0.05`, `1e-3`) or an arithmetic expression of numbers and
// `pi` with + - * / ^ and parentheses (`2*pi/3`, `pi/180*30`, `1/3`, `2pi/3`),
// evaluated by muParser; at most kMaxExpressionLength characters. Returns
// nullopt and says why in `why` for anything else (names other than pi,
// functions, comparisons, assignments, ...). The result may be non-finite
// (`1/0`); callers check.
std::optional<double> ParseNumberText(const std::string& text, std::string* why = nullptr);

// The text of a value for a message: as written, cut to 40 characters.
std::string Excerpt(const std::string& text);
// A number for a message: whole numbers in digits (100000, not 1e+05), others shortest.
std::string PlainNumberText(double v);

// The valid values of a numeric key: [lo, hi], and 0 too when `zero` is set
// (keys where 0 means "off" or "every step").
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool zero = false;

  bool Contains(double v) const { return (zero && v == 0.0) || (v >= lo && v <= hi); }
  std::string Text() const;  // "[1e-06, 0.1]", "0 or [0.001, 1000000]"
};

// The valid values of an integer key, [lo, hi].
struct IntRange {
  std::int64_t lo = 0, hi = std::numeric_limits<std::int64_t>::max();
  bool Contains(std::int64_t v) const { return v >= lo && v <= hi; }
  std::string Text() const;  // "[1, 100000]"
};

// A whole number in decimal digits (an optional '-'), within `range`.
// Returns nullopt with the reason in `why` otherwise (never truncates).
std::optional<std::int64_t> ParseIntegerText(const std::string& text, const IntRange& range, std::string* why);

}  // namespace formation
