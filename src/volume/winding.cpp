#include "volume/winding.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "core/error.h"
#include "core/interrupt.h"

namespace scatree::volume {
namespace {

constexpr std::uint32_t kLeafTriangles = 8;
// Points a side of the blocks that share a traversal: the voxels left to evaluate one by one lie
// near the surface, the cells' corners farther from it.
constexpr std::int64_t kVoxelBlock = 4, kCornerBlock = 2;
static_assert(kVoxelBlock * kVoxelBlock * kVoxelBlock <= static_cast<std::int64_t>(WindingNumber::kMaxBatch));

// Van Oosterom and Strackee (1983): the signed solid angle of triangle abc seen from p, positive
// from behind a counter-clockwise (outward) face.
double solid_angle(const Vec3d& a_world, const Vec3d& b_world, const Vec3d& c_world, const Vec3d& p) {
  const Vec3d a = a_world - p, b = b_world - p, c = c_world - p;
  const double la = a.length(), lb = b.length(), lc = c.length();
  const double numerator = a ^ (b % c);
  const double denominator = la * lb * lc + (a ^ b) * lc + (b ^ c) * la + (c ^ a) * lb;
  return 2 * std::atan2(numerator, denominator);
}

// The clusters a median split of `triangles` makes, so that a subtree's place in the array is
// known before it is built and both halves can be built at once.
std::uint32_t cluster_count(std::uint32_t triangles) {
  return triangles <= kLeafTriangles ? 1 : 1 + cluster_count(triangles / 2) + cluster_count(triangles - triangles / 2);
}

// Where r_i r_j and r_i r_j r_k land among Node's monomials.
int quadratic_slot(int i, int j) {
  if (i == j) return i;
  return i + j + 2;  // xy 3, xz 4, yz 5
}

int cubic_slot(int i, int j, int k) {
  int power[3] = {0, 0, 0};
  ++power[i];
  ++power[j];
  ++power[k];
  if (power[0] == 3) return 0;
  if (power[1] == 3) return 1;
  if (power[2] == 3) return 2;
  if (power[0] == 2) return power[1] ? 3 : 4;
  if (power[1] == 2) return power[0] ? 5 : 6;
  if (power[2] == 2) return power[0] ? 7 : 8;
  return 9;
}

}  // namespace

// The flux of f(x) = (x - p) / |x - p|^3 through the cluster, f expanded about the centre to
// second order: f's value against the normal, its gradient against the first moment, half its
// Hessian against the second. (rx, ry, rz) = centre - p, not zero.
inline double WindingNumber::far_field(const Node& c, double rx, double ry, double rz) {
  const double d2 = rx * rx + ry * ry + rz * rz;
  const double inverse_d2 = 1.0 / d2;
  const double inverse_d3 = inverse_d2 / std::sqrt(d2);
  const double first = c.normal[0] * rx + c.normal[1] * ry + c.normal[2] * rz;
  const double quadratic = c.quadratic[0] * rx * rx + c.quadratic[1] * ry * ry + c.quadratic[2] * rz * rz +
                           c.quadratic[3] * rx * ry + c.quadratic[4] * rx * rz + c.quadratic[5] * ry * rz;
  const double linear = c.linear[0] * rx + c.linear[1] * ry + c.linear[2] * rz;
  const double cubic = rx * (rx * (c.cubic[0] * rx + c.cubic[3] * ry + c.cubic[4] * rz) + ry * (c.cubic[5] * ry + c.cubic[9] * rz) +
                             c.cubic[7] * rz * rz) +
                       ry * ry * (c.cubic[1] * ry + c.cubic[6] * rz) + rz * rz * (c.cubic[8] * ry + c.cubic[2] * rz);
  return (first + c.trace + quadratic * inverse_d2 + (linear + cubic * inverse_d2) * inverse_d2) * inverse_d3;
}

WindingNumber::WindingNumber(const io::Mesh& mesh, double accuracy) : accuracy_(accuracy) {
  if (!(accuracy > 0)) throw RuntimeError("the winding number's accuracy must be positive");
  std::vector<Corners> corners(mesh.triangles.size());
  std::vector<Item> items(mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    corners[f] = {Vec3d(mesh.positions[t[0]]), Vec3d(mesh.positions[t[1]]), Vec3d(mesh.positions[t[2]])};
    items[f] = {(corners[f].a + corners[f].b + corners[f].c) / 3.0, static_cast<std::uint32_t>(f)};
  }
  if (items.empty()) return;
  const auto count = static_cast<std::uint32_t>(items.size());
  std::vector<Cluster> clusters(cluster_count(count));
  triangles_.resize(count);
  build(0, 0, count, items, corners, clusters);
  nodes_.resize(clusters.size());
  for (std::size_t index = 0; index < clusters.size(); ++index) {
    const Cluster& c = clusters[index];
    Node& node = nodes_[index];
    for (int a = 0; a < 3; ++a) {
      node.center[a] = c.center[a];
      node.normal[a] = c.normal[a];
    }
    node.far_radius2 = accuracy * accuracy * c.radius * c.radius;
    // The terms of Cluster's expansion, -3 (r.M.r) and (-1.5 sum (2 D_iij r_j + r_i D_ijj)
    // + 7.5 D_ijk r_i r_j r_k / d^2), by monomial.
    node.trace = c.moment[0][0] + c.moment[1][1] + c.moment[2][2];
    for (int j = 0; j < 3; ++j) {
      double linear = 0;
      for (int i = 0; i < 3; ++i) linear += 2 * c.second_moment[i][i][j] + c.second_moment[j][i][i];
      node.linear[j] = -1.5 * linear;
    }
    for (double& q : node.quadratic) q = 0;
    for (double& q : node.cubic) q = 0;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        node.quadratic[quadratic_slot(i, j)] += -3 * c.moment[i][j];
        for (int k = 0; k < 3; ++k) node.cubic[cubic_slot(i, j, k)] += 7.5 * c.second_moment[i][j][k];
      }
    }
    node.first = c.first;
    node.count = c.count;
    node.right = c.right;
  }
}

