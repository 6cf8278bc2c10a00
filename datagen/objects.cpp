#include "datagen/objects.h"

#include "core/geometry/angles.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/util/check.h"
#include "datagen/mesh_checks.h"

namespace host3r::datagen {

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

struct Part {
  std::vector<Vector3d> v;
  std::vector<Eigen::Vector2f> uv;
  std::vector<Eigen::Vector3i> f;
  int add(const Vector3d& p, double u, double w) {
    v.push_back(p);
    uv.emplace_back(static_cast<float>(u), static_cast<float>(w));
    return static_cast<int>(v.size()) - 1;
  }
};

// Appends a closed part, flipping its faces if it encloses negative volume, and maps its
// uvs into the texture rectangle [u0, u1] x [v0, v1].
void append_part(core::TriangleMesh& mesh, const Part& part, double u0 = 0, double v0 = 0, double u1 = 1,
                 double v1 = 1) {
  double volume = 0;
  for (const auto& f : part.f) volume += part.v[f[0]].dot(part.v[f[1]].cross(part.v[f[2]]));
  const int base = static_cast<int>(mesh.vertices.size());
  for (size_t i = 0; i < part.v.size(); ++i) {
    mesh.vertices.push_back(part.v[i].cast<float>());
    mesh.uvs.emplace_back(static_cast<float>(u0 + (u1 - u0) * part.uv[i].x()),
                          static_cast<float>(v0 + (v1 - v0) * part.uv[i].y()));
  }
  for (const auto& f : part.f) {
    if (volume >= 0) mesh.faces.emplace_back(base + f[0], base + f[1], base + f[2]);
    else mesh.faces.emplace_back(base + f[0], base + f[2], base + f[1]);
  }
}

// Surface of revolution about +z of a profile (r, z) that starts and ends on the axis
// (r = 0) with r > 0 in between.
Part revolve(const std::vector<Vector2d>& profile, int segments) {
  HOST3R_CHECK(profile.size() >= 3 && profile.front().x() == 0.0 && profile.back().x() == 0.0);
  const int m = static_cast<int>(profile.size());
  std::vector<double> arc(m, 0.0);
  for (int i = 1; i < m; ++i) arc[i] = arc[i - 1] + (profile[i] - profile[i - 1]).norm();
  Part p;
  // Grid (m rows x segments+1 columns); the seam column and the pole rows are duplicated
  // positions so that each vertex has one uv.
  std::vector<std::vector<int>> idx(m, std::vector<int>(segments + 1));
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j <= segments; ++j) {
      const double th = 2.0 * core::kPi * (j % segments) / segments;
      const double r = profile[i].x();
      const Vector3d pos(r * std::cos(th), r * std::sin(th), profile[i].y());
      const double u = (i == 0 || i == m - 1) ? std::min(1.0, (j + 0.5) / segments) : static_cast<double>(j) / segments;
      idx[i][j] = p.add(pos, u, arc[i] / arc[m - 1]);
    }
  }
  for (int i = 0; i + 1 < m; ++i) {
    for (int j = 0; j < segments; ++j) {
      const int a = idx[i][j], b = idx[i][j + 1], c = idx[i + 1][j + 1], d = idx[i + 1][j];
      if (i == 0) {
        p.f.emplace_back(a, c, d);
      } else if (i + 1 == m - 1) {
        p.f.emplace_back(a, b, d);
      } else {
        p.f.emplace_back(a, b, c);
        p.f.emplace_back(a, c, d);
      }
    }
  }
  return p;
}

// Superellipsoid with half-axes (a, b, c) and exponents e1 (north-south) and e2 (east-west),
// sampled by radially projecting a subdivided cube (n x n cells per face).
Part superquadric(const Vector3d& half, double e1, double e2, int n) {
  Part p;
  // Face axes: (normal axis, sign, u axis, v axis) with u x v = sign * normal.
  struct Face {
    int normal, u, v;
    int sign;
  };
  const Face faces[6] = {{0, 1, 2, 1}, {0, 2, 1, -1}, {1, 2, 0, 1}, {1, 0, 2, -1}, {2, 0, 1, 1}, {2, 1, 0, -1}};
  for (int fi = 0; fi < 6; ++fi) {
    const Face& fc = faces[fi];
    std::vector<int> idx((n + 1) * (n + 1));
    for (int j = 0; j <= n; ++j) {
      for (int i = 0; i <= n; ++i) {
        // Integer lattice coordinates make shared cube edges bitwise identical.
        std::array<int, 3> lattice{};
        lattice[fc.normal] = fc.sign > 0 ? n : 0;
        lattice[fc.u] = i;
        lattice[fc.v] = j;
        Vector3d c;
        for (int k = 0; k < 3; ++k) c[k] = static_cast<double>(2 * lattice[k] - n) / n;
        const double fxy = std::pow(std::pow(std::abs(c.x()), 2.0 / e2) + std::pow(std::abs(c.y()), 2.0 / e2), e2 / e1);
        const double fv = fxy + std::pow(std::abs(c.z()), 2.0 / e1);
        const double s = std::pow(fv, -e1 / 2.0);
        const Vector3d q = (s * c).cwiseProduct(half);
        const double u = ((fi % 3) + static_cast<double>(i) / n) / 3.0;
        const double w = ((fi / 3) + static_cast<double>(j) / n) / 2.0;
        idx[j * (n + 1) + i] = p.add(q, u, w);
      }
    }
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const int a = idx[j * (n + 1) + i], b = idx[j * (n + 1) + i + 1], c = idx[(j + 1) * (n + 1) + i + 1],
                  d = idx[(j + 1) * (n + 1) + i];
        p.f.emplace_back(a, b, c);
        p.f.emplace_back(a, c, d);
      }
    }
  }
  return p;
}

