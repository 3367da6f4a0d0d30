// Evaluation: order, cooking once, content hashes, the on-disk cache, variables, expressions.
#include <map>
#include <memory>

#include "graph/graph_test_util.h"
#include "houdini_like_graph/data.h"
#include "houdini_like_graph/registry.h"

namespace fs = std::filesystem;
using namespace scatree;
using nlohmann::json;
using scatree::test::GraphTest;

namespace {

const std::string kTurntable = R"json({
  "format": "scatree-graph/1",
  "frames": [1, 3],
  "nodes": {
    "crown":  {"type": "file_mesh", "params": {"path": "m.obj", "scale": 2}},
    "spin":   {"type": "transform", "inputs": ["crown"],
               "params": {"rotate": [0, 0, {"expr": "90*($F-$FSTART)"}]}},
    "frames": {"type": "rop_geometry", "inputs": ["spin"], "params": {"path": "$HIP/out/spin.$F4.obj"}},
    "still":  {"type": "rop_geometry", "inputs": ["crown"], "params": {"path": "$HIP/out/still.obj"}}
  }
})json";

std::map<std::string, int> cook_counts(const json& report) {
  std::map<std::string, int> counts;
  for (const auto& entry : report["nodes"]) counts[entry["name"]]++;
  return counts;
}

const io::Mesh& mesh_of(const graph::DataPtr& data) {
  EXPECT_TRUE(data);
  return dynamic_cast<const graph::MeshData&>(*data).mesh();
}

}  // namespace

TEST_F(GraphTest, CooksEachNodeOncePerDistinctResultAndInputsFirst) {
  graph::Graph g = parse(kTurntable);
  graph::Evaluator evaluator(g, {});
  const json report = evaluator.run();
  const auto counts = cook_counts(report);
  EXPECT_EQ(counts.at("crown"), 1);   // frame-independent: once for the range
  EXPECT_EQ(counts.at("still"), 1);
  EXPECT_EQ(counts.at("spin"), 3);    // depends on $F
  EXPECT_EQ(counts.at("frames"), 3);
  std::map<std::pair<std::string, int>, std::size_t> position;
  for (std::size_t i = 0; i < report["nodes"].size(); ++i) {
    const auto& entry = report["nodes"][i];
    position[{entry["name"], entry["frame"]}] = i;
    EXPECT_EQ(entry["cache"], "off");
  }
  for (int f = 1; f <= 3; ++f) {
    EXPECT_LT(position.at({"crown", 1}), position.at({"spin", f}));
    EXPECT_LT(position.at({"spin", f}), position.at({"frames", f}));
    EXPECT_TRUE(fs::exists(dir_ / "out" / ("spin.000" + std::to_string(f) + ".obj")));
  }
  EXPECT_TRUE(fs::exists(dir_ / "out" / "still.obj"));
  // Frame 2 turned the (scaled) triangle by 90 degrees about Z: (2,0,0) -> (0,2,0).
  const test::SimpleMesh frame2 = test::read_obj(dir_ / "out" / "spin.0002.obj");
  EXPECT_NEAR(frame2.positions[1][0], 0.0, 1e-6);
  EXPECT_NEAR(frame2.positions[1][1], 2.0, 1e-6);
}

TEST_F(GraphTest, TheDiskCacheHitsOnASecondRunAndMissesAfterAChange) {
  const fs::path cache = dir_ / "cache";
  auto run = [&](const std::vector<std::string>& sets) {
    graph::Graph g = graph::parse_graph_text(kTurntable, "g.json", dir_);
    for (const auto& s : sets) graph::apply_set(g, s);
    graph::check_graph(g);
    graph::Evaluator evaluator(g, test::run_options({}, {}, cache));
    return evaluator.run();
  };
  auto cache_of = [](const json& report, const std::string& name) {
    std::set<std::string> states;
    for (const auto& entry : report["nodes"]) {
      if (entry["name"] == name) states.insert(entry["cache"].get<std::string>());
    }
    return states;
  };
  const json first = run({});
  EXPECT_EQ(cache_of(first, "crown"), std::set<std::string>{"miss"});
  EXPECT_EQ(cache_of(first, "spin"), std::set<std::string>{"miss"});
  EXPECT_EQ(cache_of(first, "frames"), std::set<std::string>{"off"});  // writers always run
  const json second = run({});
  EXPECT_EQ(cache_of(second, "crown"), std::set<std::string>{"hit"});
  EXPECT_EQ(cache_of(second, "spin"), std::set<std::string>{"hit"});
  EXPECT_EQ(cache_of(second, "frames"), std::set<std::string>{"off"});
  const json changed = run({"spin.translate=[0,0,1]"});
  EXPECT_EQ(cache_of(changed, "crown"), std::set<std::string>{"hit"});
  EXPECT_EQ(cache_of(changed, "spin"), std::set<std::string>{"miss"});
  // What a hit returns is what was cooked.
  const test::SimpleMesh moved = test::read_obj(dir_ / "out" / "spin.0001.obj");
  EXPECT_NEAR(moved.positions[0][2], 1.0, 1e-6);
}

