#include "skeleton/grow.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace scatree::skeleton {

double eased_time(double time, double iterations, Ease ease) {
  if (!(iterations > 0)) return time;
  const double u = std::clamp(time / iterations, 0.0, 1.0);
  double e = u;
  switch (ease) {
    case Ease::kLinear: e = u; break;
    case Ease::kIn: e = u * u; break;
    case Ease::kOut: e = 1 - (1 - u) * (1 - u); break;
    case Ease::kInOut: e = u * u * (3 - 2 * u); break;
  }
  return iterations * e;
}

Skeleton grow_to(const Skeleton& grown, const GrowOverTime& s) {
  std::int32_t last = grown.iterations;
  for (std::int32_t b : grown.born) last = std::max(last, b);
  if (s.time >= last) return grown;
  const double t = eased_time(s.time, last, s.ease);
  const std::size_t n = grown.size();

  // How much of each node's segment exists: 1 for a node born by then, a fraction for one born in
  // the iteration under way, 0 for one still to come. Roots always exist.
  std::vector<double> grown_part(n, 0.0);
  std::vector<std::int32_t> remap(n, -1);
  Skeleton out;
  out.iterations = grown.iterations;
  out.trees = grown.trees;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t p = grown.parent[i];
    double f = p < 0 ? 1.0 : std::clamp(t - (grown.born[i] - 1), 0.0, 1.0);
    if (p >= 0 && remap[static_cast<std::size_t>(p)] < 0) f = 0.0;
    if (p >= 0 && f <= 0.0) continue;
    grown_part[i] = f;
    Vec3d position = grown.positions[i];
    if (p >= 0) {
      const auto q = static_cast<std::size_t>(p);
      position = out.positions[static_cast<std::size_t>(remap[q])] + (grown.positions[i] - grown.positions[q]) * f;
    }
    remap[i] = out.add_node(position, p < 0 ? -1 : remap[static_cast<std::size_t>(p)], grown.trunk[i] != 0, grown.tree[i],
                            grown.born[i]);
    out.depth.back() = grown.depth[i];
    out.order.back() = grown.order[i];
  }
  const std::size_t m = out.size();

  // Radii, when the input has them.
  out.radius.assign(m, 0.0f);
  const bool has_radii = !grown.radius.empty() && *std::max_element(grown.radius.begin(), grown.radius.end()) > 0.0f;
  if (has_radii && m > 0) {
    std::vector<int> children(n, 0);
    for (std::int32_t p : grown.parent) {
      if (p >= 0) ++children[static_cast<std::size_t>(p)];
    }
    double tip = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
      if (children[i] == 0) tip = std::min(tip, static_cast<double>(grown.radius[i]));
    }
    if (!std::isfinite(tip) || tip <= 0) tip = *std::max_element(grown.radius.begin(), grown.radius.end());
    const double e = s.exponent;
    // The pipe model over a set of nodes, each tip weighted by how much of it exists (1: whole).
    auto pipe = [&](const std::vector<double>& part, std::vector<double>& radius) {
      radius.assign(n, 0.0);
      std::vector<double> sum(n, 0.0);
      for (std::size_t k = n; k-- > 0;) {
        if (part[k] <= 0.0) continue;
        const double own = tip * std::max(0.5, std::pow(part[k], 1.0 / e));
        radius[k] = std::max(own, sum[k] > 0 ? std::pow(sum[k], 1.0 / e) : 0.0);
        const std::int32_t p = grown.parent[k];
        if (p >= 0) sum[static_cast<std::size_t>(p)] += std::pow(radius[k], e);
      }
    };
    std::vector<double> now, whole;
    pipe(grown_part, now);
    pipe(std::vector<double>(n, 1.0), whole);
    // Per tree, the scale that makes the whole tree's pipe model meet the input's root radius.
    std::vector<double> scale(static_cast<std::size_t>(std::max<std::int32_t>(grown.trees, 1)) + 1, 1.0);
    for (std::size_t i = 0; i < n; ++i) {
      const auto tree = static_cast<std::size_t>(std::clamp<std::int32_t>(grown.tree[i], 0, static_cast<std::int32_t>(scale.size()) - 1));
      if (grown.parent[i] < 0 && whole[i] > 0) scale[tree] = grown.radius[i] / whole[i];
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (remap[i] < 0) continue;
      const auto tree = static_cast<std::size_t>(std::clamp<std::int32_t>(grown.tree[i], 0, static_cast<std::int32_t>(scale.size()) - 1));
      const double r = std::min(static_cast<double>(grown.radius[i]), now[i] * scale[tree]);
      out.radius[static_cast<std::size_t>(remap[i])] = static_cast<float>(std::max(r, 1e-9));
    }
  }

  // Leaf spots: all of them, in order. Each grows from the moment its node appears, over
  // leaf_grow iterations or what is left before the last, so that every leaf is whole at the end.
  out.leaves = grown.leaves;
  for (LeafSpot& leaf : out.leaves) {
    std::int32_t node = leaf.node;
    const double start = grown.born[static_cast<std::size_t>(node)] - 1.0;
    while (remap[static_cast<std::size_t>(node)] < 0) node = grown.parent[static_cast<std::size_t>(node)];
    const double span = std::max(1e-9, std::min(s.leaf_grow, last - start));
    const double grow = node == leaf.node ? std::clamp((t - start) / span, 0.0, 1.0) : 0.0;
    leaf.scale = static_cast<float>(leaf.scale * grow);
    leaf.node = remap[static_cast<std::size_t>(node)];
    leaf.position = Vec3f(out.positions[static_cast<std::size_t>(leaf.node)]);
  }
  return out;
}

}  // namespace scatree::skeleton
