// Decimation with meshoptimizer, in chunks, checked so that a manifold surface stays manifold.
//
// meshoptimizer collapses edges without CGAL's link condition: on thin twigs it can fold a tube
// flat (two faces back to back, an edge in four faces), cut a handle, or let a small piece vanish.
// A collapse that went wrong is only found afterwards, and redoing it means redoing the run. So
// the mesh is cut into chunks, each decimated on its own with its border locked (every vertex of
// a result is a vertex of the input, so neighbouring chunks still meet exactly): a chunk that went
// wrong is redone alone, with the faces around the bad spot kept, and the chunks run in parallel.
// Chunks are a few thousand faces at mild budgets and grow as the budget shrinks, so that their
// locked borders stay a small share of what they keep (chunk_faces_for). The commonest tear, a
// fin folded flat by a collapse next to a vertex of three faces, is unfolded where it is
// (unfold_fins) rather than redone.
#include "meshing/decimate.h"

#include <meshoptimizer.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cfloat>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <numeric>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/log.h"

namespace scatree::meshing {
namespace {

using Indices = std::vector<std::uint32_t>;  // three a face

// Faces a chunk starts with; halves of a chunk that fails its checks go down to kSmallestChunk.
constexpr std::size_t kChunkFaces = 4096;
constexpr std::size_t kSmallestChunk = 64;

void sort_unique(Indices& values) {
  std::sort(values.begin(), values.end());
  values.erase(std::unique(values.begin(), values.end()), values.end());
}

void append_face(Indices& to, const Indices& from, std::size_t f) {
  to.insert(to.end(), from.begin() + f * 3, from.begin() + f * 3 + 3);
}

// Vertices welded by exact position (-0 and +0 as one, as check_mesh compares them). Vertices no
// face uses may stay: compact() drops them.
struct Welded {
  std::vector<float> xyz;  // three a vertex
  Indices indices;
  std::size_t vertices() const { return xyz.size() / 3; }
  std::size_t faces() const { return indices.size() / 3; }
};

Welded weld(const io::Mesh& mesh, std::vector<unsigned int>* remap_out = nullptr) {
  const std::size_t n = mesh.positions.size();
  // Positions as bits, -0 as +0: equal positions are equal bits. Each hashed once, not once a
  // corner, and on every core; the vertex number goes in the low half of the key.
  std::vector<std::array<std::uint32_t, 3>> bits(n);
  std::vector<std::uint64_t> keys(n), sorted(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t v = range.begin(); v != range.end(); ++v) {
      for (int k = 0; k < 3; ++k) {
        const float x = mesh.positions[v][k] + 0.0f;
        std::memcpy(&bits[v][k], &x, sizeof x);
      }
      std::uint64_t h = (static_cast<std::uint64_t>(bits[v][0]) << 32 | bits[v][1]) * 0x9E3779B97F4A7C15ull;
      h = (h ^ (bits[v][2] + (h >> 29))) * 0xBF58476D1CE4E5B9ull;
      keys[v] = (h >> 32) << 32 | v;
    }
  });
  // Into buckets by the hash's top byte, in vertex order; then a small hash table for each
  // bucket, in cache, on every core. One table for all would be as many cache misses as
  // vertices, several times slower.
  constexpr std::size_t kBuckets = 256;
  std::vector<std::size_t> start(kBuckets + 1, 0);
  for (std::uint64_t key : keys) start[(key >> 56) + 1]++;
  for (std::size_t b = 1; b <= kBuckets; ++b) start[b] += start[b - 1];
  std::vector<std::size_t> fill(start.begin(), start.end() - 1);
  for (std::uint64_t key : keys) sorted[fill[key >> 56]++] = key;
  // Each vertex's first vertex at its position. The welded vertices are then numbered by first
  // appearance, as meshopt_generateVertexRemap numbers them.
  std::vector<std::uint32_t> first(n);
  std::iota(first.begin(), first.end(), 0u);
  tbb::parallel_for(std::size_t{0}, kBuckets, [&](std::size_t bucket) {
    const std::size_t begin = start[bucket], end = start[bucket + 1];
    std::size_t slots = 16;
    while (slots < 2 * (end - begin)) slots <<= 1;
    std::vector<std::uint32_t> table(slots, UINT32_MAX);  // offsets in the bucket of first vertices
    for (std::size_t i = begin; i < end; ++i) {
      const auto hash = static_cast<std::uint32_t>(sorted[i] >> 32), v = static_cast<std::uint32_t>(sorted[i]);
      std::size_t slot = hash & (slots - 1);
      for (; table[slot] != UINT32_MAX; slot = (slot + 1) & (slots - 1)) {
        const std::uint64_t other = sorted[begin + table[slot]];
        if (other >> 32 == hash && bits[static_cast<std::uint32_t>(other)] == bits[v]) {
          first[v] = static_cast<std::uint32_t>(other);
          break;
        }
      }
      if (first[v] == v) table[slot] = static_cast<std::uint32_t>(i - begin);
    }
  });
  std::vector<unsigned int> remap(n);
  Welded w;
  w.xyz.reserve(n * 3);
  for (std::size_t v = 0; v < n; ++v) {
    if (first[v] != v) {
      remap[v] = remap[first[v]];
      continue;
    }
    remap[v] = static_cast<unsigned int>(w.vertices());
    for (int k = 0; k < 3; ++k) w.xyz.push_back(mesh.positions[v][k] + 0.0f);
  }
  w.indices.resize(mesh.triangles.size() * 3);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh.triangles.size(), 4096), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t f = range.begin(); f != range.end(); ++f) {
      for (int k = 0; k < 3; ++k) w.indices[f * 3 + k] = remap[mesh.triangles[f][k]];
    }
  });
  if (remap_out) *remap_out = std::move(remap);
  return w;
}

