// Attraction volumes through the binary: per-point attributes survive merge, rop_geometry and
// rop_vdb (read back here with OpenVDB and the test's own PLY reader), and bad meshes are refused.
#include <openvdb/openvdb.h>
#include <openvdb/points/PointDataGrid.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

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
