#include "tubes/tubes.h"

#include <openvdb/tools/SignedFloodFill.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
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
  // distance() at 8 points (a leaf's row of voxels along z), written without branches so that
  // the compiler runs the points side by side in vector registers. Each case's square root and
  // terms are the ones distance() takes (adding +0.0 is exact), so the results are bit for bit
  // the same.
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

// Each task is a cube of kBrick^3 voxels, 4^3 leaves: large enough that a segment's columns are
// set up once or twice rather than once per leaf, small enough that a task's masks stay in cache.
constexpr int kBrickLog2 = 5;
constexpr int kBrick = 1 << kBrickLog2;
constexpr int kBrickLeaves = kBrick / kBlock;  // along each edge
constexpr std::uint32_t kNoPartner = 0xFFFFFFFFu;

// One piece of the field: a cone's distance, or the smooth minimum of two cones that meet at a
// fork. The field is the minimum of all of them, so each can be written on its own.
struct Term {
  std::uint32_t cone, partner;  // partner kNoPartner: the cone alone
};

// The z-interval (world units) of the vertical line through (x, y) that lies within `reach` of
// the segment from c.a to c.b: the two end balls and the cylinder between them, a convex set, so
// one interval; lo > hi where the line misses it. It holds every voxel where the cone's distance
// is below reach - max(ra, rb), since the round cone lies in that capsule. Only which voxels are
// visited depends on it, never a value.
void capsule_span(const Cone& c, double reach, double x, double y, double& lo, double& hi) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  lo = kInf, hi = -kInf;
  const double r2 = reach * reach;
  for (const Vec3d* end : {&c.a, &c.b}) {
    const double dx = x - end->x, dy = y - end->y, h2 = r2 - dx * dx - dy * dy;
    if (h2 > 0) lo = std::min(lo, end->z - std::sqrt(h2)), hi = std::max(hi, end->z + std::sqrt(h2));
  }
  if (!(c.l2 > 0)) return;
  // Along p = (x, y, a.z + s), times l2: inside the infinite cylinder where A s^2 - 2 B s + C < 0,
  // and between the end planes where (p - a) . ba runs from 0 to l2. C by Lagrange's identity,
  // l2 |q|^2 - m^2 = cross^2 + u.z^2 |q|^2, so without cancellation.
  const Vec3d& u = c.ba;
  const double qx = x - c.a.x, qy = y - c.a.y;
  const double m = qx * u.x + qy * u.y, cross = qx * u.y - qy * u.x;
  const double A = u.x * u.x + u.y * u.y, B = m * u.z;
  const double C = cross * cross + u.z * u.z * (qx * qx + qy * qy) - r2 * c.l2;
  double s0 = -kInf, s1 = kInf;
  if (u.z != 0) {
    s0 = std::min(-m / u.z, (c.l2 - m) / u.z), s1 = std::max(-m / u.z, (c.l2 - m) / u.z);
  } else if (m < 0 || m > c.l2) {
    return;  // a horizontal segment, and the line beyond its end planes
  }
  if (A > 0) {
    const double disc = B * B - A * C;
    if (!(disc > 0)) return;
    const double q = B + std::copysign(std::sqrt(disc), B);  // the root without cancellation
    s0 = std::max(s0, std::min(q / A, C / q)), s1 = std::min(s1, std::max(q / A, C / q));
  } else if (!(C < 0)) {
    return;  // a vertical segment, and the line outside its cylinder
  }
  if (s0 < s1) lo = std::min(lo, c.a.z + s0), hi = std::max(hi, c.a.z + s1);
}

