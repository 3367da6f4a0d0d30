#include "tubes/tubes.h"

#include <openvdb/tools/SignedFloodFill.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "core/error.h"
#include "core/interrupt.h"
#include "core/text.h"
#include "tubes/voxel_bound.h"
#include "volume/level_set_grid.h"

namespace scatree::tubes {
namespace {

constexpr int kBlock = 8;
constexpr std::uint32_t kInteriorFlag = 0x80000000u;
using Leaf = openvdb::FloatTree::LeafNodeType;
static_assert(Leaf::DIM == kBlock, "a block is one leaf node");

struct Segment {
  Vec3d a, b;
  double ra, rb;
};

// A round cone with the parts of its distance that do not depend on the point computed once.
struct Cone {
  Vec3d a, b, ba;
  double ra, rb, l2, rr, a2, il2;
  bool degenerate;  // one sphere inside the other, or a point
  explicit Cone(const Segment& g) : a(g.a), b(g.b), ba(g.b - g.a), ra(g.ra), rb(g.rb) {
    l2 = ba ^ ba;
    rr = ra - rb;
    a2 = l2 - rr * rr;
    degenerate = a2 <= 0.0 || l2 <= 0.0;
    il2 = degenerate ? 0.0 : 1.0 / l2;
  }
  // The same arithmetic as round_cone_distance, in the same order.
  double distance(const Vec3d& p) const {
    if (degenerate) return std::min((p - a).length() - ra, (p - b).length() - rb);
    const Vec3d pa = p - a;
    const double y = pa ^ ba;
    const double z = y - l2;
    const Vec3d w = pa * l2 - ba * y;
    const double x2 = w ^ w;
    const double y2 = y * y * l2;
    const double z2 = z * z * l2;
    const double k = (rr > 0 ? 1.0 : rr < 0 ? -1.0 : 0.0) * rr * rr * x2;
    if ((z > 0 ? 1.0 : z < 0 ? -1.0 : 0.0) * a2 * z2 > k) return std::sqrt(x2 + z2) * il2 - rb;
    if ((y > 0 ? 1.0 : y < 0 ? -1.0 : 0.0) * a2 * y2 < k) return std::sqrt(x2 + y2) * il2 - ra;
    return (std::sqrt(x2 * a2 * il2) + y * rr) * il2 - ra;
  }
  // distance() at the 8 voxels of a 2^3 cube, written without branches so that the compiler
  // runs the voxels side by side in vector registers. Each case's square root and terms are the
  // ones distance() takes (adding +0.0 is exact), so the results are bit for bit the same.
  // Cloned for AVX-512 and AVX2 where the CPU has them; without FMA contraction
  // (-ffp-contract=off) every clone rounds the same way, so all give the same bits.
  __attribute__((target_clones("avx512f", "avx2", "default")))
  void distance8(const double* px, const double* py, const double* pz, double* out) const {
    if (degenerate) {
      for (int k = 0; k < 8; ++k) out[k] = distance(Vec3d(px[k], py[k], pz[k]));
      return;
    }
    const double krr = (rr > 0 ? 1.0 : rr < 0 ? -1.0 : 0.0) * rr * rr;
    for (int k = 0; k < 8; ++k) {
      const double pax = px[k] - a.x, pay = py[k] - a.y, paz = pz[k] - a.z;
      const double y = pax * ba.x + pay * ba.y + paz * ba.z;
      const double z = y - l2;
      const double wx = pax * l2 - ba.x * y, wy = pay * l2 - ba.y * y, wz = paz * l2 - ba.z * y;
      const double x2 = wx * wx + wy * wy + wz * wz;
      const double y2 = y * y * l2;
      const double z2 = z * z * l2;
      const double kk = krr * x2;
      // sign(z) * a2 * z2 is exactly copysign(a2 * z2, z); where z = 0 both are a zero.
      const bool far_end = std::copysign(a2 * z2, z) > kk;
      const bool near_end = !far_end & (std::copysign(a2 * y2, y) < kk);
      const double root = far_end ? x2 + z2 : near_end ? x2 + y2 : x2 * a2 * il2;
      const double along = (far_end | near_end) ? 0.0 : y * rr;
      out[k] = (std::sqrt(root) + along) * il2 - (far_end ? rb : ra);
    }
  }
};

// Polynomial smooth minimum (Quilez): equal to min(a, b) once they differ by k or more, and
// below it (by at most k/4) where both are close: a collar of radius about k.
double smooth_min(double a, double b, double k) {
  const double h = std::max(k - std::fabs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

}  // namespace

double round_cone_distance(const Vec3d& p, const Vec3d& a, const Vec3d& b, double ra, double rb) {
  // After Inigo Quilez's exact round cone, with the case of one sphere inside the other.
  return Cone(Segment{a, b, ra, rb}).distance(p);
}

volume::LevelSet skeleton_to_level_set(const skeleton::Skeleton& tree, const TubeSettings& settings, TubeReport* report) {
  volume::ensure_openvdb();
  if (tree.size() == 0) throw RuntimeError("the skeleton has no nodes");
  double thinnest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < tree.size(); ++i) {
    const Vec3d& p = tree.positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      throw RuntimeError("skeleton node " + std::to_string(i) + " has a non-finite position");
    }
    if (!(tree.radius[i] > 0.0f) || !std::isfinite(tree.radius[i])) {
      throw RuntimeError("skeleton node " + std::to_string(i) + " has radius " + std::to_string(tree.radius[i]) +
                         ", expected a radius > 0 (run pipe_radii first)");
    }
    thinnest = std::min(thinnest, static_cast<double>(tree.radius[i]));
  }
  volume::GridSpec grid = settings.grid;
  if (!(grid.voxel_size > 0)) grid.voxel_size = thinnest / 1.6;
  const double vs = grid.voxel_size;
  const float background = static_cast<float>(grid.half_width * vs);
  const double floor_radius = settings.min_twig_voxels * vs;

