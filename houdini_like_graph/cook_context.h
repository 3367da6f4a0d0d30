// What a node's cook function sees: its resolved parameters, its cooked inputs, and a way to
// report files and fail with context. Nodes read parameters by name at the point of use.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/math.h"
#include "core/random.h"
#include "houdini_like_graph/data.h"

namespace scatree::graph {

struct NodeSpec;

// Budgets from the command line that no graph may exceed.
struct Limits {
  std::uint64_t max_voxels = 1'200'000'000ULL;  // per grid (--max-voxels); a tube level set's peak is about 14 bytes a voxel
  std::uint64_t max_points = 100'000'000ULL;    // per point cloud, after merging and spawning (--max-points)
  std::uint64_t max_nodes = 50'000'000ULL;      // per grown skeleton (--max-nodes)
};

// What a whole run shares with the nodes it cooks: the graph's frame range and content hash, and
// the work output nodes hand back to run beside the cooks (renders, --jobs at a time)
// and the groups of files they finish with (contact sheets).
struct RunShared {
  int frame_start = 1, frame_end = 1;  // the graph's "frames", whatever --frame asks for
  std::string graph_hash;              // hex content hash of the graph file
  bool renders = true;                 // deferred jobs will run (not --stage cook or sheets)
  bool force = false;                  // --force: render frames that are up to date too
  // Resources the deferred work shares (a render include), by key; released, and their files
  // removed, once the deferred work is done or the run ends.
  std::map<std::string, std::shared_ptr<void>> held;
  // Set by a run that renders (`renders`): takes deferred work (label, job), which starts while
  // later frames still cook.
  std::function<void(std::string, std::function<void()>)> submit;
  struct Group {
    std::vector<std::filesystem::path> files;
    // Returns the files it wrote (for the report).
    std::function<std::vector<std::filesystem::path>(const std::vector<std::filesystem::path>&)> finish;
  };
  std::map<std::string, Group> groups;  // by key, in key order
  std::size_t frames_left = 0;  // frames out of date that this run does not render (--stage cook)
  // Work that ends the run once every frame has cooked (a stage that gathers every frame), by
  // key; each returns the files it wrote. Runs in every stage that cooked the node.
  std::map<std::string, std::function<std::vector<std::filesystem::path>()>> finishers;
};

class CookContext {
 public:
  CookContext(const NodeSpec& spec, std::string node, int frame, const nlohmann::json& params,
              std::vector<DataPtr> inputs, Where where, Limits limits = {});

  // The node's name, for messages; a result that depends on it must declare kUsesName.
  const std::string& node() const { return node_; }
  const Limits& limits() const { return limits_; }
  int frame() const;  // needs kUsesFrame

  double number(const std::string& name) const;
  long long integer(const std::string& name) const;
  bool flag(const std::string& name) const;
  std::string text(const std::string& name) const;
  Vec3d vec3(const std::string& name) const;
  std::array<double, 2> vec2(const std::string& name) const;
  std::filesystem::path path(const std::string& name) const;

  // Cooked inputs, in port order (only those the node selected, for `switch`).
  std::size_t input_count() const { return inputs_.size(); }
  const DataPtr& input(std::size_t index) const;
  template <class T>
  const T& input_as(std::size_t index) const {
    return dynamic_cast<const T&>(*input(index));
  }

  // A random stream keyed by the node's `seed` parameter, its name and a purpose (kUsesName).
  RandomStream random(const std::string& purpose) const;

  // Output nodes list what they wrote, for the report.
  void wrote(const std::filesystem::path& file) { files_.push_back(file); }
  const std::vector<std::filesystem::path>& files() const { return files_; }

  // The run's shared state; a context made outside a run (tests) has its own.
  void share(RunShared* shared) { shared_ = shared; }
  int frame_start() const;                // needs kUsesFrameRange
  int frame_end() const;                  // needs kUsesFrameRange
  const std::string& graph_hash() const;  // needs kUsesGraphHash
  // The union of the inputs' bounds over every frame of the graph's range; false when nothing has
  // any. Only for a node whose NodeSpec::range_inputs holds for its parameters.
  bool range_bounds(Vec3d& lo, Vec3d& hi) const;
  void set_range_bounds(bool valid, const Vec3d& lo, const Vec3d& hi) {
    range_given_ = true, range_valid_ = valid, range_lo_ = lo, range_hi_ = hi;
  }
  // Whether this run carries out deferred work: a cook-only or sheets-only run drops it.
  bool renders() const { return shared_->renders; }
  // Whether outputs that are up to date are made again (--force).
  bool force() const { return shared_->force; }
  // The shared resource `key`, made by `make` the first time it is asked for in a run.
  std::shared_ptr<void> hold(const std::string& key, const std::function<std::shared_ptr<void>()>& make) {
    auto& slot = shared_->held[key];
    if (!slot) slot = make();
    return slot;
  }
  // `finish` runs once after every frame has cooked (the first registration of `key` wins).
  void at_end(const std::string& key, std::function<std::vector<std::filesystem::path>()> finish) {
    shared_->finishers.emplace(key, std::move(finish));
  }
  // A frame out of date that this run leaves to the render stage.
  void leave_for_render() { ++shared_->frames_left; }
  // Work to run after this cook (a render), --jobs at a time beside other deferred work and the
  // cooks of later frames; the run ends once all of it is done. Only when renders() is true.
  void defer(std::string label, std::function<void()> job) { shared_->submit(std::move(label), std::move(job)); }
  // Adds `file` to group `key`; after the deferred work, `finish` runs once with all of them and
  // returns the files it wrote.
  void collect(const std::string& key, std::filesystem::path file,
               std::function<std::vector<std::filesystem::path>(const std::vector<std::filesystem::path>&)> finish) {
    auto& group = shared_->groups[key];
    group.files.push_back(std::move(file));
    group.finish = std::move(finish);
  }
  const Where& where() const { return where_; }

  // Throws RuntimeError with file, line, node, type and (optionally) parameter.
  [[noreturn]] void fail(const std::string& message, const std::string& param = {}) const;

 private:
  const nlohmann::json& get(const std::string& name) const;
  void require(unsigned use, const char* what) const;

  const NodeSpec& spec_;
  std::string node_;
  int frame_;
  const nlohmann::json& params_;
  std::vector<DataPtr> inputs_;
  Where where_;
  Limits limits_;
  std::vector<std::filesystem::path> files_;
  RunShared own_;
  RunShared* shared_ = &own_;
  bool range_given_ = false, range_valid_ = false;
  Vec3d range_lo_{0.0}, range_hi_{0.0};
};

// A node's cook failed: raised through CookContext::fail, or any error of a cook, which the
// evaluator gives its node's prefix. Its message is complete (the CLI prints it as it is); node
// and param say where, for the studio to show it there (param empty where no one parameter is
// to blame).
class NodeError : public RuntimeError {
 public:
  NodeError(const std::string& message, std::string node, std::string param)
      : RuntimeError(message), node_(std::move(node)), param_(std::move(param)) {}
  const std::string& node() const { return node_; }
  const std::string& param() const { return param_; }

 private:
  std::string node_, param_;
};

}  // namespace scatree::graph
