#include "volume/level_set_to_mesh.h"

#include <algorithm>
#include <cmath>
#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/interrupt.h"
#include "volume/distance_sampler.h"
#include "volume/level_set_grid.h"

namespace scatree::volume {

namespace {

using Points = std::vector<openvdb::Vec3s>;
using Triangles = std::vector<openvdb::Vec3I>;
using Quads = std::vector<openvdb::Vec4I>;

// OpenVDB winds its faces clockwise seen from outside; scatree's meshes go counter-clockwise.
// Quads are split along their shorter diagonal.
void append_triangle(const openvdb::Vec3I& t, io::Mesh& mesh) { mesh.triangles.push_back({t[0], t[2], t[1]}); }
void append_quad(const openvdb::Vec4I& q, io::Mesh& mesh) {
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

}  // namespace

io::Mesh level_set_to_mesh(const LevelSet& level_set, const MeshingSettings& settings) {
  ensure_openvdb();
  const auto grid = grid_of(level_set);
  Points points;
  Triangles triangles;
  Quads quads;
  openvdb::tools::volumeToMesh(*grid, points, triangles, quads, settings.isovalue, settings.adaptivity, true);
  if (points.empty()) throw RuntimeError("the level set has no surface at isovalue " + std::to_string(settings.isovalue));
  io::Mesh mesh;
  mesh.positions.reserve(points.size());
  for (const auto& p : points) mesh.positions.emplace_back(p.x(), p.y(), p.z());
  mesh.triangles.reserve(triangles.size() + 2 * quads.size());
  for (const auto& t : triangles) append_triangle(t, mesh);
  for (const auto& q : quads) append_quad(q, mesh);
  relax_on_surface(level_set, mesh, settings.relax, settings.isovalue);
  set_normals_from_gradient(level_set, mesh);
  return mesh;
}

std::vector<SurfaceTile> surface_tiles(const LevelSet& level_set, int tile_voxels, double isovalue) {
  ensure_openvdb();
  if (tile_voxels <= 0 || tile_voxels % 8 != 0) throw RuntimeError("a mesh tile is a multiple of 8 voxels a side, not " + std::to_string(tile_voxels));
  const auto grid = grid_of(level_set);
  using Leaf = openvdb::FloatTree::LeafNodeType;
  std::vector<const Leaf*> leaves;
  leaves.reserve(grid->tree().leafCount());
  for (auto it = grid->tree().cbeginLeaf(); it; ++it) leaves.push_back(it.getLeaf());
  const float iso = static_cast<float>(isovalue);
  auto tile_of = [&](int v) { return static_cast<int>(std::floor(static_cast<double>(v) / tile_voxels)); };
  // Per leaf: the voxel edges (to +x, +y, +z) the surface crosses, which volumeToMesh turns into a
  // quad each at adaptivity 0.
  std::vector<std::uint32_t> crossings(leaves.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves.size(), 64), [&](const auto& range) {
    openvdb::tree::ValueAccessor<const openvdb::FloatTree, false> accessor(grid->tree());
    for (std::size_t l = range.begin(); l != range.end(); ++l) {
      const Leaf& leaf = *leaves[l];
      const float* a = leaf.buffer().data();
      // The next leaf along each axis, or the value of the tile there.
      const float* next[3];
      float beyond[3];
      for (int axis = 0; axis < 3; ++axis) {
        openvdb::Coord o = leaf.origin();
        o[axis] += static_cast<int>(Leaf::DIM);
        const Leaf* n = accessor.probeConstLeaf(o);
        next[axis] = n ? n->buffer().data() : nullptr;
        beyond[axis] = n ? 0.0f : accessor.getValue(o);
      }
      std::uint32_t count = 0;
      for (int x = 0; x < 8; ++x) {
        for (int y = 0; y < 8; ++y) {
          for (int z = 0; z < 8; ++z) {
            const int i = (x << 6) | (y << 3) | z;
            const bool inside = a[i] < iso;
            const float vx = x < 7 ? a[i + 64] : next[0] ? next[0][i - 448] : beyond[0];
            const float vy = y < 7 ? a[i + 8] : next[1] ? next[1][i - 56] : beyond[1];
            const float vz = z < 7 ? a[i + 1] : next[2] ? next[2][i - 7] : beyond[2];
            count += ((vx < iso) != inside) + ((vy < iso) != inside) + ((vz < iso) != inside);
          }
        }
      }
      crossings[l] = count;
    }
  });
  // (z, y, x, crossings) for each leaf's own cube, and for the cubes within two voxels of it with
  // none: sorted and summed, the cubes in z, y, x order.
  std::vector<std::pair<TileCoord, std::uint64_t>> entries;
  entries.reserve(leaves.size() + leaves.size() / 8);
  for (std::size_t l = 0; l < leaves.size(); ++l) {
    const openvdb::Coord o = leaves[l]->origin();
    // A polygon's centroid is within a voxel and a half of a voxel the surface crosses.
    TileCoord first{}, last{};
    for (int axis = 0; axis < 3; ++axis) {
      first[axis] = tile_of(o[axis] - 2);
      last[axis] = tile_of(o[axis] + static_cast<int>(Leaf::DIM) + 1);
    }
    const TileCoord own{tile_of(o[2]), tile_of(o[1]), tile_of(o[0])};
    entries.push_back({own, crossings[l]});
    if (first == last) continue;  // well inside its own cube
    for (int z = first[2]; z <= last[2]; ++z) {
      for (int y = first[1]; y <= last[1]; ++y) {
        for (int x = first[0]; x <= last[0]; ++x) {
          if (TileCoord{z, y, x} != own) entries.push_back({{z, y, x}, 0});
        }
      }
    }
  }
  std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<SurfaceTile> tiles;
  for (const auto& [zyx, count] : entries) {
    const TileCoord tile{zyx[2], zyx[1], zyx[0]};
    if (tiles.empty() || tiles.back().tile != tile) tiles.push_back({tile, 0});
    tiles.back().crossing_edges += count;
  }
  return tiles;
}

TilePatch mesh_tile(const LevelSet& level_set, const TileCoord& tile, int tile_voxels, int margin,
                    const MeshingSettings& settings) {
  ensure_openvdb();
  const auto grid = grid_of(level_set);
  using Leaf = openvdb::FloatTree::LeafNodeType;
  const openvdb::Coord lo(tile[0] * tile_voxels, tile[1] * tile_voxels, tile[2] * tile_voxels);
  const openvdb::Coord hi = lo + openvdb::Coord(tile_voxels);  // exclusive
  // The voxels a polygon near the grown cube depends on: its cells' corners, a voxel or two away;
  // with adaptivity, the leaf its merged cells belong to and that leaf's neighbours.
  const int reach = margin + (settings.adaptivity > 0 ? 18 : 3);
  const int copy = (reach + 7) / 8 * 8;
  // Leaves are copied whole, and the tiles between them keep their values, so inside stays inside.
  const openvdb::FloatGrid::Ptr sub = grid->copyWithNewTree();
  {
    openvdb::tree::ValueAccessor<const openvdb::FloatTree> from(grid->tree());
    openvdb::tree::ValueAccessor<openvdb::FloatTree> to(sub->tree());
    const float background = grid->background();
    // Within the leaves' bounds: inside is enclosed by leaves, and outside them is background, so
    // a tile far larger than the grid costs no more than the grid.
    openvdb::CoordBBox leaves;
    if (!grid->tree().evalLeafBoundingBox(leaves)) return {};
    const openvdb::Coord first = openvdb::Coord::maxComponent(lo - openvdb::Coord(copy), leaves.min());
    const openvdb::Coord end = openvdb::Coord::minComponent(hi + openvdb::Coord(copy), leaves.max() + openvdb::Coord(1));
    for (int z = first.z(); z < end.z(); z += 8) {
      for (int y = first.y(); y < end.y(); y += 8) {
        for (int x = first.x(); x < end.x(); x += 8) {
          const openvdb::Coord o(x, y, z);
          if (const Leaf* leaf = from.probeConstLeaf(o)) {
            to.addLeaf(new Leaf(*leaf));
          } else {
            float value;
            const bool on = from.probeValue(o, value);
            if (on || value != background) to.addTile(1, o, value, on);
          }
        }
      }
    }
  }
  TilePatch patch;
  if (sub->tree().leafCount() == 0) return patch;
  Points points;
  Triangles triangles;
  Quads quads;
  openvdb::tools::volumeToMesh(*sub, points, triangles, quads, settings.isovalue, settings.adaptivity, true);

  // Which polygons: by their centroid in index space, a function of their corners' bits alone, so
  // every tile that makes a polygon places it in the same cube.
  const openvdb::Coord grown_lo = lo - openvdb::Coord(margin), grown_hi = hi + openvdb::Coord(margin);
  enum : std::uint8_t { kOut = 0, kAround = 1, kOwned = 2 };
  auto place = [&](const auto& polygon, int corners) -> std::uint8_t {
    openvdb::Vec3d centroid(0.0);
    for (int k = 0; k < corners; ++k) centroid += openvdb::Vec3d(points[polygon[k]]);
    const openvdb::Vec3d index = sub->worldToIndex(centroid / corners);
    bool owned = true;
    for (int axis = 0; axis < 3; ++axis) {
      const double c = std::floor(index[axis]);
      if (c < grown_lo[axis] || c >= grown_hi[axis]) return kOut;
      owned = owned && c >= lo[axis] && c < hi[axis];
    }
    return owned ? kOwned : kAround;
  };
  std::vector<std::uint8_t> triangle_place(triangles.size()), quad_place(quads.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, triangles.size(), 4096), [&](const auto& range) {
    for (std::size_t f = range.begin(); f != range.end(); ++f) triangle_place[f] = place(triangles[f], 3);
  });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, quads.size(), 4096), [&](const auto& range) {
    for (std::size_t f = range.begin(); f != range.end(); ++f) quad_place[f] = place(quads[f], 4);
  });

  // The vertices the kept polygons use, in volumeToMesh's order.
  std::vector<std::uint32_t> remap(points.size(), UINT32_MAX);
  auto use = [&](const auto& polygon, int corners) {
    for (int k = 0; k < corners; ++k) remap[polygon[k]] = 0;
  };
  for (std::size_t f = 0; f < triangles.size(); ++f) if (triangle_place[f] != kOut) use(triangles[f], 3);
  for (std::size_t f = 0; f < quads.size(); ++f) if (quad_place[f] != kOut) use(quads[f], 4);
  io::Mesh& mesh = patch.mesh;
  for (std::size_t v = 0; v < points.size(); ++v) {
    if (remap[v] == UINT32_MAX) continue;
    remap[v] = static_cast<std::uint32_t>(mesh.positions.size());
    mesh.positions.emplace_back(points[v].x(), points[v].y(), points[v].z());
  }
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    if (triangle_place[f] == kOut) continue;
    const auto& t = triangles[f];
    append_triangle(openvdb::Vec3I(remap[t[0]], remap[t[1]], remap[t[2]]), mesh);
    patch.owned.push_back(triangle_place[f] == kOwned);
  }
  for (std::size_t f = 0; f < quads.size(); ++f) {
    if (quad_place[f] == kOut) continue;
    const auto& q = quads[f];
    append_quad(openvdb::Vec4I(remap[q[0]], remap[q[1]], remap[q[2]], remap[q[3]]), mesh);
    patch.owned.resize(mesh.triangles.size(), quad_place[f] == kOwned);
  }
  return patch;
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
      DistanceProbe probe(sampler);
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
          Vec3d g;
          const double d = probe.distance_and_gradient(p, g);
          const double length = g.length();
          if (!(length > 0.5)) break;
          const double move = std::clamp(d - isovalue, -voxel, voxel);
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
    DistanceProbe probe(sampler);
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      Vec3d g;
      probe.distance_and_gradient(Vec3d(mesh.positions[i]), g);
      mesh.normals[i] = g.length() > 0 ? Vec3f(g.normalized()) : Vec3f(0, 1, 0);
    }
  });
}

}  // namespace scatree::volume
