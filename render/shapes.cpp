#include "render/shapes.h"

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <numbers>

#include "core/util/check.h"

namespace host3r::render {

core::TriangleMesh make_icosphere(float radius, int subdivisions) {
  HOST3R_CHECK(radius > 0 && subdivisions >= 0 && subdivisions <= 8);
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      v.push_back((v[static_cast<size_t>(a)] + v[static_cast<size_t>(b)]).normalized());
      const int id = static_cast<int>(v.size() - 1);
      midpoint.emplace(key, id);
      return id;
    };
    std::vector<Eigen::Vector3i> next;
    next.reserve(f.size() * 4);
    for (const auto& tri : f) {
      const int a = mid(tri[0], tri[1]), b = mid(tri[1], tri[2]), c = mid(tri[2], tri[0]);
      next.emplace_back(tri[0], a, c);
      next.emplace_back(tri[1], b, a);
      next.emplace_back(tri[2], c, b);
      next.emplace_back(a, b, c);
    }
    f = std::move(next);
  }
  core::TriangleMesh mesh;
  mesh.name = "icosphere";
  for (const auto& p : v) {
    mesh.vertices.push_back((p * radius).cast<float>());
    mesh.normals.push_back(p.cast<float>());
    const double lon = std::atan2(p.y(), p.x());
    const double lat = std::asin(std::clamp(p.z(), -1.0, 1.0));
    mesh.uvs.emplace_back(float(0.5 + lon / (2 * std::numbers::pi)), float(0.5 + lat / std::numbers::pi));
  }
  mesh.faces = std::move(f);
  return mesh;
}

core::TriangleMesh make_box(const Eigen::Vector3f& h) {
  core::TriangleMesh mesh;
  mesh.name = "box";
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {1, -1}) {
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      n[axis] = float(sign);
      // Two tangents with t1 x t2 = n so the quad winds counter-clockwise seen from outside.
      Eigen::Vector3f t1 = Eigen::Vector3f::Zero();
      t1[(axis + 1) % 3] = 1.0f;
      const Eigen::Vector3f t2 = n.cross(t1);
      const int base = static_cast<int>(mesh.vertices.size());
      const float corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
      for (const auto& c : corners) {
        const Eigen::Vector3f p = n + c[0] * t1 + c[1] * t2;
        mesh.vertices.push_back(p.cwiseProduct(h));
        mesh.normals.push_back(n);
        mesh.uvs.emplace_back(0.5f * (c[0] + 1), 0.5f * (c[1] + 1));
      }
      mesh.faces.emplace_back(base, base + 1, base + 2);
      mesh.faces.emplace_back(base, base + 2, base + 3);
    }
  }
  return mesh;
}

core::TriangleMesh make_plane(float half_x, float half_y, int segments) {
  HOST3R_CHECK(segments >= 1);
  core::TriangleMesh mesh;
  mesh.name = "plane";
  const int n = segments + 1;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const float s = float(i) / float(segments), t = float(j) / float(segments);
      mesh.vertices.emplace_back((2 * s - 1) * half_x, (2 * t - 1) * half_y, 0.0f);
      mesh.normals.emplace_back(0.0f, 0.0f, 1.0f);
      mesh.uvs.emplace_back(s, t);
    }
  }
  for (int j = 0; j < segments; ++j) {
    for (int i = 0; i < segments; ++i) {
      const int a = j * n + i, b = a + 1, c = a + n + 1, d = a + n;
      mesh.faces.emplace_back(a, b, c);
      mesh.faces.emplace_back(a, c, d);
    }
  }
  return mesh;
}

core::TriangleMesh make_capsule(float radius, float length, int slices, int stacks) {
  HOST3R_CHECK(radius > 0 && length >= 0 && slices >= 3 && stacks >= 1);
  core::TriangleMesh mesh;
  mesh.name = "capsule";
  // Rings from the bottom pole to the top pole; the two equator rings are offset by length.
  const int rings = 2 * stacks + 2;
  for (int r = 0; r < rings; ++r) {
    const bool top = r > stacks;
    const int k = top ? r - 1 : r;  // 0..2*stacks+... latitude index
    const double lat = -std::numbers::pi / 2 + std::numbers::pi * double(k) / double(2 * stacks);
    const double z_offset = top ? 0.5 * length : -0.5 * length;
    for (int s = 0; s <= slices; ++s) {
      const double lon = 2 * std::numbers::pi * double(s) / double(slices);
      const Eigen::Vector3d n(std::cos(lat) * std::cos(lon), std::cos(lat) * std::sin(lon), std::sin(lat));
      mesh.vertices.push_back((radius * n + Eigen::Vector3d(0, 0, z_offset)).cast<float>());
      mesh.normals.push_back(n.cast<float>());
      mesh.uvs.emplace_back(float(s) / float(slices), float(r) / float(rings - 1));
    }
  }
  const int row = slices + 1;
  for (int r = 0; r + 1 < rings; ++r) {
    for (int s = 0; s < slices; ++s) {
      const int a = r * row + s, b = a + 1, c = a + row + 1, d = a + row;
      if (r != 0) mesh.faces.emplace_back(a, b, c);
      if (r + 2 != rings) mesh.faces.emplace_back(a, c, d);
    }
  }
  return mesh;
}

core::TextureImage make_checker_texture(int size, int cells, const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
  HOST3R_CHECK(size > 0 && cells > 0);
  core::TextureImage tex;
  tex.width = size;
  tex.height = size;
  tex.rgb.resize(static_cast<size_t>(size) * static_cast<size_t>(size) * 3);
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const bool odd = ((x * cells / size) + (y * cells / size)) % 2 == 1;
      const Eigen::Vector3i& c = odd ? b : a;
      for (int k = 0; k < 3; ++k) {
        tex.rgb[(static_cast<size_t>(y) * static_cast<size_t>(size) + static_cast<size_t>(x)) * 3 + static_cast<size_t>(k)] =
            static_cast<uint8_t>(c[k]);
      }
    }
  }
  return tex;
}

}  // namespace host3r::render
