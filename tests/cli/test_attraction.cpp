// Attraction volumes through the binary: per-point attributes survive merge, rop_geometry and
// rop_vdb (read back here with OpenVDB and the test's own PLY reader), and bad meshes are refused.
#include <openvdb/openvdb.h>
#include <openvdb/points/PointDataGrid.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include <nlohmann/json.hpp>

#include "support/support.h"

namespace fs = std::filesystem;
using namespace scatree;

namespace {

class Attraction : public test::ScratchTest {};

struct Attributes {
  float influence_radius, kill_distance, weight, leaf_chance;
  int cloud;
  bool operator<(const Attributes& o) const {
    return std::tie(cloud, influence_radius, kill_distance, weight, leaf_chance) <
           std::tie(o.cloud, o.influence_radius, o.kill_distance, o.weight, o.leaf_chance);
  }
  bool operator==(const Attributes& o) const { return !(*this < o) && !(o < *this); }
};

// The points of a binary PLY written by scatree: x y z as doubles, the four float attributes and
// an int cloud id, in that order (checked against the header).
std::vector<std::pair<std::array<double, 3>, Attributes>> read_point_ply(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line, header;
  long count = 0;
  while (std::getline(in, line) && line != "end_header") {
    header += line + "\n";
    if (line.rfind("element vertex ", 0) == 0) count = std::stol(line.substr(15));
  }
  EXPECT_NE(header.find("property double x\nproperty double y\nproperty double z\nproperty float influence_radius\n"
                        "property float kill_distance\nproperty float weight\nproperty float leaf_chance\n"
                        "property int cloud\n"),
            std::string::npos)
      << header;
  std::vector<std::pair<std::array<double, 3>, Attributes>> points(static_cast<std::size_t>(count));
  for (auto& [p, a] : points) {
    in.read(reinterpret_cast<char*>(p.data()), 24);
    in.read(reinterpret_cast<char*>(&a.influence_radius), 4);
    in.read(reinterpret_cast<char*>(&a.kill_distance), 4);
    in.read(reinterpret_cast<char*>(&a.weight), 4);
    in.read(reinterpret_cast<char*>(&a.leaf_chance), 4);
    in.read(reinterpret_cast<char*>(&a.cloud), 4);
  }
  EXPECT_TRUE(in.good());
  return points;
}

std::string command_output(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  char buffer[4096];
  while (pipe && fgets(buffer, sizeof(buffer), pipe)) out += buffer;
  if (pipe) pclose(pipe);
  return out;
}

const char* kGraph = R"json({
  "format": "scatree-graph/1",
  "nodes": {
    "ball":   {"type": "sphere", "params": {"radius": 1, "voxel_size": 0.05}},
    "cube":   {"type": "box", "params": {"center": [3, 0, 0], "voxel_size": 0.05}},
    "near":   {"type": "scatter", "inputs": ["ball"],
               "params": {"count": 300, "seed": 1, "influence_radius": 0.3, "kill_distance": 0.05,
                          "weight": 1.5, "leaf_chance": 0.25, "cloud": 0}},
    "repel":  {"type": "scatter", "inputs": ["cube"],
               "params": {"count": 200, "seed": 2, "influence_radius": 0.7, "kill_distance": 0.1,
                          "weight": -1, "leaf_chance": 0, "cloud": 3}},
    "all":    {"type": "merge", "inputs": ["near", "repel"]},
    "ply":    {"type": "rop_geometry", "inputs": ["all"], "params": {"path": "out/points.ply"}},
    "vdb":    {"type": "rop_vdb", "inputs": ["ball", "all"], "params": {"path": "out/scene.vdb", "names": "crown, attractors"}}
  }
})json";

}  // namespace