// Median split along the longest axis of the centroids' bounds. Ties break by triangle index, so
// the hierarchy depends neither on the sort's implementation nor on the thread count.
void WindingNumber::build(std::uint32_t index, std::uint32_t first, std::uint32_t count, std::vector<Item>& items,
                          const std::vector<Corners>& corners, std::vector<Cluster>& clusters) {
  const auto begin = items.begin() + first, end = begin + count;
  Cluster cluster;
  cluster.first = first;
  cluster.count = count;
  if (count <= kLeafTriangles) {
    double area = 0;
    Vec3d weighted(0.0), mean(0.0);
    cluster.lo = cluster.hi = corners[begin->triangle].a;
    for (std::uint32_t slot = first; slot < first + count; ++slot) {
      const Corners& t = triangles_[slot] = corners[items[slot].triangle];
      const Vec3d area_normal = ((t.b - t.a) % (t.c - t.a)) * 0.5;
      cluster.normal += area_normal;
      area += area_normal.length();
      weighted += items[slot].centroid * area_normal.length();
      mean += items[slot].centroid;
      for (const Vec3d& v : {t.a, t.b, t.c}) {
        for (int a = 0; a < 3; ++a) {
          cluster.lo[a] = std::min(cluster.lo[a], v[a]);
          cluster.hi[a] = std::max(cluster.hi[a], v[a]);
        }
      }
    }
    cluster.area = area;
    cluster.center = area > 0 ? weighted / area : mean / static_cast<double>(count);
    for (std::uint32_t slot = first; slot < first + count; ++slot) {
      const Corners& t = triangles_[slot];
      const Vec3d area_normal = ((t.b - t.a) % (t.c - t.a)) * 0.5;
      const Vec3d offset = items[slot].centroid - cluster.center;
      // The integral of (x - c)(x - c)^T over the triangle: area / 12 (sum of v v^T + s s^T),
      // with v its corners and s their sum, relative to the centre c.
      const Vec3d relative[3] = {t.a - cluster.center, t.b - cluster.center, t.c - cluster.center};
      const Vec3d sum = relative[0] + relative[1] + relative[2];
      for (int j = 0; j < 3; ++j) {
        for (int k = 0; k < 3; ++k) {
          double integral = sum[j] * sum[k];
          for (const Vec3d& v : relative) integral += v[j] * v[k];
          integral /= 12;  // times the area, which area_normal carries
          for (int i = 0; i < 3; ++i) cluster.second_moment[i][j][k] += area_normal[i] * integral;
        }
      }
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) cluster.moment[i][j] += area_normal[i] * offset[j];
      }
    }
  } else {
    Vec3d lo = begin->centroid, hi = lo;
    for (auto it = begin; it != end; ++it) {
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], it->centroid[a]);
        hi[a] = std::max(hi[a], it->centroid[a]);
      }
    }
    const Vec3d extent = hi - lo;
    const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    const std::uint32_t half = count / 2;
    std::nth_element(begin, begin + half, end, [axis](const Item& p, const Item& q) {
      return p.centroid[axis] != q.centroid[axis] ? p.centroid[axis] < q.centroid[axis] : p.triangle < q.triangle;
    });
    const std::uint32_t left = index + 1, right = index + 1 + cluster_count(half);
    auto build_left = [&] { build(left, first, half, items, corners, clusters); };
    auto build_right = [&] { build(right, first + half, count - half, items, corners, clusters); };
    if (count > 4096) {
      tbb::parallel_invoke(build_left, build_right);
    } else {
      build_left();
      build_right();
    }
    const Cluster& l = clusters[left];
    const Cluster& r = clusters[right];
    cluster.right = right;
    cluster.normal = l.normal + r.normal;
    cluster.area = l.area + r.area;
    cluster.center = cluster.area > 0 ? (l.center * l.area + r.center * r.area) / cluster.area : (l.center + r.center) * 0.5;
    for (int a = 0; a < 3; ++a) {
      cluster.lo[a] = std::min(l.lo[a], r.lo[a]);
      cluster.hi[a] = std::max(l.hi[a], r.hi[a]);
    }
    // Moments move to the new centre: x - center = (x - child centre) + shift.
    for (const Cluster* child : {&l, &r}) {
      const Vec3d shift = child->center - cluster.center;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
          cluster.moment[i][j] += child->moment[i][j] + child->normal[i] * shift[j];
          for (int k = 0; k < 3; ++k) {
            cluster.second_moment[i][j][k] += child->second_moment[i][j][k] + shift[j] * child->moment[i][k] +
                                              child->moment[i][j] * shift[k] + child->normal[i] * shift[j] * shift[k];
          }
        }
      }
    }
  }
  double radius2 = 0;  // to the farthest corner of the bounds
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3d v(corner & 1 ? cluster.hi.x : cluster.lo.x, corner & 2 ? cluster.hi.y : cluster.lo.y,
                  corner & 4 ? cluster.hi.z : cluster.lo.z);
    radius2 = std::max(radius2, (v - cluster.center).length2());
  }
  cluster.radius = std::sqrt(radius2);
  clusters[index] = cluster;
}