// The faces around each vertex, each with the edge across from the vertex, in winding order.
struct Rings {
  std::vector<std::uint32_t> offset;  // vertex v's corners are [offset[v], offset[v + 1])
  std::vector<std::uint32_t> face;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> far_edge;
};

Rings rings(const Indices& indices, std::size_t vertices) {
  Rings r;
  r.offset.assign(vertices + 1, 0);
  for (std::uint32_t v : indices) r.offset[v + 1]++;
  for (std::size_t v = 0; v < vertices; ++v) r.offset[v + 1] += r.offset[v];
  r.face.resize(indices.size());
  r.far_edge.resize(indices.size());
  std::vector<std::uint32_t> fill(r.offset.begin(), r.offset.end() - 1);
  for (std::size_t c = 0; c < indices.size(); ++c) {
    const std::size_t f = c / 3, k = c % 3;
    const std::uint32_t at = fill[indices[c]]++;
    r.face[at] = static_cast<std::uint32_t>(f);
    r.far_edge[at] = {indices[f * 3 + (k + 1) % 3], indices[f * 3 + (k + 2) % 3]};
  }
  return r;
}

// kClosed: the far edges chain into one cycle of three or more (an inner vertex of a 2-manifold);
// kOpen: into one chain (a vertex on a border); kComplex: anything else; kUnused: no faces.
enum class Fan : std::uint8_t { kClosed, kOpen, kComplex, kUnused };

struct FanShape {
  Fan fan = Fan::kUnused;
  std::uint32_t first = 0, last = 0;  // kOpen: the chain runs from edge v -> first round to last -> v
  std::uint32_t degree = 0;           // edges at the vertex

  bool operator==(const FanShape& o) const { return fan == o.fan && (fan != Fan::kOpen || (first == o.first && last == o.last)); }
  bool operator!=(const FanShape& o) const { return !(*this == o); }
};

// Reuses its buffers from vertex to vertex. Most fans have five to seven faces: those up to
// kSmall are chained by search in arrays on the stack, as this runs for every vertex of a chunk
// after every try; larger ones by binary search in the sorted edges.
class FanClassifier {
 public:
  FanShape operator()(const Rings& r, std::uint32_t v) {
    const std::size_t n = r.offset[v + 1] - r.offset[v];
    if (n == 0) return {};
    const std::pair<std::uint32_t, std::uint32_t>* edges = r.far_edge.data() + r.offset[v];
    return n <= kSmall ? small(edges, n, v) : large(edges, n, v);
  }

 private:
  static constexpr std::size_t kSmall = 16;