// capsule_span for the lines through (x, y[k]), k < 8. For a segment neither vertical nor
// horizontal, written without control flow (every case's value computed, the square roots of
// magnitudes used only where positive) so that the eight lines run in vector registers; cloned
// as distance8 is.
__attribute__((target_clones("avx512f", "avx2", "default")))
void capsule_spans8(const Cone& c, double reach, double x, const double* y, double* lo, double* hi) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const Vec3d& u = c.ba;
  const double A = u.x * u.x + u.y * u.y;
  if (!(c.l2 > 0) || u.z == 0 || !(A > 0)) {
    for (int k = 0; k < 8; ++k) capsule_span(c, reach, x, y[k], lo[k], hi[k]);
    return;
  }
  const double r2 = reach * reach, qx = x - c.a.x, ax2 = qx * qx, bx2 = (x - c.b.x) * (x - c.b.x);
  // Members read once, before the loop: a load in one arm of a select only would be control flow.
  const double ay0 = c.a.y, by0 = c.b.y, az = c.a.z, bz = c.b.z, l2 = c.l2, ux = u.x, uy = u.y, uz = u.z;
  for (int k = 0; k < 8; ++k) {
    const double ay = y[k] - ay0, by = y[k] - by0;
    const double ha2 = r2 - ax2 - ay * ay, hb2 = r2 - bx2 - by * by;
    const double ha = std::sqrt(std::fabs(ha2)), hb = std::sqrt(std::fabs(hb2));
    const double m = qx * ux + ay * uy, cross = qx * uy - ay * ux;
    const double B = m * uz, C = cross * cross + uz * uz * (ax2 + ay * ay) - r2 * l2;
    const double e0 = -m / uz, e1 = (l2 - m) / uz;
    const double disc = B * B - A * C;
    const double q = B + std::copysign(std::sqrt(std::fabs(disc)), B);
    const double r0 = q / A, r1 = C / q;
    const double s0 = std::max(std::min(e0, e1), std::min(r0, r1)), s1 = std::min(std::max(e0, e1), std::max(r0, r1));
    const bool side = (disc > 0) & (s0 < s1);
    const double low_a = ha2 > 0 ? az - ha : kInf, high_a = ha2 > 0 ? az + ha : -kInf;
    const double low_b = hb2 > 0 ? bz - hb : kInf, high_b = hb2 > 0 ? bz + hb : -kInf;
    const double low_side = side ? az + s0 : kInf, high_side = side ? az + s1 : -kInf;
    lo[k] = std::min(std::min(low_a, low_b), low_side), hi[k] = std::max(std::max(high_a, high_b), high_side);
  }
}

// A task's leaves, made on their first band value and written in place, a row of 8 voxels along
// z at a time. Per voxel: whether some term fell below the background (the field is then below
// it too) and whether one fell to minus the background or below (so did the field: the voxel is
// inside, whatever the other terms say). The band voxels are those with the first and not the
// second, their value the terms' minimum.
class BrickLeaves {
 public:
  BrickLeaves(const openvdb::Coord& origin, float background) : origin_(origin), background_(background) {}
  ~BrickLeaves() {
    for (Leaf* leaf : leaves_) delete leaf;
  }
  BrickLeaves(const BrickLeaves&) = delete;
  BrickLeaves& operator=(const BrickLeaves&) = delete;

