// The studio's HTTP server. The only translation unit that includes cpp-httplib.
#include "studio/server.h"

#include <httplib.h>

#include <stdlib.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <functional>
#include <iostream>
#include <map>
#include <set>
#include <unordered_map>
#include <mutex>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "cli/random_batch.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/log.h"
#include "houdini_like_graph/catalogue.h"
#include "houdini_like_graph/evaluator.h"
#include "houdini_like_graph/graph.h"
#include "houdini_like_graph/limits.h"
#include "houdini_like_graph/suggest.h"
#include "io/input.h"
#include "render/image.h"

namespace scatree::studio {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using ordered_json = nlohmann::ordered_json;

// A request the server refuses outright (403): it never reaches a handler or the file system.
struct Forbidden : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A cook that a newer cook request replaced (409): before it started, or while it ran
// (`stopped_early` when the engine stopped it part-way).
struct Superseded : std::runtime_error {
  Superseded(const std::string& what, bool ran, bool stopped) : std::runtime_error(what), was_running(ran), stopped_early(stopped) {}
  bool was_running = false, stopped_early = false;
};

bool process_signalled() { return signalled(); }

// Standard base64 of raw bytes: the large arrays (points, meshes, images) travel as typed arrays.
std::string base64(const void* data, std::size_t size) {
  static const char* const kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* bytes = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (std::size_t i = 0; i < size; i += 3) {
    const unsigned a = bytes[i], b = i + 1 < size ? bytes[i + 1] : 0, c = i + 2 < size ? bytes[i + 2] : 0;
    const unsigned triple = (a << 16) | (b << 8) | c;
    out += kAlphabet[(triple >> 18) & 63];
    out += kAlphabet[(triple >> 12) & 63];
    out += i + 1 < size ? kAlphabet[(triple >> 6) & 63] : '=';
    out += i + 2 < size ? kAlphabet[triple & 63] : '=';
  }
  return out;
}

template <class T>
std::string base64_of(const std::vector<T>& values) {
  return base64(values.data(), values.size() * sizeof(T));
}

constexpr std::size_t kMaxRequestBytes = 1 << 20;

// 128 bits from the kernel's generator (std::random_device reads /dev/urandom on Linux).
std::string random_token() {
  std::random_device device;
  static const char* const kHex = "0123456789abcdef";
  std::string token;
  for (int i = 0; i < 16; ++i) {
    const unsigned byte = device() & 0xffu;
    token += kHex[byte >> 4];
    token += kHex[byte & 0xfu];
  }
  return token;
}

bool same_token(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char difference = 0;
  for (std::size_t i = 0; i < a.size(); ++i) difference |= static_cast<unsigned char>(a[i] ^ b[i]);
  return difference == 0;
}

std::string lower(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

// The value of cookie `name` in a Cookie header, or "".
std::string cookie_value(const std::string& header, const std::string& name) {
  std::size_t start = 0;
  while (start < header.size()) {
    std::size_t end = header.find(';', start);
    if (end == std::string::npos) end = header.size();
    std::string pair = header.substr(start, end - start);
    pair.erase(0, pair.find_first_not_of(' '));
    if (pair.rfind(name + "=", 0) == 0) return pair.substr(name.size() + 1);
    start = end + 1;
  }
  return {};
}

// Why `root / relative` may not be written, or "": every step below `root` must be an existing
// folder and no link, and the last one a regular file (not a link) or nothing yet.
std::string link_below(const fs::path& root, const fs::path& relative) {
  fs::path walk = root;
  std::size_t index = 0;
  const std::size_t count = std::distance(relative.begin(), relative.end());
  for (const fs::path& part : relative) {
    walk /= part;
    ++index;
    std::error_code ec;
    const fs::file_status status = fs::symlink_status(walk, ec);
    if (ec || status.type() == fs::file_type::not_found) {
      if (index < count) return walk.string() + " is not an existing folder";
      return {};
    }
    if (fs::is_symlink(status)) return walk.string() + " is a symbolic link";
    if (index < count && !fs::is_directory(status)) return walk.string() + " is not a folder";
    if (index == count && !fs::is_regular_file(status)) return walk.string() + " is not a regular file";
  }
  return {};
}

// cpp-httplib compresses "text/..." and exactly "application/json" or "application/javascript"
// bodies with Brotli at its slowest quality when the browser accepts it: seconds for three.js and
// for a skeleton. On localhost nothing is gained, so the large bodies carry types it leaves alone.
constexpr const char* kJson = "application/json; charset=utf-8";

const char* content_type(const fs::path& path) {
  const std::string extension = path.extension().string();
  if (extension == ".html") return "text/html; charset=utf-8";
  if (extension == ".js") return "application/javascript; charset=utf-8";
  if (extension == ".css") return "text/css; charset=utf-8";
  return "application/octet-stream";
}

// The skeleton as typed arrays (base64, little-endian as the page's typed arrays read them): a
// JSON list of 14k nodes' numbers took longer to write, send and parse than the growth's last
// iterations.
json skeleton_arrays(const skeleton::Skeleton& s) {
  const std::size_t n = s.positions.size();
  std::vector<float> positions(3 * n), radius(n, 0.0f);
  std::vector<std::int32_t> parent(n), born(n, 0), depth(n, 0), tree(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    for (int axis = 0; axis < 3; ++axis) positions[3 * i + static_cast<std::size_t>(axis)] = static_cast<float>(s.positions[i][axis]);
    parent[i] = s.parent[i];
    if (i < s.radius.size()) radius[i] = s.radius[i];
    if (i < s.born.size()) born[i] = s.born[i];
    if (i < s.depth.size()) depth[i] = s.depth[i];
    if (i < s.tree.size()) tree[i] = s.tree[i];
  }
  std::vector<float> leaf_positions, leaf_scale;
  for (const skeleton::LeafSpot& leaf : s.leaves) {
    for (int axis = 0; axis < 3; ++axis) leaf_positions.push_back(leaf.position[axis]);
    leaf_scale.push_back(leaf.scale);
  }
  return {{"count", n},
          {"positions", base64_of(positions)},
          {"parent", base64_of(parent)},
          {"radius", base64_of(radius)},
          {"born", base64_of(born)},
          {"depth", base64_of(depth)},
          {"tree", base64_of(tree)},
          {"leaves", {{"count", s.leaves.size()}, {"positions", base64_of(leaf_positions)}, {"scale", base64_of(leaf_scale)}}}};
}

// The attraction points a growth node read, and which of them are still alive: a point is alive
// when no node of the grown skeleton lies within its kill distance (its own, or the growth node's
// `kill_distance` for points that carry none). The engine does not report which points died, so
// the studio works it out from the result, on a grid of cells as wide as the largest distance.
json points_arrays(const io::PointCloud& points, const skeleton::Skeleton& grown, double node_kill_distance) {
  std::vector<float> positions(points.size() * 3);
  std::vector<std::int32_t> cloud(points.size());
  std::vector<std::uint8_t> alive(points.size(), 1);
  double reach = node_kill_distance;
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (int axis = 0; axis < 3; ++axis) positions[3 * i + axis] = points.positions[i][axis];
    cloud[i] = points.cloud[i];
    if (points.kill_distance[i] > 0) reach = std::max(reach, static_cast<double>(points.kill_distance[i]));
  }
  std::size_t killed = 0;
  if (reach > 0 && grown.size() > 0) {
    auto cell_of = [reach](double v) { return static_cast<std::int64_t>(std::floor(v / reach)); };
    auto key = [](std::int64_t x, std::int64_t y, std::int64_t z) {
      return (static_cast<std::uint64_t>(x) * 73856093u) ^ (static_cast<std::uint64_t>(y) * 19349663u) ^ (static_cast<std::uint64_t>(z) * 83492791u);
    };
    std::unordered_multimap<std::uint64_t, std::int32_t> cells;
    cells.reserve(grown.size());
    for (std::size_t n = 0; n < grown.size(); ++n) {
      const Vec3d& p = grown.positions[n];
      cells.emplace(key(cell_of(p[0]), cell_of(p[1]), cell_of(p[2])), static_cast<std::int32_t>(n));
    }
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double kill = points.kill_distance[i] > 0 ? points.kill_distance[i] : node_kill_distance;
      const Vec3d p(points.positions[i][0], points.positions[i][1], points.positions[i][2]);
      const std::int64_t cx = cell_of(p[0]), cy = cell_of(p[1]), cz = cell_of(p[2]);
      bool dead = false;
      for (std::int64_t dx = -1; dx <= 1 && !dead; ++dx)
        for (std::int64_t dy = -1; dy <= 1 && !dead; ++dy)
          for (std::int64_t dz = -1; dz <= 1 && !dead; ++dz) {
            auto [begin, end] = cells.equal_range(key(cx + dx, cy + dy, cz + dz));
            for (auto it = begin; it != end && !dead; ++it) {
              const Vec3d& q = grown.positions[it->second];
              const double d2 = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]);
              dead = d2 <= kill * kill;
            }
          }
      if (dead) {
        alive[i] = 0;
        ++killed;
      }
    }
  }
  return {{"count", points.size()}, {"killed", killed}, {"positions", base64_of(positions)}, {"cloud", base64_of(cloud)},
          {"alive", base64_of(alive)}};
}

