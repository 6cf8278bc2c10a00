#include "infer/pair_graph.h"

#include "core/util/check.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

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
  // Ladder 3 on 6 frames: offsets 1, 2 and 4.
  const auto l = select_pairs(6, PairSelection::kLadder, 3);
  const std::vector<std::pair<int, int>> ladder = {{0, 1}, {0, 2}, {0, 4}, {1, 2}, {1, 3}, {1, 5},
                                                   {2, 3}, {2, 4}, {3, 4}, {3, 5}, {4, 5}};
  EXPECT_EQ(l, ladder);
  // Offsets past the video are dropped; 60 frames with ladder:6 = 59 + 58 + 56 + 52 + 44 + 28.
  EXPECT_EQ(select_pairs(6, PairSelection::kLadder, 10), select_pairs(6, PairSelection::kLadder, 3));
  EXPECT_EQ(select_pairs(60, PairSelection::kLadder, 6).size(), 297u);
  EXPECT_THROW(select_pairs(5, PairSelection::kLadder, 0), core::InputError);
}

// Frames on a circle visited in a shuffled order (so time order says nothing), feature = the
// viewing direction: similar:2 picks the angular neighbours, keeps the consecutive chain, and
// says why each pair was chosen.
TEST(PairGraph, SimilarPairsFollowTheFeaturesAndStayConnected) {
  const int n = 12;
  const std::vector<int> angle_step = {0, 7, 3, 10, 1, 5, 9, 2, 11, 6, 4, 8};  // frame f at 30 deg x angle_step[f]
  std::vector<std::vector<float>> features;
  for (int f = 0; f < n; ++f) {
    const double a = angle_step[size_t(f)] * 30.0 * M_PI / 180.0;
    features.push_back({float(std::cos(a)), float(std::sin(a)), 0.0f});
  }
  std::vector<std::string> why;
  const auto pairs = select_similar_pairs(features, 2, &why);
  ASSERT_EQ(pairs.size(), why.size());
  int similar = 0;
  for (size_t p = 0; p < pairs.size(); ++p) {
    const auto [i, j] = pairs[p];
    ASSERT_LT(i, j);
    const int d = std::abs(angle_step[size_t(i)] - angle_step[size_t(j)]);
    const int steps = std::min(d, n - d);
    if (why[p] == "similar") {
      ++similar;
      EXPECT_EQ(steps, 1) << i << "-" << j;  // the two angular neighbours of every frame
    } else {
      EXPECT_EQ(why[p], "consecutive");
      EXPECT_EQ(j, i + 1);
    }
  }
  // Every frame's two angular neighbours: the 12 edges of the circle (those between consecutive
  // frames listed as consecutive).
  int circle = 0;
  for (const auto& [i, j] : pairs) {
    const int d = std::abs(angle_step[size_t(i)] - angle_step[size_t(j)]);
    circle += std::min(d, n - d) == 1;
  }
  EXPECT_EQ(circle, 12);
  EXPECT_GT(similar, 0);
  for (int f = 0; f + 1 < n; ++f) EXPECT_NE(std::find(pairs.begin(), pairs.end(), std::pair{f, f + 1}), pairs.end());
  EXPECT_THROW(select_similar_pairs(features, 0), core::InputError);
  EXPECT_THROW(select_pairs(5, PairSelection::kSimilar, 2), core::InputError);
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
