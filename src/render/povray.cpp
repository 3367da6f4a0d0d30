#include "render/povray.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <cerrno>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include <tbb/global_control.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/interrupt.h"

extern char** environ;

namespace scatree::render {
namespace fs = std::filesystem;
namespace {

constexpr double kPi = 3.14159265358979323846;

// The two quality presets, from the study in tests/bench/povray (tools/bench povray; its table is
// in issue 13's closing notes). Radiosity with fixed counts and no jitter, so every run gives the
// same pixels; one bounce (recursion 2 costs about seven times the radiosity time for about 1%
// more light).
struct Preset {
  int count;             // radiosity rays per sample
  double error_bound;
  double pretrace_end;   // of the image, the pretrace's finest pass (it starts at 0.08)
  int nearest_count;
  int light_samples;     // per side of the key's area light
  int light_adaptive;    // its adaptive depth: 0 starts from the 4 corners
  const char* aa;        // +A threshold
  int aa_depth;          // +R, with +AM2
  int prepass_width;     // the strip path's prepass is at most this wide (a whole divisor of the frame)
};
constexpr Preset kPreview{20, 0.6, 0.04, 5, 3, 0, "+A0.3", 1, 160};
constexpr Preset kFinal{60, 0.6, 0.01, 10, 5, 1, "+A0.1", 3, 320};
const Preset& preset(const std::string& quality) { return quality == "final" ? kFinal : kPreview; }

// The pigment, normal and finish of each bark look, in pattern units of one uv tile (u around,
// v along the branch: pattern y runs along it).
const std::map<std::string, std::string>& bark_styles() {
  static const std::map<std::string, std::string> styles{
      {"oak", "pigment { granite color_map { [0 rgb <0.16,0.11,0.07>] [0.6 rgb <0.28,0.2,0.13>] [1 rgb <0.38,0.3,0.2>] } scale <0.3,1.2,0.3> }\n"
              "normal { wrinkles 1.2 scale <0.15,0.8,0.15> }\nfinish { ambient 0 diffuse 0.75 }"},
      {"birch", "pigment { bozo turbulence 0.3 color_map { [0 rgb <0.08,0.08,0.07>] [0.18 rgb <0.08,0.08,0.07>] [0.22 rgb <0.85,0.83,0.78>] [1 rgb <0.92,0.9,0.86>] } scale <0.6,0.06,0.6> }\n"
                "normal { bumps 0.2 scale 0.05 }\nfinish { ambient 0 diffuse 0.8 specular 0.05 }"},
      {"pine", "pigment { crackle color_map { [0 rgb <0.1,0.05,0.03>] [0.08 rgb <0.1,0.05,0.03>] [0.12 rgb <0.45,0.22,0.12>] [1 rgb <0.55,0.3,0.16>] } scale <0.25,0.5,0.25> }\n"
               "normal { crackle 1.0 scale <0.25,0.5,0.25> }\nfinish { ambient 0 diffuse 0.75 }"},
      {"beech", "pigment { bozo color_map { [0 rgb <0.42,0.42,0.4>] [1 rgb <0.55,0.54,0.5>] } scale 0.4 }\n"
                "normal { bumps 0.08 scale 0.1 }\nfinish { ambient 0 diffuse 0.8 specular 0.08 roughness 0.05 }"},
      {"cherry", "pigment { gradient y turbulence 0.2 color_map { [0 rgb <0.25,0.08,0.06>] [0.85 rgb <0.32,0.1,0.08>] [0.9 rgb <0.6,0.45,0.35>] [1 rgb <0.32,0.1,0.08>] } scale 0.12 }\n"
                 "normal { gradient y 0.3 scale 0.12 }\nfinish { ambient 0 diffuse 0.7 specular 0.2 roughness 0.03 }"},
      {"plane", "pigment { crackle form <1,0,0> color_map { [0 rgb <0.5,0.5,0.38>] [0.4 rgb <0.68,0.66,0.52>] [0.7 rgb <0.4,0.42,0.3>] [1 rgb <0.8,0.78,0.66>] } scale 0.35 }\n"
                "normal { crackle 0.2 scale 0.35 }\nfinish { ambient 0 diffuse 0.8 }"},
      {"palm", "pigment { gradient y color_map { [0 rgb <0.3,0.24,0.16>] [0.7 rgb <0.42,0.35,0.24>] [1 rgb <0.2,0.15,0.1>] } scale 0.2 }\n"
               "normal { gradient y 0.8 scale 0.2 }\nfinish { ambient 0 diffuse 0.75 }"},
      {"elder", "pigment { wrinkles color_map { [0 rgb <0.12,0.11,0.1>] [1 rgb <0.3,0.28,0.25>] } scale <0.2,0.6,0.2> }\n"
                "normal { wrinkles 1.5 scale <0.1,0.5,0.1> }\nfinish { ambient 0 diffuse 0.7 }"},
      {"mossy", "pigment { bozo turbulence 0.6 color_map { [0 rgb <0.2,0.15,0.1>] [0.55 rgb <0.25,0.19,0.12>] [0.65 rgb <0.18,0.3,0.08>] [1 rgb <0.22,0.4,0.1>] } scale 0.5 }\n"
                "normal { granite 0.4 scale 0.3 }\nfinish { ambient 0 diffuse 0.8 }"},
      {"ghost", "pigment { marble turbulence 0.8 color_map { [0 rgb <0.75,0.8,0.9>] [1 rgb <0.95,0.97,1>] } scale 0.7 }\n"
                "normal { bumps 0.1 scale 0.2 }\nfinish { ambient 0 diffuse 0.6 specular 0.5 roughness 0.01 reflection 0.05 }"},
      // Deep red-brown fibres in long vertical strips.
      {"redwood", "pigment { gradient x turbulence 0.4 color_map { [0 rgb <0.3,0.1,0.05>] [0.5 rgb <0.5,0.2,0.1>] [0.8 rgb <0.26,0.09,0.05>] [1 rgb <0.44,0.17,0.08>] } scale <0.08,1.5,0.08> }\n"
                  "normal { gradient x 1.2 turbulence 0.4 scale <0.08,1.5,0.08> }\nfinish { ambient 0 diffuse 0.7 }"},
      // Pale, smooth, greenish white with dark eyes.
      {"aspen", "pigment { spotted color_map { [0 rgb <0.82,0.85,0.76>] [0.68 rgb <0.78,0.82,0.72>] [0.72 rgb <0.1,0.09,0.07>] [0.77 rgb <0.78,0.82,0.72>] [1 rgb <0.72,0.78,0.66>] } scale <0.3,0.12,0.3> }\n"
                "normal { bumps 0.05 scale 0.1 }\nfinish { ambient 0 diffuse 0.85 }"},
      // Thick, corky plates split by deep dark cracks.
      {"cork", "pigment { crackle turbulence 0.3 color_map { [0 rgb <0.1,0.07,0.04>] [0.15 rgb <0.3,0.22,0.15>] [1 rgb <0.48,0.38,0.27>] } scale 0.18 }\n"
               "normal { crackle 2.0 turbulence 0.3 scale 0.18 }\nfinish { ambient 0 diffuse 0.8 }"},
      // Smooth patches of cream, grey-green and ochre where old bark has shed.
      {"eucalyptus", "pigment { bozo turbulence 0.5 color_map { [0 rgb <0.72,0.7,0.6>] [0.35 rgb <0.52,0.58,0.48>] [0.6 rgb <0.78,0.6,0.42>] [1 rgb <0.6,0.62,0.58>] } scale <0.5,1.0,0.5> }\n"
                     "normal { bumps 0.05 scale 0.3 }\nfinish { ambient 0 diffuse 0.8 specular 0.1 roughness 0.05 }"},
      // Near-black, with interlaced diamond ridges along the stem.
      {"walnut", "pigment { crackle form <1,0,0> color_map { [0 rgb <0.05,0.04,0.03>] [0.1 rgb <0.05,0.04,0.03>] [0.2 rgb <0.2,0.16,0.12>] [1 rgb <0.26,0.21,0.16>] } scale <0.2,0.7,0.2> }\n"
                 "normal { crackle 1.5 form <1,0,0> scale <0.2,0.7,0.2> }\nfinish { ambient 0 diffuse 0.7 }"},
  };
  return styles;
}

std::string vec(double x, double y, double z) {
  char buffer[96];
  // POV-Ray is left-handed: z is mirrored, so the picture is not.
  std::snprintf(buffer, sizeof(buffer), "<%.5g,%.5g,%.5g>", x, y, -z);
  return buffer;
}
std::string vec(const Vec3d& v) { return vec(v.x, v.y, v.z); }

void write_mesh2(std::ostream& out, const io::Mesh& mesh, bool texture_per_face, const std::vector<int>& face_texture) {
  char buffer[96];
  out << "mesh2 {\n vertex_vectors { " << mesh.positions.size();
  for (const Vec3f& p : mesh.positions) out << ",\n" << vec(p.x, p.y, p.z);
  out << " }\n";
  if (!mesh.normals.empty()) {
    out << " normal_vectors { " << mesh.normals.size();
    for (const Vec3f& n : mesh.normals) out << ",\n" << vec(n.x, n.y, n.z);
    out << " }\n";
  }
  if (!mesh.uvs.empty()) {
    out << " uv_vectors { " << mesh.uvs.size();
    for (const Vec2f& t : mesh.uvs) {
      std::snprintf(buffer, sizeof(buffer), ",\n<%.5g,%.5g>", t.x, t.y);
      out << buffer;
    }
    out << " }\n";
  }
  if (texture_per_face) out << " texture_list { TEXTURES }\n";
  // The mirrored z flips handedness, so the vertex order is reversed to keep the same winding.
  out << " face_indices { " << mesh.triangles.size();
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    if (texture_per_face) {
      std::snprintf(buffer, sizeof(buffer), ",\n<%u,%u,%u>,%d", t[0], t[2], t[1], face_texture[f]);
    } else {
      std::snprintf(buffer, sizeof(buffer), ",\n<%u,%u,%u>", t[0], t[2], t[1]);
    }
    out << buffer;
  }
  out << " }\n";
}

// Leaf colours rounded to 1/64 of each channel: one declared texture per distinct colour.
class LeafTextures {
 public:
  int index(const Vec3f& c) {
    const std::array<int, 3> key{static_cast<int>(std::lround(c.x * 64)), static_cast<int>(std::lround(c.y * 64)),
                                 static_cast<int>(std::lround(c.z * 64))};
    return index_.emplace(key, static_cast<int>(index_.size())).first->second;
  }
  // Double-sided and translucent: light through the back face (diffuse back amount).
  std::vector<std::string> textures() const {
    std::vector<std::string> out(index_.size());
    for (const auto& [key, i] : index_) {
      char buffer[160];
      std::snprintf(buffer, sizeof(buffer), "texture { pigment { rgb <%.4g,%.4g,%.4g> } finish { ambient 0 diffuse 0.65, 0.35 specular 0.04 } }",
                    key[0] / 64.0, key[1] / 64.0, key[2] / 64.0);
      out[static_cast<std::size_t>(i)] = buffer;
    }
    return out;
  }

