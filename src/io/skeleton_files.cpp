#include "io/skeleton_files.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/text.h"
#include "io/input.h"
#include "io/ply_reader.h"

namespace fs = std::filesystem;

namespace scatree::io {
namespace {

template <class T>
void put(std::ofstream& out, T value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}

void write_ply(const skeleton::Skeleton& s, std::ofstream& out) {
  std::size_t edges = 0;
  for (std::int32_t p : s.parent) edges += p >= 0;
  out << "ply\nformat binary_little_endian 1.0\ncomment scatree skeleton: parent is -1 at a root\n"
      << "element vertex " << s.size() << "\nproperty float x\nproperty float y\nproperty float z\n"
      << "property float radius\nproperty int parent\nproperty int depth\nproperty int order\nproperty int tree\n"
      << "element edge " << edges << "\nproperty int vertex1\nproperty int vertex2\n"
      << "element leaf " << s.leaves.size() << "\nproperty int node\nproperty float x\nproperty float y\n"
      << "property float z\nproperty float qx\nproperty float qy\nproperty float qz\nproperty float qw\n"
      << "property float scale\nproperty int type\nend_header\n";
  for (std::size_t i = 0; i < s.size(); ++i) {
    put(out, static_cast<float>(s.positions[i].x));
    put(out, static_cast<float>(s.positions[i].y));
    put(out, static_cast<float>(s.positions[i].z));
    put(out, s.radius[i]);
    put(out, s.parent[i]);
    put(out, s.depth[i]);
    put(out, s.order[i]);
    put(out, s.tree[i]);
  }
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.parent[i] < 0) continue;
    put(out, s.parent[i]);
    put(out, static_cast<std::int32_t>(i));
  }
  for (const skeleton::LeafSpot& leaf : s.leaves) {
    put(out, leaf.node);
    put(out, leaf.position.x);
    put(out, leaf.position.y);
    put(out, leaf.position.z);
    for (float q : leaf.orientation) put(out, q);
    put(out, leaf.scale);
    put(out, leaf.type);
  }
}

void write_obj(const skeleton::Skeleton& s, std::ofstream& out) {
  out << "# scatree skeleton: " << s.size() << " nodes, one polyline per unbranched run\n";
  char line[96];
  for (const Vec3d& p : s.positions) {
    std::snprintf(line, sizeof(line), "v %.9g %.9g %.9g\n", p.x, p.y, p.z);
    out << line;
  }
  for (const auto& run : s.runs()) {
    out << "l";
    for (std::int32_t node : run) out << " " << node + 1;
    out << "\n";
  }
}

// What a file says, in its own vertex order, before the nodes are put in the Skeleton's.
struct FileForest {
  std::vector<Vec3d> positions;
  std::vector<float> radius;
  // How the vertices connect: each one's parent (-1 at a root; scatree's PLY), or, when that is
  // empty, undirected segments already checked to form a forest.
  std::vector<std::int32_t> parent;
  std::vector<std::array<std::uint32_t, 2>> segments;
  std::vector<skeleton::LeafSpot> leaves;  // `node` is a vertex index in the file
};

// Union-find over the vertices, so that the segment closing a loop is refused where it is read.
class Components {
 public:
  explicit Components(std::size_t vertices) : up_(vertices) { std::iota(up_.begin(), up_.end(), 0u); }

  // Joins the components of a and b; false when they are one already.
  bool join(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    up_[std::max(a, b)] = std::min(a, b);
    return true;
  }

 private:
  std::uint32_t find(std::uint32_t v) {
    while (up_[v] != v) {
      up_[v] = up_[up_[v]];
      v = up_[v];
    }
    return v;
  }

  std::vector<std::uint32_t> up_;
};

// Why a segment between a and b (file indices, as the file counts them) is refused.
std::string loop_text(std::uint64_t a, std::uint64_t b) {
  if (a == b) return "joins vertex " + std::to_string(a) + " to itself";
  return "closes a loop: vertices " + std::to_string(a) + " and " + std::to_string(b) +
         " are already connected, and a skeleton is a forest (one path between any two vertices)";
}

std::string too_many_vertices(const std::string& name, std::uint64_t count) {
  return name + ": the file has " + std::to_string(count) + " vertices, more than the " +
         std::to_string(kMaxSkeletonFileNodes) + " a skeleton holds";
}

