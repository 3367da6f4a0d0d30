// Cache keys hold everything that changes a node's result, and nothing else (docs/promises.md).
// Every node type of the registry is planned in one graph; each parameter is changed in turn and
// must change the key, while renaming, reformatting, moving input files, other frames and
// budgets must not, unless the node type declares that it reads them. Cooking the graph under
// other names and at another frame checks those declarations against real output bytes.
#include <cctype>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "graph_test_util.h"
#include "houdini_like_graph/registry.h"

namespace fs = std::filesystem;
using namespace scatree;
using nlohmann::json;

namespace {

// One node of every type, small enough to cook in a second. `$X` is a suffix on every name.
std::string every_node_graph(const std::string& x, int frames = 2) {
  std::string text = R"({
  "format": "scatree-graph/1",
  "frames": [1, FRAMES],
  "nodes": {
    "ball$X": {"type": "sphere", "params": {"radius": 0.5, "voxel_size": 0.05}},
    "crate$X": {"type": "box", "params": {"size": [0.6, 0.6, 0.6], "voxel_size": 0.05}},
    "hat$X": {"type": "cone", "params": {"radius": 0.4, "height": 0.6, "voxel_size": 0.05}},
    "ring$X": {"type": "torus", "params": {"major_radius": 0.5, "minor_radius": 0.15, "voxel_size": 0.05}},
    "both$X": {"type": "vdb_combine", "inputs": ["ball$X", "crate$X"]},
    "fat$X": {"type": "vdb_reshape", "inputs": ["ball$X"], "params": {"distance": 0.05}},
    "soft$X": {"type": "vdb_smooth_sdf", "inputs": ["crate$X"]},
    "moved$X": {"type": "transform", "inputs": ["ball$X"], "params": {"translate": [0, 1, 0]}},
    "pts$X": {"type": "scatter", "inputs": ["moved$X"], "params": {"count": 300, "leaf_chance": 0.5}},
    "more$X": {"type": "file_points", "params": {"path": "p.xyz"}},
    "all$X": {"type": "merge", "inputs": ["pts$X", "more$X"]},
    "tree$X": {"type": "sca_grow", "inputs": {"attractors": "all$X"}, "params": {"segment_length": 0.08}},
    "calm$X": {"type": "skeleton_smooth", "inputs": ["tree$X"]},
    "trim$X": {"type": "skeleton_prune", "inputs": ["calm$X"], "params": {"min_length": 0.05}},
    "thick$X": {"type": "pipe_radii", "inputs": ["trim$X"], "params": {"tip_radius": 0.02}},
    "young$X": {"type": "skeleton_grow", "inputs": ["thick$X"], "params": {"time": 3}},
    "breeze$X": {"type": "skeleton_wind", "inputs": ["thick$X"]},
    "pass$X": {"type": "null", "inputs": ["thick$X"]},
    "pick$X": {"type": "switch", "inputs": ["thick$X", "pass$X"]},
    "tubes$X": {"type": "vdb_from_skeleton", "inputs": ["pick$X"], "params": {"voxel_size": 0.02}},
    "bark$X": {"type": "convert_vdb", "inputs": ["tubes$X"]},
    "bent$X": {"type": "mesh_deform", "inputs": {"mesh": "bark$X", "rest": "pick$X", "posed": "breeze$X"}},
    "leafy$X": {"type": "leaves", "inputs": ["thick$X"]},
    "crown$X": {"type": "file_mesh", "params": {"path": "m.obj"}},
    "solid$X": {"type": "vdb_from_polygons", "inputs": ["crown$X"], "params": {"voxel_size": 0.05}},
    "obj$X": {"type": "rop_geometry", "inputs": ["bark$X"], "params": {"path": "$OUT/$OS.$F4.obj"}},
    "vdb$X": {"type": "rop_vdb", "inputs": ["solid$X"], "params": {"path": "$OUT/$OS.$F4.vdb"}},
    "ply$X": {"type": "rop_skeleton", "inputs": ["thick$X"], "params": {"path": "$OUT/$OS.$F4.ply"}},
    "look$X": {"type": "rop_preview", "inputs": ["thick$X"], "params": {"resolution": [32, 32]}},
    "frame$X": {"type": "rop_povray", "inputs": ["bark$X"], "params": {"resolution": [32, 18]}},
    "usd$X": {"type": "rop_usd", "inputs": {"mesh": "bark$X", "leaves": "leafy$X", "skeleton": "thick$X"},
              "params": {"path": "$OUT/$OS.$F4.usda"}},
    "twig$X": {"type": "file_skeleton", "params": {"path": "s.obj"}},
    "twig_ply$X": {"type": "rop_skeleton", "inputs": ["twig$X"], "params": {"path": "$OUT/$OS.$F4.ply"}}
  }
}
)";
  auto replace_all = [&](const std::string& from, const std::string& to) {
    for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
      text.replace(at, from.size(), to);
    }
  };
  replace_all("$X", x);
  replace_all("FRAMES", std::to_string(frames));
  return text;
}

