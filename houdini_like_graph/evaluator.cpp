#include "houdini_like_graph/evaluator.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "core/atomic_file.h"
#include "core/interrupt.h"
#include "core/log.h"
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/disk_cache.h"
#include "houdini_like_graph/limits.h"
#include "houdini_like_graph/resolve.h"
#include "houdini_like_graph/suggest.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace scatree::graph {

struct Evaluator::Instance {
  const GraphNode* node = nullptr;
  int frame = 0;
  json params;
  std::vector<Instance*> inputs;  // the selected connections, in port order
  std::vector<std::size_t> ports;  // the input port of each
  std::vector<Instance*> range_inputs;  // NodeSpec::range_inputs: the same at every frame of the range
  bool resolved = false;
  Hash128 hash;
  bool hashed = false;
};

Evaluator::Evaluator(const Graph& graph, RunOptions options) : graph_(graph), options_(std::move(options)) {
  shared_.frame_start = graph_.frame_start;
  shared_.renders = options_.stage == Stage::kAll || options_.stage == Stage::kRender;
  shared_.force = options_.force;
  shared_.frame_end = graph_.frame_end;
  std::error_code ec;
  if (std::filesystem::is_regular_file(graph_.display_path, ec)) {
    shared_.graph_hash = hash_file(graph_.display_path).hex();
    inputs_.add(graph_.display_path);
  }
}
// Deferred work (renders), --jobs at a time, from the moment the first is handed in: the frames
// that follow cook meanwhile. The first failure stops the rest; finish() waits for what is left.
class Evaluator::Deferred {
 public:
  explicit Deferred(int workers) : workers_(std::max(1, workers)) {}
  ~Deferred() { join(); }
  void submit(std::string label, std::function<void()> job) {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.emplace_back(std::move(label), std::move(job));
    ++submitted_;
    if (threads_.size() < static_cast<std::size_t>(workers_)) threads_.emplace_back([this] { work(); });
    changed_.notify_one();
  }
  bool failed() {
    std::lock_guard<std::mutex> lock(mutex_);
    return static_cast<bool>(failure_);
  }
  // No more work comes: runs what is queued, waits for it, and rethrows the first failure.
  void finish() {
    join();
    if (failure_) std::rethrow_exception(failure_);
  }
  // The run failed while cooking: what is queued is dropped, and what runs is waited for (the
  // caller has cancelled it).
  void abandon() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.clear();
    }
    join();
  }

 private:
  void join() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
    }
    changed_.notify_all();
    for (auto& t : threads_) {
      if (t.joinable()) t.join();
    }
  }
  void work() {
    for (;;) {
      std::pair<std::string, std::function<void()>> job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        changed_.wait(lock, [&] { return failure_ || closed_ || !queue_.empty(); });
        if (failure_ || queue_.empty()) return;
        job = std::move(queue_.front());
        queue_.pop_front();
      }
      try {
        const auto begin = std::chrono::steady_clock::now();
        job.second();
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
        char line[96];
        std::size_t done = 0, submitted = 0;
        {
          std::lock_guard<std::mutex> lock(mutex_);
          done = ++done_, submitted = submitted_;
        }
        std::snprintf(line, sizeof(line), " in %.2f s (%zu of %zu)", seconds, done, submitted);
        log_info(job.first + line);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!failure_) failure_ = std::current_exception();
        changed_.notify_all();
        return;
      }
    }
  }

  const int workers_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::pair<std::string, std::function<void()>>> queue_;
  std::vector<std::thread> threads_;
  std::size_t submitted_ = 0, done_ = 0;
  bool closed_ = false;
  std::exception_ptr failure_;
};

Evaluator::~Evaluator() = default;

