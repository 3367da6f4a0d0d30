#include "meshing/tiled_mesh.h"

#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/error.h"
#include "core/interrupt.h"
#include "core/log.h"
#include "meshing/cleanup.h"
#include "meshing/decimate.h"

namespace scatree::meshing {
namespace {

// A vertex on a seam, as every tile that makes it knows it: the bits of the position volumeToMesh
// gave it, and which of the vertices at that position it is (volumeToMesh can put two at one
// position, and lists them in the same order in every tile).
struct SeamKey {
  std::uint32_t x, y, z, rank;
  bool operator==(const SeamKey& o) const { return x == o.x && y == o.y && z == o.z && rank == o.rank; }
};
struct SeamKeyHash {
  std::size_t operator()(const SeamKey& k) const {
    std::uint64_t h = k.x * 0x9E3779B97F4A7C15ULL;
    h ^= (h >> 29) + k.y * 0xBF58476D1CE4E5B9ULL;
    h ^= (h >> 31) + k.z * 0x94D049BB133111EBULL;
    h ^= (h >> 30) + k.rank;
    return static_cast<std::size_t>(h ^ (h >> 32));
  }
};

std::uint32_t bits(float f) {
  std::uint32_t b;
  std::memcpy(&b, &f, sizeof b);
  return b;
}

struct PositionBits {
  std::uint32_t x, y, z;
  bool operator==(const PositionBits& o) const { return x == o.x && y == o.y && z == o.z; }
  bool operator<(const PositionBits& o) const { return x != o.x ? x < o.x : y != o.y ? y < o.y : z < o.z; }
};
PositionBits position_bits(const Vec3f& p) { return {bits(p.x), bits(p.y), bits(p.z)}; }
struct PositionBitsHash {
  std::size_t operator()(const PositionBits& p) const { return SeamKeyHash()({p.x, p.y, p.z, 0}); }
};

struct TileResult {
  io::Mesh mesh;                                        // the tile's own faces, with normals unless made whole later
  std::vector<std::pair<std::uint32_t, SeamKey>> seam;  // its vertices other tiles share
  std::size_t faces_before_decimation = 0;
  bool left_whole = false;
  std::size_t removed_pieces = 0;
  std::size_t separated_vertices = 0;
};

// Drops the pieces of `mesh` with fewer than `min_faces` faces that touch no seam vertex: they are
// whole pieces of the final mesh, and clean_up would drop them too. Returns how many went.
std::size_t drop_inner_pieces(io::Mesh& mesh, const std::vector<char>& on_seam, std::size_t min_faces) {
  const std::size_t n = mesh.positions.size();
  const std::vector<std::uint32_t> piece = pieces_of(mesh);
  std::vector<std::size_t> faces(n, 0);
  std::vector<char> touches_seam(n, 0);
  for (const auto& t : mesh.triangles) faces[piece[t[0]]]++;
  for (std::uint32_t v = 0; v < n; ++v) {
    if (on_seam[v]) touches_seam[piece[v]] = 1;
  }
  std::size_t dropped = 0;
  std::vector<char> drop(n, 0);
  for (std::uint32_t r = 0; r < n; ++r) {
    if (faces[r] > 0 && faces[r] < min_faces && !touches_seam[r]) drop[r] = 1, ++dropped;
  }
  if (dropped == 0) return 0;
  std::vector<io::Triangle> kept;
  kept.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    if (!drop[piece[t[0]]]) kept.push_back(t);
  }
  mesh.triangles = std::move(kept);
  return dropped;
}

TileResult mesh_one_tile(const volume::LevelSet& level_set, const volume::SurfaceTile& tile, const TiledMeshing& settings,
                         std::size_t budget, bool drop_pieces, bool normals) {
  // The margin: relaxation reads the neighbours' previous positions, so an error at the patch's
  // edge moves in a ring a step; a ring is within a voxel and a half, a polygon within two voxels
  // of its centroid, and clean_up reads one more ring.
  const int margin = 2 * settings.meshing.relax + 6;
  volume::TilePatch patch = volume::mesh_tile(level_set, tile.tile, settings.tile_voxels, margin, settings.meshing);
  TileResult result;
  io::Mesh& all = patch.mesh;
  if (all.triangles.empty()) return result;
  const std::size_t n = all.positions.size();

  // Each vertex's name, from the position volumeToMesh gave it.
  std::vector<SeamKey> keys(n);
  {
    std::vector<std::uint32_t> order(n);
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
      const PositionBits pa = position_bits(all.positions[a]), pb = position_bits(all.positions[b]);
      return pa == pb ? a < b : pa < pb;
    });
    for (std::size_t i = 0; i < n; ++i) {
      const PositionBits p = position_bits(all.positions[order[i]]);
      const bool same = i > 0 && position_bits(all.positions[order[i - 1]]) == p;
      keys[order[i]] = {p.x, p.y, p.z, same ? keys[order[i - 1]].rank + 1 : 0};
    }
  }

  volume::relax_on_surface(level_set, all, settings.meshing.relax, settings.meshing.isovalue);
  if (settings.cleanup) {
    CleanupReport cleanup;
    separate_coincident_vertices(all, cleanup);
    // Only the tile's own separated vertices count; the margin's are another tile's.
    result.separated_vertices = cleanup.separated_vertices;
  }

  // The tile's own faces; their vertices that a face of the margin also uses are on a seam.
  std::vector<char> in_margin(n, 0);
  for (std::size_t f = 0; f < all.triangles.size(); ++f) {
    if (!patch.owned[f]) {
      for (int k = 0; k < 3; ++k) in_margin[all.triangles[f][k]] = 1;
    }
  }
  std::vector<std::uint32_t> remap(n, UINT32_MAX);
  io::Mesh own;
  std::vector<char> on_seam;
  std::vector<SeamKey> own_keys;
  for (std::size_t f = 0; f < all.triangles.size(); ++f) {
    if (!patch.owned[f]) continue;
    io::Triangle t = all.triangles[f];
    for (int k = 0; k < 3; ++k) {
      std::uint32_t& r = remap[t[k]];
      if (r == UINT32_MAX) {
        r = static_cast<std::uint32_t>(own.positions.size());
        own.positions.push_back(all.positions[t[k]]);
        on_seam.push_back(in_margin[t[k]]);
        own_keys.push_back(keys[t[k]]);
      }
      t[k] = r;
    }
    own.triangles.push_back(t);
  }
  if (own.triangles.empty()) return result;
  if (settings.cleanup && drop_pieces) {
    result.removed_pieces = drop_inner_pieces(own, on_seam, settings.min_piece_faces);
    if (own.triangles.empty()) return result;
  }
  result.faces_before_decimation = own.triangles.size();

  // The faces round a seam vertex are kept as they are: no new edge reaches the seam, so no
  // collapse here can meet one in the next tile (two tiles joining the same two seam vertices
  // would pinch the surface). Seam vertices keep their positions, and are found again by them.
  if (budget > 0 && own.triangles.size() > budget) {
    DecimateOptions options;
    options.quiet = true;
    options.keep_around = &on_seam;
    io::Mesh decimated = decimate(own, budget, options);
    std::unordered_map<PositionBits, std::uint32_t, PositionBitsHash> at;
    at.reserve(decimated.positions.size());
    for (std::uint32_t v = 0; v < decimated.positions.size(); ++v) at.emplace(position_bits(decimated.positions[v]), v);
    std::vector<std::pair<std::uint32_t, SeamKey>> seam;
    bool found_all = true;
    for (std::uint32_t v = 0; v < own.positions.size() && found_all; ++v) {
      if (!on_seam[v]) continue;
      const auto it = at.find(position_bits(own.positions[v]));
      found_all = it != at.end();
      if (found_all) seam.emplace_back(it->second, own_keys[v]);
    }
    if (found_all) {
      result.mesh = std::move(decimated);
      result.seam = std::move(seam);
    } else {
      result.left_whole = true;  // cannot happen while decimate keeps what it is asked to: stay safe
    }
  }
  if (result.mesh.triangles.empty()) {
    // Unused vertices (of dropped pieces) stay: the stitching drops what no face uses.
    result.mesh = std::move(own);
    for (std::uint32_t v = 0; v < result.mesh.positions.size(); ++v) {
      if (on_seam[v]) result.seam.emplace_back(v, own_keys[v]);
    }
  }
  if (normals) volume::set_normals_from_gradient(level_set, result.mesh);
  return result;
}