// OpenVDB streams give every grid a random UUID (scatree's .vdb writer replaces it with a content
// hash); blank them, so that saved level sets compare by content.
std::string without_uuids(std::string bytes) {
  auto hex = [](char c) { return std::isxdigit(static_cast<unsigned char>(c)) != 0; };
  for (std::size_t i = 0; i + 36 <= bytes.size(); ++i) {
    bool uuid = true;
    for (std::size_t k = 0; k < 36 && uuid; ++k) {
      uuid = (k == 8 || k == 13 || k == 18 || k == 23) ? bytes[i + k] == '-' : hex(bytes[i + k]);
    }
    if (uuid) std::fill(bytes.begin() + static_cast<std::ptrdiff_t>(i), bytes.begin() + static_cast<std::ptrdiff_t>(i + 36), '0');
  }
  return bytes;
}

const char* kTetrahedron = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

class CacheKeys : public test::GraphTest {
 protected:
  void SetUp() override {
    GraphTest::SetUp();
    test::write_text(dir_ / "m.obj", kTetrahedron);
    test::write_text(dir_ / "p.xyz", "0 1.2 0\n0.1 1.3 0\n-0.1 1.1 0.1\n");
    test::write_text(dir_ / "s.obj", "v 0 0 0 0.05\nv 0 0.5 0 0.03\nv 0.2 0.9 0 0.02\nl 1 2 3\n");
  }

  // Keys of every node at `frame`, for the graph `text` with `sets` applied.
  std::map<std::string, Hash128> keys(const std::string& text, const std::vector<std::string>& sets = {},
                                      int frame = 1, graph::Limits limits = {}) {
    graph::Graph g = graph::parse_graph_text(text, "g.json", dir_);
    for (const std::string& set : sets) graph::apply_set(g, set);
    graph::check_graph(g);
    graph::RunOptions options = every_node();
    options.frames = {frame};
    options.limits = limits;
    graph::Evaluator evaluator(g, options);
    evaluator.plan();
    std::map<std::string, Hash128> out;
    for (const graph::GraphNode& node : g.nodes) out[node.name] = evaluator.hash_of(node.name, frame);
    return out;
  }

  // The bytes each non-output node cooks to at `frame`.
  std::map<std::string, std::string> cooked(const std::string& text, const std::string& suffix, int frame) {
    graph::Graph g = graph::parse_graph_text(text, "g.json", dir_);
    graph::check_graph(g);
    std::vector<std::string> names;
    for (const graph::GraphNode& node : g.nodes) {
      if (!node.spec->is_output()) names.push_back(node.name);
    }
    graph::Evaluator evaluator(g, test::run_options({frame}, names));
    evaluator.run();
    std::map<std::string, std::string> out;
    for (const std::string& name : names) {
      const graph::DataPtr data = evaluator.result_of(name, frame);
      EXPECT_TRUE(data) << name;
      if (!data) continue;
      std::ostringstream bytes;
      data->save(bytes);
      out[name.substr(0, name.size() - suffix.size())] = without_uuids(bytes.str());
    }
    return out;
  }
};

