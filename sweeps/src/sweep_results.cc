#include "formation/sweeps/sweep_results.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <functional>
#include <filesystem>
#include <limits>
#include <map>
#include <set>

#include "formation/worlds/build_info.h"
#include "formation/worlds/table_schema.h"
#include "formation/worlds/world_file.h"
#include "internal/files.h"

namespace formation {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string NumberText(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "nan";
  char buffer[32];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, ec == std::errc() ? end : buffer);
}

std::string Short(double v) {
  if (std::isinf(v)) return "not settled";
  if (std::isnan(v)) return "–";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", v);
  return buffer;
}

// A cell: empty for null (no value: not settled, passed, ...).
std::string Cell(const Json& v) {
  if (v.is_null()) return "";
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_unsigned()) return std::to_string(v.get<std::uint64_t>());
  if (v.is_number_integer()) return std::to_string(v.get<std::int64_t>());
  if (v.is_number()) return NumberText(v.get<double>());
  if (v.is_string()) return CsvField(v.get<std::string>());
  return CsvField(v.dump());
}

// A run's number under `key`; null is `null_value`.
double Value(const Json& run, const char* key, double null_value) {
  const auto it = run.find(key);
  if (it == run.end() || !it->is_number()) return null_value;
  return it->get<double>();
}

double Median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  if (n % 2) return v[n / 2];
  if (std::isinf(v[n / 2 - 1]) || std::isinf(v[n / 2])) return v[n / 2];
  return 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Group {
  std::string label;
  std::size_t runs = 0, passed = 0;
  std::map<std::string, std::size_t> failures;
  std::vector<double> settling, distance, bearing;

  void Add(const Json& run) {
    ++runs;
    if (run.value("pass", false)) ++passed;
    else ++failures[run.value("failure", std::string("?"))];
    // Not settled (null) counts as later than any settled run.
    settling.push_back(run.contains("settling_time") ? Value(run, "settling_time", kInf)
                                                     : Value(run, "band_settling_time", kInf));
    distance.push_back(Value(run, "final_distance_error", std::numeric_limits<double>::quiet_NaN()));
    bearing.push_back(Value(run, "final_bearing_error", std::numeric_limits<double>::quiet_NaN()));
  }
};

std::string FailureText(const std::map<std::string, std::size_t>& failures) {
  std::string s;
  for (const char* kind : {"diverged", "collision", "band"}) {
    auto it = failures.find(kind);
    if (it != failures.end()) s += (s.empty() ? "" : ", ") + std::string(kind) + " " + std::to_string(it->second);
  }
  for (const auto& [kind, n] : failures)
    if (kind != "diverged" && kind != "collision" && kind != "band")
      s += (s.empty() ? "" : ", ") + kind + " " + std::to_string(n);
  return s.empty() ? "–" : s;
}

std::string Table(const std::string& title, const std::string& column, const std::vector<Group>& groups) {
  std::string s = "## " + title + "\n\n| " + column +
                  " | runs | passed | pass rate | failures | median settling (s) | median final distance error (m) | "
                  "median final bearing error (rad) |\n|---|---:|---:|---:|---|---:|---:|---:|\n";
  for (const Group& g : groups) {
    if (g.runs == 0) continue;
    char rate[16];
    std::snprintf(rate, sizeof rate, "%.0f %%", 100.0 * static_cast<double>(g.passed) / static_cast<double>(g.runs));
    std::string label = g.label;
    for (std::size_t at = 0; (at = label.find('|', at)) != std::string::npos; at += 2) label.replace(at, 1, "\\|");
    s += "| " + label + " | " + std::to_string(g.runs) + " | " + std::to_string(g.passed) + " | " + rate + " | " +
         FailureText(g.failures) + " | " + Short(Median(g.settling)) + " | " + Short(Median(g.distance)) + " | " +
         Short(Median(g.bearing)) + " |\n";
  }
  return s + "\n";
}

std::vector<Json> Sorted(const std::map<std::size_t, Json>& records) {
  std::vector<Json> runs;
  runs.reserve(records.size());
  for (const auto& [id, record] : records) runs.push_back(record);
  return runs;
}