  // A term's values at the row of voxels (x, y, 8 row .. 8 row + 7), in voxels from the brick's
  // origin. Returns the bits of those below the background.
  unsigned add_row(int x, int y, int row, const double* d) {
    const int slot = slot_of(x, y, row * 8);
    const int line = ((x & 7) << 3) | (y & 7);
    unsigned below = 0, deep = 0;
    float value[8];
    for (int k = 0; k < 8; ++k) {
      below |= static_cast<unsigned>(d[k] < background_) << k;
      deep |= static_cast<unsigned>(d[k] <= -background_) << k;
      value[k] = d[k] < background_ ? static_cast<float>(d[k]) : background_;
    }
    if (below) {
      Leaf*& leaf = leaves_[slot];
      if (!leaf) {
        touch(slot);
        leaf = new Leaf(origin_.offsetBy(x & ~7, y & ~7, row * 8 & ~7), background_, false);
        values_[slot] = leaf->buffer().data();
      }
      // Rounding to float is monotonic: the minimum of the rounded terms is the rounded minimum.
      float* at = values_[slot] + line * 8;
      for (int k = 0; k < 8; ++k) at[k] = std::min(at[k], value[k]);
      written_[slot][line] |= static_cast<std::uint8_t>(below);
    }
    if (deep) {
      touch(slot);
      inside_[slot][line] |= static_cast<std::uint8_t>(deep);
    }
    return below;
  }
  // Voxels z0..z1 of column (x, y) lie deeper inside than the band.
  void mark_inside(int x, int y, int z0, int z1) {
    const int line = ((x & 7) << 3) | (y & 7);
    for (int z = z0; z <= z1;) {
      const int slot = slot_of(x, y, z), end = std::min(z1, (z | 7));
      touch(slot);
      inside_[slot][line] |= static_cast<std::uint8_t>((0xFFu >> (7 - (end - z))) << (z & 7));
      z = end + 1;
    }
  }
  // Hands the leaves with band voxels to `tree`, their inactive voxels signed by OpenVDB's own
  // scanline flood fill while they are in cache (signedFloodFill then does only the tiles).
  // Voxels written but inside go back to the background first, as every inactive voxel is.
  void emit(openvdb::FloatTree& tree, const openvdb::tools::SignedFloodFillOp<openvdb::FloatTree>& sign) {
    for (int slot = 0; slot < kSlots; ++slot) {
      Leaf* leaf = leaves_[slot];
      if (!leaf) continue;
      Leaf::NodeMaskType active;
      std::uint64_t any = 0;
      for (int w = 0; w < 8; ++w) {
        std::uint64_t written, inside;
        std::memcpy(&written, written_[slot] + 8 * w, 8);
        std::memcpy(&inside, inside_[slot] + 8 * w, 8);
        active.template getWord<std::uint64_t>(static_cast<openvdb::Index>(w)) = written & ~inside;
        any |= written & ~inside;
        for (std::uint64_t off = written & inside; off != 0; off &= off - 1) {
          values_[slot][w * 64 + __builtin_ctzll(off)] = background_;
        }
      }
      if (!any) continue;
      leaf->setValueMask(active);
      sign(*leaf);
      tree.addLeaf(leaf);
      leaves_[slot] = nullptr;
    }
  }

 private:
  static constexpr int kSlots = kBrickLeaves * kBrickLeaves * kBrickLeaves;
  static_assert(kSlots <= 64, "one bit per leaf in touched_");
  static int slot_of(int x, int y, int z) { return ((x >> 3) * kBrickLeaves + (y >> 3)) * kBrickLeaves + (z >> 3); }
  void touch(int slot) {
    const std::uint64_t bit = std::uint64_t{1} << slot;
    if (touched_ & bit) return;
    touched_ |= bit;
    std::memset(written_[slot], 0, sizeof(written_[slot]));
    std::memset(inside_[slot], 0, sizeof(inside_[slot]));
  }

