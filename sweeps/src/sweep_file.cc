#include "formation/sweeps/sweep_file.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <filesystem>
#include <optional>
#include <set>
#include <stdexcept>

#include "formation/core/format.h"
#include "formation/robots/shipped.h"
#include "formation/worlds/input.h"
#include "formation/worlds/world_file.h"
#include "internal/files.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

constexpr std::size_t kMaxPoints = 100000;
// Above this many runs a sweep is large (LoadOptions::allow_large); above
// kMaxRuns it is an error whatever the options.
constexpr std::size_t kMaxRuns = 10'000'000;
// The expanded points' world documents together: at most 1 GiB.
constexpr std::size_t kMaxExpandedPointBytes = std::size_t{1} << 30;

// The valid ranges of the sweep file's own numbers (docs/sweeps.md).
const IntRange kRepetitions{1, 100000};
const IntRange kSamples{1, static_cast<std::int64_t>(kMaxPoints)};
const IntRange kSteps{1, static_cast<std::int64_t>(kMaxPoints)};
const Range kAxisNumber{-1e15, 1e15};
const Range kAfter{0.0, 1e6};      // s
const Range kBound{1e-12, 1e12};   // band bounds, max_error
const Range kSeparation{0.0, 1e6};  // m

// Results' own columns, which an axis cannot be named.
const std::set<std::string> kReservedNames = {
    "id", "point", "repetition", "seed", "controllers", "pass", "failure", "failure_time", "detail",
    "band_settling_time", "final_distance_error", "final_bearing_error", "min_separation"};

const std::set<std::string> kErrorNames = {"l", "psi", "l13", "l23"};

std::string NumberText(double v) {
  char buffer[32];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, ec == std::errc() ? end : buffer);
}

// A strict reader over a map of the sweep file, as the world parser's: every
// error names the file, the line and the key; Finish() rejects keys not read.
class Reader {
 public:
  Reader(const DocNode& node, std::string file, std::string path)
      : node_(node), file_(std::move(file)), path_(std::move(path)) {
    if (node_.kind != DocNode::Kind::kMap) FailAt(node_.line, "", "expected a map of keys");
  }

  [[noreturn]] void FailAt(int line, const std::string& key, const std::string& what) const {
    throw WorldError(file_ + ":" + std::to_string(line > 0 ? line : node_.line) + ": " + Key(key) + ": " + what);
  }
  std::string Key(const std::string& key) const {
    if (key.empty()) return path_.empty() ? "document" : path_;
    return path_.empty() ? key : path_ + "." + key;
  }
  int line() const { return node_.line; }
  const std::string& file() const { return file_; }