// The file's forest as a Skeleton: the roots first, then breadth first from all of them at once,
// each node's children in file order, the way sca_grow adds nodes.
skeleton::Skeleton in_skeleton_order(FileForest&& file, SkeletonRoot root_choice, const std::string& name) {
  const std::size_t n = file.positions.size();
  const bool by_parent = !file.parent.empty();
  // Adjacency, compressed: a parent's children, or each segment at both of its ends. A forest has
  // fewer segments than vertices, so 32-bit offsets hold it.
  std::vector<std::uint32_t> start(n + 1, 0), next;
  if (by_parent) {
    for (std::int32_t p : file.parent) {
      if (p >= 0) ++start[static_cast<std::size_t>(p) + 1];
    }
  } else {
    for (const auto& segment : file.segments) ++start[segment[0] + 1], ++start[segment[1] + 1];
  }
  std::partial_sum(start.begin(), start.end(), start.begin());
  next.resize(start[n]);
  {
    std::vector<std::uint32_t> filled(start.begin(), start.end() - 1);
    if (by_parent) {
      for (std::size_t i = 0; i < n; ++i) {
        const std::int32_t p = file.parent[i];
        if (p >= 0) next[filled[static_cast<std::size_t>(p)]++] = static_cast<std::uint32_t>(i);
      }
    } else {
      for (const auto& segment : file.segments) {
        next[filled[segment[0]]++] = segment[1];
        next[filled[segment[1]]++] = segment[0];
      }
    }
  }
  std::vector<std::array<std::uint32_t, 2>>().swap(file.segments);
  for (std::size_t v = 0; v < n; ++v) std::sort(next.begin() + start[v], next.begin() + start[v + 1]);

  // The roots, in the order of their trees' first vertices in the file.
  std::vector<std::uint32_t> roots;
  if (by_parent) {
    for (std::size_t i = 0; i < n; ++i) {
      if (file.parent[i] < 0) roots.push_back(static_cast<std::uint32_t>(i));
    }
  } else {
    std::vector<char> seen(n, 0);
    std::vector<std::uint32_t> stack;
    for (std::size_t first = 0; first < n; ++first) {
      if (seen[first]) continue;
      auto root = static_cast<std::uint32_t>(first);
      seen[first] = 1;
      stack.push_back(root);
      while (!stack.empty()) {
        const std::uint32_t v = stack.back();
        stack.pop_back();
        const double y = file.positions[v].y, lowest = file.positions[root].y;
        if (root_choice == SkeletonRoot::kLowestVertex && (y < lowest || (y == lowest && v < root))) root = v;
        for (std::uint32_t e = start[v]; e < start[v + 1]; ++e) {
          if (!seen[next[e]]) seen[next[e]] = 1, stack.push_back(next[e]);
        }
      }
      roots.push_back(root);
    }
  }
  if (roots.size() == n) {
    throw RuntimeError(name + ": the file has " + std::to_string(n) + (n == 1 ? " vertex" : " vertices") +
                       " and no segments between them: a skeleton needs at least one");
  }

  skeleton::Skeleton s;
  s.positions.reserve(n), s.parent.reserve(n), s.depth.reserve(n), s.trunk.reserve(n), s.tree.reserve(n);
  s.born.reserve(n), s.radius.reserve(n);
  std::vector<std::int32_t> remap(n, -1);  // file vertex -> node
  std::vector<std::uint32_t> order;        // node -> file vertex
  order.reserve(n);
  auto add = [&](std::uint32_t v, std::int32_t parent) {
    const auto up = static_cast<std::size_t>(parent);
    const std::int32_t tree = parent < 0 ? static_cast<std::int32_t>(order.size()) : s.tree[up];
    const std::int32_t depth = parent < 0 ? 0 : s.depth[up] + 1;
    remap[v] = s.add_node(file.positions[v], parent, false, tree, depth);  // born: the depth
    s.radius.back() = file.radius[v];
    s.iterations = std::max(s.iterations, depth);
    order.push_back(v);
  };
  for (std::uint32_t root : roots) add(root, -1);
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::uint32_t v = order[k];
    // In a forest the one neighbour already placed is the parent.
    for (std::uint32_t e = start[v]; e < start[v + 1]; ++e) {
      if (remap[next[e]] < 0) add(next[e], remap[v]);
    }
  }
  if (order.size() < n) {
    const auto lost = std::find(remap.begin(), remap.end(), -1) - remap.begin();
    throw RuntimeError(name + ": the parents of vertex " + std::to_string(lost) +
                       " lead round a loop and never to a root (parent -1)");
  }
  s.trees = static_cast<std::int32_t>(roots.size());
  s.leaves = std::move(file.leaves);
  for (skeleton::LeafSpot& leaf : s.leaves) leaf.node = remap[static_cast<std::size_t>(leaf.node)];
  try {
    s.validate();
  } catch (const RuntimeError& e) {
    throw RuntimeError(name + ": " + e.what());
  }
  return s;
}

