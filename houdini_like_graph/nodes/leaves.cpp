// leaves: leaf cards, real polygons in the leaf's outline, at a skeleton's leaf spots or tips, as
// instances: one prototype per shape, one placement and colour per leaf.
#include <sstream>

#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"
#include "render/leaves.h"

namespace scatree::graph {
namespace {

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto a = item.find_first_not_of(" \t"), b = item.find_last_not_of(" \t");
    if (a != std::string::npos) items.push_back(item.substr(a, b - a + 1));
  }
  return items;
}

// "#rrggbb" in sRGB to linear RGB.
bool parse_colour(const std::string& text, Vec3f& out) {
  if (text.size() != 7 || text[0] != '#') return false;
  float c[3];
  for (int k = 0; k < 3; ++k) {
    unsigned value = 0;
    if (std::sscanf(text.c_str() + 1 + 2 * k, "%2x", &value) != 1) return false;
    const double s = value / 255.0;
    c[k] = static_cast<float>(s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4));
  }
  out = Vec3f(c[0], c[1], c[2]);
  return true;
}

std::string shape_list() {
  std::string all;
  for (const auto& n : render::leaf_shape_names()) all += (all.empty() ? "" : ", ") + n;
  return all;
}

NodeSpec declare_leaves() {
  NodeSpec spec("leaves",
                "Leaf cards at the skeleton's leaf spots (or its twig tips): real polygons in the leaf's outline, so no "
                "alpha map is needed, each with a seeded size, facing (optionally turned towards the sun) and colour (each "
                "tree draws one palette colour, each leaf jitters it in HSV). Normals face the leaf's front; UVs span the leaf. "
                "The result is instances: one prototype mesh per shape and one transform and colour per leaf, which "
                "rop_povray, rop_usd and rop_geometry (.ply points) keep; a port that takes only meshes gets them flattened.");
  spec.input("skeleton", {DataKind::kSkeleton}, "a skeleton with leaf spots (sca_grow with leaf_chance), radii optional")
      .outputs(DataKind::kInstances)
      .revision(2)  // 2: instances with a resolution, no longer a flattened mesh
      .param(param::text("shapes", "ellipse", "leaf shapes, comma separated, picked by each spot's type: " + shape_list()))
      .param(param::choice("where", "spots", {"spots", "tips"}, "at the skeleton's leaf spots, or at every twig tip"))
      .param(param::integer("resolution", render::kDefaultLeafResolution,
                            "triangles per leaf for ellipse, round, lanceolate, heart, fan, willow and ginkgo (rounded down to "
                            "even); maple takes about twice as many, oak 58 at 16 (20 max(3, (resolution + 5) / 10) - 2), "
                            "trifoliate's three leaflets half each (26 at 16), fern's 16 leaflets and palmate's 7 share them "
                            "(66 and 58 at 16), needles are always 14. Each leaf keeps its shape's exact area")
                 .at_least(render::kMinLeafResolution).at_most(render::kMaxLeafResolution))
      .param(param::integer("per_spot", 1, "leaves at each spot or tip").at_least(1).at_most(1000))
      .param(param::vec2("size", {0.05, 0.08}, "leaf length, drawn uniformly in [min, max], times the spot's scale")
                 .above(0).at_most(1e3).in("world units"))
      .param(param::vec3("sun", {0, 1, 0}, "direction towards the sun").at_least(-1e6).at_most(1e6))
      .param(param::number("sun_bias", 0.5, "0: leaves face anywhere; 1: every leaf faces the sun").at_least(0).at_most(1))
      .param(param::text("palette", "#3b6d1e, #4e7d22, #2f5a17", "leaf colours (sRGB hex, comma separated); each tree draws one"))
      .param(param::vec3("hsv_jitter", {0.03, 0.1, 0.15}, "per leaf, +/- in hue (turns), saturation and value").at_least(0).at_most(1))
      .param(param::integer("seed", 1, "random seed").at_least(0).at_most(2147483647));
  spec.check_params = [](const nlohmann::json& p) {
    const auto shapes = split_list(p["shapes"].get<std::string>());
    if (shapes.empty()) throw ParamProblem("shapes", "expected at least one leaf shape: " + shape_list());
    for (const auto& s : shapes) {
      const auto& names = render::leaf_shape_names();
      if (std::find(names.begin(), names.end(), s) == names.end()) {
        throw ParamProblem("shapes", "unknown leaf shape '" + s + "', expected one of " + shape_list());
      }
    }
    const auto palette = split_list(p["palette"].get<std::string>());
    if (palette.empty()) throw ParamProblem("palette", "expected at least one colour such as #3b6d1e");
    for (const auto& c : palette) {
      Vec3f colour;
      if (!parse_colour(c, colour)) throw ParamProblem("palette", "expected colours as #rrggbb, got '" + c + "'");
    }
    const auto size = p["size"];
    if (size[0].get<double>() > size[1].get<double>()) throw ParamProblem("size", "expected [min, max] with min <= max");
  };
  spec.cooks([](CookContext& c) -> DataPtr {
    render::LeafSettings s;
    s.shapes.clear();
    for (const auto& name : split_list(c.text("shapes"))) s.shapes.push_back(render::leaf_shape_from_name(name));
    s.where = c.text("where") == "tips" ? render::LeafSettings::Where::kTips : render::LeafSettings::Where::kSpots;
    s.per_spot = static_cast<int>(c.integer("per_spot"));
    const auto size = c.vec2("size");
    s.length_min = size[0], s.length_max = size[1];
    s.sun = c.vec3("sun");
    s.sun_bias = c.number("sun_bias");
    s.palette.clear();
    for (const auto& text : split_list(c.text("palette"))) {
      Vec3f colour;
      parse_colour(text, colour);
      s.palette.push_back(colour);
    }
    s.hsv_jitter = c.vec3("hsv_jitter");
    s.seed = static_cast<std::uint64_t>(c.integer("seed"));
    s.resolution = static_cast<int>(c.integer("resolution"));
    const skeleton::Skeleton& tree = c.input_as<SkeletonData>(0).skeleton();
    const std::uint64_t spots = s.where == render::LeafSettings::Where::kSpots ? tree.leaves.size() : tree.size();
    if (spots * static_cast<std::uint64_t>(s.per_spot) > c.limits().max_points) {
      c.fail("the leaves would number up to " + std::to_string(spots * static_cast<std::uint64_t>(s.per_spot)) +
                 ", over the budget of " + std::to_string(c.limits().max_points) + " (--max-points)",
             "per_spot");
    }
    return std::make_shared<InstancesData>(render::make_leaves(tree, s));
  });
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_leaves)
