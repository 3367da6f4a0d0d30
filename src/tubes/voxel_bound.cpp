// Why active_voxel_bound is never below the active voxel count.
//
// Notation: d_k is segment k's round-cone distance (round_cone_distance; a lone root is a ball),
// D = min_k d_k the union's, w = half_width * voxel the band's half width, f the fillet,
// h = sqrt(3)/2 voxel the half diagonal of a voxel's cube.
//
// 1. Which voxels are active. skeleton_to_level_set writes a voxel centre x only where its field F
//    has |F(x)| < w. F is D, lowered by smooth minima at forks by at most f/4 (D - f/4 <= F <= D;
//    its pruning keeps every cone that can be the minimum), so -w < D(x) < w + f/4.
// 2. From voxels to volume. The voxels' cubes (edge one voxel) are disjoint, and D is 1-Lipschitz
//    (each d_k is a distance), so every active voxel's cube lies in B = {-S < D < T}, where
//    S = w + h and T = w + f/4 + h. Hence active voxels <= vol(B) / voxel^3.
// 3. Where each d_k is what. A round cone whose spheres (a, ra) and (b, rb) do not contain one
//    another has, with L = |b - a|, t = (b - a) / L and sin(phi) = (ra - rb) / L:
//      d_k(p) = |p - b| - rb  where the direction u from b to p has u.t > sin(phi) (b's cap),
//      d_k(p) = |p - a| - ra  where the direction u from a to p has u.t < sin(phi) (a's cap),
//      d_k(p) = rho cos(phi) + eta sin(phi) - ra in between (the side; eta along the axis from a,
//      rho from the axis): the signed distance to the plane that touches both spheres.
//    (These are Cone::distance's three branches; the caps are cones of directions at the node.)
//    Everywhere d_k(p) <= |p - n| - r_n for both ends n: on the side, a plane's distance is at
//    most the distance to a ball behind it; in b's cap, |p - a|^2 = L^2 + s^2 + 2 L s u.t with
//    s = |p - b|, which is >= (s + ra - rb)^2 because u.t > sin(phi) and L > |ra - rb|; a's cap
//    likewise. A round cone that is one of its spheres is the smaller of the two ball distances,
//    and a lone root's is its ball's, so the inequality holds for every segment.
// 4. Covering B. Take p in B and k with d_k(p) = D(p). On k's side, p lies in k's side band
//    {side of k, -S < d_k < T}. In k's cap at node n, D(p) = |p - n| - r_n; by 3 every segment j
//    at n has D(p) <= d_j(p) <= |p - n| - r_n = D(p), so all of them attain the minimum. If p is
//    on the side of one, it is in that side band. If p is in some j's cap at j's other end m
//    (j not the segment we came by), D(p) = |p - m| - r_m: move to m and repeat. In a forest such
//    a walk never turns back, so it ends at a node n where p lies in n's cap of every segment at n:
//    within r_n - S < |p - n| < r_n + T, its direction in the intersection of those caps.
// 5. So vol(B) <= sum over segments of the side band's volume (closed form below)
//              + sum over nodes of Omega_n / 3 * ((r_n + T)^3 - max(0, r_n - S)^3),
//    Omega_n the solid angle of the intersection of the caps at n, bounded by the smallest
//    intersection of two of them (or of one cap, or the whole sphere). A segment whose spheres
//    contain one another, and a lone root, constrain no direction (the whole sphere: larger is
//    safe). Along an unbranched run the two caps at a joint face away from each other and meet in
//    the thin lune outside the bend, so the joint's sphere is not counted twice, as a sum of round
//    cones would; overlaps left over (inside bends, at forks) only add.
// Tightness: on a branch many voxels thick the band is 2w thick and the bound's (S + T) =
// 2w + sqrt(3) voxel + f/4, 1.29x at half width 3 without a fillet; a twig of one or two voxels is
// a solid rod of band, about 1.4x to 1.6x.
#include "tubes/voxel_bound.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace scatree::tubes {
namespace {

double clamp_unit(double x) { return std::clamp(x, -1.0, 1.0); }

// A cap of directions at a node: u . centre >= threshold.
struct Cap {
  Vec3d centre;
  double threshold;
};

// The most cap pairs looked at per node: any subset of pairs still bounds the intersection.
constexpr std::size_t kMaxCapsPaired = 16;

}  // namespace

