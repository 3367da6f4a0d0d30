// Triangles are binned into the 8^3 leaves their grown boxes touch, and each leaf then takes, for
// its 512 voxels, the minimum distance over its triangles. A leaf is one task and owns its
// voxels, so there are no races and no merge, and the minimum is the same whatever the order.
// The distance runs over a row of 8 voxels at once, branch-free, so that it vectorizes.
#include "volume/triangle_band.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/interrupt.h"

namespace scatree::volume {
namespace {

using Leaf = openvdb::FloatTree::LeafNodeType;
constexpr int kDim = 8;  // Leaf::DIM
static_assert(Leaf::DIM == kDim, "leaves of 8^3 voxels");

// Leaf indices (coordinate >> 3) in 21 bits each, so that one integer orders them z, y, x.
constexpr std::int64_t kKeyBias = std::int64_t(1) << 20;
std::uint64_t leaf_key(std::int64_t lx, std::int64_t ly, std::int64_t lz) {
  return (static_cast<std::uint64_t>(lz + kKeyBias) << 42) | (static_cast<std::uint64_t>(ly + kKeyBias) << 21) |
         static_cast<std::uint64_t>(lx + kKeyBias);
}
std::int64_t key_axis(std::uint64_t key, int axis) {
  return static_cast<std::int64_t>((key >> (21 * axis)) & ((std::uint64_t(1) << 21) - 1)) - kKeyBias;
}

struct Entry {
  std::uint64_t leaf;
  std::uint32_t triangle;
  bool operator<(const Entry& o) const { return leaf != o.leaf ? leaf < o.leaf : triangle < o.triangle; }
};

// The voxels whose centres lie within `band` of the triangle's box, per axis, inclusive.
struct Span {
  std::int64_t lo[3], hi[3];
};

// One triangle in a leaf's own coordinates (voxels, origin at the leaf's first voxel), with what
// the distance needs: edges, their inverse squared lengths (0 for a point edge), the normal,
// and each edge's in-plane normal pointing into the triangle.
struct Local {
  float a[3], b[3], c[3];
  float e0[3], e1[3], e2[3];
  float inv0, inv1, inv2;
  float n[3], inv_n2;  // inv_n2 is 0 for a triangle with no area: then only the edges count
  float m0[3], m1[3], m2[3];
};

void cross(const float* u, const float* v, float* w) {
  w[0] = u[1] * v[2] - u[2] * v[1];
  w[1] = u[2] * v[0] - u[0] * v[2];
  w[2] = u[0] * v[1] - u[1] * v[0];
}
float dot(const float* u, const float* v) { return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]; }
float inverse_or_zero(float x) { return x > 0 ? 1.0f / x : 0.0f; }

Local localize(const Vec3d& a, const Vec3d& b, const Vec3d& c, const openvdb::Coord& origin) {
  Local t;
  for (int i = 0; i < 3; ++i) {
    t.a[i] = static_cast<float>(a[i] - origin[i]);
    t.b[i] = static_cast<float>(b[i] - origin[i]);
    t.c[i] = static_cast<float>(c[i] - origin[i]);
  }
  for (int i = 0; i < 3; ++i) {
    t.e0[i] = t.b[i] - t.a[i];
    t.e1[i] = t.c[i] - t.b[i];
    t.e2[i] = t.a[i] - t.c[i];
  }
  t.inv0 = inverse_or_zero(dot(t.e0, t.e0));
  t.inv1 = inverse_or_zero(dot(t.e1, t.e1));
  t.inv2 = inverse_or_zero(dot(t.e2, t.e2));
  cross(t.e0, t.e1, t.n);
  const float n2 = dot(t.n, t.n);
  t.inv_n2 = std::isnormal(n2) && std::isfinite(1.0f / n2) ? 1.0f / n2 : 0.0f;
  cross(t.n, t.e0, t.m0);
  cross(t.n, t.e1, t.m1);
  cross(t.n, t.e2, t.m2);
  return t;
}

// A row of 8 voxels along z, in GCC's vector types so that the row is one AVX register (or two
// SSE ones): the same operations, lane by lane, as the scalar formula.
typedef float Lanes __attribute__((vector_size(32)));
typedef int Mask __attribute__((vector_size(32)));

inline Lanes lanes_min(Lanes u, Lanes v) { return u < v ? u : v; }

// The squared distance from (x, y, z) to the segment from p along e, e's inverse squared length
// given.
inline Lanes segment2(float x, float y, Lanes z, const float* p, const float* e, float inv) {
  const float dx = x - p[0], dy = y - p[1];
  const Lanes dz = z - p[2];
  Lanes s = (dx * e[0] + dy * e[1] + dz * e[2]) * inv;
  const Lanes zero = {}, one = zero + 1.0f;
  s = s < zero ? zero : s;
  s = s > one ? one : s;
  const Lanes qx = dx - s * e[0], qy = dy - s * e[1], qz = dz - s * e[2];
  return qx * qx + qy * qy + qz * qz;
}

// For every leaf of the band: the minimum squared distance of each of its voxels over the
// triangles binned to it, then the leaf itself. With AVX where the processor has it: the same
// operations in the same order, so the same bits (AVX brings no fused multiply-add, and the
// build turns contraction off).
#if defined(__GNUC__) && defined(__x86_64__)
__attribute__((target_clones("avx", "default")))
#endif
std::unique_ptr<Leaf> leaf_band(const Entry* first, const Entry* last, const std::vector<Span>& spans,
                                const std::vector<Vec3d>& points, const io::Mesh& mesh, float band) {
  const openvdb::Coord origin(static_cast<int>(key_axis(first->leaf, 0) * kDim),
                              static_cast<int>(key_axis(first->leaf, 1) * kDim),
                              static_cast<int>(key_axis(first->leaf, 2) * kDim));
  const float band2 = band * band;
  float best[kDim * kDim * kDim];
  std::fill(best, best + kDim * kDim * kDim, band2);
  for (const Entry* entry = first; entry != last; ++entry) {
    const io::Triangle& tri = mesh.triangles[entry->triangle];
    const Local t = localize(points[tri[0]], points[tri[1]], points[tri[2]], origin);
    const Span& span = spans[entry->triangle];
    int lo[3], hi[3];
    for (int i = 0; i < 3; ++i) {
      lo[i] = static_cast<int>(std::max<std::int64_t>(span.lo[i] - origin[i], 0));
      hi[i] = static_cast<int>(std::min<std::int64_t>(span.hi[i] - origin[i], kDim - 1));
    }
    const bool planar = t.inv_n2 > 0;
    const Lanes zero = {}, lane_z = {0, 1, 2, 3, 4, 5, 6, 7};
    const Mask in_span = (lane_z >= static_cast<float>(lo[2])) & (lane_z <= static_cast<float>(hi[2]));
    // Rows along z, the leaf's fastest axis (OpenVDB's voxel order is x, y, z from slowest).
    for (int x = lo[0]; x <= hi[0]; ++x) {
      for (int y = lo[1]; y <= hi[1]; ++y) {
        const float fx = static_cast<float>(x), fy = static_cast<float>(y);
        Lanes d2 = lanes_min(lanes_min(segment2(fx, fy, lane_z, t.a, t.e0, t.inv0), segment2(fx, fy, lane_z, t.b, t.e1, t.inv1)),
                             segment2(fx, fy, lane_z, t.c, t.e2, t.inv2));
        if (planar) {
          // Over the triangle's interior the nearest point is in its plane.
          const float ax = fx - t.a[0], ay = fy - t.a[1];
          const Lanes az = lane_z - t.a[2];
          const Lanes s0 = ax * t.m0[0] + ay * t.m0[1] + az * t.m0[2];
          const Lanes s1 = (fx - t.b[0]) * t.m1[0] + (fy - t.b[1]) * t.m1[1] + (lane_z - t.b[2]) * t.m1[2];
          const Lanes s2 = (fx - t.c[0]) * t.m2[0] + (fy - t.c[1]) * t.m2[1] + (lane_z - t.c[2]) * t.m2[2];
          const Lanes plane = ax * t.n[0] + ay * t.n[1] + az * t.n[2];
          const Mask inside = (s0 >= zero) & (s1 >= zero) & (s2 >= zero);
          d2 = inside ? plane * plane * t.inv_n2 : d2;
        }
        float* row = best + (x * kDim + y) * kDim;
        Lanes old;
        std::memcpy(&old, row, sizeof old);
        const Lanes merged = in_span ? lanes_min(old, d2) : old;
        std::memcpy(row, &merged, sizeof merged);
      }
    }
  }
  auto leaf = std::make_unique<Leaf>(origin, band, false);
  bool any = false;
  for (int n = 0; n < kDim * kDim * kDim; ++n) {
    if (best[n] < band2) {
      leaf->setValueOn(static_cast<openvdb::Index>(n), std::sqrt(best[n]));
      any = true;
    }
  }
  if (!any) leaf.reset();
  return leaf;
}

}  // namespace

