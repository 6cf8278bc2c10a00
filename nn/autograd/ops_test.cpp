// Every op: value checks against closed forms or naive loops, and a central-difference
// gradient check with per-op eps and tolerance on inputs kept away from kinks.
#include "nn/autograd/ops.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/util/rng.h"
#include "nn/autograd/gradcheck.h"
#include "nn/autograd/graph.h"

namespace host3r::nn {
namespace {

Tensor rand(const Dims& shape, uint64_t seed, float lo = -1.0f, float hi = 1.0f) {
  core::Rng rng(seed);
  return Tensor::uniform(shape, rng, lo, hi);
}

// Uniform values with |x| >= gap, to keep finite differences away from kinks at 0.
Tensor rand_away_from_zero(const Dims& shape, uint64_t seed, float gap = 0.1f) {
  Tensor t = rand(shape, seed);
  float* p = t.data();
  for (int64_t i = 0; i < t.numel(); ++i) p[i] = p[i] >= 0 ? p[i] + gap : p[i] - gap;
  return t;
}

void expect_grad(const char* what, const TensorFn& f, const std::vector<Tensor>& xs, float eps = 1e-2f,
                 float tol = 2e-3f, const std::vector<int>& wrt = {}) {
  const GradcheckResult r = gradcheck(f, xs, eps, tol, wrt);
  EXPECT_TRUE(r.ok) << what << ": max error " << r.max_error << "\n" << r.message;
}

void expect_values(const Tensor& t, const std::vector<float>& expected, float tol = 1e-5f) {
  const std::vector<float> v = t.to_vector();
  ASSERT_EQ(v.size(), expected.size());
  for (size_t i = 0; i < v.size(); ++i) EXPECT_NEAR(v[i], expected[i], tol) << "element " << i;
}

TEST(Elementwise, BinaryBroadcastValuesAndGradients) {
  const Tensor a = Tensor::from_vector({2, 1}, {1, 2});
  const Tensor b = Tensor::from_vector({3}, {10, 20, 30});
  expect_values(add(a, b), {11, 21, 31, 12, 22, 32});
  expect_values(sub(a, b), {-9, -19, -29, -8, -18, -28});
  expect_values(mul(a, b), {10, 20, 30, 20, 40, 60});
  expect_values(div(b, a), {10, 20, 30, 5, 10, 15});
  expect_values(rsub(1.0f, a), {0, -1});
  const Tensor x = rand({2, 3, 4}, 1), y = rand({3, 1}, 2), z = add(rand({4}, 3, 0.5f, 1.5f), 0.0f);
  expect_grad("add", [](auto& v) { return add(v[0], v[1]); }, {x, y});
  expect_grad("sub", [](auto& v) { return sub(v[0], v[1]); }, {x, y});
  expect_grad("mul", [](auto& v) { return mul(v[0], v[1]); }, {x, y});
  expect_grad("div", [](auto& v) { return div(v[0], v[1]); }, {x, z});
  expect_grad("scalar", [](auto& v) { return rsub(2.0f, mul(add(v[0], 1.0f), 3.0f)); }, {x});
  // Strided (transposed) operands.
  expect_grad("mul strided", [](auto& v) { return mul(transpose(v[0], 0, 2), v[1]); }, {x, rand({4, 3, 2}, 4)});
}

TEST(Elementwise, UnaryClosedForms) {
  const Tensor x = Tensor::from_vector({5}, {-2.0f, -0.5f, 0.0f, 0.3f, 1.5f});
  std::vector<float> v = x.to_vector(), gelu_ref, sig, th, ex;
  for (float t : v) {
    gelu_ref.push_back(0.5f * t * (1.0f + std::erf(t / std::sqrt(2.0f))));
    sig.push_back(1.0f / (1.0f + std::exp(-t)));
    th.push_back(std::tanh(t));
    ex.push_back(std::exp(t));
  }
  expect_values(gelu(x), gelu_ref, 5e-7f);
  expect_values(sigmoid(x), sig, 1e-6f);
  expect_values(tanh(x), th, 1e-6f);
  expect_values(exp(x), ex, 2e-6f);
  expect_values(gelu(Tensor::from_vector({2}, {1.0f, -1.0f})), {0.8413447f, -0.1586553f}, 1e-6f);
  expect_values(relu(x), {0, 0, 0, 0.3f, 1.5f});
  expect_values(abs(x), {2, 0.5f, 0, 0.3f, 1.5f});
  expect_values(clamp_min(x, 0.1f), {0.1f, 0.1f, 0.1f, 0.3f, 1.5f});
  expect_values(neg(x), {2, 0.5f, 0, -0.3f, -1.5f});
  expect_values(pow(Tensor::from_vector({2}, {2, 3}), 3.0f), {8, 27});
  expect_values(sqrt(Tensor::from_vector({2}, {4, 9})), {2, 3});
  expect_values(log(Tensor::from_vector({2}, {1, std::exp(2.0f)})), {0, 2});
  expect_values(expm1(Tensor::from_vector({2}, {1e-7f, 1.0f})), {1e-7f, std::exp(1.0f) - 1.0f}, 1e-6f);
  // The erf approximation holds over the whole range.
  double worst = 0;
  for (int i = -8000; i <= 8000; ++i) {
    const float t = i * 1e-3f;
    const float g = gelu(Tensor::from_vector({1}, {t})).item();
    worst = std::max(worst, std::fabs(g - 0.5 * t * (1.0 + std::erf(t / std::sqrt(2.0)))));
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(Elementwise, UnaryGradients) {
  const Tensor x = rand_away_from_zero({3, 5}, 5);
  const Tensor pos = rand({3, 5}, 6, 0.5f, 2.0f);
  expect_grad("neg", [](auto& v) { return neg(v[0]); }, {x});
  expect_grad("exp", [](auto& v) { return exp(v[0]); }, {x});
  expect_grad("log", [](auto& v) { return log(v[0]); }, {pos});
  expect_grad("expm1", [](auto& v) { return expm1(v[0]); }, {x});
  expect_grad("sqrt", [](auto& v) { return sqrt(v[0]); }, {pos});
  expect_grad("pow", [](auto& v) { return pow(v[0], 2.5f); }, {pos});
  expect_grad("pow2", [](auto& v) { return pow(v[0], 2.0f); }, {x});
  expect_grad("abs", [](auto& v) { return abs(v[0]); }, {x});
  expect_grad("relu", [](auto& v) { return relu(v[0]); }, {x});
  expect_grad("gelu", [](auto& v) { return gelu(mul(v[0], 3.0f)); }, {x});
  expect_grad("sigmoid", [](auto& v) { return sigmoid(mul(v[0], 3.0f)); }, {x});
  expect_grad("tanh", [](auto& v) { return tanh(mul(v[0], 2.0f)); }, {x});
  expect_grad("clamp_min", [](auto& v) { return clamp_min(v[0], 0.05f); }, {x});
}

TEST(Reductions, ValuesAndGradients) {
  const Tensor x = Tensor::arange({2, 3, 4});
  expect_values(sum(x), {276});
  expect_values(sum(x, {1}), {12, 15, 18, 21, 48, 51, 54, 57});
  expect_values(mean(x, {0, 2}, true), {7.5f, 11.5f, 15.5f});
  expect_values(max(x, {-1}), {3, 7, 11, 15, 19, 23});
  expect_values(norm(Tensor::from_vector({2, 2}, {3, 4, 6, 8}), {1}), {5, 10});
  EXPECT_EQ(sum(x, {1}, true).shape(), (Dims{2, 1, 4}));
  expect_values(sum_to(x, {3, 1}), {60, 92, 124});
  const Tensor r = rand({3, 4, 5}, 7);
  expect_grad("sum", [](auto& v) { return sum(v[0], {0, 2}); }, {r});
  expect_grad("sum all", [](auto& v) { return sum(v[0]); }, {r});
  expect_grad("mean", [](auto& v) { return mean(v[0], {1}, true); }, {r});
  expect_grad("max", [](auto& v) { return max(v[0], {2}); }, {r}, 1e-3f);
  expect_grad("norm", [](auto& v) { return norm(v[0], {1}); }, {r});
  expect_grad("sum_to", [](auto& v) { return sum_to(v[0], {4, 1}); }, {r});
  expect_grad("sum strided", [](auto& v) { return sum(transpose(v[0], 0, 2), {2}); }, {r});
}

TEST(Matmul, ValuesAndGradients) {
  const Tensor a = Tensor::from_vector({2, 3}, {1, 2, 3, 4, 5, 6});
  const Tensor b = Tensor::from_vector({3, 2}, {7, 8, 9, 10, 11, 12});
  expect_values(matmul(a, b), {58, 64, 139, 154});
  // Transposed views go to sgemm as flags: same values as the copied operands.
  expect_values(matmul(transpose(b, 0, 1), transpose(a, 0, 1)), matmul(a, b).transpose(0, 1).to_vector());
  const Tensor x = rand({2, 3, 4, 5}, 8), y = rand({2, 3, 5, 2}, 9), w = rand({5, 3}, 10), yb = rand({3, 5, 2}, 11);
  expect_grad("matmul batched", [](auto& v) { return matmul(v[0], v[1]); }, {x, y});
  expect_grad("matmul 2d rhs", [](auto& v) { return matmul(v[0], v[1]); }, {x, w});
  expect_grad("matmul broadcast", [](auto& v) { return matmul(v[0], v[1]); }, {x, yb});
  expect_grad("matmul transposed",
              [](auto& v) { return matmul(transpose(v[0], -1, -2), transpose(v[1], -1, -2)); },
              {rand({2, 5, 4}, 12), rand({2, 3, 5}, 13)});
  const Tensor xin = rand({2, 3, 5}, 14), wl = rand({4, 5}, 15), bl = rand({4}, 16);
  Tensor ref = add(matmul(xin, transpose(wl, 0, 1)), bl);
  expect_values(linear(xin, wl, bl), ref.to_vector());
  expect_grad("linear", [](auto& v) { return linear(v[0], v[1], v[2]); }, {xin, wl, bl});
  expect_grad("linear strided input", [](auto& v) { return linear(transpose(v[0], 0, 1), v[1], Tensor()); },
              {rand({3, 2, 5}, 17), wl});
}

TEST(Shape, ValuesAndGradients) {
  const Tensor x = Tensor::arange({2, 3});
  expect_values(concat({x, Tensor::full({2, 1}, -1)}, 1), {0, 1, 2, -1, 3, 4, 5, -1});
  expect_values(pad(x, {1, 0}), {0, 0, 1, 2, 0, 3, 4, 5});
  expect_values(pad(x, {0, 0, 1, 0}, 9.0f), {9, 9, 9, 0, 1, 2, 3, 4, 5});
  expect_values(pad(x, {-1, 0}), {1, 2, 4, 5});
  expect_values(crop(Tensor::arange({1, 3, 3}), 1, 1, 2, 1), {4, 7});
  // pixel_shuffle: channel c*r*r + dy*r + dx lands at (y*r + dy, x*r + dx).
  const Tensor ps = pixel_shuffle(Tensor::arange({1, 8, 1, 1}), 2);
  EXPECT_EQ(ps.shape(), (Dims{1, 2, 2, 2}));
  expect_values(ps, {0, 1, 2, 3, 4, 5, 6, 7});
  const Tensor ps2 = pixel_shuffle(Tensor::arange({1, 4, 2, 1}), 2);
  EXPECT_FLOAT_EQ(ps2.at({0, 0, 2, 1}), 1 * 2 + 1);  // channel dy=1,dx=1 -> 3, pixel y=1 -> 3*2+1
  const Tensor r = rand({2, 3, 4}, 18);
  expect_grad("reshape", [](auto& v) { return reshape(mul(v[0], 2.0f), {4, -1}); }, {r});
  expect_grad("permute", [](auto& v) { return mul(permute(v[0], {2, 0, 1}), 1.5f); }, {r});
  expect_grad("slice", [](auto& v) { return slice(v[0], 2, 1, 3); }, {r});
  expect_grad("expand", [](auto& v) { return mul(expand(v[0], {5, 2, 3, 4}), 1.0f); }, {rand({2, 1, 4}, 19)});
  expect_grad("concat", [](auto& v) { return concat({v[0], v[1]}, 1); }, {r, rand({2, 2, 4}, 20)});
  expect_grad("pad", [](auto& v) { return pad(v[0], {1, 2, -1, 1}, 0.5f); }, {r});
  expect_grad("crop", [](auto& v) { return crop(v[0], 1, 1, 2, 2); }, {r});
  expect_grad("pixel_shuffle", [](auto& v) { return pixel_shuffle(v[0], 2); }, {rand({1, 8, 2, 3}, 21)});
  expect_grad("contiguous", [](auto& v) { return contiguous(transpose(v[0], 0, 2)); }, {r});
}

TEST(Fused, LayerNormAndSoftmax) {
  expect_values(layer_norm(Tensor::from_vector({1, 3}, {1, 2, 3}), Tensor(), Tensor(), 0.0f),
                {-1.2247449f, 0, 1.2247449f});
  expect_values(softmax(Tensor::from_vector({1, 2}, {0.0f, std::log(2.0f)})), {1.0f / 3, 2.0f / 3});
  const Tensor x = rand({3, 4, 8}, 22, -2, 2), w = rand({8}, 23), b = rand({8}, 24);
  expect_grad("layer_norm", [](auto& v) { return layer_norm(v[0], v[1], v[2], 1e-6f); }, {x, w, b});
  expect_grad("layer_norm strided", [](auto& v) { return layer_norm(transpose(v[0], 0, 1), v[1], Tensor(), 1e-6f); },
              {x, w});
  expect_grad("softmax", [](auto& v) { return softmax(v[0]); }, {x});
}

// softmax(q k^T * scale) v from unfused ops, for comparison.
Tensor naive_attention(const Tensor& q, const Tensor& k, const Tensor& v, float scale) {
  return matmul(softmax(mul(matmul(q, transpose(k, -1, -2)), scale)), v);
}

TEST(Fused, AttentionMatchesUnfusedOps) {
  const Tensor q = rand({2, 3, 7, 8}, 25), k = rand({2, 3, 5, 8}, 26), v = rand({2, 3, 5, 4}, 27);
  const Tensor fused = attention(q, k, v);
  EXPECT_EQ(fused.shape(), (Dims{2, 3, 7, 4}));
  expect_values(fused, naive_attention(q, k, v, 1.0f / std::sqrt(8.0f)).to_vector(), 1e-5f);
  // The output is laid out [B, Nq, H, Dv]: transpose(1, 2) is contiguous.
  EXPECT_TRUE(fused.transpose(1, 2).is_contiguous());
  // One key: the output is that key's value.
  const Tensor v1 = rand({1, 1, 1, 3}, 28);
  expect_values(attention(rand({1, 1, 4, 2}, 29), rand({1, 1, 1, 2}, 30), v1),
                expand(v1, {1, 1, 4, 3}).to_vector());
  expect_grad("attention", [](auto& x) { return attention(x[0], x[1], x[2]); }, {q, k, v}, 1e-2f, 2e-3f);
  // Heads split out of a fused qkv tensor [B, N, 3, H, D] are read in place.
  const Tensor qkv = rand({2, 6, 3, 2, 4}, 31);
  expect_grad("attention strided",
              [](auto& x) {
                const Tensor p = permute(x[0], {2, 0, 3, 1, 4});
                return attention(squeeze(slice(p, 0, 0, 1), 0), squeeze(slice(p, 0, 1, 2), 0),
                                 squeeze(slice(p, 0, 2, 3), 0), 0.7f);
              },
              {qkv});
}

TEST(Fused, Rope2dLayoutAndGradient) {
  // D = 8: quarter 2; dims [0,4) rotate with y, [4,8) with x; j pairs with j + 2.
  RopePositions pos;
  pos.y = {0, 1};
  pos.x = {2, 0};
  const Tensor x = Tensor::arange({1, 1, 2, 8}, 1.0f);
  const Tensor out = rope2d(x, pos, 100.0f);
  const std::vector<float> in = x.to_vector();
  std::vector<float> ref(16);
  for (int n = 0; n < 2; ++n)
    for (int half = 0; half < 2; ++half)
      for (int j = 0; j < 2; ++j) {
        const double p = half == 0 ? pos.y[n] : pos.x[n];
        const double a = p * std::pow(100.0, -j / 2.0);
        const float t0 = in[n * 8 + half * 4 + j], t1 = in[n * 8 + half * 4 + j + 2];
        ref[n * 8 + half * 4 + j] = static_cast<float>(t0 * std::cos(a) - t1 * std::sin(a));
        ref[n * 8 + half * 4 + j + 2] = static_cast<float>(t1 * std::cos(a) + t0 * std::sin(a));
      }
  expect_values(out, ref, 1e-5f);
  // Position (0, 0) is the identity.
  RopePositions zero;
  zero.y = {0};
  zero.x = {0};
  const Tensor one = rand({1, 2, 1, 8}, 32);
  expect_values(rope2d(one, zero), one.to_vector());
  const RopePositions grid = RopePositions::grid(2, 3);
  expect_grad("rope2d", [grid](auto& v) { return rope2d(transpose(v[0], 1, 2), grid); }, {rand({2, 6, 3, 8}, 33)});
  EXPECT_THROW(rope2d(rand({1, 1, 5, 8}, 34), grid), ShapeError);
}

// Direct 7-loop convolution for reference.
Tensor naive_conv(const Tensor& x, const Tensor& w, const Tensor& b, int64_t s, int64_t p) {
  const int64_t B = x.size(0), C = x.size(1), H = x.size(2), W = x.size(3), O = w.size(0), kh = w.size(2),
                kw = w.size(3);
  const int64_t Ho = (H + 2 * p - kh) / s + 1, Wo = (W + 2 * p - kw) / s + 1;
  Tensor out = Tensor::zeros({B, O, Ho, Wo});
  for (int64_t n = 0; n < B; ++n)
    for (int64_t o = 0; o < O; ++o)
      for (int64_t y = 0; y < Ho; ++y)
        for (int64_t xx = 0; xx < Wo; ++xx) {
          double acc = b.defined() ? b.at({o}) : 0.0;
          for (int64_t c = 0; c < C; ++c)
            for (int64_t i = 0; i < kh; ++i)
              for (int64_t j = 0; j < kw; ++j) {
                const int64_t iy = y * s - p + i, ix = xx * s - p + j;
                if (iy >= 0 && iy < H && ix >= 0 && ix < W) acc += x.at({n, c, iy, ix}) * w.at({o, c, i, j});
              }
          out.data()[((n * O + o) * Ho + y) * Wo + xx] = static_cast<float>(acc);
        }
  return out;
}

TEST(Conv, Conv2dValuesAndGradients) {
  const Tensor x = rand({2, 3, 6, 5}, 35), w = rand({4, 3, 3, 3}, 36), b = rand({4}, 37);
  expect_values(conv2d(x, w, b, 2, 1), naive_conv(x, w, b, 2, 1).to_vector(), 1e-5f);
  expect_values(conv2d(x, w, Tensor(), 1, 0), naive_conv(x, w, Tensor(), 1, 0).to_vector(), 1e-5f);
  const Tensor w1 = rand({2, 3, 1, 1}, 38);
  expect_values(conv2d(x, w1, Tensor()), naive_conv(x, w1, Tensor(), 1, 0).to_vector(), 1e-5f);
  expect_grad("conv2d", [](auto& v) { return conv2d(v[0], v[1], v[2], 2, 1); }, {x, w, b});
  expect_grad("conv2d 1x1", [](auto& v) { return conv2d(v[0], v[1], Tensor()); }, {x, w1});
  expect_grad("conv2d patch", [](auto& v) { return conv2d(v[0], v[1], v[2], 2, 0); },
              {rand({1, 2, 4, 6}, 39), rand({3, 2, 2, 2}, 40), rand({3}, 41)});
  // Stride 1 (data gradient by the flipped-kernel convolution), pads 0..k-1, several row blocks.
  for (int64_t pad = 0; pad <= 2; ++pad) {
    expect_values(conv2d(x, w, b, 1, pad), naive_conv(x, w, b, 1, pad).to_vector(), 1e-5f);
    expect_grad("conv2d stride 1", [pad](auto& v) { return conv2d(v[0], v[1], v[2], 1, pad); }, {x, w, b});
  }
  const Tensor xl = rand({3, 4, 37, 29}, 48), wl = rand({5, 4, 3, 3}, 49), bl = rand({5}, 50);
  expect_values(conv2d(xl, wl, bl, 1, 1), naive_conv(xl, wl, bl, 1, 1).to_vector(), 1e-4f);
  expect_values(conv2d(xl, wl, bl, 2, 1), naive_conv(xl, wl, bl, 2, 1).to_vector(), 1e-4f);
}

TEST(Conv, ConvTranspose2dIsTheAdjointOfConv2d) {
  // <conv2d(x, W), y> = <x, conv_transpose2d(y, W)> for weight W [Cout, Cin, k, k] read as
  // the transposed conv's [Cin', Cout'] = [Cout, Cin].
  const Tensor x = rand({2, 3, 7, 7}, 42), w = rand({4, 3, 3, 3}, 43);
  for (const auto& [s, p] : std::vector<std::pair<int, int>>{{1, 0}, {2, 1}, {3, 1}}) {
    const Tensor cx = conv2d(x, w, Tensor(), s, p);
    const Tensor y = rand(cx.shape(), 44);
    const Tensor ty = conv_transpose2d(y, w, Tensor(), s, p);
    const int64_t extra_h = x.size(2) - ty.size(2), extra_w = x.size(3) - ty.size(3);
    ASSERT_GE(extra_h, 0);
    ASSERT_GE(extra_w, 0);
    const Tensor xc = crop(x, 0, 0, ty.size(2), ty.size(3));
    const float lhs = sum(mul(cx, y)).item();
    const float rhs = sum(mul(xc, ty)).item();
    // Rows/cols of x that no window reaches contribute nothing to the left side either.
    EXPECT_NEAR(lhs, rhs, 1e-4f * (1 + std::fabs(lhs))) << "stride " << s << " pad " << p;
  }
  const Tensor xt = rand({1, 3, 3, 2}, 45), wt = rand({3, 2, 4, 4}, 46), bt = rand({2}, 47);
  EXPECT_EQ(conv_transpose2d(xt, wt, bt, 4, 0).shape(), (Dims{1, 2, 12, 8}));
  expect_grad("conv_transpose2d", [](auto& v) { return conv_transpose2d(v[0], v[1], v[2], 2, 1); },
              {xt, wt, bt});
  expect_grad("conv_transpose2d k4s4", [](auto& v) { return conv_transpose2d(v[0], v[1], v[2], 4, 0); },
              {xt, wt, bt});
}

TEST(Resample, BilinearBothCornerModes) {
  const Tensor x = Tensor::from_vector({1, 1, 1, 2}, {1.0f, 3.0f});
  expect_values(upsample_bilinear(x, 1, 3, true), {1, 2, 3});
  expect_values(upsample_bilinear(x, 1, 4, false), {1, 1.5f, 2.5f, 3});
  const Tensor y = Tensor::from_vector({1, 1, 2, 2}, {0, 1, 2, 3});
  expect_values(upsample_bilinear(y, 3, 3, true), {0, 0.5f, 1, 1, 1.5f, 2, 2, 2.5f, 3});
  const Tensor r = rand({2, 2, 3, 4}, 48);
  expect_grad("upsample align", [](auto& v) { return upsample_bilinear(v[0], 6, 7, true); }, {r});
  expect_grad("upsample half-pixel", [](auto& v) { return upsample_bilinear(v[0], 6, 8, false); }, {r});
  expect_grad("downsample", [](auto& v) { return upsample_bilinear(v[0], 2, 3, false); }, {r});
}

TEST(Select, WhereAndMaskedSelect) {
  const Tensor c = Tensor::from_vector({2, 1}, {1, 0});
  const Tensor a = Tensor::arange({2, 3}), b = Tensor::full({3}, -1);
  expect_values(where(c, a, b), {0, 1, 2, -1, -1, -1});
  const Tensor m = Tensor::from_vector({2, 3}, {0, 1, 1, 0, 0, 1});
  expect_values(masked_select(a, m), {1, 2, 5});
  expect_grad("where", [c](auto& v) { return where(c, v[0], v[1]); }, {rand({2, 3}, 49), rand({3}, 50)});
  expect_grad("masked_select", [m](auto& v) { return masked_select(v[0], m); }, {rand({2, 3}, 51)});
  expect_grad("masked_select broadcast", [](auto& v) {
    return masked_select(v[0], Tensor::from_vector({3}, {1, 0, 1}));
  }, {rand({2, 3}, 52)});
}


// polar_rotation: a rotation (orthonormal, det +1) for a matrix with a negative determinant, the
// identity for a symmetric positive-definite one, and non-finite input gives non-finite output
// (which the trainer's guard skips) instead of a hang or a finite-looking rotation.
TEST(LinearAlgebra, PolarRotationProperCasesAndNonFiniteInput) {
  const Tensor spd = Tensor::from_vector({3, 3}, {2, 0.5f, 0, 0.5f, 3, 0.1f, 0, 0.1f, 1});
  const std::vector<float> r = polar_rotation(spd).to_vector();
  const std::vector<float> eye = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(r[size_t(i)], eye[size_t(i)], 1e-6f);
  const std::vector<float> f = polar_rotation(Tensor::from_vector({3, 3}, {0.3f, 2, 0.1f, 1, -0.2f, 0.4f, 0.2f, 0.1f, 3}))
                                   .to_vector();
  const double det = double(f[0]) * (f[4] * f[8] - f[5] * f[7]) - double(f[1]) * (f[3] * f[8] - f[5] * f[6]) +
                     double(f[2]) * (f[3] * f[7] - f[4] * f[6]);
  EXPECT_NEAR(det, 1.0, 1e-5);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double dot = 0;
      for (int k = 0; k < 3; ++k) dot += double(f[size_t(3 * i + k)]) * f[size_t(3 * j + k)];
      EXPECT_NEAR(dot, i == j ? 1.0 : 0.0, 1e-5);
    }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  bool any_nan = false;
  for (const float v : polar_rotation(Tensor::from_vector({3, 3}, {1, 0, 0, 0, nan, 0, 0, 0, 1})).to_vector())
    any_nan = any_nan || std::isnan(v);
  EXPECT_TRUE(any_nan);
  EXPECT_THROW(polar_rotation(Tensor::zeros({3, 4})), ShapeError);
}

}  // namespace
}  // namespace host3r::nn
