// World documents: read and written back with every node on its line (so
// the world parser's messages keep the base file's lines), edited by paths
// with selectors, aliases expanded so that one copy changes alone.
#include "formation/sweeps/world_document.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "formation/worlds/run_outputs.h"
#include "formation/worlds/simulation.h"
#include "formation/worlds/world_file.h"
#include "sweep_test_util.h"

namespace formation {
namespace {

using testing::Slurp;
using testing::SourceFile;

std::string ParseError(const std::string& text, const std::string& source) {
  try {
    ParseWorld(text, source);
  } catch (const WorldError& e) {
    return e.what();
  }
  return "";
}

// The log of the first `seconds` of a world: equal logs, equal worlds.
std::string ShortLog(WorldSpec world, double seconds) {
  world.duration = seconds;
  Simulation sim(world);
  CsvLogger logger(sim);
  sim.Run({&logger});
  return logger.text();
}

DocNode Value(const std::string& yaml) { return ParseDocument(yaml, "<value>"); }

TEST(WorldDocument, ShippedWorldsReadBackIdenticallyWithTheirLines) {
  for (const char* file : {"worlds/default_kinematic.yaml", "worlds/formations/wedge5.yaml", "worlds/formations/chain4.yaml",
                           "worlds/paper/sim3_leader_obstacle.yaml"}) {
    const std::string path = SourceFile(file);
    const std::string text = Slurp(path);
    const WorldSpec original = ParseWorld(text, path);
    const WorldSpec again = ParseWorld(ToLinePreservingYaml(ParseDocument(text, path)), path);
    ASSERT_EQ(original.robots.size(), again.robots.size()) << file;
    for (std::size_t i = 0; i < original.robots.size(); ++i) EXPECT_EQ(original.robots[i].line, again.robots[i].line);
    ASSERT_EQ(original.links.size(), again.links.size()) << file;
    for (std::size_t i = 0; i < original.links.size(); ++i) EXPECT_EQ(original.links[i].line, again.links[i].line);
    EXPECT_EQ(ShortLog(original, 2.0), ShortLog(again, 2.0)) << file;
  }
}

TEST(WorldDocument, ParserErrorsKeepTheBaseFilesLine) {
  const std::string bad =
      "# a comment\n"
      "duration: 5\n"
      "robots:\n"
      "  - name: a\n"
      "    pose: [0, 0, 0]\n"
      "    sensor:\n"
      "      rate: 30\n"
      "      latency: -1\n";
  const std::string original = ParseError(bad, "bad.yaml");
  ASSERT_NE(original, "");
  EXPECT_EQ(ParseError(ToLinePreservingYaml(ParseDocument(bad, "bad.yaml")), "bad.yaml"), original);
  const std::string colour = "duration: 5\nrobots:\n  - name: a\n    pose: [0, 0, 0]\n    colour: red\n";
  EXPECT_EQ(ParseError(ToLinePreservingYaml(ParseDocument(colour, "c.yaml")), "c.yaml"),
            ParseError(colour, "c.yaml"));
  EXPECT_NE(ParseError(colour, "c.yaml").find("c.yaml:5: robots[0].colour"), std::string::npos);
}

TEST(WorldDocument, ScalarsKeepTheirTextAndNullsStayNull) {
  const DocNode doc = ParseDocument("a: \"quoted \\\"x\\\"\"\nb: 2*pi/3\nc:\nd: 'null'\ne: [1, {f: g}]\n", "t.yaml");
  const DocNode again = ParseDocument(ToLinePreservingYaml(doc), "again");
  EXPECT_EQ(again, doc);
  EXPECT_EQ(again.Find("a")->scalar, "quoted \"x\"");
  EXPECT_EQ(again.Find("c")->kind, DocNode::Kind::kNull);
  EXPECT_EQ(again.Find("d")->kind, DocNode::Kind::kScalar);
  EXPECT_EQ(ToFlowYaml(*again.Find("e")), "[1, {f: g}]");
  EXPECT_EQ(ToFlowYaml(Value("{type: first_order, variant: published}")), "{type: first_order, variant: published}");
}

TEST(WorldDocument, SelectorsPickElements) {
  DocNode doc = ParseDocument("robots:\n  - {name: r1}\n  - {name: r2, sensor: {rate: 30}}\n"
                              "  - {name: r3, sensor: {rate: 30}}\n", "t.yaml");
  EXPECT_EQ(SetPath(doc, DocPath::Parse("robots[*].d"), Value("0.1")), 3);
  EXPECT_EQ(SetPath(doc, DocPath::Parse("robots[name=r2].d"), Value("0.2")), 1);
  EXPECT_EQ(SetPath(doc, DocPath::Parse("robots[2].d"), Value("0.3")), 1);
  EXPECT_EQ(SetPath(doc, DocPath::Parse("robots[sensor].sensor.rate"), Value("50")), 2);
  const auto& robots = doc.Find("robots")->items;
  EXPECT_EQ(robots[0].Find("d")->scalar, "0.1");
  EXPECT_EQ(robots[1].Find("d")->scalar, "0.2");
  EXPECT_EQ(robots[2].Find("d")->scalar, "0.3");
  EXPECT_EQ(robots[0].Find("sensor"), nullptr);
  EXPECT_EQ(robots[2].Find("sensor")->Find("rate")->scalar, "50");
}

TEST(WorldDocument, MissingKeysAreCreatedAndWholeMapsReplaced) {
  DocNode doc = ParseDocument("robots:\n  - name: r2\n    controller: {type: first_order, lambda: 2}\n", "t.yaml");
  SetPath(doc, DocPath::Parse("robots[0].disturbance.v"), Value("0.02"));
  SetPath(doc, DocPath::Parse("robots[0].controller"), Value("{type: desai}"));
  const DocNode& r = doc.Find("robots")->items[0];
  EXPECT_EQ(r.Find("disturbance")->Find("v")->scalar, "0.02");
  EXPECT_EQ(ToFlowYaml(*r.Find("controller")), "{type: desai}");
  // The new value takes the line of what it replaced.
  EXPECT_EQ(r.Find("controller")->line, 3);
  EXPECT_EQ(r.Find("controller")->Find("type")->line, 3);
}

TEST(WorldDocument, AnAliasedMapChangesInOneCopyOnly) {
  const std::string path = SourceFile("worlds/default_kinematic.yaml");  // r3's sensor is *lidar, r2's
  DocNode doc = ParseDocument(Slurp(path), path);
  SetPath(doc, DocPath::Parse("robots[name=r2].sensor.latency"), Value("0.25"));
  const WorldSpec world = ParseWorld(ToLinePreservingYaml(doc), path);
  EXPECT_DOUBLE_EQ(world.robots[1].sensor->latency, 0.25);
  EXPECT_DOUBLE_EQ(world.robots[2].sensor->latency, 0.02);
}

TEST(WorldDocument, PathsThatSelectNothingSayWhy) {
  DocNode doc = ParseDocument("robots:\n  - {name: r1, pose: [0, 0, 0]}\n  - {name: r2}\nduration: 5\n", "t.yaml");
  auto why = [&](const std::string& path) {
    DocNode copy = doc;
    try {
      SetPath(copy, DocPath::Parse(path), Value("1"));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(why("robots[name=r9].d").find("no element of 'robots' has name = r9 (name: r1, r2)"), std::string::npos);
  EXPECT_NE(why("obstacles[*].radius").find("'obstacles' is not in the base world"), std::string::npos);
  EXPECT_NE(why("robots[5].d").find("'robots' has 2 elements"), std::string::npos);
  EXPECT_NE(why("robots[sensor].sensor.rate").find("no element of 'robots' has a key 'sensor'"), std::string::npos);
  EXPECT_NE(why("duration.x").find("'duration' is a value, not a map"), std::string::npos);
  EXPECT_NE(why("robots.d").find("'robots' is a list, not a map"), std::string::npos);
  EXPECT_NE(why("robots[0].pose[*].x").find("'robots[0].pose[0]' is a value"), std::string::npos);
  EXPECT_EQ(why("robots[0].pose"), "");
}

TEST(WorldDocument, BadPathTextIsRejected) {
  for (const char* bad : {"", "robots[", "robots[]", "a..b", "a.", "[0].x", "a]b", "a b"})
    EXPECT_THROW(DocPath::Parse(bad), std::invalid_argument) << bad;
  // An index of more digits than a size holds (found by fuzz_sweep: it escaped as std::out_of_range).
  try {
    DocPath::Parse("formation[" + std::string(200, '4') + "].controller.lambda");
    ADD_FAILURE() << "a 200-digit index was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("is too large"), std::string::npos) << e.what();
  }
  EXPECT_EQ(DocPath::Parse("robots[18446744073709551615].d").segments[0].selectors[0].index, 18446744073709551615u);
  const DocPath p = DocPath::Parse("robots[name = r2][0].sensor.noise.range");
  ASSERT_EQ(p.segments.size(), 4u);
  ASSERT_EQ(p.segments[0].selectors.size(), 2u);
  EXPECT_EQ(p.segments[0].selectors[0].key, "name");
  EXPECT_EQ(p.segments[0].selectors[0].value, "r2");
  EXPECT_EQ(p.segments[0].selectors[1].kind, DocPath::Selector::Kind::kIndex);
  EXPECT_EQ(p.segments[3].key, "range");
}

TEST(WorldDocument, InvalidYamlNamesTheLine) {
  try {
    ParseDocument("a: 1\nb: [1, 2\n", "broken.yaml");
    FAIL();
  } catch (const WorldError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("broken.yaml:", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace formation
