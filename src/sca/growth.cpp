// The fast path of the growth rules. Per point, the nearest node in reach is cached and only
// new nodes can change it, so each iteration touches the points near its new nodes: points live
// in a uniform grid of cells half an influence radius wide, stored cell by cell (structure of
// arrays, dead points compacted away), and each cell near new nodes is handled by one task, so
// the work is parallel and the result does not depend on the thread count. A node's attraction
// is summed over its points in ascending point index, as in the reference, and only recomputed
// when its set of points changes.
#include "sca/growth.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cstring>
#include <cmath>
#include <limits>
#include <optional>

#include "core/error.h"
#include "core/interrupt.h"
#include "sca/rules.h"

namespace scatree::sca {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// (d2, node) ordering: nearer first, then lower node index.
inline bool better(double d2, std::int32_t node, double best_d2, std::int32_t best) {
  return d2 < best_d2 || (d2 == best_d2 && node < best);
}

// The candidates (structure of arrays) within `reach` of (sx, sy, sz): their positions in the
// list go to `hits`, their squared distances to `hit_d2`; returns how many. Four distances at a
// time, computed with exactly the scalar operations in the same order (no fused multiply-add), so
// the result is bit for bit that of a plain loop; AVX2 where the processor has it.
__attribute__((target_clones("avx2", "default"))) std::size_t within_reach(
    const double* cx, const double* cy, const double* cz, std::size_t m, double sx, double sy, double sz, double reach,
    std::uint32_t* hits, double* hit_d2) {
  typedef double v4 __attribute__((vector_size(32)));
  std::size_t count = 0, q = 0;
  for (; q + 4 <= m; q += 4) {
    v4 x, y, z;
    std::memcpy(&x, cx + q, sizeof(x));
    std::memcpy(&y, cy + q, sizeof(y));
    std::memcpy(&z, cz + q, sizeof(z));
    const v4 dx = sx - x, dy = sy - y, dz = sz - z;
    const v4 d2 = dx * dx + dy * dy + dz * dz;
    const auto in = d2 < reach;
    if (!(in[0] | in[1] | in[2] | in[3])) continue;
    for (int k = 0; k < 4; ++k) {
      if (in[k]) hits[count] = static_cast<std::uint32_t>(q + k), hit_d2[count++] = d2[k];
    }
  }
  for (; q < m; ++q) {
    const double dx = sx - cx[q], dy = sy - cy[q], dz = sz - cz[q];
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (d2 < reach) hits[count] = static_cast<std::uint32_t>(q), hit_d2[count++] = d2;
  }
  return count;
}

struct Event {
  std::int32_t point;
  std::int32_t node;
};

class Engine {
 public:
  Engine(const GrowthInput& input, const GrowthSettings& settings) : s_(settings) {
    if (!input.points) throw RuntimeError("no attraction points");
    if (input.roots.empty()) throw RuntimeError("no roots to grow from");
    cloud_ = *input.points;
    cloud_.validate();
    targeted_ = cloud_.has_targets();
    // Spawned clouds may inherit the first point's settings; nothing else of the input is kept twice.
    if (cloud_.size() > 0) {
      first_cloud_.push_back(cloud_.positions[0], cloud_.influence_radius[0], cloud_.kill_distance[0], cloud_.weight[0],
                             cloud_.leaf_chance[0], cloud_.cloud[0]);
    }
    obstacle_ = input.obstacle;
    for (std::size_t r = 0; r < input.roots.size(); ++r) {
      const Vec3d& root = input.roots[r];
      if (!std::isfinite(root.x) || !std::isfinite(root.y) || !std::isfinite(root.z)) {
        throw RuntimeError("root " + std::to_string(r) + " has a non-finite coordinate");
      }
      if (obstacle_ && !(obstacle_->distance(root) > 0.0)) {
        throw RuntimeError("root " + std::to_string(r) + " at (" + std::to_string(root.x) + ", " + std::to_string(root.y) +
                           ", " + std::to_string(root.z) + ") lies inside the obstacle");
      }
      tree_.add_node(root, -1, s_.trunk, static_cast<std::int32_t>(r), 0);
      on_new_node();
    }
    tree_.trees = input_roots_ = static_cast<std::int32_t>(input.roots.size());
    trunk_mode_ = s_.trunk;
    append_point_data(0);
    build_cells();
  }