SweepResultsReport Report(const Json& meta, const std::map<std::size_t, Json>& records) {
  SweepResultsReport report;
  report.total = meta.value("runs", std::size_t{0});
  report.present = records.size();
  for (const auto& [id, record] : records)
    if (record.value("pass", false)) ++report.passed;
  for (std::size_t id = 0; id < report.total; ++id)
    if (!records.count(id)) report.missing.push_back(id);
  return report;
}

}  // namespace

namespace {

// A column of results.csv: what it is, and its cell in a run's row.
struct ResultColumn {
  TableColumn info;
  std::function<std::string(const Json& run)> cell;
};

std::string QuantityUnit(const std::string& q) { return q == "psi" ? "rad" : "m"; }

// The columns for these runs: fixed ones, one per axis, then those that depend
// on the links and the engine, in order of first appearance.
std::vector<ResultColumn> ResultColumns(const Json& meta, const std::vector<Json>& runs) {
  std::vector<ResultColumn> c;
  auto field = [](const char* key) { return [key](const Json& run) { return Cell(run.value(key, Json())); }; };
  c.push_back({{"id", "integer", "1", "run id: point * repetitions + repetition"}, field("id")});
  c.push_back({{"point", "integer", "1", "the point of the sweep (grid: the first axis varies slowest)"}, field("point")});
  c.push_back({{"repetition", "integer", "1", "the repetition of the point"}, field("repetition")});
  c.push_back({{"seed", "integer", "1", "the run's world seed (docs/sweeps.md: how it derives from the sweep's)"},
               field("seed")});
  for (const auto& axis : meta["axes"]) {
    const std::string name = axis["name"].get<std::string>();
    c.push_back({{name, "string", "", "axis " + name + ": the label of the run's value"},
                 [name](const Json& run) { return Cell(run["values"].value(name, Json())); }});
  }
  c.push_back({{"controllers", "string", "", "the links' laws, type/variant"}, field("controllers")});
  c.push_back({{"status", "string", "", "how the run ended: ok, diverged, tipped_over or never_sensed"},
               field("status")});
  c.push_back({{"pass", "boolean", "", "whether the run met the sweep's criteria"}, field("pass")});
  c.push_back({{"failure", "string", "", "the first criterion it failed: diverged, tipped_over, never_sensed, "
                                         "collision or band (empty: passed)"},
               field("failure")});
  c.push_back({{"failure_time", "number", "s", "when the failure happened (empty: passed)"}, field("failure_time")});
  c.push_back({{"settling_time", "number", "s",
                "the links' settling time as in summary.json (the latest link's); empty: some link had not settled"},
               field("settling_time")});
  c.push_back({{"band_settling_time", "number", "s",
                "the last time an error named in the criteria's band was outside its bound; empty: still outside "
                "at the end"},
               field("band_settling_time")});
  c.push_back({{"final_distance_error", "number", "m", "the largest |final true error| over the links' distances"},
               field("final_distance_error")});
  c.push_back({{"final_bearing_error", "number", "rad", "the largest |final true error| over the links' bearings"},
               field("final_bearing_error")});
  c.push_back({{"min_separation", "number", "m", "the smallest distance between two bodies' axle centres"},
               field("min_separation")});

  std::set<std::string> seen;
  std::vector<ResultColumn> max_after, links, channels;
  for (const Json& run : runs) {
    for (const auto& item : run["max_error_after"].items()) {
      const std::string name = item.key();  // a named copy: lambdas cannot capture a structured binding in clang 14
      if (seen.insert("max_after." + name).second) {
        const std::string q = name.substr(name.rfind('.') + 1);
        max_after.push_back({{"max_after." + name, "number", QuantityUnit(q),
                              "max |true error| of " + name + " after the criteria's `after`"},
                             [name](const Json& r) { return Cell(r["max_error_after"].value(name, Json())); }});
      }
    }
    for (const auto& link : run["links"]) {
      const std::string follower = link["follower"].get<std::string>();
      const std::string f = follower + ".";
      auto of_link = [follower](std::function<Json(const Json& link)> get) {
        return [follower, get](const Json& r) {
          for (const auto& l : r["links"])
            if (l["follower"] == follower) return Cell(get(l));
          return std::string();
        };
      };
      std::vector<ResultColumn> columns;
      columns.push_back({{f + "settling_time", "number", "s",
                          follower + "'s settling time (summary.json); empty: not settled"},
                         of_link([](const Json& l) { return l.value("settling_time", Json()); })});
      for (const auto& [q, e] : link["errors"].items()) {
        const std::string unit = QuantityUnit(q);
        for (auto [m, what] : {std::pair{"final", "final true error"}, std::pair{"rms", "RMS of the true error"},
                               std::pair{"max_abs", "max |true error|"}})
          columns.push_back({{f + q + "." + m, "number", unit, follower + ": " + what + " of " + q},
                             of_link([q = q, m = std::string(m)](const Json& l) {
                               return l["errors"].contains(q) ? l["errors"][q].value(m, Json()) : Json();
                             })});
        columns.push_back({{f + q + ".overshoot_percent", "number", "%",
                            follower + ": overshoot of " + q + ", in % of its initial error"},
                           of_link([q = q](const Json& l) {
                             return l["errors"].contains(q) ? l["errors"][q].value("overshoot_percent", Json()) : Json();
                           })});
      }
      columns.push_back({{f + "control_effort", "number", "mixed",
                          follower + ": integral of u0^2 + u1^2 over the run (units of the commands squared, times s)"},
                         of_link([](const Json& l) { return l.value("control_effort", Json()); })});
      columns.push_back({{f + "saturation_time", "number", "s", follower + ": time its command was clipped by a limit"},
                         of_link([](const Json& l) { return l.value("saturation_time", Json()); })});
      for (ResultColumn& col : columns)
        if (seen.insert(col.info.name).second) links.push_back(std::move(col));
    }
    if (run.contains("engine_channels"))
      for (const auto& [name, stats] : run["engine_channels"].items())
        for (auto [m, what] : {std::pair{"mean_abs", "mean |value|"}, std::pair{"max_abs", "largest |value|"}})
          if (seen.insert(name + "." + m).second)
            channels.push_back({{name + "." + m, "number", stats.value("unit", std::string()),
                                 std::string(what) + " of the engine channel " + name + " over the run"},
                                [name = name, m = std::string(m)](const Json& r) {
                                  if (!r.contains("engine_channels") || !r["engine_channels"].contains(name))
                                    return std::string();
                                  return Cell(r["engine_channels"][name].value(m, Json()));
                                }});
  }
  for (auto* group : {&max_after, &links, &channels})
    for (ResultColumn& col : *group) c.push_back(std::move(col));
  c.push_back({{"detail", "string", "", "what failed, with the numbers"}, field("detail")});
  return c;
}

std::vector<TableColumn> Infos(const std::vector<ResultColumn>& columns) {
  std::vector<TableColumn> infos;
  for (const ResultColumn& c : columns) infos.push_back(c.info);
  return infos;
}

}  // namespace