  std::vector<double> radius(tree.size());
  std::size_t clamped = 0;
  for (std::size_t i = 0; i < tree.size(); ++i) {
    radius[i] = std::max(static_cast<double>(tree.radius[i]), floor_radius);
    clamped += radius[i] > tree.radius[i];
  }
  std::vector<int> child_count(tree.size(), 0);
  for (std::int32_t p : tree.parent) {
    if (p >= 0) child_count[static_cast<std::size_t>(p)]++;
  }
  // Segment i runs from node i's parent to node i (a lone root: a ball). Two segments blend when
  // they meet at a branching node: one ends where the other starts, or both start there.
  auto meet_at_fork = [&](std::size_t i, std::size_t j) {
    const std::int32_t pi = tree.parent[i], pj = tree.parent[j];
    if (pj == static_cast<std::int32_t>(i)) return child_count[i] > 1;
    if (pi == static_cast<std::int32_t>(j)) return child_count[j] > 1;
    return pi >= 0 && pi == pj;
  };
  const double fillet = settings.fillet;
  std::vector<Segment> segments;
  for (std::size_t i = 0; i < tree.size(); ++i) {
    const std::int32_t p = tree.parent[i];
    if (p >= 0) {
      segments.push_back({tree.positions[static_cast<std::size_t>(p)], tree.positions[i], radius[static_cast<std::size_t>(p)], radius[i]});
    } else {
      segments.push_back({tree.positions[i], tree.positions[i], radius[i], radius[i]});
    }
  }
  auto block_of = [&](double x) { return static_cast<std::int64_t>(std::floor(x / vs)) >> 3; };
  auto band_box = [&](const Segment& g, Vec3d& smin, Vec3d& smax) {
    const double r = std::max(g.ra, g.rb) + background;
    smin = Vec3d(std::min(g.a.x, g.b.x) - r, std::min(g.a.y, g.b.y) - r, std::min(g.a.z, g.b.z) - r);
    smax = Vec3d(std::max(g.a.x, g.b.x) + r, std::max(g.a.y, g.b.y) + r, std::max(g.a.z, g.b.z) + r);
  };
  // The budget: an upper bound of the active voxels, from the segments' band shells and the
  // joints' spheres (voxel_bound.cpp has the proof), found before anything is allocated.
  const double bound = active_voxel_bound(tree, radius, vs, grid.half_width, fillet);
  if (!(bound <= static_cast<double>(grid.max_voxels))) {
    throw RuntimeError("the skeleton's level set would hold up to " + format_number(bound) +
                       " active voxels, over the budget of " + format_number(static_cast<double>(grid.max_voxels)) +
                       " (--max-voxels); use a larger voxel size");
  }