// Prism of a convex outline (counter-clockwise in xy) between z = -thickness/2 and +thickness/2.
Part extrude_convex(const std::vector<Vector2d>& outline, double thickness) {
  const int n = static_cast<int>(outline.size());
  HOST3R_CHECK(n >= 3);
  Vector2d lo = outline[0], hi = outline[0], centroid = Vector2d::Zero();
  for (const auto& q : outline) {
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
    centroid += q / n;
  }
  const Vector2d span = (hi - lo).cwiseMax(1e-9);
  Part p;
  const double h = 0.5 * thickness;
  for (int side = 0; side < 2; ++side) {
    const double z = side == 0 ? h : -h;
    const double v0 = side == 0 ? 0.5 : 0.0;
    auto cap_uv = [&](const Vector2d& q) { return Vector2d((q - lo).cwiseQuotient(span)); };
    const Vector2d cu = cap_uv(centroid);
    const int center = p.add(Vector3d(centroid.x(), centroid.y(), z), 0.5 * cu.x(), v0 + 0.5 * cu.y());
    std::vector<int> ring(n);
    for (int k = 0; k < n; ++k) {
      const Vector2d u = cap_uv(outline[k]);
      ring[k] = p.add(Vector3d(outline[k].x(), outline[k].y(), z), 0.5 * u.x(), v0 + 0.5 * u.y());
    }
    for (int k = 0; k < n; ++k) {
      if (side == 0) p.f.emplace_back(center, ring[k], ring[(k + 1) % n]);
      else p.f.emplace_back(center, ring[(k + 1) % n], ring[k]);
    }
  }
  double perimeter = 0;
  std::vector<double> at(n + 1, 0.0);
  for (int k = 0; k < n; ++k) at[k + 1] = perimeter += (outline[(k + 1) % n] - outline[k]).norm();
  std::vector<int> bottom(n + 1), top(n + 1);
  for (int k = 0; k <= n; ++k) {
    const Vector2d& q = outline[k % n];
    const double u = 0.5 + 0.5 * at[k] / perimeter;
    bottom[k] = p.add(Vector3d(q.x(), q.y(), -h), u, 0.0);
    top[k] = p.add(Vector3d(q.x(), q.y(), h), u, 1.0);
  }
  for (int k = 0; k < n; ++k) {
    p.f.emplace_back(bottom[k], bottom[k + 1], top[k + 1]);
    p.f.emplace_back(bottom[k], top[k + 1], top[k]);
  }
  return p;
}

// Tube of radius `radius` swept along a polyline, with flat end caps.
Part sweep_tube(const std::vector<Vector3d>& path, double radius, int sides) {
  const int m = static_cast<int>(path.size());
  HOST3R_CHECK(m >= 2);
  Part p;
  std::vector<std::vector<int>> ring(m, std::vector<int>(sides + 1));
  Vector3d prev_normal = Vector3d::Zero();
  std::vector<Vector3d> tangents(m);
  for (int i = 0; i < m; ++i) {
    const Vector3d t = (path[std::min(i + 1, m - 1)] - path[std::max(i - 1, 0)]).normalized();
    tangents[i] = t;
    // Parallel transport of the normal keeps the rings from twisting.
    Vector3d nrm = i == 0 ? t.unitOrthogonal() : Vector3d(prev_normal - t * t.dot(prev_normal)).normalized();
    prev_normal = nrm;
    const Vector3d bin = t.cross(nrm);
    for (int k = 0; k <= sides; ++k) {
      const double a = 2.0 * core::kPi * (k % sides) / sides;
      ring[i][k] = p.add(path[i] + radius * (std::cos(a) * nrm + std::sin(a) * bin), static_cast<double>(k) / sides,
                         static_cast<double>(i) / (m - 1));
    }
  }
  for (int i = 0; i + 1 < m; ++i)
    for (int k = 0; k < sides; ++k) {
      p.f.emplace_back(ring[i][k], ring[i + 1][k], ring[i + 1][k + 1]);
      p.f.emplace_back(ring[i][k], ring[i + 1][k + 1], ring[i][k + 1]);
    }
  // Caps: fans around the end points, oriented along -t at the start and +t at the end.
  for (int end = 0; end < 2; ++end) {
    const int i = end == 0 ? 0 : m - 1;
    const int c = p.add(path[i], 0.5, end);
    for (int k = 0; k < sides; ++k) {
      if (end == 0) p.f.emplace_back(c, ring[i][k], ring[i][k + 1]);
      else p.f.emplace_back(c, ring[i][k + 1], ring[i][k]);
    }
  }
  return p;
}