std::string ResultsCsv(const Json& meta, const std::vector<Json>& runs) {
  const std::vector<ResultColumn> columns = ResultColumns(meta, runs);
  std::string s = CsvHeader(Infos(columns));
  for (const Json& run : runs) {
    for (std::size_t i = 0; i < columns.size(); ++i) {
      if (i) s.push_back(',');
      s += columns[i].cell(run);
    }
    s.push_back('\n');
  }
  return s;
}

std::string ResultsSchema(const Json& meta, const std::vector<Json>& runs) {
  return TableSchemaJson(Infos(ResultColumns(meta, runs)));
}

std::string SummaryMarkdown(const Json& meta, const std::vector<Json>& runs) {
  const std::size_t total = meta.value("runs", std::size_t{0});
  std::string s = "# Sweep `" + meta.value("name", std::string("?")) + "`\n\n";
  const std::string description = meta.value("description", std::string());
  if (!description.empty()) s += description + "\n\n";
  std::size_t passed = 0;
  Group all;
  for (const Json& run : runs) {
    all.Add(run);
    if (run.value("pass", false)) ++passed;
  }
  s += std::to_string(runs.size()) + " of " + std::to_string(total) + " runs (" +
       std::to_string(meta.value("points", 0)) + " points x " + std::to_string(meta.value("repetitions", 0)) +
       " repetitions, " + meta.value("sampling", std::string("grid")) + " sampling, sweep seed " +
       (meta["seed"].is_string() ? meta["seed"].get<std::string>() : Cell(meta.value("seed", Json()))) +
       "), base world `" + fs::path(meta.value("base", std::string("?"))).filename().string() + "`.\n";
  if (meta.contains("build")) {
    s += "Made by " + BuildText(BuildFromJson(nlohmann::json::parse(meta["build"].dump())));
    if (meta.contains("resumed_by"))
      for (const auto& b : meta["resumed_by"])
        s += "; resumed by " + BuildText(BuildFromJson(nlohmann::json::parse(b.dump())));
    s += ".\n";
  }
  if (runs.size() < total) {
    std::set<std::size_t> present;
    for (const Json& run : runs) present.insert(run["id"].get<std::size_t>());
    std::string missing;
    std::size_t listed = 0;
    for (std::size_t id = 0; id < total && listed < 20; ++id)
      if (!present.count(id)) {
        missing += (missing.empty() ? "" : ", ") + std::to_string(id);
        ++listed;
      }
    if (total - runs.size() > listed) missing += ", ...";
    s += "**Incomplete:** " + std::to_string(total - runs.size()) + " runs missing (ids " + missing + ").\n";
  }
  const Json& c = meta["criteria"];
  std::string criteria;
  if (!c["band"].empty()) {
    criteria += "after " + Short(c["after"].get<double>()) + " s every link's true error within";
    for (const auto& [name, bound] : c["band"].items()) criteria += " " + name + " " + Short(bound.get<double>());
  }
  if (c["max_error"].is_number())
    criteria += (criteria.empty() ? "" : "; ") + std::string("no |error| above ") + Short(c["max_error"].get<double>());
  if (c["min_separation"].get<double>() > 0.0)
    criteria += (criteria.empty() ? "" : "; ") + std::string("no two bodies closer than ") +
                Short(c["min_separation"].get<double>()) + " m";
  s += "Pass: " + (criteria.empty() ? std::string("no criteria; only a non-finite state fails") : criteria) + ".\n";
  char rate[32];
  std::snprintf(rate, sizeof rate, "%.0f %%", runs.empty() ? 0.0 : 100.0 * passed / static_cast<double>(runs.size()));
  s += "Passed: " + std::to_string(passed) + " of " + std::to_string(runs.size()) + " (" + rate +
       "); failures: " + FailureText(all.failures) + ".\n\n";
  s += "Settling: as in each run's summary.json, the last time a link's error was outside its settling band "
       "(the latest link's); not settled: some link was still outside at the end (counted as later than any). "
       "Final errors: the largest |final true error| over the links, of distances (l, l13, l23) and of bearings "
       "(psi). Medians over the group's runs.\n\n";

  // Per law, in order of first appearance.
  std::vector<Group> laws;
  for (const Json& run : runs) {
    const std::string law = run.value("controllers", std::string("?"));
    auto it = std::find_if(laws.begin(), laws.end(), [&](const Group& g) { return g.label == law; });
    if (it == laws.end()) {
      laws.push_back({});
      laws.back().label = law;
      it = laws.end() - 1;
    }
    it->Add(run);
  }
  s += Table("By law (the links' controllers, type/variant)", "controllers", laws);

  // Per axis value, in the axis's order; a range drawn at random in five bins.
  for (const auto& axis : meta["axes"]) {
    const std::string name = axis["name"].get<std::string>();
    std::vector<Group> groups;
    if (axis.contains("labels")) {
      for (const auto& label : axis["labels"]) {
        groups.push_back({});
        groups.back().label = label.get<std::string>();
      }
      for (const Json& run : runs) {
        const std::string v = run["values"].value(name, std::string());
        for (Group& g : groups)
          if (g.label == v) g.Add(run);
      }
    } else {
      const double from = axis["range"]["from"].get<double>(), to = axis["range"]["to"].get<double>();
      constexpr int kBins = 5;
      for (int b = 0; b < kBins; ++b) {
        groups.push_back({});
        std::string label(1, '[');
        label += Short(from + (to - from) * b / kBins) + ", " + Short(from + (to - from) * (b + 1) / kBins);
        label += b + 1 == kBins ? "]" : ")";
        groups.back().label = label;
      }
      for (const Json& run : runs) {
        const std::string v = run["values"].value(name, std::string());
        double x = 0.0;
        std::from_chars(v.data(), v.data() + v.size(), x);
        const int b = to > from ? std::clamp(static_cast<int>((x - from) / (to - from) * kBins), 0, kBins - 1) : 0;
        groups[static_cast<std::size_t>(b)].Add(run);
      }
    }
    s += Table("By " + name, name, groups);
  }
  return s;
}