json mesh_arrays(const io::Mesh& mesh) {
  std::vector<float> positions(mesh.positions.size() * 3);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int axis = 0; axis < 3; ++axis) positions[3 * i + axis] = mesh.positions[i][axis];
  }
  std::vector<std::uint32_t> indices(mesh.triangles.size() * 3);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int corner = 0; corner < 3; ++corner) indices[3 * t + corner] = mesh.triangles[t][corner];
  }
  return {{"vertices", mesh.positions.size()}, {"triangles", mesh.triangles.size()}, {"positions", base64_of(positions)},
          {"indices", base64_of(indices)}};
}

// The first node upstream of `start` (breadth first, `start` included) that `match` accepts.
const graph::GraphNode* upstream(const graph::Graph& g, const std::string& start, const std::function<bool(const graph::GraphNode&)>& match) {
  std::deque<std::string> queue = {start};
  std::set<std::string> seen;
  while (!queue.empty()) {
    const graph::GraphNode* node = g.find(queue.front());
    queue.pop_front();
    if (!node || !seen.insert(node->name).second) continue;
    if (match(*node)) return node;
    for (const graph::Connection& connection : node->inputs) queue.push_back(connection.upstream);
  }
  return nullptr;
}

std::string png_data_url(const fs::path& png) { 
  const std::string bytes = io::read_input_file(png);
  return "data:image/png;base64," + base64(bytes.data(), bytes.size());
}