double WindingNumber::at(const Vec3d& point) const {
  double winding = 0;
  at(&point, 1, point, point, &winding);
  return winding;
}

// With AVX where the processor has it: twice the lanes, the same operations in the same order
// and so the same bits (AVX brings no fused multiply-add).
#if defined(__GNUC__) && defined(__x86_64__)
__attribute__((target_clones("avx", "default")))
#endif
void WindingNumber::at(const Vec3d* points, std::size_t count, const Vec3d& box_lo, const Vec3d& box_hi,
                       double* winding) const {
  if (count > kMaxBatch) {
    throw RuntimeError("the winding number takes at most " + std::to_string(kMaxBatch) + " points at once, not " + std::to_string(count));
  }
  // Structure of arrays, so that the far-field loop over the points vectorizes.
  double x[kMaxBatch], y[kMaxBatch], z[kMaxBatch], total[kMaxBatch];  // total: far fields' solid angle
  // The near triangles' solid angles 2 atan2(numerator, denominator) are summed as the argument
  // of the product of the complex numbers (denominator, numerator), plus 2 pi for each time the
  // product's argument wrapped past pi: one atan2 a point rather than one a triangle.
  double product_re[kMaxBatch], product_im[kMaxBatch], wraps[kMaxBatch];
  for (std::size_t q = 0; q < count; ++q) {
    x[q] = points[q].x;
    y[q] = points[q].y;
    z[q] = points[q].z;
    total[q] = 0;
    product_re[q] = 1;
    product_im[q] = 0;
    wraps[q] = 0;
  }
  std::uint32_t stack[64];
  int top = 0;
  if (!nodes_.empty()) stack[top++] = 0;
  while (top > 0) {
    const std::uint32_t index = stack[--top];
    const Node& c = nodes_[index];
    double box_d2 = 0;  // from the centre to the nearest point of the box
    for (int a = 0; a < 3; ++a) {
      const double gap = std::max({box_lo[a] - c.center[a], c.center[a] - box_hi[a], 0.0});
      box_d2 += gap * gap;
    }
    if (box_d2 > c.far_radius2) {
      for (std::size_t q = 0; q < count; ++q) total[q] += far_field(c, c.center[0] - x[q], c.center[1] - y[q], c.center[2] - z[q]);
    } else if (c.right == 0) {
      // The points far enough from the leaf on their own take its expansion, as at(point) would;
      // the rest, gathered, its triangles.
      std::size_t near[kMaxBatch];
      std::size_t near_count = 0;
      double far[kMaxBatch];  // 1 or 0
      for (std::size_t q = 0; q < count; ++q) {
        const double rx = c.center[0] - x[q], ry = c.center[1] - y[q], rz = c.center[2] - z[q];
        far[q] = static_cast<double>(rx * rx + ry * ry + rz * rz > c.far_radius2);
      }
      // Evaluated for every point, so that the loop vectorizes; a near one's offset (maybe zero)
      // is replaced and its term dropped.
      for (std::size_t q = 0; q < count; ++q) {
        const double rx = far[q] > 0 ? c.center[0] - x[q] : 1.0, ry = c.center[1] - y[q], rz = c.center[2] - z[q];
        total[q] += far[q] * far_field(c, rx, ry, rz);
      }
      for (std::size_t q = 0; q < count; ++q) {
        if (far[q] == 0) near[near_count++] = q;
      }
      double px[kMaxBatch], py[kMaxBatch], pz[kMaxBatch], pre[kMaxBatch], pim[kMaxBatch], pwraps[kMaxBatch];
      for (std::size_t n = 0; n < near_count; ++n) {
        px[n] = x[near[n]];
        py[n] = y[near[n]];
        pz[n] = z[near[n]];
        pre[n] = product_re[near[n]];
        pim[n] = product_im[near[n]];
        pwraps[n] = wraps[near[n]];
      }
      for (std::uint32_t k = c.first; k < c.first + c.count; ++k) {
        const Corners& t = triangles_[k];
        for (std::size_t q = 0; q < near_count; ++q) {
          const double ax = t.a.x - px[q], ay = t.a.y - py[q], az = t.a.z - pz[q];
          const double bx = t.b.x - px[q], by = t.b.y - py[q], bz = t.b.z - pz[q];
          const double cx = t.c.x - px[q], cy = t.c.y - py[q], cz = t.c.z - pz[q];
          const double la = std::sqrt(ax * ax + ay * ay + az * az), lb = std::sqrt(bx * bx + by * by + bz * bz),
                       lc = std::sqrt(cx * cx + cy * cy + cz * cz);
          const double numerator = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx);
          const double denominator = la * lb * lc + (ax * bx + ay * by + az * bz) * lc + (bx * cx + by * cy + bz * cz) * la +
                                     (cx * ax + cy * ay + cz * az) * lb;
          // Scaled to |re| + |im| = 1; a point on the triangle's corner gives 1, no angle.
          const double norm = std::fabs(numerator) + std::fabs(denominator);
          const double inverse = 1.0 / (norm > 0 ? norm : 1.0);
          const double re = denominator * inverse + static_cast<double>(norm == 0), im = numerator * inverse;
          const double next_re = pre[q] * re - pim[q] * im;
          const double next_im = pre[q] * im + pim[q] * re;
          const double up = static_cast<double>(pim[q] >= 0) * static_cast<double>(im >= 0) * static_cast<double>(next_im < 0);
          const double down = static_cast<double>(pim[q] < 0) * static_cast<double>(im < 0) * static_cast<double>(next_im >= 0);
          pwraps[q] += up - down;
          pre[q] = next_re;
          pim[q] = next_im;
        }
      }
      // Each factor has a modulus of at least 1 / sqrt 2; rescale before the product underflows.
      for (std::size_t n = 0; n < near_count; ++n) {
        const double inverse = 1.0 / (std::fabs(pre[n]) + std::fabs(pim[n]));
        product_re[near[n]] = pre[n] * inverse;
        product_im[near[n]] = pim[n] * inverse;
        wraps[near[n]] = pwraps[n];
      }
    } else {
      stack[top++] = c.right;
      stack[top++] = index + 1;
    }
  }
  for (std::size_t q = 0; q < count; ++q) {
    const double near = 2 * (std::atan2(product_im[q], product_re[q]) + 2 * kPi * wraps[q]);
    winding[q] = (total[q] + near) / (4 * kPi);
  }
}

