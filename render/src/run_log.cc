#include "formation/render/run_log.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

#include "formation/render/render_error.h"
#include "formation/worlds/input.h"

namespace formation::render {
namespace {

bool EndsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

// Splits one line at commas (the log never quotes: names and statuses have no commas).
void SplitLine(std::string_view line, std::vector<std::string_view>& cells) {
  cells.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      cells.push_back(line.substr(start));
      return;
    }
    cells.push_back(line.substr(start, comma - start));
    start = comma + 1;
  }
}

}  // namespace

int RunLog::Find(std::string_view name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i].name == name) return static_cast<int>(i);
  return -1;
}

const std::vector<double>& RunLog::Numbers(std::string_view name) const {
  const int i = Find(name);
  if (i < 0) throw RenderError(source + ": no column " + std::string(name));
  if (columns[i].is_text) throw RenderError(source + ": column " + std::string(name) + " is not numeric");
  return columns[i].numbers;
}

RunLog ParseRunLog(std::string_view text, const std::string& source) {
  RunLog log;
  log.source = source;
  const std::size_t lines = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
  std::vector<std::string_view> cells;
  std::size_t pos = 0;
  int line_no = 0;
  bool header = true;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty()) continue;
    SplitLine(line, cells);
    const std::string where = source + ":" + std::to_string(line_no) + ": ";
    if (header) {
      // What the columns will hold, checked before any is allocated.
      if (cells.size() > kMaxLogColumns)
        throw RenderError(where + std::to_string(cells.size()) + " columns, more than the limit of " +
                          std::to_string(kMaxLogColumns));
      double row_bytes = 0.0;
      for (std::string_view c : cells) {
        RunLog::Column col;
        col.name = std::string(c);
        col.is_text = EndsWith(c, ".status") || EndsWith(c, ".mode");
        row_bytes += sizeof(double) + (col.is_text ? sizeof(std::string) : 0);
        log.columns.push_back(std::move(col));
      }
      if (row_bytes * static_cast<double>(lines) > static_cast<double>(kMaxLogMemoryBytes))
        throw RenderError(source + ": " + std::to_string(lines) + " rows of " + std::to_string(cells.size()) +
                          " columns would take more than " + std::to_string(kMaxLogMemoryBytes >> 30) +
                          " GiB to hold");
      for (RunLog::Column& col : log.columns) {
        col.numbers.reserve(lines);
        if (col.is_text) col.text.reserve(lines);
      }
      if (log.Find("t") != 0) throw RenderError(where + "expected a header starting with the time column t");
      header = false;
      continue;
    }
    if (cells.size() != log.columns.size())
      throw RenderError(where + "expected " + std::to_string(log.columns.size()) + " values, found " +
                        std::to_string(cells.size()));
    for (std::size_t i = 0; i < cells.size(); ++i) {
      RunLog::Column& col = log.columns[i];
      if (col.is_text) {
        col.text.emplace_back(cells[i]);
        col.numbers.push_back(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      if (cells[i].empty()) {  // no value (a measured column before the first sample)
        col.numbers.push_back(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      double v = 0.0;
      const char* b = cells[i].data();
      const char* e = b + cells[i].size();
      const auto [p, ec] = std::from_chars(b, e, v);
      if (ec != std::errc() || p != e)
        throw RenderError(where + col.name + ": expected a number, found '" + std::string(cells[i]) + "'");
      col.numbers.push_back(v);
    }
    const std::vector<double>& t = log.columns[0].numbers;
    if (t.size() >= 2 && !(t.back() >= t[t.size() - 2]))
      throw RenderError(where + "t goes backwards (" + std::to_string(t.back()) + " after " +
                        std::to_string(t[t.size() - 2]) + ")");
    ++log.rows;
  }
  if (header) throw RenderError(source + ": empty log (no header row)");
  return log;
}

RunLog ReadRunLog(const std::string& path) {
  std::string why;
  const std::optional<std::string> text = TryReadInputFile(path, kMaxLogBytes, &why);
  if (!text) throw RenderError(path + ": cannot open the log (" + why + ")");
  return ParseRunLog(*text, path);
}

}  // namespace formation::render
