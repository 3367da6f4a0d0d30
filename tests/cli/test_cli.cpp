// The command line: exit codes, messages, reports, and that failures and Ctrl-C leave no files.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "support/support.h"

namespace fs = std::filesystem;
using namespace scatree;
using scatree::test::ScratchTest;
using nlohmann::json;

namespace {

class Cli : public ScratchTest {
 protected:
  void SetUp() override {
    ScratchTest::SetUp();
    test::write_text(dir_ / "m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  }
  std::string graph(const std::string& name, const std::string& nodes) {
    const fs::path path = dir_ / name;
    test::write_text(path, "{\n  \"format\": \"scatree-graph/1\",\n  \"nodes\": {\n" + nodes + "\n  }\n}\n");
    return path.string();
  }
  std::string simple_graph() {
    return graph("g.json",
                 "    \"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"m.obj\"}},\n"
                 "    \"out\": {\"type\": \"rop_geometry\", \"inputs\": [\"crown\"], \"params\": {\"path\": \"out/$OS.$F4.obj\"}}");
  }
};

// A mesh big enough that writing it takes a while: a grid of n x n quads.
void write_grid(const fs::path& path, int n) {
  std::string text;
  text.reserve(static_cast<std::size_t>(n + 1) * (n + 1) * 24 + static_cast<std::size_t>(n) * n * 48);
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) text += "v " + std::to_string(i) + " " + std::to_string(j) + " 0\n";
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i + 1;
      text += "f " + std::to_string(a) + " " + std::to_string(a + 1) + " " + std::to_string(a + n + 2) + " " +
              std::to_string(a + n + 1) + "\n";
    }
  }
  test::write_text(path, text);
}

}  // namespace

TEST_F(Cli, SuccessWritesTheOutputsAndTheReport) {
  const auto result = test::run_scatree({"run", simple_graph(), "--report", (dir_ / "report.json").string()});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_TRUE(fs::exists(dir_ / "out" / "out.0001.obj"));
  const json report = json::parse(test::read_text(dir_ / "report.json"));
  EXPECT_EQ(report["graph"], (dir_ / "g.json").string());
  EXPECT_GE(report["seconds"].get<double>(), 0.0);
  ASSERT_EQ(report["nodes"].size(), 2u);
  EXPECT_EQ(report["nodes"][0]["name"], "crown");
  EXPECT_EQ(report["nodes"][0]["type"], "file_mesh");
  EXPECT_EQ(report["nodes"][0]["frame"], 1);
  EXPECT_EQ(report["nodes"][0]["cache"], "off");
  EXPECT_EQ(report["nodes"][0]["output"]["vertices"], 3);
  EXPECT_EQ(report["nodes"][0]["output"]["faces"], 1);
  EXPECT_EQ(report["nodes"][1]["output"]["files"][0], (dir_ / "out" / "out.0001.obj").string());
}

TEST_F(Cli, QuietPrintsNothingOnSuccess) {
  const auto result = test::run_scatree({"run", simple_graph(), "--quiet"});
  ASSERT_EQ(result.exit_code, 0);
  EXPECT_EQ(result.err, "");
  EXPECT_EQ(result.out, "");
}

TEST_F(Cli, GraphAndUsageErrorsExitWith2BeforeCooking) {
  const std::string path = graph("bad.json",
                                 "    \"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"m.obj\"}},\n"
                                 "    \"out\": {\"type\": \"rop_geometry\", \"inputs\": [\"crown\"],\n"
                                 "             \"params\": {\"path\": \"out/x.abc\"}}");
  const auto result = test::run_scatree({"run", path});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_EQ(result.err, "error: " + path +
                            ":6: node 'out' (rop_geometry): parameter 'path': expected a file path ending in .obj, "
                            ".ply, .stl, .off or .usda, got 'out/x.abc'\n");
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  EXPECT_EQ(test::run_scatree({"run", simple_graph(), "--no-such-flag"}).exit_code, 2);
  EXPECT_EQ(test::run_scatree({"run", simple_graph(), "--frames", "9-3"}).exit_code, 2);
  EXPECT_EQ(test::run_scatree({"run", (dir_ / "absent.json").string()}).exit_code, 2);
  EXPECT_EQ(test::run_scatree({"run", simple_graph(), "--set", "out.pth=1"}).exit_code, 2);
  EXPECT_EQ(test::run_scatree({"check", path}).exit_code, 2);
}