Vector3d hsv(double h, double s, double v) {
  h = std::fmod(std::fmod(h, 1.0) + 1.0, 1.0) * 6.0;
  const int i = static_cast<int>(h);
  const double f = h - i, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  switch (i) {
    case 0: return {v, t, p};
    case 1: return {q, v, p};
    case 2: return {p, v, t};
    case 3: return {p, q, v};
    case 4: return {t, p, v};
    default: return {v, p, q};
  }
}

Vector3d random_color(core::Rng& rng) { return hsv(rng.uniform(), rng.uniform(0.2, 0.9), rng.uniform(0.25, 0.95)); }

// Smooth value noise on a periodic lattice (tiles across the u seam).
class ValueNoise {
 public:
  ValueNoise(int period, uint64_t seed) : period_(period), table_(static_cast<size_t>(period) * period) {
    core::Rng rng(seed, 0x401e);
    for (auto& v : table_) v = rng.uniform();
  }
  double operator()(double x, double y) const {
    const int xi = static_cast<int>(std::floor(x)), yi = static_cast<int>(std::floor(y));
    const double fx = x - xi, fy = y - yi;
    const double sx = fx * fx * (3 - 2 * fx), sy = fy * fy * (3 - 2 * fy);
    const double a = at(xi, yi), b = at(xi + 1, yi), c = at(xi, yi + 1), d = at(xi + 1, yi + 1);
    return (a * (1 - sx) + b * sx) * (1 - sy) + (c * (1 - sx) + d * sx) * sy;
  }

 private:
  double at(int i, int j) const {
    i = ((i % period_) + period_) % period_;
    j = ((j % period_) + period_) % period_;
    return table_[static_cast<size_t>(j) * period_ + i];
  }
  int period_;
  std::vector<double> table_;
};

void put(core::TextureImage& t, int x, int y, const Vector3d& c) {
  const size_t o = (static_cast<size_t>(y) * t.width + x) * 3;
  for (int k = 0; k < 3; ++k) t.rgb[o + k] = static_cast<uint8_t>(std::clamp(std::lround(255.0 * c[k]), 0L, 255L));
}

Vector3d texel(const core::TextureImage& t, int x, int y) {
  const size_t o = (static_cast<size_t>(y) * t.width + x) * 3;
  return {t.rgb[o] / 255.0, t.rgb[o + 1] / 255.0, t.rgb[o + 2] / 255.0};
}

// Axis-aligned fill, x wrapping around the u seam (labels go round), y clipped.
void fill_rect(core::TextureImage& t, int x0, int y0, int x1, int y1, const Vector3d& c) {
  for (int y = std::max(y0, 0); y < std::min(y1, t.height); ++y)
    for (int x = x0; x < x1; ++x) put(t, ((x % t.width) + t.width) % t.width, y, c);
}