// The graph being edited: the file as read with the page's edits applied, and the checked graph
// they give. Cooks, renders and random draws run one at a time. A newer cook request cancels the
// one under way (through the engine's cancellation, where it has one) and drops the ones waiting.
class Studio {
 public:
  explicit Studio(const ServeOptions& options) : vars_(options.vars) {
    open_file(options.graph.string(), options.sets);
    served_folder_ = graph_.folder;
    if (options.cache_folder) {
      cache_ = fs::absolute(*options.cache_folder);
    } else {
      std::string pattern = (fs::temp_directory_path() / "scatree-studio-XXXXXX").string();
      if (!::mkdtemp(pattern.data())) throw RuntimeError("cannot create a temporary cache folder in " + fs::temp_directory_path().string());
      cache_ = pattern;
      temporary_cache_ = true;
    }
    out_ = graph_.vars.contains("OUT") && graph_.vars["OUT"].is_string()
               ? fs::absolute(graph_.folder / graph_.vars["OUT"].get<std::string>()).lexically_normal()
               : graph_.folder / "out";
    std::random_device device;
    random_seed_ = 1 + static_cast<long long>(device() % 1000000);
  }

  ~Studio() {
    std::error_code ec;
    if (temporary_cache_) fs::remove_all(cache_, ec);
    if (!session_.empty()) fs::remove_all(session_, ec);
  }

  json graph_json() {
    std::lock_guard<std::mutex> lock(state_mutex_);
    json nodes = json::array();
    std::string display;
    for (const graph::GraphNode& node : graph_.nodes) {
      json inputs = json::array();
      for (const graph::Connection& connection : node.inputs) {
        const auto& specs = node.spec->inputs;
        const std::string port = specs.empty() ? "" : specs[std::min(connection.port, specs.size() - 1)].name;
        inputs.push_back({{"from", connection.upstream}, {"port", port}});
      }
      nodes.push_back({{"name", node.name},
                       {"type", node.type},
                       {"line", node.line},
                       {"output", graph::data_kind_name(node.output)},
                       {"is_output", node.spec->is_output()},
                       {"params", node.params},
                       {"inputs", inputs}});
      if (node.output == graph::DataKind::kSkeleton && !node.spec->is_output()) display = node.name;
    }
    return {{"path", display_path_},
            {"frames", {graph_.frame_start, graph_.frame_end}},
            {"vars", graph_.vars},
            {"display", display},
            {"edits", sets_},
            {"nodes", nodes},
            {"gallery", gallery_},
            {"current", current_},
            {"catalogue", graph::catalogue_json()}};
  }