  openvdb::Coord origin_;
  float background_;
  std::uint64_t touched_ = 0;
  Leaf* leaves_[kSlots] = {};
  float* values_[kSlots] = {};
  // One byte per row of 8 voxels along z, bit k for z = 8 row + k.
  std::uint8_t written_[kSlots][64];
  std::uint8_t inside_[kSlots][64];
};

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
  double widest = 0.0;
  for (std::size_t i = 0; i < tree.size(); ++i) {
    radius[i] = std::max(static_cast<double>(tree.radius[i]), floor_radius);
    clamped += radius[i] > tree.radius[i];
    widest = std::max(widest, radius[i]);
  }
  const double fillet = settings.fillet;
  // Bricks are keyed by 21 bits an axis (below), so what the band reaches must lie within 2^25
  // voxels of the origin.
  {
    Vec3d lo(tree.positions.front()), hi(lo);
    for (const Vec3d& p : tree.positions) {
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
    }
    const double margin = widest + background + 1.25 * std::max(fillet, 0.0) + 2 * vs;
    volume::check_voxel_reach(lo, hi, margin, vs, "the skeleton's level set", static_cast<double>(1 << 20) * kBrick - 2 * kBrick);
  }
  std::vector<Segment> segments;
  for (std::size_t i = 0; i < tree.size(); ++i) {
    const std::int32_t p = tree.parent[i];
    if (p >= 0) {
      segments.push_back({tree.positions[static_cast<std::size_t>(p)], tree.positions[i], radius[static_cast<std::size_t>(p)], radius[i]});
    } else {
      segments.push_back({tree.positions[i], tree.positions[i], radius[i], radius[i]});
    }
  }
  // The budget: an upper bound of the active voxels, from the segments' band shells and the
  // joints' spheres (voxel_bound.cpp has the proof), found before anything is allocated.
  const double bound = active_voxel_bound(tree, radius, vs, grid.half_width, fillet);
  if (!(bound <= static_cast<double>(grid.max_voxels))) {
    throw RuntimeError("the skeleton's level set would hold up to " + format_number(bound) +
                       " active voxels, over the budget of " + format_number(static_cast<double>(grid.max_voxels)) +
                       " (--max-voxels); use a larger voxel size");
  }

  std::vector<Cone> cones;
  cones.reserve(segments.size());
  for (const Segment& g : segments) cones.emplace_back(g);
  // The field's terms: each cone, and with a fillet each pair of cones that meet at a fork.
  // Segment i runs from node i's parent to node i (a lone root: a ball). Two segments blend when
  // they meet at a branching node: one ends where the other starts, or both start there.
  std::vector<Term> terms;
  for (std::uint32_t s = 0; s < cones.size(); ++s) terms.push_back({s, kNoPartner});
  if (fillet > 0) {
    std::vector<std::vector<std::uint32_t>> children(tree.size());
    for (std::size_t i = 0; i < tree.size(); ++i) {
      if (tree.parent[i] >= 0) children[static_cast<std::size_t>(tree.parent[i])].push_back(static_cast<std::uint32_t>(i));
    }
    for (std::uint32_t i = 0; i < tree.size(); ++i) {
      const std::vector<std::uint32_t>& c = children[i];
      if (c.size() < 2) continue;
      for (std::size_t m = 0; m < c.size(); ++m) {
        terms.push_back({i, c[m]});
        for (std::size_t n = m + 1; n < c.size(); ++n) terms.push_back({c[m], c[n]});
      }
    }
  }
  // A term can only be below the background where its cones are within `reach` of their axes:
  // a cone's distance below the background, a fork's smooth minimum below it (it is at least the
  // smaller distance less fillet / 4, and the larger within one fillet of it). A part in a
  // thousand of a voxel wider, so that the spans' rounding never loses a voxel.
  const double blend_reach = fillet > 0 ? 1.25 * fillet : 0.0;
  auto reach = [&](const Term& t, std::uint32_t cone) {
    const Segment& g = segments[cone];
    return std::max(g.ra, g.rb) + background + (t.partner == kNoPartner ? 0.0 : blend_reach) + 1e-3 * vs;
  };
  // The voxel box a term can touch, inclusive.
  auto term_box = [&](const Term& t, openvdb::CoordBBox& box) {
    box = openvdb::CoordBBox(openvdb::Coord::min(), openvdb::Coord::max());
    for (const std::uint32_t cone : {t.cone, t.partner}) {
      if (cone == kNoPartner) continue;
      const Segment& g = segments[cone];
      const double r = reach(t, cone);
      const openvdb::CoordBBox own(
          openvdb::Coord(static_cast<int>(std::ceil((std::min(g.a.x, g.b.x) - r) / vs)), static_cast<int>(std::ceil((std::min(g.a.y, g.b.y) - r) / vs)),
                         static_cast<int>(std::ceil((std::min(g.a.z, g.b.z) - r) / vs))),
          openvdb::Coord(static_cast<int>(std::floor((std::max(g.a.x, g.b.x) + r) / vs)), static_cast<int>(std::floor((std::max(g.a.y, g.b.y) + r) / vs)),
                         static_cast<int>(std::floor((std::max(g.a.z, g.b.z) + r) / vs))));
      box.intersect(own);
    }
  };

  // Terms bucketed by the bricks their box overlaps; each brick is then one task.
  if (terms.size() >= kInteriorFlag) throw RuntimeError("the skeleton has too many segments to voxelize");
  std::vector<std::pair<std::uint64_t, std::uint32_t>> touches;
  auto key = [](std::int64_t x, std::int64_t y, std::int64_t z) {
    return (static_cast<std::uint64_t>(x + (1 << 20)) << 42) | (static_cast<std::uint64_t>(y + (1 << 20)) << 21) |
           static_cast<std::uint64_t>(z + (1 << 20));
  };
  const double brick_half = std::sqrt(3.0) * (kBrick / 2.0) * vs;
  for (std::uint32_t t = 0; t < terms.size(); ++t) {
    openvdb::CoordBBox box;
    term_box(terms[t], box);
    if (box.empty()) continue;
    const Term& term = terms[t];
    for (int bx = box.min().x() >> kBrickLog2; bx <= box.max().x() >> kBrickLog2; ++bx)
      for (int by = box.min().y() >> kBrickLog2; by <= box.max().y() >> kBrickLog2; ++by)
        for (int bz = box.min().z() >> kBrickLog2; bz <= box.max().z() >> kBrickLog2; ++bz) {
          const Vec3d centre((bx * kBrick + kBrick / 2.0 - 0.5) * vs, (by * kBrick + kBrick / 2.0 - 0.5) * vs,
                             (bz * kBrick + kBrick / 2.0 - 0.5) * vs);
          // Farther out than this: no voxel of the brick where the term is below the background.
          // Deeper in: the whole brick lies inside the tree, which the flood fill takes care of;
          // the brick is then marked so that no term is written into it.
          const double d = cones[term.cone].distance(centre);
          const double far = term.partner == kNoPartner ? d : std::max(d, cones[term.partner].distance(centre));
          if (far > brick_half + background + (term.partner == kNoPartner ? 0.0 : blend_reach)) continue;
          const bool deep = term.partner == kNoPartner && d < -brick_half - background;
          touches.emplace_back(key(bx, by, bz), deep ? (t | kInteriorFlag) : t);
        }
  }
  std::sort(touches.begin(), touches.end());
  std::vector<std::size_t> starts;
  for (std::size_t k = 0; k < touches.size(); ++k) {
    if (k == 0 || touches[k].first != touches[k - 1].first) starts.push_back(k);
  }
  starts.push_back(touches.size());

  tbb::enumerable_thread_specific<openvdb::FloatTree> trees(background);
  const openvdb::tools::SignedFloodFillOp<openvdb::FloatTree> sign(background, -background);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, starts.size() - 1, 1), [&](const auto& range) {
    throw_if_interrupted();
    openvdb::FloatTree& local = trees.local();
    // By the distance's 1-Lipschitz bound, with a margin far above its rounding: how many voxels
    // past one at `excess` beyond a threshold are beyond it too.
    auto skip = [&](double excess) { return static_cast<int>(std::min(std::max(std::floor(excess / vs - 1e-6), 0.0), 1e6)); };
    const double slack = 1e-7 * vs;
    for (std::size_t b = range.begin(); b != range.end(); ++b) {
      const std::uint64_t k = touches[starts[b]].first;
      const int bx = static_cast<int>(static_cast<std::int64_t>(k >> 42) - (1 << 20));
      const int by = static_cast<int>(static_cast<std::int64_t>((k >> 21) & 0x1FFFFF) - (1 << 20));
      const int bz = static_cast<int>(static_cast<std::int64_t>(k & 0x1FFFFF) - (1 << 20));
      bool interior = false;
      for (std::size_t t = starts[b]; t < starts[b + 1]; ++t) interior = interior || (touches[t].second & kInteriorFlag);
      if (interior) continue;
      const openvdb::Coord origin(bx * kBrick, by * kBrick, bz * kBrick);
      const openvdb::CoordBBox brick(origin, origin.offsetBy(kBrick - 1));
      BrickLeaves leaves(origin, background);
      double px[8], py[8], pz[8], d[8], e[8], lo[8], hi[8], lo2[8], hi2[8];
      for (std::size_t t = starts[b]; t < starts[b + 1]; ++t) {
        const Term& term = terms[touches[t].second];
        const Cone& cone = cones[term.cone];
        openvdb::CoordBBox box;
        term_box(term, box);
        box.intersect(brick);
        const double cone_reach = reach(term, term.cone);
        for (int x = box.min().x(); x <= box.max().x(); ++x)
          for (int y8 = box.min().y(); y8 <= box.max().y(); y8 += 8) {
            // Scanlines: each column's span in closed form, eight columns at once, so that the
            // distance is taken only there.
            for (int l = 0; l < 8; ++l) py[l] = (y8 + l) * vs;
            capsule_spans8(cone, cone_reach, x * vs, py, lo, hi);
            if (term.partner != kNoPartner) {
              capsule_spans8(cones[term.partner], reach(term, term.partner), x * vs, py, lo2, hi2);
              for (int l = 0; l < 8; ++l) lo[l] = std::max(lo[l], lo2[l]), hi[l] = std::min(hi[l], hi2[l]);
            }
            std::fill(std::begin(px), std::end(px), x * vs);
            const int lx = x - origin.x();
            for (int l = 0; l < 8 && y8 + l <= box.max().y(); ++l) {
              if (!(lo[l] <= hi[l])) continue;
              const int y = y8 + l, ly = y - origin.y();
              const int z0 = static_cast<int>(std::max(std::ceil(lo[l] / vs), static_cast<double>(box.min().z()))) - origin.z();
              const int z1 = static_cast<int>(std::min(std::floor(hi[l] / vs), static_cast<double>(box.max().z()))) - origin.z();
              std::fill(std::begin(py), std::end(py), y * vs);
              bool entered = false;
              // Whole rows of a leaf, 8 voxels along z; those outside the span get their exact
              // values too, which is harmless.
              for (int row = z0 >> 3; row <= z1 >> 3;) {
                for (int m = 0; m < 8; ++m) pz[m] = (origin.z() + row * 8 + m) * vs;
                cone.distance8(px, py, pz, d);
                if (term.partner != kNoPartner) {
                  cones[term.partner].distance8(px, py, pz, e);
                  for (int m = 0; m < 8; ++m) d[m] = std::fabs(d[m] - e[m]) < fillet ? smooth_min(d[m], e[m], fillet) : std::min(d[m], e[m]);
                  leaves.add_row(lx, ly, row, d);
                  ++row;
                  continue;
                }
                entered = leaves.add_row(lx, ly, row, d) != 0 || entered;
                // A cone's distance is convex along the line outside the cone and 1-Lipschitz
                // everywhere: once above the band past it, it stays above; far above or deep
                // inside, the next voxels are too.
                const double last = d[7];
                const int next = row * 8 + 8;
                if (last >= background + slack) {
                  if (entered) break;
                  row = (next + skip(last - background)) >> 3;
                } else if (last <= -background - slack) {
                  const int deep = std::min(skip(-background - last), z1 - next + 1);
                  if (deep > 0) leaves.mark_inside(lx, ly, next, next + deep - 1);
                  row = (next + deep) >> 3;
                } else {
                  ++row;
                }
              }
            }
          }
      }
      leaves.emit(local, sign);
    }
  });
  throw_if_interrupted();
  auto result = openvdb::FloatGrid::create(background);
  result->setTransform(openvdb::math::Transform::createLinearTransform(vs));
  result->setGridClass(openvdb::GRID_LEVEL_SET);
  // Leaves of different tasks are disjoint, so the merge order does not change the result.
  for (auto& local : trees) result->tree().merge(local, openvdb::MERGE_ACTIVE_STATES);
  openvdb::tools::signedFloodFill(result->tree(), true, 1, 1);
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
