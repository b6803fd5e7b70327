// Reading a run's DIR/log.csv (the project's own format, docs/world-files.md):
// a header row, then one row per logged tick; every column numeric except
// the links' F.status and F.mode. An empty numeric cell (no value yet) reads as NaN.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace formation::render {

struct RunLog {
  struct Column {
    std::string name;
    std::vector<double> numbers;     // numeric columns (NaN where a text column)
    std::vector<std::string> text;   // text columns only (F.status, F.mode)
    bool is_text = false;
  };
  std::string source;  // file name, for messages
  std::vector<Column> columns;
  std::size_t rows = 0;

  // -1 when absent.
  int Find(std::string_view name) const;
  // Throws RenderError "SOURCE: no column NAME" when absent or not numeric.
  const std::vector<double>& Numbers(std::string_view name) const;
  const std::vector<double>& t() const { return Numbers("t"); }
};

// Bounds on what is read: log.csv must be a regular file of at most 1 GiB,
// with at most 100,000 columns and at most 4 GiB of values once parsed
// (8 bytes a cell, 40 a text cell), checked before the columns are allocated.
inline constexpr std::size_t kMaxLogBytes = std::size_t{1} << 30;
inline constexpr std::size_t kMaxLogColumns = 100000;
inline constexpr std::size_t kMaxLogMemoryBytes = std::size_t{4} << 30;

// Throws RenderError "FILE:LINE: ..." for a ragged row, a bad number, an
// empty file, a time column that goes backwards or a log beyond the bounds.
RunLog ParseRunLog(std::string_view text, const std::string& source);
// Throws RenderError "PATH: cannot open the log (why)" for a missing file, a
// folder, a FIFO, a device or a file larger than kMaxLogBytes.
RunLog ReadRunLog(const std::string& path);

}  // namespace formation::render
