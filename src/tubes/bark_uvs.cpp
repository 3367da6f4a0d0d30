#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "core/math.h"
#include "tubes/tubes.h"

namespace scatree::tubes {
namespace {

Vec3d any_perpendicular(const Vec3d& d) {
  const Vec3d other = std::fabs(d.x) < 0.9 ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0);
  return (d % other).normalized();
}

}  // namespace

void bark_uvs(const skeleton::Skeleton& s, io::Mesh& mesh, double tile) {
  const std::size_t n = s.size();
  // Per node: the direction of its segment, a frame vector carried from the parent (parallel
  // transport: the parent's, with its component along the new direction removed), and the
  // distance from the root.
  std::vector<Vec3d> direction(n, Vec3d(0, 1, 0)), frame(n);
  std::vector<double> along(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t p = s.parent[i];
    if (p < 0) {
      frame[i] = any_perpendicular(direction[i]);
      continue;
    }
    const Vec3d d = s.positions[i] - s.positions[static_cast<std::size_t>(p)];
    const double length = d.length();
    direction[i] = length > 0 ? d / length : direction[static_cast<std::size_t>(p)];
    along[i] = along[static_cast<std::size_t>(p)] + length;
    Vec3d f = frame[static_cast<std::size_t>(p)] - direction[i] * (frame[static_cast<std::size_t>(p)] ^ direction[i]);
    frame[i] = f.length() > 1e-9 ? f.normalized() : any_perpendicular(direction[i]);
  }
  // Segments in a uniform grid of cells about a segment long: each segment is listed in every cell
  // its box, grown by its radius, overlaps. A surface vertex lies in that box of the segment it
  // belongs to, so its own cell lists every candidate.
  std::vector<double> lengths;
  for (std::size_t i = 0; i < n; ++i) {
    if (s.parent[i] >= 0) lengths.push_back((s.positions[i] - s.positions[static_cast<std::size_t>(s.parent[i])]).length());
  }
  double cell = 1.0;
  if (!lengths.empty()) {
    std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
    cell = std::max(lengths[lengths.size() / 2], 1e-6);
  }
  auto coordinate = [&](double x) { return static_cast<std::int64_t>(std::floor(x / cell)); };
  auto key = [](std::int64_t x, std::int64_t y, std::int64_t z) {
    return (static_cast<std::uint64_t>(x & 0x1FFFFF) << 42) | (static_cast<std::uint64_t>(y & 0x1FFFFF) << 21) |
           static_cast<std::uint64_t>(z & 0x1FFFFF);
  };
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> grid;
  for (std::size_t i = 0; i < n; ++i) {
    if (s.parent[i] < 0) continue;
    const Vec3d a = s.positions[static_cast<std::size_t>(s.parent[i])], b = s.positions[i];
    const double r = 1.5 * std::max(s.radius[i], s.radius[static_cast<std::size_t>(s.parent[i])]) + 0.5 * cell;
    for (std::int64_t x = coordinate(std::min(a.x, b.x) - r); x <= coordinate(std::max(a.x, b.x) + r); ++x)
      for (std::int64_t y = coordinate(std::min(a.y, b.y) - r); y <= coordinate(std::max(a.y, b.y) + r); ++y)
        for (std::int64_t z = coordinate(std::min(a.z, b.z) - r); z <= coordinate(std::max(a.z, b.z) + r); ++z) {
          grid[key(x, y, z)].push_back(static_cast<std::uint32_t>(i));
        }
  }
  mesh.uvs.resize(mesh.positions.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.positions.size(), 1024), [&](const auto& range) {
    for (std::size_t v = range.begin(); v != range.end(); ++v) {
      const Vec3d p(mesh.positions[v]);
      // The segment nearest by signed distance to its surface, among those listed in the cell.
      double best = std::numeric_limits<double>::infinity();
      std::size_t node = 0;
      double best_t = 0.0;
      auto it = grid.find(key(coordinate(p.x), coordinate(p.y), coordinate(p.z)));
      if (it != grid.end()) {
        for (std::uint32_t i : it->second) {
          const Vec3d a = s.positions[static_cast<std::size_t>(s.parent[i])], b = s.positions[i];
          const Vec3d ab = b - a;
          const double t = ab.length2() > 0 ? std::clamp(((p - a) ^ ab) / ab.length2(), 0.0, 1.0) : 0.0;
          const double r = s.radius[static_cast<std::size_t>(s.parent[i])] * (1 - t) + s.radius[i] * t;
          // Signed, so that of two branches the one the vertex is deepest in wins.
          const double d = (p - (a + ab * t)).length() - r;
          if (d < best || (d == best && i < node)) best = d, node = i, best_t = t;
        }
      }
      if (!std::isfinite(best)) {
        mesh.uvs[v] = Vec2f(0.0f);
        continue;
      }
      const std::size_t up = static_cast<std::size_t>(s.parent[node]);
      const Vec3d a = s.positions[up], axis = direction[node];
      const Vec3d radial = p - (a + (s.positions[node] - a) * best_t);
      const Vec3d f = frame[node], g = axis % f;
      const double angle = std::atan2(radial ^ g, radial ^ f) + kPi;  // [0, 2 pi)
      const double r = s.radius[up] * (1 - best_t) + s.radius[node] * best_t;
      mesh.uvs[v] = Vec2f(static_cast<float>(angle * r / tile),
                          static_cast<float>((along[up] + (along[node] - along[up]) * best_t) / tile));
    }
  });
}

}  // namespace scatree::tubes
