#include "core/util/svg_plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace host3r::core {

std::string html_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string error_color(double t) {
  t = std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 1.0;
  auto ramp = [](double x) { return std::clamp(1.5 - std::abs(4.0 * x), 0.0, 1.0); };
  const int r = static_cast<int>(std::lround(255 * ramp(t - 0.75)));
  const int g = static_cast<int>(std::lround(255 * ramp(t - 0.5)));
  const int b = static_cast<int>(std::lround(255 * ramp(t - 0.25)));
  return fmt::format("#{:02x}{:02x}{:02x}", r, g, b);
}

namespace {

double nice_step(double range, int target_ticks) {
  if (!(range > 0)) return 1.0;
  const double raw = range / target_ticks;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * mag;
}

std::pair<double, double> data_range(const PlotSpec& spec, bool x_axis) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& s : spec.series) {
    for (double v : x_axis ? s.x : s.y) {
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    }
  }
  if (!std::isfinite(lo)) return {0.0, 1.0};
  if (hi - lo <= 0) {
    const double pad = std::abs(lo) > 0 ? 0.1 * std::abs(lo) : 1.0;
    return {lo - pad, hi + pad};
  }
  return {lo, hi};
}

std::string fmt_tick(double v, double step) {
  if (std::abs(v) < step * 1e-9) v = 0;
  const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
  return fmt::format("{:.{}f}", v, decimals);
}

}  // namespace

std::string svg_plot(const PlotSpec& spec) {
  const double ml = 58, mr = 12, mt = 28, mb = 42;
  const double pw = spec.width - ml - mr, ph = spec.height - mt - mb;
  // Plain variables, not structured bindings: the lambdas below capture them (clang 14 cannot).
  const auto x_range = spec.x_range ? *spec.x_range : data_range(spec, true);
  const auto y_range = spec.y_range ? *spec.y_range : data_range(spec, false);
  double x0 = x_range.first, x1 = x_range.second, y0 = y_range.first, y1 = y_range.second;
  if (spec.equal_aspect) {
    const double per_px = std::max((x1 - x0) / pw, (y1 - y0) / ph);
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    x0 = cx - 0.5 * per_px * pw, x1 = cx + 0.5 * per_px * pw;
    y0 = cy - 0.5 * per_px * ph, y1 = cy + 0.5 * per_px * ph;
  }
  auto sx = [&](double x) { return ml + (x - x0) / (x1 - x0) * pw; };
  auto sy = [&](double y) { return mt + ph - (y - y0) / (y1 - y0) * ph; };
  std::string out = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" "
      "font-family=\"sans-serif\" font-size=\"11\">\n",
      spec.width, spec.height, spec.width, spec.height);
  out += fmt::format("<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"white\"/>\n", spec.width, spec.height);
  out += fmt::format("<text x=\"{}\" y=\"16\" text-anchor=\"middle\" font-size=\"13\">{}</text>\n", spec.width / 2,
                     html_escape(spec.title));
  const double xs = nice_step(x1 - x0, 6), ys = nice_step(y1 - y0, 5);
  for (double t = std::ceil(x0 / xs) * xs; t <= x1 + 1e-9 * xs; t += xs) {
    out += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#e5e5e5\"/>", sx(t), mt, sx(t), mt + ph);
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n", sx(t), mt + ph + 14, fmt_tick(t, xs));
  }
  for (double t = std::ceil(y0 / ys) * ys; t <= y1 + 1e-9 * ys; t += ys) {
    out += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#e5e5e5\"/>", ml, sy(t), ml + pw, sy(t));
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>\n", ml - 4, sy(t) + 4, fmt_tick(t, ys));
  }
  out += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#444\"/>\n", ml, mt, pw, ph);
  out += fmt::format("<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", ml + pw / 2, spec.height - 6,
                     html_escape(spec.x_label));
  out += fmt::format("<text x=\"12\" y=\"{:.1f}\" text-anchor=\"middle\" transform=\"rotate(-90 12 {:.1f})\">{}</text>\n",
                     mt + ph / 2, mt + ph / 2, html_escape(spec.y_label));
  const std::string clip = "clip-" + html_escape(spec.id);
  out += fmt::format("<clipPath id=\"{}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath><g clip-path=\"url(#{})\">\n",
                     clip, ml, mt, pw, ph, clip);
  for (const auto& s : spec.series) {
    const size_t n = std::min(s.x.size(), s.y.size());
    if (s.points) {
      for (size_t i = 0; i < n; ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        const std::string& c = i < s.point_colors.size() ? s.point_colors[i] : s.color;
        out += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"{}\" fill=\"{}\"/>", sx(s.x[i]), sy(s.y[i]), s.point_radius, c);
      }
      out += "\n";
      continue;
    }
    std::string pts;
    auto flush = [&]() {
      if (!pts.empty()) {
        out += fmt::format("<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\" points=\"{}\"/>\n", s.color, pts);
      }
      pts.clear();
    };
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        flush();
        continue;
      }
      pts += fmt::format("{:.1f},{:.1f} ", sx(s.x[i]), sy(s.y[i]));
    }
    flush();
  }
  out += "</g>\n";
  double ly = mt + 12;
  for (const auto& s : spec.series) {
    if (s.label.empty()) continue;
    out += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"10\" height=\"10\" fill=\"{}\"/>", ml + pw - 120, ly - 9, s.color);
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\">{}</text>\n", ml + pw - 106, ly, html_escape(s.label));
    ly += 14;
  }
  out += "</svg>\n";
  return out;
}

}  // namespace host3r::core