void Evaluator::plan() {
  frames_ = options_.frames;
  if (frames_.empty()) {
    for (int f = graph_.frame_start; f <= graph_.frame_end; ++f) frames_.push_back(f);
  }
  if (options_.every_node) {
    for (const GraphNode& node : graph_.nodes) outputs_.push_back(&node);
  } else if (options_.outputs.empty()) {
    bool any_output = false;
    // The render and sheets stages run only the frame renderers: the cook stage has written every
    // other output, and writing them again would rewrite the same files on every farm task.
    const bool renderers_only = options_.stage == Stage::kRender || options_.stage == Stage::kSheets;
    for (const GraphNode& node : graph_.nodes) {
      if (!node.spec->is_output()) continue;
      any_output = true;
      if (!renderers_only || node.spec->renders_frames) outputs_.push_back(&node);
    }
    if (!any_output) {
      throw GraphError(graph_.display_path +
                       ": the graph has no output (rop_*) nodes; name the nodes to cook with --node");
    }
  } else {
    for (const std::string& name : options_.outputs) {
      const GraphNode* node = graph_.find(name);
      if (!node) {
        throw GraphError("command line (--node " + shortened(name) + "): no node named '" + shortened(name) + "'" +
                         did_you_mean(name, graph_.node_names()));
      }
      outputs_.push_back(node);
    }
  }

  const int frame_start = graph_.has_frames ? graph_.frame_start : frames_.front();
  const int frame_end = graph_.has_frames ? graph_.frame_end : frames_.back();
  resolver_ = std::make_unique<ParamResolver>(graph_, frame_start, frame_end);
  range_start_ = frame_start, range_end_ = frame_end;
  for (int frame : frames_) {
    for (const GraphNode* node : outputs_) instantiate(*node, frame);
  }
  check_outputs();

  // Content keys (this reads the input files), and the last frame that needs each result, so
  // memory is released as frames finish.
  for (std::size_t f = 0; f < frames_.size(); ++f) {
    std::set<const Instance*> seen;
    for (const GraphNode* node : outputs_) {
      std::vector<Instance*> stack = {instances_.at({node->name, frames_[f]}).get()};
      while (!stack.empty()) {
        Instance* instance = stack.back();
        stack.pop_back();
        if (!seen.insert(instance).second) continue;
        last_use_[hash(*instance)] = f;
        stack.insert(stack.end(), instance->inputs.begin(), instance->inputs.end());
      }
    }
  }
  if (options_.cache_folder) cache_ = std::make_unique<DiskCache>(*options_.cache_folder);
  planned_ = true;
}

void Evaluator::check_outputs() {
  // Output files: never onto an input, however the path is spelled (compared by device and
  // inode), and never two nodes onto one file.
  for (const auto& [key, instance] : instances_) {
    for (const ParamSpec& spec : instance->node->spec->params) {
      if (spec.type == ParamType::kInputFile) inputs_.add(instance->params[spec.name].get<std::string>());
    }
  }
  std::map<std::pair<std::string, int>, std::string> writers;
  for (const auto& [key, instance] : instances_) {
    for (const ParamSpec& spec : instance->node->spec->params) {
      if (spec.type != ParamType::kOutputFile) continue;
      const std::string path = instance->params[spec.name].get<std::string>();
      const Where where = graph_.where(*instance->node, spec.name);
      if (is_protected_input(path)) {
        throw GraphError(where.prefix() + "would overwrite the input file " + path + "; inputs are never touched");
      }
      if (const std::string problem = output_problem(path); !problem.empty()) {
        throw GraphError(where.prefix() + "refusing to write " + path + ": " + problem);
      }
      auto [it, added] = writers.emplace(std::make_pair(path, instance->frame), instance->node->name);
      if (!added && it->second != instance->node->name) {
        throw GraphError(where.prefix() + "node '" + it->second + "' writes " + path + " too");
      }
    }
  }
}

Evaluator::Instance& Evaluator::instantiate(const GraphNode& root, int frame) {
  auto placeholder = [&](const GraphNode& node, int frame) -> Instance& {
    auto& slot = instances_[{node.name, frame}];
    if (!slot) {
      if (instances_.size() > kMaxInstances) {
        throw GraphError(graph_.display_path + ": " + std::to_string(graph_.nodes.size()) + " nodes over " +
                         std::to_string(frames_.size()) + " frames make more than " + std::to_string(kMaxInstances) +
                         " node instances; cook fewer frames at a time (--frames)");
      }
      slot = std::make_unique<Instance>();
      slot->node = &node;
      slot->frame = frame;
    }
    return *slot;
  };
  Instance& top = placeholder(root, frame);
  std::vector<Instance*> stack = {&top};
  while (!stack.empty()) {
    Instance& instance = *stack.back();
    stack.pop_back();
    if (instance.resolved) continue;
    resolve(instance);
    const GraphNode& node = *instance.node;
    std::vector<std::size_t> selected;
    if (node.spec->select_inputs) {
      try {
        selected = node.spec->select_inputs(instance.params, node.inputs.size());
      } catch (const std::invalid_argument& e) {
        throw GraphError(graph_.where(node).prefix() + e.what());
      }
    } else {
      for (std::size_t i = 0; i < node.inputs.size(); ++i) selected.push_back(i);
    }
    for (std::size_t i : selected) {
      Instance& input = placeholder(*graph_.find(node.inputs[i].upstream), instance.frame);
      instance.inputs.push_back(&input);
      instance.ports.push_back(node.inputs[i].port);
      if (!input.resolved) stack.push_back(&input);
    }
    if (node.spec->range_inputs && node.spec->range_inputs(instance.params)) {
      for (int g = range_start_; g <= range_end_; ++g) {
        for (std::size_t i : selected) {
          Instance& input = placeholder(*graph_.find(node.inputs[i].upstream), g);
          instance.range_inputs.push_back(&input);
          if (!input.resolved) stack.push_back(&input);
        }
      }
    }
  }
  return top;
}