// Appends a tile's faces to the result, each seam vertex made once: by the first tile that has it.
class Stitcher {
 public:
  explicit Stitcher(io::Mesh& out) : out_(out) {}

  void add(const TileResult& tile) {
    const io::Mesh& m = tile.mesh;
    std::vector<std::uint32_t> global(m.positions.size(), UINT32_MAX);
    for (const auto& [local, key] : tile.seam) {
      const auto it = seam_.find(key);
      if (it != seam_.end()) {
        if (global[local] == UINT32_MAX) global[local] = it->second;
      } else {
        if (global[local] == UINT32_MAX) global[local] = append(m, local);
        seam_.emplace(key, global[local]);
      }
    }
    for (const auto& t : m.triangles) {
      io::Triangle g;
      for (int k = 0; k < 3; ++k) {
        std::uint32_t& v = global[t[k]];
        if (v == UINT32_MAX) v = append(m, t[k]);
        g[k] = v;
      }
      out_.triangles.push_back(g);
    }
  }

 private:
  std::uint32_t append(const io::Mesh& m, std::uint32_t v) {
    if (out_.positions.size() >= UINT32_MAX) throw RuntimeError("convert_vdb: the mesh has more than 2^32 vertices");
    out_.positions.push_back(m.positions[v]);
    if (!m.normals.empty()) out_.normals.push_back(m.normals[v]);
    return static_cast<std::uint32_t>(out_.positions.size() - 1);
  }