 private:
  std::map<std::array<int, 3>, int> index_;
};

void write_leaves(std::ostream& out, const LeafGeometry& leaves) {
  LeafTextures textures;
  if (leaves.instances) {
    // Each prototype once; every leaf an object of it: POV-Ray parses and stores the mesh once.
    const io::Instances& s = *leaves.instances;
    std::vector<int> texture(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) texture[i] = textures.index(s.colors[i]);
    const std::vector<std::string> list = textures.textures();
    for (std::size_t t = 0; t < list.size(); ++t) out << "#declare Scatree_Leaf_Texture_" << t << " = " << list[t] << "\n";
    for (std::size_t p = 0; p < s.prototypes.size(); ++p) {
      out << "#declare Scatree_Leaf_" << p << " = ";
      write_mesh2(out, s.prototypes[p], false, {});
      out << " double_illuminate\n}\n";
    }
    out << "#declare Scatree_Leaves = union {\n";
    char buffer[384];
    for (std::size_t i = 0; i < s.size(); ++i) {
      // POV-Ray's z is mirrored (vec), so the matrix is S M S with S = diag(1, 1, -1); row vectors.
      const Mat44d m = io::instance_matrix(s, i);
      std::snprintf(buffer, sizeof(buffer),
                    "object { Scatree_Leaf_%u matrix <%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g> texture { "
                    "Scatree_Leaf_Texture_%d } }\n",
                    s.prototype[i], m[0][0], m[0][1], -m[0][2], m[1][0], m[1][1], -m[1][2], -m[2][0], -m[2][1], m[2][2], m[3][0],
                    m[3][1], -m[3][2], texture[i]);
      out << buffer;
    }
    out << "}\n";
    return;
  }
  const io::Mesh& mesh = *leaves.mesh;
  std::vector<int> face_texture;
  for (const auto& t : mesh.triangles) face_texture.push_back(textures.index(mesh.colors.empty() ? Vec3f(0.2f, 0.4f, 0.1f) : mesh.colors[t[0]]));
  const std::vector<std::string> list = textures.textures();
  std::ostringstream joined;
  joined << list.size();
  for (const std::string& t : list) joined << ",\n " << t;
  std::ostringstream body;
  write_mesh2(body, mesh, true, face_texture);
  std::string text = body.str();
  text.replace(text.find("TEXTURES"), 8, joined.str());
  out << "#declare Scatree_Leaves = " << text << " double_illuminate\n}\n";
}

}  // namespace

