// sca_grow through the binary: reports, roots, skeleton files, warnings and the example error.
#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/math.h"
#include "support/support.h"

namespace fs = std::filesystem;
using namespace scatree;
using nlohmann::json;

namespace {

class GrowthGraph : public test::ScratchTest {
 protected:
  void SetUp() override {
    ScratchTest::SetUp();
    test::write_text(dir_ / "roots.xyz", "-0.5 0 0\n0.5 0 0\n");
    test::write_text(dir_ / "tree.json", R"json({
  "format": "scatree-graph/1",
  "nodes": {
    "crown":  {"type": "sphere", "params": {"center": [0, 1.5, 0], "radius": 0.8, "voxel_size": 0.04}},
    "points": {"type": "scatter", "inputs": ["crown"],
               "params": {"count": 3000, "seed": 2, "influence_radius": 0.35, "kill_distance": 0.05, "leaf_chance": 0.5}},
    "roots":  {"type": "file_points", "params": {"path": "roots.xyz"}},
    "tree":   {"type": "sca_grow", "inputs": {"attractors": "points", "roots": "roots"},
               "params": {"segment_length": 0.04, "leaf_types": 3, "seed": 1}},
    "smooth": {"type": "skeleton_smooth", "inputs": ["tree"]},
    "ply":    {"type": "rop_skeleton", "inputs": ["smooth"], "params": {"path": "out/tree.ply"}}
  }
})json");
  }
};

}  // namespace

TEST_F(GrowthGraph, ReportsTheTreeAndWritesItsSkeleton) {
  const auto result = test::run_scatree({"run", (dir_ / "tree.json").string(), "--report", (dir_ / "r.json").string()});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const json report = json::parse(test::read_text(dir_ / "r.json"));
  json tree;
  for (const auto& entry : report["nodes"]) {
    if (entry["name"] == "tree") tree = entry["output"];
  }
  ASSERT_TRUE(tree.is_object());
  EXPECT_EQ(tree["trees"], 2);
  EXPECT_GT(tree["nodes"].get<int>(), 1000);
  EXPECT_GT(tree["leaves"].get<int>(), 500);
  EXPECT_GT(tree["iterations"].get<int>(), 10);
  std::ifstream in(dir_ / "out" / "tree.ply", std::ios::binary);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "ply");
  bool counted = false;
  while (std::getline(in, line) && line != "end_header") {
    if (line.rfind("element vertex ", 0) == 0) {
      EXPECT_EQ(std::stoi(line.substr(15)), tree["nodes"].get<int>());
      counted = true;
    }
  }
  EXPECT_TRUE(counted);
  // The same graph again, from the cache, with one thread: the same bytes.
  const std::string first = test::read_text(dir_ / "out" / "tree.ply");
  ASSERT_EQ(test::run_scatree({"run", (dir_ / "tree.json").string(), "--threads", "1", "--quiet"}).exit_code, 0);
  EXPECT_EQ(test::read_text(dir_ / "out" / "tree.ply"), first);
}

