// rop_preview: the skeleton ray-traced with Embree, a quick look without meshing or POV-Ray.
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/nodes/orbit_params.h"
#include "houdini_like_graph/registry.h"
#include "render/image.h"
#include "render/preview.h"

namespace scatree::graph {
namespace fs = std::filesystem;
namespace {

NodeSpec declare_rop_preview() {
  NodeSpec spec("rop_preview",
                "Ray-traces the skeleton directly with Embree: round linear curves with each node's radius, leaves as their "
                "triangles, a sun with shadows and a sky with ambient occlusion. Writes the frame as .png, or as .exr "
                "(half-float RGBA) with a .png beside it. The camera orbits like rop_povray's.");
  spec.input("skeleton", {DataKind::kSkeleton}, "a skeleton with radii (pipe_radii)")
      .optional_input("leaves", {DataKind::kMesh}, "leaf cards (the leaves node)")
      .outputs(DataKind::kNone)
      .uses(kUsesFrame | kUsesFrameRange | kUsesGraphHash)
      .param(param::output_file("path", "$OUT/$OS.$F4.png", "the image; relative to $HIP").with_extensions({".png", ".exr"}))
      .param(param::int2("resolution", {512, 512}, "image width and height").at_least(1).at_most(16384).in("pixels"))
      .param(param::integer("ao_samples", 4, "ambient occlusion rays per pixel").at_least(0).at_most(256));
  orbit_params(spec);
  spec.cooks([](CookContext& c) -> DataPtr {
    const skeleton::Skeleton& tree = c.input_as<SkeletonData>(0).skeleton();
    const io::Mesh* leaves = c.input_count() > 1 ? &c.input_as<MeshData>(1).mesh() : nullptr;
    render::PreviewSettings s;
    const auto resolution = c.vec2("resolution");
    s.width = static_cast<int>(resolution[0]), s.height = static_cast<int>(resolution[1]);
    s.ao_samples = static_cast<int>(c.integer("ao_samples"));
    const render::Orbit orbit = read_orbit(c);
    Vec3d centre;
    double radius;
    render::skeleton_bounds(tree, leaves, centre, radius);
    s.camera = render::orbit_camera(orbit, centre, radius, c.frame(), c.frame_start(), c.frame_end(), s.width, s.height);
    const render::Image image = render::render_preview(tree, leaves, s);
    const fs::path path = c.path("path");
    if (path.extension() == ".exr") {
      render::ExrHeader header;
      header.strings["scatree:graph"] = c.graph_hash();
      header.ints["scatree:frame"] = c.frame();
      header.has_world_to_camera = true;
      header.world_to_camera = s.camera.world_to_camera;
      render::write_exr(path, image, header);
      c.wrote(path);
      fs::path png = path;
      png.replace_extension(".png");
      render::write_png(png, image);
      c.wrote(png);
    } else {
      render::write_png(path, image);
      c.wrote(path);
    }
    return nullptr;
  });
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_rop_preview)
