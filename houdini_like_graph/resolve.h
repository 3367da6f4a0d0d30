// Turns raw parameter values into typed, range-checked values for one node at one frame:
// `$VARS` in strings, `{"expr": ...}` and numeric strings through muparser, `ch("node/param")`.
#pragma once

#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "houdini_like_graph/graph.h"

namespace scatree::graph {

// The variables the graph's parameters and variables refer to ($NAME, ${NAME}), whether or not
// they are defined: what a `--var` may set for it to matter.
std::set<std::string> referenced_variables(const Graph& graph);

// A warning for each `--var` the graph never uses (neither one of its "vars" nor a reference),
// with "did you mean"; `declared` is the graph's own "vars" before the command line's.
void warn_unused_vars(const Graph& graph, const std::set<std::string>& declared, const std::vector<std::string>& assignments);

class ParamResolver {
 public:
  // `frame_start`/`frame_end` are $FSTART and $FEND.
  ParamResolver(const Graph& graph, int frame_start, int frame_end);

  // Every parameter of the node type (defaults filled in), typed: bools, integers, numbers,
  // lists of numbers, strings, absolute paths. Throws GraphError naming file, line, node, type,
  // parameter and what was expected. Each (node, parameter, frame) is resolved once and
  // remembered, so ch() fans cost what their edges cost; references nest at most
  // kMaxReferenceDepth deep and expand to at most kMaxExpandedText bytes.
  nlohmann::json resolve_node(const GraphNode& node, int frame);
  nlohmann::json resolve_param(const GraphNode& node, const ParamSpec& spec, int frame);

  // `$VAR`, `${VAR}`, `$F4` (frame padded to 4 digits) and `$$` (a dollar sign) in `text`.
  std::string expand(const std::string& text, const GraphNode& node, int frame, const Where& where);
  // A muparser expression over numeric variables and ch().
  double evaluate(const std::string& expression, const GraphNode& node, int frame, const Where& where);

 private:
  struct Scope {
    const GraphNode* node;
    int frame;
    const Where* where;
  };
  nlohmann::json variable(const std::string& name, const Scope& scope, bool in_expression);
  std::string expand_in(const std::string& text, const Scope& scope);
  double evaluate_in(const std::string& expression, const Scope& scope);
  double scalar(const nlohmann::json& raw, const ParamSpec& spec, const Scope& scope, std::string* origin);
  double channel(const std::string& reference, const Scope& scope);
  friend double channel_callback(void* context, const char* reference);

  void enter(const Scope& scope, const std::string& what);
  nlohmann::json resolve_param_once(const GraphNode& node, const ParamSpec& spec, int frame);

  const Graph& graph_;
  int frame_start_;
  int frame_end_;
  int depth_ = 0;                          // nested ch() and $VAR references now being resolved
  std::string empty_variable_;             // the first variable that expanded to "" (paths refuse it)
  std::set<std::string> expanding_vars_;   // cycle detection in vars
  std::set<std::string> resolving_params_; // cycle detection in ch()
  std::map<std::tuple<const GraphNode*, std::string, int>, nlohmann::json> resolved_;
  // A variable's expansion, and the first empty variable inside it.
  std::map<std::tuple<const GraphNode*, std::string, int>, std::pair<std::string, std::string>> expanded_vars_;
};

}  // namespace scatree::graph