openvdb::FloatGrid::Ptr triangle_band_distance(const io::Mesh& mesh, double voxel_size, float band) {
  const std::size_t count = mesh.triangles.size();
  std::vector<Vec3d> points(mesh.positions.size());
  tbb::parallel_for(std::size_t(0), points.size(), [&](std::size_t i) { points[i] = Vec3d(mesh.positions[i]) / voxel_size; });

  // Each triangle's voxel span and the number of leaves it touches.
  std::vector<Span> spans(count);
  std::vector<std::uint64_t> offsets(count + 1, 0);
  const std::int64_t limit = kKeyBias * kDim - kDim;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t f = range.begin(); f != range.end(); ++f) {
      const io::Triangle& tri = mesh.triangles[f];
      Span& span = spans[f];
      std::uint64_t leaves = 1;
      for (int i = 0; i < 3; ++i) {
        const double lo = std::min({points[tri[0]][i], points[tri[1]][i], points[tri[2]][i]});
        const double hi = std::max({points[tri[0]][i], points[tri[1]][i], points[tri[2]][i]});
        span.lo[i] = static_cast<std::int64_t>(std::ceil(lo - band));
        span.hi[i] = static_cast<std::int64_t>(std::floor(hi + band));
        if (span.lo[i] < -limit || span.hi[i] > limit) {
          throw RuntimeError("the mesh reaches " + std::to_string(std::max(std::fabs(lo), std::fabs(hi))) +
                             " voxels from the origin, past the " + std::to_string(limit) + " a level set can hold");
        }
        leaves *= static_cast<std::uint64_t>((span.hi[i] >> 3) - (span.lo[i] >> 3) + 1);
      }
      offsets[f + 1] = leaves;
    }
  });
  for (std::size_t f = 0; f < count; ++f) offsets[f + 1] += offsets[f];
  throw_if_interrupted();

  std::vector<Entry> entries(offsets[count]);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t f = range.begin(); f != range.end(); ++f) {
      const Span& span = spans[f];
      std::uint64_t at = offsets[f];
      for (std::int64_t lz = span.lo[2] >> 3; lz <= span.hi[2] >> 3; ++lz) {
        for (std::int64_t ly = span.lo[1] >> 3; ly <= span.hi[1] >> 3; ++ly) {
          for (std::int64_t lx = span.lo[0] >> 3; lx <= span.hi[0] >> 3; ++lx) {
            entries[at++] = {leaf_key(lx, ly, lz), static_cast<std::uint32_t>(f)};
          }
        }
      }
    }
  });
  tbb::parallel_sort(entries.begin(), entries.end());
  throw_if_interrupted();

  std::vector<std::size_t> starts;
  for (std::size_t e = 0; e < entries.size(); ++e) {
    if (e == 0 || entries[e].leaf != entries[e - 1].leaf) starts.push_back(e);
  }
  starts.push_back(entries.size());
  std::vector<std::unique_ptr<Leaf>> leaves(starts.size() - 1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves.size(), 16), [&](const tbb::blocked_range<std::size_t>& range) {
    throw_if_interrupted();
    for (std::size_t l = range.begin(); l != range.end(); ++l) {
      leaves[l] = leaf_band(entries.data() + starts[l], entries.data() + starts[l + 1], spans, points, mesh, band);
    }
  });

  auto grid = openvdb::FloatGrid::create(band);
  for (auto& leaf : leaves) {
    if (leaf) grid->tree().addLeaf(leaf.release());
  }
  return grid;
}

}  // namespace scatree::volume
