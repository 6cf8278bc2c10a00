#include "infer/pair_graph.h"

#include "core/util/check.h"

#include <gtest/gtest.h>

namespace host3r::infer {
namespace {

PairEdge edge(int i, int j, double w = 1.0, int inliers = 100, double ratio = 0.9) {
  PairEdge e;
  e.i = i;
  e.j = j;
  e.weight = w;
  e.num_inliers = inliers;
  e.num_correspondences = static_cast<int>(inliers / ratio);
  e.inlier_ratio = ratio;
  return e;
}

TEST(PairGraph, SelectPairs) {
  EXPECT_EQ(select_pairs(5, PairSelection::kComplete).size(), 10u);
  const auto w = select_pairs(5, PairSelection::kWindow, 2);
  EXPECT_EQ(w.size(), 7u);  // (0,1) (0,2) (1,2) (1,3) (2,3) (2,4) (3,4)
  EXPECT_EQ(w.front(), std::make_pair(0, 1));
  EXPECT_EQ(w.back(), std::make_pair(3, 4));
  EXPECT_THROW(select_pairs(5, PairSelection::kWindow, 0), core::InputError);
  // Nearest 2 in time: the end frames reach two frames on their one side.
  const auto k = select_pairs(5, PairSelection::kNearest, 2);
  const std::vector<std::pair<int, int>> expected = {{0, 1}, {0, 2}, {1, 2}, {2, 3}, {2, 4}, {3, 4}};
  EXPECT_EQ(k, expected);
}

TEST(PairGraph, FilterGivesReasons) {
  const std::vector<PairEdge> edges = {edge(0, 1), edge(1, 2, 1.0, 10), edge(2, 3, 1.0, 100, 0.1), edge(0, 3, 0.0)};
  const EdgeFilterResult r = filter_edges(edges, {});
  ASSERT_EQ(r.kept.size(), 1u);
  ASSERT_EQ(r.dropped.size(), 3u);
  EXPECT_NE(r.dropped[0].reason.find("inliers"), std::string::npos);
  EXPECT_NE(r.dropped[1].reason.find("ratio"), std::string::npos);
  EXPECT_NE(r.dropped[2].reason.find("weight"), std::string::npos);
  EdgeFilterOptions bad;
  bad.min_inlier_ratio = 2.0;
  EXPECT_THROW(filter_edges(edges, bad), core::InputError);
}

TEST(PairGraph, LargestComponentAndIsolatedFrames) {
  // Components {0, 1, 2}, {3, 4, 5, 6}, {7}.
  const std::vector<PairEdge> edges = {edge(0, 1), edge(1, 2), edge(3, 4), edge(4, 5), edge(5, 6), edge(3, 6)};
  const ConnectedGraph g = largest_connected_component(8, edges);
  EXPECT_EQ(g.frames, (std::vector<int>{3, 4, 5, 6}));
  EXPECT_EQ(g.isolated, (std::vector<int>{0, 1, 2, 7}));
  EXPECT_EQ(g.edges.size(), 4u);
  EXPECT_EQ(g.index_of_frame[5], 2);
  EXPECT_EQ(g.index_of_frame[0], -1);
  // Ties go to the component with the smallest frame id.
  const ConnectedGraph t = largest_connected_component(4, {edge(2, 3), edge(0, 1)});
  EXPECT_EQ(t.frames, (std::vector<int>{0, 1}));
}

TEST(PairGraph, MaximumSpanningTree) {
  const std::vector<PairEdge> edges = {edge(0, 1, 1.0), edge(1, 2, 5.0), edge(0, 2, 3.0), edge(2, 3, 0.5)};
  const std::vector<int> tree = maximum_spanning_tree(4, edges);
  EXPECT_EQ(tree, (std::vector<int>{1, 2, 3}));
}

}  // namespace
}  // namespace host3r::infer
