#include "skeleton/skeleton.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <istream>
#include <ostream>
#include <string>

#include "core/binary.h"
#include "core/error.h"

namespace scatree::skeleton {
namespace {

constexpr char kMagic[8] = {'S', 'C', 'T', 'S', 'K', 'E', 'L', '2'};
// Before `order`: the same without it.
constexpr char kMagicWithoutOrder[8] = {'S', 'C', 'T', 'S', 'K', 'E', 'L', '1'};

}  // namespace

std::vector<std::int32_t> branch_orders(const std::vector<std::int32_t>& parent) {
  std::vector<std::int32_t> order(parent.size(), 0);
  std::vector<std::uint8_t> has_child(parent.size(), 0);
  for (std::size_t i = 0; i < parent.size(); ++i) {
    if (parent[i] < 0) continue;
    const auto up = static_cast<std::size_t>(parent[i]);
    order[i] = order[up] + (has_child[up] ? 1 : 0);
    has_child[up] = 1;
  }
  return order;
}

std::int32_t Skeleton::add_node(const Vec3d& position, std::int32_t parent_index, bool is_trunk, std::int32_t tree_id,
                                std::int32_t iteration) {
  positions.push_back(position);
  parent.push_back(parent_index);
  depth.push_back(parent_index < 0 ? 0 : depth[static_cast<std::size_t>(parent_index)] + 1);
  if (has_child_.size() != parent.size() - 1) {
    has_child_.assign(parent.size() - 1, 0);
    for (std::size_t i = 0; i + 1 < parent.size(); ++i) {
      if (parent[i] >= 0) has_child_[static_cast<std::size_t>(parent[i])] = 1;
    }
  }
  if (parent_index < 0) {
    order.push_back(0);
  } else {
    const auto up = static_cast<std::size_t>(parent_index);
    order.push_back(order[up] + (has_child_[up] ? 1 : 0));
    has_child_[up] = 1;
  }
  has_child_.push_back(0);
  trunk.push_back(is_trunk ? 1 : 0);
  tree.push_back(tree_id);
  born.push_back(iteration);
  radius.push_back(0.0f);
  return static_cast<std::int32_t>(positions.size() - 1);
}

void Skeleton::validate() const {
  const std::size_t n = positions.size();
  if (parent.size() != n || depth.size() != n || order.size() != n || trunk.size() != n || tree.size() != n ||
      born.size() != n || radius.size() != n) {
    throw RuntimeError("skeleton arrays do not match the number of nodes");
  }
  if (trees < 0) throw RuntimeError("skeleton data has a negative tree count");
  const std::int32_t tree_ids = std::max(trees, std::int32_t{1});
  for (std::size_t i = 0; i < n; ++i) {
    if (tree[i] < 0 || tree[i] >= tree_ids) {
      throw RuntimeError("skeleton node " + std::to_string(i) + " belongs to tree " + std::to_string(tree[i]) + " of " +
                         std::to_string(tree_ids));
    }
    if (parent[i] >= static_cast<std::int32_t>(i)) throw RuntimeError("skeleton node " + std::to_string(i) + " comes before its parent");
    if (order[i] < 0) throw RuntimeError("skeleton node " + std::to_string(i) + " has a negative branch order");
    const Vec3d& p = positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) || !std::isfinite(radius[i])) {
      throw RuntimeError("skeleton node " + std::to_string(i) + " has a non-finite value");
    }
  }
  for (const LeafSpot& leaf : leaves) {
    if (leaf.node < 0 || static_cast<std::size_t>(leaf.node) >= n) throw RuntimeError("a leaf refers to a missing node");
  }
}

std::vector<std::vector<std::int32_t>> Skeleton::children() const {
  std::vector<std::vector<std::int32_t>> out(positions.size());
  for (std::size_t i = 0; i < parent.size(); ++i) {
    if (parent[i] >= 0) out[static_cast<std::size_t>(parent[i])].push_back(static_cast<std::int32_t>(i));
  }
  return out;
}

std::vector<std::vector<std::int32_t>> Skeleton::runs() const {
  const auto kids = children();
  std::vector<std::vector<std::int32_t>> out;
  for (std::size_t i = 0; i < size(); ++i) {
    const std::int32_t p = parent[i];
    if (p < 0) continue;
    // A run starts where the parent is a root or branches.
    const auto up = static_cast<std::size_t>(p);
    if (parent[up] >= 0 && kids[up].size() == 1) continue;
    std::vector<std::int32_t> run{p, static_cast<std::int32_t>(i)};
    for (std::size_t node = i; kids[node].size() == 1;) {
      node = static_cast<std::size_t>(kids[node][0]);
      run.push_back(static_cast<std::int32_t>(node));
    }
    out.push_back(std::move(run));
  }
  return out;
}

void write_skeleton_binary(const Skeleton& s, std::ostream& out) {
  out.write(kMagic, sizeof(kMagic));
  write_array(out, s.positions);
  write_array(out, s.parent);
  write_array(out, s.depth);
  write_array(out, s.order);
  write_array(out, s.trunk);
  write_array(out, s.tree);
  write_array(out, s.born);
  write_array(out, s.radius);
  write_array(out, s.leaves);
  const std::int32_t counts[2] = {s.iterations, s.trees};
  out.write(reinterpret_cast<const char*>(counts), sizeof(counts));
}

