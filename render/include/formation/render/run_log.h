// Reading a run's DIR/log.csv (the project's own format, docs/world-files.md):
// a header row, then one row per logged tick; every column numeric except
// the links' F.status and F.mode. A blank cell is a value not yet measured
// (NaN). When a table schema lies beside the file (log.schema.json for
// log.csv; Frictionless Table Schema style:
//   {"fields": [{"name", "type": "number"|"integer"|"string", "unit", "description"}],
//    "missingValues": [""]})
// its types say which columns are text and its units and descriptions are
// kept with the columns; without one, the rules above apply.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace formation::render {

struct TableSchema {
  struct Field {
    std::string name, type, unit, description;
  };
  std::string source;  // file name, for messages
  std::vector<Field> fields;
  std::vector<std::string> missing_values = {""};
  const Field* Find(std::string_view name) const;  // nullptr when absent
};

// Throws RenderError "SOURCE: ..." when the text is not such a schema.
TableSchema ParseTableSchema(std::string_view json, const std::string& source);
// PATH.csv -> PATH.schema.json (any other name: NAME.schema.json).
std::string SchemaPathFor(const std::string& csv_path);
// The schema beside a CSV file, when there is one; throws RenderError when it is malformed.
std::optional<TableSchema> ReadSchemaBeside(const std::string& csv_path);

struct RunLog {
  struct Column {
    std::string name;
    std::vector<double> numbers;     // numeric columns (NaN where blank; NaN throughout a text column)
    std::vector<std::string> text;   // text columns only (F.status, F.mode)
    bool is_text = false;
    std::string unit;         // from the schema ("" without one)
    std::string description;  // from the schema
  };
  std::string source;  // file name, for messages
  std::vector<Column> columns;
  std::size_t rows = 0;
  bool has_schema = false;  // units and descriptions came from a table schema

  // -1 when absent.
  int Find(std::string_view name) const;
  // Throws RenderError "SOURCE: no column NAME" when absent or not numeric.
  const std::vector<double>& Numbers(std::string_view name) const;
  const std::vector<double>& t() const { return Numbers("t"); }
  // The schema's unit of a column; `fallback` without a schema or a unit there.
  std::string Unit(std::string_view name, const std::string& fallback) const;
};

// Bounds on what is read: log.csv must be a regular file of at most 1 GiB,
// with at most 100,000 columns and at most 4 GiB of values once parsed
// (8 bytes a cell, 40 a text cell), checked before the columns are allocated.
inline constexpr std::size_t kMaxLogBytes = std::size_t{1} << 30;
inline constexpr std::size_t kMaxLogColumns = 100000;
inline constexpr std::size_t kMaxLogMemoryBytes = std::size_t{4} << 30;

// A log's times: finite, from 0 to the longest a run may last (a world's
// duration is at most 1e6 s), never going backwards. So the work of reading,
// drawing or exporting a log is bounded by its size, whatever its numbers.
inline constexpr double kMaxLogTime = 1e6;

// Throws RenderError "FILE:LINE: ..." for a ragged row, a bad number, an
// empty file, a time that is blank, not finite, outside [0, kMaxLogTime] or
// goes backwards, or a log beyond the bounds.
RunLog ParseRunLog(std::string_view text, const std::string& source, const TableSchema* schema = nullptr);
// With the schema beside the file when there is one. Throws RenderError
// "PATH: cannot open the log (why)" for a missing file, a folder, a FIFO, a
// device or a file larger than kMaxLogBytes.
RunLog ReadRunLog(const std::string& path);

}  // namespace formation::render