// Whether a value is a whole number naming one of `count` items.
bool is_index(double value, std::uint64_t count) {
  return value >= 0 && value < static_cast<double>(count) && value == std::floor(value);
}

bool is_int32(double value) {
  return value >= std::numeric_limits<std::int32_t>::min() && value <= std::numeric_limits<std::int32_t>::max() &&
         value == std::floor(value);
}

// The radius is the first of these vertex properties a file has, times its factor.
struct RadiusName {
  const char* name;
  double factor;
};
constexpr RadiusName kRadiusNames[] = {{"radius", 1.0}, {"pscale", 1.0}, {"width", 0.5}};

FileForest read_ply_forest(std::string_view bytes, const std::string& name) {
  const PlyFile ply(bytes, name);
  const std::vector<PlyElement>& elements = ply.elements();
  std::vector<std::vector<int>> keep(elements.size());
  // Keeps scalar property `property` of element `e` where both exist; returns its column or -1.
  auto keep_scalar = [&](int e, const char* property) -> int {
    if (e < 0) return -1;
    const PlyElement& element = elements[static_cast<std::size_t>(e)];
    const int p = element.find(property);
    if (p < 0) return -1;
    if (element.properties[static_cast<std::size_t>(p)].is_list) {
      throw RuntimeError(name + ": the " + element.name + " property '" + property +
                         "' is a list, expected one number per " + element.name);
    }
    keep[static_cast<std::size_t>(e)].push_back(p);
    return static_cast<int>(keep[static_cast<std::size_t>(e)].size()) - 1;
  };
  auto require = [&](int e, const char* property) {
    const int column = keep_scalar(e, property);
    if (column < 0) {
      throw RuntimeError(name + ": the " + elements[static_cast<std::size_t>(e)].name + " element has no '" + property +
                         "' property");
    }
    return column;
  };

  const int v = ply.find("vertex");
  if (v < 0) throw RuntimeError(name + ": the PLY file has no vertex element");
  const std::uint64_t n = elements[static_cast<std::size_t>(v)].count;
  if (n == 0) throw RuntimeError(name + ": the file has no vertices");
  if (n > kMaxSkeletonFileNodes) throw RuntimeError(too_many_vertices(name, n));
  const int x = require(v, "x"), y = require(v, "y"), z = require(v, "z");
  int radius = -1;
  double radius_factor = 1.0;
  for (const RadiusName& candidate : kRadiusNames) {
    radius = keep_scalar(v, candidate.name);
    radius_factor = candidate.factor;
    if (radius >= 0) break;
  }
  const int parent = keep_scalar(v, "parent");
  const int e = ply.find("edge");
  const int vertex1 = e < 0 ? -1 : require(e, "vertex1"), vertex2 = e < 0 ? -1 : require(e, "vertex2");
  if (parent < 0 && e < 0) {
    throw RuntimeError(name + ": the PLY file does not say how its vertices connect: it has neither a 'parent' vertex "
                              "property nor an edge element" +
                       (ply.find("face") >= 0 ? " (it has faces: is it a mesh?)" : ""));
  }
  const int l = ply.find("leaf");
  const int leaf_node = l < 0 ? -1 : require(l, "node");
  int leaf_columns[9];  // x y z qx qy qz qw scale type, -1 where the file has none
  const char* leaf_names[9] = {"x", "y", "z", "qx", "qy", "qz", "qw", "scale", "type"};
  for (int k = 0; k < 9; ++k) leaf_columns[k] = keep_scalar(l, leaf_names[k]);
  const auto columns = ply.read(keep);

  FileForest file;
  const std::vector<PlyColumn>& vertex = columns[static_cast<std::size_t>(v)];
  auto at = [](const std::vector<PlyColumn>& element, int column, std::uint64_t item) {
    return element[static_cast<std::size_t>(column)].values[item];
  };
  file.positions.reserve(n);
  file.radius.reserve(n);
  for (std::uint64_t i = 0; i < n; ++i) {
    const double px = at(vertex, x, i), py = at(vertex, y, i), pz = at(vertex, z, i);
    if (!fits_float(px) || !fits_float(py) || !fits_float(pz)) {
      throw RuntimeError(name + ": vertex " + std::to_string(i) + " has a non-finite or out-of-range coordinate");
    }
    file.positions.emplace_back(px, py, pz);
    const double r = radius < 0 ? 0.0 : at(vertex, radius, i) * radius_factor;
    if (!fits_float(r)) throw RuntimeError(name + ": vertex " + std::to_string(i) + " has a non-finite or out-of-range radius");
    if (r < 0) throw RuntimeError(name + ": vertex " + std::to_string(i) + " has a negative radius (" + format_number(r) + ")");
    file.radius.push_back(static_cast<float>(r));
  }

  const std::uint64_t edge_count = e < 0 ? 0 : elements[static_cast<std::size_t>(e)].count;
  auto edge_end = [&](std::uint64_t k, int column) {
    const double index = at(columns[static_cast<std::size_t>(e)], column, k);
    if (!is_index(index, n)) {
      throw RuntimeError(name + ": edge " + std::to_string(k) + " refers to vertex " + format_number(index) +
                         ", but the file has " + std::to_string(n) + " vertices");
    }
    return static_cast<std::uint32_t>(index);
  };
  if (parent >= 0) {
    // scatree's own form: the parents make the forest, and the edges (parent, child), where the
    // file has them, must say the same.
    file.parent.reserve(n);
    for (std::uint64_t i = 0; i < n; ++i) {
      const double p = at(vertex, parent, i);
      if (p == -1) {
        file.parent.push_back(-1);
        continue;
      }
      if (!is_index(p, n)) {
        throw RuntimeError(name + ": vertex " + std::to_string(i) + " has the parent " + format_number(p) +
                           ", expected -1 (a root) or the index of another of the " + std::to_string(n) + " vertices");
      }
      if (p == static_cast<double>(i)) throw RuntimeError(name + ": vertex " + std::to_string(i) + " is its own parent");
      file.parent.push_back(static_cast<std::int32_t>(p));
    }
    if (e >= 0) {
      std::vector<char> has_edge(n, 0);
      for (std::uint64_t k = 0; k < edge_count; ++k) {
        const std::uint32_t a = edge_end(k, vertex1), b = edge_end(k, vertex2);
        const std::int32_t p = file.parent[b];
        if (has_edge[b]) {
          throw RuntimeError(name + ": edge " + std::to_string(k) + " is a second edge to vertex " + std::to_string(b) +
                             ", which has one parent");
        }
        if (p != static_cast<std::int32_t>(a)) {
          throw RuntimeError(name + ": vertex " + std::to_string(b) + " has two parents: " +
                             (p < 0 ? std::string("its parent property makes it a root") : "vertex " + std::to_string(p) +
                                                                                                   " by its parent property") +
                             ", and vertex " + std::to_string(a) + " by edge " + std::to_string(k));
        }
        has_edge[b] = 1;
      }
      for (std::uint64_t i = 0; i < n; ++i) {
        if (file.parent[i] >= 0 && !has_edge[i]) {
          throw RuntimeError(name + ": vertex " + std::to_string(i) + " has the parent " + std::to_string(file.parent[i]) +
                             ", but no edge joins them");
        }
      }
    }
  } else {
    // Edges only (Houdini, Blender, scans): an undirected forest.
    Components components(n);
    file.segments.reserve(std::min<std::uint64_t>(edge_count, n));
    for (std::uint64_t k = 0; k < edge_count; ++k) {
      const std::uint32_t a = edge_end(k, vertex1), b = edge_end(k, vertex2);
      if (a == b || !components.join(a, b)) throw RuntimeError(name + ": edge " + std::to_string(k) + " " + loop_text(a, b));
      file.segments.push_back({a, b});
    }
  }

  if (l >= 0) {
    const std::vector<PlyColumn>& leaf = columns[static_cast<std::size_t>(l)];
    const std::uint64_t count = elements[static_cast<std::size_t>(l)].count;
    file.leaves.reserve(count);
    for (std::uint64_t k = 0; k < count; ++k) {
      const std::string which = name + ": leaf " + std::to_string(k);
      const double node = at(leaf, leaf_node, k);
      if (!is_index(node, n)) {
        throw RuntimeError(which + " grows from node " + format_number(node) + ", but the file has " + std::to_string(n) +
                           " vertices");
      }
      // Where the file lacks one: at its node, unturned, of scale 1 and type 0.
      const Vec3d& base = file.positions[static_cast<std::size_t>(node)];
      double values[9] = {base.x, base.y, base.z, 0, 0, 0, 1, 1, 0};
      for (int c = 0; c < 9; ++c) {
        if (leaf_columns[c] >= 0) values[c] = at(leaf, leaf_columns[c], k);
        if (!fits_float(values[c])) throw RuntimeError(which + " has a non-finite or out-of-range " + leaf_names[c]);
      }
      const double length = std::sqrt(values[3] * values[3] + values[4] * values[4] + values[5] * values[5] + values[6] * values[6]);
      if (!(length > 1e-6)) throw RuntimeError(which + " has a zero orientation (qx qy qz qw), expected a unit quaternion");
      if (values[7] < 0) throw RuntimeError(which + " has a negative scale (" + format_number(values[7]) + ")");
      if (!is_int32(values[8])) throw RuntimeError(which + " has the type " + format_number(values[8]) + ", expected an integer");
      skeleton::LeafSpot spot;
      spot.node = static_cast<std::int32_t>(node);
      spot.position = Vec3f(static_cast<float>(values[0]), static_cast<float>(values[1]), static_cast<float>(values[2]));
      for (int q = 0; q < 4; ++q) spot.orientation[static_cast<std::size_t>(q)] = static_cast<float>(values[3 + q] / length);
      spot.scale = static_cast<float>(values[7]);
      spot.type = static_cast<std::int32_t>(values[8]);
      file.leaves.push_back(spot);
    }
  }
  return file;
}

