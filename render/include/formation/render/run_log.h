// Reading a run's DIR/log.csv (the project's own format, docs/world-files.md):
// a header row, then one row per logged tick; every column numeric except
// the links' F.status and F.mode. An empty numeric cell (no value yet) reads as NaN.
#pragma once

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

// Throws RenderError "FILE:LINE: ..." for a ragged row, a bad number, an
// empty file or a time column that goes backwards.
RunLog ParseRunLog(std::string_view text, const std::string& source);
RunLog ReadRunLog(const std::string& path);

}  // namespace formation::render