TEST_F(Cli, RuntimeErrorsExitWith1AndLeaveNoPartialOutput) {
  test::write_text(dir_ / "broken.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 7\n");
  const std::string path = graph("g.json",
                                 "    \"good\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"m.obj\"}},\n"
                                 "    \"bad\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"broken.obj\"}},\n"
                                 "    \"both\": {\"type\": \"merge\", \"inputs\": [\"good\", \"bad\"]},\n"
                                 "    \"out\": {\"type\": \"rop_geometry\", \"inputs\": [\"both\"], \"params\": {\"path\": \"out/x.ply\"}}");
  const auto result = test::run_scatree({"run", path, "--report", (dir_ / "report.json").string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find(path + ":5: node 'bad' (file_mesh): "), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("broken.obj"), std::string::npos) << result.err;
  EXPECT_FALSE(fs::exists(dir_ / "out" / "x.ply"));
  EXPECT_TRUE(test::temporary_files(dir_).empty());
  const json report = json::parse(test::read_text(dir_ / "report.json"));
  EXPECT_EQ(report["status"], "failed");

  const auto missing = test::run_scatree({"run", graph("m.json",
                                                       "    \"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"nope.obj\"}},\n"
                                                       "    \"out\": {\"type\": \"rop_geometry\", \"inputs\": [\"crown\"]}")});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("nope.obj"), std::string::npos);
}

TEST_F(Cli, InterruptMidCookExitsWith130AndLeavesNoPartialFile) {
  write_grid(dir_ / "big.obj", 700);  // 490k quads, 980k triangles
  const std::string path = graph("g.json",
                                 "    \"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"big.obj\"}},\n"
                                 "    \"out\": {\"type\": \"rop_geometry\", \"inputs\": [\"crown\"], \"params\": {\"path\": \"out/big.obj\"}}");
  const int pid = test::spawn_scatree({"run", path}, dir_ / "stdout.txt", dir_ / "stderr.txt");
  // Wait until the output is being written (its temporary file exists), then press Ctrl-C.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (test::temporary_files(dir_ / "out").empty() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ASSERT_FALSE(test::temporary_files(dir_ / "out").empty()) << "the writer never started";
  ::kill(pid, SIGINT);
  EXPECT_EQ(test::wait_for(pid), 130) << test::read_text(dir_ / "stderr.txt");
  EXPECT_FALSE(fs::exists(dir_ / "out" / "big.obj"));
  EXPECT_TRUE(test::temporary_files(dir_).empty());
  EXPECT_NE(test::read_text(dir_ / "stderr.txt").find("error: interrupted"), std::string::npos);
}

TEST_F(Cli, FrameAloneCooksOnlyThatFrame) {
  const std::string path = graph("g.json",
                                 "    \"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"m.obj\"}},\n"
                                 "    \"out\": {\"type\": \"rop_geometry\", \"inputs\": [\"crown\"], \"params\": {\"path\": \"out/f.$F4.obj\"}}");
  ASSERT_EQ(test::run_scatree({"run", path, "--frame", "17"}).exit_code, 0);
  ASSERT_EQ(test::run_scatree({"run", path, "--frames", "3-4"}).exit_code, 0);
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir_ / "out")) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"f.0003.obj", "f.0004.obj", "f.0017.obj"}));
}

TEST_F(Cli, TwoProcessesSharingACacheBothSucceedAndLaterRunsHit) {
  const std::string path = simple_graph();
  const std::string cache = (dir_ / "cache").string();
  const int a = test::spawn_scatree({"run", path, "--cache", cache, "--set", "out.path=\"a/x.obj\""}, dir_ / "a.out", dir_ / "a.err");
  const int b = test::spawn_scatree({"run", path, "--cache", cache, "--set", "out.path=\"b/x.obj\""}, dir_ / "b.out", dir_ / "b.err");
  EXPECT_EQ(test::wait_for(a), 0) << test::read_text(dir_ / "a.err");
  EXPECT_EQ(test::wait_for(b), 0) << test::read_text(dir_ / "b.err");
  const auto third = test::run_scatree({"run", path, "--cache", cache, "--report", (dir_ / "r.json").string()});
  ASSERT_EQ(third.exit_code, 0) << third.err;
  const json report = json::parse(test::read_text(dir_ / "r.json"));
  EXPECT_EQ(report["nodes"][0]["cache"], "hit");
  EXPECT_EQ(test::read_text(dir_ / "a" / "x.obj"), test::read_text(dir_ / "out" / "out.0001.obj"));
  EXPECT_TRUE(test::temporary_files(dir_).empty());
}

TEST_F(Cli, NodesCatalogueAsJsonTextAndMarkdown) {
  const auto result = test::run_scatree({"nodes", "--json"});
  ASSERT_EQ(result.exit_code, 0);
  const json catalogue = json::parse(result.out);
  std::set<std::string> names;
  for (const auto& node : catalogue) names.insert(node["name"].get<std::string>());
  for (const char* type : {"file_mesh", "transform", "merge", "switch", "null", "rop_geometry"}) {
    EXPECT_TRUE(names.count(type)) << type;
  }
  const auto one = test::run_scatree({"nodes", "transform"});
  ASSERT_EQ(one.exit_code, 0);
  EXPECT_NE(one.out.find("uniform_scale (float) = 1  (0, 1000000]"), std::string::npos) << one.out;
  EXPECT_EQ(test::run_scatree({"nodes", "transfrom"}).exit_code, 2);
}

