#include "formation/sweeps/regions.h"

#include <cstdio>
#include <filesystem>
#include <string_view>

#include "formation/sweeps/sweep_file.h"
#include "formation/sweeps/sweep_runner.h"
#include "formation/worlds/world_file.h"
#include "internal/files.h"

namespace formation {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr const char* kSweeps[] = {"sim1", "sim2", "sim3"};
constexpr const char* kAxes[] = {"law", "dt", "dl", "dpsi"};

std::vector<std::string> Labels(const Json& axis) {
  std::vector<std::string> out;
  for (const auto& l : axis["labels"]) out.push_back(l.get<std::string>());
  return out;
}

RegionVerdict VerdictOf(const Json& record) {
  if (!record.value("pass", false)) {
    const std::string failure = record.value("failure", std::string());
    return failure == "diverged" || failure == "tipped_over" ? RegionVerdict::kDiverges : RegionVerdict::kNotSettled;
  }
  // The band is not checked while a link avoids: a pass still avoiding at the end has not come back.
  for (const auto& link : record["links"]) {
    if (!link.contains("switches") || link["switches"].empty()) continue;
    if (link["switches"].back()["to"] == "leader_obstacle") return RegionVerdict::kStillAvoiding;
  }
  return RegionVerdict::kConverges;
}

// The index of the label "0" of an axis (the formation's own value).
std::size_t ZeroOf(const std::vector<std::string>& labels, const std::string& what) {
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (labels[i] == "0") return i;
  throw WorldError(what + ": no value labelled 0 (the formation itself)");
}

const char* Symbol(RegionVerdict v) {
  switch (v) {
    case RegionVerdict::kConverges: return "●";
    case RegionVerdict::kNotSettled: return "○";
    case RegionVerdict::kDiverges: return "✕";
    case RegionVerdict::kStillAvoiding: return "△";
  }
  return "?";
}

const char* Name(RegionVerdict v) {
  switch (v) {
    case RegionVerdict::kConverges: return "converges";
    case RegionVerdict::kNotSettled: return "not_settled";
    case RegionVerdict::kDiverges: return "diverges";
    case RegionVerdict::kStillAvoiding: return "still_avoiding";
  }
  return "?";
}

std::string Dt(const std::string& label) { return "dt " + label + " s"; }

// The shape of a region sweep, from its file or its folder: the grid axes law,
// dt, dl and dpsi in that order, one run per point, and a value labelled 0 on
// dl and on dpsi (the formation itself). Throws WorldError naming `where`.
void CheckShape(const std::vector<std::string>& names, const std::vector<std::vector<std::string>>& labels,
                int repetitions, const std::string& where) {
  auto fail = [&](const std::string& what) {
    throw WorldError(where + ": a region sweep has the grid axes law, dt, dl and dpsi, in that order, and one run per "
                             "point (" + what + ")");
  };
  if (names.size() != 4) fail(std::to_string(names.size()) + " axes");
  for (std::size_t a = 0; a < 4; ++a) {
    if (names[a] != kAxes[a]) fail("axis " + std::to_string(a + 1) + " is '" + names[a] + "'");
    if (labels[a].empty()) fail("axis " + names[a] + " has no grid values");
  }
  if (repetitions != 1) fail(std::to_string(repetitions) + " repetitions");
  ZeroOf(labels[2], where + ": axis dl");
  ZeroOf(labels[3], where + ": axis dpsi");
}

}  // namespace

std::vector<RegionMap> ReadRegionMaps(const std::string& sweep_dir, const std::string& name) {
  const Json meta = internal::ReadSweepMetadata(sweep_dir);
  std::vector<std::string> names;
  std::vector<std::vector<std::string>> labels;
  for (const auto& axis : meta["axes"]) {
    names.push_back(axis.value("name", std::string()));
    labels.push_back(axis.contains("labels") ? Labels(axis) : std::vector<std::string>{});
  }
  CheckShape(names, labels, meta.value("repetitions", 1), sweep_dir);
  const auto &laws = labels[0], &steps = labels[1], &dl = labels[2], &dpsi = labels[3];
  const auto records = internal::ReadRunRecords(sweep_dir, meta["fingerprint"].get<std::string>());

  std::vector<RegionMap> maps;
  std::size_t id = 0;
  for (const std::string& law : laws) {
    RegionMap m;
    m.sweep = name;
    m.law = law;
    m.steps = steps;
    m.dl = dl;
    m.dpsi = dpsi;
    m.verdict.assign(steps.size(), std::vector<std::vector<RegionVerdict>>(dpsi.size(), std::vector<RegionVerdict>(dl.size())));
    for (std::size_t s = 0; s < steps.size(); ++s)
      for (std::size_t i = 0; i < dl.size(); ++i)
        for (std::size_t j = 0; j < dpsi.size(); ++j, ++id) {
          auto it = records.find(id);
          if (it == records.end()) throw WorldError(sweep_dir + ": run " + std::to_string(id) + " has no record");
          m.verdict[s][j][i] = VerdictOf(it->second);
        }
    maps.push_back(std::move(m));
  }
  return maps;
}