double cap_intersection_area(const Vec3d& c1, double s1, const Vec3d& c2, double s2) {
  s1 = clamp_unit(s1), s2 = clamp_unit(s2);
  const double area1 = 2.0 * kPi * (1.0 - s1), area2 = 2.0 * kPi * (1.0 - s2);
  const double a1 = std::acos(s1), a2 = std::acos(s2);  // angular radii
  const double gap = std::atan2((c1 % c2).length(), c1 ^ c2);
  if (gap >= a1 + a2) return 0.0;                             // apart
  if (a1 >= gap + a2) return area2;                           // cap 2 inside cap 1
  if (a2 >= gap + a1) return area1;                           // cap 1 inside cap 2
  if (a1 + a2 + gap >= 2.0 * kPi) return area1 + area2 - 4.0 * kPi;  // together they cover the sphere
  // The circles cross at two corners. Gauss-Bonnet on the lens: 2 x its corner angle, less each
  // arc's turning, cos(a) per radian of the arc's angle (2 b) about its cap's centre; the corner's
  // and the arcs' angles from the spherical triangle of the two centres and a corner.
  const double corner = kPi - std::acos(clamp_unit((std::cos(gap) - s1 * s2) / (std::sin(a1) * std::sin(a2))));
  const double b1 = std::acos(clamp_unit((s2 - std::cos(gap) * s1) / (std::sin(gap) * std::sin(a1))));
  const double b2 = std::acos(clamp_unit((s1 - std::cos(gap) * s2) / (std::sin(gap) * std::sin(a2))));
  return std::clamp(2.0 * corner - 2.0 * b1 * s1 - 2.0 * b2 * s2, 0.0, std::min(area1, area2));
}

double side_band_volume(const Vec3d& a, const Vec3d& b, double ra, double rb, double inner, double outer) {
  // The same test as Cone's for a round cone that is one of its spheres.
  const Vec3d ba = b - a;
  const double l2 = ba ^ ba, rr = ra - rb, a2 = l2 - rr * rr;
  if (a2 <= 0.0 || l2 <= 0.0) return 0.0;
  const double length = std::sqrt(l2), sin_phi = rr / length, cos_phi = std::sqrt(a2) / length;
  // In the axis's half plane, xi along the touching line (0 at a's tangent point, sqrt(a2) at b's)
  // and delta the distance from it: rho = (delta + ra) cos(phi) - xi sin(phi). The side band is
  // the rectangle 0 <= xi <= sqrt(a2), -inner <= delta <= outer, where rho >= 0; its volume is
  // 2 pi times the integral of rho over it (Pappus), exact for the linear rho by triangles.
  auto rho = [&](const std::array<double, 2>& q) { return (q[1] + ra) * cos_phi - q[0] * sin_phi; };
  const double xi_end = std::sqrt(a2);
  const std::array<std::array<double, 2>, 4> box{{{0.0, -inner}, {xi_end, -inner}, {xi_end, outer}, {0.0, outer}}};
  std::array<std::array<double, 2>, 8> polygon{};
  std::size_t n = 0;
  for (std::size_t k = 0; k < box.size(); ++k) {  // clipped to rho >= 0
    const auto& p = box[k];
    const auto& q = box[(k + 1) % box.size()];
    const double rp = rho(p), rq = rho(q);
    if (rp >= 0.0) polygon[n++] = p;
    if ((rp >= 0.0) != (rq >= 0.0)) {
      const double t = rp / (rp - rq);
      polygon[n++] = {p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t};
    }
  }
  double integral = 0.0;
  for (std::size_t k = 1; k + 1 < n; ++k) {
    const auto &p = polygon[0], &q = polygon[k], &r = polygon[k + 1];
    const double area = 0.5 * std::fabs((q[0] - p[0]) * (r[1] - p[1]) - (r[0] - p[0]) * (q[1] - p[1]));
    integral += area * (std::max(rho(p), 0.0) + std::max(rho(q), 0.0) + std::max(rho(r), 0.0)) / 3.0;
  }
  return 2.0 * kPi * integral;
}

