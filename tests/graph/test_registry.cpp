// Every node is documented from its declaration, and docs/nodes.md is what the registry says.
#include <gtest/gtest.h>

#include "houdini_like_graph/catalogue.h"
#include "houdini_like_graph/registry.h"
#include "support/support.h"

using namespace scatree;

TEST(Registry, EveryNodeAndParameterIsDocumentedWithDefaultAndRange) {
  const auto specs = graph::Registry::instance().all();
  ASSERT_GE(specs.size(), 6u);
  for (const graph::NodeSpec* spec : specs) {
    EXPECT_FALSE(spec->doc.empty()) << spec->type;
    EXPECT_TRUE(spec->cook) << spec->type;
    EXPECT_TRUE(spec->output != graph::DataKind::kNone || spec->output_like_input >= 0 || spec->is_output())
        << spec->type;
    for (const graph::InputSpec& input : spec->inputs) EXPECT_FALSE(input.doc.empty()) << spec->type << "." << input.name;
    for (const graph::ParamSpec& p : spec->params) {
      const std::string where = spec->type + "." + p.name;
      EXPECT_FALSE(p.doc.empty()) << where;
      EXPECT_FALSE(p.default_value.is_null()) << where;
      if (graph::param_is_numeric(p.type)) {
        EXPECT_TRUE(p.min && p.max) << where << " needs a range";
        if (p.min && p.max) {
          EXPECT_LT(*p.min, *p.max) << where;
        }
      }
      if (p.type == graph::ParamType::kEnum) {
        EXPECT_FALSE(p.choices.empty()) << where;
        EXPECT_NE(std::find(p.choices.begin(), p.choices.end(), p.default_value.get<std::string>()), p.choices.end()) << where;
      }
    }
  }
}

TEST(Registry, NodesMarkdownIsUpToDate) {
  const std::string committed = test::read_text(std::string(SCATREE_SOURCE_DIR) + "/docs/nodes.md");
  EXPECT_EQ(committed, graph::catalogue_markdown()) << "docs/nodes.md is stale: run tools/gen-docs";
}

TEST(Registry, JsonCatalogueHasEveryField) {
  const auto catalogue = graph::catalogue_json();
  ASSERT_EQ(catalogue.size(), graph::Registry::instance().all().size());
  for (const auto& node : catalogue) {
    for (const char* key : {"name", "doc", "inputs", "output", "params"}) EXPECT_TRUE(node.contains(key)) << key;
    for (const auto& p : node["params"]) {
      for (const char* key : {"name", "type", "default", "min", "max", "units", "doc"}) {
        EXPECT_TRUE(p.contains(key)) << node["name"] << "." << p["name"] << " lacks " << key;
      }
    }
  }
}
