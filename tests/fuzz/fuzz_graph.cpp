// The graph parser and resolver: parse_graph_text, check_graph, then planning every node
// (variables, expressions, ch() references, frame ranges, input-file hashing), as `scatree check`
// does. A refusal must be a scatree::Error (a missing input file is one); nothing may crash, hang
// or throw anything else.
#include <string>

#include "core/log.h"
#include "fuzz_support.h"
#include "houdini_like_graph/evaluator.h"
#include "houdini_like_graph/graph.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  scatree::set_verbosity(scatree::Verbosity::kQuiet);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace scatree;
  try {
    graph::Graph graph = graph::parse_graph_text(std::string(fuzz::bytes_of(data, size)), "fuzz.json", "/tmp/fuzz-hip");
    graph::check_graph(graph);
    graph::RunOptions options;
    options.every_node = true;
    graph::Evaluator(graph, options).plan();
  } catch (const Error&) {
  }
  return 0;
}
