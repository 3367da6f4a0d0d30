// A parsed graph file (`scatree-graph/1`): nodes by name with their types, connections and raw
// parameter values, and the line of everything, so that every later error can name it.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "houdini_like_graph/registry.h"

namespace scatree::graph {

inline constexpr const char* kGraphFormat = "scatree-graph/1";

// Where a value came from: a line of the graph file, or the command line.
struct Source {
  std::string file;  // the graph path as given, or "command line (--set a.b=1)"
  int line = 0;
};

struct Connection {
  std::string upstream;
  std::string port_name;  // as written in an object of named inputs; empty for a list
  std::size_t port = 0;   // index into the node type's inputs (a list's position until checked)
  int line = 0;
};

struct GraphNode {
  std::string name;
  std::string type;
  int line = 0;
  const NodeSpec* spec = nullptr;
  nlohmann::json params = nlohmann::json::object();  // raw values as written (or --set)
  std::map<std::string, Source> param_sources;
  std::vector<Connection> inputs;  // in port order, then in the order written
  DataKind output = DataKind::kNone;  // inferred by check_graph
};

struct Graph {
  std::string display_path;          // as the user gave it, for messages
  std::filesystem::path folder;      // absolute; $HIP
  nlohmann::json vars = nlohmann::json::object();
  std::map<std::string, Source> var_sources;
  bool has_frames = false;
  int frame_start = 1;
  int frame_end = 1;
  std::vector<GraphNode> nodes;  // in file order
  std::map<std::string, std::size_t> index;

  const GraphNode* find(const std::string& name) const;
  GraphNode* find(const std::string& name);
  std::vector<std::string> node_names() const;
  Where where(const GraphNode& node, const std::string& param = {}) const;
};

// Parses and checks the file's structure (format, keys, node records). Throws GraphError with
// file:line for malformed JSON and every structural mistake.
Graph parse_graph_file(const std::filesystem::path& path);
Graph parse_graph_text(const std::string& text, const std::string& display_path,
                       const std::filesystem::path& folder);

// `--set node.param=value` (value parsed as JSON when it parses, else taken as a string) and
// `--var NAME=value` (a number when it parses as one, else a string).
void apply_set(Graph& graph, const std::string& assignment);
void apply_var(Graph& graph, const std::string& assignment);

// Resolves node types and connections against the registry, infers each node's output kind and
// rejects unknown types, parameters and ports, missing or wrong inputs, and cycles.
void check_graph(Graph& graph);

// Node names in an order where every node follows its inputs (file order where free).
std::vector<std::string> topological_order(const Graph& graph);

}  // namespace scatree::graph
