#include "volume/mesh_to_volume.h"

#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/interrupt.h"
#include "volume/level_set_grid.h"
#include "volume/triangle_band.h"
#include "volume/winding.h"

namespace scatree::volume {
namespace {

constexpr int kWidestExactBand = 4;  // voxels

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
  check_voxel_reach(lo, hi, extra + (hw + 3) * vs, vs, "the mesh's level set");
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
  // The band: distances to the mesh, signed by the vote. Ours, exact, for the usual thin bands;
  // OpenVDB's flood outward from the triangles for wide ones, where a triangle's grown box holds
  // (2 half_width)^3 voxels (triangle_band.h).
  auto grid = hw <= kWidestExactBand ? triangle_band_distance(mesh, vs, static_cast<float>(hw))
                                     : unsigned_distance(mesh, *xform, static_cast<float>(hw));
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
  // Found a slice at a time in parallel, from the votes alone, and set in slice order.
  {
    const std::int64_t sx = box.size[0], sy = box.size[1], sz = box.size[2];
    const std::uint64_t stride[3] = {1, static_cast<std::uint64_t>(sx), static_cast<std::uint64_t>(sx * sy)};
    std::vector<std::vector<std::pair<openvdb::Coord, bool>>> caps(static_cast<std::size_t>(sz));
    tbb::parallel_for(std::int64_t(0), sz, [&](std::int64_t k) {
      throw_if_interrupted();
      for (std::int64_t j = 0; j < sy; ++j) {
        std::uint64_t index = static_cast<std::uint64_t>((k * sy + j) * sx);
        for (std::int64_t i = 0; i < sx; ++i, ++index) {
          const bool in = votes.inside(index);
          const std::int64_t at[3] = {i, j, k};
          bool boundary = false;
          for (int a = 0; a < 3 && !boundary; ++a) {
            const bool below = at[a] > 0 && votes.inside(index - stride[a]);
            const bool above = at[a] + 1 < box.size[a] && votes.inside(index + stride[a]);
            boundary = in != below || in != above;
          }
          if (!boundary) continue;
          const openvdb::Coord c(static_cast<int>(box.origin[0] + i), static_cast<int>(box.origin[1] + j),
                                 static_cast<int>(box.origin[2] + k));
          if (!grid->tree().isValueOn(c)) caps[static_cast<std::size_t>(k)].emplace_back(c, in);
        }
      }
    });
    const float half_voxel = static_cast<float>(0.5 * vs);
    auto accessor = grid->getAccessor();
    for (const auto& slice : caps) {
      for (const auto& [c, in] : slice) accessor.setValue(c, in ? -half_voxel : half_voxel);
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
