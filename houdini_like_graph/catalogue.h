// The node catalogue from the registry (`scatree nodes`, docs/nodes.md) and a graph as DOT.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "houdini_like_graph/graph.h"

namespace scatree::graph {

nlohmann::json spec_json(const NodeSpec& spec);
nlohmann::json catalogue_json();
std::string spec_text(const NodeSpec& spec);
std::string catalogue_text();
std::string catalogue_markdown();  // docs/nodes.md

std::string graph_dot(const Graph& graph);

}  // namespace scatree::graph
