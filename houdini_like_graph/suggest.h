// "Did you mean" for unknown names.
#pragma once

#include <string>
#include <vector>

namespace scatree::graph {

// The candidate nearest to `name` by edit distance, if it is near enough to be a likely typo.
std::string nearest_name(const std::string& name, const std::vector<std::string>& candidates);
// " (did you mean 'x'?)" or "".
std::string did_you_mean(const std::string& name, const std::vector<std::string>& candidates);

}  // namespace scatree::graph
