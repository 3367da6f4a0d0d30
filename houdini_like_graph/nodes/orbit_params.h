// The camera orbit and image size that rop_povray and rop_preview share.
#pragma once

#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"
#include "render/povray.h"

namespace scatree::graph {

inline void orbit_params(NodeSpec& spec) {
  spec.param(param::number("degrees", 360, "orbit over the graph's frame range").at_least(-36000).at_most(36000))
      .param(param::number("start_angle", 0, "orbit angle at the first frame").at_least(-360).at_most(360).in("degrees"))
      .param(param::number("elevation", 12, "camera height above the horizon").at_least(-89).at_most(89).in("degrees"))
      .param(param::number("focal_length", 50, "lens, on a 36 mm film back").at_least(5).at_most(2000).in("mm"));
}

inline render::Orbit read_orbit(const CookContext& c) {
  render::Orbit orbit;
  orbit.degrees = c.number("degrees");
  orbit.start = c.number("start_angle");
  orbit.elevation = c.number("elevation");
  orbit.focal_length = c.number("focal_length");
  return orbit;
}

}  // namespace scatree::graph
