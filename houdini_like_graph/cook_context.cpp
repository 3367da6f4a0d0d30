#include "houdini_like_graph/cook_context.h"

#include <stdexcept>

#include "houdini_like_graph/registry.h"

namespace scatree::graph {

CookContext::CookContext(const NodeSpec& spec, std::string node, int frame, const nlohmann::json& params,
                         std::vector<DataPtr> inputs, Where where, Limits limits)
    : spec_(spec), node_(std::move(node)), frame_(frame), params_(params), inputs_(std::move(inputs)),
      where_(std::move(where)), limits_(limits) {}

const nlohmann::json& CookContext::get(const std::string& name) const {
  if (!spec_.find_param(name)) {
    throw std::logic_error("node type " + spec_.type + " reads undeclared parameter " + name);
  }
  return params_.at(name);
}

double CookContext::number(const std::string& name) const { return get(name).get<double>(); }
long long CookContext::integer(const std::string& name) const { return get(name).get<long long>(); }
bool CookContext::flag(const std::string& name) const { return get(name).get<bool>(); }
std::string CookContext::text(const std::string& name) const { return get(name).get<std::string>(); }
std::filesystem::path CookContext::path(const std::string& name) const { return get(name).get<std::string>(); }

Vec3d CookContext::vec3(const std::string& name) const {
  const auto& v = get(name);
  return Vec3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
}

std::array<double, 2> CookContext::vec2(const std::string& name) const {
  const auto& v = get(name);
  return {v[0].get<double>(), v[1].get<double>()};
}

const DataPtr& CookContext::input(std::size_t index) const {
  if (index >= inputs_.size()) throw std::logic_error("node type " + spec_.type + " reads a missing input");
  return inputs_[index];
}

void CookContext::require(unsigned use, const char* what) const {
  if (!(spec_.uses_with(params_) & use)) {
    throw std::logic_error("node type " + spec_.type + " reads " + what + " without declaring it (NodeSpec::uses)");
  }
}

int CookContext::frame() const {
  require(kUsesFrame, "the frame");
  return frame_;
}
int CookContext::frame_start() const {
  require(kUsesFrameRange, "the frame range");
  return shared_->frame_start;
}
int CookContext::frame_end() const {
  require(kUsesFrameRange, "the frame range");
  return shared_->frame_end;
}
const std::string& CookContext::graph_hash() const {
  require(kUsesGraphHash, "the graph hash");
  return shared_->graph_hash;
}

RandomStream CookContext::random(const std::string& purpose) const {
  require(kUsesName, "its name for a random stream");
  const auto seed = static_cast<std::uint64_t>(spec_.find_param("seed") ? integer("seed") : 0);
  return RandomStream(seed, node_ + "/" + purpose);
}

void CookContext::fail(const std::string& message, const std::string& param) const {
  Where where = where_;
  where.param = param;
  throw NodeError(where.prefix() + message, where.node, param);
}

bool CookContext::range_bounds(Vec3d& lo, Vec3d& hi) const {
  if (!range_given_) {
    throw std::logic_error("node type " + spec_.type + " reads its inputs' bounds over the frame range without NodeSpec::range_inputs");
  }
  lo = range_lo_, hi = range_hi_;
  return range_valid_;
}

}  // namespace scatree::graph
