#include "cli/random_batch.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "io/input.h"
#include "core/log.h"
#include "core/random.h"
#include "houdini_like_graph/evaluator.h"
#include "houdini_like_graph/graph.h"
#include "render/image.h"
#include "render/leaves.h"
#include "render/povray.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace scatree::cli {
namespace {

// A tree has stalled when fewer than this share of its attraction points died: its growth ran
// out of reach of the rest of its clouds (the seed thesis's failure case).
constexpr double kReachedEnough = 0.6;

double round_to(double value, double step) { return std::round(value / step) * step; }

json vec3(double x, double y, double z) { return json::array({round_to(x, 1e-3), round_to(y, 1e-3), round_to(z, 1e-3)}); }

std::string hex_colour(double h, double s, double v) {
  // HSV to sRGB, h in turns.
  h = h - std::floor(h);
  const double c = v * s, x = c * (1 - std::fabs(std::fmod(h * 6, 2.0) - 1)), m = v - c;
  double r = 0, g = 0, b = 0;
  const int sector = static_cast<int>(h * 6) % 6;
  switch (sector) {
    case 0: r = c, g = x; break;
    case 1: r = x, g = c; break;
    case 2: g = c, b = x; break;
    case 3: g = x, b = c; break;
    case 4: r = x, b = c; break;
    default: r = c, b = x; break;
  }
  char buffer[16];
  std::snprintf(buffer, sizeof(buffer), "#%02x%02x%02x", static_cast<int>(std::lround((r + m) * 255)),
                static_cast<int>(std::lround((g + m) * 255)), static_cast<int>(std::lround((b + m) * 255)));
  return buffer;
}

template <class T>
const T& pick(RandomStream& random, const std::vector<T>& options) {
  return options[random.uniform_int(options.size())];
}

// Draws one tree's graph. Every number comes from `random`; the graph names its own seed, so it
// reproduces the tree without the batch.
json draw_graph(RandomStream& random, const std::string& name, const std::string& style, const RandomSettings& settings,
                json& drawn) {
  const bool self_generating = style == "self-generating";
  const long long seed = static_cast<long long>(random.uniform_int(2147483647));
  json nodes = json::object();
  json clouds = json::array();
  drawn = json::object();
  drawn["style"] = style;

  const int cloud_count = self_generating ? 1 : 1 + static_cast<int>(random.uniform_int(4));
  std::vector<std::string> point_nodes;
  for (int k = 0; k < cloud_count; ++k) {
    const std::string shape = self_generating ? "sphere" : pick(random, std::vector<std::string>{"sphere", "sphere", "box", "cone", "torus"});
    const double size = self_generating ? random.uniform(0.35, 0.6) : random.uniform(0.5, 1.2);
    const double spread = k == 0 ? 0.3 : 1.4;
    const double x = random.uniform(-spread, spread), z = random.uniform(-spread, spread);
    const double y = (k == 0 ? random.uniform(1.6, 2.6) : random.uniform(1.2, 3.6)) + size * 0.3;
    json primitive;
    if (shape == "sphere") {
      primitive = {{"type", "sphere"}, {"params", {{"center", vec3(x, y, z)}, {"radius", round_to(size, 1e-3)}}}};
    } else if (shape == "box") {
      primitive = {{"type", "box"},
                   {"params", {{"center", vec3(x, y, z)}, {"size", vec3(size * random.uniform(1.2, 2.2), size * random.uniform(0.8, 1.6), size * random.uniform(1.2, 2.2))}}}};
    } else if (shape == "cone") {
      primitive = {{"type", "cone"},
                   {"params", {{"center", vec3(x, y - size, z)}, {"radius", round_to(size, 1e-3)}, {"height", round_to(size * random.uniform(1.5, 2.5), 1e-3)}}}};
    } else {
      primitive = {{"type", "torus"},
                   {"params", {{"center", vec3(x, y, z)}, {"major_radius", round_to(size, 1e-3)}, {"minor_radius", round_to(size * random.uniform(0.3, 0.5), 1e-3)}}}};
    }
    primitive["params"]["voxel_size"] = 0.05;
    const std::string cloud = "cloud" + std::to_string(k);
    nodes[cloud] = primitive;
    const double influence = random.uniform(0.25, 0.6);
    const double kill = influence * random.uniform(0.1, 0.25);
    const int points = self_generating ? static_cast<int>(random.uniform(600, 1500)) : static_cast<int>(random.uniform(2500, 8000));
    const double leaf_chance = random.uniform(0.2, 0.5);
    nodes["points" + std::to_string(k)] = {
        {"type", "scatter"},
        {"inputs", json::array({cloud})},
        {"params",
         {{"count", "rint(" + std::to_string(points) + "*$DETAIL)"}, {"seed", "$SEED"}, {"influence_radius", round_to(influence, 1e-3)},
          {"kill_distance", round_to(kill, 1e-3)}, {"leaf_chance", round_to(leaf_chance, 1e-3)}, {"cloud", k}}}};
    point_nodes.push_back("points" + std::to_string(k));
    clouds.push_back({{"shape", shape}, {"params", primitive["params"]}, {"influence_radius", round_to(influence, 1e-3)},
                      {"kill_distance", round_to(kill, 1e-3)}, {"points", points}, {"leaf_chance", round_to(leaf_chance, 1e-3)}});
  }
  drawn["clouds"] = clouds;
  std::string attractors = point_nodes.front();
  if (point_nodes.size() > 1) {
    nodes["attractors"] = {{"type", "merge"}, {"inputs", point_nodes}};
    attractors = "attractors";
  }

  const double segment = random.uniform(0.03, 0.06);
  json grow = {{"segment_length", round_to(segment, 1e-4)}, {"seed", "$SEED"}, {"max_nodes", 400000}};
  if (random.uniform() < 0.4) grow["segment_length_range"] = json::array({round_to(segment * 0.6, 1e-4), round_to(segment * 1.4, 1e-4)});
  grow["bias"] = vec3(random.uniform(-0.3, 0.3), random.uniform(-0.3, 0.3), random.uniform(-0.3, 0.3));
  if (random.uniform() < 0.35) {
    grow["dynamic_bias_interval"] = 2 + static_cast<int>(random.uniform_int(5));
    grow["dynamic_bias_magnitude"] = round_to(random.uniform(0.3, 1.0), 1e-3);
  }
  grow["trunk_wobble"] = round_to(random.uniform() < 0.5 ? 0.0 : random.uniform(0.1, 0.5), 1e-3);
  if (self_generating) {
    grow["self_generate"] = true;
    grow["max_clouds"] = 3 + static_cast<int>(random.uniform_int(5));
    const double lo = random.uniform(0.6, 1.0);
    grow["cloud_size_range"] = json::array({round_to(lo, 1e-3), round_to(lo + random.uniform(0.2, 0.6), 1e-3)});
    const int points_lo = 400 + static_cast<int>(random.uniform_int(600));
    grow["cloud_points_range"] = json::array({points_lo, points_lo + 200 + static_cast<int>(random.uniform_int(800))});
  }
  nodes["tree"] = {{"type", "sca_grow"}, {"inputs", {{"attractors", attractors}}}, {"params", grow}};
  drawn["growth"] = grow;

  const double tip = random.uniform(0.004, 0.008);
  const double exponent = random.uniform(2.0, 2.8);
  nodes["smooth"] = {{"type", "skeleton_smooth"}, {"inputs", json::array({"tree"})}, {"params", {{"iterations", 3}, {"strength", 0.5}}}};
  nodes["radii"] = {{"type", "pipe_radii"}, {"inputs", json::array({"smooth"})},
                    {"params", {{"tip_radius", round_to(tip, 1e-4)}, {"exponent", round_to(exponent, 1e-3)}}}};

  // Leaves: one or two shapes, and a palette around one hue (mostly greens, some autumn, a few anything).
  // The first eight leaf shapes only: drawing from all of them would give every existing batch
  // seed other leaves (uniform_int(13) instead of uniform_int(8)).
  static const std::vector<std::string> shapes(render::leaf_shape_names().begin(), render::leaf_shape_names().begin() + 8);
  std::string leaf_shapes = pick(random, shapes);
  if (random.uniform() < 0.4) leaf_shapes += ", " + pick(random, shapes);
  const double kind = random.uniform();
  const double hue = kind < 0.65 ? random.uniform(0.2, 0.36) : kind < 0.9 ? random.uniform(0.0, 0.12) : random.uniform(0.0, 1.0);
  std::string palette;
  for (int i = 0; i < 3; ++i) {
    palette += (i ? ", " : "") + hex_colour(hue + random.uniform(-0.03, 0.03), random.uniform(0.5, 0.85), random.uniform(0.3, 0.6));
  }
  const double leaf_size = random.uniform(0.05, 0.1);
  json leaves = {{"shapes", leaf_shapes}, {"size", json::array({round_to(leaf_size, 1e-3), round_to(leaf_size * 1.4, 1e-3)})},
                 {"palette", palette}, {"sun_bias", round_to(random.uniform(0.0, 0.6), 1e-3)}, {"seed", "$SEED"}};
  nodes["leaves"] = {{"type", "leaves"}, {"inputs", json::array({"radii"})}, {"params", leaves}};
  drawn["leaves"] = leaves;
  drawn["pipe"] = {{"tip_radius", round_to(tip, 1e-4)}, {"exponent", round_to(exponent, 1e-3)}};
  // The ten barks of earlier versions, in their order, so every batch seed keeps its bark; the
  // five later looks are for graphs (as with the leaf shapes above).
  static const std::vector<std::string> barks = {"beech", "birch", "cherry", "elder", "ghost", "mossy", "oak", "palm", "pine", "plane"};
  const std::string bark = pick(random, barks);
  drawn["bark"] = bark;

  nodes["preview"] = {{"type", "rop_preview"},
                      {"inputs", {{"skeleton", "radii"}, {"leaves", "leaves"}}},
                      {"params", {{"path", "$OUT/" + name + ".png"}, {"resolution", json::array({settings.width, settings.height})}, {"degrees", 0}}}};
  // The full tree, for a turntable when the artist picks this one: scatree run <name>.json --node turntable
  nodes["tubes"] = {{"type", "vdb_from_skeleton"}, {"inputs", json::array({"radii"})}, {"params", {{"voxel_size", 0.008}}}};
  nodes["mesh"] = {{"type", "convert_vdb"}, {"inputs", {{"volume", "tubes"}, {"skeleton", "radii"}}}, {"params", {{"adaptivity", 0.2}}}};
  nodes["turntable"] = {{"type", "rop_povray"},
                        {"inputs", {{"mesh", "mesh"}, {"leaves", "leaves"}}},
                        {"params", {{"path", "$OUT/" + name + ".$F4.exr"}, {"resolution", json::array({480, 270})}, {"bark", bark}, {"seed", "$SEED"}}}};
  drawn["seed"] = seed;
  return {{"format", "scatree-graph/1"},
          {"doc", "Random tree " + name + " (scatree random, style " + style + "). `scatree run` on this file redraws its preview "
                  "byte for byte; `--node turntable` renders it through POV-Ray with its bark."},
          {"vars", {{"SEED", seed}, {"DETAIL", settings.detail}}},
          {"frames", json::array({1, 24})},
          {"nodes", nodes}};
}

std::string tree_name(int i) {
  char name[32];
  std::snprintf(name, sizeof(name), "tree_%04d", i);
  return name;
}

const json* entry_of(const json& report, const std::string& node) {
  for (const auto& e : report["nodes"]) {
    if (e["name"] == node) return &e;
  }
  return nullptr;
}

}  // namespace