const std::vector<std::string>& bark_style_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& [name, sdl] : bark_styles()) n.push_back(name);
    return n;
  }();
  return names;
}

void bounding_sphere(const std::vector<const io::Mesh*>& meshes, Vec3d& centre, double& radius) {
  Vec3d lo(1e300), hi(-1e300);
  for (const io::Mesh* m : meshes) {
    if (!m) continue;
    for (const Vec3f& p : m->positions) {
      lo = Vec3d(std::min(lo.x, double(p.x)), std::min(lo.y, double(p.y)), std::min(lo.z, double(p.z)));
      hi = Vec3d(std::max(hi.x, double(p.x)), std::max(hi.y, double(p.y)), std::max(hi.z, double(p.z)));
    }
  }
  if (lo.x > hi.x) throw RuntimeError("nothing to frame: the meshes are empty");
  centre = (lo + hi) * 0.5;
  radius = std::max((hi - lo).length() * 0.5, 1e-6);
}

bool bounding_box(const std::vector<const io::Mesh*>& meshes, Vec3d& lo, Vec3d& hi) {
  lo = Vec3d(1e300), hi = Vec3d(-1e300);
  for (const io::Mesh* m : meshes) {
    if (!m) continue;
    for (const Vec3f& p : m->positions) {
      lo = Vec3d(std::min(lo.x, double(p.x)), std::min(lo.y, double(p.y)), std::min(lo.z, double(p.z)));
      hi = Vec3d(std::max(hi.x, double(p.x)), std::max(hi.y, double(p.y)), std::max(hi.z, double(p.z)));
    }
  }
  return lo.x <= hi.x;
}

namespace {
// The key light's direction (towards the light), shared by the scene and the ground's size.
const Vec3d kKeyDirection = Vec3d(0.6, 1.0, 0.5).normalized();
}  // namespace

namespace {

// The distance from the box's centre at which the camera of `frame` sees every corner of the box
// within `fill` of the frame's half-width and half-height.
double fit_distance(const Orbit& orbit, const Vec3d& lo, const Vec3d& hi, int frame, int first, int last, int width,
                    int height, double fill, double& horizontal_fov) {
  const Vec3d centre = (lo + hi) * 0.5;
  const double radius = std::max((hi - lo).length() * 0.5, 1e-6);
  // Start from the bounding sphere's distance (always far enough), then move in while every
  // corner stays inside the frame: the projection is monotone in the distance.
  Orbit sphere = orbit;
  sphere.margin = 1.0;
  Camera far = orbit_camera(sphere, centre, radius, frame, first, last, width, height);
  horizontal_fov = far.horizontal_fov;
  const Vec3d back = (far.position - centre).normalized();
  const Vec3d right = (Vec3d(0, 1, 0) % back).normalized();
  const Vec3d up = back % right;
  const double tx = std::tan(far.horizontal_fov * kPi / 360.0), ty = tx * height / width;
  auto fits = [&](double distance) {
    const Vec3d eye = centre + back * distance;
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3d p((corner & 1) ? hi.x : lo.x, (corner & 2) ? hi.y : lo.y, (corner & 4) ? hi.z : lo.z);
      const Vec3d d = p - eye;
      const double depth = -(d ^ back);
      if (depth <= 1e-9) return false;
      if (std::fabs((d ^ right) / depth) > fill * tx || std::fabs((d ^ up) / depth) > fill * ty) return false;
    }
    return true;
  };
  double near = 0.0, farthest = (far.position - centre).length() / fill;
  while (!fits(farthest)) farthest *= 2;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (near + farthest);
    (fits(mid) ? farthest : near) = mid;
  }
  return farthest;
}

}  // namespace

Camera framed_camera(const Orbit& orbit, const Vec3d& lo, const Vec3d& hi, int frame, int first, int last, int width,
                     int height, double fill, bool steady) {
  double hfov = 0;
  double distance = fit_distance(orbit, lo, hi, frame, first, last, width, height, fill, hfov);
  if (steady) {
    // One distance for the whole orbit: the farthest any of up to 361 evenly spread frames needs
    // (every frame of a shorter range), so the camera never zooms as it turns.
    const long long count = static_cast<long long>(last) - first + 1;
    const long long samples = std::min<long long>(count, 361);
    for (long long i = 0; i < samples; ++i) {
      const int f = samples == 1 ? first : static_cast<int>(first + (count - 1) * i / (samples - 1));
      double unused = 0;
      distance = std::max(distance, fit_distance(orbit, lo, hi, f, first, last, width, height, fill, unused));
    }
  }
  Orbit placed = orbit;
  placed.margin = 1.0;
  // orbit_camera puts the eye at radius / sin(fov / 2); give it the radius that lands at `distance`.
  const double h = hfov * kPi / 180.0;
  const double vfov = 2.0 * std::atan(std::tan(h / 2) * height / width);
  return orbit_camera(placed, (lo + hi) * 0.5, distance * std::sin(std::min(h, vfov) / 2), frame, first, last, width, height);
}

