// switch: passes one of its inputs through; only the chosen one cooks.
#include <stdexcept>

#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"

namespace scatree::graph {
namespace {

NodeSpec declare_switch() {
  NodeSpec spec("switch", "Passes through the input chosen by `index` (0 for the first); the others do not cook.");
  spec.variadic_input("inputs", {}, "the alternatives, all of one kind")
      .outputs_like_input(0)
      .param(param::integer("index", 0, "which input to pass through, counting from 0; may be an expression of $F")
                 .at_least(0).at_most(1000))
      .cooks([](CookContext& c) -> DataPtr { return c.input(0); });
  spec.disk_cache = false;
  spec.select_inputs = [](const nlohmann::json& params, std::size_t connected) {
    const auto index = params["index"].get<long long>();
    if (static_cast<std::size_t>(index) >= connected) {
      throw std::invalid_argument("parameter 'index': expected an integer below " + std::to_string(connected) +
                                  " (the number of inputs), got " + std::to_string(index));
    }
    return std::vector<std::size_t>{static_cast<std::size_t>(index)};
  };
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_switch)
