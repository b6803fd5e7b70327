#include "formation/sweeps/sweep_results.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <set>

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
  if (std::isinf(v)) return "never";
  if (std::isnan(v)) return "–";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", v);
  return buffer;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"') out.push_back('"');
    out.push_back(c);
  }
  return out + "\"";
}

std::string Cell(const Json& v, bool null_is_inf = false) {
  if (v.is_null()) return null_is_inf ? "inf" : "";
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
    settling.push_back(Value(run, "band_settling_time", kInf));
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

std::string ResultsCsv(const Json& meta, const std::vector<Json>& runs) {
  std::vector<std::string> axes;
  for (const auto& axis : meta["axes"]) axes.push_back(axis["name"].get<std::string>());
  // Columns that depend on the links, in order of first appearance.
  std::vector<std::string> max_after, link_columns, channel_columns;
  std::set<std::string> seen;
  constexpr const char* kChannelStats[] = {"mean_abs", "max_abs"};
  for (const Json& run : runs) {
    for (const auto& [name, v] : run["max_error_after"].items())
      if (seen.insert("max_after." + name).second) max_after.push_back(name);
    if (run.contains("engine_channels"))
      for (const auto& [name, stats] : run["engine_channels"].items())
        for (const char* m : kChannelStats)
          if (seen.insert(name + "." + m).second) channel_columns.push_back(name + "." + m);
    for (const auto& link : run["links"]) {
      const std::string f = link["follower"].get<std::string>() + ".";
      std::vector<std::string> columns = {f + "settling_time"};
      for (const auto& [q, e] : link["errors"].items())
        for (const char* m : {"final", "rms", "max_abs", "overshoot_percent"}) columns.push_back(f + q + "." + m);
      columns.push_back(f + "control_effort");
      columns.push_back(f + "saturation_time");
      for (const std::string& c : columns)
        if (seen.insert(c).second) link_columns.push_back(c);
    }
  }
  std::string s = "id,point,repetition,seed";
  for (const std::string& a : axes) s += "," + CsvField(a);
  s += ",controllers,pass,failure,failure_time,band_settling_time,final_distance_error,final_bearing_error,min_separation";
  for (const std::string& c : max_after) s += "," + CsvField("max_after." + c);
  for (const std::string& c : link_columns) s += "," + CsvField(c);
  for (const std::string& c : channel_columns) s += "," + CsvField(c);
  s += ",detail\n";
  for (const Json& run : runs) {
    s += Cell(run["id"]) + "," + Cell(run["point"]) + "," + Cell(run["repetition"]) + "," + Cell(run["seed"]);
    for (const std::string& a : axes) s += "," + Cell(run["values"].value(a, Json()));
    s += "," + Cell(run["controllers"]) + "," + Cell(run["pass"]) + "," + Cell(run["failure"]) + "," +
         Cell(run["failure_time"]) + "," + Cell(run["band_settling_time"], /*null_is_inf=*/true) + "," +
         Cell(run["final_distance_error"]) + "," + Cell(run["final_bearing_error"]) + "," +
         Cell(run["min_separation"]);
    for (const std::string& c : max_after) s += "," + Cell(run["max_error_after"].value(c, Json()));
    std::map<std::string, Json> cells;
    for (const auto& link : run["links"]) {
      const std::string f = link["follower"].get<std::string>() + ".";
      cells[f + "settling_time"] = link["settling_time"];
      for (const auto& [q, e] : link["errors"].items())
        for (const char* m : {"final", "rms", "max_abs", "overshoot_percent"}) cells[f + q + "." + m] = e[m];
      cells[f + "control_effort"] = link["control_effort"];
      cells[f + "saturation_time"] = link["saturation_time"];
    }
    if (run.contains("engine_channels"))
      for (const auto& [name, stats] : run["engine_channels"].items())
        for (const char* m : kChannelStats) cells[name + "." + m] = stats.value(m, Json());
    for (const std::string& c : link_columns) {
      auto it = cells.find(c);
      s += "," + (it == cells.end() ? std::string() : Cell(it->second));
    }
    for (const std::string& c : channel_columns) {
      auto it = cells.find(c);
      s += "," + (it == cells.end() ? std::string() : Cell(it->second));
    }
    s += "," + Cell(run["detail"]) + "\n";
  }
  return s;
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
       std::to_string(meta.value("seed", std::uint64_t{0})) + "), base world `" +
       fs::path(meta.value("base", std::string("?"))).filename().string() + "`.\n";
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
  s += "Settling: the last time a banded error was outside its bound (never: still outside at the end). "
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
  std::error_code ec;
  fs::create_directories(fs::path(out_dir) / "runs", ec);
  if (ec) throw std::runtime_error(out_dir + ": cannot create the output folder: " + ec.message());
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