  FanShape small(const std::pair<std::uint32_t, std::uint32_t>* edges, std::size_t n, std::uint32_t v) {
    std::uint32_t from[kSmall], to[kSmall];
    for (std::size_t i = 0; i < n; ++i) {
      from[i] = edges[i].first, to[i] = edges[i].second;
      if (from[i] == v || to[i] == v || from[i] == to[i]) return complex(edges, n);
    }
    // Two far edges that start at the same corner are no fan.
    for (std::size_t i = 1; i < n; ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        if (from[j] == from[i]) return complex(edges, n);
      }
    }
    // The far edge that starts where edge i ends: unique, as no two start at the same corner.
    constexpr std::uint8_t kNo = UINT8_MAX;
    auto successor = [&](std::size_t i) {
      for (std::size_t j = 0; j < n; ++j) {
        if (from[j] == to[i]) return static_cast<std::uint8_t>(j);
      }
      return kNo;
    };
    // Most vertices are inside a surface: a walk from edge 0 that is back at edge 0 after n steps,
    // and no sooner, went once round a cycle through every edge.
    if (n >= 3) {
      std::size_t steps = 0;
      std::uint8_t i = 0;
      do {
        i = successor(i);
        ++steps;
      } while (i != kNo && i != 0 && steps < n);
      if (i == 0 && steps == n) return {Fan::kClosed, 0, 0, static_cast<std::uint32_t>(n)};
    }
    // Otherwise: every successor, none with two predecessors.
    std::uint8_t next[kSmall], predecessors[kSmall] = {};
    for (std::size_t i = 0; i < n; ++i) next[i] = successor(i);
    return follow(next, predecessors, kNo, edges, edges, n);
  }

  FanShape large(const std::pair<std::uint32_t, std::uint32_t>* edges, std::size_t n, std::uint32_t v) {
    edges_.assign(edges, edges + n);
    for (const auto& [a, b] : edges_) {
      if (a == v || b == v || a == b) return complex(edges, n);
    }
    std::sort(edges_.begin(), edges_.end());
    for (std::size_t i = 0; i + 1 < n; ++i) {
      if (edges_[i + 1].first == edges_[i].first) return complex(edges, n);
    }
    // The far edge that starts where edge i ends, if any.
    auto successor = [&](std::size_t i) {
      const std::uint32_t at = edges_[i].second;
      const auto it = std::lower_bound(edges_.begin(), edges_.end(), std::make_pair(at, std::uint32_t{0}));
      return it != edges_.end() && it->first == at ? static_cast<std::size_t>(it - edges_.begin()) : kNone;
    };
    next_.assign(n, kNone);
    predecessors_.assign(n, 0);
    for (std::size_t i = 0; i < n; ++i) next_[i] = successor(i);
    return follow(next_.data(), predecessors_.data(), kNone, edges_.data(), edges, n);
  }

  // From each far edge's successor (`none` where no edge follows it; `predecessors` zeroed): one
  // chain or one cycle through all n edges, or a complex fan. The successors index `indexed`,
  // which is `edges` in some order.
  template <typename Index, typename Count>
  FanShape follow(const Index* next, Count* predecessors, Index none, const std::pair<std::uint32_t, std::uint32_t>* indexed,
                  const std::pair<std::uint32_t, std::uint32_t>* edges, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      if (next[i] != none && ++predecessors[next[i]] > 1) return complex(edges, n);
    }
    // A chain starts where no far edge ends; a cycle has no start.
    std::size_t starts = 0, start = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (predecessors[i] == 0) starts++, start = i;
    }
    if (starts > 1) return complex(edges, n);
    std::size_t steps = 1, end = start;
    for (std::size_t i = next[start]; i != static_cast<std::size_t>(none) && i != start; i = next[i]) ++steps, end = i;
    return shape(edges, n, starts, steps, indexed[start].first, indexed[end].second);
  }

  // Given one start or none, and the steps from it: one chain or one cycle through all n edges.
  FanShape shape(const std::pair<std::uint32_t, std::uint32_t>* edges, std::size_t n, std::size_t starts, std::size_t steps,
                 std::uint32_t first, std::uint32_t last) {
    if (steps != n) return complex(edges, n);
    const auto degree = static_cast<std::uint32_t>(n);
    if (starts == 1) return {Fan::kOpen, first, last, degree + 1};
    return n >= 3 ? FanShape{Fan::kClosed, 0, 0, degree} : complex(edges, n);  // two faces back to back are no surface
  }

  // The distinct far-edge corners, the vertex's neighbours, are its degree.
  FanShape complex(const std::pair<std::uint32_t, std::uint32_t>* edges, std::size_t n) {
    ids_.clear();
    for (std::size_t i = 0; i < n; ++i) ids_.push_back(edges[i].first), ids_.push_back(edges[i].second);
    sort_unique(ids_);
    return {Fan::kComplex, 0, 0, static_cast<std::uint32_t>(ids_.size())};
  }

  static constexpr std::size_t kNone = SIZE_MAX;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges_;
  std::vector<std::size_t> next_;
  std::vector<std::uint32_t> predecessors_;
  Indices ids_;
};