std::string ConvergedRange(const RegionMap& map, int step, bool along_l) {
  const auto& grid = map.verdict[static_cast<std::size_t>(step)];
  const std::vector<std::string>& labels = along_l ? map.dl : map.dpsi;
  const std::size_t zero = ZeroOf(labels, "regions");
  const std::size_t other = ZeroOf(along_l ? map.dpsi : map.dl, "regions");
  auto at = [&](std::size_t k) { return along_l ? grid[other][k] : grid[k][other]; };
  if (at(zero) != RegionVerdict::kConverges) return "";
  std::size_t lo = zero, hi = zero;
  while (lo > 0 && at(lo - 1) == RegionVerdict::kConverges) --lo;
  while (hi + 1 < labels.size() && at(hi + 1) == RegionVerdict::kConverges) ++hi;
  auto bound = [&](std::size_t k, bool low) {
    const bool edge = low ? k == 0 : k + 1 == labels.size();
    return labels[k] + (edge ? " (the grid's edge)" : "");
  };
  if (lo == hi) return labels[lo] + " only";
  return bound(lo, true) + " to " + bound(hi, false);
}

std::vector<std::string> RegionsSection(const std::vector<RegionMap>& maps, const RegionsOptions& options) {
  std::vector<std::string> out;
  auto line = [&](const std::string& text) { out.push_back(text); };
  line("## Regions of attraction");
  line("");
  line("From how far off does each law still bring the formation in? The sweeps of `worlds/paper/regions/` start the");
  line("follower of each simulation at l_d + dl, psi_d + dpsi (the paper world's start moved; heading and speed as");
  line("there) and run each law at the world's step and at a tenth of it, through the sweep machinery (`formation");
  line("sweep` on the same files gives the same runs). A cell *converges* when its run is inside the band (0.5 % of");
  line("l_d in l, 10 mrad in psi) from a time near the end to the end of the run (each file's header says when) and,");
  line("in simulation 3, has left leader-obstacle mode by then; the other verdicts are: not settled (inside no band");
  line("at the end, or not for the whole tail), diverged (an error past 1e5, which stops the run) and still avoiding.");
  line("The range along an axis is the contiguous span of offsets around the formation (the other offset 0) over");
  line("which every cell converges, at each step; where the two steps agree on every cell the map is converged in the");
  line("step, and where they do not, the cells that change are marked (symbol at dt / symbol at dt/10).");
  line("");
  line("| simulation | law | dl range (dpsi = 0) | dpsi range [rad] (dl = 0) | cells converging, dt / dt/10 | cells that change with the step |");
  line("|---|---|---|---|---|---|");
  for (const RegionMap& m : maps) {
    auto range = [&](bool along_l) {
      std::string coarse = ConvergedRange(m, 0, along_l), fine = ConvergedRange(m, 1, along_l);
      if (coarse.empty()) coarse = "none";
      if (fine.empty()) fine = "none";
      return coarse == fine ? coarse + " (both steps)" : Dt(m.steps[0]) + ": " + coarse + "; " + Dt(m.steps[1]) + ": " + fine;
    };
    int converged[2] = {0, 0}, changed = 0, cells = 0;
    for (std::size_t j = 0; j < m.dpsi.size(); ++j)
      for (std::size_t i = 0; i < m.dl.size(); ++i) {
        ++cells;
        for (int s = 0; s < 2; ++s) converged[s] += m.verdict[static_cast<std::size_t>(s)][j][i] == RegionVerdict::kConverges;
        changed += m.verdict[0][j][i] != m.verdict[1][j][i];
      }
    line("| " + m.sweep + " | " + m.law + " | " + range(true) + " | " + range(false) + " | " + std::to_string(converged[0]) +
         " / " + std::to_string(converged[1]) + " of " + std::to_string(cells) + " | " + std::to_string(changed) + " |");
  }
  line("");
  line("What the maps show. The first-order laws of simulation 1 converge from every start in psi; from the far starts");
  line("in l they are *not settled* rather than diverging: after 20 s a psi residual of a few tens of mrad (the slow");
  line("adaptation of simulation 1's section) or an l error of about 10 units remains. The second-order law's region is");
  line("narrow in l: its regressor s = (1, |e|, |e|^2) grows with the square of the error in the paper's units, so from a");
  line("start tens of units off theta_hat, and with it the relay's height rho, grow fast, the sampled relay chatters and");
  line("the run diverges; that is where the step matters (the cells that change), and a tenth of the step does not");
  line("always help. The Desai baseline, given the leaders' speeds, converges from nearly every start of every grid: the");
  line("scenarios can be completed from those starts, and what fails there is the adaptive law.");
  line("");
  line("The maps: rows dpsi [rad], columns dl (the paper's units); ● converges, ○ not settled, ✕ diverges, △ still");
  line("avoiding at the end; a cell whose verdict changes with the step shows both (at dt / at dt/10).");
  std::string current;
  for (const RegionMap& m : maps) {
    if (m.sweep != current) {
      current = m.sweep;
      line("");
      line("### Simulation " + m.sweep.substr(3) + " (`worlds/paper/regions/" + m.sweep + ".yaml`; steps " + m.steps[0] +
           " and " + m.steps[1] + " s)");
      line("");
      line("![region of attraction of simulation " + m.sweep.substr(3) + ", a panel per law and step](" +
           options.images_link + "/regions_" + m.sweep + ".png)");
    }
    line("");
    line(m.law + ":");
    line("");
    std::string header = "| dpsi \\ dl |", rule = "|---|";
    for (const std::string& l : m.dl) header.append(" ").append(l).append(" |"), rule.append("---|");
    line(header);
    line(rule);
    for (std::size_t j = m.dpsi.size(); j-- > 0;) {
      std::string row = "| " + m.dpsi[j] + " |";
      for (std::size_t i = 0; i < m.dl.size(); ++i) {
        const RegionVerdict a = m.verdict[0][j][i], b = m.verdict[1][j][i];
        row.append(" ").append(Symbol(a));
        if (a != b) row.append(" / ").append(Symbol(b));
        row.append(" |");
      }
      line(row);
    }
  }
  return out;
}

