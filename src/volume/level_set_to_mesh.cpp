#include "volume/level_set_to_mesh.h"

#include <algorithm>
#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/interrupt.h"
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
  relax_on_surface(level_set, mesh, settings.relax, settings.isovalue);
  set_normals_from_gradient(level_set, mesh);
  return mesh;
}

void relax_on_surface(const LevelSet& level_set, io::Mesh& mesh, int iterations, double isovalue) {
  if (iterations <= 0 || mesh.positions.empty()) return;
  const std::size_t n = mesh.positions.size();
  // Neighbours in compressed rows; an edge is seen from both of its faces, so each neighbour
  // appears twice, which weights them all alike.
  std::vector<std::uint32_t> start(n + 1, 0), neighbour;
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) start[t[k] + 1] += 2;
  }
  for (std::size_t v = 0; v < n; ++v) start[v + 1] += start[v];
  neighbour.resize(start[n]);
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      neighbour[fill[t[k]]++] = t[(k + 1) % 3];
      neighbour[fill[t[k]]++] = t[(k + 2) % 3];
    }
  }
  const DistanceSampler sampler(level_set);
  const double voxel = sampler.voxel_size();
  std::vector<Vec3f> next(n);
  for (int it = 0; it < iterations; ++it) {
    throw_if_interrupted();
    // Jacobi steps (every vertex reads the old positions), so threads cannot change the result.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& range) {
      for (std::size_t v = range.begin(); v != range.end(); ++v) {
        Vec3d p(mesh.positions[v]);
        if (start[v + 1] > start[v]) {
          Vec3d centroid(0.0);
          for (std::uint32_t k = start[v]; k < start[v + 1]; ++k) centroid += Vec3d(mesh.positions[neighbour[k]]);
          centroid /= static_cast<double>(start[v + 1] - start[v]);
          p += (centroid - p) * 0.5;
        }
        // Back onto the surface: two steps along the unit gradient by the distance (a signed
        // distance field has |gradient| 1). Where the gradient is weak (near a medial axis or in a
        // twig one or two voxels thick) the direction means nothing: stay at the smoothed point.
        // No step goes beyond a voxel, so no vertex can leave its neighbourhood.
        for (int step = 0; step < 2; ++step) {
          const Vec3d g = sampler.gradient(p);
          const double length = g.length();
          if (!(length > 0.5)) break;
          const double move = std::clamp(sampler.distance(p) - isovalue, -voxel, voxel);
          p -= g * (move / length);
        }
        next[v] = Vec3f(p);
      }
    });
    mesh.positions.swap(next);
  }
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
