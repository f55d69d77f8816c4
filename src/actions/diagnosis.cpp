#include "critter/diagnosis.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "critter/error.hpp"
#include "util/rng.hpp"

namespace critter {
namespace {

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<long>(mid), values.end());
  return values[mid];
}

// The near-returns of a run of distances d[1..] (d[0] = 0 is the start itself).
StartDiagnosis analyse(const std::vector<double>& d, const DiagnosisOptions& o) {
  StartDiagnosis out;
  out.median_distance = median(std::vector<double>(d.begin() + 1, d.end()));
  const double threshold = o.return_fraction * out.median_distance;
  for (std::size_t t = 1; t < d.size(); ++t) {
    // A near-return is a local minimum below the threshold.
    const bool low = d[t] < threshold && d[t] <= d[t - 1] && (t + 1 == d.size() || d[t] < d[t + 1]);
    if (!low) continue;
    // The dip is V-shaped around its true time: the slope comes from the steeper side.
    double time = static_cast<double>(t);
    if (t + 1 < d.size()) {
      const double before = d[t - 1], after = d[t + 1], at = d[t];
      if (after <= before && before > at) {
        time += at / (before - at) < 0.5 ? at / (before - at) : 0.5;
      } else if (after > at) {
        time -= at / (after - at) < 0.5 ? at / (after - at) : 0.5;
      }
    }
    out.returns.push_back(time);
  }
  if (out.returns.size() < o.min_returns) return out;
  std::vector<double> intervals;
  double previous = 0.0;
  for (double r : out.returns) {
    intervals.push_back(r - previous);
    previous = r;
  }
  const double typical = median(intervals);
  out.periodic = typical > 0.0 && std::all_of(intervals.begin(), intervals.end(), [&](double v) {
                   return std::abs(v - typical) <= o.cluster_tolerance * typical;
                 });
  if (out.periodic) out.period = out.returns.back() / static_cast<double>(out.returns.size());
  return out;
}

}  // namespace

ActionDiagnosis diagnose_action(World& world, std::span<const double> action,
                                const DiagnosisOptions& options, std::span<const double> travel) {
  if (action.size() != world.action_count()) {
    throw InputError(fmt::format("the action has {} components but world '{}' takes {}",
                                 action.size(), world.name(), world.action_count()));
  }
  if (options.starts == 0 || options.repeats < 2) {
    throw InputError("diagnosis needs at least 1 start and 2 repeats");
  }
  ActionDiagnosis out;
  out.action.assign(action.begin(), action.end());
  Rng seeds(options.seed, 11);
  std::vector<double> first(world.sense_count()), now(world.sense_count());
  for (std::size_t k = 0; k < options.starts; ++k) {
    world.reset(seeds.next());
    if (!travel.empty()) {
      for (std::size_t t = 0; t < options.travel_steps; ++t) world.act(travel);
    }
    world.sense(first);
    std::vector<double> d = {0.0};
    for (std::size_t t = 0; t < options.repeats; ++t) {
      world.act(action);
      world.sense(now);
      double sum = 0.0;
      for (std::size_t c = 0; c < now.size(); ++c) sum += (now[c] - first[c]) * (now[c] - first[c]);
      d.push_back(std::sqrt(sum));
    }
    out.starts.push_back(analyse(d, options));
  }
  std::vector<double> periods;
  for (const auto& s : out.starts) {
    if (s.periodic) periods.push_back(s.period);
  }
  out.periodic_starts = periods.size();
  if (!periods.empty()) {
    double mean = 0.0, spread = 0.0;
    for (double p : periods) mean += p / static_cast<double>(periods.size());
    for (double p : periods)
      spread += (p - mean) * (p - mean) / static_cast<double>(periods.size());
    out.period = mean;
    out.period_spread = std::sqrt(spread) / mean;
  }
  const double fraction =
      static_cast<double>(out.periodic_starts) / static_cast<double>(options.starts);
  if (fraction >= options.turn_fraction && out.period_spread <= options.period_tolerance) {
    out.verdict = "turn";
  } else if (fraction < options.travel_fraction) {
    out.verdict = "travel";
  } else {
    out.verdict = "neither";
  }
  return out;
}