// Values to try in place of a parameter's default, each within its declared range.
std::vector<json> alternatives(const graph::ParamSpec& spec) {
  using graph::ParamType;
  auto in_range = [&](double v) {
    if (spec.min && (spec.min_exclusive ? !(v > *spec.min) : !(v >= *spec.min))) return false;
    if (spec.max && (spec.max_exclusive ? !(v < *spec.max) : !(v <= *spec.max))) return false;
    return true;
  };
  auto scalars = [&](double d) {
    std::vector<double> out;
    const bool integral = spec.type == ParamType::kInt || spec.type == ParamType::kInt2;
    for (double v : {d + 1, d * 2, d / 2, d - 1, d + 0.25, d * 0.9, d + 10}) {
      if (integral) v = std::round(v);
      if (v != d && in_range(v)) out.push_back(v);
    }
    if (spec.min && spec.max) out.push_back((integral ? std::round((*spec.min * 2 + *spec.max) / 3) : (*spec.min * 2 + *spec.max) / 3));
    return out;
  };
  std::vector<json> out;
  const json& d = spec.default_value;
  switch (spec.type) {
    case ParamType::kBool: out.push_back(!d.get<bool>()); break;
    case ParamType::kEnum:
      for (const std::string& choice : spec.choices) {
        if (choice != d.get<std::string>()) out.push_back(choice);
      }
      break;
    case ParamType::kInt:
    case ParamType::kFloat:
      for (double v : scalars(d.get<double>())) out.push_back(v);
      break;
    case ParamType::kInt2:
    case ParamType::kFloat2:
    case ParamType::kFloat3:
      for (std::size_t c = 0; c < d.size(); ++c) {
        for (double v : scalars(d[c].get<double>())) {
          json changed = d;
          changed[c] = v;
          out.push_back(changed);
          json all = d;
          for (auto& component : all) component = v;
          out.push_back(all);
        }
      }
      break;
    case ParamType::kString: {
      const std::string text = d.get<std::string>();
      const std::string first = text.substr(0, text.find(','));
      if (first != text) out.push_back(first);
      out.push_back(text.empty() ? std::string("surface") : text + "," + text);
      if (!text.empty()) out.push_back(text + "x");  // for a name (rop_usd's root), where a list is refused
      break;
    }
    case ParamType::kInputFile:
    case ParamType::kOutputFile:
      break;  // files are tested apart
  }
  return out;
}

}  // namespace

TEST_F(CacheKeys, TheGraphHoldsEveryNodeType) {
  std::set<std::string> types;
  graph::Graph g = parse(every_node_graph(""));
  for (const auto& node : g.nodes) types.insert(node.type);
  for (const std::string& type : graph::Registry::instance().names()) EXPECT_TRUE(types.count(type)) << type;
}

TEST_F(CacheKeys, EveryParameterChangesItsNodesKeyAndWhatFollows) {
  const std::string text = every_node_graph("");
  const auto base = keys(text);
  graph::Graph g = parse(text);
  for (const graph::GraphNode& node : g.nodes) {
    for (const graph::ParamSpec& spec : node.spec->params) {
      if (spec.type == graph::ParamType::kInputFile || spec.type == graph::ParamType::kOutputFile) continue;
      const json current = node.params.contains(spec.name) ? node.params[spec.name] : spec.default_value;
      int planned = 0;
      for (const json& value : alternatives(spec)) {
        if (value == current) continue;
        std::map<std::string, Hash128> changed;
        try {
          changed = keys(text, {node.name + "." + spec.name + "=" + value.dump()});
        } catch (const Error&) {
          continue;  // a combination the node refuses (e.g. a range with min above max)
        }
        ++planned;
        EXPECT_NE(changed.at(node.name), base.at(node.name)) << node.type << "." << spec.name << " = " << value.dump();
        for (const graph::GraphNode& other : g.nodes) {
          const bool downstream = std::any_of(other.inputs.begin(), other.inputs.end(),
                                              [&](const graph::Connection& c) { return c.upstream == node.name; });
          if (downstream && other.type != "switch") {
            EXPECT_NE(changed.at(other.name), base.at(other.name)) << other.name << " after " << node.name << "." << spec.name;
          }
        }
        if (planned == 2) break;
      }
      EXPECT_GT(planned, 0) << node.type << "." << spec.name << ": no alternative value planned";
    }
  }
}

