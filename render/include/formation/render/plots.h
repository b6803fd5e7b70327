// The paper-style plots of a run (its figures 6-12: formation errors,
// gamma_bar / adaptive parameters, commands, trajectories; and wheel slip on
// Bullet), drawn by render/plots/plot_run.py with Debian's python3-matplotlib
// from DIR/log.csv (units from log.schema.json beside it, when there is one)
// into DIR/plots/*.png, .pdf and .svg.
#pragma once

#include <string>
#include <vector>

namespace formation::render {

struct PlotOptions {
  std::string python;  // empty: $FORMATION_PYTHON, then /usr/bin/python3, then python3 on PATH
  std::string script;  // empty: DefaultPlotScript()
  std::string title;   // shown above each figure; empty: the folder's name
  std::string log;     // the log to read; empty: DIR/log.csv
  std::vector<std::string> formats = {"png"};  // png, pdf (fonts embedded), svg
  std::string size = "screen";  // screen, one-column (3.5 in wide) or two-column (7.16 in wide)
  // The ground's friction patches, shaded in the wheel-slip figure while a robot is on one.
  struct Patch {
    std::string name;
    double x_min = 0.0, y_min = 0.0, x_max = 0.0, y_max = 0.0, friction = 1.0;
  };
  std::vector<Patch> patches;
  double ground_friction = 1.0;
};

// $FORMATION_PLOT_SCRIPT, else the shipped plots/plot_run.py (ShippedDataDir);
// "" when neither is set or found.
std::string DefaultPlotScript();

// Runs the script on DIR (plots go to DIR/plots/) and returns the files it
// wrote (absolute paths).
// Throws RenderError with the script's message when Python, matplotlib or
// the log is missing or the script fails.
std::vector<std::string> PlotRun(const std::string& run_dir, const PlotOptions& options = {});

// The region-of-attraction figures of `formation reproduce`: the shipped
// plots/regions_plot.py on REGIONS_JSON (formation/sweeps/regions.h) writes
// IMAGES_DIR/regions_<simulation>.png; returns the files written. Throws
// RenderError as PlotRun does.
std::vector<std::string> PlotRegions(const std::string& regions_json, const std::string& images_dir,
                                     const std::string& python = "");

}  // namespace formation::render