void Evaluator::resolve(Instance& instance) {
  const GraphNode& node = *instance.node;
  instance.params = resolver_->resolve_node(node, instance.frame);
  if (node.spec->check_params) {
    try {
      node.spec->check_params(instance.params);
    } catch (const ParamProblem& e) {
      throw GraphError(graph_.where(node, e.param).prefix() + e.what());
    }
  }
  instance.resolved = true;
}

Hash128 Evaluator::hash_one(const Instance& instance) const {
  // The key holds everything that can change the result, and nothing else: the type and its
  // revision, the resolved parameters (input files by extension and content, not by path), the
  // inputs' keys, and the context the type declares it reads.
  const NodeSpec& spec = *instance.node->spec;
  Hasher hasher;
  hasher.add(std::string_view("scatree-node/2")).add(spec.type).add(static_cast<std::uint64_t>(spec.version));
  json params = instance.params;
  for (const ParamSpec& param : spec.params) {
    if (param.type != ParamType::kInputFile) continue;
    const std::string path = instance.params[param.name].get<std::string>();
    std::string extension = fs::path(path).extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    params[param.name] = extension;
    try {
      hasher.add(hash_file(path));
    } catch (const Error& e) {
      throw NodeError(graph_.where(*instance.node, param.name).prefix() + e.what(), instance.node->name, param.name);
    }
  }
  hasher.add(params.dump());
  const unsigned uses = spec.uses_with(params);
  hasher.add(static_cast<std::uint64_t>(uses));
  if (uses & kUsesName) hasher.add(instance.node->name);
  if (uses & kUsesFrame) hasher.add(static_cast<std::uint64_t>(static_cast<std::int64_t>(instance.frame)));
  if (uses & kUsesFrameRange) {
    hasher.add(static_cast<std::uint64_t>(static_cast<std::int64_t>(shared_.frame_start)));
    hasher.add(static_cast<std::uint64_t>(static_cast<std::int64_t>(shared_.frame_end)));
  }
  if (uses & kUsesGraphHash) hasher.add(shared_.graph_hash);
  for (const Instance* input : instance.inputs) hasher.add(input->hash);
  if (!instance.range_inputs.empty()) {
    hasher.add(std::string_view("range inputs"));
    for (const Instance* input : instance.range_inputs) hasher.add(input->hash);
  }
  return hasher.digest();
}

const Hash128& Evaluator::hash(Instance& root) {
  std::vector<Instance*> stack = {&root};
  while (!stack.empty()) {
    Instance* instance = stack.back();
    if (instance->hashed) {
      stack.pop_back();
      continue;
    }
    bool ready = true;
    for (const auto* list : {&instance->inputs, &instance->range_inputs}) {
      for (Instance* input : *list) {
        if (!input->hashed) {
          stack.push_back(input);
          ready = false;
        }
      }
    }
    if (!ready) continue;
    instance->hash = hash_one(*instance);
    instance->hashed = true;
    stack.pop_back();
  }
  return root.hash;
}

Hash128 Evaluator::hash_of(const std::string& node, int frame) {
  return hash(*instances_.at({node, frame}));
}

DataPtr Evaluator::result_of(const std::string& node, int frame) const {
  auto instance = instances_.find({node, frame});
  if (instance == instances_.end()) return nullptr;
  auto result = results_.find(instance->second->hash);
  return result == results_.end() ? nullptr : result->second;
}

namespace {
json report_entry(const GraphNode& node, int frame, double seconds, const char* cache, const DataPtr& data) {
  json output = data->summary();
  const json bounds = bounds_json(*data);
  if (!bounds.is_null()) output["bounds"] = bounds;
  return {{"name", node.name}, {"type", node.type}, {"frame", frame}, {"seconds", seconds}, {"cache", cache},
          {"output", output}};
}
}  // namespace