double ground_disc_radius(const Vec3d& lo, const Vec3d& hi, double ground_y) {
  const Vec3d centre((lo.x + hi.x) * 0.5, ground_y, (lo.z + hi.z) * 0.5);
  double reach = 0.0;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3d p((corner & 1) ? hi.x : lo.x, (corner & 2) ? hi.y : lo.y, (corner & 4) ? hi.z : lo.z);
    // Where the light's ray through the corner meets the ground, and the corner's footprint.
    const double t = std::max(0.0, (p.y - ground_y) / kKeyDirection.y);
    const Vec3d shadow = p - kKeyDirection * t;
    reach = std::max({reach, std::hypot(shadow.x - centre.x, shadow.z - centre.z), std::hypot(p.x - centre.x, p.z - centre.z)});
  }
  // The disc is opaque out to 65% of its radius and fades beyond.
  return std::max(reach, 1e-6) / 0.65;
}

Camera orbit_camera(const Orbit& orbit, const Vec3d& centre, double radius, int frame, int first, int last, int width, int height) {
  const int count = std::max(1, last - first + 1);
  const double turn = (orbit.start + orbit.degrees * static_cast<double>(frame - first) / count) * kPi / 180.0;
  const double elevation = orbit.elevation * kPi / 180.0;
  const double hfov = 2.0 * std::atan(18.0 / orbit.focal_length);
  const double vfov = 2.0 * std::atan(std::tan(hfov / 2) * height / width);
  const double distance = radius * orbit.margin / std::sin(std::min(hfov, vfov) / 2);
  Camera c;
  c.look_at = centre;
  c.position = centre + Vec3d(std::cos(elevation) * std::sin(turn), std::sin(elevation), std::cos(elevation) * std::cos(turn)) * distance;
  c.horizontal_fov = hfov * 180.0 / kPi;
  // Right-handed camera frame looking down -z.
  const Vec3d back = (c.position - c.look_at).normalized();
  const Vec3d right = (Vec3d(0, 1, 0) % back).normalized();
  const Vec3d up = back % right;
  Mat44d camera_to_world(right.x, right.y, right.z, 0, up.x, up.y, up.z, 0, back.x, back.y, back.z, 0, c.position.x, c.position.y,
                         c.position.z, 1);
  const Mat44d world_to_camera = camera_to_world.inverse();
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) c.world_to_camera[r][k] = static_cast<float>(world_to_camera[r][k]);
  return c;
}

bool LeafGeometry::empty() const {
  return (!instances || instances->size() == 0) && (!mesh || mesh->triangles.empty());
}

void grow_bounds(const LeafGeometry& leaves, Vec3d& lo, Vec3d& hi) {
  Vec3d a, b;
  const bool some = leaves.instances ? io::instances_bounds(*leaves.instances, a, b)
                                     : leaves.mesh && io::bounds_of(leaves.mesh->positions, a, b);
  if (some) {
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], a[k]), hi[k] = std::max(hi[k], b[k]);
  }
}

void write_geometry_include(const fs::path& path, const io::Mesh& bark, const LeafGeometry& leaves, const std::string& bark_style,
                            double uv_tile) {
  const auto style = bark_styles().find(bark_style);
  if (style == bark_styles().end()) {
    std::string all;
    for (const auto& n : bark_style_names()) all += (all.empty() ? "" : ", ") + n;
    throw RuntimeError("unknown bark '" + bark_style + "', expected one of " + all);
  }
  AtomicFile file(path);
  {
    std::ofstream out(file.temporary_path());
    out << "// scatree geometry: the bark and the leaves, shared by every frame's scene.\n";
    const bool uv = !bark.uvs.empty();
    char scale[64];
    std::snprintf(scale, sizeof(scale), "%.5g", uv ? 1.0 : uv_tile);
    out << "#declare Scatree_Bark_Texture = texture {" << (uv ? " uv_mapping" : "") << "\n" << style->second << "\n"
        << (uv ? "" : std::string("scale ") + scale + "\n") << "}\n";
    out << "#declare Scatree_Bark = ";
    write_mesh2(out, bark, false, {});
    out << " texture { Scatree_Bark_Texture }\n}\n";
    if (!leaves.empty()) write_leaves(out, leaves);
    if (!out.flush()) throw RuntimeError("cannot write " + path.string());
  }
  file.commit();
}

void write_frame_scene(const fs::path& path, const FrameScene& s, SceneRole role) {
  AtomicFile file(path);
  {
    std::ofstream out(file.temporary_path());
    out << frame_scene_text(s, role);
    if (!out.flush()) throw RuntimeError("cannot write " + path.string());
  }
  file.commit();
}

std::string frame_scene_text(const FrameScene& s, SceneRole role) {
  std::ostringstream out;
  {
    const Preset& p = preset(s.quality);
    char buffer[512];
    out << "#version 3.7;\n";
    char pretrace[64];
    std::snprintf(pretrace, sizeof(pretrace), "pretrace_start 0.08 pretrace_end %.3g", p.pretrace_end);
    // A strip loads the prepass's samples (+RFI): its own pretrace is one pass at the size of the
    // whole image (POV-Ray 3.7 always runs one), and always_sample off takes no new sample where
    // a loaded one fits.
    const bool strip = role == SceneRole::kStrip;
    std::snprintf(buffer, sizeof(buffer),
                  "global_settings { assumed_gamma 1.0 max_trace_level 8\n radiosity { count %d error_bound %.3g recursion_limit %d "
                  "%s nearest_count %d low_error_factor 0.5%s } }\n",
                  p.count, p.error_bound, 1, strip ? "pretrace_start 1 pretrace_end 1" : pretrace, p.nearest_count,
                  strip ? " always_sample off" : "");
    out << buffer;
    out << "#include \"" << s.include_name << "\"\n";
    // The sky: the background lights the scene through radiosity; +UA keeps it transparent.
    out << "background { rgbt <0.55,0.68,0.9,1> }\n";
    std::snprintf(buffer, sizeof(buffer), "camera { perspective location %s look_at %s right x*%d/%d angle %.6g }\n",
                  vec(s.camera.position).c_str(), vec(s.camera.look_at).c_str(), s.width, s.height, s.camera.horizontal_fov);
    out << buffer;
    // Key: an area light up and to one side, no jitter, so every run gives the same pixels.
    const Vec3d key = s.centre + kKeyDirection * (s.radius * 6);
    const double size = s.radius * 0.8;
    if (role == SceneRole::kPrepass) {
      // Radiosity rays see an area light as a point light at its centre: the same samples.
      std::snprintf(buffer, sizeof(buffer), "light_source { %s color rgb <1.25,1.2,1.1> }\n", vec(key).c_str());
    } else {
      std::snprintf(buffer, sizeof(buffer),
                    "light_source { %s color rgb <1.25,1.2,1.1> area_light <%.5g,0,0>, <0,0,%.5g>, %d, %d adaptive %d circular orient }\n",
                    vec(key).c_str(), size, size, p.light_samples, p.light_samples, p.light_adaptive);
    }
    out << buffer;
    out << "object { Scatree_Bark }\n";
    if (s.leaves) out << "object { Scatree_Leaves }\n";
    // The ground catches the tree's shadow on a disc that fades to transparent at its rim.
    if (s.ground) {
      std::snprintf(buffer, sizeof(buffer),
                    "disc { <0,0,0>, y, 1 pigment { spherical color_map { [0 rgbt <0.5,0.5,0.48,1>] [0.35 rgbt <0.5,0.5,0.48,0>] } }\n"
                    " finish { ambient 0 diffuse 0.85 } scale %.5g translate %s }\n",
                    s.ground_radius > 0 ? s.ground_radius : s.radius * 1.15, vec(s.centre.x, s.ground_y, s.centre.z).c_str());
      out << buffer;
    }
  }
  return out.str();
}