  skeleton::Skeleton run(GrowthReport* report, const GrowthProgress& progress) {
    GrowthReport local;
    GrowthReport& r = report ? *report : local;
    r = GrowthReport{};
    take_new_nodes(0, static_cast<std::int32_t>(tree_.size()), 0);
    int iteration = 0;
    int spawned = 0;
    while (true) {
      throw_if_interrupted();
      if (live_ == 0) {
        r.stop_reason = "every attraction point was reached";
        break;
      }
      if (iteration >= s_.max_iterations) {
        r.stop_reason = "max_iterations reached";
        break;
      }
      if (static_cast<std::int64_t>(tree_.size()) >= s_.max_nodes) {
        r.stop_reason = "max_nodes reached";
        break;
      }
      ++iteration;
      const std::int32_t first = static_cast<std::int32_t>(tree_.size());
      grow_step(iteration);
      const std::int32_t last = static_cast<std::int32_t>(tree_.size());
      if (first == last) {
        if (s_.clouds.enabled && spawned < s_.clouds.max_clouds) {
          spawn(iteration, spawned++);
          if (progress) progress(iteration, live_, tree_.size());
          continue;
        }
        if (iteration == 1 && !trunk_mode_) r.out_of_reach = true;
        r.stop_reason = iteration == 1 ? "no attraction point is within reach of a root" : "nothing grew";
        break;
      }
      take_new_nodes(first, last, iteration);
      if (progress) progress(iteration, live_, tree_.size());
    }
    tree_.iterations = iteration;
    r.iterations = iteration;
    r.points = cloud_.size();
    r.killed = killed_;
    r.clouds_spawned = spawned;
    r.layered = layered_;
    r.suckers = suckers_;
    return std::move(tree_);
  }

 private:
  // --- points --------------------------------------------------------------------------------

  void append_point_data(std::size_t from) {
    const std::size_t n = cloud_.size();
    pts_.resize(n), di2_.resize(n), dk2_.resize(n);
    alive_.resize(n, 1), assoc_.resize(n, -1), best_a_.resize(n, -1), best_a_d2_.resize(n, kInfinity);
    best_t_.resize(n, -1), best_t_d2_.resize(n, kInfinity);
    max_reach_ = std::max(max_reach_, tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(from, n, 8192), 0.0,
        [&](const tbb::blocked_range<std::size_t>& range, double reach) {
          for (std::size_t i = range.begin(); i != range.end(); ++i) {
            pts_[i] = {cloud_.positions[i].x, cloud_.positions[i].y, cloud_.positions[i].z, cloud_.weight[i]};
            const double di = rules::influence_of(cloud_, i, s_), dk = rules::kill_of(cloud_, i, s_);
            di2_[i] = di * di;
            dk2_[i] = dk * dk;
            reach = std::max(reach, di);
          }
          return reach;
        },
        [](double a, double b) { return std::max(a, b); }));
    live_ += n - from;
  }