TEST_F(GraphTest, EveryParameterChangesTheHash) {
  // For each parameter of each node type used here, a different value gives a different key.
  const std::string base = graph_with(
      "    \"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"m.obj\"}},\n"
      "    \"moved\": {\"type\": \"transform\", \"inputs\": [\"crown\"]},\n"
      "    \"out\": {\"type\": \"rop_geometry\", \"inputs\": [\"moved\"]}");
  auto key = [&](const std::string& set) {
    graph::Graph g = graph::parse_graph_text(base, "g.json", dir_);
    if (!set.empty()) graph::apply_set(g, set);
    graph::check_graph(g);
    graph::Evaluator evaluator(g, {});
    evaluator.plan();
    return std::make_pair(evaluator.hash_of("moved", 1), evaluator.hash_of("out", 1));
  };
  const auto reference = key("");
  EXPECT_EQ(reference, key(""));
  std::set<std::string> keys;
  for (const std::string set : {"crown.scale=3", "crown.rotate=[0,1,0]", "crown.translate=[0,0,1]",
                                "moved.translate=[1,0,0]", "moved.rotate=[0,0,5]", "moved.scale=[1,2,1]",
                                "moved.uniform_scale=0.5", "moved.pivot=[0,1,0]"}) {
    const auto changed = key(set);
    EXPECT_NE(changed.first, reference.first) << set;
    keys.insert(changed.first.hex());
  }
  EXPECT_EQ(keys.size(), 8u);
  EXPECT_NE(key("out.path=\"other.obj\"").second, reference.second);
  // The input file's content is part of the key, not only its name.
  test::write_text(dir_ / "m.obj", "v 0 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_NE(key("").first, reference.first);
}

TEST_F(GraphTest, SetAndVarTakeEffect) {
  graph::Graph g = graph::parse_graph_text(
      "{\"format\": \"scatree-graph/1\", \"vars\": {\"LIFT\": 1},\n"
      " \"nodes\": {\"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"m.obj\"}},\n"
      "  \"moved\": {\"type\": \"transform\", \"inputs\": [\"crown\"], \"params\": {\"translate\": [0, \"$LIFT\", 0]}}}}",
      "g.json", dir_);
  graph::apply_var(g, "LIFT=5");
  graph::apply_set(g, "crown.scale=3");
  graph::check_graph(g);
  graph::Evaluator evaluator(g, test::run_options({}, {"moved"}));
  evaluator.run();
  const io::Mesh& mesh = mesh_of(evaluator.result_of("moved", 1));
  EXPECT_FLOAT_EQ(mesh.positions[1].x, 3.0f);
  EXPECT_FLOAT_EQ(mesh.positions[1].y, 5.0f);
}

TEST_F(GraphTest, FramePaddingAndPlainFrameInPaths) {
  graph::Graph g = parse(graph_with(
      "    \"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"m.obj\"}},\n"
      "    \"a\": {\"type\": \"rop_geometry\", \"inputs\": [\"crown\"], \"params\": {\"path\": \"out/a.$F4.obj\"}},\n"
      "    \"b\": {\"type\": \"rop_geometry\", \"inputs\": [\"crown\"], \"params\": {\"path\": \"out/b_${F}_$F6.ply\"}}"));
  graph::Evaluator evaluator(g, test::run_options({9, 10, 11}, {}));
  evaluator.run();
  for (const char* name : {"a.0009.obj", "a.0010.obj", "a.0011.obj", "b_9_000009.ply", "b_11_000011.ply"}) {
    EXPECT_TRUE(fs::exists(dir_ / "out" / name)) << name;
  }
}

TEST_F(GraphTest, ChReadsAnotherNodesParameterAtTheSameFrame) {
  graph::Graph g = parse(graph_with(
      "    \"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"m.obj\", \"scale\": {\"expr\": \"$F\"}}},\n"
      "    \"moved\": {\"type\": \"transform\", \"inputs\": [\"crown\"],\n"
      "               \"params\": {\"translate\": [{\"expr\": \"ch(\\\"crown/scale\\\") * 10\"}, {\"expr\": \"ch(\\\"pivot.z\\\") + 1\"}, 0],\n"
      "                          \"pivot\": [0, 0, 4]}}"));
  graph::Evaluator evaluator(g, test::run_options({3}, {"moved"}));
  evaluator.run();
  const io::Mesh& mesh = mesh_of(evaluator.result_of("moved", 3));
  // Scaled by 3 at frame 3, then moved by (30, 5, 0).
  EXPECT_FLOAT_EQ(mesh.positions[1].x, 33.0f);
  EXPECT_FLOAT_EQ(mesh.positions[1].y, 5.0f);
}

TEST_F(GraphTest, SwitchCooksOnlyTheChosenInput) {
  // `broken` names a file that does not exist: it must never be read while it is not chosen.
  graph::Graph g = parse(graph_with(
      "    \"good\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"m.obj\"}},\n"
      "    \"broken\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"missing.obj\"}},\n"
      "    \"pick\": {\"type\": \"switch\", \"inputs\": [\"good\", \"broken\"], \"params\": {\"index\": {\"expr\": \"$F - 1\"}}},\n"
      "    \"out\": {\"type\": \"rop_geometry\", \"inputs\": [\"pick\"], \"params\": {\"path\": \"out/$F.obj\"}}"));
  graph::Evaluator frame1(g, test::run_options({1}, {}));
  const auto counts = cook_counts(frame1.run());
  EXPECT_EQ(counts.count("broken"), 0u);
  EXPECT_EQ(counts.at("good"), 1);
  graph::Evaluator frame2(g, test::run_options({2}, {}));
  try {
    frame2.plan();
    FAIL();
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("g.json:5: node 'broken' (file_mesh): parameter 'path': "), std::string::npos)
        << e.what();
  }
}

