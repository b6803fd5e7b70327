// The columns of a CSV table the testbed writes (a run's log.csv, a sweep's
// results.csv): one list of name, type, unit and meaning, from which both
// the CSV header and its schema file (*.schema.json, in the style of a
// Frictionless Table Schema) are written, so the two cannot drift apart.
#pragma once

#include <string>
#include <vector>

namespace formation {

struct TableColumn {
  std::string name;
  std::string type = "number";  // "number", "integer", "string" or "boolean"
  std::string unit;             // "m", "rad", "m/s", "rad/s", "s", "1" (dimensionless), ...; "" for text
  std::string description;
};

// A CSV cell: the text itself, or quoted (RFC 4180) when it holds a comma,
// a quote or a line break.
std::string CsvField(const std::string& text);

// "name1,name2,...\n", each name a CsvField. The log's names never need
// quoting (robot names are checked for that); a sweep's axis names may.
std::string CsvHeader(const std::vector<TableColumn>& columns);

// {"fields": [{"name", "type", "unit", "description"}, ...], "missingValues": [""]}:
// an empty cell means "no value" (not measured yet, not settled, ...).
std::string TableSchemaJson(const std::vector<TableColumn>& columns);

}  // namespace formation
