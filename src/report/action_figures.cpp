// Figures of the action space: the paper's Figures 4 and 6, the singular value spectrum and the
// map of every box's coefficients over the action plane.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "report/figures.hpp"
#include "util/svg.hpp"

namespace critter {
namespace {

constexpr const char* kFont = "font-family:sans-serif;font-size:11px";
constexpr double kPanel = 190;

double largest_vector(const std::vector<double>& field) {
  double largest = 0.0;
  for (std::size_t i = 0; i + 1 < field.size(); i += 2) {
    largest = std::max(largest, std::hypot(field[i], field[i + 1]));
  }
  return largest;
}

// One vector field drawn at the formation's positions in a square panel: a dot per unit and
// an arrow, the longest `reach` of the panel long when its length is `scale`.
void draw_field(Svg& svg, const Formation& f, const std::vector<double>& field, double left,
                double top, double scale, const std::string& title) {
  svg.rect(left, top, kPanel, kPanel, "fill:#fbfbf8;stroke:#bbb");
  svg.text(left + 4, top + 14, title, kFont);
  const double reach = 0.22 * kPanel;
  for (std::size_t i = 0; i < f.positions.size(); ++i) {
    const double x = left + kPanel / 2 + f.positions[i][0] * kPanel * 0.7;
    const double y = top + kPanel / 2 + 8 - f.positions[i][1] * kPanel * 0.7;
    svg.circle(x, y, 1.8, "fill:#777");
    if (scale <= 0.0) continue;
    const double dx = field[2 * i] / scale * reach, dy = -field[2 * i + 1] / scale * reach;
    svg.line(x, y, x + dx, y + dy, "stroke:#c0392b;stroke-width:1.6");
    // An arrow head: two short strokes back from the tip.
    const double length = std::hypot(dx, dy);
    if (length > 3) {
      const double ux = dx / length, uy = dy / length, head = std::min(5.0, 0.4 * length);
      for (double side : {-1.0, 1.0}) {
        svg.line(x + dx, y + dy, x + dx - head * (ux - 0.5 * side * uy),
                 y + dy - head * (uy + 0.5 * side * ux), "stroke:#c0392b;stroke-width:1.6");
      }
    }
  }
}

// A colour from blue (-1) through white (0) to red (+1).
std::string diverging(double value) {
  const double v = std::clamp(value, -1.0, 1.0);
  const auto mix = [&](int towards) {
    return static_cast<int>(std::lround(255 + (towards - 255) * std::abs(v)));
  };
  if (v >= 0) return fmt::format("#{:02x}{:02x}{:02x}", mix(200), mix(40), mix(40));
  return fmt::format("#{:02x}{:02x}{:02x}", mix(40), mix(90), mix(200));
}

}  // namespace

std::string format_action(const std::vector<double>& action) {
  std::vector<std::string> parts;
  for (double v : action) parts.push_back(fmt::format("{:.2f}", v));
  return fmt::format("({})", fmt::join(parts, ", "));
}

std::string amvf_figure(const Model& model, std::size_t sensorium) {
  const Sensorium& s = model.sensoria.at(sensorium);
  const ActionSpace& space = *s.action_space;
  // The paper's six boxes for a two-component motor (the end and middle intervals of the first
  // against the end intervals of the second); otherwise the primitives' boxes.
  std::vector<std::size_t> wanted;
  const std::size_t per = space.boxes_per_component;
  if (model.header.action_count() == 2) {
    for (std::size_t j : {std::size_t{0}, per - 1}) {
      for (std::size_t i : {std::size_t{0}, per / 2, per - 1}) wanted.push_back(i * per + j);
    }
  } else {
    for (const auto& p : space.primitives) wanted.push_back(p.box);
  }
  std::vector<const BoxField*> shown;
  for (std::size_t id : wanted) {
    for (const auto& b : space.amvf) {
      if (b.box == id) shown.push_back(&b);
    }
  }
  double scale = 0.0;
  for (const BoxField* b : shown) scale = std::max(scale, largest_vector(b->field));
  const std::size_t columns = 3;
  const std::size_t rows = (shown.size() + columns - 1) / columns;
  Svg svg(columns * (kPanel + 10) + 20, static_cast<double>(rows) * (kPanel + 10) + 40);
  svg.text(10, 18, "Average motion vector fields of action boxes (Figure 4), one scale", kFont);
  for (std::size_t k = 0; k < shown.size(); ++k) {
    draw_field(svg, s.formation, shown[k]->field,
               10 + static_cast<double>(k % columns) * (kPanel + 10),
               30 + static_cast<double>(k / columns) * (kPanel + 10), scale,
               fmt::format("{}  n={}", format_action(shown[k]->center), shown[k]->count));
  }
  return svg.str();
}

std::string components_figure(const Model& model, std::size_t sensorium) {
  const Sensorium& s = model.sensoria.at(sensorium);
  const ActionSpace& space = *s.action_space;
  const std::size_t shown = std::min<std::size_t>(3, space.components.size());
  Svg svg(static_cast<double>(shown) * (kPanel + 10) + 20, kPanel + 50);
  svg.text(10, 18, "The first principal fields of the amvf space (Figure 6)", kFont);
  for (std::size_t k = 0; k < shown; ++k) {
    const auto& c = space.components[k];
    draw_field(svg, s.formation, c.field, 10 + static_cast<double>(k) * (kPanel + 10), 30,
               largest_vector(c.field),
               fmt::format("b{}: {:.1f}% of variance", k + 1, 100 * c.variance_fraction));
  }
  return svg.str();
}

std::string spectrum_figure(const Model& model, std::size_t sensorium) {
  const ActionSpace& space = *model.sensoria.at(sensorium).action_space;
  const double width = 420, height = 220, left = 50, top = 30, plot_h = 150;
  Svg svg(width, height);
  svg.text(10, 18, "Singular values of the amvf table; dashed: the noise level x noise_factor",
           kFont);
  const double largest = space.components.empty() ? 1.0 : space.components[0].singular_value;
  const double bar =
      (width - left - 20) / static_cast<double>(std::max<std::size_t>(space.components.size(), 1));
  for (std::size_t k = 0; k < space.components.size(); ++k) {
    const double h = plot_h * space.components[k].singular_value / largest;
    const double x = left + static_cast<double>(k) * bar;
    svg.rect(x + 4, top + plot_h - h, bar - 8, h,
             k < space.significant ? "fill:#2a5db0" : "fill:#aab");
    svg.text(x + bar / 2 - 8, top + plot_h + 14, fmt::format("b{}", k + 1), kFont);
    svg.text(x + 4, top + plot_h - h - 3, fmt::format("{:.3g}", space.components[k].singular_value),
             "font-family:sans-serif;font-size:9px");
  }
  const double noise =
      top + plot_h -
      plot_h * model.options.action.noise_factor * space.noise_singular_value / largest;
  if (noise > top) {
    svg.line(left, noise, width - 20, noise, "stroke:#c0392b;stroke-dasharray:4 3");
  }
  svg.line(left, top + plot_h, width - 20, top + plot_h, "stroke:#444");
  return svg.str();
}

std::string coefficient_figure(const Model& model, std::size_t sensorium) {
  const ActionSpace& space = *model.sensoria.at(sensorium).action_space;
  const std::size_t n = space.boxes_per_component;
  const std::size_t na = model.header.action_count();
  const std::size_t shown = std::min<std::size_t>(2, space.components.size());
  const double cell = std::min(18.0, 200.0 / static_cast<double>(n));
  const double side = cell * static_cast<double>(n);
  Svg svg(static_cast<double>(shown) * (side + 60) + 40, side + 90);
  svg.text(10, 18, "Coefficients of every box on b1 and b2", kFont);
  for (std::size_t k = 0; k < shown; ++k) {
    double largest = 0.0;
    for (const auto& b : space.amvf) {
      if (b.used) largest = std::max(largest, std::abs(b.coefficients[k]));
    }
    const double left = 30 + static_cast<double>(k) * (side + 60);
    svg.text(left, 40, fmt::format("b{}", k + 1), "font-family:sans-serif;font-size:12px");
    svg.rect(left, 48, side, na >= 2 ? side : cell, "fill:#eee;stroke:#bbb");
    const ActionBoxes boxes(na, n, space.box_ranges);
    for (const auto& b : space.amvf) {
      if (!b.used) continue;
      // Only boxes whose components beyond the first two sit in their middle interval.
      const auto at = boxes.intervals(b.box);
      bool middle = true;
      for (std::size_t c = 2; c < na; ++c) middle = middle && at[c] == n / 2;
      if (!middle) continue;
      const auto i = static_cast<double>(at[0]);
      const double j = na >= 2 ? static_cast<double>(at[1]) : 0.0;
      const double y = na >= 2 ? 48 + side - (j + 1) * cell : 48;
      svg.rect(left + i * cell, y, cell, cell,
               "stroke:none;fill:" + diverging(largest > 0 ? b.coefficients[k] / largest : 0));
    }
  }
  svg.text(30, side + 66,
           na >= 2 ? "across: action component 0, up: component 1 (others at their middle box)"
                   : "along action component 0",
           kFont);
  svg.text(30, side + 82, "red: positive, blue: negative, grey: too few steps", kFont);
  return svg.str();
}

}  // namespace critter
