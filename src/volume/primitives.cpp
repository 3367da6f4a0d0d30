#include "volume/primitives.h"

#include <openvdb/tools/SignedFloodFill.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/interrupt.h"
#include "volume/level_set_grid.h"

namespace scatree::volume {
namespace {

double length2d(double x, double y) { return std::sqrt(x * x + y * y); }

}  // namespace

double sphere_distance(const Vec3d& p, const Vec3d& center, double radius) { return (p - center).length() - radius; }

double box_distance(const Vec3d& p, const Vec3d& center, const Vec3d& size) {
  const Vec3d q(std::fabs(p.x - center.x) - size.x / 2, std::fabs(p.y - center.y) - size.y / 2,
                std::fabs(p.z - center.z) - size.z / 2);
  const Vec3d outside(std::max(q.x, 0.0), std::max(q.y, 0.0), std::max(q.z, 0.0));
  return outside.length() + std::min(std::max(q.x, std::max(q.y, q.z)), 0.0);
}

double cone_distance(const Vec3d& p, const Vec3d& base, double radius, double height) {
  // Exact distance to a capped cone (after Inigo Quilez), in the (radial, axial) half plane with
  // the axial origin at mid-height.
  const double h = height / 2;
  const double qx = length2d(p.x - base.x, p.z - base.z);
  const double qy = p.y - base.y - h;
  const double r1 = radius, r2 = 0.0;
  const double k1x = r2, k1y = h;
  const double k2x = r2 - r1, k2y = 2 * h;
  const double cax = qx - std::min(qx, qy < 0 ? r1 : r2);
  const double cay = std::fabs(qy) - h;
  const double t = std::clamp(((k1x - qx) * k2x + (k1y - qy) * k2y) / (k2x * k2x + k2y * k2y), 0.0, 1.0);
  const double cbx = qx - k1x + k2x * t;
  const double cby = qy - k1y + k2y * t;
  const double sign = (cbx < 0 && cay < 0) ? -1.0 : 1.0;
  return sign * std::sqrt(std::min(cax * cax + cay * cay, cbx * cbx + cby * cby));
}

double torus_distance(const Vec3d& p, const Vec3d& center, double major_radius, double minor_radius) {
  const Vec3d d = p - center;
  return length2d(length2d(d.x, d.z) - major_radius, d.y) - minor_radius;
}

LevelSet level_set_from_distance(const std::function<double(const Vec3d&)>& distance, const Bounds& bounds,
                                 const GridSpec& spec, const std::string& what) {
  ensure_openvdb();
  const double vs = spec.voxel_size;
  const float background = static_cast<float>(spec.half_width * vs);
  const int pad = spec.half_width + 1;
  check_voxel_reach(bounds.min, bounds.max, (pad + 1) * vs, vs, what);
  const openvdb::Coord lo(static_cast<int>(std::floor(bounds.min.x / vs)) - pad,
                          static_cast<int>(std::floor(bounds.min.y / vs)) - pad,
                          static_cast<int>(std::floor(bounds.min.z / vs)) - pad);
  const openvdb::Coord hi(static_cast<int>(std::ceil(bounds.max.x / vs)) + pad,
                          static_cast<int>(std::ceil(bounds.max.y / vs)) + pad,
                          static_cast<int>(std::ceil(bounds.max.z / vs)) + pad);
  check_voxel_budget(hi.x() - lo.x() + 1.0, hi.y() - lo.y() + 1.0, hi.z() - lo.z() + 1.0, spec.max_voxels, what);

  // Blocks of 8^3 voxels (one leaf each); a block whose centre is farther from the surface than
  // its half diagonal plus the band holds no band voxel.
  constexpr int kBlock = 8;
  std::vector<openvdb::Coord> blocks;
  for (int x = lo.x() & ~(kBlock - 1); x <= hi.x(); x += kBlock)
    for (int y = lo.y() & ~(kBlock - 1); y <= hi.y(); y += kBlock)
      for (int z = lo.z() & ~(kBlock - 1); z <= hi.z(); z += kBlock) blocks.emplace_back(x, y, z);
  const double reach = std::sqrt(3.0) * (kBlock / 2.0) * vs + background;

  tbb::enumerable_thread_specific<openvdb::FloatTree> trees(background);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks.size(), 64), [&](const auto& range) {
    throw_if_interrupted();
    openvdb::FloatTree& tree = trees.local();
    openvdb::tree::ValueAccessor<openvdb::FloatTree> accessor(tree);
    for (std::size_t b = range.begin(); b != range.end(); ++b) {
      const openvdb::Coord& origin = blocks[b];
      const Vec3d centre((origin.x() + kBlock / 2.0 - 0.5) * vs, (origin.y() + kBlock / 2.0 - 0.5) * vs,
                         (origin.z() + kBlock / 2.0 - 0.5) * vs);
      if (std::fabs(distance(centre)) > reach) continue;
      for (int i = 0; i < kBlock; ++i)
        for (int j = 0; j < kBlock; ++j)
          for (int k = 0; k < kBlock; ++k) {
            const openvdb::Coord ijk = origin.offsetBy(i, j, k);
            const double d = distance(Vec3d(ijk.x() * vs, ijk.y() * vs, ijk.z() * vs));
            if (std::fabs(d) < background) accessor.setValue(ijk, static_cast<float>(d));
          }
    }
  });
  throw_if_interrupted();

  auto grid = openvdb::FloatGrid::create(background);
  grid->setTransform(openvdb::math::Transform::createLinearTransform(vs));
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  // Leaves of different threads are disjoint, so the merge order does not change the result.
  for (auto& tree : trees) grid->tree().merge(tree, openvdb::MERGE_ACTIVE_STATES);
  openvdb::tools::signedFloodFill(grid->tree());
  return wrap(grid);
}

LevelSet make_sphere(const Vec3d& center, double radius, const GridSpec& spec) {
  Bounds bounds{center - Vec3d(radius), center + Vec3d(radius), true};
  return level_set_from_distance([&](const Vec3d& p) { return sphere_distance(p, center, radius); }, bounds, spec,
                                 "the sphere");
}

LevelSet make_box(const Vec3d& center, const Vec3d& size, const GridSpec& spec) {
  Bounds bounds{center - size / 2.0, center + size / 2.0, true};
  return level_set_from_distance([&](const Vec3d& p) { return box_distance(p, center, size); }, bounds, spec,
                                 "the box");
}

LevelSet make_cone(const Vec3d& base, double radius, double height, const GridSpec& spec) {
  Bounds bounds{base - Vec3d(radius, 0, radius), base + Vec3d(radius, height, radius), true};
  return level_set_from_distance([&](const Vec3d& p) { return cone_distance(p, base, radius, height); }, bounds,
                                 spec, "the cone");
}

LevelSet make_torus(const Vec3d& center, double major_radius, double minor_radius, const GridSpec& spec) {
  const double r = major_radius + minor_radius;
  Bounds bounds{center - Vec3d(r, minor_radius, r), center + Vec3d(r, minor_radius, r), true};
  return level_set_from_distance(
      [&](const Vec3d& p) { return torus_distance(p, center, major_radius, minor_radius); }, bounds, spec,
      "the torus");
}

}  // namespace scatree::volume
