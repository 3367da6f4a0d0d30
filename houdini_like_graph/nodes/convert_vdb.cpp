// convert_vdb: level set -> triangle mesh.
#include "core/text.h"
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"
#include "meshing/tiled_mesh.h"
#include "tubes/tubes.h"

namespace scatree::graph {
namespace {

NodeSpec declare_convert_vdb() {
  return NodeSpec("convert_vdb",
                  "Meshes a level set's surface with OpenVDB's volumeToMesh: triangles wound counter-clockwise seen from "
                  "outside, quads split along their shorter diagonal, normals from the distance field's gradient; with the "
                  "skeleton connected, bark UVs (u around, v along the nearest branch, in uv_tile units). The surface is "
                  "meshed, cleaned and decimated a tile at a time, the tiles stitched exactly, so memory follows the "
                  "result, not the whole mesh at full resolution.")
      // 2: relaxation steps back onto the surface by at most a voxel, never along a weak gradient
      // 3: meshed tile by tile (the vertices come in another order; decimation is per tile)
      // 4: closed pieces under min_piece_volume are dropped (the hero tree had 156 cavities of under a voxel)
      // 5: a surface of up to 8M faces is decimated whole, after stitching, rather than tile by tile
      .revision(5)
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
      .param(param::number("min_piece_volume", 1.0,
                           "with cleanup: closed pieces enclosing less are dropped too, cavities included (the slivers "
                           "of air a level set leaves where two branches nearly touch); 0 for none")
                 .at_least(0).at_most(1e9).in("cubic voxels"))
      .param(param::integer("tile_size", 256,
                            "voxels a side of the tiles the surface is meshed in (rounded up to a multiple of 8, OpenVDB's "
                            "leaf): smaller tiles hold "
                            "less memory at once, and cost more time and (decimated) more faces along their seams; "
                            "the surface is the same")
                 .at_least(32).at_most(65536))
      .cooks([](CookContext& c) -> DataPtr {
        meshing::TiledMeshing s;
        s.meshing.isovalue = c.number("isovalue");
        s.meshing.adaptivity = c.number("adaptivity");
        s.meshing.relax = static_cast<int>(c.integer("relax"));
        s.tile_voxels = static_cast<int>((c.integer("tile_size") + 7) / 8 * 8);
        s.cleanup = c.flag("cleanup");
        s.min_piece_faces = static_cast<std::size_t>(c.integer("min_piece_faces"));
        s.min_piece_volume = c.number("min_piece_volume");
        s.max_faces = static_cast<std::size_t>(c.integer("decimate_faces"));
        const volume::LevelSet& level_set = c.input_as<LevelSetData>(0).level_set();
        // Another convert_vdb of this run that meshed the same level set with the same settings but
        // for the face budget left its surface on the level set: start from it.
        const std::string kind = "convert_vdb surface";
        const std::string key = format_number(s.meshing.isovalue) + "/" + format_number(s.meshing.adaptivity) +
                                "/" + std::to_string(s.meshing.relax) + "/" + std::to_string(s.tile_voxels) + "/" +
                                std::to_string(s.cleanup) + "/" + std::to_string(s.min_piece_faces) + "/" +
                                format_number(s.min_piece_volume) + "/" + std::to_string(s.whole_decimation_faces);
        const auto reuse = std::static_pointer_cast<const meshing::MeshedSurface>(c.input(0)->derived(kind, key));
        std::shared_ptr<const meshing::MeshedSurface> meshed;
        io::Mesh mesh = meshing::mesh_level_set(level_set, s, nullptr, reuse.get(), reuse ? nullptr : &meshed);
        if (meshed) c.input(0)->keep_derived(kind, key, meshed);
        if (c.input_count() > 1) tubes::bark_uvs(c.input_as<SkeletonData>(1).skeleton(), mesh, c.number("uv_tile"));
        return std::make_shared<MeshData>(std::move(mesh));
      });
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_convert_vdb)