TEST_F(CacheKeys, InputFilesCountByContentNotByPath) {
  const std::string text = every_node_graph("");
  const auto base = keys(text);
  fs::create_directories(dir_ / "elsewhere");
  fs::copy_file(dir_ / "m.obj", dir_ / "elsewhere" / "same.obj");
  const auto moved = keys(text, {"crown.path=\"elsewhere/same.obj\""});
  EXPECT_EQ(moved.at("crown"), base.at("crown"));
  EXPECT_EQ(moved.at("solid"), base.at("solid"));

  test::write_text(dir_ / "other.obj", std::string(kTetrahedron) + "v 0 0 2\n");
  const auto edited = keys(text, {"crown.path=\"other.obj\""});
  EXPECT_NE(edited.at("crown"), base.at("crown"));
  EXPECT_NE(edited.at("solid"), base.at("solid"));

  test::write_text(dir_ / "p2.xyz", "0 1.2 0\n0.1 1.3 0\n-0.1 1.1 0.2\n");
  EXPECT_NE(keys(text, {"more.path=\"p2.xyz\""}).at("more"), base.at("more"));
  EXPECT_NE(keys(text, {"obj.path=\"$OUT/other.obj\""}).at("obj"), base.at("obj"));
}

TEST_F(CacheKeys, NamesChangeOnlyTheKeysOfNodesThatSeedFromThem) {
  const auto base = keys(every_node_graph(""));
  const auto renamed = keys(every_node_graph("_renamed"));
  const auto& registry = graph::Registry::instance();
  for (const auto& [name, key] : base) {
    const graph::NodeSpec& spec = *registry.find(parse(every_node_graph("")).find(name)->type);
    const Hash128& other = renamed.at(name + "_renamed");
    // A key changes with the name when the node, or anything upstream of it, seeds from its name.
    if (spec.context_uses & graph::kUsesName) {
      EXPECT_NE(other, key) << name;
    }
    for (const std::string stable : {"ball", "crate", "hat", "ring", "both", "fat", "soft", "moved", "more", "crown", "solid"}) {
      if (name == stable) {
        EXPECT_EQ(other, key) << name;
      }
    }
  }
  EXPECT_NE(renamed.at("tree_renamed"), base.at("tree"));
  EXPECT_NE(renamed.at("pts_renamed"), base.at("pts"));
}

TEST_F(CacheKeys, FormattingDefaultsExpressionsFramesAndBudgetsLeaveKeysAlone) {
  const std::string text = every_node_graph("");
  const auto base = keys(text);
  // The same graph on other lines, with the keys in another order.
  std::string moved = text;
  moved.replace(moved.find("\"nodes\": {"), 10, "\"nodes\": {\n\n\n");
  EXPECT_EQ(keys(moved), base);
  // A default written out, and a value given by an expression or a variable.
  auto same = keys(text, {"ball.half_width=3", "tree.segment_length={\"expr\": \"0.04*2\"}", "pts.count=\"150+150\""});
  EXPECT_EQ(same, base);
  graph::Graph g = graph::parse_graph_text(text, "g.json", dir_);
  graph::apply_var(g, "R=0.5");
  graph::apply_set(g, "ball.radius=\"$R\"");
  graph::check_graph(g);
  graph::Evaluator evaluator(g, every_node());
  evaluator.plan();
  EXPECT_EQ(evaluator.hash_of("ball", 1), base.at("ball"));
  // Another frame: only the output nodes that read the frame change.
  const auto frame2 = keys(text, {}, 2);
  for (const auto& [name, key] : base) {
    const bool reads_frame = name == "look" || name == "frame" || name == "obj" || name == "vdb" || name == "ply" ||
                             name == "usd" || name == "twig_ply" || name == "breeze" || name == "bent";
    if (reads_frame) {
      EXPECT_NE(frame2.at(name), key) << name;
    } else {
      EXPECT_EQ(frame2.at(name), key) << name;
    }
  }
  // Budgets refuse work; they never change a result, so they stay out of keys.
  graph::Limits tight;
  tight.max_voxels = 123456789;
  tight.max_points = 99999;
  tight.max_nodes = 77777;
  EXPECT_EQ(keys(text, {}, 1, tight), base);
  // Another node's parameter leaves unrelated keys alone.
  const auto other = keys(text, {"ring.minor_radius=0.2"});
  for (const auto& [name, key] : base) {
    if (name != "ring") {
      EXPECT_EQ(other.at(name), key) << name;
    }
  }
}

