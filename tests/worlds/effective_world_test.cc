// DIR/world.yaml is the world as it ran: the seed and duration of the run
// written in, paths relative to the world file made absolute, and read
// back it is the same world.
#include "formation/worlds/effective_world.h"

#include <gtest/gtest.h>

#include "formation/worlds/world_file.h"

namespace formation {
namespace {

constexpr const char* kWorld = R"(engine: bullet
duration: 10
seed: 1
package_path: [pkgs, turtlebot3_description=../tb3]
allowed_folders: [../shared_meshes]
robots:
  - name: r1
    urdf: turtlebot3_burger
    pose: [0, 0, 0]
    trajectory: {type: circle, v: 0.1, radius: 2*pi/3}
  - name: r2
    urdf: robots/mine.urdf
    pose: [-0.5, 0, 0]
    d: 0.05
    sensor: &s {rate: 30, noise: {range: 0.005}}
  - name: r3
    urdf: /abs/other.urdf
    pose: [-0.5, -0.5, 0]
    d: 0.05
    sensor: *s
formation:
  - {follower: r2, leader: r1, desired: {l: 0.5, psi: 2*pi/3}, controller: {type: first_order}}
metrics: {settling_fraction: 0.05}
)";

TEST(EffectiveWorld, SeedDurationAndPathsAreWrittenIn) {
  WorldSpec w = ParseWorld(kWorld, "/home/u/worlds/w.yaml", LoadOptions{.allow_folders = {"/home/u"}});
  w.seed = 18446744073709551615ULL;
  w.duration = 2.5;
  const std::string text = EffectiveWorldText(w, "a note\nover two lines");
  EXPECT_EQ(text.rfind("# a note\n# over two lines\n", 0), 0u) << text;
  for (const char* expected : {"\nseed: 18446744073709551615\n", "\nduration: 2.5\n", "urdf: turtlebot3_burger\n",
                               "urdf: /home/u/worlds/robots/mine.urdf\n", "urdf: /abs/other.urdf\n",
                               "/home/u/worlds/pkgs", "turtlebot3_description=/home/u/tb3",
                               "radius: 2*pi/3"})
    EXPECT_NE(text.find(expected), std::string::npos) << expected << "\n" << text;
  // Read back from anywhere, given the folders it was given: the same world.
  const WorldSpec back = ParseWorld(text, "/elsewhere/world.yaml", LoadOptions{.allow_folders = {"/home/u"}});
  EXPECT_EQ(back.seed, w.seed);
  // A file never grants those folders itself; its header says which to give.
  EXPECT_THROW(ParseWorld(text, "/elsewhere/world.yaml"), WorldError);
  EXPECT_EQ(RerunFlags(w), " --allow-folder /home/u/worlds --allow-folder /home/u");
  EXPECT_EQ(back.duration, 2.5);
  EXPECT_EQ(back.robots[1].physical->urdf, "/home/u/worlds/robots/mine.urdf");
  EXPECT_EQ(back.package_path, (std::vector<std::string>{"/home/u/worlds/pkgs", "turtlebot3_description=/home/u/tb3"}));
  EXPECT_EQ(back.allowed_folders, (std::vector<std::string>{"/home/u/shared_meshes"}));
  EXPECT_EQ(back.robots[2].sensor->rate_hz, 30.0);  // the alias, expanded
  EXPECT_EQ(back.robots[2].sensor->noise_sigma.range, 0.005);
  EXPECT_EQ(back.links[0].desired(1), w.links[0].desired(1));
  EXPECT_EQ(back.metrics.settling_fraction, 0.05);
  // And again: the effective world of the effective world is itself (comments aside).
  WorldSpec again = back;
  const std::string twice = EffectiveWorldText(again, "a note\nover two lines");
  EXPECT_EQ(twice, text);
}

TEST(EffectiveWorld, ASpecBuiltInCodeHasNone) {
  WorldSpec w;
  EXPECT_EQ(EffectiveWorldText(w, "x"), "");
}

}  // namespace
}  // namespace formation
