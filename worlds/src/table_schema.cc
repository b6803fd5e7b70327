#include "formation/worlds/table_schema.h"

#include <nlohmann/json.hpp>

namespace formation {

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"') out.push_back('"');
    out.push_back(c);
  }
  return out + "\"";
}

std::string CsvHeader(const std::vector<TableColumn>& columns) {
  std::string s;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i) s.push_back(',');
    s.append(CsvField(columns[i].name));
  }
  s.push_back('\n');
  return s;
}

std::string TableSchemaJson(const std::vector<TableColumn>& columns) {
  nlohmann::ordered_json fields = nlohmann::ordered_json::array();
  for (const TableColumn& c : columns)
    fields.push_back({{"name", c.name}, {"type", c.type}, {"unit", c.unit}, {"description", c.description}});
  nlohmann::ordered_json schema;
  schema["fields"] = fields;
  schema["missingValues"] = {""};
  return schema.dump(2) + "\n";
}

}  // namespace formation