  // Segments bucketed by the 8^3 blocks their band touches; each block is then one task.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> touches;
  auto key = [](std::int64_t x, std::int64_t y, std::int64_t z) {
    return (static_cast<std::uint64_t>(x + (1 << 20)) << 42) | (static_cast<std::uint64_t>(y + (1 << 20)) << 21) |
           static_cast<std::uint64_t>(z + (1 << 20));
  };
  const double block_reach = std::sqrt(3.0) * (kBlock / 2.0) * vs + background + 1.25 * std::max(fillet, 0.0);
  for (std::uint32_t s = 0; s < segments.size(); ++s) {
    const Segment& g = segments[s];
    Vec3d smin, smax;
    band_box(g, smin, smax);
    for (std::int64_t bx = block_of(smin.x); bx <= block_of(smax.x); ++bx)
      for (std::int64_t by = block_of(smin.y); by <= block_of(smax.y); ++by)
        for (std::int64_t bz = block_of(smin.z); bz <= block_of(smax.z); ++bz) {
          const Vec3d centre((bx * kBlock + kBlock / 2.0 - 0.5) * vs, (by * kBlock + kBlock / 2.0 - 0.5) * vs,
                             (bz * kBlock + kBlock / 2.0 - 0.5) * vs);
          // Farther out than the reach: no band voxel of this segment here. Deeper in: the whole
          // block lies inside the tree, which the flood fill below takes care of; the block is
          // then marked so that no other segment's outside values are written into it.
          const double d = round_cone_distance(centre, g.a, g.b, g.ra, g.rb);
          if (d > block_reach) continue;
          touches.emplace_back(key(bx, by, bz), d < -block_reach ? (s | kInteriorFlag) : s);
        }
  }
  std::sort(touches.begin(), touches.end());
  std::vector<Cone> cones;
  cones.reserve(segments.size());
  for (const Segment& g : segments) cones.emplace_back(g);
  std::vector<std::size_t> starts;
  for (std::size_t k = 0; k < touches.size(); ++k) {
    if (k == 0 || touches[k].first != touches[k - 1].first) starts.push_back(k);
  }
  starts.push_back(touches.size());

