// vdb_from_polygons: mesh -> level set, solid or shell, robust to holes, flips and overlaps.
#include "houdini_like_graph/nodes/grid_params.h"
#include "meshing/soup_repair.h"
#include "volume/mesh_to_volume.h"

namespace scatree::graph {
namespace {

NodeSpec declare_vdb_from_polygons() {
  NodeSpec spec("vdb_from_polygons",
                "Turns a mesh into a narrow-band level set. `solid` decides inside and outside by a winding-number "
                "vote over rays along X, Y and Z, and where the vote splits (2 to 4 of 6) by the mesh's generalized "
                "winding number (fast winding numbers, Barill et al. 2018), so meshes with large holes, open borders, flipped or "
                "self-intersecting triangles and overlapping parts still give a sane solid; `shell` is a layer "
                "around the surface.");
  spec.input("mesh", {DataKind::kMesh}, "the mesh to voxelize")
      .outputs(DataKind::kLevelSet)
      .revision(2)  // 2: exact band distances of its own (triangle_band.h); only split votes go to the winding number
      .param(param::choice("mode", "solid", {"solid", "shell"}, "the enclosed solid, or a shell around the surface"))
      .param(param::number("thickness", 0.1, "shell mode: thickness of the shell around the surface")
                 .above(0).at_most(1e3).in("world units"))
      .param(param::flag("repair", true,
                         "first merge duplicate vertices, drop degenerate faces and orient every part outward (CGAL)"));
  grid_params(spec, 0.02).cooks([](CookContext& c) -> DataPtr {
    const io::Mesh& input = c.input_as<MeshData>(0).mesh();
    nlohmann::json details = nlohmann::json::object();
    io::Mesh repaired;
    const io::Mesh* mesh = &input;
    if (c.flag("repair")) {
      meshing::SoupRepairReport repair;
      repaired = meshing::repair_soup(input, &repair);
      mesh = &repaired;
      details["faces_removed"] = repair.faces_before - repair.faces_after;
      details["parts"] = repair.components;
      details["parts_turned_outward"] = repair.flipped_components;
    }
    volume::MeshToVolumeSettings settings;
    settings.grid = grid_spec(c);
    settings.shell = c.text("mode") == "shell";
    settings.thickness = c.number("thickness");
    volume::MeshToVolumeReport report;
    volume::LevelSet level_set = volume::mesh_to_level_set(*mesh, settings, &report);
    if (!settings.shell) {
      details["classified_voxels"] = report.classified_voxels;
      details["ambiguous_voxels"] = report.ambiguous_voxels;
    }
    return level_set_data(std::move(level_set), details);
  });
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_vdb_from_polygons)