fs::path find_povray() {
  if (const char* explicit_path = std::getenv("SCATREE_POVRAY"); explicit_path && *explicit_path) {
    if (::access(explicit_path, X_OK) == 0) return explicit_path;
    throw RuntimeError(std::string("SCATREE_POVRAY is ") + explicit_path + ", which is not an executable program");
  }
  if (const char* path = std::getenv("PATH")) {
    std::stringstream folders(path);
    std::string folder;
    while (std::getline(folders, folder, ':')) {
      if (folder.empty()) continue;
      const fs::path candidate = fs::path(folder) / "povray";
      if (::access(candidate.c_str(), X_OK) == 0) return candidate;
    }
  }
  throw RuntimeError("POV-Ray is not installed (no povray on PATH): install the Debian package povray (apt-get install povray)");
}

std::vector<std::string> render_options(const FrameScene& s) {
  const Preset& p = preset(s.quality);
  return {"+FE", "+UA", "+W" + std::to_string(s.width), "+H" + std::to_string(s.height), "-D", "-J", "+WT1",
          p.aa, "+R" + std::to_string(p.aa_depth), "+AM2"};
}

const std::string& povray_version() {
  static const std::string version = [] {
    const fs::path program = find_povray();
    int pipe_fds[2];
    if (::pipe(pipe_fds) != 0) return std::string("unknown");
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], 1);
    posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], 2);
    posix_spawn_file_actions_addclose(&actions, pipe_fds[0]);
    std::string arg0 = program.string(), arg1 = "--version";
    char* argv[] = {arg0.data(), arg1.data(), nullptr};
    pid_t child = 0;
    const int spawned = posix_spawn(&child, program.c_str(), &actions, nullptr, argv, environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(pipe_fds[1]);
    std::string text;
    char buffer[4096];
    for (ssize_t n; spawned == 0 && (n = ::read(pipe_fds[0], buffer, sizeof(buffer))) != 0;) {
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) break;
      if (text.size() < 65536) text.append(buffer, static_cast<std::size_t>(n));
    }
    ::close(pipe_fds[0]);
    int status = 0;
    if (spawned == 0) {
      while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {
      }
    }
    const auto at = text.find("POV-Ray 3");
    return at == std::string::npos ? std::string("unknown") : text.substr(at, text.find('\n', at) - at);
  }();
  return version;
}

