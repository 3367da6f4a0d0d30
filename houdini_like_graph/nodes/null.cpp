// null: passes its input through unchanged; a named place to cook with --node.
#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"

namespace scatree::graph {
namespace {

NodeSpec declare_null() {
  NodeSpec spec("null", "Passes its input through unchanged: a named point in the network to cook or read with ch().");
  spec.input("input", {}, "anything")
      .outputs_like_input(0)
      .cooks([](CookContext& c) -> DataPtr { return c.input(0); });
  spec.disk_cache = false;
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_null)
