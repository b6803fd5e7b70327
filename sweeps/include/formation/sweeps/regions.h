// Regions of attraction of the paper's simulations: each sweep file of
// worlds/paper/regions/ moves the follower's start over a grid of initial
// errors (axes dl and dpsi: l_d + dl, psi_d + dpsi) under each law (axis
// law) at two steps (axis dt: the world's and a tenth of it), and is run
// with the sweep machinery (sweep_runner.h) into OUT/<name>/. A cell
// converges when its run passes the sweep's criteria (inside the band over
// the last part of the run, not diverged) and, where the link avoids an
// obstacle, has left avoidance by the end. From the runs: per law, the range
// of dl (at dpsi = 0) and of dpsi (at dl = 0) around the formation over which
// every cell converges, at each step, and the map over both; the markdown of
// REPRODUCTION.md's section, and OUT/regions.json for the figures
// (render/plots/regions_plot.py).
#pragma once

#include <string>
#include <vector>

namespace formation {

struct RegionsOptions {
  std::string sweeps_dir = "worlds/paper/regions";  // sim1.yaml, sim2.yaml, sim3.yaml
  std::string out_dir = "out/reproduction/regions";  // a sweep folder per file, and regions.json
  std::string images_link = "docs/reproduction";     // where the report links the figures from
  int jobs = 0;  // runs at once; 0: every core this process may use
  bool progress = true;
};

// One cell's verdict at one step.
enum class RegionVerdict { kConverges, kNotSettled, kDiverges, kStillAvoiding };

struct RegionMap {
  std::string sweep;  // the file's name: sim1, sim2, sim3
  std::string law;    // the law axis's label
  std::vector<std::string> steps, dl, dpsi;  // the axes' labels; steps: the world's, then the finer
  // verdict[step][dpsi index][dl index]
  std::vector<std::vector<std::vector<RegionVerdict>>> verdict;
};

// The axes' labels as numbers and the grid: throws WorldError when a sweep
// file lacks the axes law, dt, dl and dpsi (in that order) or has repetitions.
std::vector<RegionMap> ReadRegionMaps(const std::string& sweep_dir, const std::string& name);

// The contiguous range [lo, hi] of offsets around 0 along one axis of a map
// (the other axis at 0) over which every cell converges at `step`; "" when
// the cell at 0 itself does not converge. Ranges are labels, e.g. "-150 to 600",
// "0 only", "-300 (the grid's edge) to 40".
std::string ConvergedRange(const RegionMap& map, int step, bool along_l);

// Loads every sweep file (each point's world validated) without running
// anything: a bad or missing file is a WorldError naming it, before any run.
void CheckRegionSweeps(const RegionsOptions& options);

// Runs every sweep (afresh: a sweep folder left by an earlier reproduction
// is replaced), writes OUT/regions.json, and returns the report's section
// (markdown lines). Throws what the sweeps throw.
std::vector<std::string> RegionsOfAttraction(const RegionsOptions& options);

// The section from maps already made (no runs): for tests and the report.
std::vector<std::string> RegionsSection(const std::vector<RegionMap>& maps, const RegionsOptions& options);

}  // namespace formation