  tbb::enumerable_thread_specific<openvdb::FloatTree> trees(background);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, starts.size() - 1, 16), [&](const auto& range) {
    throw_if_interrupted();
    openvdb::FloatTree& local = trees.local();
    std::vector<std::uint32_t> block_ids, near, pair;
    std::vector<double> distance;
    const double slack = 1e-9 * vs;
    const double blend_reach = fillet > 0 ? 1.25 * fillet : 0.0;
    // The cones of `from` that can decide a voxel within `half` of `centre`; false when no voxel
    // there can be in the band (the field is at least min - fillet/4, and at most min).
    auto keep = [&](const std::vector<std::uint32_t>& from, const Vec3d& centre, double half, std::vector<std::uint32_t>& to) {
      distance.clear();
      double lowest = std::numeric_limits<double>::infinity();
      for (const std::uint32_t id : from) {
        distance.push_back(cones[id].distance(centre));
        lowest = std::min(lowest, distance.back());
      }
      if (lowest - half - 0.25 * fillet >= background + slack || lowest + half <= -background - slack) return false;
      const double limit = lowest + 2.0 * half + blend_reach + slack;
      to.clear();
      for (std::size_t k = 0; k < from.size(); ++k) {
        if (distance[k] <= limit) to.push_back(from[k]);
      }
      return true;
    };
    // The field at p: the minimum over the cones, lowered by a smooth minimum for every pair of
    // them that meets at a fork. A minimum of continuous functions, so the collar has no seams.
    auto field = [&](const Vec3d& p) {
      distance.clear();
      double d = std::numeric_limits<double>::infinity();
      for (const std::uint32_t id : pair) {
        distance.push_back(cones[id].distance(p));
        d = std::min(d, distance.back());
      }
      if (fillet > 0) {
        for (std::size_t m = 0; m < pair.size(); ++m) {
          if (distance[m] >= d + blend_reach) continue;
          for (std::size_t n = m + 1; n < pair.size(); ++n) {
            if (std::fabs(distance[m] - distance[n]) < fillet && meet_at_fork(pair[m], pair[n])) {
              d = std::min(d, smooth_min(distance[m], distance[n], fillet));
            }
          }
        }
      }
      return d;
    };
    for (std::size_t b = range.begin(); b != range.end(); ++b) {
      const std::uint64_t k = touches[starts[b]].first;
      const int bx = static_cast<int>(static_cast<std::int64_t>(k >> 42) - (1 << 20));
      const int by = static_cast<int>(static_cast<std::int64_t>((k >> 21) & 0x1FFFFF) - (1 << 20));
      const int bz = static_cast<int>(static_cast<std::int64_t>(k & 0x1FFFFF) - (1 << 20));
      bool interior = false;
      block_ids.clear();
      for (std::size_t t = starts[b]; t < starts[b + 1]; ++t) {
        interior = interior || (touches[t].second & kInteriorFlag);
        block_ids.push_back(touches[t].second & ~kInteriorFlag);
      }
      if (interior) continue;
      // A block is one leaf node: made on its first band voxel, written directly, then handed to
      // the thread's tree.
      std::unique_ptr<Leaf> leaf;
      auto write = [&](int i, int j, int l, double d) {
        if (!leaf) leaf = std::make_unique<Leaf>(openvdb::Coord(bx * kBlock, by * kBlock, bz * kBlock), background, false);
        leaf->setValueOn(static_cast<openvdb::Index>((i << 6) | (j << 3) | l), static_cast<float>(d));
      };
      // Coarse to fine: a quarter-block (4^3 voxels), then each pair-cube (2^3) in it, keeps only
      // the cones that can decide a voxel there. The distance is 1-Lipschitz, so a cone farther
      // from a cell's centre than the nearest cone plus the cell's diameter (plus the fillet's
      // reach) is never the minimum, nor in a blend, at any voxel of that cell: the result is the
      // same as testing every cone, only faster. Cells wholly outside the band, or wholly deeper
      // inside than it, are skipped; the flood fill below signs them.
      constexpr int kSub = kBlock / 2;
      const double sub_half = std::sqrt(3.0) * (kSub / 2.0) * vs, pair_half = std::sqrt(3.0) * 0.5 * vs;
      for (int si = 0; si < kBlock; si += kSub)
        for (int sj = 0; sj < kBlock; sj += kSub)
          for (int sl = 0; sl < kBlock; sl += kSub) {
            const Vec3d centre(((bx * kBlock + si) + kSub / 2.0 - 0.5) * vs, ((by * kBlock + sj) + kSub / 2.0 - 0.5) * vs,
                               ((bz * kBlock + sl) + kSub / 2.0 - 0.5) * vs);
            if (!keep(block_ids, centre, sub_half, near)) continue;
            for (int pi = si; pi < si + kSub; pi += 2)
              for (int pj = sj; pj < sj + kSub; pj += 2)
                for (int pl = sl; pl < sl + kSub; pl += 2) {
                  const Vec3d pair_centre((bx * kBlock + pi + 0.5) * vs, (by * kBlock + pj + 0.5) * vs, (bz * kBlock + pl + 0.5) * vs);
                  if (!keep(near, pair_centre, pair_half, pair)) continue;
                  if (fillet > 0 && pair.size() > 1) {
                    for (int i = pi; i < pi + 2; ++i)
                      for (int j = pj; j < pj + 2; ++j)
                        for (int l = pl; l < pl + 2; ++l) {
                          const openvdb::Coord ijk(bx * kBlock + i, by * kBlock + j, bz * kBlock + l);
                          const double d = field(Vec3d(ijk.x() * vs, ijk.y() * vs, ijk.z() * vs));
                          if (std::fabs(d) < background) write(i, j, l, d);
                        }
                    continue;
                  }
                  // No blend possible: the plain minimum, eight voxels at a time.
                  double px[8], py[8], pz[8], d[8], e[8];
                  for (int k = 0; k < 8; ++k) {
                    px[k] = (bx * kBlock + pi + (k >> 2)) * vs;
                    py[k] = (by * kBlock + pj + ((k >> 1) & 1)) * vs;
                    pz[k] = (bz * kBlock + pl + (k & 1)) * vs;
                    d[k] = std::numeric_limits<double>::infinity();
                  }
                  for (const std::uint32_t id : pair) {
                    cones[id].distance8(px, py, pz, e);
                    for (int k = 0; k < 8; ++k) d[k] = std::min(d[k], e[k]);
                  }
                  for (int k = 0; k < 8; ++k) {
                    if (std::fabs(d[k]) < background) {
                      write(pi + (k >> 2), pj + ((k >> 1) & 1), pl + (k & 1), d[k]);
                    }
                  }
                }
          }
      if (leaf) local.addLeaf(leaf.release());
    }
  });
  throw_if_interrupted();
  auto result = openvdb::FloatGrid::create(background);
  result->setTransform(openvdb::math::Transform::createLinearTransform(vs));
  result->setGridClass(openvdb::GRID_LEVEL_SET);
  // Leaves of different tasks are disjoint, so the merge order does not change the result.
  for (auto& local : trees) result->tree().merge(local, openvdb::MERGE_ACTIVE_STATES);
  openvdb::tools::signedFloodFill(result->tree());
  volume::LevelSet level_set = volume::wrap(result);
  if (report) {
    report->segments = segments.size();
    report->clamped_nodes = clamped;
    report->voxel_size = vs;
    report->voxel_bound = bound;
  }
  return level_set;
}

}  // namespace scatree::tubes