TEST_F(Attraction, PointAttributesSurviveMergeAndBothWriters) {
  test::write_text(dir_ / "g.json", kGraph);
  const auto result = test::run_scatree({"run", (dir_ / "g.json").string(), "--quiet"});
  ASSERT_EQ(result.exit_code, 0) << result.err;

  std::map<Attributes, int> from_ply;
  const auto points = read_point_ply(dir_ / "out" / "points.ply");
  ASSERT_EQ(points.size(), 500u);
  for (const auto& [p, a] : points) {
    from_ply[a]++;
    if (a.cloud == 0) {
      EXPECT_LT(std::hypot(p[0], p[1], p[2]), 1.0);
    } else {
      EXPECT_NEAR(p[0], 3.0, 0.5 + 1e-6);
    }
  }
  const std::map<Attributes, int> expected = {{{0.3f, 0.05f, 1.5f, 0.25f, 0}, 300}, {{0.7f, 0.1f, -1.0f, 0.0f, 3}, 200}};
  EXPECT_EQ(from_ply.size(), 2u);
  EXPECT_EQ(from_ply, expected);

  openvdb::initialize();
  openvdb::io::File file((dir_ / "out" / "scene.vdb").string());
  file.open();
  auto grids = file.getGrids();
  file.close();
  std::map<std::string, openvdb::GridBase::Ptr> by_name;
  for (const auto& grid : *grids) by_name[grid->getName()] = grid;
  ASSERT_TRUE(by_name.count("crown"));
  ASSERT_TRUE(by_name.count("attractors"));
  EXPECT_EQ(by_name["crown"]->getGridClass(), openvdb::GRID_LEVEL_SET);
  auto cloud = openvdb::gridPtrCast<openvdb::points::PointDataGrid>(by_name["attractors"]);
  ASSERT_TRUE(cloud);
  std::map<Attributes, int> from_vdb;
  for (auto leaf = cloud->tree().cbeginLeaf(); leaf; ++leaf) {
    openvdb::points::AttributeHandle<float> radius(leaf->constAttributeArray("influence_radius"));
    openvdb::points::AttributeHandle<float> kill(leaf->constAttributeArray("kill_distance"));
    openvdb::points::AttributeHandle<float> weight(leaf->constAttributeArray("weight"));
    openvdb::points::AttributeHandle<float> leaf_chance(leaf->constAttributeArray("leaf_chance"));
    openvdb::points::AttributeHandle<int> id(leaf->constAttributeArray("cloud"));
    for (auto index = leaf->beginIndexOn(); index; ++index) {
      from_vdb[{radius.get(*index), kill.get(*index), weight.get(*index), leaf_chance.get(*index), id.get(*index)}]++;
    }
  }
  EXPECT_EQ(from_vdb, expected);

  const std::string listing = command_output("vdb_print " + (dir_ / "out" / "scene.vdb").string());
  EXPECT_NE(listing.find("crown"), std::string::npos) << listing;
  EXPECT_NE(listing.find("attractors"), std::string::npos) << listing;

  // The same graph writes the same bytes again, the .vdb included.
  const std::string first = test::read_text(dir_ / "out" / "scene.vdb");
  ASSERT_EQ(test::run_scatree({"run", (dir_ / "g.json").string(), "--quiet", "--threads", "1"}).exit_code, 0);
  EXPECT_EQ(test::read_text(dir_ / "out" / "scene.vdb"), first);
}

