// Rendering through POV-Ray 3.7: one shared include file with the geometry (mesh2 with normals
// and UVs), one small scene file per frame (camera on an orbit, lights, ground), POV-Ray run
// headless into OpenEXR with alpha, then scatree's own header attributes added.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/math.h"
#include "io/instances.h"
#include "io/mesh.h"
#include "render/image.h"

namespace scatree::render {

// The procedural bark looks, by name: oak birch pine beech cherry plane palm elder mossy ghost redwood
// aspen cork eucalyptus walnut (listed in name order).
const std::vector<std::string>& bark_style_names();

struct Orbit {
  double degrees = 360.0;     // turned over the frame range
  double start = 0.0;         // degrees at the first frame
  double elevation = 12.0;    // degrees above the horizon
  double focal_length = 50.0; // mm, on a 36 mm wide film back
  double margin = 1.08;       // framing around the bounding sphere
};

struct Camera {
  Vec3d position, look_at;
  double horizontal_fov = 0.0;  // degrees
  Mat44f world_to_camera;       // right-handed, looking down -z
};

// The camera for `frame` of [first, last]: the orbit spread so that the last frame does not
// repeat the first; framed on the sphere (centre, radius) for a width x height image.
Camera orbit_camera(const Orbit& orbit, const Vec3d& centre, double radius, int frame, int first, int last, int width, int height);

// Bounding sphere (centre and radius) of the meshes' vertices, from their bounding box.
void bounding_sphere(const std::vector<const io::Mesh*>& meshes, Vec3d& centre, double& radius);
// Bounding box of the meshes' vertices; false when they are all empty.
bool bounding_box(const std::vector<const io::Mesh*>& meshes, Vec3d& lo, Vec3d& hi);

// The orbit camera for `frame`, looking at the box's centre from as close as keeps every corner
// of the box inside `fill` of the frame's half width and half height (0.92: the box spans about
// 92% of the frame along its tighter side). The orbit's margin is not used. `steady` keeps one
// distance over the whole orbit (the farthest any frame of first..last needs), so that a fixed
// box is seen from the same distance as the camera turns.
Camera framed_camera(const Orbit& orbit, const Vec3d& lo, const Vec3d& hi, int frame, int first, int last, int width,
                     int height, double fill = 0.92, bool steady = false);

// The radius of a ground disc at height `ground_y`, centred under the box, that holds the box's
// footprint and its shadow from the key light, with room for the disc's faded rim.
double ground_disc_radius(const Vec3d& lo, const Vec3d& hi, double ground_y);

// The leaves of a render: instances (each prototype declared once as a mesh2, every leaf an
// object of it with its matrix and texture) or one flattened mesh (coloured per face through a
// texture list). At most one is set.
struct LeafGeometry {
  const io::Instances* instances = nullptr;
  const io::Mesh* mesh = nullptr;
  bool empty() const;
};

// Bounds of the leaves' placed geometry, grown into lo and hi (which start as they are).
void grow_bounds(const LeafGeometry& leaves, Vec3d& lo, Vec3d& hi);

// Writes `Scatree_Bark` and (with leaves) `Scatree_Leaves`, numbers in %.5g. Leaf colours are
// rounded to 1/64 and each becomes one declared texture: double-sided, translucent.
void write_geometry_include(const std::filesystem::path& path, const io::Mesh& bark, const LeafGeometry& leaves,
                            const std::string& bark_style, double uv_tile);

struct FrameScene {
  std::string include_name;  // file name of the include, beside the scene file
  Camera camera;
  Vec3d centre;              // of the tree, for the ground and the light
  double radius = 1.0;
  double ground_y = 0.0;
  double ground_radius = 0.0;  // of the disc; 0 for 1.15 times `radius`
  bool ground = true;        // the shadow-catching disc at ground_y
  bool leaves = false;
  std::string quality = "preview";  // or "final"
  int width = 640, height = 360;
  // Horizontal strips, each rendered by its own single-threaded POV-Ray process after a shared
  // radiosity prepass (see render_strips); 1 renders the frame in one process, with no prepass.
  int strips = 1;
};

// The strip count that `strips: 0` (auto) gives a frame: for preview one strip per 360 rows (1 at
// 640x360, 2 at 1280x720: each strip parses the scene again); for final one per 180 rows, at
// most 8 (2 at 640x360, 4 at 1280x720). Depends on nothing but these, so a frame's strips,
// and with them its pixels, never depend on --threads or --jobs.
int auto_strip_count(const std::string& quality, int width, int height);
// The strips a frame really gets: `strips` (at least 1), but never fewer than 8 rows each.
int effective_strip_count(int strips, int height);

// What a scene file is for: the frame itself (one process), the radiosity prepass of the strip
// path (its key light a point light: radiosity samples ignore area lights, so the samples are
// the same, and the prepass's own picture, which nothing keeps, is cheaper), or one strip (the
// prepass's samples loaded, no pretrace of its own and no new samples where a loaded one fits).
enum class SceneRole { kFrame, kPrepass, kStrip };

// The frame's scene file, and writing it.
std::string frame_scene_text(const FrameScene& scene, SceneRole role = SceneRole::kFrame);
void write_frame_scene(const std::filesystem::path& path, const FrameScene& scene, SceneRole role = SceneRole::kFrame);

// POV-Ray's command-line options for the scene's size and quality (no file names).
std::vector<std::string> render_options(const FrameScene& scene);
// "POV-Ray 3.7.0.10.unofficial": the first line of `povray --version`, read once.
const std::string& povray_version();

// Pixels rendered so far, of the total, as POV-Ray reports them.
using RenderProgress = std::function<void(std::uint64_t done, std::uint64_t total)>;

// Runs povray with `options` in `folder` (its own process group, stopped by Ctrl-C with
// scatree), its console in `console`, feeding `progress` from it. Returns the wait status.
// Setting `*cancel` stops the process (SIGTERM to its group); the status then says so.
int run_povray_process(const std::filesystem::path& folder, const std::vector<std::string>& options,
                       const std::string& console, const RenderProgress& progress = {},
                       const std::atomic<bool>* cancel = nullptr);

// The povray program: $SCATREE_POVRAY if set, else `povray` on PATH. Throws RuntimeError naming
// the Debian package when there is none.
std::filesystem::path find_povray();

// Renders scene file `pov` (in its own folder, which POV-Ray's I/O restrictions allow) into the
// EXR `exr` with alpha, one render thread per POV-Ray process (bit for bit the same on every
// run). With scene.strips > 1 the frame goes through render_strips (`pov` itself is then not
// read: the strip path writes its own scene files beside it). On failure the error holds
// POV-Ray's last log lines and no EXR is left behind.
// `header` is written into the EXR with POV-Ray's own attributes (less its creation time).
void run_povray(const std::filesystem::path& pov, const std::filesystem::path& exr, const FrameScene& scene,
                const ExrHeader& header, const RenderProgress& progress = {});

// The strip path, for `strips` strips (1 too: the prepass and one strip).
//  1. The prepass: the frame's scene (SceneRole::kPrepass) at a quarter of the size (half below
//     640 pixels wide, full below 320; smaller still where the preset caps its width: a preview's
//     at 160 pixels, a final's at 320), no antialiasing, saving every radiosity sample it takes
//     (+RFO, Radiosity_File_Name) in the pretrace and where its own trace found none.
//  2. The strips: horizontal bands of rows (+SR/+ER), each its own single-threaded POV-Ray
//     process on SceneRole::kStrip, loading the prepass's samples (+RFI). The bands hold about
//     equal work, estimated from the prepass (where its samples project on the frame, and its
//     alpha); up to --threads of them run at once, counting the other frames rendering.
//  3. The bands' rows, from each process's full-size EXR, assembled into `exr`, with POV-Ray's
//     attributes from the first strip and `scatree:strips`, the bands as "first-last" rows.
// The strips share the prepass's samples, so they meet without a seam; but a band gathers new
// samples where none of the prepass's fits (thin twigs, leaves), and POV-Ray 3.7 draws their
// directions from one sequence per process and shares them with later pixels, so the same frame
// in another number of strips differs in those pixels (typically 0.04% of the mean luminance,
// at most a few percent in single pixels). The bytes depend on the strips, the scene and
// POV-Ray, never on the threads. Every file it writes besides `exr` is temporary.
void render_strips(const std::filesystem::path& pov, const std::filesystem::path& exr, const FrameScene& scene,
                   const ExrHeader& header, int strips, const RenderProgress& progress = {});

// What the strip path adds to a frame's render beyond frame_scene_text and render_options, for
// the scatree:scene stamp: the recipe's version, the strip count, the prepass's and the strips'
// scenes and options. Empty for one strip (a frame rendered in one process).
std::vector<std::string> strip_recipe(const FrameScene& scene);

}  // namespace scatree::render