  void build_cells() {
    using Box = std::pair<Vec3d, Vec3d>;
    const Box box = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, pts_.size(), 8192), Box(Vec3d(kInfinity), Vec3d(-kInfinity)),
        [&](const tbb::blocked_range<std::size_t>& range, Box b) {
          for (std::size_t i = range.begin(); i != range.end(); ++i) {
            if (!alive_[i]) continue;
            const Vec3d p(pts_[i].x, pts_[i].y, pts_[i].z);
            b.first = Vec3d(std::min(b.first.x, p.x), std::min(b.first.y, p.y), std::min(b.first.z, p.z));
            b.second = Vec3d(std::max(b.second.x, p.x), std::max(b.second.y, p.y), std::max(b.second.z, p.z));
          }
          return b;
        },
        [](const Box& a, const Box& b) {
          return Box(Vec3d(std::min(a.first.x, b.first.x), std::min(a.first.y, b.first.y), std::min(a.first.z, b.first.z)),
                     Vec3d(std::max(a.second.x, b.second.x), std::max(a.second.y, b.second.y), std::max(a.second.z, b.second.z)));
        });
    Vec3d lo = box.first, hi = box.second;
    if (!(lo.x <= hi.x)) lo = hi = Vec3d(0.0);
    // One influence radius (measured fastest: finer cells cost more in bookkeeping than they save
    // in distance tests), coarser only when the grid would hold far more cells than points.
    h_ = std::max(max_reach_, 1e-9);
    const Vec3d extent = hi - lo;
    const double budget = std::max<double>(64.0, 4.0 * static_cast<double>(live_));
    while ((std::floor(extent.x / h_) + 1) * (std::floor(extent.y / h_) + 1) * (std::floor(extent.z / h_) + 1) > budget) h_ *= 1.5;
    lo_ = lo;
    for (int a = 0; a < 3; ++a) dims_[a] = static_cast<int>(std::floor(extent[a] / h_)) + 1;
    reach_cells_ = static_cast<int>(std::ceil(max_reach_ / h_));
    const std::size_t cells = static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2];
    cell_start_.assign(cells + 1, 0);
    cell_live_.assign(cells, 0);
    std::vector<std::uint32_t> cell_of(pts_.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pts_.size(), 8192), [&](const auto& range) {
      for (std::size_t i = range.begin(); i != range.end(); ++i) {
        cell_of[i] = static_cast<std::uint32_t>(cell_index(point_cell(pts_[i].x, pts_[i].y, pts_[i].z)));
      }
    });
    for (std::size_t i = 0; i < pts_.size(); ++i) {
      if (!alive_[i]) continue;
      cell_live_[cell_of[i]]++;
    }
    for (std::size_t c = 0; c < cells; ++c) cell_start_[c + 1] = cell_start_[c] + cell_live_[c];
    const std::size_t total = cell_start_[cells];
    cx_.resize(total), cy_.resize(total), cz_.resize(total), cdi2_.resize(total), cdk2_.resize(total);
    corig_.resize(total), cbest_.resize(total), cbest_d2_.resize(total);
    std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < pts_.size(); ++i) {
      if (!alive_[i]) continue;
      const std::uint32_t k = fill[cell_of[i]]++;
      cx_[k] = pts_[i].x, cy_[k] = pts_[i].y, cz_[k] = pts_[i].z, cdi2_[k] = di2_[i], cdk2_[k] = dk2_[i];
      corig_[k] = static_cast<std::int32_t>(i), cbest_[k] = best_a_[i], cbest_d2_[k] = best_a_d2_[i];
    }
    stamp_.assign(cells, 0);
    active_stamp_.assign(cells, 0);
    bucket_start_.assign(cells, 0);
    bucket_count_.assign(cells, 0);
  }

  std::array<int, 3> point_cell(double x, double y, double z) const {
    return {std::clamp(static_cast<int>(std::floor((x - lo_.x) / h_)), 0, dims_[0] - 1),
            std::clamp(static_cast<int>(std::floor((y - lo_.y) / h_)), 0, dims_[1] - 1),
            std::clamp(static_cast<int>(std::floor((z - lo_.z) / h_)), 0, dims_[2] - 1)};
  }
  std::size_t cell_index(const std::array<int, 3>& c) const {
    return (static_cast<std::size_t>(c[2]) * dims_[1] + c[1]) * dims_[0] + c[0];
  }

  // --- nodes ---------------------------------------------------------------------------------

  // Whether point p sees the node at all (its targets); only asked when some point has targets.
  bool sees(std::size_t p, std::int32_t node) const {
    const auto v = static_cast<std::size_t>(node);
    return rules::targets(cloud_, p, tree_.tree[v], tree_.order[v]);
  }

  void on_new_node() {
    children_.emplace_back();
    members_.emplace_back();
    sorted_members_.push_back(0);
    n_hat_.emplace_back(0.0);
    attracted_.push_back(0);
    dirty_.push_back(0);
    rooted_.push_back(0);
  }

  void mark_dirty(std::int32_t node) {
    if (node >= 0 && !dirty_[static_cast<std::size_t>(node)]) {
      dirty_[static_cast<std::size_t>(node)] = 1;
      dirty_list_.push_back(node);
    }
  }

  // Sum of w (s - v) / |s - v| over the node's points in ascending point index.
  void recompute(std::int32_t node) {
    auto& m = members_[static_cast<std::size_t>(node)];
    std::uint32_t& sorted = sorted_members_[static_cast<std::size_t>(node)];
    // The list is sorted up to `sorted`; later entries were appended as points arrived. Stale
    // entries (dead points, points that moved on) go, the tail is sorted and merged in.
    // A dead point's association is -1, so one read tells both.
    auto stale = [&](std::int32_t p) { return assoc_[static_cast<std::size_t>(p)] != node; };
    thread_local std::vector<std::int32_t> head, tail;
    head.clear();
    tail.clear();
    for (std::uint32_t k = 0; k < sorted; ++k) {
      if (!stale(m[k])) head.push_back(m[k]);
    }
    for (std::size_t k = sorted; k < m.size(); ++k) {
      if (!stale(m[k])) tail.push_back(m[k]);
    }
    std::sort(tail.begin(), tail.end());
    m.resize(head.size() + tail.size());
    std::merge(head.begin(), head.end(), tail.begin(), tail.end(), m.begin());
    m.erase(std::unique(m.begin(), m.end()), m.end());
    sorted = static_cast<std::uint32_t>(m.size());
    attracted_[static_cast<std::size_t>(node)] = 0;
    if (m.empty()) return;
    const Vec3d& v = tree_.positions[static_cast<std::size_t>(node)];
    Vec3d n(0.0), first(0.0);
    char attracted = 0;
    const std::int32_t tree = tree_.tree[static_cast<std::size_t>(node)], order = tree_.order[static_cast<std::size_t>(node)];
    for (std::size_t k = 0; k < m.size(); ++k) {
      const std::size_t p = static_cast<std::size_t>(m[k]);
      const Vec3d d(pts_[p].x - v.x, pts_[p].y - v.y, pts_[p].z - v.z);
      const Vec3d term = d * (pts_[p].w / d.length());
      if (k == 0) first = term;
      n += term;
      if (!(pts_[p].w > 0)) continue;
      if (!targeted_) {
        attracted = kFirstChild | kBranch;
      } else {
        if (rules::targets(cloud_, p, tree, order)) attracted |= kFirstChild;
        if (rules::targets(cloud_, p, tree, order + 1)) attracted |= kBranch;
      }
    }
    attracted_[static_cast<std::size_t>(node)] = attracted;
    n_hat_[static_cast<std::size_t>(node)] = rules::attraction_direction(n, first);
  }

  void grow_step(int iteration) {
    const double D = rules::segment_length(s_, iteration);
    const Vec3d g = rules::bias(s_, iteration);
    // A node whose points, D and g are those of its last growth would only repeat its child,
    // which coincides and is not added; so only changed nodes are looked at, unless D or g
    // changed or the trunk wobbles.
    if (trunk_mode_ || reconsider_all_ || rules::step_changes(s_, iteration)) {
      reconsider_all_ = false;
      for (std::size_t v = 0; v < members_.size(); ++v) {
        if (!members_[v].empty()) mark_dirty(static_cast<std::int32_t>(v));
      }
    }
    std::vector<std::int32_t> candidates;
    candidates.swap(dirty_list_);
    std::sort(candidates.begin(), candidates.end());
    for (std::int32_t v : candidates) dirty_[static_cast<std::size_t>(v)] = 0;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, candidates.size(), 16), [&](const auto& range) {
      for (std::size_t k = range.begin(); k != range.end(); ++k) recompute(candidates[k]);
    });
    std::vector<std::optional<Vec3d>> proposals(candidates.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, candidates.size(), 16), [&](const auto& range) {
      for (std::size_t k = range.begin(); k != range.end(); ++k) {
        const std::int32_t v = candidates[k];
        const std::size_t vi = static_cast<std::size_t>(v);
        const bool branches = !children_[vi].empty();
        if (!(attracted_[vi] & (branches ? kBranch : kFirstChild))) continue;
        if (s_.max_children > 0 && children_[vi].size() >= static_cast<std::size_t>(s_.max_children)) continue;
        if (s_.max_order > 0 && tree_.order[vi] + (branches ? 1 : 0) > s_.max_order) continue;
        const bool wobbles = trunk_mode_ && tree_.trunk[vi];
        Vec3d direction = rules::finish_direction(n_hat_[vi], g, wobbles ? rules::wobble(s_, iteration, v) : Vec3d(0.0));
        if (branches && rules::limits_branch_angle(s_)) {
          if (const auto axis = rules::segment_direction(tree_, v)) direction = rules::limit_branch_angle(direction, *axis, s_);
        }
        auto child = rules::place_child(tree_.positions[vi], direction, D, obstacle_);
        if (!child) continue;
        for (std::int32_t c : children_[vi]) {
          if ((tree_.positions[static_cast<std::size_t>(c)] - *child).length() < rules::kCoincide * D) {
            child.reset();
            break;
          }
        }
        proposals[k] = child;
      }
    });
    const std::size_t before = tree_.size();
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      if (!proposals[k]) continue;
      const std::int32_t v = candidates[k];
      const std::size_t vi = static_cast<std::size_t>(v);
      const Vec3d& c = *proposals[k];
      // A layering child brings the new tree's root with it: two nodes, or none.
      const bool layers = s_.layering && tree_.depth[vi] + 1 >= s_.layering_min_depth &&
                          tree_.positions[vi].y > s_.layering_ground_y && c.y <= s_.layering_ground_y;
      if (static_cast<std::int64_t>(tree_.size()) + (layers ? 2 : 1) > s_.max_nodes) break;
      const std::int32_t child = tree_.add_node(c, v, trunk_mode_ && tree_.trunk[vi], tree_.tree[vi], iteration);
      on_new_node();
      children_[vi].push_back(child);
      // Its next child starts a branch, and so is bent by the branching angle: not a repeat.
      if (children_[vi].size() == 1 && rules::limits_branch_angle(s_)) mark_dirty(v);
      if (layers) {
        rooted_[static_cast<std::size_t>(child)] = 1;
        tree_.add_node(Vec3d(c.x, s_.layering_ground_y, c.z), -1, false, tree_.trees++, iteration);
        on_new_node();
        ++layered_;
      }
    }
    // Suckers only where something grew: they do not keep a stalled run going.
    if (tree_.size() > before && rules::sucker_iteration(s_, iteration)) add_suckers(iteration);
  }

  // Suckers: new children of the input roots, in the horizontal plane round each, after the grown children.
  void add_suckers(int iteration) {
    for (std::int32_t root = 0; root < input_roots_; ++root) {
      const auto r = static_cast<std::size_t>(root);
      for (const Vec3d& spot : rules::sucker_spots(s_, iteration, r, tree_.positions[r])) {
        if (obstacle_ && !(obstacle_->distance(spot) > 0.0)) continue;
        if (static_cast<std::int64_t>(tree_.size()) >= s_.max_nodes) return;
        const std::int32_t child = tree_.add_node(spot, root, trunk_mode_ && tree_.trunk[r], tree_.tree[r], iteration);
        on_new_node();
        children_[r].push_back(child);
        ++suckers_;
        // The root's next child is a branch now, which its points may not all see: looked at again.
        mark_dirty(root);
      }
    }
  }

  // --- new nodes against nearby points -------------------------------------------------------

  void take_new_nodes(std::int32_t first, std::int32_t last, int iteration) {
    // New nodes by cell (a counting sort, so each bucket is in ascending node order).
    const std::size_t fresh = static_cast<std::size_t>(last - first);
    std::vector<std::uint32_t> node_cell(fresh);
    std::vector<std::int32_t> bucket_cells;
    ++epoch_;
    for (std::size_t k = 0; k < fresh; ++k) {
      const Vec3d& p = tree_.positions[static_cast<std::size_t>(first) + k];
      std::array<int, 3> c;
      bool inside = true;
      for (int a = 0; a < 3; ++a) {
        c[a] = static_cast<int>(std::floor((p[a] - lo_[a]) / h_));
        inside = inside && c[a] >= -reach_cells_ && c[a] < dims_[a] + reach_cells_;
      }
      node_cell[k] = UINT32_MAX;
      // Out of everyone's reach, or a rooted tip, which points never see.
      if (!inside || rooted_[static_cast<std::size_t>(first) + k]) continue;
      for (int a = 0; a < 3; ++a) c[a] = std::clamp(c[a], 0, dims_[a] - 1);
      node_cell[k] = static_cast<std::uint32_t>(cell_index(c));
      if (stamp_[node_cell[k]] != epoch_) {
        stamp_[node_cell[k]] = epoch_;
        bucket_count_[node_cell[k]] = 0;
        bucket_cells.push_back(static_cast<std::int32_t>(node_cell[k]));
      }
      bucket_count_[node_cell[k]]++;
    }
    std::uint32_t offset = 0;
    for (std::int32_t c : bucket_cells) {
      bucket_start_[static_cast<std::size_t>(c)] = offset;
      offset += bucket_count_[static_cast<std::size_t>(c)];
      bucket_count_[static_cast<std::size_t>(c)] = 0;
    }
    bucket_nodes_.resize(offset);
    for (std::size_t k = 0; k < fresh; ++k) {
      const std::uint32_t c = node_cell[k];
      if (c == UINT32_MAX) continue;
      bucket_nodes_[bucket_start_[c] + bucket_count_[c]++] = first + static_cast<std::int32_t>(k);
    }
    // Cells with live points near a non-empty bucket.
    const std::uint32_t bucket_epoch = epoch_;
    ++epoch_;
    std::vector<std::uint32_t> active;
    for (std::int32_t b : bucket_cells) {
      const int bx = b % dims_[0], by = (b / dims_[0]) % dims_[1], bz = b / (dims_[0] * dims_[1]);
      for (int z = std::max(0, bz - reach_cells_); z <= std::min(dims_[2] - 1, bz + reach_cells_); ++z)
        for (int y = std::max(0, by - reach_cells_); y <= std::min(dims_[1] - 1, by + reach_cells_); ++y)
          for (int x = std::max(0, bx - reach_cells_); x <= std::min(dims_[0] - 1, bx + reach_cells_); ++x) {
            const std::size_t c = cell_index({x, y, z});
            if (cell_live_[c] == 0 || active_stamp_[c] == epoch_) continue;
            active_stamp_[c] = epoch_;
            active.push_back(static_cast<std::uint32_t>(c));
          }
    }
    // Events land in per-thread buffers; deaths are sorted by point below, and the order of the
    // other changes does not matter.
    tbb::enumerable_thread_specific<std::vector<Event>> deaths, gained;
    tbb::enumerable_thread_specific<std::vector<std::int32_t>> lost;
    const bool associating = !trunk_mode_;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, active.size(), 4), [&](const auto& range) {
      std::vector<std::int32_t> killer, cand;
      std::vector<double> cand_x, cand_y, cand_z, hit_d2;
      std::vector<std::uint32_t> hits;
      std::vector<char> changed;
      for (std::size_t k = range.begin(); k != range.end(); ++k) {
        const std::size_t c = active[k];
        const int ax = static_cast<int>(c % dims_[0]), ay = static_cast<int>((c / dims_[0]) % dims_[1]),
                  az = static_cast<int>(c / (static_cast<std::size_t>(dims_[0]) * dims_[1]));
        // A point only cares about nodes nearer than its cached nearest (and within its influence
        // or kill distance); the farthest such reach in the cell bounds the search, so cells the
        // tree has already reached look at few candidates.
        const std::uint32_t first_point = cell_start_[c], live_points = cell_live_[c];
        double cell_reach2 = 0.0;
        for (std::uint32_t j = first_point; j < first_point + live_points; ++j) {
          cell_reach2 = std::max(cell_reach2, std::max(cdk2_[j], std::min(cdi2_[j], cbest_d2_[j])));
        }
        // The new nodes whose reach can touch this cell's box, in ascending order.
        const Vec3d box_lo = lo_ + Vec3d(ax, ay, az) * h_, box_hi = box_lo + Vec3d(h_);
        cand.clear();
        for (int z = std::max(0, az - reach_cells_); z <= std::min(dims_[2] - 1, az + reach_cells_); ++z)
          for (int y = std::max(0, ay - reach_cells_); y <= std::min(dims_[1] - 1, ay + reach_cells_); ++y)
            for (int x = std::max(0, ax - reach_cells_); x <= std::min(dims_[0] - 1, ax + reach_cells_); ++x) {
              const std::size_t b = cell_index({x, y, z});
              if (stamp_[b] != bucket_epoch) continue;
              for (std::uint32_t q = bucket_start_[b]; q < bucket_start_[b] + bucket_count_[b]; ++q) {
                const std::int32_t node = bucket_nodes_[q];
                const Vec3d& v = tree_.positions[static_cast<std::size_t>(node)];
                double gap2 = 0.0;
                for (int a = 0; a < 3; ++a) {
                  const double gap = std::max({box_lo[a] - v[a], 0.0, v[a] - box_hi[a]});
                  gap2 += gap * gap;
                }
                if (gap2 < cell_reach2) cand.push_back(node);
              }
            }
        if (cand.empty()) continue;
        std::sort(cand.begin(), cand.end());
        const std::uint32_t begin = cell_start_[c], end = begin + cell_live_[c];
        const std::size_t n = end - begin;
        killer.assign(n, -1);
        changed.assign(n, 0);
        const double* x = cx_.data() + begin;
        const double* y = cy_.data() + begin;
        const double* z = cz_.data() + begin;
        const double* di2 = cdi2_.data() + begin;
        const double* dk2 = cdk2_.data() + begin;
        std::int32_t* best = cbest_.data() + begin;
        double* best_d2 = cbest_d2_.data() + begin;
        // Candidates come in ascending order and are all newer than any cached node, so a strict
        // "nearer" keeps the lower index on ties, as the rules ask. Point by point, the candidates'
        // coordinates stream from a small local array and the running minima stay in registers.
        cand_x.resize(cand.size()), cand_y.resize(cand.size()), cand_z.resize(cand.size());
        for (std::size_t q = 0; q < cand.size(); ++q) {
          const Vec3d& v = tree_.positions[static_cast<std::size_t>(cand[q])];
          cand_x[q] = v.x, cand_y[q] = v.y, cand_z[q] = v.z;
        }
        const std::size_t m = cand.size();
        hits.resize(m), hit_d2.resize(m);
        for (std::size_t j = 0; j < n; ++j) {
          const double sx = x[j], sy = y[j], sz = z[j];
          const double reach = std::max(dk2[j], std::min(di2[j], best_d2[j]));
          double nearest = best_d2[j], kill_d2 = kInfinity;
          std::int32_t nearest_node = best[j], kill_node = -1;
          const std::size_t found = within_reach(cand_x.data(), cand_y.data(), cand_z.data(), m, sx, sy, sz, reach,
                                                 hits.data(), hit_d2.data());
          const std::size_t point = static_cast<std::size_t>(corig_[begin + j]);
          for (std::size_t h = 0; h < found; ++h) {
            const double d2 = hit_d2[h];
            const std::int32_t node = cand[hits[h]];
            if (targeted_ && !sees(point, node)) continue;
            if (d2 < dk2[j] && d2 < kill_d2) kill_d2 = d2, kill_node = node;
            if (d2 < di2[j] && d2 < nearest) nearest = d2, nearest_node = node;
          }
          killer[j] = kill_node;
          if (nearest_node != best[j]) {
            best[j] = nearest_node;
            best_d2[j] = nearest;
            changed[j] = 1;
          }
        }
        std::uint32_t out = begin;
        for (std::size_t j = 0; j < n; ++j) {
          const std::uint32_t from = begin + static_cast<std::uint32_t>(j);
          // Each point lives in one cell, so this task alone writes its entries.
          const std::size_t p = static_cast<std::size_t>(corig_[from]);
          if (killer[j] >= 0) {
            deaths.local().push_back({corig_[from], killer[j]});
            if (assoc_[p] >= 0) lost.local().push_back(assoc_[p]);
            assoc_[p] = -1;
            alive_[p] = 0;
            continue;
          }
          if (changed[j]) {
            best_a_[p] = cbest_[from];
            best_a_d2_[p] = cbest_d2_[from];
            // While the trunk rule holds, update_trunk decides the association.
            if (associating) {
              if (assoc_[p] >= 0) lost.local().push_back(assoc_[p]);
              assoc_[p] = cbest_[from];
              gained.local().push_back({corig_[from], cbest_[from]});
            }
          }
          if (out != from) {
            cx_[out] = cx_[from], cy_[out] = cy_[from], cz_[out] = cz_[from], cdi2_[out] = cdi2_[from];
            cdk2_[out] = cdk2_[from], corig_[out] = corig_[from], cbest_[out] = cbest_[from], cbest_d2_[out] = cbest_d2_[from];
          }
          ++out;
        }
        cell_live_[c] = out - begin;
      }
    });
    std::vector<Event> died;
    for (auto& list : deaths) died.insert(died.end(), list.begin(), list.end());
    // Deaths in point order, so that leaf spots come out as in the reference.
    std::sort(died.begin(), died.end(), [](const Event& a, const Event& b) { return a.point < b.point; });
    record_deaths(died, iteration);
    for (const auto& list : lost) {
      for (std::int32_t node : list) mark_dirty(node);
    }
    // Points only ever move to new nodes: their member lists are filled by a counting sort
    // (the order inside a list does not matter; it is sorted when summed).
    std::vector<std::uint32_t> offsets(fresh + 1, 0);
    for (const auto& list : gained) {
      for (const Event& e : list) offsets[static_cast<std::size_t>(e.node - first) + 1]++;
    }
    for (std::size_t k = 0; k < fresh; ++k) {
      offsets[k + 1] += offsets[k];
      const std::uint32_t count = offsets[k + 1] - offsets[k];
      if (count == 0) continue;
      members_[static_cast<std::size_t>(first) + k].reserve(count);
      mark_dirty(first + static_cast<std::int32_t>(k));
    }
    for (const auto& list : gained) {
      for (const Event& e : list) members_[static_cast<std::size_t>(e.node)].push_back(e.point);
    }
    if (trunk_mode_) update_trunk(first, last);
    if (trunk_mode_ && killed_ > static_cast<std::size_t>(s_.trunk_reach_kills)) end_trunk();
  }

  // Deaths, in ascending point order: counted, and the leaf spots their killers may grow.
  void record_deaths(const std::vector<Event>& died, int iteration) {
    for (const Event& e : died) {
      const std::size_t p = static_cast<std::size_t>(e.point);
      alive_[p] = 0;
      rules::spawn_leaves(s_, iteration, p, cloud_.leaf_chance[p], e.node, tree_.positions[static_cast<std::size_t>(e.node)],
                          tree_.leaves);
    }
    live_ -= died.size();
    killed_ += died.size();
  }

  void associate(std::int32_t point, std::int32_t node) {
    const std::size_t p = static_cast<std::size_t>(point);
    if (assoc_[p] == node) return;
    mark_dirty(assoc_[p]);
    assoc_[p] = node;
    if (node >= 0) {
      members_[static_cast<std::size_t>(node)].push_back(point);
      mark_dirty(node);
    }
  }

  // Trunk nodes reach every point: each live point also knows its nearest trunk node.
  void update_trunk(std::int32_t first, std::int32_t last) {
    std::vector<std::int32_t> trunk_nodes;
    for (std::int32_t node = first; node < last; ++node) {
      if (tree_.trunk[static_cast<std::size_t>(node)] && !rooted_[static_cast<std::size_t>(node)]) trunk_nodes.push_back(node);
    }
    const std::size_t n = pts_.size();
    std::vector<std::int32_t> want(n, -2);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& range) {
      for (std::size_t p = range.begin(); p != range.end(); ++p) {
        if (!alive_[p]) continue;
        for (std::int32_t node : trunk_nodes) {
          if (targeted_ && !sees(p, node)) continue;
          const Vec3d& v = tree_.positions[static_cast<std::size_t>(node)];
          const double dx = pts_[p].x - v.x, dy = pts_[p].y - v.y, dz = pts_[p].z - v.z;
          const double d2 = dx * dx + dy * dy + dz * dz;
          if (better(d2, node, best_t_d2_[p], best_t_[p])) {
            best_t_d2_[p] = d2;
            best_t_[p] = node;
          }
        }
        const std::int32_t chosen = better(best_a_d2_[p], best_a_[p], best_t_d2_[p], best_t_[p]) && best_a_[p] >= 0
                                        ? best_a_[p]
                                        : best_t_[p];
        if (chosen != assoc_[p]) want[p] = chosen;
      }
    });
    for (std::size_t p = 0; p < n; ++p) {
      if (want[p] != -2) associate(static_cast<std::int32_t>(p), want[p]);
    }
  }

  void end_trunk() {
    trunk_mode_ = false;
    // Trunk nodes last grew with a wobble; without it their next child may differ.
    reconsider_all_ = true;
    for (std::size_t p = 0; p < pts_.size(); ++p) {
      if (alive_[p]) associate(static_cast<std::int32_t>(p), best_a_[p]);
    }
  }

  // --- self-generating clouds ----------------------------------------------------------------

  void spawn(int iteration, int index) {
    const std::int32_t tip = rules::choose_tip(tree_, index, s_.seed);
    const std::int32_t id = *std::max_element(cloud_.cloud.begin(), cloud_.cloud.end()) + 1;
    const std::uint64_t most = static_cast<std::uint64_t>(std::max(s_.clouds.points_min, s_.clouds.points_max));
    if (s_.max_points > 0 && cloud_.size() + most > s_.max_points) {
      throw RuntimeError("self-generated cloud " + std::to_string(index + 1) + " could bring the attraction points to " +
                         std::to_string(cloud_.size() + most) + ", over the budget of " + std::to_string(s_.max_points) +
                         " (--max-points); lower max_clouds or cloud_points_range");
    }
    const io::PointCloud extra = rules::spawn_cloud(s_, index, tree_, tip, first_cloud_, id);
    const std::size_t from = cloud_.size();
    cloud_.append(extra);
    append_point_data(from);
    // The new points meet every node so far: kills first (the nearest node within reach), then
    // the nearest node in reach, then the trunk.
    std::vector<Event> died;
    for (std::size_t p = from; p < cloud_.size(); ++p) {
      std::int32_t killer = -1;
      double killer_d2 = kInfinity;
      for (std::size_t v = 0; v < tree_.size(); ++v) {
        const Vec3d& q = tree_.positions[v];
        const double dx = pts_[p].x - q.x, dy = pts_[p].y - q.y, dz = pts_[p].z - q.z;
        const double d2 = dx * dx + dy * dy + dz * dz;
        const auto node = static_cast<std::int32_t>(v);
        if (rooted_[v] || (targeted_ && !sees(p, node))) continue;
        if (d2 < dk2_[p] && better(d2, node, killer_d2, killer)) killer_d2 = d2, killer = node;
        if (d2 < di2_[p] && better(d2, node, best_a_d2_[p], best_a_[p])) best_a_d2_[p] = d2, best_a_[p] = node;
        if (trunk_mode_ && tree_.trunk[v] && better(d2, node, best_t_d2_[p], best_t_[p])) best_t_d2_[p] = d2, best_t_[p] = node;
      }
      if (killer >= 0) died.push_back({static_cast<std::int32_t>(p), killer});
    }
    record_deaths(died, iteration);
    for (std::size_t p = from; p < cloud_.size(); ++p) {
      if (!alive_[p]) continue;
      std::int32_t chosen = best_a_[p];
      if (trunk_mode_ && !(best_a_[p] >= 0 && better(best_a_d2_[p], best_a_[p], best_t_d2_[p], best_t_[p]))) chosen = best_t_[p];
      associate(static_cast<std::int32_t>(p), chosen);
    }
    build_cells();
    if (trunk_mode_ && killed_ > static_cast<std::size_t>(s_.trunk_reach_kills)) end_trunk();
  }

  GrowthSettings s_;
  io::PointCloud cloud_, first_cloud_;
  const ObstacleField* obstacle_ = nullptr;
  skeleton::Skeleton tree_;

  // What a node's attraction sum reads of a point, together: one cache line per point.
  struct PointSample {
    double x, y, z, w;
  };
  std::vector<PointSample> pts_;
  std::vector<double> di2_, dk2_;
  std::vector<char> alive_;
  std::vector<std::int32_t> assoc_, best_a_, best_t_;
  std::vector<double> best_a_d2_, best_t_d2_;
  std::size_t live_ = 0, killed_ = 0;
  double max_reach_ = 0.0;
  bool trunk_mode_ = false;
  bool reconsider_all_ = false;
  bool targeted_ = false;  // some point targets fewer than all nodes
  std::int32_t input_roots_ = 0;
  int layered_ = 0, suckers_ = 0;

  Vec3d lo_{0.0};
  double h_ = 1.0;
  int dims_[3] = {1, 1, 1};
  int reach_cells_ = 1;
  std::vector<std::uint32_t> cell_start_, cell_live_, stamp_, active_stamp_, bucket_start_, bucket_count_;
  std::vector<std::int32_t> bucket_nodes_;
  std::uint32_t epoch_ = 0;
  std::vector<double> cx_, cy_, cz_, cdi2_, cdk2_, cbest_d2_;
  std::vector<std::int32_t> corig_, cbest_;

  std::vector<std::vector<std::int32_t>> children_, members_;
  std::vector<std::uint32_t> sorted_members_;
  std::vector<Vec3d> n_hat_;
  // Per node: whether a point of S(v) with a positive weight sees the child v would grow, as its
  // first child (kFirstChild, of v's order) or as a branch (kBranch, of the next order).
  static constexpr char kFirstChild = 1, kBranch = 2;
  std::vector<char> attracted_, dirty_;
  // Per node: a tip that rooted by layering. Points never see it: it neither attracts nor kills.
  std::vector<char> rooted_;
  std::vector<std::int32_t> dirty_list_;
};

}  // namespace

skeleton::Skeleton grow(const GrowthInput& input, const GrowthSettings& settings, GrowthReport* report,
                        const GrowthProgress& progress) {
  Engine engine(input, settings);
  return engine.run(report, progress);
}

}  // namespace scatree::sca