TEST_F(Attraction, BrokenMeshesAreRefusedNamingNodeAndFileAndNothingIsWritten) {
  const std::map<std::string, std::string> broken = {
      {"empty", ""},
      {"nan", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n"},
      {"flat", "v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\n"},
      {"range", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n"}};
  const std::map<std::string, std::string> reason = {
      {"empty", "empty mesh"}, {"nan", "non-finite"}, {"flat", "zero area"}, {"range", ".obj"}};
  for (const auto& [name, text] : broken) {
    test::write_text(dir_ / (name + ".obj"), text);
    test::write_text(dir_ / "g.json",
                     "{\"format\": \"scatree-graph/1\", \"nodes\": {\n"
                     " \"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"" + name + ".obj\"}},\n"
                     " \"vol\": {\"type\": \"vdb_from_polygons\", \"inputs\": [\"crown\"]},\n"
                     " \"pts\": {\"type\": \"scatter\", \"inputs\": [\"vol\"]},\n"
                     " \"out\": {\"type\": \"rop_geometry\", \"inputs\": [\"pts\"], \"params\": {\"path\": \"out/p.ply\"}}}}");
    const auto result = test::run_scatree({"run", (dir_ / "g.json").string()});
    EXPECT_EQ(result.exit_code, 1) << name << ": " << result.err;
    EXPECT_NE(result.err.find("g.json:2: node 'crown' (file_mesh): "), std::string::npos) << name << ": " << result.err;
    EXPECT_NE(result.err.find(name + ".obj"), std::string::npos) << result.err;
    EXPECT_NE(result.err.find(reason.at(name)), std::string::npos) << name << ": " << result.err;
    EXPECT_FALSE(fs::exists(dir_ / "out")) << name;
  }
}

TEST_F(Attraction, VoxelBudgetAndVoxelSizeAreChecked) {
  test::write_text(dir_ / "m.obj", "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n");
  test::write_text(dir_ / "g.json",
                   "{\"format\": \"scatree-graph/1\", \"nodes\": {\n"
                   " \"crown\": {\"type\": \"file_mesh\", \"params\": {\"path\": \"m.obj\"}},\n"
                   " \"vol\": {\"type\": \"vdb_from_polygons\", \"inputs\": [\"crown\"], \"params\": {\"voxel_size\": 0.001}},\n"
                   " \"out\": {\"type\": \"rop_vdb\", \"inputs\": [\"vol\"], \"params\": {\"path\": \"out/v.vdb\"}}}}");
  const auto budget = test::run_scatree({"run", (dir_ / "g.json").string(), "--max-voxels", "100000000"});
  EXPECT_EQ(budget.exit_code, 1);
  EXPECT_NE(budget.err.find("g.json:3: node 'vol' (vdb_from_polygons): the mesh's level set would span"), std::string::npos)
      << budget.err;
  EXPECT_NE(budget.err.find("over the budget of 100000000 (--max-voxels)"), std::string::npos) << budget.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  // The default budget (sized for 24 GB) refuses 10^12 voxels too, without trying.
  EXPECT_EQ(test::run_scatree({"run", (dir_ / "g.json").string()}).exit_code, 1);
  for (const char* size : {"0", "-0.5"}) {
    const auto bad = test::run_scatree({"run", (dir_ / "g.json").string(), "--set", std::string("vol.voxel_size=") + size});
    EXPECT_EQ(bad.exit_code, 2) << bad.err;
    EXPECT_NE(bad.err.find("parameter 'voxel_size': expected a number > 0, got " + std::string(size)), std::string::npos)
        << bad.err;
  }
}

namespace {

// A ball of attraction points above a root, grown by sca_grow; `cloud_settings` is added to the
// scatter node's parameters (e.g. its own influence radius), `grow_settings` to sca_grow's.
std::string growth_graph(const std::string& cloud_settings, const std::string& grow_settings, const std::string& points_source) {
  const std::string cloud = points_source.empty()
                                ? R"("cloud": {"type": "scatter", "inputs": ["ball"], "params": {"count": 1500, "seed": 4)" + cloud_settings + "}},\n"
                                : R"("cloud": {"type": "file_points", "params": {"path": ")" + points_source + "\"" + cloud_settings + "}},\n";
  return R"({"format": "scatree-graph/1", "nodes": {
    "ball": {"type": "sphere", "params": {"radius": 1, "center": [0, 2, 0], "voxel_size": 0.05}},
    )" + cloud + R"(
    "tree": {"type": "sca_grow", "inputs": ["cloud"], "params": {"segment_length": 0.05)" + grow_settings + R"(}},
    "skel": {"type": "rop_skeleton", "inputs": ["tree"], "params": {"path": "out/tree.ply"}}
  }})";
}

struct Grown {
  std::string skeleton;       // the PLY's bytes
  nlohmann::json clouds;      // sca_grow's report of each cloud's effective settings
};

