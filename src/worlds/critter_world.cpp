#include "critter/critter_world.hpp"
#include "util/math.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>

#include "critter/error.hpp"
#include "util/angle.hpp"
#include "util/rng.hpp"
#include "util/svg.hpp"

namespace critter {
namespace {

constexpr double kPi = std::numbers::pi;
// How far short of a surface a blocked move stops, cells. Keeps the centre strictly outside.
constexpr double kContactGap = 1e-9;

// A direction component that is never exactly zero, so that its reciprocal is finite and slab
// tests never compute 0 * inf.
double nonzero(double component) {
  constexpr double kTiny = 1e-300;
  if (std::abs(component) >= kTiny) return component;
  return std::signbit(component) ? -kTiny : kTiny;
}

// Where the segment p + t d, t in [0, 1], first enters the open box; axis 0 or 1 is the face
// normal. No entry (or a graze along a face) leaves t at its input value.
void segment_enters(const Rect& box, double px, double py, double dx, double dy, double& t,
                    int& axis) {
  const double ix = 1.0 / nonzero(dx);
  const double iy = 1.0 / nonzero(dy);
  const double tx0 = (box.x0 - px) * ix, tx1 = (box.x1 - px) * ix;
  const double ty0 = (box.y0 - py) * iy, ty1 = (box.y1 - py) * iy;
  const double enter_x = std::min(tx0, tx1), leave_x = std::max(tx0, tx1);
  const double enter_y = std::min(ty0, ty1), leave_y = std::max(ty0, ty1);
  const double enter = std::max(enter_x, enter_y);
  const double leave = std::min(leave_x, leave_y);
  if (enter < leave && leave > 0.0 && enter < t) {
    t = std::max(enter, 0.0);
    axis = enter_x >= enter_y ? 0 : 1;
  }
}

}  // namespace

void parse_option(const OptionField& field, std::string_view text, std::vector<Rect>& value) {
  std::vector<Rect> rects;
  while (!text.empty()) {
    const std::size_t end = std::min(text.find(';'), text.size());
    const std::string_view item = text.substr(0, end);
    double v[4];
    std::size_t at = 0;
    for (int k = 0; k < 4; ++k) {
      const std::size_t comma = k < 3 ? item.find(',', at) : item.size();
      const std::string_view number =
          item.substr(at, comma == std::string_view::npos ? 0 : comma - at);
      const auto [stop, error] =
          std::from_chars(number.data(), number.data() + number.size(), v[k]);
      if (comma == std::string_view::npos || error != std::errc() ||
          stop != number.data() + number.size() || !std::isfinite(v[k])) {
        throw InputError(fmt::format(
            "option {} takes rectangles x0,y0,x1,y1 separated by ';', got '{}'", field.name, item));
      }
      at = comma + 1;
    }
    rects.push_back({v[0], v[1], v[2], v[3]});
    text.remove_prefix(std::min(end + 1, text.size()));
  }
  value = std::move(rects);
}

std::string format_option(const std::vector<Rect>& value) {
  std::string text;
  for (const Rect& r : value) {
    text += fmt::format("{}{},{},{},{}", text.empty() ? "" : ";", r.x0, r.y0, r.x1, r.y1);
  }
  return text;
}

std::string option_kind(const std::vector<Rect>&) {
  return "x0,y0,x1,y1;...";
}

void check_option(const OptionField&, const std::vector<Rect>&) {}

CritterWorld::CritterWorld(CritterWorldOptions options) : options_(std::move(options)) {
  const auto& o = options_;
  auto positive = [](double value, const char* name) {
    if (!(value > 0.0) || !std::isfinite(value)) {
      throw InputError(
          fmt::format("critter world option {} must be a positive number, got {}", name, value));
    }
  };
  positive(o.size, "size");
  positive(o.food_square, "food_square");
  positive(o.food_radius, "food_radius");
  positive(o.sonar_range, "sonar_range");
  positive(o.smell_falloff, "smell_falloff");
  positive(o.body_radius, "body_radius");
  positive(o.max_turn_deg, "max_turn_deg");
  positive(o.max_advance, "max_advance");
  if (2.0 * o.body_radius >= o.size) {
    throw InputError(fmt::format("critter world: body_radius {} does not fit in a world of size {}",
                                 o.body_radius, o.size));
  }
  for (std::size_t k = 0; k < o.obstacles.size(); ++k) {
    const Rect& r = o.obstacles[k];
    if (!(r.x0 < r.x1 && r.y0 < r.y1 && r.x0 >= 0 && r.y0 >= 0 && r.x1 <= o.size &&
          r.y1 <= o.size)) {
      throw InputError(
          fmt::format("critter world: obstacle {} [{}, {}] x [{}, {}] is empty or "
                      "outside the {} x {} world",
                      k, r.x0, r.x1, r.y0, r.y1, o.size, o.size));
    }
    inflated_.push_back(
        {r.x0 - o.body_radius, r.y0 - o.body_radius, r.x1 + o.body_radius, r.y1 + o.body_radius});
  }
  if (blocked_at(o.food_x, o.food_y)) {
    throw InputError(fmt::format("critter world: the food centre ({}, {}) cannot be reached",
                                 o.food_x, o.food_y));
  }
  header_.senses.push_back("s_at_food");
  for (std::size_t k = 0; k < kSonars; ++k) {
    header_.senses.push_back(fmt::format("s_sonar_{}", k));
    const double offset = -2.0 * kPi * static_cast<double>(k) / kSonars;
    sonar_cos_[k] = math::cos(offset);
    sonar_sin_[k] = math::sin(offset);
  }
  for (const char* name : {"s_smell", "s_x", "s_y", "s_compass"}) header_.senses.push_back(name);
  header_.actions = o.motor == Motor::tank ? std::vector<std::string>{"a_left", "a_right"}
                                           : std::vector<std::string>{"a_turn", "a_advance"};
  x_ = o.food_x;
  y_ = o.food_y;
}

bool CritterWorld::blocked_at(double x, double y) const {
  const double r = options_.body_radius;
  if (!(x >= r && x <= options_.size - r && y >= r && y <= options_.size - r)) return true;
  return std::any_of(inflated_.begin(), inflated_.end(),
                     [&](const Rect& b) { return x > b.x0 && x < b.x1 && y > b.y0 && y < b.y1; });
}

void CritterWorld::place(double x, double y, double heading) {
  if (blocked_at(x, y)) {
    throw InputError(
        fmt::format("critter world: the critter cannot stand at ({}, {}): it would "
                    "overlap a wall or an obstacle",
                    x, y));
  }
  x_ = x;
  y_ = y;
  heading_ = wrap_angle(heading);
}

void CritterWorld::reset(std::uint64_t seed) {
  Rng rng(seed, 1);
  const double r = options_.body_radius;
  double x, y;
  do {
    x = rng.uniform(r, options_.size - r);
    y = rng.uniform(r, options_.size - r);
  } while (blocked_at(x, y));
  place(x, y, rng.uniform(-kPi, kPi));
  stats_ = {};
  touched_ = false;
}

double CritterWorld::ray_distance(double x, double y, double angle) const {
  const double dx = math::cos(angle), dy = math::sin(angle);
  const double ix = 1.0 / nonzero(dx), iy = 1.0 / nonzero(dy);
  // The walls: the ray leaves [0, size]^2.
  const double wall_x = (ix > 0 ? options_.size - x : -x) * ix;
  const double wall_y = (iy > 0 ? options_.size - y : -y) * iy;
  double best = std::min(wall_x, wall_y);
  // The obstacles: where the ray enters each box.
  for (const Rect& b : options_.obstacles) {
    const double tx0 = (b.x0 - x) * ix, tx1 = (b.x1 - x) * ix;
    const double ty0 = (b.y0 - y) * iy, ty1 = (b.y1 - y) * iy;
    const double enter = std::max(std::min(tx0, tx1), std::min(ty0, ty1));
    const double leave = std::min(std::max(tx0, tx1), std::max(ty0, ty1));
    if (enter <= leave && enter > 0.0) best = std::min(best, enter);
  }
  // The food disc, seen from outside it.
  const double fx = x - options_.food_x, fy = y - options_.food_y;
  const double b = fx * dx + fy * dy;
  const double c = fx * fx + fy * fy - options_.food_radius * options_.food_radius;
  const double discriminant = b * b - c;
  if (c > 0.0 && discriminant >= 0.0) {
    const double t = -b - std::sqrt(discriminant);
    if (t > 0.0) best = std::min(best, t);
  }
  return best;
}

void CritterWorld::sense(std::span<double> out) const {
  const auto& o = options_;
  const double half = 0.5 * o.food_square;
  const double fx = x_ - o.food_x, fy = y_ - o.food_y;
  out[0] = (std::abs(fx) <= half && std::abs(fy) <= half) ? 1.0 : 0.0;

  // The 16 sonars, computed together so that the compiler can vectorize across them.
  const double ch = math::cos(heading_), sh = math::sin(heading_);
  double dx[kSonars], dy[kSonars], ix[kSonars], iy[kSonars], range[kSonars];
  for (std::size_t k = 0; k < kSonars; ++k) {
    dx[k] = ch * sonar_cos_[k] - sh * sonar_sin_[k];
    dy[k] = sh * sonar_cos_[k] + ch * sonar_sin_[k];
    ix[k] = 1.0 / nonzero(dx[k]);
    iy[k] = 1.0 / nonzero(dy[k]);
    const double wall_x = (ix[k] > 0 ? o.size - x_ : -x_) * ix[k];
    const double wall_y = (iy[k] > 0 ? o.size - y_ : -y_) * iy[k];
    range[k] = std::min(wall_x, wall_y);
  }
  for (const Rect& b : o.obstacles) {
    const double bx0 = b.x0 - x_, bx1 = b.x1 - x_, by0 = b.y0 - y_, by1 = b.y1 - y_;
    for (std::size_t k = 0; k < kSonars; ++k) {
      const double tx0 = bx0 * ix[k], tx1 = bx1 * ix[k];
      const double ty0 = by0 * iy[k], ty1 = by1 * iy[k];
      const double enter = std::max(std::min(tx0, tx1), std::min(ty0, ty1));
      const double leave = std::min(std::max(tx0, tx1), std::max(ty0, ty1));
      const bool hit = enter <= leave && enter > 0.0;
      range[k] = hit ? std::min(range[k], enter) : range[k];
    }
  }
  const double c = fx * fx + fy * fy - o.food_radius * o.food_radius;
  if (c > 0.0) {
    for (std::size_t k = 0; k < kSonars; ++k) {
      const double b = fx * dx[k] + fy * dy[k];
      const double discriminant = b * b - c;
      if (discriminant >= 0.0 && b < 0.0)
        range[k] = std::min(range[k], -b - std::sqrt(discriminant));
    }
  }
  const double inverse_range = 1.0 / o.sonar_range;
  for (std::size_t k = 0; k < kSonars; ++k) out[1 + k] = std::min(range[k] * inverse_range, 1.0);

  out[17] = math::exp(-std::sqrt(fx * fx + fy * fy) / o.smell_falloff);
  out[18] = 2.0 * x_ / o.size - 1.0;
  out[19] = 2.0 * y_ / o.size - 1.0;
  out[20] = heading_ / kPi;
}

void CritterWorld::act(std::span<const double> action) {
  if (action.size() != 2) {
    throw InputError(fmt::format("the {} takes 2 action components ({}), got {}", name(),
                                 options_.motor == Motor::tank ? "left, right" : "turn, advance",
                                 action.size()));
  }
  for (std::size_t k = 0; k < 2; ++k) {
    if (!(action[k] >= -1.0 && action[k] <= 1.0)) {
      throw InputError(fmt::format("{} action {} is {}, outside [-1, 1]", name(), k, action[k]));
    }
  }
  ++stats_.steps;
  const double degrees = kPi / 180.0;
  // The turn and the (signed) advance of this step; the tank turns half before and half after.
  double turn = action[0] * options_.max_turn_deg * degrees;
  double advance = action[1] > 0.0 ? action[1] * options_.max_advance : 0.0;
  double turn_before = turn;
  if (options_.motor == Motor::tank) {
    turn = 0.5 * (action[1] - action[0]) * options_.max_turn_deg * degrees;
    advance = 0.5 * (action[0] + action[1]) * options_.max_advance;
    turn_before = 0.5 * turn;
  }
  heading_ = wrap_angle(heading_ + turn_before);
  touched_ = false;
  if (advance != 0.0) {
    const double x0 = x_, y0 = y_;
    const bool touched = move(advance * math::cos(heading_), advance * math::sin(heading_));
    touched_ = touched;
    ++stats_.advancing;
    stats_.contact += touched ? 1 : 0;
    stats_.blocked += math::hypot(x_ - x0, y_ - y0) < 0.5 * std::abs(advance) ? 1 : 0;
  }
  if (turn_before != turn) heading_ = wrap_angle(heading_ + (turn - turn_before));
  const auto cell = [&](double v) {
    return std::min<std::size_t>(9, static_cast<std::size_t>(10.0 * v / options_.size));
  };
  ++stats_.occupancy[10 * cell(y_) + cell(x_)];
}

bool CritterWorld::move(double dx, double dy) {
  const double r = options_.body_radius;
  const Rect room{r, r, options_.size - r, options_.size - r};
  bool touched = false;
  // A slide can meet a second face (a corner), so allow a few legs.
  for (int leg = 0; leg < 3 && (dx != 0.0 || dy != 0.0); ++leg) {
    double t = 1.0;
    int axis = -1;
    for (const Rect& b : inflated_) segment_enters(b, x_, y_, dx, dy, t, axis);
    // Leaving the room through a wall.
    if (x_ + dx > room.x1 || x_ + dx < room.x0) {
      const double tw = ((dx > 0 ? room.x1 : room.x0) - x_) / dx;
      if (tw < t) t = std::max(tw, 0.0), axis = 0;
    }
    if (y_ + dy > room.y1 || y_ + dy < room.y0) {
      const double tw = ((dy > 0 ? room.y1 : room.y0) - y_) / dy;
      if (tw < t) t = std::max(tw, 0.0), axis = 1;
    }
    if (axis < 0) {
      x_ += dx;
      y_ += dy;
      return touched;
    }
    touched = true;
    const double length = math::hypot(dx, dy);
    const double stop = std::max(0.0, t - kContactGap / length);
    const double nx = x_ + stop * dx, ny = y_ + stop * dy;
    if (!blocked_at(nx, ny)) x_ = nx, y_ = ny;
    if (options_.wall_contact == WallContact::stop) return true;
    // Slide: keep the rest of the move along the face that was hit.
    dx *= 1.0 - stop;
    dy *= 1.0 - stop;
    (axis == 0 ? dx : dy) = 0.0;
    if (options_.wall_contact == WallContact::align) {
      // Turn to the direction along the face nearest to the heading.
      heading_ = axis == 0 ? (math::sin(heading_) >= 0 ? 0.5 * kPi : -0.5 * kPi)
                           : (math::cos(heading_) >= 0 ? 0.0 : kPi);
    }
  }
  return touched;
}

std::string CritterWorld::truth() const {
  using nlohmann::json;
  const auto& o = options_;
  json senses = json::array();
  senses.push_back(
      {{"index", 0}, {"name", header_.senses[0]}, {"kind", "at-food"}, {"modality", "at-food"}});
  for (std::size_t k = 0; k < kSonars; ++k) {
    const double degrees = -360.0 * static_cast<double>(k) / kSonars;
    senses.push_back({{"index", 1 + k},
                      {"name", header_.senses[1 + k]},
                      {"kind", "sonar"},
                      {"modality", "sonar"},
                      {"direction_deg", degrees},
                      {"direction_rad", degrees * kPi / 180.0}});
  }
  senses.push_back({{"index", 17}, {"name", "s_smell"}, {"kind", "smell"}, {"modality", "smell"}});
  senses.push_back({{"index", 18}, {"name", "s_x"}, {"kind", "position"}, {"modality", "x"}});
  senses.push_back({{"index", 19}, {"name", "s_y"}, {"kind", "position"}, {"modality", "y"}});
  senses.push_back(
      {{"index", 20}, {"name", "s_compass"}, {"kind", "compass"}, {"modality", "compass"}});
  // The actions, and the motion they make as linear coefficients: turn (degrees
  // counterclockwise) and advance (cells) per step, for scoring.
  json actions = json::array();
  json motion;
  if (o.motor == Motor::tank) {
    for (int side = 0; side < 2; ++side) {
      actions.push_back(
          {{"index", side},
           {"name", header_.actions[static_cast<std::size_t>(side)]},
           {"kind", side == 0 ? "left-track" : "right-track"},
           {"meaning", fmt::format("{} track speed: the step turns (right - left) / 2 * {} "
                                   "degrees counterclockwise and advances (left + right) / 2 * "
                                   "{} cells",
                                   side == 0 ? "left" : "right", o.max_turn_deg, o.max_advance)}});
    }
    motion = {{"turn_deg", {-0.5 * o.max_turn_deg, 0.5 * o.max_turn_deg}},
              {"advance", {0.5 * o.max_advance, 0.5 * o.max_advance}},
              {"advance_forward_only", false}};
  } else {
    actions.push_back({{"index", 0},
                       {"name", "a_turn"},
                       {"kind", "turn"},
                       {"scale", o.max_turn_deg},
                       {"unit", "degrees counterclockwise per step at +1"},
                       {"meaning", fmt::format("turn counterclockwise by a * {} degrees "
                                               "(clockwise when negative), before advancing",
                                               o.max_turn_deg)}});
    actions.push_back({{"index", 1},
                       {"name", "a_advance"},
                       {"kind", "advance"},
                       {"scale", o.max_advance},
                       {"unit", "cells per step at +1"},
                       {"meaning", fmt::format("advance a * {} cells along the new heading; no "
                                               "motion when a <= 0",
                                               o.max_advance)}});
    motion = {{"turn_deg", {o.max_turn_deg, 0.0}},
              {"advance", {0.0, o.max_advance}},
              {"advance_forward_only", true}};
  }
  json obstacles = json::array();
  for (const Rect& r : o.obstacles) obstacles.push_back({r.x0, r.y0, r.x1, r.y1});
  const double advancing = static_cast<double>(std::max<std::size_t>(stats_.advancing, 1));
  // Coverage: cells visited, and the effective share of cells (exp of the occupancy entropy).
  std::size_t visited = 0;
  double entropy = 0.0;
  for (std::size_t count : stats_.occupancy) {
    if (count == 0) continue;
    ++visited;
    const double p = static_cast<double>(count) / static_cast<double>(stats_.steps);
    entropy -= p * math::log(p);
  }
  const json truth = {
      {"format", "critter-truth"},
      {"version", 1},
      {"world", name()},
      {"senses", senses},
      {"actions", actions},
      {"motion", motion},
      {"parameters",
       {{"size", o.size},
        {"obstacles", obstacles},
        {"food_x", o.food_x},
        {"food_y", o.food_y},
        {"food_square", o.food_square},
        {"food_radius", o.food_radius},
        {"sonar_range", o.sonar_range},
        {"smell_falloff", o.smell_falloff},
        {"body_radius", o.body_radius},
        {"max_turn_deg", o.max_turn_deg},
        {"max_advance", o.max_advance},
        {"wall_contact", to_string(o.wall_contact)},
        {"motor", o.motor == Motor::tank ? "tank" : "turn_and_advance"}}},
      {"statistics",
       {{"steps", stats_.steps},
        {"advancing_steps", stats_.advancing},
        {"blocked_steps", stats_.blocked},
        {"contact_steps", stats_.contact},
        {"blocked_fraction_of_advancing", static_cast<double>(stats_.blocked) / advancing},
        {"contact_fraction_of_advancing", static_cast<double>(stats_.contact) / advancing},
        {"cells_visited_of_100", visited},
        {"effective_cells_of_100", math::exp(entropy)}}}};
  return truth.dump(2);
}

std::string CritterWorld::figure_svg(std::span<const std::vector<double>> path) const {
  const auto& o = options_;
  constexpr double kScale = 5.0;
  constexpr double kMargin = 20.0;
  const double side = o.size * kScale;
  Svg svg(side + 2 * kMargin, side + 2 * kMargin + 24);
  // World coordinates have y up; the picture has y down.
  auto px = [&](double x) { return kMargin + x * kScale; };
  auto py = [&](double y) { return kMargin + (o.size - y) * kScale; };
  svg.text(kMargin, 14, fmt::format("critter world, {} steps of random wander", path.size()),
           "font-size:13px;font-family:sans-serif");
  svg.rect(px(0), py(o.size), side, side, "fill:#fbfbf8;stroke:#222;stroke-width:3");
  for (const Rect& r : o.obstacles) {
    svg.rect(px(r.x0), py(r.y1), (r.x1 - r.x0) * kScale, (r.y1 - r.y0) * kScale,
             "fill:#8a8a8a;stroke:#444");
  }
  const double half = 0.5 * o.food_square;
  svg.rect(px(o.food_x - half), py(o.food_y + half), o.food_square * kScale, o.food_square * kScale,
           "fill:#d8f0c8;stroke:#5a9a3a;stroke-dasharray:3 2");
  svg.circle(px(o.food_x), py(o.food_y), o.food_radius * kScale, "fill:#3a8a2a");
  std::vector<std::pair<double, double>> points;
  for (const auto& state : path) points.emplace_back(px(state[0]), py(state[1]));
  if (!points.empty()) {
    svg.polyline(points, "fill:none;stroke:#2a5db0;stroke-width:1;stroke-opacity:0.6");
    svg.circle(points.front().first, points.front().second, 5,
               "fill:none;stroke:#111;stroke-width:2");
  }
  // The critter at its last pose, with a tick for its heading.
  const double cx = path.empty() ? x_ : path.back()[0];
  const double cy = path.empty() ? y_ : path.back()[1];
  const double ch = path.empty() ? heading_ : path.back()[2];
  svg.circle(px(cx), py(cy), std::max(o.body_radius * kScale, 4.0), "fill:#c0392b");
  svg.line(px(cx), py(cy), px(cx + 4 * math::cos(ch)), py(cy + 4 * math::sin(ch)),
           "stroke:#c0392b;stroke-width:2");
  svg.text(kMargin, side + 2 * kMargin + 16,
           "grey: obstacles; green: food (dashed: at-food square); blue: path from the black ring; "
           "red: critter at the end",
           "font-size:12px;font-family:sans-serif;fill:#444");
  return svg.str();
}

}  // namespace critter