double active_voxel_bound(const skeleton::Skeleton& tree, const std::vector<double>& radius, double voxel_size,
                          int half_width, double fillet) {
  const std::size_t n = tree.size();
  const double h = 0.5 * std::sqrt(3.0) * voxel_size, band = half_width * voxel_size;
  const double inner = band + h, outer = band + 0.25 * std::max(fillet, 0.0) + h;
  // Children of each node, packed.
  std::vector<std::uint32_t> first(n + 1, 0), child(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (tree.parent[i] >= 0) first[static_cast<std::size_t>(tree.parent[i]) + 1]++;
  }
  for (std::size_t i = 0; i < n; ++i) first[i + 1] += first[i];
  {
    std::vector<std::uint32_t> at(first.begin(), first.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      if (tree.parent[i] >= 0) child[at[static_cast<std::size_t>(tree.parent[i])]++] = static_cast<std::uint32_t>(i);
    }
  }
  // The cap at node `at` of the segment from its parent end a to its child end b; false for a
  // segment whose spheres contain one another (no direction ruled out).
  auto cap_of = [&](std::size_t from, std::size_t to, bool at_child_end, Cap& cap) {
    const Vec3d ba = tree.positions[to] - tree.positions[from];
    const double l2 = ba ^ ba, rr = radius[from] - radius[to];
    if (l2 - rr * rr <= 0.0 || l2 <= 0.0) return false;
    const double length = std::sqrt(l2);
    // b's cap: u.t > sin(phi); a's cap: u.t < sin(phi), that is u.(-t) > -sin(phi).
    cap = at_child_end ? Cap{ba / length, rr / length} : Cap{-ba / length, -rr / length};
    return true;
  };
  double volume = 0.0;
  std::vector<Cap> caps;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t up = tree.parent[i];
    caps.clear();
    Cap cap;
    if (up >= 0) {
      const auto p = static_cast<std::size_t>(up);
      volume += side_band_volume(tree.positions[p], tree.positions[i], radius[p], radius[i], inner, outer);
      if (cap_of(p, i, true, cap)) caps.push_back(cap);
    }
    for (std::uint32_t k = first[i]; k < first[i + 1]; ++k) {
      if (cap_of(i, child[k], false, cap)) caps.push_back(cap);
    }
    double omega = 4.0 * kPi;
    for (const Cap& c : caps) omega = std::min(omega, 2.0 * kPi * (1.0 - c.threshold));
    const std::size_t paired = std::min(caps.size(), kMaxCapsPaired);
    for (std::size_t x = 0; x < paired; ++x) {
      for (std::size_t y = x + 1; y < paired; ++y) {
        omega = std::min(omega, cap_intersection_area(caps[x].centre, caps[x].threshold, caps[y].centre, caps[y].threshold));
      }
    }
    const double r_out = radius[i] + outer, r_in = std::max(radius[i] - inner, 0.0);
    volume += omega / 3.0 * (r_out * r_out * r_out - r_in * r_in * r_in);
  }
  // A part in a million for rounding: the pieces are summed in doubles, the field in floats.
  return volume / (voxel_size * voxel_size * voxel_size) * (1.0 + 1e-6) + 1.0;
}

}  // namespace scatree::tubes
