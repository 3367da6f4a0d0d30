// `scatree random`: batches of random trees, the seed thesis's auto-generation. Each tree is a
// graph file of its own, drawn from one seeded stream, cooked at once into a preview; a tree
// that stalls before reaching its clouds is redrawn (generate-and-test).
#pragma once

#include <filesystem>
#include <string>

namespace scatree::cli {

struct RandomSettings {
  int count = 8;
  long long seed = 1;
  std::filesystem::path out;
  std::string style = "mixed";  // clouds, self-generating or mixed
  double detail = 1.0;          // scales point counts (the graphs' DETAIL variable)
  int max_redraws = 5;          // draws after the first, per tree
  int width = 480, height = 360;
  int jobs = 1;
};

// Writes, for every tree, <out>/tree_NNNN.json, .png and .info.json, then <out>/contact.png and
// <out>/batch.json. Returns the number of trees that still stalled after every redraw.
int run_random_batch(const RandomSettings& settings);

}  // namespace scatree::cli