  // {node, param, value}: the edit `--set node.param=value` would make, checked as `scatree check`
  // checks it. On an error nothing changes.
  json set(const json& body) {
    const std::string node = string_field(body, "node"), param = string_field(body, "param");
    if (!body.contains("value")) throw GraphError("studio request: expected \"value\"");
    const json& value = body["value"];
    // A string that would not parse as JSON is passed as plain text, as on the command line.
    const std::string text =
        value.is_string() && !json::accept(value.get_ref<const std::string&>()) ? value.get<std::string>() : value.dump();
    const std::string assignment = node + "." + param + "=" + text;
    std::lock_guard<std::mutex> lock(state_mutex_);
    std::vector<std::string> sets;
    const std::string key = node + "." + param + "=";
    for (const std::string& set : sets_) {
      if (set.rfind(key, 0) != 0) sets.push_back(set);
    }
    sets.push_back(assignment);
    graph::Graph checked = build(display_path_, sets);
    graph_ = std::move(checked);
    sets_ = std::move(sets);
    record(assignment);
    return {{"ok", true}, {"node", node}, {"param", param}, {"value", graph_.find(node)->params[param]}};
  }

  // {node, frame?, points?, bounds_of?}: cooks one node (the cache makes a re-cook cook only what changed).
  // Returns its report entry, every entry of the run, and the layers the viewport draws: the
  // skeleton (the node's own, or the nearest one upstream of it), with `points` the attraction
  // points its growth read (with cloud ids and which died), and a mesh's positions and triangles.
  json cook(const json& body) {
    const std::string name = string_field(body, "node");
    return exclusive([&](graph::Graph& g) {
      const graph::GraphNode* node = g.find(name);
      if (!node) throw GraphError("studio request: no node named '" + graph::shortened(name) + "'" + graph::did_you_mean(name, g.node_names()));
      if (node->spec->is_output()) {
        throw GraphError("studio request: '" + name + "' (" + node->type + ") writes files; the studio cooks the nodes before it, "
                         "and `scatree run --node " + name + "` writes them");
      }
      const int frame = frame_of(body, g);
      const graph::GraphNode* skeleton_node =
          upstream(g, name, [](const graph::GraphNode& n) { return n.output == graph::DataKind::kSkeleton && !n.spec->is_output(); });
      const graph::GraphNode* grow_node =
          skeleton_node ? upstream(g, skeleton_node->name, [](const graph::GraphNode& n) { return n.type == "sca_grow"; }) : nullptr;
      const graph::GraphNode* points_node = nullptr;
      if (grow_node && body.value("points", false)) {
        for (const graph::Connection& connection : grow_node->inputs) {
          if (connection.port == 0) points_node = g.find(connection.upstream);
        }
      }
      graph::RunOptions options;
      options.outputs = {name};
      for (const graph::GraphNode* extra : {skeleton_node, grow_node, points_node}) {
        if (extra && std::find(options.outputs.begin(), options.outputs.end(), extra->name) == options.outputs.end()) {
          options.outputs.push_back(extra->name);
        }
      }
      // `bounds_of`: nodes upstream whose report entries (with their bounds) the page asks for.
      if (body.contains("bounds_of") && body["bounds_of"].is_array()) {
        for (const json& wanted : body["bounds_of"]) {
          if (!wanted.is_string()) continue;
          const std::string other = wanted.get<std::string>();
          const bool above = upstream(g, name, [&](const graph::GraphNode& n) { return n.name == other; }) != nullptr;
          if (above && std::find(options.outputs.begin(), options.outputs.end(), other) == options.outputs.end()) options.outputs.push_back(other);
        }
      }
      options.frames = {frame};
      options.cache_folder = cache_;
      graph::Evaluator evaluator(g, options);
      evaluator.plan();
      json report = evaluator.run();
      json entry;
      for (const json& e : report["nodes"]) {
        if (e["name"] == name) entry = e;
      }
      json answer = {{"node", name}, {"frame", frame}, {"entry", entry}, {"entries", report["nodes"]}};
      const graph::DataPtr data = evaluator.result_of(name, frame);
      if (skeleton_node) {
        const graph::DataPtr skeleton_data = evaluator.result_of(skeleton_node->name, frame);
        if (skeleton_data && skeleton_data->kind() == graph::DataKind::kSkeleton) {
          answer["skeleton"] = skeleton_arrays(static_cast<const graph::SkeletonData&>(*skeleton_data).skeleton());
          answer["skeleton_node"] = skeleton_node->name;
        }
      }
      if (grow_node && points_node) {
        const graph::DataPtr grown = evaluator.result_of(grow_node->name, frame), points = evaluator.result_of(points_node->name, frame);
        if (grown && points && grown->kind() == graph::DataKind::kSkeleton && points->kind() == graph::DataKind::kPoints) {
          answer["points"] = points_arrays(static_cast<const graph::PointsData&>(*points).points(),
                                           static_cast<const graph::SkeletonData&>(*grown).skeleton(), node_kill_distance(report, *grow_node));
          answer["points"]["node"] = points_node->name;
          answer["points"]["grow_node"] = grow_node->name;
        }
      }
      if (data && data->kind() == graph::DataKind::kMesh) {
        answer["mesh"] = mesh_arrays(static_cast<const graph::MeshData&>(*data).mesh());
      } else if (data && data->kind() == graph::DataKind::kInstances) {
        answer["mesh"] = mesh_arrays(static_cast<const graph::InstancesData&>(*data).flattened()->mesh());
      }
      return answer;
    });
  }