Grown grow(const fs::path& dir, const std::string& graph_text) {
  test::write_text(dir / "g.json", graph_text);
  const auto result = test::run_scatree({"run", (dir / "g.json").string(), "--quiet", "--report", (dir / "report.json").string()});
  EXPECT_EQ(result.exit_code, 0) << result.err;
  Grown out;
  out.skeleton = test::read_text(dir / "out" / "tree.ply");
  const nlohmann::json report = nlohmann::json::parse(test::read_text(dir / "report.json"));
  for (const auto& entry : report["nodes"]) {
    if (entry["name"] == "tree") out.clouds = entry["output"]["clouds"];
  }
  return out;
}

}  // namespace

// sca_grow's influence_radius and kill_distance are the defaults of points that carry none, and a
// cloud that sets its own keeps it: both directions, through the grown skeleton's bytes and the
// report's effective values.
TEST_F(Attraction, GrowthSettingsApplyToPointsThatCarryNoneOfTheirOwn) {
  const Grown unset_03 = grow(dir_, growth_graph("", R"(, "influence_radius": 0.3, "kill_distance": 0.05)", ""));
  const Grown unset_06 = grow(dir_, growth_graph("", R"(, "influence_radius": 0.6, "kill_distance": 0.09)", ""));
  const Grown own_03 = grow(dir_, growth_graph(R"(, "influence_radius": 0.3, "kill_distance": 0.05)",
                                               R"(, "influence_radius": 0.6, "kill_distance": 0.09)", ""));
  ASSERT_FALSE(unset_03.skeleton.empty());
  // The node's settings reach points that carry none: another value grows another tree.
  EXPECT_NE(unset_03.skeleton, unset_06.skeleton);
  // A cloud's own settings win over the node's: the same tree as the node's same values.
  EXPECT_EQ(own_03.skeleton, unset_03.skeleton);

  ASSERT_EQ(unset_06.clouds.size(), 1u) << unset_06.clouds.dump();
  EXPECT_DOUBLE_EQ(unset_06.clouds[0]["influence_radius"].get<double>(), 0.6);
  EXPECT_DOUBLE_EQ(unset_06.clouds[0]["kill_distance"].get<double>(), 0.09);
  EXPECT_EQ(unset_06.clouds[0]["influence_radius_from"], "sca_grow");
  EXPECT_EQ(unset_06.clouds[0]["points"], 1500);
  ASSERT_EQ(own_03.clouds.size(), 1u);
  EXPECT_NEAR(own_03.clouds[0]["influence_radius"].get<double>(), 0.3, 1e-6);  // stored as float
  EXPECT_NEAR(own_03.clouds[0]["kill_distance"].get<double>(), 0.05, 1e-6);
  EXPECT_EQ(own_03.clouds[0]["kill_distance_from"], "points");

  // Points from a file: an .xyz holds positions alone, so the node's settings apply; a file
  // default set on file_points is the points' own.
  std::ostringstream xyz;
  for (int i = 0; i < 400; ++i) {
    const double a = i * 2.399963, r = std::sqrt((i + 0.5) / 400.0);
    xyz << r * std::cos(a) << " " << 2 + 0.8 * std::sin(i * 0.7) << " " << r * std::sin(a) << "\n";
  }
  test::write_text(dir_ / "p.xyz", xyz.str());
  const Grown file_unset_03 = grow(dir_, growth_graph("", R"(, "influence_radius": 0.3)", "p.xyz"));
  const Grown file_unset_06 = grow(dir_, growth_graph("", R"(, "influence_radius": 0.6)", "p.xyz"));
  const Grown file_own_03 = grow(dir_, growth_graph(R"(, "influence_radius": 0.3)", R"(, "influence_radius": 0.6)", "p.xyz"));
  EXPECT_NE(file_unset_03.skeleton, file_unset_06.skeleton);
  EXPECT_EQ(file_own_03.skeleton, file_unset_03.skeleton);
  EXPECT_EQ(file_unset_06.clouds[0]["influence_radius_from"], "sca_grow");
  EXPECT_EQ(file_own_03.clouds[0]["influence_radius_from"], "points");
}
