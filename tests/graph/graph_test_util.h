#pragma once

#include <string>

#include "core/error.h"
#include "houdini_like_graph/evaluator.h"
#include "houdini_like_graph/graph.h"
#include "support/support.h"

namespace scatree::test {

inline graph::RunOptions run_options(std::vector<int> frames, std::vector<std::string> outputs,
                                     std::optional<std::filesystem::path> cache = {}) {
  graph::RunOptions options;
  options.frames = std::move(frames);
  options.outputs = std::move(outputs);
  options.cache_folder = std::move(cache);
  return options;
}

inline const char* kTriangleObj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

class GraphTest : public ScratchTest {
 protected:
  void SetUp() override {
    ScratchTest::SetUp();
    write_text(dir_ / "m.obj", kTriangleObj);
  }
  graph::Graph parse(const std::string& text) {
    graph::Graph g = graph::parse_graph_text(text, "g.json", dir_);
    graph::check_graph(g);
    return g;
  }
  // The message of the first error parsing, checking and planning `text` raises; by default
  // every node is planned, as `scatree check` does.
  std::string error_of(const std::string& text, graph::RunOptions options = every_node()) {
    try {
      graph::Graph g = parse(text);
      graph::Evaluator evaluator(g, options);
      evaluator.plan();
    } catch (const GraphError& e) {
      return e.what();
    } catch (const Error& e) {
      return std::string("(runtime) ") + e.what();
    }
    return "(no error)";
  }
  static graph::RunOptions every_node() {
    graph::RunOptions options;
    options.every_node = true;
    return options;
  }
  // A graph around one node line (line 4) of `nodes`, with lines numbered from the top.
  static std::string graph_with(const std::string& nodes) {
    return "{\n  \"format\": \"scatree-graph/1\",\n  \"nodes\": {\n" + nodes + "\n  }\n}\n";
  }
};

}  // namespace scatree::test