SweepResultsReport WriteSweepResults(const std::string& dir) {
  const Json meta = internal::ReadSweepMetadata(dir);
  const auto records = internal::ReadRunRecords(dir, meta["fingerprint"].get<std::string>());
  const std::vector<Json> runs = Sorted(records);
  internal::WriteFileAtomic((fs::path(dir) / "results.csv").string(), ResultsCsv(meta, runs));
  internal::WriteFileAtomic((fs::path(dir) / "results.schema.json").string(), ResultsSchema(meta, runs));
  internal::WriteFileAtomic((fs::path(dir) / "summary.md").string(), SummaryMarkdown(meta, runs));
  return Report(meta, records);
}

SweepResultsReport MergeSweepResults(const std::vector<std::string>& dirs, const std::string& out_dir) {
  if (dirs.empty()) throw WorldError("--merge: name at least one sweep folder");
  std::vector<Json> metas;
  for (const std::string& dir : dirs) metas.push_back(internal::ReadSweepMetadata(dir));
  const std::string fingerprint = metas.front()["fingerprint"].get<std::string>();
  for (std::size_t i = 1; i < dirs.size(); ++i)
    if (metas[i]["fingerprint"] != fingerprint)
      throw WorldError(dirs[i] + ": holds another sweep than " + dirs.front() + " (fingerprints " +
                       metas[i]["fingerprint"].get<std::string>() + " and " + fingerprint + ")");
  internal::RealSubfolder(out_dir, "runs");
  const internal::SweepFolderWriter writer(out_dir);
  if (fs::exists(fs::path(out_dir) / "sweep.json")) {
    const Json existing = internal::ReadSweepMetadata(out_dir);
    if (existing["fingerprint"] != fingerprint)
      throw WorldError(out_dir + ": holds the results of another sweep (fingerprint " +
                       existing["fingerprint"].get<std::string>() + "); choose another --out");
  } else {
    internal::WriteFileAtomic((fs::path(out_dir) / "sweep.json").string(), metas.front().dump(2) + "\n");
  }

  std::map<std::size_t, Json> merged = internal::ReadRunRecords(out_dir, fingerprint);
  std::map<std::size_t, std::string> from;
  for (const auto& [id, record] : merged) from[id] = out_dir;
  for (const std::string& dir : dirs) {
    for (auto& [id, record] : internal::ReadRunRecords(dir, fingerprint)) {
      auto it = merged.find(id);
      if (it != merged.end()) {
        if (internal::Comparable(it->second) != internal::Comparable(record))
          throw WorldError("run " + std::to_string(id) + " differs between " + from[id] + " and " + dir);
        continue;
      }
      internal::WriteFileAtomic(internal::RunRecordPath(out_dir, id), record.dump(1) + "\n");
      from[id] = dir;
      merged.emplace(id, std::move(record));
    }
  }
  WriteSweepResults(out_dir);
  return Report(metas.front(), merged);
}

}  // namespace formation
