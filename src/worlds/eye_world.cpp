#include "critter/eye_world.hpp"
#include "util/math.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "critter/error.hpp"
#include "util/angle.hpp"
#include "util/rng.hpp"
#include "util/svg.hpp"

namespace critter {
namespace {

constexpr double kPi = std::numbers::pi;

std::uint64_t mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

double fade(double t) {
  return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

}  // namespace

EyeWorld::EyeWorld(EyeWorldOptions options) : options_(options) {
  const auto& o = options_;
  auto positive = [](double value, const char* name) {
    if (!(value > 0.0) || !std::isfinite(value)) {
      throw InputError(
          fmt::format("eye world option {} must be a positive number, got {}", name, value));
    }
  };
  if (o.retina < 2 || o.retina > 64) {
    throw InputError(fmt::format("eye world option retina must be 2 to 64, got {}", o.retina));
  }
  if (o.octaves < 1 || o.octaves > 8) {
    throw InputError(fmt::format("eye world option octaves must be 1 to 8, got {}", o.octaves));
  }
  positive(o.field_of_view, "field_of_view");
  positive(o.texture_scale, "texture_scale");
  positive(o.contrast, "contrast");
  positive(o.max_shift, "max_shift");
  positive(o.max_turn_deg, "max_turn_deg");
  const std::size_t n = o.retina;
  const double spacing = o.field_of_view / static_cast<double>(n - 1);
  const double middle = 0.5 * static_cast<double>(n - 1);
  for (std::size_t r = 0; r < n; ++r) {
    for (std::size_t c = 0; c < n; ++c) {
      header_.senses.push_back(fmt::format("s_r{}_c{}", r, c));
      offset_x_.push_back((static_cast<double>(c) - middle) * spacing);
      offset_y_.push_back((middle - static_cast<double>(r)) * spacing);
    }
  }
  header_.actions = {"a_dx", "a_dy", "a_turn"};
  amplitude_sum_ = 0.0;
  for (std::size_t k = 0; k < o.octaves; ++k) amplitude_sum_ += std::ldexp(1.0, -int(k));
}

void EyeWorld::reset(std::uint64_t seed) {
  Rng rng(seed, 1);
  const double x = rng.uniform(-1000.0, 1000.0);
  const double y = rng.uniform(-1000.0, 1000.0);
  place(x, y, rng.uniform(-kPi, kPi));
}

void EyeWorld::place(double x, double y, double heading) {
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(heading)) {
    throw InputError(
        fmt::format("eye world: cannot place the eye at ({}, {}) with heading {}", x, y, heading));
  }
  x_ = x;
  y_ = y;
  heading_ = wrap_angle(heading);
}

double EyeWorld::lattice(std::size_t octave, std::int64_t i, std::int64_t j) const {
  std::uint64_t h = mix(options_.texture_seed + 0x9e3779b97f4a7c15ULL * (octave + 1));
  h = mix(h ^ static_cast<std::uint64_t>(i));
  h = mix(h ^ (static_cast<std::uint64_t>(j) * 0xd1342543de82ef95ULL));
  return static_cast<double>(h >> 11) * 0x1.0p-52 - 1.0;
}

double EyeWorld::texture(double x, double y) const {
  double sum = 0.0;
  for (std::size_t o = 0; o < options_.octaves; ++o) {
    const double spacing = std::ldexp(options_.texture_scale, -int(o));
    const double u = x / spacing, v = y / spacing;
    const double fu = std::floor(u), fv = std::floor(v);
    const auto i = static_cast<std::int64_t>(fu), j = static_cast<std::int64_t>(fv);
    const double s = fade(u - fu), t = fade(v - fv);
    const double bottom = lattice(o, i, j) + s * (lattice(o, i + 1, j) - lattice(o, i, j));
    const double top = lattice(o, i, j + 1) + s * (lattice(o, i + 1, j + 1) - lattice(o, i, j + 1));
    sum += std::ldexp(bottom + t * (top - bottom), -int(o));
  }
  return sum;
}

double EyeWorld::brightness(double x, double y) const {
  return math::tanh(options_.contrast * texture(x, y) / amplitude_sum_);
}

void EyeWorld::sense(std::span<double> out) const {
  const std::size_t n = offset_x_.size();
  const double c = math::cos(heading_), s = math::sin(heading_);
  // Where every receptor looks, and the bounding box of them all.
  std::vector<double>& px = look_x_;
  std::vector<double>& py = look_y_;
  px.resize(n);
  py.resize(n);
  double x0 = x_, x1 = x_, y0 = y_, y1 = y_;
  for (std::size_t k = 0; k < n; ++k) {
    px[k] = x_ + c * offset_x_[k] - s * offset_y_[k];
    py[k] = y_ + s * offset_x_[k] + c * offset_y_[k];
    x0 = std::min(x0, px[k]);
    x1 = std::max(x1, px[k]);
    y0 = std::min(y0, py[k]);
    y1 = std::max(y1, py[k]);
  }
  std::fill(out.begin(), out.begin() + static_cast<long>(n), 0.0);
  for (std::size_t o = 0; o < options_.octaves; ++o) {
    const double inverse = 1.0 / std::ldexp(options_.texture_scale, -int(o));
    // The lattice points of this layer under the retina, hashed once each.
    const auto i0 = static_cast<std::int64_t>(std::floor(x0 * inverse));
    const auto j0 = static_cast<std::int64_t>(std::floor(y0 * inverse));
    const auto width = static_cast<std::size_t>(std::floor(x1 * inverse) - double(i0)) + 2;
    const auto height = static_cast<std::size_t>(std::floor(y1 * inverse) - double(j0)) + 2;
    patch_.resize(width * height);
    for (std::size_t b = 0; b < height; ++b) {
      for (std::size_t a = 0; a < width; ++a) {
        patch_[b * width + a] =
            lattice(o, i0 + static_cast<std::int64_t>(a), j0 + static_cast<std::int64_t>(b));
      }
    }
    const double amplitude = std::ldexp(1.0, -int(o));
    for (std::size_t k = 0; k < n; ++k) {
      const double u = px[k] * inverse, v = py[k] * inverse;
      const double fu = std::floor(u), fv = std::floor(v);
      const auto a = static_cast<std::size_t>(static_cast<std::int64_t>(fu) - i0);
      const auto b = static_cast<std::size_t>(static_cast<std::int64_t>(fv) - j0);
      const double* p = patch_.data() + b * width + a;
      const double fs = fade(u - fu), ft = fade(v - fv);
      const double bottom = p[0] + fs * (p[1] - p[0]);
      const double top = p[width] + fs * (p[width + 1] - p[width]);
      out[k] += amplitude * (bottom + ft * (top - bottom));
    }
  }
  const double gain = options_.contrast / amplitude_sum_;
  for (std::size_t k = 0; k < n; ++k) out[k] = math::tanh(gain * out[k]);
}

void EyeWorld::act(std::span<const double> action) {
  if (action.size() != 3) {
    throw InputError(
        fmt::format("the eye takes 3 action components (dx, dy, turn), got {}", action.size()));
  }
  for (std::size_t k = 0; k < 3; ++k) {
    if (!(action[k] >= -1.0 && action[k] <= 1.0)) {
      throw InputError(fmt::format("eye action {} is {}, outside [-1, 1]", k, action[k]));
    }
  }
  const double dx = action[0] * options_.max_shift, dy = action[1] * options_.max_shift;
  const double c = math::cos(heading_), s = math::sin(heading_);
  x_ += c * dx - s * dy;
  y_ += s * dx + c * dy;
  heading_ = wrap_angle(heading_ + action[2] * options_.max_turn_deg * kPi / 180.0);
}

std::string EyeWorld::truth() const {
  using nlohmann::json;
  const auto& o = options_;
  json senses = json::array();
  for (std::size_t k = 0; k < offset_x_.size(); ++k) {
    senses.push_back({{"index", k},
                      {"name", header_.senses[k]},
                      {"kind", "photoreceptor"},
                      {"modality", "retina"},
                      {"row", k / o.retina},
                      {"column", k % o.retina},
                      {"position", {offset_x_[k], offset_y_[k]}}});
  }
  json actions = json::array();
  actions.push_back(
      {{"index", 0},
       {"name", "a_dx"},
       {"kind", "shift-x"},
       {"scale", o.max_shift},
       {"unit", "surface units per step along the eye's x axis at +1"},
       {"meaning", fmt::format("move a * {} along the eye's x axis (its right)", o.max_shift)}});
  actions.push_back(
      {{"index", 1},
       {"name", "a_dy"},
       {"kind", "shift-y"},
       {"scale", o.max_shift},
       {"unit", "surface units per step along the eye's y axis at +1"},
       {"meaning", fmt::format("move a * {} along the eye's y axis (its top)", o.max_shift)}});
  actions.push_back({{"index", 2},
                     {"name", "a_turn"},
                     {"kind", "turn"},
                     {"scale", o.max_turn_deg},
                     {"unit", "degrees counterclockwise per step at +1"},
                     {"meaning", fmt::format("after moving, rotate a * {} degrees "
                                             "counterclockwise about the eye's centre",
                                             o.max_turn_deg)}});
  const nlohmann::json truth = {{"format", "critter-truth"},
                                {"version", 1},
                                {"world", name()},
                                {"senses", senses},
                                {"actions", actions},
                                {"motion",
                                 {{"turn_deg", {0.0, 0.0, o.max_turn_deg}},
                                  {"advance", {o.max_shift, 0.0, 0.0}},
                                  {"lateral", {0.0, o.max_shift, 0.0}},
                                  {"advance_forward_only", false}}},
                                {"parameters",
                                 {{"retina", o.retina},
                                  {"field_of_view", o.field_of_view},
                                  {"texture_scale", o.texture_scale},
                                  {"octaves", o.octaves},
                                  {"contrast", o.contrast},
                                  {"texture_seed", o.texture_seed},
                                  {"max_shift", o.max_shift},
                                  {"max_turn_deg", o.max_turn_deg}}}};
  return truth.dump(2);
}

std::string EyeWorld::figure_svg(std::span<const std::vector<double>> path) const {
  // The square of surface around the path (at least 4 fields of view), drawn as grey cells.
  double x0 = x_, x1 = x_, y0 = y_, y1 = y_;
  for (const auto& p : path) {
    x0 = std::min(x0, p[0]);
    x1 = std::max(x1, p[0]);
    y0 = std::min(y0, p[1]);
    y1 = std::max(y1, p[1]);
  }
  const double side =
      std::max({x1 - x0, y1 - y0, 4.0 * options_.field_of_view}) + 2.0 * options_.field_of_view;
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  const double left = cx - 0.5 * side, bottom = cy - 0.5 * side;
  constexpr double kPixels = 500.0, kMargin = 20.0;
  constexpr int kCells = 60;
  const double scale = kPixels / side;
  Svg svg(kPixels + 2 * kMargin, kPixels + 2 * kMargin + 24);
  auto px = [&](double x) { return kMargin + (x - left) * scale; };
  auto py = [&](double y) { return kMargin + (bottom + side - y) * scale; };
  svg.text(kMargin, 14, fmt::format("roving eye, {} steps of random wander", path.size()),
           "font-size:13px;font-family:sans-serif");
  const double cell = side / kCells;
  for (int b = 0; b < kCells; ++b) {
    for (int a = 0; a < kCells; ++a) {
      const double x = left + (a + 0.5) * cell, y = bottom + (b + 0.5) * cell;
      const int grey = static_cast<int>(std::lround(127.5 + 127.5 * brightness(x, y)));
      svg.rect(px(left + a * cell), py(bottom + (b + 1) * cell), cell * scale + 0.5,
               cell * scale + 0.5, fmt::format("fill:rgb({0},{0},{0})", grey));
    }
  }
  std::vector<std::pair<double, double>> points;
  for (const auto& state : path) points.emplace_back(px(state[0]), py(state[1]));
  if (!points.empty()) {
    svg.polyline(points, "fill:none;stroke:#1f7fff;stroke-width:2");
    svg.circle(points.front().first, points.front().second, 5,
               "fill:none;stroke:#ffd000;stroke-width:2");
  }
  // The retina's outline at the last pose, with a tick along the eye's y axis (its top).
  const double ex = path.empty() ? x_ : path.back()[0];
  const double ey = path.empty() ? y_ : path.back()[1];
  const double eh = path.empty() ? heading_ : path.back()[2];
  const double c = math::cos(eh), s = math::sin(eh), h = 0.5 * options_.field_of_view;
  std::vector<std::pair<double, double>> outline;
  for (auto [u, v] : {std::pair{-h, -h}, {h, -h}, {h, h}, {-h, h}, {-h, -h}}) {
    outline.emplace_back(px(ex + c * u - s * v), py(ey + s * u + c * v));
  }
  svg.polyline(outline, "fill:none;stroke:#c0392b;stroke-width:2.5");
  svg.line(px(ex), py(ey), px(ex - s * h), py(ey + c * h), "stroke:#c0392b;stroke-width:2.5");
  svg.text(kMargin, kPixels + 2 * kMargin + 16,
           "blue: the eye's path from the yellow ring; red: the retina at the end (tick: its top)",
           "font-size:12px;font-family:sans-serif;fill:#444");
  return svg.str();
}

}  // namespace critter