// A product's printed surface: a substrate (plastic, paper or wood grain) under a label band
// carrying panels of printed matter - logos, title and body text in a random glyph set,
// barcodes, ruled tables - so that every side of the object looks different and carries
// corners at several scales, as real packaging does.
core::TextureImage make_product_texture(core::Rng& rng, int size) {
  core::TextureImage t;
  t.width = t.height = size;
  t.rgb.assign(static_cast<size_t>(size) * size * 3, 0);
  const int substrate = static_cast<int>(rng.uniform_int(0, 2));  // 0 plastic, 1 paper, 2 wood
  const Vector3d base = substrate == 2 ? hsv(rng.uniform(0.05, 0.11), rng.uniform(0.45, 0.75), rng.uniform(0.35, 0.8))
                                       : random_color(rng);
  const Vector3d base_dark = base * rng.uniform(0.55, 0.8);
  const uint64_t seed = rng.next_u64();
  const ValueNoise coarse(8, seed), fine(64, seed + 1), warp(4, seed + 2), pores(128, seed + 3);
  const double rings = rng.uniform(10, 30);
  for (int y = 0; y < size; ++y) {
    const double v = 1.0 - (y + 0.5) / size;
    for (int x = 0; x < size; ++x) {
      const double u = (x + 0.5) / size;
      const double f = fine(u * 64, v * 64);
      Vector3d c;
      if (substrate == 0) {
        c = base * (0.92 + 0.06 * coarse(u * 8, v * 8) + 0.04 * f);
      } else if (substrate == 1) {
        c = base * (0.84 + 0.1 * f + 0.06 * pores(u * 128, v * 128));
      } else {
        const double r = v * rings + 1.5 * warp(u * 4, v * 4) + 0.15 * f;
        const double band = 0.5 + 0.5 * std::cos(2 * std::numbers::pi * r);
        c = (base + (base_dark - base) * std::pow(band, 3.0)) * (0.9 + 0.1 * pores(u * 128, v * 128));
      }
      put(t, x, y, c);
    }
  }

  // Label band (rows y0..y1), light or dark, ruled at its edges in an accent colour.
  const int y0 = static_cast<int>(size * rng.uniform(0.12, 0.3)), y1 = static_cast<int>(size * rng.uniform(0.7, 0.88));
  const bool dark = rng.bernoulli(0.35);
  const Vector3d paper = dark ? hsv(rng.uniform(), rng.uniform(0.3, 0.9), rng.uniform(0.1, 0.3))
                              : hsv(rng.uniform(), rng.uniform(0.0, 0.25), rng.uniform(0.8, 0.97));
  const Vector3d ink = dark ? hsv(rng.uniform(), rng.uniform(0.0, 0.2), rng.uniform(0.85, 1.0))
                            : hsv(rng.uniform(), rng.uniform(0.3, 1.0), rng.uniform(0.05, 0.3));
  const Vector3d accent = hsv(rng.uniform(), rng.uniform(0.6, 1.0), rng.uniform(0.55, 0.95));
  const Vector3d accent2 = hsv(rng.uniform(), rng.uniform(0.6, 1.0), rng.uniform(0.55, 0.95));
  fill_rect(t, 0, y0, size, y1, paper);
  const int rule = std::max(1, size / 128);
  fill_rect(t, 0, y0, size, y0 + rule, accent);
  fill_rect(t, 0, y1 - rule, size, y1, accent);

  // Glyphs: 5 x 7 bit patterns of a random "font" (40 glyphs), drawn at `bit` texels per bit.
  std::array<uint64_t, 40> font{};
  for (auto& g : font) {
    g = rng.next_u64();
    g |= 1ull << rng.uniform_int(0, 34);  // never an empty glyph
  }
  const auto glyph = [&](int x0, int ytop, int bit, int id, const Vector3d& c) {
    for (int gy = 0; gy < 7; ++gy)
      for (int gx = 0; gx < 5; ++gx)
        if ((font[static_cast<size_t>(id)] >> (gy * 5 + gx)) & 1u)
          fill_rect(t, x0 + gx * bit, ytop + gy * bit, x0 + (gx + 1) * bit, ytop + (gy + 1) * bit, c);
  };
  // One line of words from x0 to x1 at row ytop; returns nothing, clips at x1.
  const auto text_line = [&](int x0, int x1, int ytop, int bit, const Vector3d& c) {
    int x = x0;
    while (true) {
      const int letters = static_cast<int>(rng.uniform_int(2, 8));
      if (x + letters * 6 * bit > x1) break;
      for (int k = 0; k < letters; ++k, x += 6 * bit) glyph(x, ytop, bit, static_cast<int>(rng.uniform_int(0, 39)), c);
      x += 4 * bit;
    }
  };

  const int panels = static_cast<int>(rng.uniform_int(2, 4));
  const int panel_w = size / panels, band_h = y1 - y0;
  const int body_bit = std::max(1, size / 340), title_bit = std::max(2, size / 160);
  for (int p = 0; p < panels; ++p) {
    const int px0 = p * panel_w + panel_w / 16, px1 = (p + 1) * panel_w - panel_w / 16;
    int y = y0 + band_h / 12;
    // Logo: a disk or ring with an inner mark, left of the title.
    const int r = std::max(3, static_cast<int>(std::min(band_h * 0.12, panel_w * 0.12)));
    const int cx = px0 + r, cy = y + r;
    const bool ring = rng.bernoulli(0.5);
    const int sides = static_cast<int>(rng.uniform_int(3, 6));
    const double spin = rng.uniform(0, 2 * std::numbers::pi);
    for (int yy = cy - r; yy <= cy + r; ++yy)
      for (int xx = cx - r; xx <= cx + r; ++xx) {
        if (yy < 0 || yy >= size) continue;
        const double dx = xx - cx, dy = yy - cy, d = std::hypot(dx, dy);
        const bool in_logo = d <= r && !(ring && d < 0.72 * r);
        // Inner mark: a regular polygon inside the ring / over the disk.
        const double a = std::atan2(dy, dx) - spin;
        const double sector = 2 * std::numbers::pi / sides;
        const double apothem = 0.55 * r * std::cos(sector / 2) /
                               std::cos(std::fmod(std::fmod(a, sector) + sector, sector) - sector / 2);
        const bool in_mark = d <= apothem;
        if (in_mark) fill_rect(t, xx, yy, xx + 1, yy + 1, ring ? accent2 : paper);
        else if (in_logo) fill_rect(t, xx, yy, xx + 1, yy + 1, accent);
      }
    text_line(cx + 2 * r, px1, cy - 4 * title_bit, title_bit, p % 2 ? accent2 : ink);
    y += 2 * r + band_h / 16;
    // Body text.
    const int lines = static_cast<int>(rng.uniform_int(3, 7));
    for (int l = 0; l < lines && y + 9 * body_bit < y1 - band_h / 4; ++l, y += 10 * body_bit)
      text_line(px0, px1 - static_cast<int>(rng.uniform(0, 0.4) * (px1 - px0)), y, body_bit, ink);
    y += 3 * body_bit;
    const int kind = static_cast<int>(rng.uniform_int(0, 2));
    if (kind == 0) {
      // Barcode: bars of 1-4 units, digits below.
      const int unit = body_bit, h = std::max(4, (y1 - y) / 3);
      int x = px0;
      const int xend = px0 + (px1 - px0) / 2;
      for (bool bar = true; x < xend; bar = !bar) {
        const int w = unit * static_cast<int>(rng.uniform_int(1, 4));
        if (bar) fill_rect(t, x, y, x + w, y + h, ink);
        x += w;
      }
      text_line(px0, xend, y + h + 2 * body_bit, body_bit, ink);
      y += h + 12 * body_bit;
    } else if (kind == 1) {
      // Ruled table: rows of short text between lines.
      const int row_h = 10 * body_bit;
      const int rows = static_cast<int>(rng.uniform_int(3, 6));
      for (int k = 0; k < rows && y + row_h < y1 - rule * 2; ++k, y += row_h) {
        fill_rect(t, px0, y, px1, y + std::max(1, body_bit / 2), ink);
        text_line(px0 + body_bit, (px0 + px1) / 2, y + 2 * body_bit, body_bit, ink);
        text_line((px0 + px1) / 2 + 4 * body_bit, px1, y + 2 * body_bit, body_bit, ink);
      }
    } else {
      // A coloured badge with one word in it.
      const int bw = (px1 - px0) / 3, bh = 12 * title_bit / 2;
      fill_rect(t, px1 - bw, y, px1, y + bh, accent2);
      text_line(px1 - bw + title_bit, px1 - title_bit, y + (bh - 7 * body_bit) / 2, body_bit, paper);
      y += bh + 4 * body_bit;
    }
    // The rest of the panel: more body text.
    for (; y + 9 * body_bit < y1 - 2 * rule; y += 10 * body_bit)
      text_line(px0, px1 - static_cast<int>(rng.uniform(0, 0.3) * (px1 - px0)), y, body_bit, ink);
  }
  // Small print on the substrate above and below the band (lot numbers, embossing).
  const Vector3d emboss = texel(t, 0, 0) * 0.6;
  for (int x0 = 0; x0 < size; x0 += size / 3) {
    text_line(x0 + size / 24, x0 + size / 6, y0 / 2, body_bit, emboss);
    text_line(x0 + size / 12, x0 + size / 4, (y1 + size) / 2, body_bit, emboss);
  }
  return t;
}