namespace {

// The last "Rendered N of M pixels" that POV-Ray printed, read as its console file grows.
class ProgressReader {
 public:
  explicit ProgressReader(std::string path) : path_(std::move(path)) {}
  bool read(std::uint64_t& done, std::uint64_t& total) {
    std::ifstream in(path_, std::ios::binary);
    if (!in) return false;
    in.seekg(static_cast<std::streamoff>(offset_));
    std::string chunk((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    offset_ += chunk.size();
    tail_ = tail_.substr(tail_.size() > 64 ? tail_.size() - 64 : 0) + chunk;
    bool found = false;
    for (std::size_t at = tail_.find("Rendered "); at != std::string::npos; at = tail_.find("Rendered ", at + 1)) {
      unsigned long long n = 0, m = 0;
      if (std::sscanf(tail_.c_str() + at, "Rendered %llu of %llu pixels", &n, &m) == 2) {
        done = n, total = m, found = true;
      }
    }
    return found;
  }

 private:
  std::string path_;
  std::uint64_t offset_ = 0;
  std::string tail_;
};

}  // namespace

int run_povray_process(const fs::path& folder, const std::vector<std::string>& options, const std::string& console,
                       const RenderProgress& progress, const std::atomic<bool>* cancel) {
  const fs::path program = find_povray();
  std::vector<std::string> args{program.string()};
  args.insert(args.end(), options.begin(), options.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, console.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  // posix_spawn has no chdir before glibc 2.29's _np extension; Debian 12 has glibc 2.36.
  posix_spawn_file_actions_addchdir_np(&actions, folder.c_str());
  // Its own process group, so a signal to scatree stops POV-Ray too (and nothing is orphaned).
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attributes, 0);
  throw_if_interrupted();
  pid_t child = 0;
  const int spawned = posix_spawn(&child, program.c_str(), &actions, &attributes, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  if (spawned != 0) throw RuntimeError("cannot start " + program.string() + ": " + std::strerror(spawned));
  const int slot = register_child_group(child);
  ProgressReader reader(console);
  int status = 0;
  bool cancelled = false;
  try {
    status = wait_for_child(child, [&] {
      if (cancel && !cancelled && cancel->load()) {
        ::kill(-child, SIGTERM);
        cancelled = true;
      }
      std::uint64_t done = 0, total = 0;
      if (progress && reader.read(done, total)) progress(done, total);
    });
  } catch (...) {
    unregister_child_group(slot);
    throw;
  }
  unregister_child_group(slot);
  return status;
}

namespace {

// A name for what one render writes beside its scene: short (any legal EXR name works) and
// unique among the renders running at once.
std::string unique_stem() {
  static std::atomic<unsigned> counter{0};
  return ".scatree-pov-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
}

// POV-Ray's last log and console lines, for an error message.
std::string povray_tail(const fs::path& log, const fs::path& console) {
  std::deque<std::string> last;
  for (const fs::path& file : {log, console}) {
    std::ifstream in(file);
    std::string line;
    while (std::getline(in, line)) {
      // Progress lines are carriage-return runs; keep what follows the last one.
      if (auto cr = line.rfind('\r'); cr != std::string::npos) line = line.substr(cr + 1);
      if (line.empty()) continue;
      last.push_back(line);
      if (last.size() > 12) last.pop_front();
    }
  }
  std::string text;
  for (const auto& l : last) text += "\n  povray: " + l;
  return text;
}

// One POV-Ray process in `folder` on the scene file `scene` (a name in it) into the EXR `output`
// (a name in it, a temporary file of the caller's), with `options` and its own log and console
// (temporary). Throws RuntimeError naming `what` with POV-Ray's last lines when it fails, and
// Interrupted on a signal.
void povray_pass(const fs::path& folder, const std::string& scene, const std::string& output, const std::vector<std::string>& options,
                 const std::string& what, const RenderProgress& progress, const std::atomic<bool>* cancel = nullptr) {
  const std::string stem = fs::path(output).stem().string();
  const fs::path log = folder / (stem + ".log");
  const std::string console = (folder / (stem + ".out")).string();
  // POV-Ray keeps <output>.pov-state for a continued render while it runs, and leaves it when stopped.
  TemporaryFile log_file(log.string()), console_file(console), state_file((folder / (stem + ".pov-state")).string());
  std::vector<std::string> all{"+I" + scene, "+O" + output};
  all.insert(all.end(), options.begin(), options.end());
  for (const std::string& option : {std::string("-GA"), "+GF" + log.filename().string(), "+GW" + log.filename().string()}) {
    all.push_back(option);
  }
  const int status = run_povray_process(folder, all, console, progress, cancel);
  std::error_code ec;
  if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0 && fs::exists(folder / output, ec))) {
    throw_if_interrupted();
    throw RuntimeError("POV-Ray failed on " + what +
                       (WIFEXITED(status) ? " (exit status " + std::to_string(WEXITSTATUS(status)) + ")" : " (killed by a signal)") +
                       povray_tail(log, console));
  }
}

// The strip path's version: bump it when the prepass, the strips or their assembly change what
// lands in the pixels, so that frames rendered before render again.
constexpr const char* kStripRecipe = "strips/2";

// The prepass renders at 1/divisor of the frame's size, at most the preset's prepass width wide
// and at most a quarter: its samples are placed in the world, and pretrace_start/end are
// fractions of the image, so they come out as dense at any size; the smaller image only takes
// fewer samples of its own where the pretrace left none, and the strips take those (in parallel).
int prepass_divisor(const FrameScene& s) {
  const int widest = preset(s.quality).prepass_width;
  const int base = s.width >= 640 ? 4 : s.width >= 320 ? 2 : 1;
  return std::max(base, (s.width + widest - 1) / widest);
}

std::vector<std::string> prepass_options(const FrameScene& s, const std::string& samples_file) {
  const int divisor = prepass_divisor(s);
  // -A: no antialiasing; -RVP: the pretrace skips the lighting its samples do not use.
  return {"+FE", "+UA", "+W" + std::to_string((s.width + divisor - 1) / divisor), "+H" + std::to_string((s.height + divisor - 1) / divisor),
          "-D", "-J", "+WT1", "-A", "-RVP", "+RFO", "Radiosity_File_Name=" + samples_file};
}

std::vector<std::string> strip_options(const FrameScene& s, const std::string& samples_file) {
  std::vector<std::string> options = render_options(s);
  options.push_back("+RFI");
  options.push_back("Radiosity_File_Name=" + samples_file);
  return options;
}

// Where each sample of a POV-Ray radiosity file ("C<depth>\tx\ty\tz\t..." per sample, in POV-Ray's
// mirrored coordinates) lands on the frame: the count per image row.
std::vector<double> samples_per_row(const fs::path& samples, const FrameScene& s) {
  std::vector<double> rows(static_cast<std::size_t>(s.height), 0.0);
  const Vec3d forward = (s.camera.look_at - s.camera.position).normalized();
  Vec3d up = Vec3d(0, 1, 0) - forward * forward.y;
  if (up.length() < 1e-9) return rows;
  up = up.normalized();
  // POV-Ray's camera: `right` is width/height long, `up` 1, and the direction as long as makes
  // the horizontal angle; a point's row follows from its height over its depth.
  const double pixels_per_unit = s.width / (2.0 * std::tan(s.camera.horizontal_fov * kPi / 360.0));
  std::ifstream in(samples);
  std::string line;
  while (std::getline(in, line)) {
    if (line.size() < 2 || line[0] != 'C') continue;
    const char* p = line.c_str() + 2;
    char* next = nullptr;
    double v[3];
    bool ok = true;
    for (double& c : v) {
      c = std::strtod(p, &next);
      ok = ok && next != p;
      p = next;
    }
    if (!ok) continue;
    const Vec3d d = Vec3d(v[0], v[1], -v[2]) - s.camera.position;
    const double depth = d.dot(forward);
    if (depth <= 0) continue;
    const double row = s.height * 0.5 - d.dot(up) / depth * pixels_per_unit;
    if (row >= 0 && row < s.height) rows[static_cast<std::size_t>(row)] += 1.0;
  }
  return rows;
}

// The work of each row of the frame, estimated from the prepass: a strip's time goes mostly to
// the radiosity samples it takes where none of the prepass's fits, which are where the prepass
// took its own (many on leaves and twigs, few on the ground), then to antialiasing and shadow
// edges. Fitted on the default scene's final frame at 640x360 in 8 and 4 strips: 0.037 s a
// prepass sample and 0.0014 s an edge pixel of the quarter-size prepass image (its luminance
// or alpha 0.1 off a neighbour's). Deterministic, as the prepass is.
std::vector<double> row_costs(const fs::path& samples, const Image& prepass, const FrameScene& s) {
  std::vector<double> cost = samples_per_row(samples, s);
  const int divisor = prepass_divisor(s);
  auto value = [&](int x, int y) {
    const float* p = prepass.at(x, y);
    return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2] + p[3];
  };
  std::vector<double> edges(static_cast<std::size_t>(std::max(0, prepass.height)), 0.0);
  for (int y = 0; y < prepass.height; ++y)
    for (int x = 0; x < prepass.width; ++x) {
      double most = 0.0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if (nx >= 0 && ny >= 0 && nx < prepass.width && ny < prepass.height) most = std::max(most, std::fabs(value(nx, ny) - value(x, y)));
        }
      if (most > 0.1) edges[static_cast<std::size_t>(y)] += 1.0;
    }
  for (int y = 0; y < s.height; ++y) {
    const int py = std::min(prepass.height - 1, static_cast<int>(static_cast<long long>(y) * prepass.height / s.height));
    const double edge = py >= 0 ? edges[static_cast<std::size_t>(py)] * divisor / 4.0 : 0.0;
    cost[static_cast<std::size_t>(y)] = cost[static_cast<std::size_t>(y)] + 0.04 * edge + 0.0005 * s.width;
  }
  return cost;
}