Skeleton read_skeleton_binary(std::istream& in) {
  char magic[sizeof(kMagic)];
  in.read(magic, sizeof(magic));
  const bool has_order = in && std::memcmp(magic, kMagic, sizeof(kMagic)) == 0;
  if (!has_order && !(in && std::memcmp(magic, kMagicWithoutOrder, sizeof(kMagic)) == 0)) throw RuntimeError("not skeleton data");
  Skeleton s;
  read_array(in, s.positions, "skeleton data");
  read_array(in, s.parent, "skeleton data");
  read_array(in, s.depth, "skeleton data");
  if (has_order) read_array(in, s.order, "skeleton data");
  read_array(in, s.trunk, "skeleton data");
  read_array(in, s.tree, "skeleton data");
  read_array(in, s.born, "skeleton data");
  read_array(in, s.radius, "skeleton data");
  read_array(in, s.leaves, "skeleton data");
  std::int32_t counts[2];
  in.read(reinterpret_cast<char*>(counts), sizeof(counts));
  if (!in) throw RuntimeError("truncated skeleton data");
  s.iterations = counts[0];
  s.trees = counts[1];
  if (!has_order) {
    // branch_orders reads parents before their children, which validate() checks first.
    s.order.assign(s.size(), 0);
    s.validate();
    s.order = branch_orders(s.parent);
  }
  s.validate();
  return s;
}

Skeleton smooth(const Skeleton& input, int iterations, double strength) {
  Skeleton out = input;
  const auto children = input.children();
  std::vector<Vec3d> next = out.positions;
  for (int it = 0; it < iterations; ++it) {
    for (std::size_t i = 0; i < out.size(); ++i) {
      if (out.parent[i] < 0 || children[i].empty()) continue;  // roots and tips stay
      Vec3d sum = out.positions[static_cast<std::size_t>(out.parent[i])];
      for (std::int32_t c : children[i]) sum += out.positions[static_cast<std::size_t>(c)];
      const Vec3d mean = sum / static_cast<double>(children[i].size() + 1);
      next[i] = out.positions[i] + (mean - out.positions[i]) * strength;
    }
    out.positions.swap(next);
    next = out.positions;
  }
  for (LeafSpot& leaf : out.leaves) leaf.position = Vec3f(out.positions[static_cast<std::size_t>(leaf.node)]);
  return out;
}

Skeleton prune(const Skeleton& input, double min_length, int passes) {
  Skeleton current = input;
  for (int pass = 0; pass < passes; ++pass) {
    const auto children = current.children();
    std::vector<char> removed(current.size(), 0);
    bool any = false;
    for (std::size_t tip = 0; tip < current.size(); ++tip) {
      if (!children[tip].empty() || current.parent[tip] < 0) continue;
      // Walk down to the branching node (or root) the twig hangs from.
      double length = 0.0;
      std::vector<std::size_t> twig;
      std::size_t node = tip;
      while (true) {
        const std::int32_t up = current.parent[node];
        twig.push_back(node);
        length += (current.positions[node] - current.positions[static_cast<std::size_t>(up)]).length();
        if (current.parent[static_cast<std::size_t>(up)] < 0 || children[static_cast<std::size_t>(up)].size() > 1) break;
        node = static_cast<std::size_t>(up);
      }
      if (length < min_length) {
        for (std::size_t t : twig) removed[t] = 1;
        any = true;
      }
    }
    if (!any) break;
    Skeleton next;
    next.iterations = current.iterations;
    next.trees = current.trees;
    std::vector<std::int32_t> remap(current.size(), -1);
    for (std::size_t i = 0; i < current.size(); ++i) {
      if (removed[i]) continue;
      const std::int32_t p = current.parent[i] < 0 ? -1 : remap[static_cast<std::size_t>(current.parent[i])];
      remap[i] = next.add_node(current.positions[i], p, current.trunk[i] != 0, current.tree[i], current.born[i]);
      next.radius.back() = current.radius[i];
      next.order.back() = current.order[i];  // a branch keeps its order when a twig before it goes
    }
    for (const LeafSpot& leaf : current.leaves) {
      if (remap[static_cast<std::size_t>(leaf.node)] < 0) continue;
      LeafSpot moved = leaf;
      moved.node = remap[static_cast<std::size_t>(leaf.node)];
      next.leaves.push_back(moved);
    }
    current = std::move(next);
  }
  return current;
}

}  // namespace scatree::skeleton

