#pragma once
// The view graph of a sequence: which frame pairs go through the network, which of the
// measured edges are kept, and which frames end up connected
// (shared/spec/pose-averaging.md "Pair graph").
// An edge (i, j), i < j, carries the relative pose cam_i_from_cam_j (view j's camera in view i's
// frame: what PnP on the pair (i = view 1, j = view 2) returns), a weight for the averaging,
// and the statistics the filter reads. The paper's learned pair classifier is replaced by a
// filter on the network's own outputs (mean confidence over the mask, PnP inliers and inlier
// ratio); documented in the options.
#include "core/geometry/rigid3.h"

#include <string>
#include <vector>

namespace host3r::infer {

enum class PairSelection {
  kComplete,  // all N (N - 1) / 2 pairs
  kWindow,    // |i - j| <= window (k nearest in time on each side)
  kNearest,   // each frame with its `window` nearest frames in time (|i - j| ascending, the
              // earlier frame first on ties), union over frames; differs from kWindow at the ends
  kSimilar,   // select_similar_pairs: by a cheap per-frame feature before the expensive forwards
  kLadder,    // (i, i + d) for d = 1, 2, 4, ..., 2^(window - 1): every time scale of the video, so
              // the short edges' drift is tied down by longer ones at a cost linear in the frames
};

// Pairs (i, j) with i < j, sorted. window is used by kWindow, kNearest and kLadder (>= 1). kSimilar
// needs features: use select_similar_pairs.
std::vector<std::pair<int, int>> select_pairs(int num_frames, PairSelection selection, int window = 0);

// kSimilar: every consecutive pair (i, i + 1), so the graph stays connected, plus for each frame
// its k most similar other frames by cosine similarity of `features` (one vector per frame, all
// of one length; ties to the earlier frame), union over frames; sorted, i < j. why[p] says how
// pair p was chosen: "consecutive" or "similar" (consecutive wins when both).
std::vector<std::pair<int, int>> select_similar_pairs(const std::vector<std::vector<float>>& features, int k,
                                                      std::vector<std::string>* why = nullptr);

struct PairEdge {
  int i = 0;
  int j = 0;
  core::Rigid3d cam_i_from_cam_j;
  double weight = 1.0;            // edge quality; kappa of the rotation averaging
  int num_correspondences = 0;
  int num_inliers = 0;
  double inlier_ratio = 0.0;
  double mean_confidence = 0.0;   // network confidence over the mask (0 when unknown)
};

struct EdgeFilterOptions {
  int min_inliers = 30;
  double min_inlier_ratio = 0.2;
  double min_mean_confidence = 0.0;  // 0 = not used
  void check() const;                 // throws InputError on out-of-range values
};

struct DroppedEdge {
  int i = 0;
  int j = 0;
  std::string reason;
};

struct EdgeFilterResult {
  std::vector<PairEdge> kept;
  std::vector<DroppedEdge> dropped;
};

EdgeFilterResult filter_edges(const std::vector<PairEdge>& edges, const EdgeFilterOptions& options);

struct ConnectedGraph {
  std::vector<int> frames;          // frames of the largest connected component, ascending
  std::vector<int> isolated;        // all other frames (reported as failed), ascending
  std::vector<int> index_of_frame;  // frame -> position in `frames`, -1 when isolated
  std::vector<PairEdge> edges;      // edges inside the component, with i, j still frame ids
};

// Union-find over frame ids 0 .. n - 1; the root of a set is its smallest id.
class DisjointSets {
 public:
  explicit DisjointSets(int n);
  int find(int x);
  bool unite(int a, int b);  // false when a and b were already in one set

 private:
  std::vector<int> parent_;
};

// Largest connected component (ties: the one holding the smallest frame id).
ConnectedGraph largest_connected_component(int num_frames, const std::vector<PairEdge>& edges);

// Maximum-weight spanning tree (Kruskal): indices into `edges`, num_frames - 1 of them when
// the graph is connected.
std::vector<int> maximum_spanning_tree(int num_frames, const std::vector<PairEdge>& edges);

}  // namespace host3r::infer