// OBJ polylines: `v x y z`, `v x y z radius` or `v x y z r g b` (the colour ignored), and
// `l a b c ...` (1-based, or negative: counted back from the last vertex before the line; a
// `v/vt` pair counts by its vertex). Other OBJ lines (vn, vt, o, g, usemtl...) are ignored;
// faces and free-form curves are refused.
FileForest read_obj_forest(std::string_view bytes, const std::string& name) {
  check_text(bytes, name);
  std::string_view line, word;
  // Polylines may name vertices that come later in the file, so count them first.
  std::uint64_t total = 0;
  for (TextLines lines(bytes); lines.next(line);) {
    std::string_view words = strip_comment(line);
    total += next_word(words, word) && word == "v";
  }
  if (total == 0) throw RuntimeError(name + ": the file has no vertices ('v' lines)");
  if (total > kMaxSkeletonFileNodes) throw RuntimeError(too_many_vertices(name, total));

  FileForest file;
  Components components(total);
  TextLines lines(bytes);
  auto fail = [&](const std::string& what) {
    throw RuntimeError(name + ":" + std::to_string(lines.number()) + ": " + what);
  };
  while (lines.next(line)) {
    std::string_view words = strip_comment(line), keyword;
    if (!next_word(words, keyword)) continue;
    if (keyword == "v") {
      double values[7];
      int count = 0;
      while (next_word(words, word)) {
        if (count == 7) fail("expected 'v x y z', 'v x y z radius' or 'v x y z r g b', got more than 6 numbers");
        if (!parse_number(word, values[count])) fail("expected a number, got " + quote_word(word));
        ++count;
      }
      if (count != 3 && count != 4 && count != 6) {
        fail("expected 'v x y z', 'v x y z radius' or 'v x y z r g b', got " + std::to_string(count) +
             (count == 1 ? " number" : " numbers"));
      }
      if (!fits_float(values[0]) || !fits_float(values[1]) || !fits_float(values[2])) {
        fail("a non-finite or out-of-range coordinate");
      }
      const double radius = count == 4 ? values[3] : 0.0;
      if (!fits_float(radius)) fail("a non-finite or out-of-range radius");
      if (radius < 0) fail("a negative radius (" + format_number(radius) + ")");
      file.positions.emplace_back(values[0], values[1], values[2]);
      file.radius.push_back(static_cast<float>(radius));
    } else if (keyword == "l") {
      const std::uint64_t defined = file.positions.size();
      std::uint64_t corners = 0;
      std::uint32_t previous = 0;
      while (next_word(words, word)) {
        std::int64_t value = 0;
        if (!parse_integer(word.substr(0, word.find('/')), value)) fail("expected a vertex index, got " + quote_word(word));
        if (value == 0) fail("vertex index 0: OBJ counts vertices from 1");
        std::uint64_t index = 0;
        if (value > 0) {
          if (static_cast<std::uint64_t>(value) > total) {
            fail("the polyline refers to vertex " + std::to_string(value) + ", but the file has " + std::to_string(total) +
                 " vertices");
          }
          index = static_cast<std::uint64_t>(value) - 1;
        } else {
          // -value, with no overflow at the lowest int64.
          const std::uint64_t back = static_cast<std::uint64_t>(-(value + 1)) + 1;
          if (back > defined) {
            fail("the polyline refers to vertex " + std::to_string(value) + ", but only " + std::to_string(defined) +
                 " vertices come before it");
          }
          index = defined - back;
        }
        const auto current = static_cast<std::uint32_t>(index);
        if (corners > 0) {
          if (current == previous || !components.join(previous, current)) {
            fail("the polyline " + loop_text(std::uint64_t(previous) + 1, index + 1));
          }
          file.segments.push_back({previous, current});
        }
        previous = current;
        ++corners;
      }
      if (corners < 2) fail("a polyline ('l') needs at least two vertices, got " + std::to_string(corners));
    } else if (keyword == "f") {
      fail("a face ('f'): a skeleton holds polylines ('l' lines), not faces");
    } else if (keyword == "curv" || keyword == "curv2" || keyword == "surf") {
      fail("a free-form curve or surface (" + quote_word(keyword) + ") is not read: convert it to polylines");
    }
  }
  return file;
}

}  // namespace