  io::Mesh& out_;
  std::unordered_map<SeamKey, std::uint32_t, SeamKeyHash> seam_;
};

// Gives the memory a finished tile freed back to the system: glibc keeps it in its arenas, one a
// thread, and a hero tree's tiles would hold gigabytes that way.
void release_free_memory() {
#ifdef __GLIBC__
  malloc_trim(0);
#endif
}

io::Mesh mesh_tiles(const volume::LevelSet& level_set, const std::vector<volume::SurfaceTile>& tiles,
                    const TiledMeshing& settings, bool drop_pieces, bool normals, TiledMeshReport& report) {
  std::uint64_t crossings = 0;
  for (const auto& t : tiles) crossings += t.crossing_edges;
  // The budget shared by the surface each tile holds (two faces to a crossed voxel edge).
  auto budget_of = [&](const volume::SurfaceTile& t) -> std::size_t {
    if (settings.max_faces == 0 || crossings == 0) return 0;
    return static_cast<std::size_t>(static_cast<long double>(settings.max_faces) * t.crossing_edges / crossings);
  };
  io::Mesh out;
  // Reserved once for the most the tiles can give (two faces to a crossed edge, a vertex to two
  // faces and a little): growing by doubling would copy the result and hold up to twice it, and
  // pages reserved but never written cost no memory.
  {
    const std::uint64_t most = 2 * crossings + crossings / 50 + 1024;
    const std::uint64_t faces = settings.max_faces > 0 ? std::min<std::uint64_t>(most, settings.max_faces + settings.max_faces / 10 + 1024) : most;
    out.triangles.reserve(static_cast<std::size_t>(faces));
    out.positions.reserve(static_cast<std::size_t>(faces / 2 + faces / 20 + 1024));
    out.normals.reserve(out.positions.capacity());
  }
  Stitcher stitcher(out);
  Progress progress("mesh", tiles.size());
  std::size_t next = 0, stitched = 0;
  // Tiles are meshed a few at once (each is parallel within), and stitched in their order.
  const std::size_t in_flight = static_cast<std::size_t>(std::max(2, tbb::this_task_arena::max_concurrency()));
  tbb::parallel_pipeline(
      in_flight,
      tbb::make_filter<void, std::size_t>(tbb::filter_mode::serial_in_order,
                                          [&](tbb::flow_control& fc) -> std::size_t {
                                            if (next == tiles.size()) {
                                              fc.stop();
                                              return 0;
                                            }
                                            return next++;
                                          }) &
          tbb::make_filter<std::size_t, TileResult>(tbb::filter_mode::parallel,
                                                    [&](std::size_t i) {
                                                      throw_if_interrupted();
                                                      return mesh_one_tile(level_set, tiles[i], settings, budget_of(tiles[i]),
                                                                           drop_pieces, normals);
                                                    }) &
          tbb::make_filter<TileResult, void>(tbb::filter_mode::serial_in_order, [&](const TileResult& r) {
            if (!r.mesh.triangles.empty()) report.tiles++;
            report.faces_before_decimation += r.faces_before_decimation;
            report.tiles_left_whole += r.left_whole;
            report.removed_pieces += r.removed_pieces;
            report.separated_vertices += r.separated_vertices;
            stitcher.add(r);
            release_free_memory();
            progress.update(++stitched, std::to_string(out.triangles.size()) + " faces");
          }));
  progress.finish(std::to_string(out.triangles.size()) + " faces");
  return out;
}

}  // namespace

