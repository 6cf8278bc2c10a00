#include "recon/neural_sdf.h"

#include <algorithm>
#include <cmath>

#include "core/geometry/angles.h"
#include "core/geometry/so3.h"
#include "core/util/check.h"
#include "core/util/log.h"
#include "core/util/rng.h"
#include "core/util/timer.h"
#include "nn/autograd/graph.h"
#include "nn/autograd/ops.h"
#include "nn/optim/adamw.h"

namespace host3r::recon {
namespace {

using nn::Tensor;

struct Linear {
  Tensor w, b;
};

Linear make_linear(int in, int out, core::Rng& rng) {
  const float bound = 1.0f / std::sqrt(float(in));
  Linear l{Tensor::uniform({out, in}, rng, -bound, bound), Tensor::zeros({out})};
  l.w.set_requires_grad();
  l.b.set_requires_grad();
  return l;
}

struct Model {
  std::vector<Linear> sdf;  // hidden layers, then the output layer (1 + feature)
  Linear color0, color1;
  Tensor log_s;
  int feature = 0;
  std::vector<Tensor> params() const {
    std::vector<Tensor> p;
    for (const auto& l : sdf) p.insert(p.end(), {l.w, l.b});
    p.insert(p.end(), {color0.w, color0.b, color1.w, color1.b, log_s});
    return p;
  }
};

int encoding_size(int frequencies) { return 3 + 6 * frequencies; }

// The positional encoding's bands with their weights: band k (sin and cos of 2^k pi u) scaled
// by weight[k]. BARF's coarse-to-fine schedule (Lin et al., ICCV 2021): with alpha in [0, L],
// weight[k] = (1 - cos(pi clamp(alpha - k, 0, 1))) / 2, so bands switch on one after another;
// alpha = L is the plain encoding.
struct Encoding {
  std::vector<float> weight;  // one per frequency band
  int frequencies() const { return static_cast<int>(weight.size()); }
  int size() const { return encoding_size(frequencies()); }
};

// The encoding of iteration `it`: alpha rises from 0 to L = o.frequencies over the first
// o.anneal_iterations iterations (anneal_iterations 0: alpha = L from the start).
Encoding encoding_at(const NeuralOptions& o, int it) {
  const int L = o.frequencies;
  const double alpha =
      o.anneal_iterations <= 0 ? double(L) : double(L) * std::clamp(double(it) / o.anneal_iterations, 0.0, 1.0);
  Encoding e;
  for (int k = 0; k < L; ++k)
    e.weight.push_back(float(0.5 * (1.0 - std::cos(M_PI * std::clamp(alpha - k, 0.0, 1.0)))));
  return e;
}

// Rows [u, w_k sin(2^k pi u), w_k cos(2^k pi u)] per point.
std::vector<float> encode(const std::vector<Eigen::Vector3f>& u, const Encoding& e) {
  const int n = e.size();
  std::vector<float> out(u.size() * n);
  for (size_t i = 0; i < u.size(); ++i) {
    float* row = out.data() + i * n;
    for (int d = 0; d < 3; ++d) row[d] = u[i][d];
    for (int k = 0; k < e.frequencies(); ++k) {
      const float f = float(M_PI) * float(1 << k), w = e.weight[k];
      for (int d = 0; d < 3; ++d) {
        row[3 + 6 * k + d] = w * std::sin(f * u[i][d]);
        row[3 + 6 * k + 3 + d] = w * std::cos(f * u[i][d]);
      }
    }
  }
  return out;
}

// d loss / d u of one point from d loss / d encoding row.
Eigen::Vector3f encoding_backward(const Eigen::Vector3f& u, const float* g, const Encoding& e) {
  Eigen::Vector3f du(g[0], g[1], g[2]);
  for (int k = 0; k < e.frequencies(); ++k) {
    const float f = float(M_PI) * float(1 << k), w = e.weight[k];
    if (w == 0.0f) continue;
    for (int d = 0; d < 3; ++d)
      du[d] += w * f * (g[3 + 6 * k + d] * std::cos(f * u[d]) - g[3 + 6 * k + 3 + d] * std::sin(f * u[d]));
  }
  return du;
}

Tensor sdf_forward(const Model& m, const Tensor& enc) {
  Tensor h = enc;
  for (size_t l = 0; l + 1 < m.sdf.size(); ++l) h = nn::gelu(nn::linear(h, m.sdf[l].w, m.sdf[l].b));
  return nn::linear(h, m.sdf.back().w, m.sdf.back().b);
}

Tensor color_forward(const Model& m, const Tensor& feat, const Tensor& dirs) {
  const Tensor h = nn::gelu(nn::linear(nn::concat({feat, dirs}, 1), m.color0.w, m.color0.b));
  return nn::sigmoid(nn::linear(h, m.color1.w, m.color1.b));
}

// SDF values (units of h) of normalised points, without graph.
std::vector<float> sdf_values(const Model& m, const std::vector<Eigen::Vector3f>& u, const Encoding& e) {
  nn::NoGradGuard guard;
  std::vector<float> out;
  out.reserve(u.size());
  const size_t chunk = 32768;
  for (size_t s = 0; s < u.size(); s += chunk) {
    const std::vector<Eigen::Vector3f> part(u.begin() + s, u.begin() + std::min(u.size(), s + chunk));
    const Tensor enc = Tensor::from_vector({int64_t(part.size()), e.size()}, encode(part, e));
    const Tensor y = nn::contiguous(nn::slice(sdf_forward(m, enc), 1, 0, 1));
    const auto v = y.to_vector();
    out.insert(out.end(), v.begin(), v.end());
  }
  return out;
}

// Eikonal loss (|grad f| - 1)^2 by forward differences at the given normalised points.
Tensor eikonal_loss(const Model& m, const std::vector<Eigen::Vector3f>& pts, float step, const Encoding& e) {
  std::vector<Eigen::Vector3f> all;
  all.reserve(pts.size() * 4);
  for (int k = 0; k < 4; ++k)
    for (const auto& p : pts) all.push_back(k == 0 ? p : Eigen::Vector3f(p + step * Eigen::Vector3f::Unit(k - 1)));
  const int64_t n = int64_t(pts.size());
  const Tensor enc = Tensor::from_vector({4 * n, e.size()}, encode(all, e));
  const Tensor f = nn::reshape(nn::contiguous(nn::slice(sdf_forward(m, enc), 1, 0, 1)), {4, n});
  const Tensor f0 = nn::select(f, 0, 0);
  Tensor sq;
  for (int k = 1; k < 4; ++k) {
    const Tensor g = nn::mul(nn::sub(nn::select(f, 0, k), f0), 1.0f / step);
    sq = sq.defined() ? nn::add(sq, nn::mul(g, g)) : nn::mul(g, g);
  }
  const Tensor norm = nn::sqrt(nn::add(sq, 1e-8f));
  const Tensor d = nn::add(norm, -1.0f);
  return nn::mean(nn::mul(d, d));
}

// Adam on a 6-vector per frame (the pose corrections).
struct PoseAdam {
  std::vector<Eigen::Matrix<double, 6, 1>> m, v;
  int t = 0;
  void step(std::vector<Eigen::Matrix<double, 6, 1>>& x, const std::vector<Eigen::Matrix<double, 6, 1>>& g,
            const Eigen::Matrix<double, 6, 1>& lr) {
    if (m.empty()) m.assign(x.size(), Eigen::Matrix<double, 6, 1>::Zero()), v = m;
    ++t;
    const double b1 = 0.9, b2 = 0.999;
    for (size_t i = 0; i < x.size(); ++i) {
      m[i] = b1 * m[i] + (1 - b1) * g[i];
      v[i] = b2 * v[i] + (1 - b2) * g[i].cwiseProduct(g[i]);
      const auto mh = m[i] / (1 - std::pow(b1, t));
      const auto vh = v[i] / (1 - std::pow(b2, t));
      x[i] -= lr.cwiseProduct(mh.cwiseQuotient((vh.array().sqrt() + 1e-12).matrix()));
    }
  }
};

bool ray_box(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& t0, double& t1) {
  t0 = 0;
  t1 = std::numeric_limits<double>::max();
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (std::abs(o[k]) > 1) return false;
      continue;
    }
    double a = (-1 - o[k]) / d[k], b = (1 - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t1 > t0 + 1e-6;
}

Model make_model(const NeuralOptions& o, int enc_size, core::Rng& init_rng) {
  Model model;
  model.feature = o.feature;
  int width = enc_size;
  for (int l = 0; l < o.sdf_layers; ++l) {
    model.sdf.push_back(make_linear(width, o.hidden, init_rng));
    width = o.hidden;
  }
  model.sdf.push_back(make_linear(width, 1 + o.feature, init_rng));
  model.color0 = make_linear(o.feature + 3, o.color_hidden, init_rng);
  model.color1 = make_linear(o.color_hidden, 3, init_rng);
  model.log_s = Tensor::full({1}, float(std::log(o.initial_sharpness)));
  model.log_s.set_requires_grad();
  return model;
}

std::vector<Eigen::Vector3f> random_box_points(core::Rng& r, int n) {
  std::vector<Eigen::Vector3f> p(n);
  for (auto& x : p) x = Eigen::Vector3f(float(r.uniform(-1, 1)), float(r.uniform(-1, 1)), float(r.uniform(-1, 1)));
  return p;
}

// Stage 1: the SDF fitted to the initial field (inside its band the value, beyond it only the
// sign), with the eikonal term; returns the last fit loss.
double pretrain_to_field(Model& model, nn::AdamW& adam, const VoxelGrid& init, const Eigen::Vector3d& centre,
                         double half, const NeuralOptions& o, const Encoding& e, core::Rng r) {
  const int enc_size = e.size();
  const float fd = float(o.fd_step);
  double fit_loss = 0.0;
  const float band = float(o.init_band);
  for (int it = 0; it < o.pretrain_iterations; ++it) {
    std::vector<Eigen::Vector3f> pts;
    std::vector<float> lo, hi;
    while (int(pts.size()) < o.pretrain_points) {
      const Eigen::Vector3f u(float(r.uniform(-1, 1)), float(r.uniform(-1, 1)), float(r.uniform(-1, 1)));
      const float f = init.sample(centre + half * u.cast<double>());
      if (!std::isfinite(f)) continue;
      const float t = std::clamp(float(f / half), -band, band);
      pts.push_back(u);
      lo.push_back(t >= band ? band : (t <= -band ? -1e6f : t));
      hi.push_back(t <= -band ? -band : (t >= band ? 1e6f : t));
    }
    const int64_t n = int64_t(pts.size());
    const Tensor enc = Tensor::from_vector({n, enc_size}, encode(pts, e));
    const Tensor f = nn::reshape(nn::contiguous(nn::slice(sdf_forward(model, enc), 1, 0, 1)), {n});
    const Tensor lo_t = Tensor::from_vector({n}, lo), hi_t = Tensor::from_vector({n}, hi);
    const Tensor fit = nn::mean(nn::add(nn::relu(nn::sub(lo_t, f)), nn::relu(nn::sub(f, hi_t))));
    const Tensor loss = nn::add(fit, nn::mul(eikonal_loss(model, random_box_points(r, o.eikonal_points), fd, e),
                                             float(o.eikonal_weight)));
    adam.zero_grad();
    loss.backward();
    adam.step();
    fit_loss = fit.item();
  }
  return fit_loss;
}

// A frame's initial pose and the pixel window its rays are drawn from: the mask's bounding box
// grown by a fifth of its size (at least 2 px), or the whole image without a mask.
struct FrameData {
  Eigen::Matrix3d r0;
  Eigen::Vector3d t0;
  int x0, y0, x1, y1;
};

std::vector<FrameData> frame_windows(const ReconInput& input) {
  const int nf = static_cast<int>(input.frames.size());
  std::vector<FrameData> fd_frames(nf);
  for (int i = 0; i < nf; ++i) {
    const auto& f = input.frames[i];
    FrameData& d = fd_frames[i];
    d.r0 = f.world_from_cam.rotation;
    d.t0 = f.world_from_cam.translation;
    d.x0 = 0, d.y0 = 0, d.x1 = f.camera.width - 1, d.y1 = f.camera.height - 1;
    if (f.has_mask()) {
      int a = f.camera.width, b = f.camera.height, c = -1, e = -1;
      for (int y = 0; y < f.camera.height; ++y)
        for (int x = 0; x < f.camera.width; ++x)
          if (f.mask[size_t(y) * f.camera.width + x]) a = std::min(a, x), b = std::min(b, y), c = std::max(c, x), e = std::max(e, y);
      if (c >= 0) {
        const int px = std::max(2, (c - a) / 5), py = std::max(2, (e - b) / 5);
        d.x0 = std::max(0, a - px), d.y0 = std::max(0, b - py);
        d.x1 = std::min(f.camera.width - 1, c + px), d.y1 = std::min(f.camera.height - 1, e + py);
      }
    }
  }
  return fd_frames;
}

// The last stage: marching cubes of the SDF on an n^3 grid over the box (n = mesh_resolution),
// components below min_component_fraction dropped, colours from the frames at the refined poses.
core::TriangleMesh extract_mesh(const Model& model, const ReconInput& input,
                                const std::vector<core::Rigid3d>& world_from_cam, const Eigen::Vector3d& centre,
                                double half, const NeuralOptions& o, const Encoding& e) {
  const int nf = static_cast<int>(input.frames.size());
  core::TriangleMesh mesh;
  const int n = o.mesh_resolution;
  VoxelGrid grid(Eigen::Vector3i::Constant(n + 1), centre - Eigen::Vector3d::Constant(half), 2 * half / n, 0.0f);
  std::vector<Eigen::Vector3f> gp(size_t(grid.size()));
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
        gp[grid.index(i, j, k)] = ((grid.point(i, j, k) - centre) / half).cast<float>();
  const std::vector<float> f = sdf_values(model, gp, e);
  for (size_t i = 0; i < f.size(); ++i) grid.values[i] = float(f[i] * half);
  mesh = keep_large_components(marching_cubes(grid, 0.0f), o.min_component_fraction);
  if (mesh.faces.empty()) core::throw_input_error("{}: the neural SDF has no surface in the box", input.dir.string());
  ReconInput refined;
  refined.dir = input.dir;
  for (int i = 0; i < nf; ++i) {
    ReconFrame fr = input.frames[i];
    fr.world_from_cam = world_from_cam[i];
    refined.frames.push_back(std::move(fr));
  }
  colorize_from_frames(mesh, refined);
  mesh.name = "neural sdf of " + input.dir.string();
  return mesh;
}

// One batch of training rays: each ray's frame, direction in that camera, origin and direction
// in the normalised box at the frame's current pose, its entry and exit, and the supervision
// (pixel colour, mask, foreground weight).
struct RayBatch {
  std::vector<int> ray_frame;
  std::vector<Eigen::Vector3d> ray_dcam, ray_o, ray_d;
  std::vector<double> ray_t0, ray_t1;
  std::vector<float> gt_rgb, gt_mask, fg;
};

RayBatch draw_rays(const ReconInput& input, const std::vector<FrameData>& fd_frames,
                   const std::vector<Eigen::Matrix<double, 6, 1>>& pose, const std::vector<Eigen::Matrix3d>& rphi,
                   const Eigen::Vector3d& centre, double half, int B, core::Rng& train_rng) {
  const int nf = static_cast<int>(input.frames.size());
  const bool masks = input.has_masks();
  RayBatch rb;
  rb.ray_frame.resize(B);
  rb.ray_dcam.resize(B);
  rb.ray_o.resize(B);
  rb.ray_d.resize(B);
  rb.ray_t0.resize(B);
  rb.ray_t1.resize(B);
  rb.gt_rgb.resize(size_t(B) * 3);
  rb.gt_mask.resize(B);
  rb.fg.resize(B);
  for (int b = 0; b < B; ++b) {
    for (int attempt = 0;; ++attempt) {
      const int i = int(train_rng.uniform_int(0, nf - 1));
      const auto& f = input.frames[i];
      const FrameData& d = fd_frames[i];
      const int x = int(train_rng.uniform_int(d.x0, d.x1)), y = int(train_rng.uniform_int(d.y0, d.y1));
      const Eigen::Vector3d dc = f.camera.ray({double(x), double(y)}).normalized();
      const Eigen::Vector3d ow = d.r0 * pose[i].tail<3>() + d.t0, dw = d.r0 * rphi[i] * dc;
      const Eigen::Vector3d on = (ow - centre) / half;
      double t0, t1;
      if (!ray_box(on, dw, t0, t1)) {
        HOST3R_CHECK_MSG(attempt < 10000, "neural: no ray of the frames meets the working box");
        continue;
      }
      rb.ray_frame[b] = i, rb.ray_dcam[b] = dc, rb.ray_o[b] = on, rb.ray_d[b] = dw, rb.ray_t0[b] = t0, rb.ray_t1[b] = t1;
      const size_t pix = size_t(y) * f.camera.width + x;
      for (int c = 0; c < 3; ++c) rb.gt_rgb[size_t(b) * 3 + c] = f.rgb.at(x, y, c) / 255.0f;
      const bool m = masks ? f.mask[pix] != 0 : true;
      rb.gt_mask[b] = m ? 1.0f : 0.0f;
      rb.fg[b] = m ? 1.0f : 0.0f;
      break;
    }
  }
  return rb;
}

// Sample depths per ray (B x S, each row sorted): sc stratified coarse samples, then sf
// importance samples drawn from the coarse pass's weights (no graph).
std::vector<double> sample_depths(const Model& model, const RayBatch& rays, int sc, int sf, const Encoding& e, float s_now,
                                  core::Rng& train_rng) {
  const int B = static_cast<int>(rays.ray_frame.size()), S = sc + sf;
  const auto& ray_o = rays.ray_o;
  const auto& ray_d = rays.ray_d;
  const auto& ray_t0 = rays.ray_t0;
  const auto& ray_t1 = rays.ray_t1;
  std::vector<double> ts(size_t(B) * S);
  {
    std::vector<Eigen::Vector3f> pts(size_t(B) * sc);
    std::vector<double> tc(size_t(B) * sc);
    for (int b = 0; b < B; ++b)
      for (int j = 0; j < sc; ++j) {
        const double t = ray_t0[b] + (j + train_rng.uniform()) / sc * (ray_t1[b] - ray_t0[b]);
        tc[size_t(b) * sc + j] = t;
        pts[size_t(b) * sc + j] = (ray_o[b] + t * ray_d[b]).cast<float>();
      }
    const std::vector<float> f = sdf_values(model, pts, e);
    for (int b = 0; b < B; ++b) {
      std::vector<double> w(sc - 1), cdf(sc, 0.0);
      double trans = 1;
      for (int j = 0; j + 1 < sc; ++j) {
        const double p = 1 / (1 + std::exp(-s_now * f[size_t(b) * sc + j]));
        const double q = 1 / (1 + std::exp(-s_now * f[size_t(b) * sc + j + 1]));
        const double a = std::clamp((p - q) / (p + 1e-5), 0.0, 1.0);
        w[j] = trans * a + 1e-3;
        trans *= 1 - a;
        cdf[j + 1] = cdf[j] + w[j];
      }
      double* out = ts.data() + size_t(b) * S;
      for (int j = 0; j < sc; ++j) out[j] = tc[size_t(b) * sc + j];
      for (int k = 0; k < sf; ++k) {
        const double u = (k + train_rng.uniform()) / sf * cdf[sc - 1];
        const int j = std::clamp(int(std::upper_bound(cdf.begin(), cdf.end(), u) - cdf.begin()) - 1, 0, sc - 2);
        const double frac = (u - cdf[j]) / std::max(w[j], 1e-12);
        const double a = tc[size_t(b) * sc + j], c = tc[size_t(b) * sc + j + 1];
        out[sc + k] = a + std::clamp(frac, 0.0, 1.0) * (c - a);
      }
      std::sort(out, out + S);
    }
  }
  return ts;
}

// d loss / d pose per frame ((phi, rho) in the frame's initial camera frame, before the left
// Jacobian) from the gradient of the fine samples' encoding.
std::vector<Eigen::Matrix<double, 6, 1>> pose_gradients(const Tensor& enc, const RayBatch& rays,
                                                        const std::vector<FrameData>& fd_frames,
                                                        const std::vector<Eigen::Matrix3d>& rphi,
                                                        const std::vector<Eigen::Vector3f>& pts,
                                                        const std::vector<double>& ts, int S, const Encoding& e,
                                                        double half) {
  const int nf = static_cast<int>(fd_frames.size()), B = static_cast<int>(rays.ray_frame.size());
  const int enc_size = e.size();
  const auto& ray_frame = rays.ray_frame;
  const auto& ray_dcam = rays.ray_dcam;
  const std::vector<float> g = enc.grad().to_vector();
  std::vector<Eigen::Matrix<double, 6, 1>> grad(nf, Eigen::Matrix<double, 6, 1>::Zero());
  for (int b = 0; b < B; ++b) {
    const int i = ray_frame[b];
    const Eigen::Matrix3d r0t = fd_frames[i].r0.transpose();
    for (int j = 0; j < S; ++j) {
      const size_t k = size_t(b) * S + j;
      const Eigen::Vector3d gw = encoding_backward(pts[k], g.data() + k * enc_size, e).cast<double>() / half;
      const Eigen::Vector3d gc = r0t * gw;
      const Eigen::Vector3d y = rphi[i] * (ts[k] * half * ray_dcam[b]);
      grad[i].head<3>() += y.cross(gc);
      grad[i].tail<3>() += gc;
    }
  }
  return grad;
}

}  // namespace

void NeuralOptions::check() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0)) core::throw_input_error("neural option {} must be > 0, got {}", name, v);
  };
  positive(iterations, "iterations");
  positive(rays, "rays");
  positive(coarse_samples - 1, "coarse_samples - 1");
  positive(fine_samples, "fine_samples");
  positive(hidden, "hidden");
  positive(sdf_layers, "sdf_layers");
  positive(feature, "feature");
  positive(color_hidden, "color_hidden");
  positive(pretrain_points, "pretrain_points");
  positive(init_band, "init_band");
  positive(lr, "lr");
  positive(fd_step, "fd_step");
  positive(initial_sharpness, "initial_sharpness");
  positive(mesh_resolution - 7, "mesh_resolution - 7");
  if (frequencies < 0 || frequencies > 12) core::throw_input_error("neural frequencies must be in [0, 12], got {}", frequencies);
  if (anneal_iterations < 0) core::throw_input_error("neural anneal_iterations must be >= 0, got {}", anneal_iterations);
  if (pretrain_iterations < 0 || pose_warmup < 0 || pose_lr < 0 || pose_translation_lr < 0 || mask_weight < 0 || eikonal_weight < 0 ||
      eikonal_points < 1)
    core::throw_input_error("neural options: pretrain_iterations, pose_warmup, pose_lr, mask_weight, eikonal_weight "
                            "must be >= 0 and eikonal_points >= 1");
}

