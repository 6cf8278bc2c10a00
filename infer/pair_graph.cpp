#include "infer/pair_graph.h"

#include "core/util/check.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <numeric>
#include <set>

namespace host3r::infer {

std::vector<std::pair<int, int>> select_pairs(int num_frames, PairSelection selection, int window) {
  HOST3R_CHECK(num_frames >= 0);
  if (selection != PairSelection::kComplete && window < 1)
    core::throw_input_error("pairs: window must be >= 1, got {}", window);
  if (selection == PairSelection::kSimilar)
    core::throw_input_error("pairs: similar:K selects by per-frame features (select_similar_pairs), not by count");
  std::vector<std::pair<int, int>> pairs;
  if (selection == PairSelection::kNearest) {
    std::set<std::pair<int, int>> set;
    for (int i = 0; i < num_frames; ++i) {
      int taken = 0;
      for (int d = 1; d < num_frames && taken < window; ++d) {
        if (i - d >= 0 && taken < window) set.emplace(i - d, i), ++taken;
        if (i + d < num_frames && taken < window) set.emplace(i, i + d), ++taken;
      }
    }
    return {set.begin(), set.end()};
  }
  if (selection == PairSelection::kLadder) {
    // Offsets ascending per frame: the pairs come out sorted and distinct.
    for (int i = 0; i < num_frames; ++i)
      for (int r = 0; r < std::min(window, 30) && i + (1 << r) < num_frames; ++r) pairs.emplace_back(i, i + (1 << r));
    return pairs;
  }
  for (int i = 0; i < num_frames; ++i) {
    const int last = selection == PairSelection::kComplete ? num_frames - 1 : std::min(num_frames - 1, i + window);
    for (int j = i + 1; j <= last; ++j) pairs.emplace_back(i, j);
  }
  return pairs;
}

std::vector<std::pair<int, int>> select_similar_pairs(const std::vector<std::vector<float>>& features, int k,
                                                      std::vector<std::string>* why) {
  if (k < 1) core::throw_input_error("pairs: similar:K needs K >= 1, got {}", k);
  const int n = static_cast<int>(features.size());
  std::vector<std::vector<double>> unit(features.size());
  for (int i = 0; i < n; ++i) {
    HOST3R_CHECK(features[i].size() == features.front().size());
    double norm = 0.0;
    for (float x : features[i]) norm += double(x) * x;
    norm = std::sqrt(norm);
    for (float x : features[i]) unit[i].push_back(norm > 0 ? x / norm : 0.0);
  }
  std::map<std::pair<int, int>, std::string> chosen;
  for (int i = 0; i + 1 < n; ++i) chosen[{i, i + 1}] = "consecutive";
  for (int i = 0; i < n; ++i) {
    std::vector<std::pair<double, int>> sim;
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      double d = 0.0;
      for (size_t c = 0; c < unit[i].size(); ++c) d += unit[i][c] * unit[j][c];
      sim.emplace_back(-d, j);  // ascending: most similar first, then the earlier frame
    }
    std::sort(sim.begin(), sim.end());
    for (int t = 0; t < std::min<int>(k, int(sim.size())); ++t) {
      const int j = sim[size_t(t)].second;
      chosen.emplace(std::pair{std::min(i, j), std::max(i, j)}, "similar");
    }
  }
  std::vector<std::pair<int, int>> out;
  for (const auto& [p, reason] : chosen) {
    out.push_back(p);
    if (why) why->push_back(reason);
  }
  return out;
}

void EdgeFilterOptions::check() const {
  if (min_inliers < 0) core::throw_input_error("edge_filter.min_inliers: expected >= 0, got {}", min_inliers);
  if (!(min_inlier_ratio >= 0.0 && min_inlier_ratio <= 1.0))
    core::throw_input_error("edge_filter.min_inlier_ratio: expected in [0, 1], got {}", min_inlier_ratio);
  if (!(min_mean_confidence >= 0.0))
    core::throw_input_error("edge_filter.min_mean_confidence: expected >= 0, got {}", min_mean_confidence);
}

EdgeFilterResult filter_edges(const std::vector<PairEdge>& edges, const EdgeFilterOptions& options) {
  options.check();
  EdgeFilterResult out;
  for (const PairEdge& e : edges) {
    std::string reason;
    if (e.num_inliers < options.min_inliers)
      reason = fmt::format("{} PnP inliers < {}", e.num_inliers, options.min_inliers);
    else if (e.inlier_ratio < options.min_inlier_ratio)
      reason = fmt::format("inlier ratio {:.3f} < {:.3f}", e.inlier_ratio, options.min_inlier_ratio);
    else if (options.min_mean_confidence > 0.0 && e.mean_confidence < options.min_mean_confidence)
      reason = fmt::format("mean confidence {:.3f} < {:.3f}", e.mean_confidence, options.min_mean_confidence);
    else if (!(e.weight > 0.0))
      reason = fmt::format("weight {} <= 0", e.weight);
    if (reason.empty())
      out.kept.push_back(e);
    else
      out.dropped.push_back({e.i, e.j, std::move(reason)});
  }
  return out;
}


DisjointSets::DisjointSets(int n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }

int DisjointSets::find(int x) {
  while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
  return x;
}

bool DisjointSets::unite(int a, int b) {
  a = find(a);
  b = find(b);
  if (a == b) return false;
  if (a > b) std::swap(a, b);
  parent_[b] = a;  // root = smallest id, so ties resolve to the smallest frame
  return true;
}

ConnectedGraph largest_connected_component(int num_frames, const std::vector<PairEdge>& edges) {
  DisjointSets sets(num_frames);
  for (const PairEdge& e : edges) {
    HOST3R_CHECK_MSG(e.i >= 0 && e.j >= 0 && e.i < num_frames && e.j < num_frames && e.i != e.j,
                     "edge ({}, {}) with {} frames", e.i, e.j, num_frames);
    sets.unite(e.i, e.j);
  }
  std::vector<int> size(num_frames, 0);
  for (int f = 0; f < num_frames; ++f) ++size[sets.find(f)];
  int best = -1;
  for (int f = 0; f < num_frames; ++f)
    if (best < 0 || size[f] > size[best]) best = f;
  ConnectedGraph g;
  g.index_of_frame.assign(num_frames, -1);
  for (int f = 0; f < num_frames; ++f) {
    if (sets.find(f) == best) {
      g.index_of_frame[f] = static_cast<int>(g.frames.size());
      g.frames.push_back(f);
    } else {
      g.isolated.push_back(f);
    }
  }
  g.edges.reserve(edges.size());
  for (const PairEdge& e : edges)
    if (g.index_of_frame[e.i] >= 0) g.edges.push_back(e);
  return g;
}

std::vector<int> maximum_spanning_tree(int num_frames, const std::vector<PairEdge>& edges) {
  std::vector<int> order(edges.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return edges[a].weight > edges[b].weight; });
  DisjointSets sets(num_frames);
  std::vector<int> tree;
  for (int k : order)
    if (sets.unite(edges[k].i, edges[k].j)) tree.push_back(k);
  return tree;
}

}  // namespace host3r::infer