double WindingNumber::exact_at(const Vec3d& point) const {
  double total = 0;
  for (const Corners& t : triangles_) total += solid_angle(t.a, t.b, t.c, point);
  return total / (4 * kPi);
}

namespace {

Vec3d voxel_centre(const VoxelBox& box, double voxel_size, std::int64_t x, std::int64_t y, std::int64_t z) {
  return Vec3d(static_cast<double>(box.origin[0] + x) * voxel_size, static_cast<double>(box.origin[1] + y) * voxel_size,
               static_cast<double>(box.origin[2] + z) * voxel_size);
}

// The winding number at the points of a lattice `spacing` voxels apart, from the box's first
// voxel, `size` points along each axis (X fastest), where `wanted(index)`; `store(index, value)`
// takes each. Blocks of `block`^3 points share one traversal, and each block's box is that of
// all its points, wanted or not, so that a value depends on where its point is alone.
template <typename Wanted, typename Store>
void winding_on_lattice(const WindingNumber& winding, const VoxelBox& box, double voxel_size, std::int64_t spacing,
                        const std::array<std::int64_t, 3>& size, std::int64_t block, const Wanted& wanted, const Store& store) {
  std::array<std::int64_t, 3> blocks{};
  for (int a = 0; a < 3; ++a) blocks[a] = (size[a] + block - 1) / block;
  auto point = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
    return voxel_centre(box, voxel_size, x * spacing, y * spacing, z * spacing);
  };
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, blocks[0] * blocks[1] * blocks[2], 16), [&](const tbb::blocked_range<std::int64_t>& range) {
    throw_if_interrupted();
    Vec3d points[WindingNumber::kMaxBatch];
    double values[WindingNumber::kMaxBatch];
    std::size_t indices[WindingNumber::kMaxBatch];
    for (std::int64_t b = range.begin(); b != range.end(); ++b) {
      const std::int64_t bx = b % blocks[0] * block, by = b / blocks[0] % blocks[1] * block, bz = b / blocks[0] / blocks[1] * block;
      std::size_t count = 0;
      for (std::int64_t z = bz; z < std::min(bz + block, size[2]); ++z) {
        for (std::int64_t y = by; y < std::min(by + block, size[1]); ++y) {
          for (std::int64_t x = bx; x < std::min(bx + block, size[0]); ++x) {
            const auto index = static_cast<std::size_t>((z * size[1] + y) * size[0] + x);
            if (!wanted(index)) continue;
            indices[count] = index;
            points[count++] = point(x, y, z);
          }
        }
      }
      if (count == 0) continue;
      winding.at(points, count, point(bx, by, bz), point(bx + block - 1, by + block - 1, bz + block - 1), values);
      for (std::size_t n = 0; n < count; ++n) store(indices[n], values[n]);
    }
  });
}