  // {node, frame?}: renders a rop_preview (Embree) or rop_povray node at the current parameters
  // into a temporary folder inside $OUT, and answers the image as a PNG data URL (POV-Ray's EXR
  // tone-mapped to PNG as `scatree` writes its PNGs).
  json render(const json& body) {
    const std::string name = string_field(body, "node");
    return exclusive([&](graph::Graph& g) {
      graph::GraphNode* node = g.find(name);
      if (!node) throw GraphError("studio request: no node named '" + graph::shortened(name) + "'" + graph::did_you_mean(name, g.node_names()));
      if (node->type != "rop_preview" && node->type != "rop_povray") {
        throw GraphError("studio request: '" + name + "' (" + node->type + ") is not a rop_preview or rop_povray node");
      }
      const int frame = frame_of(body, g);
      const fs::path folder = session_folder() / ("render_" + std::to_string(++renders_));
      fs::create_directories(folder);
      const fs::path image = folder / (name + (node->type == "rop_povray" ? ".exr" : ".png"));
      node->params["path"] = image.string();
      graph::RunOptions options;
      options.outputs = {name};
      options.frames = {frame};
      options.cache_folder = cache_;
      options.force = true;
      graph::Evaluator evaluator(g, options);
      evaluator.plan();
      json report = evaluator.run();
      fs::path png = image;
      if (image.extension() == ".exr") {
        png.replace_extension(".png");
        render::write_png(png, render::read_exr(image));
      }
      const render::Image picture = render::read_png(png);
      json entry;
      for (const json& e : report["nodes"]) {
        if (e["name"] == name) entry = e;
      }
      return json{{"node", name}, {"frame", frame}, {"entry", entry}, {"entries", report["nodes"]}, {"width", picture.width},
                  {"height", picture.height}, {"image", png_data_url(png)}};
    });
  }

  // {}: draws a new tree as `scatree random` does (one tree of a batch, with its redraws and its
  // preview as the thumbnail), keeps it in the session's gallery and opens it.
  json randomize(const json&) {
    json item = exclusive([&](graph::Graph&) {
      const int index = ++draws_;
      cli::RandomSettings settings;
      settings.count = 1;
      settings.seed = random_seed_ + index;
      settings.out = session_folder() / ("random_" + std::to_string(index));
      settings.width = 240;
      settings.height = 180;
      settings.max_redraws = 2;
      cli::run_random_batch(settings);
      const fs::path graph_file = settings.out / "tree_0001.json";
      return json{{"seed", settings.seed}, {"path", graph_file.string()}, {"thumbnail", png_data_url(settings.out / "tree_0001.png")}};
    });
    std::lock_guard<std::mutex> lock(state_mutex_);
    item["id"] = static_cast<int>(gallery_.size()) + 1;
    gallery_.push_back(item);
    open_file(item["path"].get<std::string>(), {});
    current_ = item["id"];
    return item;
  }

  // {id}: opens a tree of the gallery (0: the graph `serve` was started on) as the current graph;
  // its edits start afresh.
  json open(const json& body) {
    if (!body.is_object() || !body.contains("id") || !body["id"].is_number_integer()) throw GraphError("studio request: expected \"id\" as a whole number");
    const int id = body["id"].get<int>();
    std::lock_guard<std::mutex> cook_lock(cook_mutex_);
    std::lock_guard<std::mutex> lock(state_mutex_);
    if (id == 0) {
      open_file(served_path_, served_sets_);
    } else {
      if (id < 0 || id > static_cast<int>(gallery_.size())) throw GraphError("studio request: no tree " + std::to_string(id) + " in the gallery");
      open_file(gallery_[id - 1]["path"].get<std::string>(), {});
    }
    current_ = id;
    return {{"ok", true}, {"id", id}, {"path", display_path_}};
  }