TEST_F(CacheKeys, DeclaredContextMatchesWhatChangesTheCookedBytes) {
  // Cooked under other names and at another frame: bytes may differ only where the node type
  // declares that it reads its name, and with the frame only where it declares that it reads the
  // frame (skeleton_wind; no parameter here reads $F).
  const auto a = cooked(every_node_graph(""), "", 1);
  const auto b = cooked(every_node_graph("_b"), "_b", 1);
  const auto a2 = cooked(every_node_graph(""), "", 2);
  const auto& registry = graph::Registry::instance();
  graph::Graph g = parse(every_node_graph(""));
  ASSERT_EQ(a.size(), b.size());
  bool some_name_matters = false;
  for (const auto& [name, bytes] : a) {
    const graph::GraphNode& node = *g.find(name);
    // Whether the node or anything upstream declares kUsesName, or kUsesFrame.
    bool seeded = false, framed = false;
    std::vector<const graph::GraphNode*> stack = {&node};
    while (!stack.empty()) {
      const graph::GraphNode* n = stack.back();
      stack.pop_back();
      if (registry.find(n->type)->context_uses & graph::kUsesName) seeded = true;
      if (registry.find(n->type)->context_uses & graph::kUsesFrame) framed = true;
      for (const auto& c : n->inputs) stack.push_back(g.find(c.upstream));
    }
    if (bytes != b.at(name)) {
      EXPECT_TRUE(seeded) << name << " (" << node.type << ") changes with its name, but no node declares kUsesName";
      some_name_matters = true;
    }
    if (!framed) {
      EXPECT_EQ(bytes, a2.at(name)) << name << " (" << node.type << ") changes with the frame";
    }
  }
  EXPECT_TRUE(some_name_matters);
  EXPECT_NE(a.at("tree"), b.at("tree"));
}

TEST_F(CacheKeys, TwoIdenticalGrowthNodesInOneGraphStayApart) {
  const std::string text = every_node_graph("");
  std::string twin = text;
  twin.replace(twin.find("\"calm\""), 0,
               "\"tree2\": {\"type\": \"sca_grow\", \"inputs\": {\"attractors\": \"all\"}, \"params\": {\"segment_length\": 0.08}},\n    ");
  const auto k = keys(twin);
  EXPECT_NE(k.at("tree"), k.at("tree2"));
}

// convert_vdb nodes on one level set share its surface when only their face budget differs: in
// one graph, each gives the bytes it gives alone, and one with another setting is not served the
// shared surface.
TEST_F(CacheKeys, ConvertVdbNodesOnOneLevelSetGiveTheBytesTheyGiveAlone) {
  const std::string ball = "\"ball\": {\"type\": \"sphere\", \"params\": {\"radius\": 0.5, \"voxel_size\": 0.02}}";
  const std::map<std::string, std::string> variants{
      {"full", "{}"},
      {"budget", "{\"decimate_faces\": 2000}"},
      {"coarse", "{\"adaptivity\": 0.6, \"decimate_faces\": 2000}"},
  };
  auto node = [](const std::string& name, const std::string& params) {
    return "\"" + name + "\": {\"type\": \"convert_vdb\", \"inputs\": [\"ball\"], \"params\": " + params + "}";
  };
  std::string all = ball;
  for (const auto& [name, params] : variants) all += ",\n" + node(name, params);
  const auto together = cooked(graph_with(all), "", 1);
  for (const auto& [name, params] : variants) {
    SCOPED_TRACE(name);
    const auto alone = cooked(graph_with(ball + ",\n" + node(name, params)), "", 1);
    EXPECT_EQ(together.at(name), alone.at(name));
  }
  EXPECT_NE(together.at("full"), together.at("budget"));
  EXPECT_NE(together.at("budget"), together.at("coarse"));
}
