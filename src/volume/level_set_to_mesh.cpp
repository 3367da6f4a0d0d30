#include "volume/level_set_to_mesh.h"

#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "volume/distance_sampler.h"
#include "volume/level_set_grid.h"

namespace scatree::volume {

io::Mesh level_set_to_mesh(const LevelSet& level_set, const MeshingSettings& settings) {
  ensure_openvdb();
  const auto grid = grid_of(level_set);
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*grid, points, triangles, quads, settings.isovalue, settings.adaptivity, true);
  if (points.empty()) throw RuntimeError("the level set has no surface at isovalue " + std::to_string(settings.isovalue));
  io::Mesh mesh;
  mesh.positions.reserve(points.size());
  for (const auto& p : points) mesh.positions.emplace_back(p.x(), p.y(), p.z());
  // OpenVDB winds its faces clockwise seen from outside; scatree's meshes go counter-clockwise.
  mesh.triangles.reserve(triangles.size() + 2 * quads.size());
  for (const auto& t : triangles) mesh.triangles.push_back({t[0], t[2], t[1]});
  for (const auto& q : quads) {
    const double d02 = (mesh.positions[q[0]] - mesh.positions[q[2]]).length2();
    const double d13 = (mesh.positions[q[1]] - mesh.positions[q[3]]).length2();
    if (d02 <= d13) {
      mesh.triangles.push_back({q[0], q[2], q[1]});
      mesh.triangles.push_back({q[0], q[3], q[2]});
    } else {
      mesh.triangles.push_back({q[0], q[3], q[1]});
      mesh.triangles.push_back({q[1], q[3], q[2]});
    }
  }
  set_normals_from_gradient(level_set, mesh);
  return mesh;
}

void set_normals_from_gradient(const LevelSet& level_set, io::Mesh& mesh) {
  const DistanceSampler sampler(level_set);
  mesh.normals.resize(mesh.positions.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.positions.size(), 4096), [&](const auto& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const Vec3d g = sampler.gradient(Vec3d(mesh.positions[i]));
      mesh.normals[i] = g.length() > 0 ? Vec3f(g.normalized()) : Vec3f(0, 1, 0);
    }
  });
}

}  // namespace scatree::volume