namespace scatree::skeleton {

namespace {

// The taper (PipeSettings::taper) over the pipe radii `pipe`, run by run from the roots up: a run
// starts no thicker than the node it leaves, so no path from a root ever gets thicker.
std::vector<double> tapered(const Skeleton& s, const std::vector<double>& pipe, double taper) {
  std::vector<double> r = pipe;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.parent[i] < 0) r[i] = pipe[i] * (1 + taper);
  }
  // runs() lists a run after the run that ends where it starts (their second nodes are in order).
  for (const auto& run : s.runs()) {
    const auto start = static_cast<std::size_t>(run.front());
    const double top = pipe[static_cast<std::size_t>(run.back())];
    const double base = std::min(top * (1 + taper), r[start]);
    std::vector<double> along(run.size(), 0.0);
    for (std::size_t k = 1; k < run.size(); ++k) {
      along[k] = along[k - 1] + (s.positions[static_cast<std::size_t>(run[k])] - s.positions[static_cast<std::size_t>(run[k - 1])]).length();
    }
    const double length = along.back();
    for (std::size_t k = 1; k < run.size(); ++k) {
      const double u = length > 0 ? 1 - along[k] / length : 0.0;  // 1 at the base, 0 at the top
      r[static_cast<std::size_t>(run[k])] = k + 1 == run.size() ? top : top + (base - top) * u;
    }
  }
  return r;
}

// A fixed, well-spread angle per tree for the flare's first lobe (golden-angle steps).
double flare_phase(std::int32_t tree) { return std::fmod(2.399963229728653 * (tree + 1), 2 * kPi); }

// Buttress roots at the base of every tree (PipeSettings::flare).
void add_flare(Skeleton& s, const PipeSettings& settings) {
  const std::size_t n = s.size();
  const auto kids = s.children();
  constexpr int kNodes = 5;  // per lobe, after the node on the trunk it leaves
  for (std::size_t root = 0; root < n; ++root) {
    if (s.parent[root] >= 0 || kids[root].empty()) continue;
    const double R = s.radius[root];
    if (!(R > 0)) continue;
    // The trunk node the lobes leave: the first along the trunk at flare_height root radii of arc.
    const double attach_height = settings.flare_height * R;
    std::size_t attach = root;
    double along = 0;
    while (kids[attach].size() == 1 && along < attach_height) {
      const auto next = static_cast<std::size_t>(kids[attach][0]);
      along += (s.positions[next] - s.positions[attach]).length();
      attach = next;
    }
    if (attach == root) continue;
    const Vec3d base = s.positions[root];
    const Vec3d top = s.positions[attach];
    const double rise = top.y - base.y;
    if (!(rise > 0)) continue;
    const double reach = R * (1 + settings.flare);  // from the trunk's axis to a lobe's foot
    const double r_top = std::min<double>(s.radius[attach], 0.45 * R);
    for (int lobe = 0; lobe < settings.flare_lobes; ++lobe) {
      const double angle = flare_phase(s.tree[root]) + 2 * kPi * lobe / settings.flare_lobes;
      const Vec3d out(std::cos(angle), 0, std::sin(angle));
      std::int32_t parent = static_cast<std::int32_t>(attach);
      for (int k = 1; k <= kNodes; ++k) {
        const double t = static_cast<double>(k) / kNodes;
        // Concave, like a buttress: out along a line from the axis, down as (1 - t)^2.
        const Vec3d axis = top + (base - top) * t;
        const Vec3d p = Vec3d(axis.x, top.y - rise * (1 - (1 - t) * (1 - t)), axis.z) + out * (reach * t);
        const std::int32_t node = s.add_node(p, parent, true, s.tree[root], s.born[root]);
        s.radius[static_cast<std::size_t>(node)] = static_cast<float>(r_top * (1 - 0.8 * t));
        parent = node;
      }
    }
  }
}

}  // namespace

Skeleton pipe_radii(const Skeleton& input, const PipeSettings& settings) {
  Skeleton out = input;
  const std::size_t n = out.size();
  std::vector<double> power(n, 0.0);  // sum of children's r^e
  std::vector<char> has_child(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (out.parent[i] >= 0) has_child[static_cast<std::size_t>(out.parent[i])] = 1;
  }
  const double e = settings.exponent;
  std::vector<double> radius(n, 0.0);
  // Children come after their parents, so one backward pass sees every child first.
  for (std::size_t k = n; k-- > 0;) {
    radius[k] = has_child[k] ? std::pow(power[k], 1.0 / e) : settings.tip_radius;
    if (out.parent[k] >= 0) power[static_cast<std::size_t>(out.parent[k])] += std::pow(radius[k], e);
  }
  if (settings.taper > 0) radius = tapered(out, radius, settings.taper);
  if (settings.root_radius > 0) {
    std::vector<double> scale(static_cast<std::size_t>(std::max(out.trees, 1)), 1.0);
    for (std::size_t i = 0; i < n; ++i) {
      if (out.parent[i] < 0 && radius[i] > 0) scale[static_cast<std::size_t>(out.tree[i])] = settings.root_radius / radius[i];
    }
    for (std::size_t i = 0; i < n; ++i) radius[i] *= scale[static_cast<std::size_t>(out.tree[i])];
  }
  for (std::size_t i = 0; i < n; ++i) {
    double r = std::max(radius[i], settings.min_radius);
    if (settings.max_radius > 0) r = std::min(r, settings.max_radius);
    out.radius[i] = static_cast<float>(r);
  }
  if (settings.flare > 0 && settings.flare_lobes > 0) add_flare(out, settings);
  return out;
}

}  // namespace scatree::skeleton
