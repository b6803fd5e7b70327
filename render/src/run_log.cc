#include "formation/render/run_log.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <system_error>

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

// A regular file of at most `max_bytes`, not a symbolic link (a run folder
// may come from someone else), or RenderError "PATH: cannot open the WHAT (why)".
std::string ReadText(const std::string& path, const char* what, std::size_t max_bytes) {
  std::string why;
  std::optional<std::string> text = TryReadInputFile(path, max_bytes, &why, InputLinks::kRefuse);
  if (!text) throw RenderError(path + ": cannot open the " + what + " (" + why + ")");
  return std::move(*text);
}

}  // namespace

const TableSchema::Field* TableSchema::Find(std::string_view name) const {
  for (const Field& f : fields)
    if (f.name == name) return &f;
  return nullptr;
}

TableSchema ParseTableSchema(std::string_view json, const std::string& source) {
  TableSchema schema;
  schema.source = source;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json);
  } catch (const nlohmann::json::parse_error& e) {
    throw RenderError(source + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object() || !j.contains("fields") || !j["fields"].is_array())
    throw RenderError(source + ": expected a table schema, an object with a list of \"fields\"");
  for (std::size_t i = 0; i < j["fields"].size(); ++i) {
    const nlohmann::json& f = j["fields"][i];
    const std::string where = source + ": fields[" + std::to_string(i) + "]";
    if (!f.is_object() || !f.contains("name") || !f["name"].is_string())
      throw RenderError(where + ": expected an object with a \"name\"");
    TableSchema::Field field;
    field.name = f["name"].get<std::string>();
    auto text = [&](const char* key, std::string& out) {
      if (!f.contains(key)) return;
      if (!f[key].is_string()) throw RenderError(where + "." + key + ": expected a string");
      out = f[key].get<std::string>();
    };
    text("type", field.type);
    text("unit", field.unit);
    text("description", field.description);
    if (!field.type.empty() && field.type != "number" && field.type != "integer" && field.type != "string")
      throw RenderError(where + ".type: '" + field.type + "': expected number, integer or string");
    schema.fields.push_back(std::move(field));
  }
  if (j.contains("missingValues")) {
    if (!j["missingValues"].is_array()) throw RenderError(source + ": missingValues: expected a list of strings");
    schema.missing_values.clear();
    for (const nlohmann::json& v : j["missingValues"]) {
      if (!v.is_string()) throw RenderError(source + ": missingValues: expected a list of strings");
      schema.missing_values.push_back(v.get<std::string>());
    }
  }
  return schema;
}

std::string SchemaPathFor(const std::string& csv_path) {
  std::filesystem::path p(csv_path);
  if (p.extension() == ".csv") p.replace_extension();
  return p.string() + ".schema.json";
}

std::optional<TableSchema> ReadSchemaBeside(const std::string& csv_path) {
  const std::string path = SchemaPathFor(csv_path);
  std::error_code ec;
  // Anything by that name is read (a link, a FIFO: a one-line error), only its absence is no schema.
  if (!std::filesystem::exists(std::filesystem::symlink_status(path, ec))) return std::nullopt;
  return ParseTableSchema(ReadText(path, "table schema", kMaxLogBytes), path);
}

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

std::string RunLog::Unit(std::string_view name, const std::string& fallback) const {
  const int i = Find(name);
  return i >= 0 && !columns[i].unit.empty() ? columns[i].unit : fallback;
}

RunLog ParseRunLog(std::string_view text, const std::string& source, const TableSchema* schema) {
  RunLog log;
  log.source = source;
  log.has_schema = schema != nullptr;
  const std::vector<std::string> no_missing = {""};
  const std::vector<std::string>& missing = schema ? schema->missing_values : no_missing;
  auto is_missing = [&missing](std::string_view cell) {
    return std::find(missing.begin(), missing.end(), cell) != missing.end();
  };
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
        const TableSchema::Field* field = schema ? schema->Find(c) : nullptr;
        if (field && !field->type.empty()) {
          col.is_text = field->type == "string";
        } else {
          col.is_text = EndsWith(c, ".status") || EndsWith(c, ".mode") || EndsWith(c, ".mode_reason");
        }
        row_bytes += sizeof(double) + (col.is_text ? sizeof(std::string) : 0);
        if (field) col.unit = field->unit, col.description = field->description;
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
      if (log.columns[0].is_text) throw RenderError(where + "the time column t must be numeric");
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
      if (i > 0 && is_missing(cells[i])) {  // not measured yet
        col.numbers.push_back(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      double v = 0.0;
      const char* b = cells[i].data();
      const char* e = b + cells[i].size();
      const auto [p, ec] = std::from_chars(b, e, v);
      if (ec != std::errc() || p != e)
        throw RenderError(where + col.name + ": expected a number, found '" + std::string(cells[i]) + "'");
      if (i == 0 && !(v >= 0.0 && v <= kMaxLogTime))  // NaN too
        throw RenderError(where + "t: expected a time from 0 to 1e6 s, found '" + std::string(cells[i].substr(0, 32)) +
                          (cells[i].size() > 32 ? "...'" : "'"));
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
  const std::string text = ReadText(path, "log", kMaxLogBytes);
  const std::optional<TableSchema> schema = ReadSchemaBeside(path);
  return ParseRunLog(text, path, schema ? &*schema : nullptr);
}

}  // namespace formation::render