// The first row of each band after the first, and the height: `count` bands of about equal cost,
// each at least `min_rows` high.
std::vector<int> band_ends(const std::vector<double>& cost, int count, int min_rows) {
  const int height = static_cast<int>(cost.size());
  double total = 0.0;
  for (double c : cost) total += c;
  std::vector<int> ends;
  double sum = 0.0;
  int row = 0;
  for (int band = 1; band < count; ++band) {
    const int first = ends.empty() ? 0 : ends.back();
    const int lowest = first + min_rows, highest = height - (count - band) * min_rows;
    while (row < height && (row < lowest || sum + cost[static_cast<std::size_t>(row)] * 0.5 < total * band / count) && row < highest) {
      sum += cost[static_cast<std::size_t>(row)];
      ++row;
    }
    ends.push_back(row);
  }
  ends.push_back(height);
  return ends;
}

// POV-Ray processes that strips may add to the frames rendering: as many run as --threads allows
// (tbb's parallelism), counting one for each frame rendering (its own, which --jobs allows).
class StripSlots {
 public:
  static StripSlots& get() {
    static StripSlots slots;
    return slots;
  }
  void frame_begins() {
    std::lock_guard<std::mutex> lock(mutex_);
    ++frames_;
  }
  void frame_ends() {
    std::lock_guard<std::mutex> lock(mutex_);
    --frames_;
  }
  bool try_borrow() {
    const int limit = static_cast<int>(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
    std::lock_guard<std::mutex> lock(mutex_);
    if (frames_ + borrowed_ >= std::max(1, limit)) return false;
    ++borrowed_;
    return true;
  }
  void give_back() {
    std::lock_guard<std::mutex> lock(mutex_);
    --borrowed_;
  }

 private:
  std::mutex mutex_;
  int frames_ = 0, borrowed_ = 0;
};

}  // namespace

int auto_strip_count(const std::string& quality, int width, int height) {
  (void)width;
  // A preview's radiosity is cheap, so a second parse of the scene pays off only on a big frame:
  // one strip per 360 rows (720 rows: 2). A final frame: one per 180 rows (720 rows: 4; two bands
  // per core even out what the cost estimate gets wrong: in 2 strips, 1280x720 final's took 186
  // and 278 CPU seconds).
  if (quality != "final") return std::clamp(height / 360, 1, 8);
  return std::clamp(height / 180, 1, 8);
}

int effective_strip_count(int strips, int height) { return std::clamp(strips, 1, std::max(1, height / 8)); }

std::vector<std::string> strip_recipe(const FrameScene& s) {
  const int strips = effective_strip_count(s.strips, s.height);
  if (strips <= 1) return {};
  std::vector<std::string> recipe{kStripRecipe, std::to_string(strips), frame_scene_text(s, SceneRole::kPrepass),
                                  frame_scene_text(s, SceneRole::kStrip)};
  for (const std::string& option : prepass_options(s, "")) recipe.push_back(option);
  for (const std::string& option : strip_options(s, "")) recipe.push_back(option);
  return recipe;
}

void run_povray(const fs::path& pov, const fs::path& exr, const FrameScene& s, const ExrHeader& header,
                const RenderProgress& progress) {
  if (effective_strip_count(s.strips, s.height) > 1) {
    render_strips(pov, exr, s, header, effective_strip_count(s.strips, s.height), progress);
    return;
  }
  const fs::path folder = pov.parent_path().empty() ? fs::path(".") : pov.parent_path();
  // POV-Ray writes into a temporary name beside the scene; scatree writes the final EXR.
  const std::string stem = unique_stem();
  const fs::path rendered = folder / (stem + ".exr");
  // Everything POV-Ray writes is temporary: a signal or an error removes it.
  TemporaryFile rendered_file(rendered.string());
  povray_pass(folder, pov.filename().string(), rendered.filename().string(), render_options(s), pov.string(), progress);
  ExrHeader own;
  const Image image = read_exr(rendered, &own);
  merge_exr_header(own, header);
  write_exr(exr, image, own);
}