// Connected pieces by shared vertex: a piece number per vertex.
Indices pieces(const Indices& indices, std::size_t vertices) {
  Indices parent(vertices);
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (std::size_t c = 0; c < indices.size(); c += 3) {
    for (int k = 1; k < 3; ++k) {
      const std::uint32_t a = find(indices[c]), b = find(indices[c + k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  for (std::uint32_t v = 0; v < vertices; ++v) parent[v] = find(v);
  return parent;
}

// The number of pieces and V - E + F, given every vertex's fan and piece: with a chunk's border
// fixed, the two say its topology.
std::pair<std::size_t, long> topology(const Indices& indices, const std::vector<FanShape>& fans, const Indices& piece) {
  std::size_t count = 0;
  long used = 0, ends = 0;
  for (std::uint32_t v = 0; v < fans.size(); ++v) {
    if (fans[v].fan == Fan::kUnused) continue;
    used++;
    count += piece[v] == v;
    ends += fans[v].degree;
  }
  return {count, used - ends / 2 + static_cast<long>(indices.size() / 3)};
}

// A piece of the full mesh, decimated on its own with its border locked.
struct Chunk {
  Indices faces;          // face numbers in the full mesh
  double ratio = 1;       // faces to keep per face, of those not kept as they are
  Indices keep_around;    // full-mesh vertices whose faces it keeps as they are
  Indices result;         // the decimated faces, in the full mesh's vertex numbers
  std::vector<std::uint64_t> shared_edges;  // edges of the result between shared vertices, once a use
  std::size_t kept = 0;   // faces of the result kept as they are
  // Before a top-up: the checked result, to go back to if the lower ratio tears (and the chunk
  // is then topped up no more), rather than halve a chunk that was good.
  struct Saved {
    Indices result;
    std::size_t kept = 0;
    double ratio = 1;
  };
  std::vector<Saved> before_top_up;  // empty, or the one result
  bool topped_out = false;
  bool checked = false;   // the result passed decimate_chunk's checks
  bool counted = false;   // in the progress
};

// Tries of a chunk, each keeping more faces around the spots the last one got wrong.
constexpr int kChunkTries = 8;

// The vertices of every piece of `after` but the largest of those that one piece of `before` split
// into (by vertex count, ties to the lower number): where a collapse pinched a piece off. Pieces
// are numbered by their lowest vertex, as pieces() does; unused vertices are left out.
Indices split_off(const Indices& before, const Indices& after, const std::vector<FanShape>& fans) {
  const std::size_t n = fans.size();
  Indices size(n, 0), largest(n, UINT32_MAX);
  for (std::uint32_t v = 0; v < n; ++v) size[after[v]] += fans[v].fan != Fan::kUnused;
  for (std::uint32_t v = 0; v < n; ++v) {
    if (fans[v].fan == Fan::kUnused) continue;
    std::uint32_t& best = largest[before[v]];
    const std::uint32_t p = after[v];
    if (best == UINT32_MAX || size[p] > size[best] || (size[p] == size[best] && p < best)) best = p;
  }
  Indices off;
  for (std::uint32_t v = 0; v < n; ++v) {
    if (fans[v].fan != Fan::kUnused && after[v] != largest[before[v]]) off.push_back(v);
  }
  return off;
}

// meshoptimizer does not check the link condition: an edge collapsed next to a vertex of three
// faces folds two of them back to back, a fin x a b on an edge a b then in four faces. Flipping
// a b in each of the fin's faces with the face beyond it, (b a p) and (a b q), leaves x inside
// a fan of four, a p b q, where the tip was, and every edge in two faces: a retry would cost
// the whole chunk. (Collapsing x as well would also mend it, but cuts the tips off twigs.) Only
// faces of `simplified` change, not the `kept` ones, and only round vertices inside a surface
// before (a closed fan); what is left is found by the checks. `corners` is scratch, one a vertex.
void unfold_fins(Indices& simplified, const Indices& kept, const std::vector<FanShape>& before, Indices& corners) {
  std::fill(corners.begin(), corners.end(), 0);
  for (std::uint32_t v : kept) corners[v] += 3;  // never a fin: its faces stay
  for (std::uint32_t v : simplified) corners[v]++;
  // (vertex, face) for each vertex in two faces: the fins' two faces side by side.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> two;
  for (std::size_t c = 0; c < simplified.size(); ++c) {
    const std::uint32_t v = simplified[c];
    if (corners[v] == 2 && before[v].fan == Fan::kClosed) two.emplace_back(v, static_cast<std::uint32_t>(c / 3));
  }
  if (two.empty()) return;
  std::sort(two.begin(), two.end());
  // Each face as its corners from x on.
  auto from = [&](std::uint32_t face, std::uint32_t x) {
    const std::uint32_t* t = &simplified[face * 3];
    const int k = t[0] == x ? 0 : t[1] == x ? 1 : 2;
    return std::array<std::uint32_t, 3>{x, t[(k + 1) % 3], t[(k + 2) % 3]};
  };
  std::vector<std::uint32_t> touched;  // corners of unfolded fins: their faces have changed
  auto untouched = [&](std::initializer_list<std::uint32_t> vertices) {
    for (std::uint32_t v : vertices) {
      if (std::find(touched.begin(), touched.end(), v) != touched.end()) return false;
    }
    return true;
  };
  for (std::size_t i = 0; i + 1 < two.size(); i += 2) {
    const std::uint32_t x = two[i].first, f = two[i].second, g = two[i + 1].second;
    const std::array<std::uint32_t, 3> one = from(f, x), other = from(g, x);
    const std::uint32_t a = one[1], b = one[2];
    if (other[1] != b || other[2] != a) continue;
    if (!untouched({x, a, b})) continue;
    // The faces beyond: one with a after b, one with b after a, none kept as they are.
    std::size_t across_ab = 0, across_ba = 0, p_face = 0, q_face = 0;
    std::uint32_t p = 0, q = 0;
    const Indices* lists[] = {&kept, &simplified};
    for (const Indices* faces : lists) {
      for (std::size_t h = 0; h < faces->size() / 3; ++h) {
        if (faces == &simplified && (h == f || h == g)) continue;
        const std::uint32_t* t = &(*faces)[h * 3];
        for (int k = 0; k < 3; ++k) {
          if (t[k] == b && t[(k + 1) % 3] == a) ++across_ba, p = t[(k + 2) % 3], p_face = faces == &kept ? SIZE_MAX : h;
          if (t[k] == a && t[(k + 1) % 3] == b) ++across_ab, q = t[(k + 2) % 3], q_face = faces == &kept ? SIZE_MAX : h;
        }
      }
    }
    if (across_ba != 1 || across_ab != 1 || p_face == SIZE_MAX || q_face == SIZE_MAX || p == q || p == x || q == x) continue;
    if (!untouched({p, q})) continue;
    const std::array<std::array<std::uint32_t, 3>, 4> faces = {{{x, a, p}, {x, p, b}, {x, b, q}, {x, q, a}}};
    const std::array<std::size_t, 4> at = {f, p_face, g, q_face};
    for (int k = 0; k < 4; ++k) std::copy(faces[k].begin(), faces[k].end(), simplified.begin() + static_cast<std::ptrdiff_t>(at[k] * 3));
    touched.insert(touched.end(), {x, a, b, p, q});
  }
}

// Decimates one chunk: meshoptimizer on its faces, its border (and the mesh's own boundary)
// locked. Then checks it: every vertex's fan of the same kind as before (one cycle, or one chain
// between the same two border edges), the same pieces and the same Euler characteristic. Pieces
// that vanish come back as they were; faces around the chunk's complex vertices, around the
// vertices one try got wrong and around a piece that one pinched off are kept as they are on the
// next. `local_of` is scratch, one entry per full-mesh vertex, all UINT32_MAX, and left so.
void decimate_chunk(const Welded& w, Chunk& chunk, Indices& local_of) {
  Indices vertices, all;
  for (std::uint32_t f : chunk.faces) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = w.indices[f * 3 + k];
      if (local_of[v] == UINT32_MAX) local_of[v] = static_cast<std::uint32_t>(vertices.size()), vertices.push_back(v);
      all.push_back(local_of[v]);
    }
  }
  const std::size_t n = vertices.size();
  std::vector<float> xyz(n * 3);
  for (std::size_t i = 0; i < n; ++i) std::copy_n(w.xyz.begin() + vertices[i] * 3, 3, xyz.begin() + i * 3);
  const Rings ring = rings(all, n);
  std::vector<char> keep(chunk.faces.size(), 0);
  std::vector<std::uint32_t> reach(n, 0);
  std::vector<std::uint32_t> seen(n, UINT32_MAX);
  std::uint32_t stamp = 0;
  // Keeps the faces within one more ring of v than last time.
  auto keep_around = [&](std::uint32_t v) {
    Indices layer{v}, next;
    seen[v] = ++stamp;
    for (std::uint32_t r = 0, out = ++reach[v]; r < out; ++r, layer.swap(next)) {
      next.clear();
      for (std::uint32_t u : layer) {
        for (std::uint32_t c = ring.offset[u]; c < ring.offset[u + 1]; ++c) {
          keep[ring.face[c]] = 1;
          for (const std::uint32_t x : {ring.far_edge[c].first, ring.far_edge[c].second}) {
            if (seen[x] != stamp) seen[x] = stamp, next.push_back(x);
          }
        }
      }
    }
  };
  for (std::uint32_t v : chunk.keep_around) {
    if (local_of[v] != UINT32_MAX) keep_around(local_of[v]);
  }
  for (std::uint32_t v : vertices) local_of[v] = UINT32_MAX;

  FanClassifier classify;
  std::vector<FanShape> before(n);
  for (std::uint32_t v = 0; v < n; ++v) {
    before[v] = classify(ring, v);
    if (before[v].fan == Fan::kComplex) keep_around(v);
  }
  const Indices piece = pieces(all, n);
  const auto shape = topology(all, before, piece);

  Indices out, corners(n);
  std::vector<FanShape> after(n);
  chunk.checked = false;
  for (int attempt = 0; attempt < kChunkTries; ++attempt) {
    Indices free;
    out.clear();
    for (std::size_t f = 0; f < keep.size(); ++f) append_face(keep[f] ? out : free, all, f);
    chunk.kept = out.size() / 3;
    const auto target = static_cast<std::size_t>(static_cast<double>(free.size() / 3) * chunk.ratio);
    Indices simplified(free.size());
    simplified.resize(meshopt_simplify(simplified.data(), free.data(), free.size(), xyz.data(), n, 3 * sizeof(float),
                                       target * 3, FLT_MAX, meshopt_SimplifyLockBorder, nullptr));
    unfold_fins(simplified, out, before, corners);
    out.insert(out.end(), simplified.begin(), simplified.end());
    std::vector<char> present(n, 0);
    for (std::uint32_t v : out) present[piece[v]] = 1;
    for (std::size_t c = 0; c < all.size(); c += 3) {
      if (!present[piece[all[c]]]) append_face(out, all, c / 3);
    }

    const Rings now = rings(out, n);
    Indices wrong;
    for (std::uint32_t v = 0; v < n; ++v) {
      after[v] = classify(now, v);
      if (before[v].fan != Fan::kComplex && after[v].fan != Fan::kUnused && after[v] != before[v]) wrong.push_back(v);
    }
    if (wrong.empty()) {
      const Indices piece_after = pieces(out, n);
      chunk.checked = topology(out, after, piece_after) == shape;
      if (chunk.checked) break;
      // Somewhere no fan shows, a handle was cut or a piece split. A split shows where; a cut
      // handle does not, and the caller halves the chunk.
      wrong = split_off(piece, piece_after, after);
      if (wrong.empty()) break;
    }
    for (std::uint32_t v : wrong) keep_around(v);
  }
  chunk.result.resize(out.size());
  for (std::size_t c = 0; c < out.size(); ++c) chunk.result[c] = vertices[out[c]];
}

// A face with its centroid (the sum of its corners), so that splits read memory in order.
struct Placed {
  float at[3];
  std::uint32_t face;
};

// Reorders [first, last) in place so that its first half (n / 2) is below the median of the
// centroids along the longest side of their bounds (ties by face number, so the split is the
// same on every machine), the second half above.
void cut(Placed* first, Placed* last) {
  float lo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, hi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
  for (const Placed* p = first; p != last; ++p) {
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p->at[a]), hi[a] = std::max(hi[a], p->at[a]);
  }
  int axis = 0;
  for (int a = 1; a < 3; ++a) {
    if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
  }
  std::nth_element(first, first + (last - first) / 2, last, [axis](const Placed& a, const Placed& b) {
    return a.at[axis] < b.at[axis] || (a.at[axis] == b.at[axis] && a.face < b.face);
  });
}

Indices faces_of_range(const Placed* first, const Placed* last) {
  Indices faces;
  faces.reserve(static_cast<std::size_t>(last - first));
  for (const Placed* p = first; p != last; ++p) faces.push_back(p->face);
  return faces;
}

std::vector<Placed> placed(const Welded& w, const Indices& faces) {
  std::vector<Placed> out(faces.size());
  tbb::parallel_for(std::size_t{0}, faces.size(), [&](std::size_t i) {
    const std::uint32_t f = faces[i];
    out[i].face = f;
    for (int a = 0; a < 3; ++a) {
      out[i].at[a] = w.xyz[w.indices[f * 3] * 3 + a] + w.xyz[w.indices[f * 3 + 1] * 3 + a] + w.xyz[w.indices[f * 3 + 2] * 3 + a];
    }
  });
  return out;
}

std::pair<Indices, Indices> halve(const Welded& w, const Indices& faces) {
  std::vector<Placed> p = placed(w, faces);
  Placed* middle = p.data() + p.size() / 2;
  cut(p.data(), p.data() + p.size());
  return {faces_of_range(p.data(), middle), faces_of_range(middle, p.data() + p.size())};
}

// Cuts until every part has at most `chunk_faces` faces, both halves at once. The depth is the
// log of the face count.
void split(Placed* first, Placed* last, std::size_t chunk_faces) {
  if (static_cast<std::size_t>(last - first) <= chunk_faces) return;
  cut(first, last);
  Placed* middle = first + (last - first) / 2;
  tbb::parallel_invoke([&] { split(first, middle, chunk_faces); }, [&] { split(middle, last, chunk_faces); });
}

// The parts split() left, in order: they depend on the sizes alone, not on the threads.
void collect(const Placed* first, const Placed* last, std::size_t chunk_faces, std::vector<Chunk>& out) {
  if (static_cast<std::size_t>(last - first) <= chunk_faces) {
    out.emplace_back().faces = faces_of_range(first, last);
    return;
  }
  const Placed* middle = first + (last - first) / 2;
  collect(first, middle, chunk_faces, out);
  collect(middle, last, chunk_faces, out);
}

std::vector<Chunk> make_chunks(const Welded& w, std::size_t chunk_faces) {
  Indices all(w.faces());
  std::iota(all.begin(), all.end(), 0u);
  std::vector<Placed> p = placed(w, all);
  split(p.data(), p.data() + p.size(), chunk_faces);
  std::vector<Chunk> chunks;
  collect(p.data(), p.data() + p.size(), chunk_faces, chunks);
  return chunks;
}

io::Mesh compact(const Welded& w, const Indices& indices) {
  std::vector<std::atomic<char>> used(w.vertices());
  tbb::parallel_for(std::size_t{0}, indices.size(), [&](std::size_t c) { used[indices[c]].store(1, std::memory_order_relaxed); });
  std::vector<std::uint32_t> index(w.vertices(), UINT32_MAX);
  io::Mesh out;
  for (std::size_t v = 0; v < w.vertices(); ++v) {
    if (!used[v].load(std::memory_order_relaxed)) continue;
    index[v] = static_cast<std::uint32_t>(out.positions.size());
    out.positions.emplace_back(w.xyz[v * 3], w.xyz[v * 3 + 1], w.xyz[v * 3 + 2]);
  }
  out.triangles.resize(indices.size() / 3);
  tbb::parallel_for(std::size_t{0}, out.triangles.size(), [&](std::size_t f) {
    out.triangles[f] = {index[indices[f * 3]], index[indices[f * 3 + 1]], index[indices[f * 3 + 2]]};
  });
  return out;
}

// Edges between vertices of several chunks that the chunks' results together give more than two
// faces (and the full mesh did not): each chunk kept its own fans, but two of them made the same
// new edge. Only edges between shared vertices can, and only those are counted.
class SharedEdges {
 public:
  SharedEdges(const Welded& w, const std::vector<Chunk>& chunks) : w_(w), shared_(w.vertices(), 0), home_(w.vertices(), UINT32_MAX) {
    for (std::uint32_t i = 0; i < chunks.size(); ++i) {
      for (std::uint32_t f : chunks[i].faces) {
        for (int k = 0; k < 3; ++k) {
          const std::uint32_t v = w.indices[f * 3 + k];
          if (home_[v] == UINT32_MAX) home_[v] = i;
          shared_[v] = shared_[v] || home_[v] != i;
        }
      }
    }
    // The sorted uses do not depend on the order they are gathered in.
    tbb::enumerable_thread_specific<std::vector<std::uint64_t>> uses;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, w.faces(), 4096), [&](const tbb::blocked_range<std::size_t>& range) {
      std::vector<std::uint64_t>& to = uses.local();
      for (std::size_t f = range.begin(); f != range.end(); ++f) each_edge(w.indices, f * 3, [&](std::uint64_t e) { to.push_back(e); });
    });
    uses.combine_each([&](const std::vector<std::uint64_t>& part) { full_uses_.insert(full_uses_.end(), part.begin(), part.end()); });
    tbb::parallel_sort(full_uses_.begin(), full_uses_.end());
  }

  // Chunk `whole` was halved into itself and `other`: the vertices of both become shared, and the
  // full mesh's edges between them are added. No other chunk has a face on a vertex that was not
  // shared before.
  void halved(const std::vector<Chunk>& chunks, std::uint32_t whole, std::uint32_t other) {
    std::vector<std::uint32_t> fresh;
    for (std::uint32_t f : chunks[other].faces) {
      for (int k = 0; k < 3; ++k) home_[w_.indices[f * 3 + k]] = other;
    }
    for (std::uint32_t f : chunks[whole].faces) {
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t v = w_.indices[f * 3 + k];
        if (home_[v] == other && !shared_[v]) shared_[v] = 1, fresh.push_back(v);
      }
    }
    if (fresh.empty()) return;
    std::sort(fresh.begin(), fresh.end());
    std::vector<std::uint64_t> added;
    for (const std::uint32_t i : {whole, other}) {
      for (std::uint32_t f : chunks[i].faces) {
        each_edge(w_.indices, f * 3, [&](std::uint64_t e) {
          const auto a = static_cast<std::uint32_t>(e >> 32), b = static_cast<std::uint32_t>(e);
          if (std::binary_search(fresh.begin(), fresh.end(), a) || std::binary_search(fresh.begin(), fresh.end(), b)) added.push_back(e);
        });
      }
    }
    std::sort(added.begin(), added.end());
    const std::size_t middle = full_uses_.size();
    full_uses_.insert(full_uses_.end(), added.begin(), added.end());
    std::inplace_merge(full_uses_.begin(), full_uses_.begin() + static_cast<std::ptrdiff_t>(middle), full_uses_.end());
  }

  // The edges of `result` (three indices a face) between shared vertices, once for each use.
  std::vector<std::uint64_t> uses(const Indices& result) const {
    std::vector<std::uint64_t> out;
    for (std::size_t c = 0; c < result.size(); c += 3) each_edge(result, c, [&](std::uint64_t e) { out.push_back(e); });
    return out;
  }

  // Adds the ends of each such edge to the chunks involved (keep_around) and returns those chunks.
  // Reads each chunk's shared_edges, which must be uses() of its result.
  Indices conflicts(std::vector<Chunk>& chunks) const {
    struct Use {
      std::uint64_t edge;
      std::uint32_t chunk;
      bool operator<(const Use& o) const { return edge < o.edge || (edge == o.edge && chunk < o.chunk); }
    };
    std::vector<Use> all;
    for (std::uint32_t i = 0; i < chunks.size(); ++i) {
      for (std::uint64_t e : chunks[i].shared_edges) all.push_back({e, i});
    }
    tbb::parallel_sort(all.begin(), all.end());  // uses that compare equal are the same
    Indices redo;
    for (std::size_t i = 0, j = 0; i < all.size(); i = j) {
      while (j < all.size() && all[j].edge == all[i].edge) ++j;
      if (j - i <= 2) continue;
      const auto [lo, hi] = std::equal_range(full_uses_.begin(), full_uses_.end(), all[i].edge);
      if (hi - lo > 2) continue;
      for (std::size_t u = i; u < j; ++u) {
        Chunk& chunk = chunks[all[u].chunk];
        chunk.keep_around.push_back(static_cast<std::uint32_t>(all[i].edge >> 32));
        chunk.keep_around.push_back(static_cast<std::uint32_t>(all[i].edge));
        redo.push_back(all[u].chunk);
      }
    }
    sort_unique(redo);
    return redo;
  }

 private:
  template <class Use>
  void each_edge(const Indices& indices, std::size_t c, Use&& use) const {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = indices[c + k], b = indices[c + (k + 1) % 3];
      if (shared_[a] && shared_[b]) use(static_cast<std::uint64_t>(std::min(a, b)) << 32 | std::max(a, b));
    }
  }

  const Welded& w_;
  std::vector<char> shared_;
  Indices home_;  // a chunk with a face on the vertex
  std::vector<std::uint64_t> full_uses_;
};