  const DocNode* Get(const std::string& key) {
    read_.insert(key);
    return node_.Find(key);
  }
  int KeyLine(const std::string& key) const {
    for (const DocEntry& e : node_.entries)
      if (e.key == key) return e.key_line;
    return node_.line;
  }
  const DocNode& Required(const std::string& key) {
    const DocNode* v = Get(key);
    if (!v) FailAt(node_.line, key, "missing required key");
    return *v;
  }
  double ToNumber(const DocNode& v, const std::string& key, const Range& range) const {
    if (v.kind != DocNode::Kind::kScalar) FailAt(v.line, key, "expected a number");
    std::string why;
    auto number = ParseNumberText(v.scalar, &why);
    if (!number) FailAt(v.line, key, "expected a number, got '" + Excerpt(v.scalar) + "': " + why);
    if (!std::isfinite(*number)) FailAt(v.line, key, "expected a finite number, got '" + Excerpt(v.scalar) + "'");
    if (!range.Contains(*number))
      FailAt(v.line, key, "expected a value in " + range.Text() + ", got " + FormatNumber(*number));
    return *number;
  }
  double Number(const std::string& key, const Range& range) { return ToNumber(Required(key), key, range); }
  double Number(const std::string& key, double fallback, const Range& range) {
    const DocNode* v = Get(key);
    return v ? ToNumber(*v, key, range) : fallback;
  }
  // std::nullopt when absent.
  std::optional<std::int64_t> Integer(const std::string& key, const IntRange& range) {
    const DocNode* v = Get(key);
    if (!v) return std::nullopt;
    if (v->kind != DocNode::Kind::kScalar)
      FailAt(v->line, key, "expected a whole number in " + range.Text() + ", got '" + Excerpt(ToFlowYaml(*v)) + "'");
    std::string why;
    const auto result = ParseIntegerText(v->scalar, range, &why);
    if (!result) FailAt(v->line, key, why);
    return result;
  }
  std::uint64_t Unsigned(const std::string& key, std::uint64_t fallback) {
    const DocNode* v = Get(key);
    if (!v) return fallback;
    std::uint64_t result = 0;
    const std::string& s = v->scalar;
    auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), result);
    if (v->kind != DocNode::Kind::kScalar || s.empty() || ec != std::errc() || ptr != s.data() + s.size())
      FailAt(v->line, key, "expected a whole number in [0, 18446744073709551615], got '" + Excerpt(ToFlowYaml(*v)) + "'");
    return result;
  }
  std::string String(const std::string& key) {
    const DocNode& v = Required(key);
    if (v.kind != DocNode::Kind::kScalar) FailAt(v.line, key, "expected a string");
    return v.scalar;
  }
  std::string String(const std::string& key, const std::string& fallback) {
    if (!Get(key)) return fallback;
    return String(key);
  }
  void Finish() const {
    for (const DocEntry& e : node_.entries) {
      if (read_.count(e.key)) continue;
      std::string known;
      for (const std::string& k : read_) known += (known.empty() ? "" : ", ") + k;
      FailAt(e.key_line, e.key, "unknown key (known here: " + known + ")");
    }
  }

 private:
  const DocNode& node_;
  std::string file_;
  std::string path_;
  mutable std::set<std::string> read_;
};

struct Override {
  const DocPath* path;
  const DocNode* value;
};

// The base document with the overrides applied, parsed by the world parser.
// SetPath errors come out as std::invalid_argument, parser errors as WorldError.
WorldSpec BuildWorld(const DocNode& base, const std::vector<Override>& overrides, const std::string& base_path,
                     std::string* canonical, const LoadOptions& options) {
  DocNode doc = base;
  for (const Override& o : overrides) SetPath(doc, *o.path, *o.value);
  if (canonical) *canonical = ToFlowYaml(doc);
  return ParseWorld(ToLinePreservingYaml(doc), base_path, options);
}

std::string PointText(const SweepSpec& sweep, std::size_t p, const std::vector<std::string>& labels) {
  std::string s = "point " + std::to_string(p) + " (";
  for (std::size_t a = 0; a < sweep.axes.size(); ++a)
    s += (a ? ", " : "") + sweep.axes[a].name + " = " + labels[a];
  return s + ")";
}

std::uint64_t Fnv1a(std::uint64_t h, const std::string& s) {
  for (const char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001B3ULL;
  }
  return h;
}