TEST_F(GraphTest, MergeAndNullKeepEveryFace) {
  graph::Graph g = parse(graph_with(
      "    \"a\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"m.obj\"}},\n"
      "    \"b\": {\"type\": \"transform\", \"inputs\": [\"a\"], \"params\": {\"translate\": [4, 0, 0]}},\n"
      "    \"both\": {\"type\": \"merge\", \"inputs\": [\"a\", \"b\", \"a\"]},\n"
      "    \"end\": {\"type\": \"null\", \"inputs\": [\"both\"]}"));
  graph::Evaluator evaluator(g, test::run_options({}, {"end"}));
  evaluator.run();
  const io::Mesh& mesh = mesh_of(evaluator.result_of("end", 1));
  ASSERT_EQ(mesh.triangles.size(), 3u);
  EXPECT_EQ(mesh.triangles[2], (io::Triangle{6, 7, 8}));
  EXPECT_FLOAT_EQ(mesh.positions[3].x, 4.0f);
}

TEST_F(GraphTest, SameGraphSameBytes) {
  auto run = [&](const std::string& path) {
    graph::Graph g = parse(kTurntable);
    graph::apply_set(g, "frames.path=\"" + path + "\"");
    graph::check_graph(g);
    graph::Evaluator evaluator(g, test::run_options({2}, {}));
    evaluator.run();
  };
  run("one/x.ply");
  run("two/x.ply");
  EXPECT_EQ(test::read_text(dir_ / "one" / "x.ply"), test::read_text(dir_ / "two" / "x.ply"));
}

// Work kept on a result: one slot per kind, so a value is served only under its own key and is
// let go when the next one of its kind replaces it.
TEST(DerivedWork, OneSlotPerKindServesOnlyItsKeyAndLetsTheOldValueGo) {
  const graph::MeshData data{io::Mesh{}};
  auto first = std::make_shared<const int>(1);
  const std::weak_ptr<const int> first_alive = first;
  data.keep_derived("surface", "a", std::move(first));
  data.keep_derived("other", "a", std::make_shared<const int>(3));
  EXPECT_EQ(*std::static_pointer_cast<const int>(data.derived("surface", "a")), 1);
  EXPECT_EQ(data.derived("surface", "b"), nullptr);
  EXPECT_EQ(data.derived("nothing", "a"), nullptr);

  data.keep_derived("surface", "b", std::make_shared<const int>(2));
  EXPECT_TRUE(first_alive.expired());
  EXPECT_EQ(data.derived("surface", "a"), nullptr);
  EXPECT_EQ(*std::static_pointer_cast<const int>(data.derived("surface", "b")), 2);
  EXPECT_EQ(*std::static_pointer_cast<const int>(data.derived("other", "a")), 3);
}
