// convert_vdb: level set -> triangle mesh.
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"
#include "meshing/cleanup.h"
#include "meshing/decimate.h"
#include "tubes/tubes.h"
#include "volume/level_set_to_mesh.h"

namespace scatree::graph {
namespace {

NodeSpec declare_convert_vdb() {
  return NodeSpec("convert_vdb",
                  "Meshes a level set's surface with OpenVDB's volumeToMesh: triangles wound counter-clockwise seen from "
                  "outside, quads split along their shorter diagonal, normals from the distance field's gradient; with the "
                  "skeleton connected, bark UVs (u around, v along the nearest branch, in uv_tile units).")
      .revision(2)  // 2: relaxation steps back onto the surface by at most a voxel, never along a weak gradient
      .input("volume", {DataKind::kLevelSet}, "the level set to mesh")
      .optional_input("skeleton", {DataKind::kSkeleton}, "the skeleton the level set came from: bark UVs around and along its branches")
      .outputs(DataKind::kMesh)
      .param(param::number("isovalue", 0.0, "the distance whose surface is meshed; positive grows the mesh")
                 .at_least(-1e3).at_most(1e3).in("world units"))
      .param(param::number("adaptivity", 0.0, "0 keeps every voxel's faces; towards 1, flat areas merge into fewer faces")
                 .at_least(0).at_most(1))
      .param(param::integer("relax", 2,
                            "iterations that move each vertex half way to its neighbours' centroid and back onto the "
                            "surface: more even faces, less sharp turns on thin twigs")
                 .at_least(0).at_most(100))
      .param(param::number("uv_tile", 0.1, "with a skeleton: world units per texture repeat, around and along the bark")
                 .above(0).at_most(1e6).in("world units"))
      .param(param::integer("decimate_faces", 0, "a face budget met by edge collapse (meshoptimizer), keeping a closed manifold closed and manifold; 0 for none")
                 .at_least(0).at_most(1000000000))
      .param(param::flag("cleanup", true,
                         "drop stray pieces of fewer than min_piece_faces faces, and part the vertices volumeToMesh puts "
                         "at one position where two branches touch inside a voxel (welded, they would pinch the surface)"))
      .param(param::integer("min_piece_faces", 16, "with cleanup: pieces with fewer faces are dropped (the largest piece stays)")
                 .at_least(0).at_most(1000000000))
      .cooks([](CookContext& c) -> DataPtr {
        volume::MeshingSettings s;
        s.isovalue = c.number("isovalue");
        s.adaptivity = c.number("adaptivity");
        s.relax = static_cast<int>(c.integer("relax"));
        const volume::LevelSet& level_set = c.input_as<LevelSetData>(0).level_set();
        io::Mesh mesh = volume::level_set_to_mesh(level_set, s);
        if (c.flag("cleanup")) meshing::clean_up(mesh, static_cast<std::size_t>(c.integer("min_piece_faces")));
        const auto budget = static_cast<std::size_t>(c.integer("decimate_faces"));
        if (budget > 0 && mesh.triangles.size() > budget) {
          mesh = meshing::decimate(mesh, budget);
          volume::set_normals_from_gradient(level_set, mesh);
        }
        if (c.input_count() > 1) tubes::bark_uvs(c.input_as<SkeletonData>(1).skeleton(), mesh, c.number("uv_tile"));
        return std::make_shared<MeshData>(std::move(mesh));
      });
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_convert_vdb)