namespace {

SweepSpec LoadRegionSweep(const RegionsOptions& options, const char* name) {
  const std::string file = (fs::path(options.sweeps_dir) / (std::string(name) + ".yaml")).string();
  LoadOptions load;
  load.allow_large = true;  // the finer step of simulation 2 is 6 million steps a run
  SweepSpec sweep = LoadSweepFile(file, load);
  std::vector<std::string> names;
  std::vector<std::vector<std::string>> labels;
  for (const SweepAxis& axis : sweep.axes) {
    names.push_back(axis.name);
    labels.push_back(axis.continuous ? std::vector<std::string>{} : axis.labels);
  }
  CheckShape(names, labels, sweep.repetitions, file);
  return sweep;
}

}  // namespace

void CheckRegionSweeps(const RegionsOptions& options) {
  for (const char* name : kSweeps) (void)LoadRegionSweep(options, name);
}

std::vector<std::string> RegionsOfAttraction(const RegionsOptions& options) {
  std::vector<RegionMap> maps;
  std::vector<std::string> work;
  Json figures = Json::array();
  for (const char* name : kSweeps) {
    const SweepSpec sweep = LoadRegionSweep(options, name);
    const std::string dir = (fs::path(options.out_dir) / name).string();
    std::error_code ec;
    fs::remove_all(dir, ec);  // afresh: the report speaks of this build's runs only
    if (ec) throw std::runtime_error(dir + ": cannot remove the earlier runs: " + ec.message());
    if (options.progress) std::fprintf(stderr, "reproduce: regions of attraction, %s: %s\n", name, WorkText(sweep).c_str());
    work.push_back(std::string(name) + ": " + WorkText(sweep));
    SweepRunOptions run;
    run.out_dir = dir;
    run.jobs = options.jobs;
    run.progress = options.progress;
    const SweepRunReport report = RunSweep(sweep, run);
    if (report.interrupted) throw std::runtime_error(dir + ": the sweep was interrupted");
    for (RegionMap& m : ReadRegionMaps(dir, name)) {
      Json f;
      f["sweep"] = m.sweep;
      f["law"] = m.law;
      f["steps"] = m.steps;
      f["dl"] = m.dl;
      f["dpsi"] = m.dpsi;
      Json grids = Json::array();
      for (const auto& grid : m.verdict) {
        Json rows = Json::array();
        for (const auto& r : grid) {
          Json cells = Json::array();
          for (RegionVerdict v : r) cells.push_back(Name(v));
          rows.push_back(cells);
        }
        grids.push_back(rows);
      }
      f["verdict"] = grids;  // [step][dpsi][dl]
      figures.push_back(f);
      maps.push_back(std::move(m));
    }
  }
  internal::WriteFileAtomic((fs::path(options.out_dir) / "regions.json").string(), figures.dump(1) + "\n");
  std::vector<std::string> section = RegionsSection(maps, options);
  section.push_back("");
  std::string text = "The region sweeps made";
  for (std::size_t i = 0; i < work.size(); ++i) text += (i ? "; " : " ") + work[i];
  section.push_back(text + ".");
  return section;
}

}  // namespace formation
