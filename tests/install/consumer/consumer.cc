// Uses the installed libraries: one step of the first-order law by hand, then
// a world file run through formation::worlds into an output folder.
//   consumer WORLD OUT_DIR
#include <cmath>
#include <cstdio>
#include <exception>

#include "formation/controllers/first_order_law.h"
#include "formation/worlds/run.h"
#include "formation/worlds/world_file.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: consumer WORLD OUT_DIR\n");
    return 2;
  }
  try {
    const auto law = formation::MakeFirstOrderLaw(formation::FormationKind::kLPsi,
                                                  formation::FirstOrderVariant::kLyapunov, {}, {0.5, 2.0}, 0.05);
    formation::ControlInput input;  // the leader 1 m ahead, fresh
    input.measurement.fresh = true;
    input.measurement.num_targets = 1;
    input.measurement.targets[0].status = formation::SampleStatus::kOk;
    input.measurement.targets[0].range = 1.0;
    formation::ControllerState state = law->InitialState();
    const formation::ControlOutput out = law->Update(input, state);
    if (out.status != formation::ControlStatus::kOk || !std::isfinite(out.command.a)) {
      std::fprintf(stderr, "consumer: the law gave no command\n");
      return 1;
    }

    formation::WorldSpec world = formation::LoadWorldFile(argv[1]);
    formation::RunOptions options;
    options.out_dir = argv[2];
    options.progress = false;
    const formation::RunResult result = formation::RunWorld(world, options);
    std::printf("consumer: %zu summary keys, %.2f s\n", result.summary.size(), result.wall_seconds);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