// Reads one axis: its paths, values (or range) and labels.
SweepAxis ReadAxis(Reader& r, bool random) {
  SweepAxis axis;
  axis.line = r.line();
  const DocNode& path = r.Required("path");
  std::vector<const DocNode*> path_nodes;
  if (path.kind == DocNode::Kind::kList) {
    for (const DocNode& p : path.items) path_nodes.push_back(&p);
    if (path_nodes.empty()) r.FailAt(path.line, "path", "empty list of paths");
  } else {
    path_nodes.push_back(&path);
  }
  for (const DocNode* p : path_nodes) {
    if (p->kind != DocNode::Kind::kScalar)
      r.FailAt(p->line, "path", "expected a path such as robots[*].sensor.latency");
    try {
      axis.paths.push_back(DocPath::Parse(p->scalar));
    } catch (const std::invalid_argument& e) {
      r.FailAt(p->line, "path", e.what());
    }
  }
  axis.name = r.String("name", axis.paths.front().text);
  if (axis.name.empty()) r.FailAt(r.KeyLine("name"), "name", "empty name");
  if (kReservedNames.count(axis.name))
    r.FailAt(r.KeyLine("name"), "name", "'" + axis.name + "' names a column of the results; choose another name");

  const DocNode* values = r.Get("values");
  const DocNode* range = r.Get("range");
  if ((values != nullptr) == (range != nullptr))
    r.FailAt(r.line(), values ? "range" : "values", "give exactly one of values: [...] or range: {from, to, steps}");
  if (values) {
    if (values->kind != DocNode::Kind::kList) r.FailAt(values->line, "values", "expected a list of values");
    if (values->items.empty()) r.FailAt(values->line, "values", "empty list of values");
    axis.values = values->items;
  } else {
    Reader rr(*range, r.file(), r.Key("range"));
    axis.from = rr.Number("from", kAxisNumber);
    axis.to = rr.Number("to", kAxisNumber);
    const std::optional<std::int64_t> given_steps =
        rr.Integer("steps", IntRange{std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max()});
    rr.Finish();
    if (given_steps && *given_steps < kSteps.lo)
      r.FailAt(range->line, "range", "empty range (steps: " + std::to_string(*given_steps) + "); give steps >= 1");
    if (given_steps && *given_steps > kSteps.hi)
      r.FailAt(range->line, "range", "too many steps (" + std::to_string(*given_steps) + "); at most " +
                                         std::to_string(kSteps.hi));
    const std::int64_t steps = given_steps.value_or(-1);
    if (axis.from > axis.to)
      r.FailAt(range->line, "range", "empty range (from " + NumberText(axis.from) + " > to " + NumberText(axis.to) + ")");
    if (steps == -1 && !random)
      r.FailAt(range->line, "range", "missing steps (a grid needs steps >= 1; only random sampling draws from [from, to])");
    if (steps == -1) {
      axis.continuous = true;
      axis.values = {DocNode::Scalar(NumberText(axis.from), range->line),
                     DocNode::Scalar(NumberText(axis.to), range->line)};  // checked, never a grid
    } else {
      for (std::int64_t i = 0; i < steps; ++i) {
        const double v = steps == 1 ? axis.from
                         : i == steps - 1
                             ? axis.to
                             : axis.from + (axis.to - axis.from) * static_cast<double>(i) / static_cast<double>(steps - 1);
        axis.values.push_back(DocNode::Scalar(NumberText(v), range->line));
      }
    }
  }
  if (const DocNode* labels = r.Get("labels")) {
    if (axis.continuous) r.FailAt(labels->line, "labels", "a range drawn at random has no labels");
    if (labels->kind != DocNode::Kind::kList || labels->items.size() != axis.values.size())
      r.FailAt(labels->line, "labels",
               "expected a list of " + std::to_string(axis.values.size()) + " labels, one per value");
    for (const DocNode& l : labels->items) {
      if (l.kind != DocNode::Kind::kScalar || l.scalar.empty()) r.FailAt(l.line, "labels", "expected a text label");
      axis.labels.push_back(l.scalar);
    }
  } else {
    for (const DocNode& v : axis.values)
      axis.labels.push_back(v.kind == DocNode::Kind::kScalar ? v.scalar : ToFlowYaml(v));
  }
  if (!axis.continuous) {
    std::set<std::string> seen;
    for (std::size_t j = 0; j < axis.labels.size(); ++j)
      if (!seen.insert(axis.labels[j]).second)
        r.FailAt(axis.values[j].line, "values", "'" + axis.labels[j] + "' appears twice (values and labels must differ)");
  }
  r.Finish();
  return axis;
}

