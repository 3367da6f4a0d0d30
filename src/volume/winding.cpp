#include "volume/winding.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "core/error.h"
#include "core/interrupt.h"

namespace scatree::volume {
namespace {

constexpr std::uint32_t kLeafTriangles = 8;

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

}  // namespace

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
  clusters_.resize(cluster_count(count));
  triangles_.resize(count);
  build(0, 0, count, items, corners);
}

// Median split along the longest axis of the centroids' bounds. Ties break by triangle index, so
// the hierarchy depends neither on the sort's implementation nor on the thread count.
void WindingNumber::build(std::uint32_t index, std::uint32_t first, std::uint32_t count, std::vector<Item>& items,
                          const std::vector<Corners>& corners) {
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
    auto build_left = [&] { build(left, first, half, items, corners); };
    auto build_right = [&] { build(right, first + half, count - half, items, corners); };
    if (count > 4096) {
      tbb::parallel_invoke(build_left, build_right);
    } else {
      build_left();
      build_right();
    }
    const Cluster& l = clusters_[left];
    const Cluster& r = clusters_[right];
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
  clusters_[index] = cluster;
}

double WindingNumber::at(const Vec3d& point) const {
  if (clusters_.empty()) return 0.0;
  double total = 0;  // solid angle
  std::uint32_t stack[64];
  int top = 0;
  stack[top++] = 0;
  const double accuracy2 = accuracy_ * accuracy_;
  while (top > 0) {
    const std::uint32_t index = stack[--top];
    const Cluster& c = clusters_[index];
    const Vec3d r = c.center - point;
    const double d2 = r.length2();
    if (d2 > accuracy2 * c.radius * c.radius) {
      // The flux of f(x) = (x - p) / |x - p|^3 through the cluster, f expanded about the centre
      // to second order: f's value against the normal, its gradient against the first moment,
      // half its Hessian against the second.
      const double inverse_d2 = 1.0 / d2;
      const double inverse_d3 = inverse_d2 / std::sqrt(d2);
      double trace = 0, quadratic = 0;
      double traces = 0, cubic = 0;  // sum of (2 D_iij r_j + r_i D_ijj), and of D_ijk r_i r_j r_k
      for (int i = 0; i < 3; ++i) {
        trace += c.moment[i][i];
        for (int j = 0; j < 3; ++j) {
          quadratic += r[i] * c.moment[i][j] * r[j];
          traces += 2 * c.second_moment[i][i][j] * r[j] + r[i] * c.second_moment[i][j][j];
          double inner = 0;
          for (int k = 0; k < 3; ++k) inner += c.second_moment[i][j][k] * r[k];
          cubic += r[i] * r[j] * inner;
        }
      }
      const double first = c.normal ^ r;
      const double second = trace - 3 * quadratic * inverse_d2;
      const double third = (-1.5 * traces + 7.5 * cubic * inverse_d2) * inverse_d2;
      total += (first + second + third) * inverse_d3;
    } else if (c.right == 0) {
      for (std::uint32_t k = c.first; k < c.first + c.count; ++k) {
        total += solid_angle(triangles_[k].a, triangles_[k].b, triangles_[k].c, point);
      }
    } else {
      stack[top++] = c.right;
      stack[top++] = index + 1;
    }
  }
  return total / (4 * kPi);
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

bool disputed(std::uint8_t vote) { return vote != 0 && vote != InsideVotes::kVoters; }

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
  auto cell_of = [&](std::uint64_t voxel) {
    const auto x = static_cast<std::int64_t>(voxel % box.size[0]);
    const auto y = static_cast<std::int64_t>(voxel / box.size[0] % box.size[1]);
    const auto z = static_cast<std::int64_t>(voxel / box.size[0] / box.size[1]);
    return cell_index(x / cell_size, y / cell_size, z / cell_size);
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

  std::vector<std::uint8_t> by_corners(near_surface.size(), 0);
  for (std::uint64_t voxel = 0; voxel < votes.votes.size(); ++voxel) {
    if (!disputed(votes.votes[voxel])) continue;
    const std::size_t cell = cell_of(voxel);
    by_corners[cell] = !near_surface[cell];
  }
  std::vector<std::uint8_t> wanted(static_cast<std::size_t>(corners[0] * corners[1] * corners[2]), 0);
  for (std::int64_t z = 0; z < cells[2]; ++z) {
    for (std::int64_t y = 0; y < cells[1]; ++y) {
      for (std::int64_t x = 0; x < cells[0]; ++x) {
        if (!by_corners[cell_index(x, y, z)]) continue;
        for (int c = 0; c < 8; ++c) wanted[corner_index(x + (c & 1), y + (c >> 1 & 1), z + (c >> 2))] = 1;
      }
    }
  }
  std::vector<std::size_t> wanted_corners;
  for (std::size_t k = 0; k < wanted.size(); ++k) {
    if (wanted[k]) wanted_corners.push_back(k);
  }
  std::vector<double> corner_winding(wanted.size(), 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, wanted_corners.size(), 64), [&](const tbb::blocked_range<std::size_t>& range) {
    throw_if_interrupted();
    for (std::size_t n = range.begin(); n != range.end(); ++n) {
      const std::size_t k = wanted_corners[n];
      const auto x = static_cast<std::int64_t>(k % corners[0]), y = static_cast<std::int64_t>(k / corners[0] % corners[1]),
                 z = static_cast<std::int64_t>(k / corners[0] / corners[1]);
      corner_winding[k] = std::fabs(winding.at(voxel_centre(box, voxel_size, x * cell_size, y * cell_size, z * cell_size)));
    }
  });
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
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, votes.votes.size(), 4096), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t voxel = range.begin(); voxel != range.end(); ++voxel) {
      std::uint8_t& vote = votes.votes[voxel];
      if (!disputed(vote)) continue;
      const std::int8_t side = cell_side[cell_of(voxel)];
      if (side >= 0) vote = side ? InsideVotes::kVoters : 0;
    }
  });
  throw_if_interrupted();
}

}  // namespace

// Most disputed voxels lie away from the mesh, in the shadows that holes cast along the axes,
// where the winding number is smooth (harmonic off the surface). So coarse cells of 8, then 4,
// then 2 voxels decide what their corners agree on, and every disputed voxel left gets its own
// evaluation.
std::uint64_t settle_ambiguous_votes(const io::Mesh& mesh, double voxel_size, InsideVotes& votes) {
  constexpr double kMargin = 0.1;
  const std::uint64_t ambiguous = count_ambiguous(votes);
  if (ambiguous == 0) return 0;
  const WindingNumber winding(mesh);
  for (std::int64_t cell_size : {8, 4, 2}) settle_by_cell_corners(mesh, winding, voxel_size, cell_size, kMargin, votes);
  const VoxelBox& box = votes.box;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, votes.votes.size(), 4096), [&](const tbb::blocked_range<std::size_t>& range) {
    throw_if_interrupted();
    for (std::size_t voxel = range.begin(); voxel != range.end(); ++voxel) {
      std::uint8_t& vote = votes.votes[voxel];
      if (!disputed(vote)) continue;
      const auto x = static_cast<std::int64_t>(voxel % box.size[0]);
      const auto y = static_cast<std::int64_t>(voxel / box.size[0] % box.size[1]);
      const auto z = static_cast<std::int64_t>(voxel / box.size[0] / box.size[1]);
      vote = std::fabs(winding.at(voxel_centre(box, voxel_size, x, y, z))) > 0.5 ? InsideVotes::kVoters : 0;
    }
  });
  throw_if_interrupted();
  return ambiguous;
}

}  // namespace scatree::volume
