// Cooks a checked graph: plans every node instance the requested outputs need for every frame
// (resolving all parameters first, so graph errors come before any work), keys each instance by
// a content hash of its type, resolved parameters, input files and input hashes, and cooks each
// distinct hash once per run, reusing the on-disk cache when one is given.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/hash.h"
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/data.h"
#include "houdini_like_graph/graph.h"

namespace scatree::graph {

class DiskCache;
class ParamResolver;

// What a run does after cooking, so a farm can split one graph into steps (`scatree farm`).
enum class Stage {
  kAll,     // cook, render, then assemble contact sheets
  kCook,    // cook only: geometry into the cache, no renders, no sheets
  kRender,  // cook (cache hits after a kCook run) and render these frames; no sheets
  kSheets,  // cook and assemble sheets from frames already rendered; no renders
};

struct RunOptions {
  std::vector<int> frames;            // empty: the graph's frame range
  std::vector<std::string> outputs;   // --node; empty: every rop_* node
  std::optional<std::filesystem::path> cache_folder;
  bool every_node = false;            // plan every node, needed or not (`scatree check`)
  int jobs = 1;                       // deferred work (renders) run at once (--jobs)
  bool force = false;                 // render frames that are up to date too (--force)
  Stage stage = Stage::kAll;
  Limits limits;
};

class Evaluator {
 public:
  Evaluator(const Graph& graph, RunOptions options);
  ~Evaluator();

  // Resolves and checks everything; throws GraphError (exit 2) before anything cooks, and
  // RuntimeError for a missing input file.
  void plan();

  // Cooks the planned outputs frame by frame. Returns the report (see README, --report).
  nlohmann::json run();

  const std::vector<int>& frames() const { return frames_; }
  // The report entries of what has cooked so far (also after a failure).
  const nlohmann::json& entries() const { return entries_; }
  // The content hash of a node at a frame (after plan()); for tests and `scatree check`.
  Hash128 hash_of(const std::string& node, int frame);
  // The cooked result of a node at a frame (after run()), if it was kept.
  DataPtr result_of(const std::string& node, int frame) const;

 private:
  struct Instance;
  // Creates the instance of `node` at `frame` and everything upstream of it that it selects,
  // iteratively (a graph may be any size).
  Instance& instantiate(const GraphNode& node, int frame);
  void resolve(Instance& instance);
  // The content key; computes the keys upstream first, iteratively.
  const Hash128& hash(Instance& instance);
  Hash128 hash_one(const Instance& instance) const;
  // Cooks `instance` and whatever upstream the caches do not already hold, iteratively.
  DataPtr cook(Instance& instance);
  bool load_cached(Instance& instance);
  void cook_one(Instance& instance);
  void check_outputs();

  const Graph& graph_;
  RunOptions options_;
  void run_deferred();
  class Deferred;  // the renders, run while the frames cook
  std::unique_ptr<Deferred> deferred_;
  nlohmann::json written_files() const;
  std::vector<std::string> finished_files_;  // written by the groups (contact sheets)
  RunShared shared_;
  std::vector<int> frames_;
  std::vector<const GraphNode*> outputs_;
  std::map<std::pair<std::string, int>, std::unique_ptr<Instance>> instances_;
  std::map<Hash128, DataPtr> results_;
  std::map<Hash128, std::size_t> last_use_;  // index into frames_ of the last frame needing it
  struct RangeBounds {
    bool valid = false;
    Vec3d lo{0.0}, hi{0.0};
  };
  std::map<Hash128, RangeBounds> range_bounds_;  // by the key of a node's range inputs
  RangeBounds bounds_over_range(Instance& instance);
  int range_start_ = 1, range_end_ = 1;
  ProtectedInputs inputs_;  // the graph file and every input file, while this run lives
  std::unique_ptr<ParamResolver> resolver_;
  std::unique_ptr<DiskCache> cache_;
  bool cache_store_warned_ = false;
  nlohmann::json entries_ = nlohmann::json::array();
  bool planned_ = false;
};

}  // namespace scatree::graph