double sample_size(core::Rng& rng, double lo, double hi, const ObjectOptions& o) {
  double a = std::max(lo, o.min_size), b = std::min(hi, o.max_size);
  if (a > b) a = b = std::clamp(0.5 * (lo + hi), o.min_size, o.max_size);
  return rng.uniform(a, b);
}

std::vector<Vector2d> rounded_rectangle(double length, double width, double radius, int corner_steps) {
  std::vector<Vector2d> out;
  const double hx = 0.5 * length - radius, hy = 0.5 * width - radius;
  const Vector2d centers[4] = {{hx, -hy}, {hx, hy}, {-hx, hy}, {-hx, -hy}};
  for (int c = 0; c < 4; ++c)
    for (int k = 0; k <= corner_steps; ++k) {
      const double a = -core::kPi / 2 + c * core::kPi / 2 + (core::kPi / 2) * k / corner_steps;
      out.push_back(centers[c] + radius * Vector2d(std::cos(a), std::sin(a)));
    }
  return out;
}

void finish(core::TriangleMesh& mesh, const char* category, core::Rng& rng, TextureStyle style, const ObjectOptions& o) {
  const core::Aabb3f box = core::bounds(mesh);
  const Eigen::Vector3f c = box.center();
  for (auto& v : mesh.vertices) v -= c;
  core::compute_vertex_normals(mesh);
  mesh.texture = make_texture(o.texture_style.value_or(style), rng, o.texture_size);
  mesh.name = fmt::format("procedural/{}", category);
}

