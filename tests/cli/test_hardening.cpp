// Regression tests for the hostile cases of the hardening issue, one or more per class: each
// asserts the exit code, that the message names the file and node, and that no input was
// overwritten and no file was left behind (docs/promises.md lists them).
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <thread>

#include <nlohmann/json.hpp>

#include "support/support.h"

namespace fs = std::filesystem;
using namespace scatree;
using nlohmann::json;

namespace {

class Hardening : public test::ScratchTest {
 protected:
  void SetUp() override {
    ScratchTest::SetUp();
    test::write_text(dir_ / "in.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  }
  std::string write_graph(const std::string& name, const std::string& nodes, const std::string& extra = "") {
    const fs::path path = dir_ / name;
    test::write_text(path, "{\n  \"format\": \"scatree-graph/1\",\n" + extra + "  \"nodes\": {\n" + nodes + "\n  }\n}\n");
    return path.string();
  }
  // A graph that reads in.obj and writes `out_path`.
  std::string copy_graph(const std::string& out_path) {
    return write_graph("g.json",
                       "    \"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"in.obj\"}},\n"
                       "    \"out\": {\"type\": \"rop_geometry\", \"inputs\": [\"crown\"], \"params\": {\"path\": " +
                           json(out_path).dump() + "}}");
  }
  // Every file under the scratch folder with its bytes (links as their targets' names).
  std::map<std::string, std::string> snapshot() const {
    std::map<std::string, std::string> files;
    for (const auto& entry : fs::recursive_directory_iterator(dir_)) {
      if (entry.is_symlink()) files[entry.path().string()] = "-> " + fs::read_symlink(entry.path()).string();
      else if (entry.is_regular_file()) files[entry.path().string()] = test::read_text(entry.path());
    }
    return files;
  }
};

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// A chain of `n` transform nodes after a file_mesh, as JSON node lines.
std::string chain(int n) {
  std::string nodes = "    \"n0\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"in.obj\"}}";
  for (int i = 1; i <= n; ++i) {
    nodes += ",\n    \"n" + std::to_string(i) + "\": {\"type\": \"transform\", \"inputs\": [\"n" + std::to_string(i - 1) + "\"]}";
  }
  return nodes;
}

}  // namespace

// --- 2. Inputs are never overwritten, however the path is spelled ------------------------------

TEST_F(Hardening, OutputsThatNameAnInputThroughLinksAreRefused) {
  fs::create_symlink(dir_ / "in.obj", dir_ / "link.obj");
  fs::create_directories(dir_ / "real");
  test::write_text(dir_ / "real" / "mesh.obj", test::read_text(dir_ / "in.obj"));
  fs::create_directory_symlink(dir_ / "real", dir_ / "folder");
  ::link((dir_ / "in.obj").c_str(), (dir_ / "hard.obj").c_str());
  struct Case {
    std::string input, output;
  };
  for (const Case& c : {Case{"in.obj", "link.obj"}, Case{"real/mesh.obj", "folder/mesh.obj"}, Case{"in.obj", "hard.obj"},
                        Case{"in.obj", "folder/../in.obj"}, Case{"in.obj", "./in.obj"}}) {
    const std::string path = write_graph("g.json",
                                         "    \"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"" + c.input + "\"}},\n"
                                         "    \"out\": {\"type\": \"rop_geometry\", \"inputs\": [\"crown\"], \"params\": {\"path\": \"" + c.output + "\"}}");
    const auto before = snapshot();
    const auto result = test::run_scatree({"run", path});
    EXPECT_EQ(result.exit_code, 2) << c.output << ": " << result.err;
    EXPECT_TRUE(contains(result.err, path + ":5: node 'out' (rop_geometry): parameter 'path': would overwrite the input file"))
        << c.output << ": " << result.err;
    EXPECT_EQ(snapshot(), before) << c.output;
  }
}

TEST_F(Hardening, ControlBytesInPathsAreRefused) {
  const std::string path = copy_graph(std::string("in.obj") + '\0' + ".vdb");
  const auto before = snapshot();
  const auto result = test::run_scatree({"run", path});
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_TRUE(contains(result.err, path + ":5: node 'out' (rop_geometry): parameter 'path': ")) << result.err;
  EXPECT_TRUE(contains(result.err, "control character")) << result.err;
  EXPECT_EQ(snapshot(), before);
  const auto tab = test::run_scatree({"run", copy_graph("out/a\tb.obj")});
  EXPECT_EQ(tab.exit_code, 2) << tab.err;
}

TEST_F(Hardening, ReportFarmTemplateAndContactSheetNeverReplaceAnInput) {
  const std::string path = copy_graph("out/x.obj");
  fs::create_symlink(path, dir_ / "graph-link.json");
  const auto before = snapshot();
  for (const std::string& report : {path, (dir_ / "in.obj").string(), (dir_ / "graph-link.json").string()}) {
    const auto result = test::run_scatree({"run", path, "--report", report});
    EXPECT_EQ(result.exit_code, 2) << report << ": " << result.err;
    EXPECT_TRUE(contains(result.err, "--report")) << result.err;
    EXPECT_FALSE(fs::exists(dir_ / "out" / "x.obj"));
  }
  for (const std::string& out : {path, (dir_ / "in.obj").string()}) {
    const auto farm = test::run_scatree({"farm", path, "--out", out});
    EXPECT_EQ(farm.exit_code, 2) << farm.err;
    EXPECT_TRUE(contains(farm.err, "--out")) << farm.err;
  }
  EXPECT_EQ(snapshot(), before);

  // Two images, and a sheet asked to go onto one of them.
  ASSERT_EQ(test::run_scatree({"run", write_graph("p.json",
                                                  "    \"ball\": {\"type\": \"sphere\", \"params\": {\"radius\": 0.5, \"voxel_size\": 0.1}},\n"
                                                  "    \"pts\": {\"type\": \"scatter\", \"inputs\": [\"ball\"], \"params\": {\"count\": 200}},\n"
                                                  "    \"tree\": {\"type\": \"sca_grow\", \"inputs\": [\"pts\"], \"params\": {\"segment_length\": 0.1}},\n"
                                                  "    \"thick\": {\"type\": \"pipe_radii\", \"inputs\": [\"tree\"]},\n"
                                                  "    \"look\": {\"type\": \"rop_preview\", \"inputs\": [\"thick\"], \"params\": {\"path\": \"a$F.png\", \"resolution\": [16, 16]}}",
                                                  "  \"frames\": [1, 2],\n")})
                .exit_code,
            0);
  const auto images = snapshot();
  const auto contact = test::run_scatree({"contact", "--out", (dir_ / "a1.png").string(), (dir_ / "a1.png").string(), (dir_ / "a2.png").string()});
  EXPECT_EQ(contact.exit_code, 2) << contact.err;
  EXPECT_TRUE(contains(contact.err, "a1.png")) << contact.err;
  EXPECT_EQ(snapshot(), images);
}

// --- 3. Nothing is written outside where the user pointed ---------------------------------------

TEST_F(Hardening, AnEmptyVariableInAPathIsAnError) {
  const std::string path = copy_graph("$OUT/x.obj");
  const auto before = snapshot();
  const auto result = test::run_scatree({"run", path, "--var", "OUT="});
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_TRUE(contains(result.err, path + ":5: node 'out' (rop_geometry): parameter 'path': $OUT is empty")) << result.err;
  EXPECT_FALSE(fs::exists("/x.obj"));
  EXPECT_EQ(snapshot(), before);
  // Empty through another variable, too.
  const auto nested = test::run_scatree({"run", path, "--var", "ROOT=", "--var", "OUT=$ROOT/out"});
  EXPECT_EQ(nested.exit_code, 2) << nested.err;
  EXPECT_TRUE(contains(nested.err, "$ROOT is empty")) << nested.err;
  EXPECT_EQ(test::run_scatree({"farm", path, "--out", (dir_ / "job.yaml").string(), "--var", "OUT="}).exit_code, 2);
  EXPECT_EQ(snapshot(), before);
}

// --- 4, 5. Graph size: no recursion, nothing quadratic or exponential ---------------------------

TEST_F(Hardening, LongChainsCheckAndRunWithoutRecursion) {
  const std::string path = write_graph("chain.json", chain(30000) + ",\n    \"out\": {\"type\": \"rop_geometry\", \"inputs\": [\"n30000\"], \"params\": {\"path\": \"out/x.obj\"}}");
  const auto check = test::run_scatree({"check", path});
  EXPECT_EQ(check.exit_code, 0) << check.err;
  EXPECT_TRUE(contains(check.out, "ok (30002 nodes")) << check.out;
  const auto run = test::run_scatree({"run", path, "--quiet"});
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(test::read_text(dir_ / "out" / "x.obj").empty(), false);
}

TEST_F(Hardening, HugeNamesAreRefusedWithoutOverflowingAnything) {
  const std::string name(30000, 'a');
  const std::string path = write_graph("g.json", "    \"" + name + "\": {\"type\": \"sphere\"}");
  const auto result = test::run_scatree({"check", path});
  EXPECT_EQ(result.exit_code, 2) << result.err.substr(0, 300);
  EXPECT_TRUE(contains(result.err, path + ":4: ")) << result.err.substr(0, 300);
  EXPECT_TRUE(contains(result.err, "not a valid node name")) << result.err.substr(0, 300);
  EXPECT_LT(result.err.size(), 1000u);
  const auto var = test::run_scatree({"check", copy_graph("out/x.obj"), "--var", name + "=1"});
  EXPECT_EQ(var.exit_code, 2);
  EXPECT_LT(var.err.size(), 1000u);
}

TEST_F(Hardening, ChannelChainsAndFansResolveOnceAndDeepOnesAreRefused) {
  // A fan: every node reads the next one twice (2^22 paths without memoisation).
  std::string fan;
  for (int i = 0; i < 22; ++i) {
    const std::string next = "s" + std::to_string(i + 1);
    fan += "    \"s" + std::to_string(i) + "\": {\"type\": \"sphere\", \"params\": {\"radius\": {\"expr\": \"ch(\\\"" + next +
           "/radius\\\") / 2 + ch(\\\"" + next + "/radius\\\") / 2\"}}},\n";
  }
  fan += "    \"s22\": {\"type\": \"sphere\", \"params\": {\"radius\": 0.5}}";
  const auto fanned = test::run_scatree({"check", write_graph("fan.json", fan)});
  EXPECT_EQ(fanned.exit_code, 0) << fanned.err;

  // A chain through 5000 nodes is deeper than any graph needs: a clear error, not a crash.
  std::string deep;
  for (int i = 0; i < 5000; ++i) {
    deep += "    \"s" + std::to_string(i) + "\": {\"type\": \"sphere\", \"params\": {\"radius\": {\"expr\": \"ch(\\\"s" +
            std::to_string(i + 1) + "/radius\\\")\"}}},\n";
  }
  deep += "    \"s5000\": {\"type\": \"sphere\", \"params\": {\"radius\": 0.5}}";
  const std::string path = write_graph("deep.json", deep);
  const auto result = test::run_scatree({"check", path});
  EXPECT_EQ(result.exit_code, 2) << result.err.substr(0, 300);
  EXPECT_TRUE(contains(result.err, path + ":")) << result.err.substr(0, 300);
  EXPECT_TRUE(contains(result.err, "nest more than")) << result.err.substr(0, 300);
}

TEST_F(Hardening, DoublingVariablesAreCappedWithAShortMessage) {
  std::string vars = "  \"vars\": {\"V0\": \"ab\"";
  for (int i = 1; i <= 24; ++i) vars += ", \"V" + std::to_string(i) + "\": \"$V" + std::to_string(i - 1) + "$V" + std::to_string(i - 1) + "\"";
  vars += "},\n";
  const std::string path = write_graph("g.json", "    \"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"$V24.obj\"}}", vars);
  const auto result = test::run_scatree({"check", path});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_TRUE(contains(result.err, path + ":")) << result.err.substr(0, 300);
  EXPECT_TRUE(contains(result.err, "node 'crown' (file_mesh): parameter 'path'")) << result.err.substr(0, 300);
  EXPECT_TRUE(contains(result.err, "expands to more than")) << result.err.substr(0, 300);
  EXPECT_LT(result.err.size(), 2000u);
}

// --- 6. Bounded reading -------------------------------------------------------------------------

TEST_F(Hardening, DeepJsonHugeFilesDevicesAndFifosAreRefused) {
  const std::string deep = "{\"format\": \"scatree-graph/1\", \"doc\": " + std::string(100000, '[') + std::string(100000, ']') + "}";
  test::write_text(dir_ / "deep.json", deep);
  const auto nested = test::run_scatree({"check", (dir_ / "deep.json").string()});
  EXPECT_EQ(nested.exit_code, 2);
  EXPECT_TRUE(contains(nested.err, (dir_ / "deep.json").string() + ":1: malformed JSON: nested more than")) << nested.err;

  const auto zero = test::run_scatree({"check", "/dev/zero"});
  EXPECT_EQ(zero.exit_code, 2);
  EXPECT_TRUE(contains(zero.err, "/dev/zero: cannot read the graph file: not a regular file")) << zero.err;

  ASSERT_EQ(::mkfifo((dir_ / "fifo.json").c_str(), 0600), 0);
  const auto fifo = test::run_scatree({"check", (dir_ / "fifo.json").string()});
  EXPECT_EQ(fifo.exit_code, 2);
  EXPECT_TRUE(contains(fifo.err, "not a regular file")) << fifo.err;

  const std::string frames = write_graph("frames.json", "    \"ball\": {\"type\": \"sphere\"}", "  \"frames\": [1, 2000000000],\n");
  const auto many = test::run_scatree({"check", frames});
  EXPECT_EQ(many.exit_code, 2);
  EXPECT_TRUE(contains(many.err, frames + ":3: frames: ")) << many.err;
}

TEST_F(Hardening, CacheEntriesThatAreLinksOrForgedReadAsMisses) {
  const std::string path = copy_graph("out/x.obj");
  const fs::path cache = dir_ / "cache";
  ASSERT_EQ(test::run_scatree({"run", path, "--cache", cache.string(), "--quiet"}).exit_code, 0);
  std::vector<fs::path> entries;
  for (const auto& e : fs::recursive_directory_iterator(cache)) {
    if (e.is_regular_file()) entries.push_back(e.path());
  }
  ASSERT_EQ(entries.size(), 1u);
  const std::string original = test::read_text(entries[0]);
  // A link to an endless device.
  fs::remove(entries[0]);
  fs::create_symlink("/dev/zero", entries[0]);
  auto result = test::run_scatree({"run", path, "--cache", cache.string(), "--report", (dir_ / "r.json").string()});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_TRUE(contains(result.err, "is damaged (")) << result.err;
  EXPECT_EQ(json::parse(test::read_text(dir_ / "r.json"))["nodes"][0]["cache"], "miss");
  // A header that promises more than the file holds, and a payload that promises a huge array.
  fs::remove(entries[0]);
  std::string forged = original;
  forged[16 + 24] = '\x7f';
  test::write_text(entries[0], forged);
  result = test::run_scatree({"run", path, "--cache", cache.string()});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_TRUE(contains(result.err, "is damaged (")) << result.err;
}

// --- 7. Budgets ---------------------------------------------------------------------------------

TEST_F(Hardening, BudgetsHoldForGrowthReshapeMergeAndSpawnedClouds) {
  const std::string cloud =
      "    \"ball\": {\"type\": \"sphere\", \"params\": {\"radius\": 0.5, \"voxel_size\": 0.05}},\n"
      "    \"pts\": {\"type\": \"scatter\", \"inputs\": [\"ball\"], \"params\": {\"count\": 600}},\n";
  // Growth with a tiny segment and a huge max_nodes stops at --max-nodes with an error.
  const std::string grow = write_graph("grow.json", cloud +
      "    \"tree\": {\"type\": \"sca_grow\", \"inputs\": [\"pts\"], \"params\": {\"segment_length\": 1e-6, \"max_nodes\": 1000000000, "
      "\"max_iterations\": 10000000}}");
  auto result = test::run_scatree({"run", grow, "--node", "tree", "--max-nodes", "20000"});
  EXPECT_EQ(result.exit_code, 1) << result.err;
  EXPECT_TRUE(contains(result.err, grow + ":6: node 'tree' (sca_grow): parameter 'max_nodes': the tree reached the node budget of 20000")) << result.err;

  const std::string reshape = write_graph("reshape.json",
      "    \"ball\": {\"type\": \"sphere\", \"params\": {\"radius\": 0.5, \"voxel_size\": 0.05}},\n"
      "    \"fat\": {\"type\": \"vdb_reshape\", \"inputs\": [\"ball\"], \"params\": {\"operation\": \"dilate\", \"distance\": 1000}}");
  result = test::run_scatree({"run", reshape, "--node", "fat", "--max-voxels", "100000000"});
  EXPECT_EQ(result.exit_code, 1) << result.err;
  EXPECT_TRUE(contains(result.err, reshape + ":5: node 'fat' (vdb_reshape): ")) << result.err;
  EXPECT_TRUE(contains(result.err, "--max-voxels")) << result.err;

  const std::string merge = write_graph("merge.json", cloud +
      "    \"more\": {\"type\": \"scatter\", \"inputs\": [\"ball\"], \"params\": {\"count\": 600, \"seed\": 2}},\n"
      "    \"all\": {\"type\": \"merge\", \"inputs\": [\"pts\", \"more\"]}");
  result = test::run_scatree({"run", merge, "--node", "all", "--max-points", "1000"});
  EXPECT_EQ(result.exit_code, 1) << result.err;
  EXPECT_TRUE(contains(result.err, merge + ":7: node 'all' (merge): the merged cloud would hold 1200 points")) << result.err;

  const std::string spawn = write_graph("spawn.json", cloud +
      "    \"tree\": {\"type\": \"sca_grow\", \"inputs\": [\"pts\"], \"params\": {\"self_generate\": true, \"max_clouds\": 40, "
      "\"cloud_points_range\": [400, 400], \"max_iterations\": 2000}}");
  result = test::run_scatree({"run", spawn, "--node", "tree", "--max-points", "1500"});
  EXPECT_EQ(result.exit_code, 1) << result.err;
  EXPECT_TRUE(contains(result.err, spawn + ":6: node 'tree' (sca_grow): self-generated cloud")) << result.err;
  EXPECT_TRUE(contains(result.err, "--max-points")) << result.err;
}

// --- 8. Every long step hears Ctrl-C ------------------------------------------------------------

TEST_F(Hardening, AHugePreviewStopsSoonAfterCtrlC) {
  const std::string path = write_graph("g.json",
      "    \"ball\": {\"type\": \"sphere\", \"params\": {\"radius\": 0.5, \"voxel_size\": 0.05}},\n"
      "    \"pts\": {\"type\": \"scatter\", \"inputs\": [\"ball\"], \"params\": {\"count\": 300}},\n"
      "    \"tree\": {\"type\": \"sca_grow\", \"inputs\": [\"pts\"], \"params\": {\"segment_length\": 0.05}},\n"
      "    \"thick\": {\"type\": \"pipe_radii\", \"inputs\": [\"tree\"]},\n"
      "    \"look\": {\"type\": \"rop_preview\", \"inputs\": [\"thick\"], \"params\": {\"path\": \"out/a.png\", \"resolution\": [16384, 16384], \"ao_samples\": 64}}");
  const int pid = test::spawn_scatree({"run", path}, dir_ / "stdout.txt", dir_ / "stderr.txt");
  // Wait until the preview is rendering, then press Ctrl-C.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!contains(test::read_text(dir_ / "stderr.txt"), "cooked tree") && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto sent = std::chrono::steady_clock::now();
  ::kill(pid, SIGINT);
  EXPECT_EQ(test::wait_for(pid), 130) << test::read_text(dir_ / "stderr.txt");
  // Generous against a loaded machine; without polling the render ran on for minutes.
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count(), 15.0 * test::time_scale());
  EXPECT_FALSE(fs::exists(dir_ / "out" / "a.png"));
  EXPECT_TRUE(test::temporary_files(dir_).empty());
}

// --- 9. Exit code 2 with file:line ---------------------------------------------------------------

TEST_F(Hardening, HugeNumbersFramesAndPaddingAreGraphErrors) {
  const std::string big = write_graph("big.json", "    \"ball\": {\"type\": \"sphere\", \"params\": {\"radius\": 1e400}}");
  auto result = test::run_scatree({"check", big});
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_TRUE(contains(result.err, big + ":4: malformed JSON")) << result.err;

  result = test::run_scatree({"run", copy_graph("out/x.obj"), "--frames", "1-99999999999"});
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_TRUE(contains(result.err, "command line (--frames 1-99999999999)")) << result.err;
  result = test::run_scatree({"run", copy_graph("out/x.obj"), "--frames", "1-500000"});
  EXPECT_EQ(result.exit_code, 2) << result.err;

  const std::string pad = copy_graph("out/x.$F99999999999.obj");
  result = test::run_scatree({"check", pad});
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_TRUE(contains(result.err, pad + ":5: node 'out' (rop_geometry): parameter 'path': $F99999999999")) << result.err;
  EXPECT_FALSE(contains(result.err, "internal error"));
}

// --- 10. A cache that cannot store never fails a cooked run --------------------------------------

TEST_F(Hardening, AnUnwritableCacheWarnsOnceAndTheRunSucceeds) {
  const fs::path cache = dir_ / "cache";
  fs::create_directories(cache);
  // Every shard folder name is taken by a file, so no entry can be stored (this holds for root,
  // whom permissions would not stop).
  const char* hex = "0123456789abcdef";
  for (int a = 0; a < 16; ++a)
    for (int b = 0; b < 16; ++b) test::write_text(cache / std::string{hex[a], hex[b]}, "");
  const std::string path = write_graph("g.json",
      "    \"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"in.obj\"}},\n"
      "    \"moved\": {\"type\": \"transform\", \"inputs\": [\"crown\"]},\n"
      "    \"out\": {\"type\": \"rop_geometry\", \"inputs\": [\"moved\"], \"params\": {\"path\": \"out/x.obj\"}}");
  const auto result = test::run_scatree({"run", path, "--cache", cache.string()});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_TRUE(fs::exists(dir_ / "out" / "x.obj"));
  EXPECT_TRUE(contains(result.err, "cache " + cache.string() + ": cannot store node 'crown' (file_mesh)")) << result.err;
  std::size_t warnings = 0;
  for (std::size_t at = result.err.find("cannot store"); at != std::string::npos; at = result.err.find("cannot store", at + 1)) ++warnings;
  EXPECT_EQ(warnings, 1u) << result.err;
}

// --- 11. Long names work ------------------------------------------------------------------------

TEST_F(Hardening, ALegalLongOutputNameIsWritten) {
  const std::string name = std::string(240, 'n') + ".obj";  // 244 bytes, under the 255 a name may have
  const auto result = test::run_scatree({"run", copy_graph("out/" + name)});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_TRUE(fs::exists(dir_ / "out" / name));
  EXPECT_TRUE(test::temporary_files(dir_).empty());
}

// --- 13. The small ones --------------------------------------------------------------------------

TEST_F(Hardening, SmallMessagesNameWhatTheyAreAbout) {
  // Sheets before anything was rendered: the message names the node.
  const std::string path = write_graph("g.json",
      "    \"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"in.obj\"}},\n"
      "    \"solid\": {\"type\": \"vdb_from_polygons\", \"inputs\": [\"crown\"], \"params\": {\"mode\": \"shell\", \"voxel_size\": 0.05}},\n"
      "    \"bark\": {\"type\": \"convert_vdb\", \"inputs\": [\"solid\"]},\n"
      "    \"frame\": {\"type\": \"rop_povray\", \"inputs\": [\"bark\"], \"params\": {\"path\": \"out/t.$F4.exr\", \"resolution\": [8, 8]}}",
      "  \"frames\": [1, 2],\n");
  auto result = test::run_scatree({"run", path, "--stage", "sheets"});
  EXPECT_EQ(result.exit_code, 1) << result.err;
  EXPECT_TRUE(contains(result.err, path + ":8: node 'frame' (rop_povray): contact sheet")) << result.err;

  // random --out naming a file.
  result = test::run_scatree({"random", "--count", "1", "--out", (dir_ / "in.obj").string()});
  EXPECT_EQ(result.exit_code, 2) << result.err;
  EXPECT_TRUE(contains(result.err, "is a file; expected a folder")) << result.err;
  EXPECT_FALSE(contains(result.err, "internal error"));

  // Budgets of 0 name their range as integers.
  result = test::run_scatree({"run", path, "--max-voxels", "0"});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_TRUE(contains(result.err, "--max-voxels")) << result.err;
  EXPECT_FALSE(contains(result.err, "1797")) << result.err;
}