int run_random_batch(const RandomSettings& settings) {
  if (settings.style != "clouds" && settings.style != "self-generating" && settings.style != "mixed") {
    throw GraphError("command line (--style " + settings.style + "): expected clouds, self-generating or mixed");
  }
  const int last = settings.last > 0 ? settings.last : settings.count;
  if (settings.first < 1 || settings.first > last || last > settings.count) {
    throw GraphError("command line (--trees " + std::to_string(settings.first) + "-" + std::to_string(last) +
                     "): expected trees within 1-" + std::to_string(settings.count) + " (--count)");
  }
  fs::create_directories(settings.out);
  int stalled_trees = 0;
  for (int i = settings.first; i <= last && !settings.summarize_only; ++i) {
    throw_if_interrupted();
    const std::string name = tree_name(i);
    const fs::path graph_path = settings.out / (name + ".json");
    json redraws = json::array();
    json info;
    for (int attempt = 0; attempt <= settings.max_redraws; ++attempt) {
      RandomStream random(static_cast<std::uint64_t>(settings.seed), "random/" + name + "/" + std::to_string(attempt));
      std::string style = settings.style;
      if (style == "mixed") style = random.uniform() < 0.6 ? "clouds" : "self-generating";
      json drawn;
      const json graph_json = draw_graph(random, name, style, settings, drawn);
      write_file_atomically(graph_path, graph_json.dump(2) + "\n");

      const auto begin = std::chrono::steady_clock::now();
      graph::Graph graph = graph::parse_graph_file(graph_path);
      graph::apply_var(graph, "OUT=" + settings.out.string());
      graph::check_graph(graph);
      graph::RunOptions options;
      options.frames = {1};
      options.outputs = {"preview"};
      options.jobs = settings.jobs;
      if (!settings.cache.empty()) options.cache_folder = settings.cache;
      graph::Evaluator evaluator(graph, options);
      const json report = evaluator.run();
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();

      const json& grown = (*entry_of(report, "tree"))["output"];
      const double points = grown.value("points", 0.0), killed = grown.value("killed", 0.0);
      const double reached = points > 0 ? killed / points : 0.0;
      info = {{"name", name},
              {"graph", graph_path.filename().string()},
              {"preview", name + ".png"},
              {"batch_seed", settings.seed},
              {"attempt", attempt},
              {"drawn", drawn},
              {"skeleton", (*entry_of(report, "radii"))["output"]},
              {"growth", grown},
              {"reached", reached},
              {"seconds", seconds},
              {"node_seconds", json::object()}};
      for (const auto& e : report["nodes"]) info["node_seconds"][e["name"].get<std::string>()] = e["seconds"];
      const bool stalled = reached < kReachedEnough;
      if (!stalled) break;
      char why[160];
      std::snprintf(why, sizeof(why), "stalled: %.0f%% of the attraction points reached (%s)", reached * 100,
                    grown.value("stop", std::string("?")).c_str());
      redraws.push_back({{"attempt", attempt}, {"reached", reached}, {"why", why}});
      log_info(name + " attempt " + std::to_string(attempt) + " " + why + (attempt < settings.max_redraws ? "; redrawing" : "; keeping it"));
    }
    info["redraws"] = redraws;
    info["stalled"] = info["reached"].get<double>() < kReachedEnough;
    if (info["stalled"].get<bool>()) {
      ++stalled_trees;
      log_warning(name + " still stalls after " + std::to_string(settings.max_redraws) + " redraws; kept, marked stalled in its info file");
    }
    write_file_atomically(settings.out / (name + ".info.json"), info.dump(2) + "\n");
    log_info("random: " + name + " (" + std::to_string(info["skeleton"]["nodes"].get<long long>()) + " nodes, " +
             std::to_string(redraws.size()) + " redraws)");
  }
  if (!settings.summarize_only && (settings.first > 1 || last < settings.count)) return stalled_trees;

  // The summary, from what every tree left on disk: the same whether one process drew them all
  // or a farm's tasks drew them in chunks.
  std::vector<render::Image> images;
  json batch = json::array();
  int stalled_in_batch = 0;
  for (int i = 1; i <= settings.count; ++i) {
    const std::string name = tree_name(i);
    const fs::path info_path = settings.out / (name + ".info.json");
    if (!fs::exists(info_path)) {
      throw RuntimeError(info_path.string() + " is missing: tree " + std::to_string(i) + " of the batch was not drawn (run its chunk)");
    }
    const json info = json::parse(io::read_input_file(info_path));
    stalled_in_batch += info["stalled"].get<bool>();
    batch.push_back({{"name", name}, {"attempts", info["attempt"].get<int>() + 1}, {"stalled", info["stalled"]},
                     {"reached", info["reached"]}, {"nodes", info["skeleton"]["nodes"]}, {"seconds", info["seconds"]}});
    images.push_back(render::read_png(settings.out / (name + ".png")));
  }
  stalled_trees = stalled_in_batch;
  render::write_png(settings.out / "contact.png", render::contact_sheet(images, 0, std::min(320, settings.width)));
  write_file_atomically(settings.out / "batch.json",
                        json({{"seed", settings.seed}, {"style", settings.style}, {"count", settings.count}, {"detail", settings.detail},
                              {"stalled", stalled_trees}, {"trees", batch}})
                                .dump(2) + "\n");
  log_info("wrote " + (settings.out / "contact.png").string());
  return stalled_trees;
}

}  // namespace scatree::cli