nlohmann::json diagnose_model(World& world, const nlohmann::json& model,
                              const DiagnosisOptions& options) {
  if (!model.contains("format") || model["format"] != "critter-model") {
    throw InputError("not a critter model: model.json has no \"format\": \"critter-model\"");
  }
  const std::size_t actions = model.value("actions", nlohmann::json::array()).size();
  if (actions != world.action_count()) {
    throw InputError(
        fmt::format("the model has {} action components but world '{}' takes {}; "
                    "diagnose with the world the history came from",
                    actions, world.name(), world.action_count()));
  }
  // Every primitive from the reset starts.
  struct Entry {
    std::size_t sensorium;
    nlohmann::json primitive;
    ActionDiagnosis first;
    std::optional<ActionDiagnosis> elsewhere;
  };
  std::vector<Entry> entries;
  const auto& sensoria = model.value("sensoria", nlohmann::json::array());
  for (std::size_t s = 0; s < sensoria.size(); ++s) {
    if (!sensoria[s].contains("action_space")) continue;
    for (const auto& p : sensoria[s]["action_space"]["primitives"]) {
      const std::vector<double> action = p["action"].get<std::vector<double>>();
      entries.push_back({s, p, diagnose_action(world, action, options), std::nullopt});
    }
  }
  // The turns again, from starts that a travel primitive reached.
  const Entry* travel = nullptr;
  for (const Entry& e : entries) {
    if (e.first.verdict == "travel" && travel == nullptr) travel = &e;
  }
  if (travel != nullptr) {
    const std::vector<double> moving = travel->first.action;
    for (Entry& e : entries) {
      if (e.first.verdict != "turn") continue;
      e.elsewhere = diagnose_action(world, e.first.action, options, moving);
      const bool same =
          e.elsewhere->verdict == "turn" && std::abs(e.elsewhere->period - e.first.period) <=
                                                options.period_tolerance * e.first.period;
      if (!same) e.first.verdict = "neither";
    }
  }
  const auto starts_json = [](const ActionDiagnosis& d) {
    nlohmann::json starts = nlohmann::json::array();
    for (const auto& start : d.starts) {
      starts.push_back({{"returns", start.returns},
                        {"median_distance", start.median_distance},
                        {"periodic", start.periodic},
                        {"period", start.period}});
    }
    return starts;
  };
  nlohmann::json primitives = nlohmann::json::array();
  for (const Entry& e : entries) {
    const ActionDiagnosis& d = e.first;
    nlohmann::json item = {{"sensorium", e.sensorium},
                           {"component", e.primitive["component"]},
                           {"sign", e.primitive["sign"]},
                           {"action", d.action},
                           {"verdict", d.verdict},
                           {"period", d.period},
                           {"period_spread", d.period_spread},
                           {"periodic_starts", d.periodic_starts},
                           {"starts", starts_json(d)}};
    if (e.elsewhere) {
      item["elsewhere"] = {{"travel", travel->first.action},
                           {"travel_steps", options.travel_steps},
                           {"verdict", e.elsewhere->verdict},
                           {"period", e.elsewhere->period},
                           {"period_spread", e.elsewhere->period_spread},
                           {"periodic_starts", e.elsewhere->periodic_starts},
                           {"starts", starts_json(*e.elsewhere)}};
    }
    primitives.push_back(std::move(item));
  }
  return {{"format", "critter-diagnosis"},
          {"version", 1},
          {"world", world.name()},
          {"parameters",
           {{"starts", options.starts},
            {"seed", options.seed},
            {"repeats", options.repeats},
            {"return_fraction", options.return_fraction},
            {"min_returns", options.min_returns},
            {"cluster_tolerance", options.cluster_tolerance},
            {"period_tolerance", options.period_tolerance},
            {"turn_fraction", options.turn_fraction},
            {"travel_fraction", options.travel_fraction},
            {"travel_steps", options.travel_steps}}},
          {"primitives", primitives}};
}

}  // namespace critter
