// rop_vdb: level sets and points into one .vdb file.
#include <sstream>

#include "houdini_like_graph/cook_context.h"
#include "houdini_like_graph/registry.h"
#include "volume/vdb_file.h"

namespace scatree::graph {
namespace {

std::vector<std::string> split_names(const std::string& text) {
  std::vector<std::string> names;
  std::stringstream stream(text);
  std::string name;
  while (std::getline(stream, name, ',')) {
    name.erase(0, name.find_first_not_of(' '));
    name.erase(name.find_last_not_of(' ') + 1);
    if (!name.empty()) names.push_back(name);
  }
  return names;
}

NodeSpec declare_rop_vdb() {
  NodeSpec spec("rop_vdb",
                "Writes level sets (float grids) and attraction points (an OpenVDB PointDataGrid with every per-point "
                "attribute) into one .vdb file, as Houdini reads them.");
  spec.variadic_input("inputs", {DataKind::kLevelSet, DataKind::kPoints}, "level sets and point clouds, in order")
      .outputs(DataKind::kNone)
      .param(param::output_file("path", "$OUT/$OS.vdb", "file to write; relative to $HIP").with_extensions({".vdb"}))
      .param(param::text("names", "",
                         "grid names for the inputs, comma separated; missing names default to surface, surface2, ... "
                         "for level sets and points, points2, ... for points"))
      .param(param::flag("density", false, "also write each level set as a fog volume named density (density2, ...)"))
      .cooks([](CookContext& c) -> DataPtr {
        const std::vector<std::string> names = split_names(c.text("names"));
        if (names.size() > c.input_count()) c.fail("more names than inputs", "names");
        std::vector<volume::NamedLevelSet> level_sets;
        std::vector<volume::NamedPoints> points;
        for (std::size_t i = 0; i < c.input_count(); ++i) {
          const bool is_points = c.input(i)->kind() == DataKind::kPoints;
          std::string name;
          if (i < names.size()) {
            name = names[i];
          } else {
            const std::size_t n = is_points ? points.size() : level_sets.size();
            name = std::string(is_points ? "points" : "surface") + (n == 0 ? "" : std::to_string(n + 1));
          }
          if (is_points) {
            points.push_back({name, &c.input_as<PointsData>(i).points()});
          } else {
            level_sets.push_back({name, c.input_as<LevelSetData>(i).level_set(), false});
          }
        }
        if (c.flag("density")) {
          const std::size_t n = level_sets.size();
          for (std::size_t i = 0; i < n; ++i) {
            level_sets.push_back({i == 0 ? "density" : "density" + std::to_string(i + 1), level_sets[i].level_set, true});
          }
        }
        const auto path = c.path("path");
        volume::write_vdb_file(path, level_sets, points);
        c.wrote(path);
        return nullptr;
      });
  return spec;
}

}  // namespace
}  // namespace scatree::graph

SCATREE_REGISTER_NODE(scatree::graph::declare_rop_vdb)
