#include "infer/matching.h"

#include <Eigen/Core>

#include <algorithm>
#include <set>
#include <utility>

#include "core/util/check.h"

namespace host3r::infer {

void MatchOptions::check() const {
  if (stride < 1) core::throw_input_error("matching stride must be >= 1, got {}", stride);
  if (max_iterations < 1) core::throw_input_error("matching max_iterations must be >= 1, got {}", max_iterations);
}

DescriptorMap descriptor_map(int width, int height, int dim, const float* desc, const float* conf, size_t item) {
  const size_t n = size_t(width) * size_t(height);
  DescriptorMap m{width, height, dim, {}, {}};
  const float* pd = desc + item * n * size_t(dim);
  m.desc.assign(pd, pd + n * size_t(dim));
  if (conf != nullptr) m.conf.assign(conf + item * n, conf + (item + 1) * n);
  return m;
}

namespace {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The masked pixels of a view and their descriptors as rows.
struct Side {
  std::vector<int> pixels;
  RowMatrix desc;
  std::vector<int> row_of;  // pixel -> row, -1 outside the mask
};

Side side(const DescriptorMap& m, std::span<const uint8_t> mask) {
  Side s;
  s.row_of.assign(size_t(m.num_pixels()), -1);
  for (int p = 0; p < m.num_pixels(); ++p)
    if (mask.empty() || mask[size_t(p)]) {
      s.row_of[size_t(p)] = int(s.pixels.size());
      s.pixels.push_back(p);
    }
  s.desc.resize(Eigen::Index(s.pixels.size()), m.dim);
  for (size_t r = 0; r < s.pixels.size(); ++r)
    for (int c = 0; c < m.dim; ++c) s.desc(Eigen::Index(r), c) = m.desc[size_t(s.pixels[r]) * size_t(m.dim) + size_t(c)];
  return s;
}

// Row of `to` nearest (largest dot product) to each of `from`'s given rows.
std::vector<int> nearest(const Side& from, const std::vector<int>& rows, const Side& to) {
  RowMatrix q(Eigen::Index(rows.size()), from.desc.cols());
  for (size_t k = 0; k < rows.size(); ++k) q.row(Eigen::Index(k)) = from.desc.row(rows[k]);
  const RowMatrix s = q * to.desc.transpose();
  std::vector<int> out(rows.size());
  for (Eigen::Index k = 0; k < s.rows(); ++k) {
    Eigen::Index best = 0;
    s.row(k).maxCoeff(&best);
    out[size_t(k)] = int(best);
  }
  return out;
}

// Reciprocal pairs (row in a, row in b) starting from a's grid rows.
std::vector<std::pair<int, int>> search(const Side& a, const Side& b, const DescriptorMap& map_a,
                                        const MatchOptions& o) {
  std::vector<int> starts;
  for (int v = 0; v < map_a.height; v += o.stride)
    for (int u = 0; u < map_a.width; u += o.stride) {
      const int r = a.row_of[size_t(v * map_a.width + u)];
      if (r >= 0) starts.push_back(r);
    }
  std::vector<std::pair<int, int>> found;
  std::vector<uint8_t> visited(a.pixels.size(), 0);
  for (int r : starts) visited[size_t(r)] = 1;
  for (int it = 0; it < o.max_iterations && !starts.empty(); ++it) {
    const std::vector<int> ab = nearest(a, starts, b);
    const std::vector<int> ba = nearest(b, ab, a);
    std::vector<int> next;
    for (size_t k = 0; k < starts.size(); ++k) {
      if (ba[k] == starts[k]) {
        found.emplace_back(starts[k], ab[k]);
      } else if (!visited[size_t(ba[k])]) {
        visited[size_t(ba[k])] = 1;
        next.push_back(ba[k]);
      }
    }
    starts = std::move(next);
  }
  return found;
}

}  // namespace

std::vector<PixelMatch> reciprocal_matches(const DescriptorMap& a, const DescriptorMap& b,
                                           std::span<const uint8_t> mask_a, std::span<const uint8_t> mask_b,
                                           const MatchOptions& options) {
  options.check();
  HOST3R_CHECK(a.dim > 0 && a.dim == b.dim);
  HOST3R_CHECK(a.desc.size() == size_t(a.num_pixels()) * size_t(a.dim));
  HOST3R_CHECK(b.desc.size() == size_t(b.num_pixels()) * size_t(b.dim));
  HOST3R_CHECK(mask_a.empty() || mask_a.size() == size_t(a.num_pixels()));
  HOST3R_CHECK(mask_b.empty() || mask_b.size() == size_t(b.num_pixels()));
  const Side sa = side(a, mask_a), sb = side(b, mask_b);
  if (sa.pixels.empty() || sb.pixels.empty()) return {};
  std::set<std::pair<int, int>> pairs;
  for (const auto& [ra, rb] : search(sa, sb, a, options)) pairs.emplace(sa.pixels[size_t(ra)], sb.pixels[size_t(rb)]);
  for (const auto& [rb, ra] : search(sb, sa, b, options)) pairs.emplace(sa.pixels[size_t(ra)], sb.pixels[size_t(rb)]);
  std::vector<PixelMatch> out;
  out.reserve(pairs.size());
  for (const auto& [pa, pb] : pairs) {
    float c = 1.0f;
    if (!a.conf.empty()) c = a.conf[size_t(pa)];
    if (!b.conf.empty()) c = a.conf.empty() ? b.conf[size_t(pb)] : std::min(c, b.conf[size_t(pb)]);
    out.push_back({pa, pb, c});
  }
  return out;
}

}  // namespace host3r::infer