  // {path?}: writes the graph, edits applied, as 2-space JSON (the scenes' own formatting, so an
  // unedited graph is written byte for byte as read). `path` ("name.json", "sub/name.json" or
  // "$OUT/name.json") saves a copy inside the graph's folder or $OUT instead.
  json save(const json& body) {
    fs::path target = path_;
    if (body.contains("path")) target = confined(string_field(body, "path"));
    std::string bytes;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      bytes = file_.dump(2) + "\n";
    }
    std::lock_guard<std::mutex> cook_lock(cook_mutex_);  // no evaluator holds the graph file as an input
    clear_cancellation();
    write_file_atomically(target, bytes);
    log_info("wrote " + target.string());
    return {{"ok", true}, {"path", target.string()}, {"bytes", bytes.size()}};
  }

 private:
  graph::Graph build(const std::string& path, const std::vector<std::string>& sets) const {
    graph::Graph g = graph::parse_graph_file(path);
    for (const std::string& var : vars_) graph::apply_var(g, var);
    for (const std::string& set : sets) graph::apply_set(g, set);
    graph::check_graph(g);
    graph::RunOptions every_node;
    every_node.every_node = true;
    graph::Evaluator plan_only(g, every_node);  // resolves every parameter: range and expression errors
    plan_only.plan();
    return g;
  }

  // Makes `path` the graph being edited, with `sets` applied (the parse errors, with file and line,
  // come from here). The caller holds state_mutex_, or is the constructor.
  void open_file(const std::string& path, const std::vector<std::string>& sets) {
    graph::Graph g = build(path, sets);
    ordered_json file = ordered_json::parse(io::read_input_file(fs::absolute(path)));
    graph_ = std::move(g);
    file_ = std::move(file);
    path_ = fs::absolute(path).lexically_normal();
    display_path_ = path;
    sets_.clear();
    for (const std::string& set : sets) record(set);
    sets_ = sets;
    if (served_path_.empty()) {
      served_path_ = path;
      served_sets_ = sets;
    }
  }

  // Runs `work` on a copy of the graph as the one cook of the moment. A newer request cancels it
  // while it runs (Superseded, 409), or drops it before it starts.
  template <class Work>
  json exclusive(Work&& work) {
    const std::uint64_t ticket = ++newest_cook_;
    {
      std::lock_guard<std::mutex> lock(running_mutex_);
      if (running_) cancel_work();
    }
    std::unique_lock<std::mutex> cook_lock(cook_mutex_);
    if (ticket != newest_cook_.load()) throw Superseded("a newer cook request replaced this one", false, false);
    {
      std::lock_guard<std::mutex> lock(running_mutex_);
      clear_cancellation();
      running_ = true;
    }
    auto finish = [&] {
      std::lock_guard<std::mutex> lock(running_mutex_);
      running_ = false;
      clear_cancellation();
    };
    const auto start = std::chrono::steady_clock::now();
    graph::Graph g;
    {
      std::lock_guard<std::mutex> lock(state_mutex_);
      g = graph_;
    }
    json answer;
    try {
      answer = work(g);
    } catch (const Interrupted&) {
      finish();
      if (process_signalled()) throw;
      throw Superseded("cancelled: a newer cook request stopped this one", true, true);
    } catch (...) {
      finish();
      throw;
    }
    finish();
    if (ticket != newest_cook_.load()) throw Superseded("cancelled: a newer cook request came while this one ran", true, false);
    answer["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return answer;
  }

  static int frame_of(const json& body, const graph::Graph& g) {
    if (!body.contains("frame")) return g.frame_start;
    if (!body["frame"].is_number_integer()) throw GraphError("studio request: \"frame\" must be a whole number");
    return body["frame"].get<int>();
  }

  // The growth node's kill distance as it grew with: its report gives each cloud's, and a cloud
  // whose points carry none grew with the node's. Else the parameter as written, or its default.
  static double node_kill_distance(const json& report, const graph::GraphNode& grow) {
    for (const json& e : report["nodes"]) {
      if (e.value("name", "") != grow.name || !e.contains("output") || !e["output"].contains("clouds")) continue;
      for (const json& cloud : e["output"]["clouds"]) {
        if (cloud.value("kill_distance_from", "") == "sca_grow" && cloud["kill_distance"].is_number()) return cloud["kill_distance"].get<double>();
      }
    }
    if (grow.params.contains("kill_distance") && grow.params["kill_distance"].is_number()) return grow.params["kill_distance"].get<double>();
    for (const auto& spec : grow.spec->params) {
      if (spec.name == "kill_distance" && spec.default_value.is_number()) return spec.default_value.get<double>();
    }
    return 0.0;
  }

  // A temporary folder in $OUT for renders and random draws, made on first use, removed at exit.
  fs::path session_folder() {
    if (session_.empty()) {
      fs::create_directories(out_);
      std::string pattern = (out_ / "studio-XXXXXX").string();
      if (!::mkdtemp(pattern.data())) throw RuntimeError("cannot create a temporary folder in " + out_.string());
      session_ = pattern;
    }
    return session_;
  }

  // Copies an applied edit into the file's JSON, as apply_set parsed it.
  void record(const std::string& assignment) {
    const std::size_t dot = assignment.find('.'), equals = assignment.find('=');
    const std::string node = assignment.substr(0, dot), param = assignment.substr(dot + 1, equals - dot - 1);
    if (!file_.is_object() || !file_.contains("nodes")) return;
    file_["nodes"][node]["params"][param] = ordered_json::parse(graph_.find(node)->params[param].dump());
  }

  static std::string string_field(const json& body, const char* key) {
    if (!body.is_object() || !body.contains(key) || !body[key].is_string()) {
      throw GraphError(std::string("studio request: expected \"") + key + "\" as a string");
    }
    return body[key].get<std::string>();
  }

  // A graph file path the page names, inside the graph's folder or $OUT; Forbidden otherwise.
  fs::path confined(const std::string& requested) const {
    if (requested.empty()) throw Forbidden("an empty path");
    for (const char c : requested) {
      if (static_cast<unsigned char>(c) < 0x20 || c == '\\' || c == '%') throw Forbidden("control characters, backslashes and % are refused in paths");
    }
    fs::path root = served_folder_;
    std::string rest = requested;
    if (rest.rfind("$OUT/", 0) == 0) {
      root = out_;
      rest = rest.substr(5);
    }
    const fs::path relative(rest);
    if (relative.is_absolute() || rest.empty()) throw Forbidden("absolute paths are refused: name a file inside the graph's folder or $OUT");
    for (const fs::path& part : relative) {
      if (part == ".." || part == "." || part.empty()) throw Forbidden("'.' and '..' are refused in paths");
    }
    if (relative.extension() != ".json") throw Forbidden("the studio writes graph files (.json) only");
    std::error_code ec;
    if (!fs::is_directory(fs::symlink_status(root, ec)) && !fs::is_directory(root, ec)) throw Forbidden(root.string() + " is not a folder");
    if (const std::string link = link_below(root, relative); !link.empty()) throw Forbidden(link);
    return root / relative;
  }

  fs::path path_;
  std::string display_path_;
  std::string served_path_;  // the graph `serve` was started on, and its --set edits
  std::vector<std::string> served_sets_;
  fs::path served_folder_;  // with $OUT, where Save as may write
  fs::path session_;
  json gallery_ = json::array();
  int current_ = 0;  // 0: the served graph; else a gallery id
  int renders_ = 0, draws_ = 0;
  long long random_seed_ = 1;
  std::mutex running_mutex_;
  bool running_ = false;
  std::vector<std::string> vars_;
  std::vector<std::string> sets_;  // the edits, as --set assignments, one per parameter
  ordered_json file_;
  graph::Graph graph_;
  fs::path out_;
  fs::path cache_;
  bool temporary_cache_ = false;
  std::mutex state_mutex_;
  std::mutex cook_mutex_;
  std::atomic<std::uint64_t> newest_cook_{0};
};