TextureStyle pick(core::Rng& rng, std::initializer_list<TextureStyle> styles) {
  const int i = static_cast<int>(rng.uniform_int(0, static_cast<int64_t>(styles.size()) - 1));
  return *(styles.begin() + i);
}

}  // namespace

std::string_view category_name(ObjectCategory category) { return kObjectCategoryNames[static_cast<int>(category)]; }

ObjectCategory parse_category(std::string_view name) {
  for (int i = 0; i < kNumObjectCategories; ++i)
    if (kObjectCategoryNames[i] == name) return static_cast<ObjectCategory>(i);
  core::throw_input_error("unknown object category '{}' (expected one of: {})", name,
                          fmt::join(kObjectCategoryNames, ", "));
}

TextureStyle parse_texture_style(std::string_view name) {
  static constexpr std::array<std::string_view, 6> kNames = {"solid", "stripes", "checker", "noise", "label", "product"};
  for (size_t i = 0; i < kNames.size(); ++i)
    if (kNames[i] == name) return static_cast<TextureStyle>(i);
  core::throw_input_error("unknown texture style '{}' (expected one of: {})", name, fmt::join(kNames, ", "));
}

core::TextureImage make_texture(TextureStyle style, core::Rng& rng, int size) {
  HOST3R_CHECK(size >= 4);
  if (style == TextureStyle::kProduct) return make_product_texture(rng, size);
  core::TextureImage t;
  t.width = t.height = size;
  t.rgb.assign(static_cast<size_t>(size) * size * 3, 0);
  const Vector3d a = random_color(rng), b = random_color(rng), ink = random_color(rng) * 0.3;
  const uint64_t noise_seed = rng.next_u64();
  const int stripes = static_cast<int>(rng.uniform_int(3, 12));
  const int checks = static_cast<int>(rng.uniform_int(2, 10));
  const bool vertical = rng.bernoulli(0.5);
  const double band_lo = rng.uniform(0.2, 0.4), band_hi = rng.uniform(0.6, 0.8);
  const int lines = static_cast<int>(rng.uniform_int(2, 5));
  const int period = 8;
  const ValueNoise coarse(period, noise_seed), fine_noise(4 * period, noise_seed + 1), dashes(40, noise_seed + 2);
  for (int y = 0; y < size; ++y) {
    const double v = 1.0 - (y + 0.5) / size;
    for (int x = 0; x < size; ++x) {
      const double u = (x + 0.5) / size;
      const double grain = coarse(u * period, v * period);
      Vector3d c = a;
      switch (style) {
        case TextureStyle::kSolid: c = a * (0.92 + 0.08 * grain); break;
        case TextureStyle::kStripes: c = (static_cast<int>((vertical ? u : v) * stripes * 2) % 2) ? a : b; break;
        case TextureStyle::kChecker:
          c = ((static_cast<int>(u * checks) + static_cast<int>(v * checks)) % 2) ? a : b;
          break;
        case TextureStyle::kNoise: {
          const double fine = fine_noise(u * 4 * period, v * 4 * period);
          const double n = 0.65 * grain + 0.35 * fine;
          c = (1 - n) * a + n * b;
          break;
        }
        case TextureStyle::kProduct: break;  // make_product_texture, above
        case TextureStyle::kLabel: {
          if (v > band_lo && v < band_hi) {
            c = b;
            // "Text": short ink dashes on a few lines inside the band.
            const double lv = (v - band_lo) / (band_hi - band_lo);
            const double line_pos = lv * (lines + 1);
            const int line = static_cast<int>(line_pos);
            if (line >= 1 && line <= lines && line_pos - line < 0.35 && u > 0.1 && u < 0.6 &&
                dashes(u * 40, line) > 0.35)
              c = ink;
          } else {
            c = a * (0.9 + 0.1 * grain);
          }
          break;
        }
      }
      put(t, x, y, c);
    }
  }
  return t;
}