NeuralResult neural_reconstruction(const ReconInput& input, const VoxelGrid& init, const Box3d& box,
                                   const NeuralOptions& o, const std::function<void(int, double)>& progress) {
  o.check();
  HOST3R_CHECK(!input.frames.empty());
  const Eigen::Vector3d centre = box.center();
  const double half = 0.5 * box.extent().maxCoeff();
  const int nf = static_cast<int>(input.frames.size());
  const int enc_size = encoding_size(o.frequencies);
  core::Rng rng(o.seed, 0);
  core::Rng init_rng = rng.substream(1);

  Model model = make_model(o, enc_size, init_rng);
  nn::AdamW adam(model.params(), {.lr = float(o.lr), .weight_decay = 0.0f});
  NeuralResult result;
  NeuralStats& st = result.stats;
  const float fd = float(o.fd_step);

  // ---- pretraining to the initial field ----
  core::Timer timer;
  // With annealing the field is pretrained in the encoding of the first iteration (coarse bands only).
  Encoding e = encoding_at(o, 0);
  st.pretrain_loss = pretrain_to_field(model, adam, init, centre, half, o, e, rng.substream(2));
  st.seconds_pretrain = timer.seconds();
  HOST3R_LOG_INFO("neural: pretrained the SDF to the initial field in {:.1f} s (fit {:.4f})", st.seconds_pretrain,
                  st.pretrain_loss);

  // ---- per-frame data ----
  const std::vector<FrameData> fd_frames = frame_windows(input);
  std::vector<Eigen::Matrix<double, 6, 1>> pose(nf, Eigen::Matrix<double, 6, 1>::Zero());  // (phi, rho)
  PoseAdam pose_adam;
  Eigen::Matrix<double, 6, 1> pose_lr;
  const double lr_t = o.pose_translation_lr * half;
  pose_lr << o.pose_lr, o.pose_lr, o.pose_lr, lr_t, lr_t, lr_t;
  const bool masks = input.has_masks();
  const int sc = o.coarse_samples, sf = o.fine_samples, S = sc + sf;
  // Exclusive cumulative sum over S - 1 intervals as a matrix product.
  std::vector<float> upper(size_t(S - 1) * (S - 1), 0.0f);
  for (int j = 0; j < S - 1; ++j)
    for (int i = j + 1; i < S - 1; ++i) upper[size_t(j) * (S - 1) + i] = 1.0f;
  const Tensor upper_t = Tensor::from_vector({S - 1, S - 1}, upper);

  timer.reset();
  core::Rng train_rng = rng.substream(3);
  for (int it = 0; it < o.iterations; ++it) {
    const bool pose_step = o.refine_poses && it >= o.pose_warmup;
    e = encoding_at(o, it);
    const int B = o.rays;
    std::vector<Eigen::Matrix3d> rphi(nf);
    for (int i = 0; i < nf; ++i) rphi[i] = core::so3::exp(pose[i].head<3>());
    const RayBatch rays = draw_rays(input, fd_frames, pose, rphi, centre, half, B, train_rng);
    const auto& ray_o = rays.ray_o;
    const auto& ray_d = rays.ray_d;
    const auto& gt_rgb = rays.gt_rgb;
    const auto& gt_mask = rays.gt_mask;
    const auto& fg = rays.fg;
    // Coarse pass (no graph), then importance samples.
    const float s_now = std::exp(model.log_s.item());
    const std::vector<double> ts = sample_depths(model, rays, sc, sf, e, s_now, train_rng);
    // Fine pass with graph.
    std::vector<Eigen::Vector3f> pts(size_t(B) * S);
    std::vector<float> dirs(size_t(B) * S * 3);
    for (int b = 0; b < B; ++b)
      for (int j = 0; j < S; ++j) {
        const size_t k = size_t(b) * S + j;
        pts[k] = (ray_o[b] + ts[k] * ray_d[b]).cast<float>();
        for (int c = 0; c < 3; ++c) dirs[k * 3 + c] = float(ray_d[b][c]);
      }
    const int64_t np = int64_t(pts.size());
    Tensor enc = Tensor::from_vector({np, enc_size}, encode(pts, e));
    if (pose_step) enc.set_requires_grad();
    const Tensor out = sdf_forward(model, enc);
    const Tensor sdf = nn::reshape(nn::contiguous(nn::slice(out, 1, 0, 1)), {B, S});
    const Tensor feat = nn::slice(out, 1, 1, 1 + o.feature);
    const Tensor rgb = nn::reshape(color_forward(model, feat, Tensor::from_vector({np, 3}, dirs)), {B, S, 3});
    const Tensor s = nn::exp(model.log_s);
    const Tensor p = nn::sigmoid(nn::mul(nn::slice(sdf, 1, 0, S - 1), s));
    const Tensor q = nn::sigmoid(nn::mul(nn::slice(sdf, 1, 1, S), s));
    const Tensor alpha = nn::clamp_min(nn::div(nn::sub(p, q), nn::add(p, 1e-5f)), 0.0f);
    const Tensor log_t = nn::log(nn::add(nn::rsub(1.0f, alpha), 1e-6f));
    const Tensor trans = nn::exp(nn::matmul(log_t, upper_t));
    const Tensor w = nn::mul(trans, alpha);
    const Tensor color = nn::sum(nn::mul(nn::unsqueeze(w, 2), nn::slice(rgb, 1, 0, S - 1)), {1});
    const Tensor opacity = nn::sum(w, {1});
    double nfg = 0;
    for (float v : fg) nfg += v;
    const Tensor fg_t = Tensor::from_vector({B, 1}, fg);
    const Tensor color_loss = nn::mul(nn::sum(nn::mul(nn::abs(nn::sub(color, Tensor::from_vector({B, 3}, gt_rgb))), fg_t)),
                                      float(1.0 / (3.0 * std::max(1.0, nfg))));
    Tensor loss = color_loss;
    if (masks && o.mask_weight > 0) {
      const Tensor op = nn::add(nn::mul(opacity, 1.0f - 2e-4f), 1e-4f);
      const Tensor m = Tensor::from_vector({B}, gt_mask);
      const Tensor bce = nn::neg(nn::mean(nn::add(nn::mul(m, nn::log(op)), nn::mul(nn::rsub(1.0f, m), nn::log(nn::rsub(1.0f, op))))));
      loss = nn::add(loss, nn::mul(bce, float(o.mask_weight)));
    }
    {
      // Eikonal points: half uniform in the box, half among this batch's samples (near the surface).
      std::vector<Eigen::Vector3f> ep = random_box_points(train_rng, o.eikonal_points / 2);
      while (int(ep.size()) < o.eikonal_points) ep.push_back(pts[size_t(train_rng.uniform_int(0, np - 1))]);
      loss = nn::add(loss, nn::mul(eikonal_loss(model, ep, fd, e), float(o.eikonal_weight)));
    }
    adam.zero_grad();
    loss.backward();
    adam.step();
    if (pose_step) {
      std::vector<Eigen::Matrix<double, 6, 1>> grad = pose_gradients(enc, rays, fd_frames, rphi, pts, ts, S, e, half);
      for (int i = 0; i < nf; ++i)
        grad[i].head<3>() = core::so3::left_jacobian(pose[i].head<3>()).transpose() * grad[i].head<3>().eval();
      // Cosine decay of the pose steps to 10 %: late steps only polish.
      const double progress_frac = double(it - o.pose_warmup) / std::max(1, o.iterations - o.pose_warmup);
      const std::vector<Eigen::Matrix<double, 6, 1>> before = pose;
      pose_adam.step(pose, grad, pose_lr * (0.55 + 0.45 * std::cos(M_PI * progress_frac)));
      double step = 0;
      for (int i = 0; i < nf; ++i)
        step += core::so3::geodesic_distance(core::so3::exp(before[i].head<3>()), core::so3::exp(pose[i].head<3>()));
      st.pose_step_deg.push_back(core::rad_to_deg(step / nf));
    } else {
      st.pose_step_deg.push_back(0.0);
    }
    st.loss.push_back(loss.item());
    st.color_loss.push_back(color_loss.item());
    if (progress) progress(it, st.loss.back());
  }
  st.seconds_train = timer.seconds();
  st.sharpness = std::exp(model.log_s.item());

  result.world_from_cam.resize(nf);
  for (int i = 0; i < nf; ++i) {
    const core::Rigid3d corr(core::so3::exp(pose[i].head<3>()), pose[i].tail<3>());
    result.world_from_cam[i] = input.frames[i].world_from_cam * corr;
  }

  // ---- mesh ----
  timer.reset();
  result.mesh = extract_mesh(model, input, result.world_from_cam, centre, half, o, e);
  st.seconds_mesh = timer.seconds();
  return result;
}

}  // namespace host3r::recon