bool Evaluator::load_cached(Instance& instance) {
  const GraphNode& node = *instance.node;
  const NodeSpec& spec = *node.spec;
  if (!cache_ || !spec.disk_cache || spec.is_output()) return false;
  DataPtr data = cache_->load(instance.hash, node.output);
  if (!data) return false;
  entries_.push_back(report_entry(node, instance.frame, 0.0, "hit", data));
  log_info("cache hit " + node.name + " (" + node.type + ") frame " + std::to_string(instance.frame));
  results_[instance.hash] = data;
  return true;
}

void Evaluator::cook_one(Instance& instance) {
  throw_if_interrupted();
  const GraphNode& node = *instance.node;
  const NodeSpec& spec = *node.spec;
  const bool cacheable = cache_ && spec.disk_cache && !spec.is_output();
  std::vector<DataPtr> inputs;
  for (std::size_t k = 0; k < instance.inputs.size(); ++k) {
    DataPtr data = results_.at(instance.inputs[k]->hash);
    // Instances reach a port that takes only meshes as the one mesh they make.
    if (spec.inputs[instance.ports[k]].delivers(data->kind()) != data->kind()) {
      data = dynamic_cast<const InstancesData&>(*data).flattened();
    }
    inputs.push_back(std::move(data));
  }

  const Where where = graph_.where(node);
  CookContext context(spec, node.name, instance.frame, instance.params, std::move(inputs), where, options_.limits);
  context.share(&shared_);
  if (!instance.range_inputs.empty()) {
    const RangeBounds range = bounds_over_range(instance);
    context.set_range_bounds(range.valid, range.lo, range.hi);
  }
  const auto start = std::chrono::steady_clock::now();
  DataPtr data;
  try {
    data = spec.cook(context);
    if (!data && spec.is_output()) data = std::make_shared<FilesData>(context.files());
    if (!data) throw std::logic_error("node type " + spec.type + " returned nothing");
  } catch (const NodeError&) {
    throw;
  } catch (const Interrupted&) {
    throw;
  } catch (const Error& e) {
    throw NodeError(where.prefix() + e.what(), node.name, "");
  } catch (const std::bad_alloc&) {
    throw NodeError(where.prefix() + "out of memory", node.name, "");
  } catch (const std::exception& e) {
    throw NodeError(where.prefix() + e.what(), node.name, "");
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  entries_.push_back(report_entry(node, instance.frame, seconds, cacheable ? "miss" : "off", data));
  char line[64];
  std::snprintf(line, sizeof(line), " in %.3f s", seconds);
  log_info("cooked " + node.name + " (" + node.type + ") frame " + std::to_string(instance.frame) + line);

  if (cacheable) {
    std::string problem;
    if (!cache_->store(instance.hash, *data, &problem) && !cache_store_warned_) {
      // A cache that cannot store costs a later run a cook; it never fails this one.
      cache_store_warned_ = true;
      log_warning("cache " + cache_->folder().string() + ": cannot store node '" + node.name + "' (" + node.type +
                  "): " + problem + "; going on without storing (further failures are not reported)");
    }
  }
  results_[instance.hash] = data;
}

Evaluator::RangeBounds Evaluator::bounds_over_range(Instance& instance) {
  Hasher key;
  for (const Instance* input : instance.range_inputs) key.add(input->hash);
  const Hash128 id = key.digest();
  if (auto found = range_bounds_.find(id); found != range_bounds_.end()) return found->second;
  // Each frame's inputs are cooked (or read from the caches), measured and let go before the next,
  // so a range of animated trees costs the time to cook them, not the memory to hold them.
  RangeBounds range;
  for (Instance* input : instance.range_inputs) {
    const DataPtr data = cook(*input);
    Vec3d lo, hi;
    if (data->bounds(lo, hi)) {
      if (!range.valid) range.lo = lo, range.hi = hi;
      range.lo = Vec3d(std::min(range.lo.x, lo.x), std::min(range.lo.y, lo.y), std::min(range.lo.z, lo.z));
      range.hi = Vec3d(std::max(range.hi.x, hi.x), std::max(range.hi.y, hi.y), std::max(range.hi.z, hi.z));
      range.valid = true;
    }
    for (auto it = results_.begin(); it != results_.end();) it = last_use_.count(it->first) ? std::next(it) : results_.erase(it);
  }
  return range_bounds_[id] = range;
}

DataPtr Evaluator::cook(Instance& root) {
  // Depth-first with an explicit stack: a node is looked up in the caches before its inputs are
  // visited, so a cache hit cooks nothing upstream of it.
  struct Step {
    Instance* instance;
    bool expanded;
  };
  hash(root);
  std::vector<Step> stack = {{&root, false}};
  while (!stack.empty()) {
    Step& step = stack.back();
    Instance& instance = *step.instance;
    if (results_.count(instance.hash)) {
      stack.pop_back();
      continue;
    }
    if (!step.expanded) {
      if (load_cached(instance)) {
        stack.pop_back();
        continue;
      }
      step.expanded = true;
      for (auto input = instance.inputs.rbegin(); input != instance.inputs.rend(); ++input) {
        if (!results_.count((*input)->hash)) stack.push_back({*input, false});
      }
      continue;
    }
    stack.pop_back();
    cook_one(instance);
  }
  return results_.at(root.hash);
}

void Evaluator::run_deferred() {
  // The rest of the renders (Deferred: --jobs at a time; the first failure stops the rest).
  const bool sheets = options_.stage == Stage::kAll || options_.stage == Stage::kSheets;
  // The cook stage leaves the frames to the render stage; the sheets stage comes after it.
  if (!shared_.renders && shared_.frames_left > 0 && !sheets) {
    log_info("stage cook: " + std::to_string(shared_.frames_left) + " frame(s) left for the render stage");
  }
  if (!sheets) shared_.groups.clear();
  if (deferred_) {
    // The renders started while the frames cooked; the rest run now.
    shared_.submit = nullptr;
    std::unique_ptr<Deferred> deferred = std::move(deferred_);
    deferred->finish();
  }
  shared_.held.clear();  // the renders' shared files go once every render is done
  for (auto& [key, group] : shared_.groups) {
    throw_if_interrupted();
    for (const auto& file : group.finish(group.files)) finished_files_.push_back(file.string());
  }
  shared_.groups.clear();
}

json Evaluator::written_files() const {
  // Every file the run wrote, in the order the nodes reported them, then what the groups finished.
  json files = json::array();
  for (const json& entry : entries_) {
    const auto output = entry.find("output");
    if (output == entry.end() || !output->contains("files")) continue;
    for (const json& f : (*output)["files"]) files.push_back(f);
  }
  for (const std::string& f : finished_files_) files.push_back(f);
  return files;
}

json Evaluator::run() {
  if (!planned_) plan();
  const auto start = std::chrono::steady_clock::now();
  if (shared_.renders) {
    deferred_ = std::make_unique<Deferred>(options_.jobs > 0 ? options_.jobs : 1);
    shared_.submit = [this](std::string label, std::function<void()> job) { deferred_->submit(std::move(label), std::move(job)); };
  }
  try {
    for (std::size_t f = 0; f < frames_.size() && !(deferred_ && deferred_->failed()); ++f) {
      // The frame's renderers first: a render starts as its node cooks and takes a core for seconds,
      // so the other outputs (the mesh files, the USD stage) cook beside it, not before it.
      for (const bool renderers : {true, false}) {
        for (const GraphNode* node : outputs_) {
          if (node->spec->renders_frames == renderers) cook(*instances_.at({node->name, frames_[f]}));
        }
      }
      // Results no later frame needs are released; outputs named with --node stay for result_of().
      for (auto it = results_.begin(); it != results_.end();) {
        const auto use = last_use_.find(it->first);  // results cooked only for their bounds have none
        const bool kept = (use != last_use_.end() && use->second > f) || (!options_.outputs.empty() && f + 1 == frames_.size());
        it = kept ? std::next(it) : results_.erase(it);
      }
    }
  } catch (...) {
    // A cook failed (or was interrupted): the renders under way stop, and are waited for, before
    // the error goes on.
    if (deferred_) {
      const bool own = !interrupted();
      if (own) cancel_work();
      deferred_->abandon();
      if (own) clear_cancellation();
      deferred_.reset();
      shared_.submit = nullptr;
    }
    throw;
  }
  run_deferred();
  for (auto& [key, finish] : shared_.finishers) {
    throw_if_interrupted();
    for (const auto& file : finish()) finished_files_.push_back(file.string());
  }
  shared_.finishers.clear();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::error_code ec;
  return {{"graph", fs::absolute(graph_.display_path, ec).lexically_normal().string()},
          {"frames", {frames_.front(), frames_.back()}},
          {"seconds", seconds},
          {"status", "ok"},
          {"nodes", entries_},
          {"files", written_files()}};
}

}  // namespace scatree::graph