core::TriangleMesh make_object(ObjectCategory category, core::Rng& rng, const ObjectOptions& o) {
  core::TriangleMesh mesh;
  const int seg = o.radial_segments;
  switch (category) {
    case ObjectCategory::kBottle: {
      const double h = sample_size(rng, 0.15, 0.25, o);
      const double r = h * rng.uniform(0.14, 0.2), rn = r * rng.uniform(0.3, 0.45);
      const double zs = h * rng.uniform(0.5, 0.65), zn = h * rng.uniform(0.75, 0.82), zc = h * 0.9;
      const double rc = rn * 1.15;
      std::vector<Vector2d> prof = {{0, 0}, {r - 0.004, 0}, {r, 0.004}, {r, zs}};
      for (int k = 1; k <= 8; ++k) {
        const double t = k / 8.0, s = 0.5 - 0.5 * std::cos(core::kPi * t);
        prof.emplace_back(r + (rn - r) * s, zs + (zn - zs) * t);
      }
      prof.insert(prof.end(), {{rn, zc}, {rc, zc}, {rc, h - 0.002}, {rc - 0.002, h}, {0, h}});
      append_part(mesh, revolve(prof, seg));
      finish(mesh, "bottle", rng, pick(rng, {TextureStyle::kLabel, TextureStyle::kLabel, TextureStyle::kSolid}), o);
      break;
    }
    case ObjectCategory::kMug: {
      const double size = sample_size(rng, 0.08, 0.13, o);
      // The handle sticks out beyond the body: fit the largest side to `size`.
      const double h = size * rng.uniform(0.8, 1.0);
      const double r = std::min(h * rng.uniform(0.36, 0.46), 0.5 * size / 1.45);
      const double t = 0.004, tb = 0.006;
      std::vector<Vector2d> prof = {{0, 0}, {r - 0.003, 0}, {r, 0.003}, {r, h}, {r - t, h}, {r - t, tb}, {0, tb}};
      append_part(mesh, revolve(prof, seg), 0, 0, 1, 0.8);
      const double tube = rng.uniform(0.005, 0.007);
      const double reach = std::clamp(0.5 * size - r, 0.018, 0.035) - tube;
      const double zc = 0.5 * h, hz = h * rng.uniform(0.25, 0.33);
      std::vector<Vector3d> path;
      for (int k = 0; k <= 16; ++k) {
        const double a = core::kPi * k / 16.0;
        path.emplace_back(r - 0.002 + reach * std::sin(a), 0.0, zc - hz * std::cos(a));
      }
      append_part(mesh, sweep_tube(path, tube, 16), 0, 0.8, 1, 1.0);
      finish(mesh, "mug", rng, pick(rng, {TextureStyle::kSolid, TextureStyle::kStripes, TextureStyle::kNoise}), o);
      break;
    }
    case ObjectCategory::kCan: {
      const double h = sample_size(rng, 0.08, 0.16, o);
      const double r = std::min(h * rng.uniform(0.25, 0.4), 0.5 * h);
      std::vector<Vector2d> prof = {{0, 0.003},      {r - 0.006, 0.003}, {r - 0.004, 0},   {r - 0.002, 0},
                                    {r, 0.006},      {r, h - 0.008},     {r - 0.003, h - 0.003},
                                    {r - 0.003, h},  {r - 0.005, h},     {r - 0.006, h - 0.002}, {0, h - 0.002}};
      append_part(mesh, revolve(prof, seg));
      finish(mesh, "can", rng, TextureStyle::kLabel, o);
      break;
    }
    case ObjectCategory::kJar: {
      const double size = sample_size(rng, 0.07, 0.16, o);
      double h = rng.uniform(0.8, 1.4), r = 0.5;
      const double scale = size / std::max(h, 2 * r);
      h *= scale;
      r *= scale;
      std::vector<Vector2d> prof = {{0, 0},          {r - 0.004, 0},       {r, 0.004},        {r, 0.76 * h},
                                    {0.86 * r, 0.82 * h}, {0.86 * r, 0.85 * h}, {0.93 * r, 0.85 * h}, {0.93 * r, h - 0.003},
                                    {0.9 * r, h},    {0, h}};
      append_part(mesh, revolve(prof, seg));
      finish(mesh, "jar", rng, pick(rng, {TextureStyle::kLabel, TextureStyle::kNoise}), o);
      break;
    }
    case ObjectCategory::kBowl: {
      const double d = sample_size(rng, 0.10, 0.20, o);
      const double r = 0.5 * d, h = d * rng.uniform(0.3, 0.42), t = 0.005, tb = 0.007;
      const double rf = r * rng.uniform(0.35, 0.5);
      const double phi0 = std::asin(rf / r);
      std::vector<Vector2d> prof = {{0, 0}, {rf, 0}};
      const double z0 = 1 - std::cos(phi0);
      for (int k = 0; k <= 12; ++k) {
        const double phi = phi0 + (core::kPi / 2 - phi0) * k / 12.0;
        prof.emplace_back(r * std::sin(phi), 0.004 + (h - 0.004) * (1 - std::cos(phi) - z0) / (1 - z0));
      }
      for (int k = 12; k >= 1; --k) {
        const double phi = (core::kPi / 2) * k / 12.0;
        prof.emplace_back((r - t) * std::sin(phi), tb + (h - tb) * (1 - std::cos(phi)));
      }
      prof.emplace_back(0, tb);
      append_part(mesh, revolve(prof, seg));
      finish(mesh, "bowl", rng, pick(rng, {TextureStyle::kSolid, TextureStyle::kNoise, TextureStyle::kStripes}), o);
      break;
    }
    case ObjectCategory::kBox: {
      const double size = sample_size(rng, 0.05, 0.20, o);
      const Vector3d half = 0.5 * size * Vector3d(1.0, rng.uniform(0.3, 1.0), rng.uniform(0.2, 0.8));
      const double e = rng.uniform(0.08, 0.25);
      append_part(mesh, superquadric(half, e, e, o.grid));
      finish(mesh, "box", rng, pick(rng, {TextureStyle::kChecker, TextureStyle::kNoise, TextureStyle::kLabel}), o);
      break;
    }
    case ObjectCategory::kPhone: {
      const double len = sample_size(rng, 0.12, 0.17, o);
      const double w = len * rng.uniform(0.45, 0.52), thick = rng.uniform(0.007, 0.011);
      append_part(mesh, extrude_convex(rounded_rectangle(len, w, rng.uniform(0.006, 0.012), 6), thick));
      finish(mesh, "phone", rng, pick(rng, {TextureStyle::kSolid, TextureStyle::kNoise}), o);
      break;
    }
    case ObjectCategory::kRemote: {
      const double len = sample_size(rng, 0.14, 0.22, o);
      const Vector3d half = 0.5 * Vector3d(len, rng.uniform(0.035, 0.055), rng.uniform(0.015, 0.025));
      append_part(mesh, superquadric(half, rng.uniform(0.3, 0.5), rng.uniform(0.2, 0.4), o.grid));
      finish(mesh, "remote", rng, pick(rng, {TextureStyle::kSolid, TextureStyle::kNoise}), o);
      break;
    }
    case ObjectCategory::kKnife: {
      const double len = sample_size(rng, 0.15, 0.25, o);
      const double lh = len * rng.uniform(0.38, 0.45), lb = len - lh;
      const Vector3d half(0.5 * lh, 0.5 * rng.uniform(0.018, 0.026), 0.5 * rng.uniform(0.012, 0.018));
      Part handle = superquadric(half, 0.5, 0.4, o.grid);
      for (auto& v : handle.v) v.x() -= 0.5 * lh;  // handle on x in [-lh, 0]
      append_part(mesh, handle, 0.5, 0, 1, 1);
      const double bh = rng.uniform(0.016, 0.03), bt = rng.uniform(0.0015, 0.0025);
      // Convex blade outline: straight spine on top, curved edge rising to the tip.
      std::vector<Vector2d> outline;
      const double x0 = -0.01;  // 1 cm tang inside the handle
      outline.emplace_back(x0, -0.5 * bh);
      for (int k = 0; k <= 10; ++k) {
        const double t = k / 10.0;
        outline.emplace_back(x0 + (lb - x0) * (0.6 + 0.4 * t),
                             -0.5 * bh + bh * (1 - std::sqrt(std::max(0.0, 1 - t * t))));
      }
      outline.emplace_back(x0, 0.5 * bh);
      Part blade = extrude_convex(outline, bt);
      append_part(mesh, blade, 0, 0, 0.5, 1);
      finish(mesh, "knife", rng, TextureStyle::kNoise, o);
      break;
    }
    case ObjectCategory::kBall: {
      const double d = sample_size(rng, 0.04, 0.12, o);
      const Vector3d half = 0.5 * d * Vector3d(1.0, rng.uniform(0.93, 1.0), rng.uniform(0.93, 1.0));
      append_part(mesh, superquadric(half, 1.0, 1.0, o.grid));
      finish(mesh, "ball", rng, pick(rng, {TextureStyle::kStripes, TextureStyle::kChecker, TextureStyle::kSolid}), o);
      break;
    }
  }
  return mesh;
}

core::TriangleMesh make_random_object(core::Rng& rng, const ObjectOptions& options) {
  const auto c = static_cast<ObjectCategory>(rng.uniform_int(0, kNumObjectCategories - 1));
  return make_object(c, rng, options);
}

}  // namespace host3r::datagen
