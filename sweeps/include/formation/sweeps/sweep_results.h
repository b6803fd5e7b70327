// A sweep folder's results, always regenerated from its run records:
//   DIR/results.csv  one row per run (sorted by id): the run's identity and
//                    axis values, the verdict and the criteria's figures,
//                    then each link's metrics, then each engine channel's
//                    mean and largest |value| (a physics engine's wheel
//                    slip, applied disturbance); an empty cell has no value
//                    (not settled, passed, ...);
//   DIR/results.schema.json  its columns: name, type, unit, meaning;
//   DIR/summary.md   the pass rate, median settling and final errors per
//                    value of every axis and per law.
// Neither holds wall times or paths, so the same runs give the same bytes
// however they were scheduled (serially, in parallel, in shards, resumed).
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace formation {

struct SweepResultsReport {
  std::size_t total = 0;    // runs in the sweep
  std::size_t present = 0;  // run records found
  std::size_t passed = 0;
  std::vector<std::size_t> missing;  // ids without a record
};

// Rewrites DIR/results.csv, DIR/results.schema.json and DIR/summary.md (atomically) from
// DIR/sweep.json and DIR/runs/*.json. Throws WorldError when DIR is not a
// sweep folder.
SweepResultsReport WriteSweepResults(const std::string& dir);

// Joins the run records of several folders of the same sweep (its shards)
// into OUT_DIR/runs/ and writes OUT_DIR's results. A run found in two
// folders must have the same record (wall time aside); folders of
// different sweeps are refused (WorldError).
SweepResultsReport MergeSweepResults(const std::vector<std::string>& dirs, const std::string& out_dir);

// The texts, from sweep.json's content and the run records sorted by id.
// results.csv and results.schema.json come from one list of columns.
std::string ResultsCsv(const nlohmann::ordered_json& meta, const std::vector<nlohmann::ordered_json>& runs);
std::string ResultsSchema(const nlohmann::ordered_json& meta, const std::vector<nlohmann::ordered_json>& runs);
std::string SummaryMarkdown(const nlohmann::ordered_json& meta, const std::vector<nlohmann::ordered_json>& runs);

}  // namespace formation
