// rop_povray: renders a turntable of the tree through POV-Ray into OpenEXR, with a contact sheet.
#include <regex>
#include <sstream>

#include "core/hash.h"
#include "core/interrupt.h"
#include "core/atomic_file.h"
#include "core/log.h"
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/nodes/orbit_params.h"
#include "houdini_like_graph/registry.h"
#include "meshing/decimate.h"
#include "render/image.h"
#include "render/povray.h"

namespace scatree::graph {
namespace fs = std::filesystem;
namespace {

// "turntable.0001.exr" -> "turntable": the name the frames share.
std::string shared_stem(const fs::path& exr) {
  std::string stem = exr.stem().string();
  return std::regex_replace(stem, std::regex("[._]?[0-9]+$"), "");
}

Hash128 mesh_hash(const io::Mesh& m, const std::string& extra) {
  Hasher h;
  h.add(std::string_view(extra));
  auto bytes = [&](const auto& v) {
    h.add(std::string_view(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(v[0])));
  };
  bytes(m.positions), bytes(m.triangles), bytes(m.normals), bytes(m.uvs), bytes(m.colors);
  return h.digest();
}

Hash128 instances_hash(const io::Instances& s) {
  Hasher h;
  h.add(std::string_view("leaf instances"));
  auto bytes = [&](const auto& v) {
    h.add(std::string_view(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(v[0])));
  };
  for (std::size_t p = 0; p < s.prototypes.size(); ++p) h.add(mesh_hash(s.prototypes[p], s.names[p]));
  bytes(s.prototype), bytes(s.positions), bytes(s.orientations), bytes(s.scales), bytes(s.colors);
  return h.digest();
}

NodeSpec declare_rop_povray() {
  NodeSpec spec("rop_povray",
                "Renders the tree through POV-Ray 3.7 into half-float RGBA OpenEXR (+FE, alpha through +UA): the geometry in "
                "one shared include (mesh2 with normals and UVs), a procedural bark, double-sided translucent leaves, a "
                "ground disc that catches the shadow, a key area light without jitter and the sky through radiosity. The "
                "camera orbits `degrees` over the graph's frame range, fitted to the tree's bounding box (`framing`). "
                "A frame renders once it has cooked, while later frames cook, --jobs at a time, one POV-Ray thread per process (the same bytes on every run); a cook that fails stops the renders under way; "
                "a frame of several `strips` renders them as separate processes after a shared radiosity prepass, as many "
                "at once as --threads allows, so one frame uses every core and its bytes still depend on the graph alone. "
                "POV-Ray's progress shows on the console; each EXR gets scatree:graph, scatree:seed, scatree:frame, "
                "scatree:camera, worldToCamera and scatree:scene, the hash of everything that went into its pixels, so "
                "a frame already rendered from the same scene is up to date and skipped (--force renders it anyway). "
                "The shared include is removed after the renders unless keep_scene is set. A run of several frames "
                "also writes <name>.contact.png beside them.");
  spec.input("mesh", {DataKind::kMesh}, "the bark: convert_vdb's mesh, with UVs for the bark pattern")
      .optional_input("leaves", {DataKind::kInstances, DataKind::kMesh},
                      "leaf cards: the leaves node's instances (each shape declared once, every leaf an object of it), or a "
                      "mesh coloured per vertex")
      .outputs(DataKind::kNone)
      .uses(kUsesFrame | kUsesFrameRange | kUsesGraphHash)
      .param(param::output_file("path", "$OUT/$OS.$F4.exr", "the frame's EXR; relative to $HIP").with_extensions({".exr"}))
      .param(param::int2("resolution", {640, 360}, "image width and height").at_least(1).at_most(16384).in("pixels"))
      .param(param::choice("quality", "preview", {"preview", "final"}, "radiosity, light samples and antialiasing preset"))
      .param(param::integer("strips", 0, "horizontal strips a frame renders in, each its own POV-Ray process after a shared "
                                          "radiosity prepass, up to --threads at once; 0 for auto: one per 360 rows for preview, one per "
                                          "180 rows for final (at least 1, at most 8). Part of the picture: another count moves the radiosity "
                                          "samples of thin twigs and leaves slightly (about 0.04% of the mean luminance); "
                                          "--threads and --jobs never change a byte. A farm on many cores may raise it")
                 .at_least(0).at_most(64))
      .param(param::choice("bark", "oak", render::bark_style_names(), "procedural bark look"))
      .param(param::number("uv_tile", 0.05, "world size of one bark pattern tile when the mesh has no UVs").above(0).at_most(1e6)
                 .in("world units"))
      .param(param::integer("max_faces", 400000, "face budget for the bark: bigger meshes are decimated first (POV-Ray "
                                                 "parses about a million mesh2 triangles in 5 s per frame); 0 for none")
                 .at_least(0).at_most(1000000000))
      .param(param::integer("preview_max_faces", 150000, "the bark's face budget at quality preview (and max_faces if that is "
                                                         "lower): a preview frame spends much of its time parsing the bark; "
                                                         "0 for max_faces alone")
                 .at_least(0).at_most(1000000000))
      .param(param::choice("ground", "lowest", {"lowest", "origin", "none"},
                           "the shadow-catching ground disc: under the lowest point of the bark, at y = 0, or none"))
      .param(param::flag("keep_scene", false, "keep each frame's POV-Ray scene (.<name>.<frame>.pov) beside the EXR, to "
                                               "inspect or re-render it by hand"))
      .param(param::flag("contact_sheet", true, "with several frames, write <name>.contact.png beside them"))
      .param(param::integer("seed", 0, "the seed recorded in the EXR header (scatree:seed); give it $SEED").at_least(0)
                 .at_most(2147483647));
  orbit_params(spec);
  spec.param(param::choice("framing", "auto", {"auto", "range", "box", "sphere"},
                           "auto: the camera fits the frame's bounding box (its corners within 92% of the frame); range: it "
                           "fits the union of the bounding boxes over the graph's whole frame range, the same on every "
                           "frame, for trees that change over a shot (every frame's geometry is cooked to measure it, "
                           "also when a farm task renders one frame); box: it fits box_min..box_max; sphere: the "
                           "bounding sphere with a margin (the framing of earlier versions)"))
      .param(param::vec3("box_min", {-1, 0, -1}, "framing box: lower corner").at_least(-1e6).at_most(1e6).in("world units"))
      .param(param::vec3("box_max", {1, 2, 1}, "framing box: upper corner").at_least(-1e6).at_most(1e6).in("world units"));
  spec.range_inputs = [](const nlohmann::json& p) { return p.value("framing", "auto") == "range"; };
  spec.check_params = [](const nlohmann::json& p) {
    for (int axis = 0; axis < 3; ++axis) {
      if (p["framing"] == "box" && !(p["box_min"][axis].get<double>() < p["box_max"][axis].get<double>())) {
        throw ParamProblem("box_max", "expected each component above box_min's");
      }
    }
  };
  spec.renders_frames = true;
  spec.cooks([](CookContext& c) -> DataPtr {
    render::find_povray();  // a missing POV-Ray fails now, not after every frame has cooked
    const io::Mesh& bark = c.input_as<MeshData>(0).mesh();
    render::LeafGeometry leaves;
    if (c.input_count() > 1) {
      if (c.input(1)->kind() == DataKind::kInstances) leaves.instances = &c.input_as<InstancesData>(1).instances();
      else leaves.mesh = &c.input_as<MeshData>(1).mesh();
    }
    auto budget = static_cast<std::size_t>(c.integer("max_faces"));
    if (const auto preview_budget = static_cast<std::size_t>(c.integer("preview_max_faces"));
        c.text("quality") == "preview" && preview_budget > 0 && (budget == 0 || preview_budget < budget)) {
      budget = preview_budget;
    }
    const fs::path exr = c.path("path");
    const fs::path folder = exr.parent_path();
    const std::string stem = shared_stem(exr);
    const std::string bark_style = c.text("bark");
    const double uv_tile = c.number("uv_tile");

    std::ostringstream key;
    key << "include/5/" << bark_style << "/" << uv_tile << "/" << budget;  // bump when the include changes
    Hash128 hash = mesh_hash(bark, key.str());
    if (leaves.mesh) hash = Hasher().add(hash).add(mesh_hash(*leaves.mesh, "leaves")).digest();
    if (leaves.instances) hash = Hasher().add(hash).add(instances_hash(*leaves.instances)).digest();
    const std::string include = stem + "." + hash.hex().substr(0, 16) + ".inc";

    render::FrameScene scene;
    scene.include_name = include;
    scene.leaves = !leaves.empty();
    scene.quality = c.text("quality");
    const auto resolution = c.vec2("resolution");
    scene.width = static_cast<int>(resolution[0]), scene.height = static_cast<int>(resolution[1]);
    const int strips = static_cast<int>(c.integer("strips"));
    scene.strips = render::effective_strip_count(strips > 0 ? strips : render::auto_strip_count(scene.quality, scene.width, scene.height),
                                                 scene.height);
    Vec3d lo, hi;
    if (!render::bounding_box({&bark}, lo, hi) && leaves.empty()) c.fail("nothing to frame: the meshes are empty");
    render::grow_bounds(leaves, lo, hi);
    const Vec3d content_lo = lo, content_hi = hi;
    const std::string framing = c.text("framing");
    if (framing == "box") lo = c.vec3("box_min"), hi = c.vec3("box_max");
    if (framing == "range" && !c.range_bounds(lo, hi)) c.fail("nothing to frame: the meshes are empty on every frame");
    scene.centre = (content_lo + content_hi) * 0.5;
    scene.radius = std::max((content_hi - content_lo).length() * 0.5, 1e-6);
    const std::string ground = c.text("ground");
    scene.ground = ground != "none";
    scene.ground_y = ground == "origin" ? 0.0 : lo.y;
    scene.ground_radius = render::ground_disc_radius(lo, hi, scene.ground_y);
    const render::Orbit orbit = read_orbit(c);
    scene.camera = framing == "sphere"
                       ? render::orbit_camera(orbit, scene.centre, scene.radius, c.frame(), c.frame_start(), c.frame_end(),
                                              scene.width, scene.height)
                       : render::framed_camera(orbit, lo, hi, c.frame(), c.frame_start(), c.frame_end(), scene.width, scene.height, 0.92,
                                               framing == "range" || framing == "box");

    render::ExrHeader header;
    header.strings["scatree:graph"] = c.graph_hash();
    header.ints["scatree:seed"] = static_cast<int>(c.integer("seed"));
    header.ints["scatree:frame"] = c.frame();
    char camera[256];
    std::snprintf(camera, sizeof(camera), "{\"position\": [%.9g, %.9g, %.9g], \"look_at\": [%.9g, %.9g, %.9g], \"horizontal_fov\": %.9g}",
                  scene.camera.position.x, scene.camera.position.y, scene.camera.position.z, scene.camera.look_at.x,
                  scene.camera.look_at.y, scene.camera.look_at.z, scene.camera.horizontal_fov);
    header.strings["scatree:camera"] = camera;
    header.has_world_to_camera = true;
    header.world_to_camera = scene.camera.world_to_camera;
    // Everything that goes into the frame's pixels: its scene, the include's content, POV-Ray's
    // options and version. A frame whose EXR already carries it is up to date.
    Hasher stamp;
    stamp.add(std::string_view("scatree-scene/1")).add(render::frame_scene_text(scene)).add(hash).add(render::povray_version());
    for (const std::string& option : render::render_options(scene)) stamp.add(option);
    // A frame in one process keeps the stamp it always had; strips add their recipe.
    for (const std::string& piece : render::strip_recipe(scene)) stamp.add(piece);
    header.strings["scatree:scene"] = stamp.digest().hex();

    const Where where = c.where();
    render::ExrHeader existing;
    const bool up_to_date = !c.force() && render::read_exr_header(exr, existing) &&
                            existing.strings["scatree:scene"] == header.strings["scatree:scene"];
    if (up_to_date) {
      log_info("up to date: " + exr.string());
    } else if (!c.renders()) {
      c.leave_for_render();
    } else {
      // The include is written once for every frame that shares it, and removed once the renders
      // are done (kept with keep_scene).
      const bool keep = c.flag("keep_scene");
      const std::shared_ptr<void> shared_include = c.hold("include " + (folder / include).string(), [&]() -> std::shared_ptr<void> {
        auto file = std::make_shared<TemporaryFile>((folder / include).string());
        if (keep) file->keep();
        io::Mesh render_bark = bark;
        if (budget > 0 && render_bark.triangles.size() > budget) render_bark = meshing::decimate(render_bark, budget);
        if (render_bark.normals.empty()) io::compute_vertex_normals(render_bark);  // smooth shading, not facets
        render::write_geometry_include(folder / include, render_bark, leaves, bark_style, uv_tile);
        return file;
      });
      // The scene file is written by the render job itself, so a cook-only run (--stage cook) leaves none.
      const fs::path pov = folder / ("." + exr.stem().string() + ".pov");
      c.defer("rendered " + exr.string(), [pov, exr, scene, header, where, keep, shared_include] {
        TemporaryFile scene_file(pov.string());  // removed however the render ends, unless kept
        Progress progress("render " + exr.filename().string(), 0);
        try {
          render::write_frame_scene(pov, scene);
          render::run_povray(pov, exr, scene, header, [&](std::uint64_t done, std::uint64_t total) {
            progress.update(done, std::to_string(done) + " of " + std::to_string(total) + " pixels");
          });
        } catch (const Interrupted&) {
          throw;
        } catch (const Error& e) {
          throw RuntimeError(where.prefix() + e.what());
        }
        progress.finish();
        if (keep) scene_file.keep();
      });
    }
    if (c.flag("contact_sheet")) {
      const fs::path sheet = folder / (stem + ".contact.png");
      c.collect("contact " + sheet.string(), exr, [sheet, where](const std::vector<fs::path>& frames) -> std::vector<fs::path> {
        if (frames.size() < 2) return {};
        try {
          std::vector<render::Image> images;
          for (const auto& f : frames) images.push_back(render::read_exr(f));
          render::write_png(sheet, render::contact_sheet(images, 0, std::min(320, images.front().width)));
        } catch (const Interrupted&) {
          throw;
        } catch (const Error& e) {
          throw RuntimeError(where.prefix() + "contact sheet " + sheet.string() + ": " + e.what() +
                             " (render the frames first: --stage render, or --stage all)");
        }
        log_info("wrote " + sheet.string());
        return {sheet};
      });
    }
    if (c.renders() && !up_to_date) c.wrote(exr);  // a cook-only run renders nothing, so it reports no frame
    return nullptr;
  });
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_rop_povray)
