#include "volume/mesh_to_volume.h"

#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tree/LeafManager.h>

#include <cmath>

#include "core/error.h"
#include "core/interrupt.h"
#include "volume/level_set_grid.h"
#include "volume/winding.h"

namespace scatree::volume {
namespace {

openvdb::FloatGrid::Ptr unsigned_distance(const io::Mesh& mesh, const openvdb::math::Transform& xform, float band) {
  std::vector<openvdb::Vec3s> points(mesh.positions.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3f& p = mesh.positions[i];
    points[i] = xform.worldToIndex(openvdb::Vec3d(p.x, p.y, p.z));
  }
  std::vector<openvdb::Vec3I> triangles(mesh.triangles.size());
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    triangles[f] = openvdb::Vec3I(mesh.triangles[f][0], mesh.triangles[f][1], mesh.triangles[f][2]);
  }
  InterruptCheck check;
  // The mesh is handed over in index space, so the distance comes out in voxels.
  auto grid = openvdb::tools::meshToUnsignedDistanceField<openvdb::FloatGrid>(
      check, *openvdb::math::Transform::createLinearTransform(1.0), points, triangles, {}, band);
  throw_if_interrupted();
  return grid;
}

}  // namespace

LevelSet mesh_to_level_set(const io::Mesh& mesh, const MeshToVolumeSettings& settings, MeshToVolumeReport* report) {
  ensure_openvdb();
  validate_mesh(mesh);
  const double vs = settings.grid.voxel_size;
  const int hw = settings.grid.half_width;
  const float background = static_cast<float>(hw * vs);
  const double extra = settings.shell ? settings.thickness / 2 : 0.0;

  Vec3d lo(mesh.positions.front()), hi(lo);
  for (const Vec3f& p : mesh.positions) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min<double>(lo[a], p[a]);
      hi[a] = std::max<double>(hi[a], p[a]);
    }
  }
  VoxelBox box;
  for (int a = 0; a < 3; ++a) {
    const std::int64_t first = static_cast<std::int64_t>(std::floor((lo[a] - extra) / vs)) - hw - 2;
    const std::int64_t last = static_cast<std::int64_t>(std::ceil((hi[a] + extra) / vs)) + hw + 2;
    box.origin[a] = first;
    box.size[a] = last - first + 1;
  }
  check_voxel_budget(box.size[0], box.size[1], box.size[2], settings.grid.max_voxels, "the mesh's level set");

  auto xform = openvdb::math::Transform::createLinearTransform(vs);
  if (settings.shell) {
    const float half = static_cast<float>(settings.thickness / 2);
    auto grid = unsigned_distance(mesh, *xform, static_cast<float>((half + background) / vs + 1.0));
    auto result = openvdb::FloatGrid::create(background);
    result->setTransform(xform);
    result->setGridClass(openvdb::GRID_LEVEL_SET);
    auto accessor = result->getAccessor();
    for (auto it = grid->cbeginValueOn(); it; ++it) {
      const float d = static_cast<float>(*it * vs) - half;
      if (std::fabs(d) < background) accessor.setValue(it.getCoord(), d);
    }
    openvdb::tools::signedFloodFill(result->tree());
    return wrap(result);
  }

  InsideVotes votes = vote_inside(mesh, vs, box);
  const std::uint64_t ambiguous = settings.winding_number_settles_disputes ? settle_ambiguous_votes(mesh, vs, votes)
                                                                           : count_ambiguous(votes);
  if (report) {
    report->classified_voxels = votes.votes.size();
    report->ambiguous_voxels = ambiguous;
  }
  auto inside_at = [&](const openvdb::Coord& c) {
    const std::array<std::int64_t, 3> ijk = {c.x(), c.y(), c.z()};
    for (int a = 0; a < 3; ++a) {
      if (ijk[a] < box.origin[a] || ijk[a] >= box.origin[a] + box.size[a]) return false;
    }
    return votes.inside(box.index(ijk[0], ijk[1], ijk[2]));
  };
  // The band: distances to the mesh, signed by the vote.
  auto grid = unsigned_distance(mesh, *xform, static_cast<float>(hw));
  grid->setTransform(xform);
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  {
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid->tree());
    leaves.foreach([&](openvdb::FloatTree::LeafNodeType& leaf, std::size_t) {
      for (auto it = leaf.beginValueOn(); it; ++it) {
        const float d = std::min(static_cast<float>(*it * vs), background);
        it.setValue(inside_at(it.getCoord()) ? -d : d);
      }
    });
  }
  openvdb::tools::changeBackground(grid->tree(), background);
  // Where the vote's boundary runs with no triangle near (across a hole), the band follows it.
  const float half_voxel = static_cast<float>(0.5 * vs);
  auto accessor = grid->getAccessor();
  for (std::int64_t k = box.origin[2]; k < box.origin[2] + box.size[2]; ++k) {
    throw_if_interrupted();
    for (std::int64_t j = box.origin[1]; j < box.origin[1] + box.size[1]; ++j) {
      for (std::int64_t i = box.origin[0]; i < box.origin[0] + box.size[0]; ++i) {
        const openvdb::Coord c(static_cast<int>(i), static_cast<int>(j), static_cast<int>(k));
        const bool in = inside_at(c);
        const bool boundary = in != inside_at(c.offsetBy(1, 0, 0)) || in != inside_at(c.offsetBy(-1, 0, 0)) ||
                              in != inside_at(c.offsetBy(0, 1, 0)) || in != inside_at(c.offsetBy(0, -1, 0)) ||
                              in != inside_at(c.offsetBy(0, 0, 1)) || in != inside_at(c.offsetBy(0, 0, -1));
        if (boundary && !accessor.isValueOn(c)) accessor.setValue(c, in ? -half_voxel : half_voxel);
      }
    }
  }
  // The inside beyond the band: inactive voxels and tiles at minus the background.
  {
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid->tree());
    leaves.foreach([&](openvdb::FloatTree::LeafNodeType& leaf, std::size_t) {
      for (auto it = leaf.beginValueOff(); it; ++it) it.setValue(inside_at(it.getCoord()) ? -background : background);
    });
  }
  constexpr int kLeaf = 8;
  for (std::int64_t k = box.origin[2] & ~std::int64_t(kLeaf - 1); k < box.origin[2] + box.size[2]; k += kLeaf) {
    for (std::int64_t j = box.origin[1] & ~std::int64_t(kLeaf - 1); j < box.origin[1] + box.size[1]; j += kLeaf) {
      for (std::int64_t i = box.origin[0] & ~std::int64_t(kLeaf - 1); i < box.origin[0] + box.size[0]; i += kLeaf) {
        const openvdb::Coord origin(static_cast<int>(i), static_cast<int>(j), static_cast<int>(k));
        if (grid->tree().probeConstLeaf(origin)) continue;
        // No leaf here, so no boundary either: the block is all inside or all outside.
        if (inside_at(origin)) {
          grid->tree().fill(openvdb::CoordBBox(origin, origin.offsetBy(kLeaf - 1)), -background, false);
        }
      }
    }
  }
  openvdb::tools::pruneLevelSet(grid->tree());
  return wrap(grid);
}

}  // namespace scatree::volume