TEST_F(Cli, DotDrawsEveryEdgeAndCheckValidates) {
  const std::string path = simple_graph();
  const auto dot = test::run_scatree({"dot", path});
  ASSERT_EQ(dot.exit_code, 0);
  EXPECT_NE(dot.out.find("\"crown\" -> \"out\";"), std::string::npos) << dot.out;
  EXPECT_EQ(dot.out.rfind("digraph", 0), 0u);
  const auto check = test::run_scatree({"check", path});
  EXPECT_EQ(check.exit_code, 0);
  EXPECT_NE(check.out.find("ok (2 nodes, frames 1-1)"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(Cli, DefaultSceneRunsAtFullSizeWithSmallFrames) {
  // The demo's scene as it is (full-size growth and mesh), with two small frames.
  const fs::path out = dir_ / "demo";
  const auto result = test::run_scatree({"run", std::string(SCATREE_SOURCE_DIR) + "/scenes/default.json", "--var", "OUT=" + out.string(),
                                         "--frames", "1-2", "--set", "turntable.resolution=[64,36]", "--set",
                                         "preview.resolution=[64,36]", "--report", (dir_ / "report.json").string(), "--quiet"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  for (const char* file : {"turntable.0001.exr", "turntable.0002.exr", "turntable.contact.png", "preview.0001.png", "preview.0002.png",
                           "tree.obj", "tree_skeleton.ply", "crown.vdb", "attractors.ply"}) {
    EXPECT_GT(fs::file_size(out / file), 0u) << file;
  }
  std::ifstream in(dir_ / "report.json");
  const nlohmann::json report = nlohmann::json::parse(in);
  for (const auto& entry : report["nodes"]) {
    if (entry["name"] == "tree") {
      // The grown tree reaches its crown: most attraction points die.
      EXPECT_GT(entry["output"]["killed"].get<double>(), 0.8 * entry["output"]["points"].get<double>());
      EXPECT_GT(entry["output"]["nodes"].get<int>(), 5000);
    }
    if (entry["name"] == "mesh") EXPECT_GT(entry["output"]["faces"].get<int>(), 100000);
  }
}

// A --var the graph never uses is a warning that names the near miss; one it uses is silent.
TEST_F(Cli, UnusedVarIsAWarningWithDidYouMean) {
  test::write_text(dir_ / "v.json",
                   "{\"format\": \"scatree-graph/1\", \"vars\": {\"SEED\": 1},\n"
                   " \"nodes\": {\"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"m.obj\", \"scale\": \"1+0*$SEED\"}},\n"
                   "  \"out\": {\"type\": \"rop_geometry\", \"inputs\": [\"crown\"], \"params\": {\"path\": \"$OUT/a.obj\"}}}}\n");
  const std::string path = (dir_ / "v.json").string();
  const auto typo = test::run_scatree({"run", path, "--var", "SEEED=3", "--var", "OUT=" + (dir_ / "o").string()});
  EXPECT_EQ(typo.exit_code, 0) << typo.err;
  EXPECT_NE(typo.err.find("--var SEEED=3"), std::string::npos) << typo.err;
  EXPECT_NE(typo.err.find("never uses $SEEED (did you mean 'SEED'?)"), std::string::npos) << typo.err;
  EXPECT_EQ(typo.err.find("$OUT"), std::string::npos) << typo.err;  // $OUT is used by a path
  const auto used = test::run_scatree({"run", path, "--var", "SEED=3", "--var", "OUT=" + (dir_ / "o").string()});
  EXPECT_EQ(used.exit_code, 0) << used.err;
  EXPECT_EQ(used.err.find("never uses"), std::string::npos) << used.err;
}

// --frame outside the graph's frames is an error that names them; --frames goes there on purpose.
TEST_F(Cli, FrameOutsideTheGraphsRangeIsAnErrorUnlessFramesSaysSo) {
  test::write_text(dir_ / "f.json",
                   "{\"format\": \"scatree-graph/1\", \"frames\": [1, 4],\n"
                   " \"nodes\": {\"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"m.obj\"}},\n"
                   "  \"out\": {\"type\": \"rop_geometry\", \"inputs\": [\"crown\"], \"params\": {\"path\": \"out/f.$F4.obj\"}}}}\n");
  const std::string path = (dir_ / "f.json").string();
  const auto outside = test::run_scatree({"run", path, "--frame", "9"});
  EXPECT_NE(outside.exit_code, 0);
  EXPECT_NE(outside.err.find("--frame 9"), std::string::npos) << outside.err;
  EXPECT_NE(outside.err.find("has frames 1-4"), std::string::npos) << outside.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  ASSERT_EQ(test::run_scatree({"run", path, "--frame", "4"}).exit_code, 0);
  ASSERT_EQ(test::run_scatree({"run", path, "--frames", "9-9"}).exit_code, 0);
  EXPECT_TRUE(fs::exists(dir_ / "out" / "f.0004.obj"));
  EXPECT_TRUE(fs::exists(dir_ / "out" / "f.0009.obj"));
}
