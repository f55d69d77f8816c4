// Figures of the sensor structure: the metrics as heat maps, the threshold sweep and the
// formations (Figure 3 of the paper).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "report/figures.hpp"
#include "util/svg.hpp"

namespace critter {
namespace {

constexpr const char* kFont = "font-family:sans-serif;font-size:11px";

// A colour from white (0) to dark blue (1).
std::string shade(double value) {
  const double v = std::clamp(value, 0.0, 1.0);
  const auto channel = [&](double low, double high) {
    return static_cast<int>(std::lround(high + (low - high) * v));
  };
  return fmt::format("#{:02x}{:02x}{:02x}", channel(20, 255), channel(50, 255), channel(120, 255));
}

}  // namespace

std::string distance_figure(const Model& model) {
  const std::size_t n = model.distances.n;
  // At most 120 cells a side: larger matrices are shown as means over blocks of senses, so
  // that the figure of a 32 x 32 retina stays small (4 x 1024^2 cells would be 380 MB of SVG).
  constexpr std::size_t kMostCells = 120;
  const std::size_t block = (n + kMostCells - 1) / std::max<std::size_t>(kMostCells, 1);
  const std::size_t cells = block > 0 ? (n + block - 1) / block : 0;
  const double cell =
      std::max(2.0, std::min(14.0, 240.0 / static_cast<double>(std::max<std::size_t>(cells, 1))));
  const double side = cell * static_cast<double>(cells);
  const double gap = 40.0;
  Svg svg(4 * (side + gap) + gap, side + 90);
  svg.text(gap, 18, "Intersensor distances (white 0, dark 1; d scaled by 1/sqrt 3)", kFont);
  const std::pair<const char*, const std::vector<double>*> panels[] = {{"d1", &model.distances.d1},
                                                                       {"d2", &model.distances.d2},
                                                                       {"d3", &model.distances.d3},
                                                                       {"d", &model.distances.d}};
  double left = gap;
  for (const auto& [name, matrix] : panels) {
    const double scale = std::string(name) == "d" ? 1.0 / std::sqrt(3.0) : 1.0;
    svg.text(left, 40, name, "font-family:sans-serif;font-size:13px;font-weight:bold");
    for (std::size_t a = 0; a < cells; ++a) {
      for (std::size_t b = 0; b < cells; ++b) {
        double sum = 0.0;
        std::size_t count = 0;
        for (std::size_t i = a * block; i < std::min(n, (a + 1) * block); ++i) {
          for (std::size_t j = b * block; j < std::min(n, (b + 1) * block); ++j) {
            sum += (*matrix)[i * n + j];
            ++count;
          }
        }
        svg.rect(left + cell * static_cast<double>(b), 50 + cell * static_cast<double>(a), cell,
                 cell, "stroke:none;fill:" + shade(sum / static_cast<double>(count) * scale));
      }
    }
    if (cell >= 8 && block == 1) {
      for (std::size_t i = 0; i < n; ++i) {
        svg.text(left - 14, 50 + cell * (static_cast<double>(i) + 0.8), std::to_string(i),
                 "font-family:sans-serif;font-size:7px");
      }
    }
    left += side + gap;
  }
  svg.text(gap, side + 75,
           block == 1 ? fmt::format("{} senses; row and column k are sense k", n)
                      : fmt::format("{} senses; each cell is the mean over {} x {} senses (cell k: "
                                    "senses {} k to {} k + {})",
                                    n, block, block, block, block, block - 1),
           kFont);
  return svg.str();
}

std::string sweep_figure(const Model& model) {
  const double width = 560, height = 260, left = 50, top = 30, bottom = 40;
  const auto& sweep = model.sweep;
  const double low = model.options.grouping.sweep_low;
  const double high = model.options.grouping.sweep_high;
  const double n = static_cast<double>(std::max<std::size_t>(model.distances.n, 1));
  const double plot_w = width - left - 20, plot_h = height - top - bottom;
  auto x = [&](double th) { return left + (th - low) / (high - low) * plot_w; };
  auto y = [&](double count) { return top + plot_h * (1.0 - count / n); };
  Svg svg(width, height);
  svg.text(left, 18,
           fmt::format("Threshold sweep: groups (blue) and largest group (orange); chosen {:.3f}",
                       model.threshold),
           kFont);
  svg.rect(left, top, plot_w, plot_h, "fill:none;stroke:#888");
  // The interval that holds the chosen threshold, shaded.
  for (const auto& s : sweep) {
    if (model.threshold >= s.from && model.threshold < s.to) {
      svg.rect(x(s.from), top, x(s.to) - x(s.from), plot_h, "fill:#fde8c8;stroke:none");
    }
  }
  std::vector<std::pair<double, double>> groups, largest;
  for (const auto& s : sweep) {
    const double g = static_cast<double>(s.groups.size());
    const double l = static_cast<double>(s.largest);
    groups.emplace_back(x(s.from), y(g));
    groups.emplace_back(x(s.to), y(g));
    largest.emplace_back(x(s.from), y(l));
    largest.emplace_back(x(s.to), y(l));
  }
  svg.polyline(groups, "fill:none;stroke:#2a5db0;stroke-width:2");
  svg.polyline(largest, "fill:none;stroke:#e07b00;stroke-width:2");
  svg.line(x(model.threshold), top, x(model.threshold), top + plot_h,
           "stroke:#c0392b;stroke-width:1.5;stroke-dasharray:4 3");
  for (double th = low; th <= high + 1e-9; th += 0.25) {
    svg.text(x(th) - 8, top + plot_h + 16, fmt::format("{:.2f}", th), kFont);
  }
  svg.text(left + plot_w / 2 - 30, height - 6, "threshold on d", kFont);
  svg.text(4, top + 8, fmt::format("{:.0f}", n), kFont);
  svg.text(4, top + plot_h, "0", kFont);
  return svg.str();
}

std::string formation_figure(const Model& model, std::size_t sensorium) {
  const Formation& f = model.sensoria.at(sensorium).formation;
  const double panel = 300, gap = 30;
  Svg svg(2 * panel + 3 * gap, panel + 70);
  svg.text(gap, 18,
           fmt::format("Formation of sensorium {} ({} senses): initial and final layout, stress "
                       "{:.4f}",
                       sensorium, f.sensors.size(), f.stress),
           kFont);
  const auto draw = [&](const std::vector<Point>& points, double left, const char* title) {
    svg.text(left, 40, title, "font-family:sans-serif;font-size:12px;font-weight:bold");
    svg.rect(left, 48, panel, panel, "fill:#fbfbf8;stroke:#bbb");
    // Positions are centred with largest distance 1: they fit in [-1, 1]^2 scaled to the panel.
    const auto px = [&](const Point& p) { return left + panel / 2 + p[0] * panel * 0.45; };
    const auto py = [&](const Point& p) { return 48 + panel / 2 - p[1] * panel * 0.45; };
    const bool labels = points.size() <= 64;
    for (std::size_t k = 0; k < points.size(); ++k) {
      svg.circle(px(points[k]), py(points[k]), labels ? 3 : 1.5, "fill:#2a5db0");
      if (labels) {
        svg.text(px(points[k]) + 4, py(points[k]) - 3, std::to_string(f.sensors[k]),
                 "font-family:sans-serif;font-size:9px");
      }
    }
  };
  draw(f.initial, gap, "initial");
  draw(f.positions, 2 * gap + panel, "final");
  return svg.str();
}

}  // namespace critter