// One level of the coarse pass: the box cut into cells `cell_size` voxels wide. A cell with no
// triangle's bounds in it or in its neighbours, holding a disputed voxel, gets the winding number
// at its eight corners; when they all agree by `margin`, its disputed voxels take their side.
void settle_by_cell_corners(const io::Mesh& mesh, const WindingNumber& winding, double voxel_size, std::int64_t cell_size,
                            double margin, InsideVotes& votes) {
  const VoxelBox& box = votes.box;
  std::array<std::int64_t, 3> cells{}, corners{};
  for (int a = 0; a < 3; ++a) {
    cells[a] = (box.size[a] + cell_size - 1) / cell_size;
    corners[a] = cells[a] + 1;
  }
  auto cell_index = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
    return static_cast<std::size_t>((z * cells[1] + y) * cells[0] + x);
  };
  auto corner_index = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
    return static_cast<std::size_t>((z * corners[1] + y) * corners[0] + x);
  };
  // Every voxel of a z slab of cells, with its index and its cell's, in order.
  auto for_voxels_of_slab = [&](std::int64_t cz, auto&& visit) {
    for (std::int64_t z = cz * cell_size; z < std::min((cz + 1) * cell_size, box.size[2]); ++z) {
      for (std::int64_t y = 0; y < box.size[1]; ++y) {
        auto voxel = static_cast<std::size_t>((z * box.size[1] + y) * box.size[0]);
        const std::size_t row = cell_index(0, y / cell_size, cz);
        for (std::int64_t x = 0; x < box.size[0]; ++x, ++voxel) visit(voxel, row + static_cast<std::size_t>(x / cell_size));
      }
    }
  };

  std::vector<std::uint8_t> near_surface(static_cast<std::size_t>(cells[0] * cells[1] * cells[2]), 0);
  for (const io::Triangle& t : mesh.triangles) {
    std::array<std::int64_t, 3> lo{}, hi{};
    for (int a = 0; a < 3; ++a) {
      const double low = std::min({mesh.positions[t[0]][a], mesh.positions[t[1]][a], mesh.positions[t[2]][a]}) / voxel_size;
      const double high = std::max({mesh.positions[t[0]][a], mesh.positions[t[1]][a], mesh.positions[t[2]][a]}) / voxel_size;
      lo[a] = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(low)) - box.origin[a]) / cell_size - 1;
      hi[a] = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::ceil(high)) - box.origin[a]) / cell_size + 1;
      lo[a] = std::max<std::int64_t>(lo[a], 0);
      hi[a] = std::min<std::int64_t>(hi[a], cells[a] - 1);
    }
    for (std::int64_t z = lo[2]; z <= hi[2]; ++z) {
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y) {
        for (std::int64_t x = lo[0]; x <= hi[0]; ++x) near_surface[cell_index(x, y, z)] = 1;
      }
    }
  }

  // Slabs of cells apart, so that each cell is written by one task.
  std::vector<std::uint8_t> by_corners(near_surface.size(), 0);
  tbb::parallel_for(std::int64_t(0), cells[2], [&](std::int64_t cz) {
    for_voxels_of_slab(cz, [&](std::size_t voxel, std::size_t cell) {
      if (InsideVotes::disputed(votes.votes[voxel]) && !near_surface[cell]) by_corners[cell] = 1;
    });
  });
  std::vector<std::uint8_t> wanted(static_cast<std::size_t>(corners[0] * corners[1] * corners[2]), 0);
  for (std::int64_t z = 0; z < cells[2]; ++z) {
    for (std::int64_t y = 0; y < cells[1]; ++y) {
      for (std::int64_t x = 0; x < cells[0]; ++x) {
        if (!by_corners[cell_index(x, y, z)]) continue;
        for (int c = 0; c < 8; ++c) wanted[corner_index(x + (c & 1), y + (c >> 1 & 1), z + (c >> 2))] = 1;
      }
    }
  }
  std::vector<double> corner_winding(wanted.size(), 0.0);
  winding_on_lattice(
      winding, box, voxel_size, cell_size, corners, kCornerBlock, [&](std::size_t k) { return wanted[k] != 0; },
      [&](std::size_t k, double w) { corner_winding[k] = std::fabs(w); });
  // The side the corners agree on: 1 inside, 0 outside, -1 undecided.
  std::vector<std::int8_t> cell_side(near_surface.size(), -1);
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, cells[2]), [&](const tbb::blocked_range<std::int64_t>& range) {
    for (std::int64_t z = range.begin(); z != range.end(); ++z) {
      for (std::int64_t y = 0; y < cells[1]; ++y) {
        for (std::int64_t x = 0; x < cells[0]; ++x) {
          if (!by_corners[cell_index(x, y, z)]) continue;
          bool all_in = true, all_out = true;
          for (int c = 0; c < 8; ++c) {
            const double w = corner_winding[corner_index(x + (c & 1), y + (c >> 1 & 1), z + (c >> 2))];
            all_in = all_in && w > 0.5 + margin;
            all_out = all_out && w < 0.5 - margin;
          }
          cell_side[cell_index(x, y, z)] = all_in ? 1 : (all_out ? 0 : -1);
        }
      }
    }
  });
  tbb::parallel_for(std::int64_t(0), cells[2], [&](std::int64_t cz) {
    for_voxels_of_slab(cz, [&](std::size_t voxel, std::size_t cell) {
      std::uint8_t& vote = votes.votes[voxel];
      if (!InsideVotes::disputed(vote)) return;
      const std::int8_t side = cell_side[cell];
      if (side >= 0) vote = side ? InsideVotes::kVoters : 0;
    });
  });
  throw_if_interrupted();
}

}  // namespace

// Most disputed voxels lie away from the mesh, in the shadows that holes cast along the axes,
// where the winding number is smooth (harmonic off the surface). So coarse cells of 8, then 4,
// then 2 voxels decide what their corners agree on, and every disputed voxel left gets its own
// evaluation, a block of them sharing one traversal of the hierarchy.
std::uint64_t settle_ambiguous_votes(const io::Mesh& mesh, double voxel_size, InsideVotes& votes) {
  constexpr double kMargin = 0.1;
  const std::uint64_t ambiguous = count_ambiguous(votes);
  if (ambiguous == 0) return 0;
  const WindingNumber winding(mesh);
  for (std::int64_t cell_size : {8, 4, 2}) settle_by_cell_corners(mesh, winding, voxel_size, cell_size, kMargin, votes);
  winding_on_lattice(
      winding, votes.box, voxel_size, 1, votes.box.size, kVoxelBlock,
      [&](std::size_t voxel) { return InsideVotes::disputed(votes.votes[voxel]); },
      [&](std::size_t voxel, double w) { votes.votes[voxel] = std::fabs(w) > 0.5 ? InsideVotes::kVoters : 0; });
  throw_if_interrupted();
  return ambiguous;
}

}  // namespace scatree::volume