SweepCriteria ReadCriteria(Reader& r) {
  SweepCriteria c;
  c.after = r.Number("after", 0.0, kAfter);
  if (const DocNode* band = r.Get("band")) {
    Reader b(*band, r.file(), r.Key("band"));
    for (const DocEntry& e : band->entries) {
      if (!kErrorNames.count(e.key))
        b.FailAt(e.key_line, e.key, "unknown error name (known: l, psi, l13, l23)");
      c.band[e.key] = b.Number(e.key, kBound);
    }
    if (c.band.empty()) b.FailAt(band->line, "", "name at least one error (l, psi, l13, l23)");
  }
  c.max_error = r.Number("max_error", c.max_error, kBound);
  c.min_separation = r.Number("min_separation", 0.0, kSeparation);
  r.Finish();
  return c;
}

std::string CriteriaText(const SweepCriteria& c) {
  std::string s = "after=" + NumberText(c.after);
  for (const auto& [name, bound] : c.band) s += ";band." + name + "=" + NumberText(bound);
  s += ";max_error=" + (std::isfinite(c.max_error) ? NumberText(c.max_error) : std::string("inf"));
  return s + ";min_separation=" + NumberText(c.min_separation);
}

// A draw in [0, 1) for axis a of random point p.
double Uniform(std::uint64_t seed, std::size_t p, std::size_t a) {
  const std::uint64_t h = SplitMix64(SplitMix64(SplitMix64(~seed) ^ p) ^ a);
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

}  // namespace