void write_skeleton_file(const skeleton::Skeleton& skeleton, const fs::path& path) {
  const std::string extension = path.extension().string();
  if (extension != ".ply" && extension != ".obj") {
    throw RuntimeError(path.string() + ": skeletons are written as .ply or .obj");
  }
  AtomicFile file(path);
  {
    std::ofstream out(file.temporary_path(), std::ios::binary);
    if (extension == ".ply") write_ply(skeleton, out);
    else write_obj(skeleton, out);
    out.close();
    if (!out) throw RuntimeError("cannot write " + path.string());
  }
  file.commit();
}

std::optional<SkeletonFormat> skeleton_format_for(const fs::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (extension == ".ply") return SkeletonFormat::kPly;
  if (extension == ".obj") return SkeletonFormat::kObj;
  return std::nullopt;
}

skeleton::Skeleton read_skeleton_file(const fs::path& path, SkeletonRoot root) {
  const auto format = skeleton_format_for(path);
  if (!format) {
    throw RuntimeError(path.string() + ": unknown skeleton format '" + path.extension().string() +
                       "', expected .ply or .obj");
  }
  return read_skeleton_bytes(read_input_file(path), *format, path.string(), root);
}

skeleton::Skeleton read_skeleton_bytes(std::string_view bytes, SkeletonFormat format, const std::string& name,
                                       SkeletonRoot root) {
  if (bytes.empty()) throw RuntimeError(name + ": the file is empty");
  FileForest file = format == SkeletonFormat::kPly ? read_ply_forest(bytes, name) : read_obj_forest(bytes, name);
  return in_skeleton_order(std::move(file), root, name);
}

}  // namespace scatree::io