// Lowers the ratios of the chunks with the most decimated faces so that together they give up
// `excess` faces (a quarter of a chunk's decimated faces at most), and returns them to be redone.
Indices top_up(std::vector<Chunk>& chunks, std::size_t excess) {
  Indices order(chunks.size());
  std::iota(order.begin(), order.end(), 0u);
  auto decimated = [&](std::uint32_t i) { return chunks[i].result.size() / 3 - chunks[i].kept; };
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return decimated(a) > decimated(b) || (decimated(a) == decimated(b) && a < b);
  });
  Indices redo;
  for (std::uint32_t i : order) {
    if (chunks[i].topped_out) continue;
    const std::size_t cut = std::min(excess, decimated(i) / 4);
    if (cut == 0) break;
    chunks[i].before_top_up.assign(1, {chunks[i].result, chunks[i].kept, chunks[i].ratio});
    chunks[i].ratio *= static_cast<double>(decimated(i) - cut) / static_cast<double>(decimated(i));
    excess -= cut;
    redo.push_back(i);
  }
  std::sort(redo.begin(), redo.end());
  return redo;
}

std::size_t faces_of(const std::vector<Chunk>& chunks) {
  std::size_t faces = 0;
  for (const Chunk& chunk : chunks) faces += chunk.result.size() / 3;
  return faces;
}