std::uint64_t SplitMix64(std::uint64_t x) {
  std::uint64_t z = x + 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::uint64_t RunSeed(std::uint64_t sweep_seed, std::size_t point, int repetition) {
  return SplitMix64(SplitMix64(SplitMix64(sweep_seed) ^ point) ^ static_cast<std::uint64_t>(repetition));
}

SweepRunKey RunKeyOf(const SweepSpec& sweep, std::size_t id) {
  if (id >= sweep.num_runs()) throw std::out_of_range("run id " + std::to_string(id) + " is beyond the sweep");
  SweepRunKey key;
  key.id = id;
  key.point = id / static_cast<std::size_t>(sweep.repetitions);
  key.repetition = static_cast<int>(id % static_cast<std::size_t>(sweep.repetitions));
  key.seed = RunSeed(sweep.seed, key.point, key.repetition);
  return key;
}

SweepSpec LoadSweepFile(const std::string& path, const LoadOptions& options) {
  return ParseSweep(ReadInputFile(path, "sweep file"), path, options);
}

std::string WorkText(const SweepSpec& sweep) {
  double steps = 0.0;
  for (const SweepPoint& point : sweep.points) steps += static_cast<double>(RunSteps(point.world));
  steps *= sweep.repetitions;
  return std::to_string(sweep.points.size()) + " points x " + std::to_string(sweep.repetitions) +
         " repetitions = " + std::to_string(sweep.num_runs()) + " runs, " + FormatNumber(steps) +
         " engine steps in all";
}

SweepSpec ParseSweep(const std::string& yaml_text, const std::string& source_name, const LoadOptions& options) {
  const DocNode root = ParseDocument(yaml_text, source_name);
  if (root.kind == DocNode::Kind::kNull) throw WorldError(source_name + ": the sweep file is empty");
  Reader r(root, source_name, "");
  SweepSpec sweep;
  sweep.source = source_name;
  sweep.name = fs::path(source_name).stem().string();
  sweep.description = r.String("description", "");

  // The base world, relative to the sweep file.
  const std::string base = r.String("base");
  fs::path base_path(base);
  if (base_path.is_relative()) base_path = fs::path(source_name).parent_path() / base_path;
  sweep.base = base_path.lexically_normal().string();
  const int base_line = r.KeyLine("base");
  // Read from the sweep file's folder, the shipped worlds/ or a folder the
  // user allowed only: checked before the file is opened, so that a base
  // elsewhere (a file of the user's, named absolutely or by ../) is never read.
  std::vector<std::string> folders = ReadFoldersOf(source_name, options);
  try {
    folders.push_back(ShippedWorldsDir());
  } catch (const std::exception&) {
    // no shipped data installed
  }
  if (!InsideReadFolders(sweep.base, folders)) {
    std::error_code ec;
    const fs::path real = fs::weakly_canonical(fs::absolute(sweep.base), ec);
    const std::string shown = ec ? sweep.base : real.string();
    r.FailAt(base_line, "base",
             "'" + base + "' is " + shown + ", outside the sweep file's folder " + folders.front() +
                 " and the shipped worlds/: to read it, pass --allow-folder " +
                 (ec ? fs::path(sweep.base) : real).parent_path().string() + " (or add it to " +
                 kAllowFoldersVariable + ")");
  }
  std::string why;
  const std::optional<std::string> base_text = TryReadInputFile(sweep.base, kMaxInputFileBytes, &why);
  if (!base_text) r.FailAt(base_line, "base", "cannot open the world file '" + sweep.base + "' (" + why + ")");
  const DocNode base_doc = ParseDocument(*base_text, sweep.base);

  sweep.seed = r.Unsigned("seed", 1);
  sweep.repetitions = static_cast<int>(r.Integer("repetitions", kRepetitions).value_or(1));
  sweep.sampling = r.String("sampling", "grid");
  if (sweep.sampling != "grid" && sweep.sampling != "random")
    r.FailAt(r.KeyLine("sampling"), "sampling", "unknown sampling '" + sweep.sampling + "' (known: grid, random)");
  const bool random = sweep.sampling == "random";
  const std::int64_t samples = r.Integer("samples", kSamples).value_or(-1);
  if (random && samples == -1) r.FailAt(r.line(), "samples", "random sampling needs samples: N (points to draw)");
  if (!random && samples != -1) r.FailAt(r.KeyLine("samples"), "samples", "only with sampling: random");

  // Fixed overrides, each checked on its own, then together.
  std::vector<DocPath> set_paths;
  std::vector<const DocEntry*> set_entries;
  if (const DocNode* set = r.Get("set")) {
    if (set->kind != DocNode::Kind::kMap) r.FailAt(set->line, "set", "expected a map of path: value");
    for (const DocEntry& e : set->entries) {
      try {
        set_paths.push_back(DocPath::Parse(e.key));
      } catch (const std::invalid_argument& err) {
        r.FailAt(e.key_line, "set." + e.key, err.what());
      }
      set_entries.push_back(&e);
    }
  }
  std::vector<Override> fixed;
  for (std::size_t i = 0; i < set_paths.size(); ++i) {
    fixed.push_back({&set_paths[i], &set_entries[i]->value});
    try {
      BuildWorld(base_doc, {fixed.back()}, sweep.base, nullptr, options);
    } catch (const std::invalid_argument& e) {
      r.FailAt(set_entries[i]->key_line, "set." + set_entries[i]->key, std::string("unknown key: ") + e.what());
    } catch (const WorldError& e) {
      r.FailAt(set_entries[i]->key_line, "set." + set_entries[i]->key, e.what());
    }
  }
  try {
    BuildWorld(base_doc, fixed, sweep.base, nullptr, options);
  } catch (const WorldError& e) {
    r.FailAt(fixed.empty() ? base_line : r.KeyLine("set"), fixed.empty() ? "base" : "set", e.what());
  }
  DocNode fixed_doc = base_doc;
  for (const Override& o : fixed) SetPath(fixed_doc, *o.path, *o.value);

  // Axes: each path must select something.
  const DocNode* axes = r.Get("axes");
  if (axes) {
    if (axes->kind != DocNode::Kind::kList) r.FailAt(axes->line, "axes", "expected a list of axes");
    std::set<std::string> names;
    for (std::size_t a = 0; a < axes->items.size(); ++a) {
      Reader ar(axes->items[a], source_name, "axes[" + std::to_string(a) + "]");
      SweepAxis axis = ReadAxis(ar, random);
      if (!names.insert(axis.name).second)
        ar.FailAt(ar.KeyLine("name"), "name", "two axes are named '" + axis.name + "'");
      for (std::size_t k = 0; k < axis.paths.size(); ++k) {
        DocNode probe_doc = fixed_doc;
        try {
          SetPath(probe_doc, axis.paths[k], axis.values.front());
        } catch (const std::invalid_argument& e) {
          const DocNode& p = *axes->items[a].Find("path");
          ar.FailAt(p.kind == DocNode::Kind::kList ? p.items[k].line : p.line, "path",
                    std::string("unknown axis: ") + e.what());
        }
      }
      sweep.axes.push_back(std::move(axis));
    }
  }
  const int axes_line = r.KeyLine("axes");

  // The size of the sweep, before any point is built.
  std::size_t num_points = 1;
  if (random) {
    num_points = static_cast<std::size_t>(samples);
  } else {
    for (const SweepAxis& axis : sweep.axes) {
      num_points *= axis.values.size();
      if (num_points > kMaxPoints)
        r.FailAt(axes_line, "axes", "the grid has more than " + std::to_string(kMaxPoints) + " points");
    }
  }
  const int size_line = random ? r.KeyLine("samples") : axes_line;
  const std::string size_key = random ? "samples" : "axes";
  const std::size_t num_runs = num_points * static_cast<std::size_t>(sweep.repetitions);
  const std::string runs_text = std::to_string(num_points) + " points x " + std::to_string(sweep.repetitions) +
                                " repetitions = " + std::to_string(num_runs) + " runs";
  if (num_runs > kMaxRuns)
    r.FailAt(size_line, size_key, runs_text + ", more than the limit of " + std::to_string(kMaxRuns));
  if (num_runs > kLargeSweepRuns && !options.allow_large)
    r.FailAt(size_line, size_key, "a large sweep: " + runs_text + ", more than " + std::to_string(kLargeSweepRuns) +
                                      "; pass --allow-large to run it anyway");
  const std::size_t point_bytes = ToFlowYaml(fixed_doc).size();
  if (static_cast<double>(point_bytes) * static_cast<double>(num_points) > static_cast<double>(kMaxExpandedPointBytes))
    r.FailAt(size_line, size_key, std::to_string(num_points) + " points of a " + std::to_string(point_bytes) +
                                      "-byte world would take more than 1 GiB to hold; use fewer points");

  // Each value must make a valid world.
  for (std::size_t a = 0; a < sweep.axes.size(); ++a) {
    const SweepAxis& axis = sweep.axes[a];
    const std::string key = "axes[" + std::to_string(a) + "]";
    Reader ar(axes->items[a], source_name, key);
    for (std::size_t j = 0; j < axis.values.size(); ++j) {
      std::vector<Override> overrides = fixed;
      for (const DocPath& p : axis.paths) overrides.push_back({&p, &axis.values[j]});
      try {
        BuildWorld(base_doc, overrides, sweep.base, nullptr, options);
      } catch (const std::invalid_argument& e) {  // one of the axis's paths undoes another
        ar.FailAt(ar.KeyLine("path"), "path", std::string("unknown axis: ") + e.what());
      } catch (const WorldError& e) {
        const std::string which = axis.continuous ? (j == 0 ? ".range.from" : ".range.to")
                                                  : ".values[" + std::to_string(j) + "]";
        throw WorldError(source_name + ":" + std::to_string(axis.values[j].line) + ": " + key + which + " (" +
                         axis.name + " = " + axis.labels[j] + "): " + e.what());
      }
    }
  }

  int after_line = axes_line;
  if (const DocNode* criteria = r.Get("criteria")) {
    Reader cr(*criteria, source_name, "criteria");
    sweep.criteria = ReadCriteria(cr);
    after_line = cr.KeyLine("after");
  }
  r.Finish();

  // The points.
  std::set<std::string> error_names;
  std::uint64_t fingerprint = Fnv1a(0xCBF29CE484222325ULL, "formation-sweep/1\n");
  fingerprint = Fnv1a(fingerprint, std::to_string(sweep.seed) + "\n" + std::to_string(sweep.repetitions) + "\n" +
                                       sweep.sampling + "\n" + CriteriaText(sweep.criteria) + "\n");
  for (const SweepAxis& axis : sweep.axes) fingerprint = Fnv1a(fingerprint, "axis " + axis.name + "\n");
  sweep.points.reserve(num_points);
  for (std::size_t p = 0; p < num_points; ++p) {
    SweepPoint point;
    std::vector<Override> overrides = fixed;
    std::vector<DocNode> drawn(sweep.axes.size());
    std::size_t rest = p;
    std::vector<std::size_t> choice(sweep.axes.size());
    for (std::size_t a = sweep.axes.size(); a-- > 0;) {  // the last axis varies fastest
      const std::size_t n = sweep.axes[a].values.size();
      if (random) {
        const double u = Uniform(sweep.seed, p, a);
        choice[a] = std::min(n - 1, static_cast<std::size_t>(u * static_cast<double>(n)));
        if (sweep.axes[a].continuous) {
          const SweepAxis& axis = sweep.axes[a];
          drawn[a] = DocNode::Scalar(NumberText(axis.from + u * (axis.to - axis.from)), axis.values.front().line);
        }
      } else {
        choice[a] = rest % n;
        rest /= n;
      }
    }
    for (std::size_t a = 0; a < sweep.axes.size(); ++a) {
      const SweepAxis& axis = sweep.axes[a];
      const DocNode& value = axis.continuous ? drawn[a] : axis.values[choice[a]];
      point.labels.push_back(axis.continuous ? value.scalar : axis.labels[choice[a]]);
      for (const DocPath& path : axis.paths) overrides.push_back({&path, &value});
    }
    try {
      point.world = BuildWorld(base_doc, overrides, sweep.base, &point.canonical, options);
    } catch (const std::exception& e) {
      r.FailAt(axes_line, "axes", PointText(sweep, p, point.labels) + ": " + e.what());
    }
    if (!sweep.criteria.band.empty() && sweep.criteria.after >= point.world.duration)
      throw WorldError(source_name + ":" + std::to_string(after_line) + ": criteria.after: " +
                       NumberText(sweep.criteria.after) + " s is not before the end of " +
                       PointText(sweep, p, point.labels) + " (duration " + NumberText(point.world.duration) + " s)");
    for (const LinkSpec& link : point.world.links) {
      if (link.kind == FormationKind::kLPsi) error_names.insert({"l", "psi"});
      else if (link.kind == FormationKind::kLL) error_names.insert({"l13", "l23"});
    }
    fingerprint = Fnv1a(fingerprint, "point\n" + point.canonical + "\n");
    for (const std::string& label : point.labels) fingerprint = Fnv1a(fingerprint, label + "\n");
    sweep.points.push_back(std::move(point));
  }
  for (const auto& [name, bound] : sweep.criteria.band) {
    if (error_names.count(name)) continue;
    std::string known;
    for (const std::string& n : error_names) known += (known.empty() ? "" : ", ") + n;
    const DocNode* band = root.Find("criteria")->Find("band");
    int line = band->line;
    for (const DocEntry& e : band->entries)
      if (e.key == name) line = e.key_line;
    throw WorldError(source_name + ":" + std::to_string(line) + ": criteria.band." + name +
                     ": no formation link has an error named " + name + " (the links' errors: " +
                     (known.empty() ? std::string("none, the world has no formation") : known) + ")");
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(fingerprint));
  sweep.fingerprint = hex;
  return sweep;
}

}  // namespace formation
