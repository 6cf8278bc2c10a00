#pragma once
// Minimal static SVG charts for the self-contained HTML report (no scripts, no external files):
// line and scatter series on linear axes with "nice" ticks, a legend, optional equal aspect.
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace host3r::core {

struct PlotSeries {
  std::string label;
  std::string color = "#1f77b4";
  std::vector<double> x, y;
  bool points = false;                    // scatter instead of a polyline
  std::vector<std::string> point_colors;  // optional per-point colours (scatter)
  double point_radius = 1.6;
};

struct PlotSpec {
  std::string id = "plot";  // unique within the HTML page (names the clip path)
  std::string title, x_label, y_label;
  int width = 460, height = 300;
  bool equal_aspect = false;  // same units per pixel on both axes (trajectories, point clouds)
  std::optional<std::pair<double, double>> x_range, y_range;
  std::vector<PlotSeries> series;
};

// An <svg> element; non-finite values are skipped (a polyline is broken there).
std::string svg_plot(const PlotSpec& spec);

// Colour for t in [0, 1] (clamped): a jet-like map, blue (0) -> green -> red (1), "#rrggbb".
std::string error_color(double t);

// Escapes &, <, >, " for HTML/SVG text.
std::string html_escape(const std::string& s);

}  // namespace host3r::core