// Top-up rounds when faces kept as they are leave the chunks over the budget; each asks for a
// quarter more than the excess, as some chunks tear at the lower ratio and keep what they had.
constexpr int kTopUps = 8;

// Faces a chunk starts with. Its border is locked, and a border of b vertices around F faces
// (b ~ 4 sqrt(F / 2)) must stay a small share of the F / 2 * ratio vertices it keeps, or the
// inside is stretched into slivers between a dense border and a sparse middle that cut through
// curved surfaces: a quarter at most, F >= 512 / ratio^2. At the render budget (ratio 0.44) that
// is kChunkFaces; at 5 % it is the whole of most meshes.
std::size_t chunk_faces_for(double ratio) {
  const double wanted = 512.0 / std::max(ratio * ratio, 1e-12);
  return wanted > 1e9 ? std::size_t{1000000000} : std::max(kChunkFaces, static_cast<std::size_t>(wanted));
}

}  // namespace

io::Mesh decimate(const io::Mesh& mesh, std::size_t max_faces, const DecimateOptions& options) {
  const bool quiet = options.quiet;
  const std::vector<char>* keep_around = options.keep_around;
  if (mesh.triangles.size() <= max_faces) {
    io::Mesh copy = mesh;
    copy.normals.clear();
    return copy;
  }
  std::vector<unsigned int> remap;
  const Welded full = weld(mesh, &remap);
  // The faces kept around the flagged vertices; the budget left goes to the others.
  std::vector<char> keep(keep_around ? full.vertices() : 0, 0);
  std::size_t kept_faces = 0;
  if (keep_around) {
    for (std::size_t v = 0; v < remap.size(); ++v) {
      if ((*keep_around)[v]) keep[remap[v]] = 1;
    }
    for (std::size_t f = 0; f < full.faces(); ++f) {
      kept_faces += keep[full.indices[f * 3]] || keep[full.indices[f * 3 + 1]] || keep[full.indices[f * 3 + 2]];
    }
  }
  const double ratio = kept_faces >= full.faces() ? 1.0
                       : static_cast<double>(max_faces > kept_faces ? max_faces - kept_faces : 0) /
                             static_cast<double>(full.faces() - kept_faces);
  std::vector<Chunk> chunks = make_chunks(full, chunk_faces_for(ratio));
  for (Chunk& chunk : chunks) {
    chunk.ratio = ratio;
    if (keep.empty()) continue;
    for (std::uint32_t f : chunk.faces) {
      for (int k = 0; k < 3; ++k) {
        if (keep[full.indices[f * 3 + k]]) chunk.keep_around.push_back(full.indices[f * 3 + k]);
      }
    }
    sort_unique(chunk.keep_around);
  }
  SharedEdges shared(full, chunks);

  std::optional<Progress> progress;
  if (!quiet) progress.emplace("decimate", full.faces());
  std::atomic<std::uint64_t> done{0};
  tbb::enumerable_thread_specific<Indices> scratch(Indices(full.vertices(), UINT32_MAX));
  Indices todo(chunks.size());
  std::iota(todo.begin(), todo.end(), 0u);
  for (int top_ups = 0; !todo.empty();) {
    tbb::parallel_for(std::size_t{0}, todo.size(), [&](std::size_t i) {
      Chunk& chunk = chunks[todo[i]];
      decimate_chunk(full, chunk, scratch.local());
      chunk.shared_edges = shared.uses(chunk.result);
      const bool count = chunk.checked && !chunk.counted;
      chunk.counted = chunk.counted || count;
      done += count ? chunk.faces.size() : 0;
      if (progress) progress->update(done);
    });
    // A chunk that failed without showing where is halved and both halves redone, down to
    // kSmallestChunk faces; a chunk that small keeps its faces as they are.
    Indices next;
    for (std::uint32_t i : todo) {
      Chunk& chunk = chunks[i];
      if (!chunk.checked && !chunk.before_top_up.empty()) {
        Chunk::Saved& saved = chunk.before_top_up.front();
        chunk.result = std::move(saved.result);
        chunk.kept = saved.kept;
        chunk.ratio = saved.ratio;
        chunk.shared_edges = shared.uses(chunk.result);
        chunk.checked = chunk.topped_out = true;
      }
      chunk.before_top_up.clear();
    }
    for (std::uint32_t i : todo) {
      if (chunks[i].checked) continue;
      if (chunks[i].faces.size() < 2 * kSmallestChunk) {
        chunks[i].result.clear();
        for (std::uint32_t f : chunks[i].faces) append_face(chunks[i].result, full.indices, f);
        chunks[i].kept = chunks[i].faces.size();
        chunks[i].checked = true;
        chunks[i].shared_edges = shared.uses(chunks[i].result);
        continue;
      }
      auto [first, second] = halve(full, chunks[i].faces);
      chunks[i].faces = std::move(first);
      Chunk other = chunks[i];
      other.faces = std::move(second);
      chunks.push_back(std::move(other));
      shared.halved(chunks, i, static_cast<std::uint32_t>(chunks.size() - 1));
      next.push_back(i);
      next.push_back(static_cast<std::uint32_t>(chunks.size() - 1));
    }
    if (next.empty()) next = shared.conflicts(chunks);
    const std::size_t faces = faces_of(chunks);
    if (next.empty() && faces > max_faces && top_ups++ < kTopUps) next = top_up(chunks, (faces - max_faces) * 5 / 4);
    todo = std::move(next);
  }
  Indices result;
  for (const Chunk& chunk : chunks) result.insert(result.end(), chunk.result.begin(), chunk.result.end());
  io::Mesh out = compact(full, result);
  if (progress) progress->finish(std::to_string(out.triangles.size()) + " faces");
  if (!quiet && out.triangles.size() > max_faces) {
    log_warning("decimate: " + std::to_string(out.triangles.size()) + " faces remain over the budget of " +
                std::to_string(max_faces) + ": no more can go without tearing the surface");
  }
  return out;
}

}  // namespace scatree::meshing