io::Mesh mesh_level_set(const volume::LevelSet& level_set, const TiledMeshing& settings, TiledMeshReport* report,
                        const MeshedSurface* reuse, std::shared_ptr<const MeshedSurface>* meshed) {
  TiledMeshReport local;
  TiledMeshReport& r = report ? *report : local;
  io::Mesh mesh;
  if (reuse) {
    r = reuse->report;
    mesh = reuse->mesh;
  } else {
    r = {};
    const std::vector<volume::SurfaceTile> tiles =
        volume::surface_tiles(level_set, settings.tile_voxels, settings.meshing.isovalue);
    std::uint64_t crossings = 0;
    for (const auto& t : tiles) crossings += t.crossing_edges;
    // Small enough to hold whole: stitched without normals, cleaned, decimated at once if there is
    // a budget, and given its normals once at the end (each vertex's from its own position, so the
    // same as the tiles would give it).
    const bool whole = 2 * crossings <= settings.whole_decimation_faces;
    TiledMeshing per_tile = settings;
    if (whole) per_tile.max_faces = 0;
    mesh = mesh_tiles(level_set, tiles, per_tile, true, !whole, r);
    if (mesh.triangles.empty() && r.removed_pieces > 0) {
      // Every piece was small: clean_up keeps the largest, which only the whole mesh shows.
      r = {};
      mesh = mesh_tiles(level_set, tiles, per_tile, false, !whole, r);
    }
    if (mesh.triangles.empty()) {
      throw RuntimeError("the level set has no surface at isovalue " + std::to_string(settings.meshing.isovalue));
    }
    if (settings.cleanup) {
      CleanupReport cleanup;
      const double voxel = level_set.voxel_size();
      drop_small_pieces(mesh, settings.min_piece_faces, cleanup, settings.min_piece_volume * voxel * voxel * voxel);
      r.removed_pieces += cleanup.removed_components;
    }
    if (!whole) {
      if (settings.max_faces > 0 && mesh.triangles.size() > settings.max_faces) {
        log_warning("convert_vdb: " + std::to_string(mesh.triangles.size()) + " faces remain over the budget of " +
                    std::to_string(settings.max_faces) +
                    ": the seams between tiles and thin twigs cannot go further without tearing");
      }
      return mesh;
    }
    if (meshed) *meshed = std::make_shared<const MeshedSurface>(MeshedSurface{mesh, r});
  }
  // The whole surface: the decimation shows its progress, and warns if it falls short.
  if (settings.max_faces > 0 && mesh.triangles.size() > settings.max_faces) mesh = decimate(mesh, settings.max_faces);
  volume::set_normals_from_gradient(level_set, mesh);
  return mesh;
}

}  // namespace scatree::meshing
