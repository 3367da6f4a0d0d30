// The generalized winding number of a triangle soup (Jacobson et al. 2013): the signed solid
// angle the triangles subtend at a point, over 4 pi. 1 inside a closed outward mesh, 0 outside,
// and a smooth vote in between across holes. Fast by Barill et al. 2018, "Fast Winding Numbers
// for Soups and Clouds": a bounding volume hierarchy of triangle clusters, each far cluster
// replaced by its second-order Taylor expansion (the dipole and the next two terms), folded into
// 23 coefficients of a polynomial in the offset to the cluster.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/math.h"
#include "io/mesh.h"
#include "volume/winding_vote.h"

namespace scatree::volume {

class WindingNumber {
 public:
  // `accuracy` is Barill et al.'s beta: a cluster is expanded when the point lies farther than
  // beta times the cluster's radius from its centre; larger is slower and more accurate.
  explicit WindingNumber(const io::Mesh& mesh, double accuracy = 2.0);

  // At `point` (world units). Deterministic: one thread sums one point, in a fixed order.
  double at(const Vec3d& point) const;

  // At each of `count` points (at most kMaxBatch) lying in the box [box_lo, box_hi] (world
  // units), into `winding`. One traversal serves them all: a cluster is expanded only when the
  // whole box is far from it, so each value depends on its point and the box, never on the other
  // points, and is at least as accurate as at(point).
  static constexpr std::size_t kMaxBatch = 64;
  void at(const Vec3d* points, std::size_t count, const Vec3d& box_lo, const Vec3d& box_hi, double* winding) const;

  // The exact sum over every triangle (van Oosterom and Strackee's solid angle); slow, for checks.
  double exact_at(const Vec3d& point) const;

 private:
  struct Cluster {
    Vec3d center{0.0};      // area-weighted centroid
    double radius = 0;      // from the centre to the farthest corner of the bounds
    Vec3d lo{0.0}, hi{0.0};  // bounds of the triangles
    Vec3d normal{0.0};      // sum of area times unit normal
    double area = 0;
    double moment[3][3]{};  // sum of area * normal_i * (centroid - center)_j
    double second_moment[3][3][3]{};  // sum over triangles of normal_i * integral of (x - center)_j (x - center)_k
    std::uint32_t first = 0, count = 0;  // triangle range (leaves)
    std::uint32_t right = 0;             // right child; the left child follows its parent; 0 = leaf
  };
  // What a traversal reads of a cluster. The far field at offset r = center - p, d = |r|, is
  // (normal.r + trace + quadratic(r) / d^2 + (linear.r + cubic(r) / d^2) / d^2) / d^3, the
  // moments' contractions gathered into symmetric monomial coefficients.
  struct Node {
    double center[3];
    double far_radius2;  // (accuracy * radius)^2: expanded beyond this squared distance
    double normal[3];
    double trace;
    double linear[3];
    double quadratic[6];  // xx yy zz xy xz yz
    double cubic[10];     // xxx yyy zzz xxy xxz xyy yyz xzz yzz xyz
    std::uint32_t first = 0, count = 0, right = 0;
  };
  struct Corners {
    Vec3d a, b, c;
  };
  struct Item {
    Vec3d centroid;
    std::uint32_t triangle;
  };

  static double far_field(const Node& cluster, double rx, double ry, double rz);
  void build(std::uint32_t index, std::uint32_t first, std::uint32_t count, std::vector<Item>& items,
             const std::vector<Corners>& corners, std::vector<Cluster>& clusters);

  double accuracy_;
  std::vector<Corners> triangles_;  // in the hierarchy's order
  std::vector<Node> nodes_;         // the hierarchy, depth first
};

// Decides every voxel whose vote is disputed (two to four of six, InsideVotes::disputed) by the
// winding number w at its centre: all six votes when |w| > 0.5 (inward-facing parts count as
// solid, as in the vote), none otherwise.
// Away from the mesh (no triangle's bounds within a cell of 8, 4 or 2 voxels or its neighbours),
// a cell whose eight corners agree by 0.1 decides its voxels without evaluating each. Other
// voxels keep their vote's majority. Voxels and corners are evaluated in fixed blocks that share a traversal
// (at() for a batch), so the result is the same at any thread count. Returns the number of
// voxels decided.
std::uint64_t settle_ambiguous_votes(const io::Mesh& mesh, double voxel_size, InsideVotes& votes);

}  // namespace scatree::volume