TEST_F(GrowthGraph, OutOfReachWarnsAndBadValuesAreGraphErrors) {
  const auto far = test::run_scatree({"run", (dir_ / "tree.json").string(), "--set", "tree.trunk=false",
                                      "--set", "crown.center=[0,5,0]", "--report", (dir_ / "r.json").string()});
  ASSERT_EQ(far.exit_code, 0) << far.err;
  EXPECT_NE(far.err.find("warning: node 'tree': no attraction point is within reach of a root"), std::string::npos) << far.err;
  const auto bad = test::run_scatree({"run", (dir_ / "tree.json").string(), "--set", "tree.segment_length=-1"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(bad.err, "error: command line (--set tree.segment_length=-1): node 'tree' (sca_grow): parameter "
                     "'segment_length': expected a number > 0, got -1\n");
  test::write_text(dir_ / "bad.json", R"json({
  "format": "scatree-graph/1",
  "nodes": {
    "crown":  {"type": "sphere"},
    "points": {"type": "scatter", "inputs": ["crown"]},
    "tree":   {"type": "sca_grow", "inputs": {"attractors": "points"},
               "params": {"segment_length": -1}},
    "ply":    {"type": "rop_skeleton", "inputs": ["tree"]}
  }
})json");
  const auto example = test::run_scatree({"run", (dir_ / "bad.json").string()});
  EXPECT_EQ(example.exit_code, 2);
  EXPECT_EQ(example.err, "error: " + (dir_ / "bad.json").string() +
                             ":7: node 'tree' (sca_grow): parameter 'segment_length': expected a number > 0, got -1\n");
}

// root_from drops the root from the attraction points' centroid straight down onto the ground
// mesh: onto the highest surface below it, not one above it; a ground that is nowhere below is an
// error naming the input.
TEST_F(GrowthGraph, RootFromDropsTheRootOntoTheGroundBelowTheCentroid) {
  // A tilted ground y = 0.2 + 0.1 x - 0.05 z, and a roof at y = 5 above everything.
  auto plane = [](double x, double z) { return 0.2 + 0.1 * x - 0.05 * z; };
  std::ostringstream obj;
  for (const double x : {-5.0, 5.0})
    for (const double z : {-5.0, 5.0}) obj << "v " << x << " " << plane(x, z) << " " << z << "\n";
  for (const double x : {-5.0, 5.0})
    for (const double z : {-5.0, 5.0}) obj << "v " << x << " 5 " << z << "\n";
  obj << "f 1 2 4\nf 1 4 3\nf 5 6 8\nf 5 8 7\n";
  test::write_text(dir_ / "ground.obj", obj.str());
  // Attraction points whose centroid is known: a ring around (0.7, 2, -0.4).
  std::ostringstream xyz;
  for (int i = 0; i < 400; ++i) {
    const double a = 2 * kPi * i / 400;
    xyz << 0.7 + 0.6 * std::cos(a) << " " << 2 + 0.3 * std::sin(3 * a) << " " << -0.4 + 0.6 * std::sin(a) << "\n";
  }
  test::write_text(dir_ / "cloud.xyz", xyz.str());
  auto graph = [&](const std::string& ground) {
    test::write_text(dir_ / "g.json", R"json({"format": "scatree-graph/1", "nodes": {
      "ground": {"type": "file_mesh", "params": {"path": ")json" + ground + R"json("}},
      "cloud":  {"type": "file_points", "params": {"path": "cloud.xyz"}},
      "tree":   {"type": "sca_grow", "inputs": {"attractors": "cloud", "root_from": "ground"},
                 "params": {"segment_length": 0.05, "influence_radius": 0.5, "trunk": true}},
      "obj":    {"type": "rop_skeleton", "inputs": ["tree"], "params": {"path": "out/tree.obj"}}}})json");
    return test::run_scatree({"run", (dir_ / "g.json").string(), "--quiet"});
  };
  const auto grown = graph("ground.obj");
  ASSERT_EQ(grown.exit_code, 0) << grown.err;
  std::istringstream in(test::read_text(dir_ / "out" / "tree.obj"));
  std::string line;
  while (std::getline(in, line) && line.rfind("v ", 0) != 0) {
  }
  std::istringstream vertex(line);  // the root is the first vertex
  std::string tag;
  double x = 0, y = 0, z = 0;
  vertex >> tag >> x >> y >> z;
  ASSERT_EQ(tag, "v");
  double cx = 0, cz = 0;
  for (int i = 0; i < 400; ++i) cx += 0.7 + 0.6 * std::cos(2 * kPi * i / 400), cz += -0.4 + 0.6 * std::sin(2 * kPi * i / 400);
  cx /= 400, cz /= 400;
  EXPECT_NEAR(x, cx, 1e-5);
  EXPECT_NEAR(z, cz, 1e-5);
  EXPECT_NEAR(y, plane(cx, cz), 1e-5);  // the ground, not the roof above the points

  test::write_text(dir_ / "far.obj", "v 10 0 10\nv 11 0 10\nv 10 0 11\nf 1 2 3\n");
  fs::remove_all(dir_ / "out");
  const auto missed = graph("far.obj");
  EXPECT_NE(missed.exit_code, 0);
  EXPECT_NE(missed.err.find("root_from: no part of the ground lies below"), std::string::npos) << missed.err;
  EXPECT_NE(missed.err.find("'tree'"), std::string::npos) << missed.err;
  EXPECT_FALSE(fs::exists(dir_ / "out" / "tree.obj"));
}

// Layering and suckers through the binary: the report counts them, only where they are on, and
// suckers that could never start are an error.
TEST_F(GrowthGraph, SuckersAndLayeringAreReportedAndSuckersPastTheLastIterationAreAnError) {
  auto tree_output = [&](const std::vector<std::string>& sets) {
    std::vector<std::string> args = {"run", (dir_ / "tree.json").string(), "--report", (dir_ / "r.json").string(), "--quiet"};
    for (const std::string& set : sets) args.insert(args.end(), {"--set", set});
    const auto result = test::run_scatree(args);
    EXPECT_EQ(result.exit_code, 0) << result.err;
    const json report = json::parse(test::read_text(dir_ / "r.json"));
    for (const auto& entry : report["nodes"]) {
      if (entry["name"] == "tree") return entry["output"];
    }
    return json();
  };
  const json plain = tree_output({});
  EXPECT_FALSE(plain.contains("suckers"));
  EXPECT_FALSE(plain.contains("layered"));
  // Two roots, two suckers each, once.
  const json suckered = tree_output({"tree.sucker_start=5", "tree.sucker_count=2"});
  EXPECT_EQ(suckered["suckers"], 4);
  EXPECT_EQ(suckered["trees"], 2);
  EXPECT_GT(suckered["nodes"].get<int>(), plain["nodes"].get<int>());
  // The crown is far above the ground: nothing comes down to it.
  const json layered = tree_output({"tree.layering=true"});
  EXPECT_EQ(layered["layered"], 0);
  EXPECT_EQ(layered["nodes"], plain["nodes"]);

  const auto late = test::run_scatree({"run", (dir_ / "tree.json").string(), "--set", "tree.sucker_start=2000"});
  EXPECT_EQ(late.exit_code, 2);
  EXPECT_EQ(late.err, "error: command line (--set tree.sucker_start=2000): node 'tree' (sca_grow): parameter "
                      "'sucker_start': iteration 2000 comes after max_iterations (1000), so no sucker would grow\n");
}