void render_strips(const fs::path& pov, const fs::path& exr, const FrameScene& s, const ExrHeader& header, int strips,
                   const RenderProgress& progress) {
  const fs::path folder = pov.parent_path().empty() ? fs::path(".") : pov.parent_path();
  strips = std::clamp(strips, 1, std::max(1, s.height));
  const std::string stem = unique_stem();
  // Everything written here is temporary: a signal or an error removes it.
  std::vector<std::unique_ptr<TemporaryFile>> temporary;
  auto temporary_name = [&](const std::string& suffix) {
    temporary.push_back(std::make_unique<TemporaryFile>((folder / (stem + suffix)).string()));
    return stem + suffix;
  };
  const std::string samples = temporary_name(".rad");
  const std::string prepass_scene = temporary_name("-p.pov"), prepass_output = temporary_name("-p.exr");
  const std::string strip_scene = temporary_name("-s.pov");
  write_frame_scene(folder / prepass_scene, s, SceneRole::kPrepass);
  write_frame_scene(folder / strip_scene, s, SceneRole::kStrip);

  StripSlots& slots = StripSlots::get();
  slots.frame_begins();
  struct FrameEnds {
    StripSlots& slots;
    ~FrameEnds() { slots.frame_ends(); }
  } frame_ends{slots};

  // The prepass, in the frame's own process slot.
  const std::vector<std::string> prepass = prepass_options(s, samples);
  const std::uint64_t prepass_pixels =
      static_cast<std::uint64_t>(std::stoi(prepass[2].substr(2))) * static_cast<std::uint64_t>(std::stoi(prepass[3].substr(2)));
  const std::uint64_t total = prepass_pixels + static_cast<std::uint64_t>(s.width) * static_cast<std::uint64_t>(s.height);
  povray_pass(folder, prepass_scene, prepass_output, prepass, pov.string() + " (radiosity prepass)",
              [&](std::uint64_t done, std::uint64_t) {
                if (progress) progress(std::min(done, prepass_pixels), total);
              });
  std::error_code ec;
  if (!fs::exists(folder / samples, ec)) {
    throw RuntimeError("POV-Ray's radiosity prepass on " + pov.string() + " saved no samples (" + (folder / samples).string() + ")");
  }
  // The strips only read the samples: a POV-Ray that wrote them would change them under the others.
  fs::permissions(folder / samples, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read, ec);

  // The bands.
  const std::vector<double> cost = row_costs(folder / samples, read_exr(folder / prepass_output), s);
  const std::vector<int> ends = band_ends(cost, strips, std::max(1, std::min(8, s.height / strips)));
  struct Strip {
    int first = 0, end = 0;
    double cost = 0.0;
    std::string output;
    std::atomic<std::uint64_t> done{0};
  };
  std::vector<std::unique_ptr<Strip>> bands;
  int band_first = 0;
  for (int end : ends) {
    auto band = std::make_unique<Strip>();
    band->first = band_first, band->end = end;
    for (int y = band_first; y < end; ++y) band->cost += cost[static_cast<std::size_t>(y)];
    band->output = temporary_name("-" + std::to_string(bands.size()) + ".exr");
    bands.push_back(std::move(band));
    band_first = end;
  }
  // The costliest first, so that the last to finish are small.
  std::vector<std::size_t> order(bands.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return bands[a]->cost > bands[b]->cost; });

  const std::vector<std::string> strip_base = strip_options(s, samples);
  std::mutex mutex;
  std::condition_variable changed;
  std::atomic<bool> cancel{false};
  std::exception_ptr failure;
  bool own_slot_free = true;
  int running = 0;
  std::vector<std::thread> threads;
  // However this ends, every strip is stopped and waited for before its files go.
  struct JoinAll {
    std::vector<std::thread>& threads;
    std::atomic<bool>& cancel;
    ~JoinAll() {
      for (auto& thread : threads) {
        if (!thread.joinable()) continue;
        cancel.store(true);
        thread.join();
      }
    }
  } join_all{threads, cancel};
  std::size_t next = 0;
  auto report = [&] {
    if (!progress) return;
    std::uint64_t done = prepass_pixels;
    for (const auto& band : bands) done += band->done.load();
    try {
      progress(std::min(done, total), total);
    } catch (...) {  // Interrupted, from the progress line: the strips see the signal themselves
      std::lock_guard<std::mutex> guard(mutex);
      if (!failure) failure = std::current_exception();
      cancel.store(true);
    }
  };
  {
    std::unique_lock<std::mutex> lock(mutex);
    for (;;) {
      while (!failure && !interrupted() && next < order.size()) {
        bool borrowed = false;
        if (own_slot_free) {
          own_slot_free = false;
        } else if (slots.try_borrow()) {
          borrowed = true;
        } else {
          break;
        }
        Strip& band = *bands[order[next]];
        const std::size_t index = order[next++];
        ++running;
        std::vector<std::string> options = strip_base;
        options.push_back("+SR" + std::to_string(band.first + 1));
        options.push_back("+ER" + std::to_string(band.end));
        const std::string what = pov.string() + " (strip " + std::to_string(index + 1) + " of " + std::to_string(bands.size()) + ", rows " +
                                 std::to_string(band.first) + "-" + std::to_string(band.end - 1) + ")";
        threads.emplace_back([&, options = std::move(options), what, borrowed, band_ptr = &band] {
          std::exception_ptr error;
          try {
            povray_pass(folder, strip_scene, band_ptr->output, options, what,
                        [band_ptr](std::uint64_t done, std::uint64_t) { band_ptr->done.store(done); }, &cancel);
          } catch (...) {
            error = std::current_exception();
          }
          if (borrowed) slots.give_back();
          {
            std::lock_guard<std::mutex> guard(mutex);
            --running;
            if (!borrowed) own_slot_free = true;
            if (error && !failure) {
              failure = error;
              cancel.store(true);  // the other strips stop: the frame has failed
            }
          }
          changed.notify_all();
        });
      }
      if (running == 0 && (failure || interrupted() || next >= order.size())) break;
      // Also wakes to feed the progress line and to borrow a process slot another frame freed.
      changed.wait_for(lock, std::chrono::milliseconds(100));
      lock.unlock();
      report();
      lock.lock();
    }
  }
  for (auto& thread : threads) thread.join();
  throw_if_interrupted();
  if (failure) std::rethrow_exception(failure);
  report();
  if (failure) std::rethrow_exception(failure);

  // The bands' rows, each from its own process's full-size image.
  Image image(s.width, s.height);
  ExrHeader own;
  std::string rows;
  for (std::size_t i = 0; i < bands.size(); ++i) {
    const Strip& band = *bands[i];
    const Image part = read_exr(folder / band.output, i == 0 ? &own : nullptr);
    if (part.width != s.width || part.height != s.height) {
      throw RuntimeError("POV-Ray wrote strip " + std::to_string(i + 1) + " of " + pov.string() + " at " + std::to_string(part.width) + "x" +
                         std::to_string(part.height) + ", not " + std::to_string(s.width) + "x" + std::to_string(s.height));
    }
    std::copy(part.rgba.begin() + static_cast<std::ptrdiff_t>(band.first) * s.width * 4,
              part.rgba.begin() + static_cast<std::ptrdiff_t>(band.end) * s.width * 4,
              image.rgba.begin() + static_cast<std::ptrdiff_t>(band.first) * s.width * 4);
    rows += (rows.empty() ? "" : ",") + std::to_string(band.first) + "-" + std::to_string(band.end - 1);
  }
  merge_exr_header(own, header);
  own.strings["scatree:strips"] = rows;
  write_exr(exr, image, own);
}

}  // namespace scatree::render
