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
  // A chunk of the batch (a farm task): trees first..last (0: count). Every tree's draw depends
  // only on the seed and its number, so chunks make the trees a whole batch makes.
  int first = 1, last = 0;
  // Only the summary: contact.png and batch.json from the trees already in `out` (the farm's
  // last step). Without it, the summary is written when the range covers the whole batch.
  bool summarize_only = false;
  std::filesystem::path cache;  // the on-disk cache the trees cook through; empty for none
};

// Writes, for every tree, <out>/tree_NNNN.json, .png and .info.json, then <out>/contact.png and
// <out>/batch.json (from the trees' info files). Returns the number of trees that still stalled
// after every redraw, among those it drew (or, summarizing, among them all).
int run_random_batch(const RandomSettings& settings);

}  // namespace scatree::cli