void send_json(httplib::Response& response, int status, const json& body) {
  response.status = status;
  response.set_content(body.dump(), kJson);
}

}  // namespace

void serve(const ServeOptions& options) {
  Studio studio(options);
  const std::string token = random_token();
  const fs::path web = SCATREE_STUDIO_WEB_DIR;
  const fs::path three = SCATREE_THREE_DIR;

  httplib::Server server;
  server.set_payload_max_length(kMaxRequestBytes);
  const int port = options.port == 0 ? server.bind_to_any_port(options.host)
                   : server.bind_to_port(options.host, options.port) ? options.port : -1;
  if (port < 0) {
    throw RuntimeError("command line (--host " + options.host + " --port " + std::to_string(options.port) +
                       "): cannot listen there (the port is in use, or the address is not this machine's)");
  }
  const std::string suffix = ":" + std::to_string(port);
  const std::vector<std::string> hosts = {"127.0.0.1" + suffix, "localhost" + suffix, options.host + suffix};
  const std::string cookie = "scatree_token_" + std::to_string(port);

  // Every request passes here first: the raw target for traversal, then Host, Origin and token.
  server.set_pre_routing_handler([&](const httplib::Request& request, httplib::Response& response) {
    std::string why;
    const std::string target = lower(request.target);
    const std::string host = request.get_header_value("Host");
    if (target.find("..") != std::string::npos || target.find("%2e") != std::string::npos || target.find("%2f") != std::string::npos ||
        target.find("%5c") != std::string::npos || target.find('\\') != std::string::npos || target.rfind("//", 0) == 0 ||
        request.path.find("..") != std::string::npos) {
      why = "path traversal refused";
    } else if (std::find(hosts.begin(), hosts.end(), host) == hosts.end()) {
      why = "Host '" + host + "' is not this server's";
    } else if (request.has_header("Origin") &&
               std::find_if(hosts.begin(), hosts.end(), [&](const std::string& h) { return request.get_header_value("Origin") == "http://" + h; }) ==
                   hosts.end()) {
      why = "Origin '" + request.get_header_value("Origin") + "' is not this server's";
    } else {
      const std::string given = request.has_param("token") ? request.get_param_value("token")
                              : request.has_header("X-Scatree-Token") ? request.get_header_value("X-Scatree-Token")
                              : cookie_value(request.get_header_value("Cookie"), cookie);
      if (!same_token(given, token)) why = "a missing or wrong token: open the URL that `scatree serve` printed";
    }
    if (why.empty()) return httplib::Server::HandlerResponse::Unhandled;
    send_json(response, 403, {{"error", why}});
    return httplib::Server::HandlerResponse::Handled;
  });

  // The page's files must be real files in web/ (no link out of it); three.js is named by the
  // server alone, and Debian links its build/ files to the package's top folder.
  auto send_file = [](httplib::Response& response, const fs::path& path, bool follow_links = false) {
    std::error_code ec;
    if (!fs::is_regular_file(follow_links ? fs::status(path, ec) : fs::symlink_status(path, ec))) {
      send_json(response, 403, {{"error", "not a regular file"}});
      return;
    }
    response.set_header("Cache-Control", "no-cache");
    response.set_content(io::read_input_file(path), content_type(path));
  };
  server.Get("/", [&](const httplib::Request&, httplib::Response& response) {
    // The page's ES modules then carry the token as a cookie. SameSite=Strict keeps other sites'
    // pages from sending it; a page from another port of this machine is the same site, and the
    // Origin check stops its requests.
    response.set_header("Set-Cookie", cookie + "=" + token + "; Path=/; HttpOnly; SameSite=Strict");
    send_file(response, web / "index.html");
  });
  server.Get(R"(/studio/([a-z_]+\.(?:js|css|html)))", [&](const httplib::Request& request, httplib::Response& response) {
    send_file(response, web / request.matches[1].str());
  });
  for (const char* file : {"build/three.module.js", "examples/jsm/controls/OrbitControls.js"}) {
    const fs::path path = three / file;
    server.Get(std::string("/three/") + file, [&send_file, path](const httplib::Request&, httplib::Response& response) {
      send_file(response, path, true);
    });
  }

  // The API: JSON in, JSON out; a graph error is a 400 with the CLI's text.
  using Action = std::function<json(const json&)>;
  auto api = [&](const Action& action) {
    return [action](const httplib::Request& request, httplib::Response& response) {
      try {
        json body = request.body.empty() ? json::object() : json::parse(request.body, nullptr, false);
        if (body.is_discarded()) throw GraphError("studio request: the body is not JSON");
        send_json(response, 200, action(body));
      } catch (const Forbidden& e) {
        send_json(response, 403, {{"error", e.what()}});
      } catch (const Superseded& e) {
        send_json(response, 409, {{"error", e.what()}, {"superseded", true}, {"cancelled", e.was_running}, {"stopped_early", e.stopped_early}});
      } catch (const graph::NodeError& e) {
        // A cook that failed: where, for the page to show it at the node and the parameter.
        send_json(response, 400, {{"error", e.what()}, {"node", e.node()}, {"param", e.param()}});
      } catch (const GraphError& e) {
        send_json(response, 400, {{"error", e.what()}});
      } catch (const std::exception& e) {
        send_json(response, 500, {{"error", e.what()}});
      }
    };
  };
  server.Get("/api/graph", api([&](const json&) { return studio.graph_json(); }));
  server.Post("/api/set", api([&](const json& body) { return studio.set(body); }));
  server.Post("/api/cook", api([&](const json& body) { return studio.cook(body); }));
  server.Post("/api/save", api([&](const json& body) { return studio.save(body); }));
  server.Post("/api/render", api([&](const json& body) { return studio.render(body); }));
  server.Post("/api/random", api([&](const json& body) { return studio.randomize(body); }));
  server.Post("/api/open", api([&](const json& body) { return studio.open(body); }));

  std::cout << "http://" << (options.host == "0.0.0.0" ? "127.0.0.1" : options.host) << suffix << "/?token=" << token << std::endl;

  std::atomic<bool> done{false};
  std::thread watcher([&] {
    while (!done.load() && !process_signalled()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    server.stop();
  });
  server.listen_after_bind();
  done = true;
  watcher.join();
}

}  // namespace scatree::studio
