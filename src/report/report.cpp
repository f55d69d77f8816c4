// The report as HTML: the quality table, then every figure.
#include "critter/report.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <map>

#include "critter/amvf.hpp"
#include "report/figures.hpp"
#include "util/svg.hpp"

namespace critter {
namespace {

// How the senses were scaled and which readings were sentinels: a summary line, and a table of
// every sense when there are few.
std::string scaling_html(const Model& model) {
  const std::size_t n = model.header.sense_count();
  if (model.normalization.size() != n) return "";
  std::map<std::string_view, std::size_t> kinds;
  std::size_t at_top = 0, at_bottom = 0;
  double least = 1.0, most = 0.0;
  for (const SenseScaling& s : model.normalization) {
    ++kinds[to_string(s.kind)];
    if (!s.sentinel) continue;
    (*s.sentinel >= s.sentinel_edge ? at_top : at_bottom) += 1;
    least = std::min(least, s.sentinel_share);
    most = std::max(most, s.sentinel_share);
  }
  std::vector<std::string> parts;
  for (const auto& [kind, count] : kinds) parts.push_back(fmt::format("{} {}", count, kind));
  std::string html = fmt::format(
      "<p>Scaling: {} (robust: Tukey's fences Q1 &minus; {:.3g} IQR and Q3 + {:.3g} IQR of what "
      "the sense ordinarily reads map to &minus;1 and 1; beyond them it saturates). ",
      fmt::join(parts, ", "), model.options.fence, model.options.fence);
  if (at_top + at_bottom == 0) {
    html += "No sense repeats a sentinel reading at an end of its range.";
  } else {
    html += fmt::format(
        "{} senses repeat a sentinel reading at their maximum and {} at their minimum, on "
        "{:.2f}% to {:.2f}% of their readings; it is {}.",
        at_top, at_bottom, 100 * least, 100 * most,
        model.options.sentinel_mode == SentinelMode::missing
            ? "treated as missing (no statistic counts it)"
            : "left out of the quartiles and saturates at the end of the range");
  }
  html += "</p>\n";
  if (n > 40) return html;
  html +=
      "<table><tr><th>sense</th><th>kind</th><th>low</th><th>high</th><th>sentinel</th>"
      "<th>share</th></tr>\n";
  for (std::size_t c = 0; c < n; ++c) {
    const SenseScaling& s = model.normalization[c];
    const bool dead = std::find(model.dead.begin(), model.dead.end(), c) != model.dead.end();
    html += fmt::format(
        "<tr><td>{} {}</td><td>{}{}</td><td>{:.4g}</td><td>{:.4g}</td><td>{}</td><td>{}</td>"
        "</tr>\n",
        c, xml_escape(model.header.senses[c]), to_string(s.kind), dead ? " (dead)" : "", s.low,
        s.high, s.sentinel ? fmt::format("{:.6g}", *s.sentinel) : "&mdash;",
        s.sentinel ? fmt::format("{:.2f}%", 100 * s.sentinel_share) : "&mdash;");
  }
  return html + "</table>\n";
}

// How many steps each action box got: a grid over the first two action components (rows the
// first, columns the second) summed over any others, boxes with min_count steps or more in
// bold, the primitives' boxes in brackets.
std::string box_count_html(const Model& model, const ActionSpace& space) {
  const std::size_t na = model.header.action_count();
  const std::size_t per = space.boxes_per_component;
  const std::size_t columns = na >= 2 ? per : 1;
  const ActionBoxes boxes(na, per, space.box_ranges);
  std::vector<std::size_t> grid(per * columns, 0);
  std::vector<bool> primitive(per * columns, false);
  std::size_t total = 0;
  const auto cell = [&](std::size_t box) {
    const auto at = boxes.intervals(box);
    return na >= 2 ? at[0] * per + at[1] : at[0];
  };
  for (const auto& b : space.amvf) {
    grid[cell(b.box)] += b.count;
    total += b.count;
  }
  for (const auto& p : space.primitives) primitive[cell(p.box)] = true;
  std::string html = fmt::format(
      "<p>Steps per action box ({} steps; rows: {}{}; bold: at least min_count = {} steps, in the "
      "SVD; [brackets]: a primitive's box).</p>\n<table><tr><th></th>",
      total, xml_escape(model.header.actions[0]),
      na >= 2 ? fmt::format(", columns: {}", xml_escape(model.header.actions[1])) : "",
      model.options.action.min_count);
  // The centre of interval i of component k.
  const auto centre = [&](std::size_t k, std::size_t i) {
    std::vector<std::size_t> at(na, per / 2);
    at[k] = i;
    std::size_t box = 0;
    for (std::size_t c = 0; c < na; ++c) box = box * per + at[c];
    return fmt::format("{:.2f}", boxes.center(box)[k]);
  };
  for (std::size_t j = 0; j < columns; ++j) {
    html += fmt::format("<th>{}</th>", na >= 2 ? centre(1, j) : "steps");
  }
  html += "</tr>\n";
  for (std::size_t i = 0; i < per; ++i) {
    html += fmt::format("<tr><th>{}</th>", centre(0, i));
    for (std::size_t j = 0; j < columns; ++j) {
      const std::size_t count = grid[i * columns + j];
      std::string text = count == 0 ? "" : std::to_string(count);
      if (count >= model.options.action.min_count) text = "<b>" + text + "</b>";
      if (primitive[i * columns + j]) text = "[" + text + "]";
      html += "<td>" + text + "</td>";
    }
    html += "</tr>\n";
  }
  return html + "</table>\n";
}

}  // namespace

std::string report_html(const Model& model, const ReportInputs& inputs) {
  std::string body;
  const auto section = [&](const std::string& title) {
    body += fmt::format("<h2>{}</h2>\n", xml_escape(title));
  };
  const auto figure = [&](const std::string& svg, const std::string& caption) {
    body +=
        fmt::format("<figure>{}<figcaption>{}</figcaption></figure>\n", svg, xml_escape(caption));
  };
  body += fmt::format(
      "<h1>critter report</h1>\n<p>History <code>{}</code>: {} steps, {} senses, "
      "{} action components. {}</p>\n",
      xml_escape(inputs.history), model.steps, model.header.sense_count(),
      model.header.action_count(),
      inputs.truth ? "A truth file was found: the measures against it are shown."
                   : "No truth file: only the measures that need no truth are "
                     "shown.");

  // The quality table first: it is what a reader wants to know.
  section("Measures of learning quality");
  const auto measures = quality_measures(model, inputs.truth, inputs.diagnosis);
  std::size_t met = 0;
  body +=
      "<table><tr><th>stage</th><th>measure</th><th>value</th><th>target</th><th>met</th></tr>\n";
  for (const auto& m : measures) {
    met += m.met ? 1 : 0;
    body += fmt::format(
        "<tr class=\"{}\"><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
        m.met ? "met" : "unmet", xml_escape(m.stage), xml_escape(m.name), xml_escape(m.value),
        xml_escape(m.target), m.met ? "&#10003;" : "&#10007;");
  }
  body +=
      fmt::format("</table>\n<p id=\"summary\">{} of {} measures met.</p>\n", met, measures.size());

  if (!inputs.world_svg.empty()) {
    section("The world (Figure 1)");
    figure(inputs.world_svg, "The world and the robot's path over the first steps.");
  }
  section("Groups (§4.3)");
  body += fmt::format("<p>Threshold {:.4f}: {}.</p>\n<p>Groups:", model.threshold,
                      xml_escape(model.threshold_reason));
  for (const auto& g : model.groups) body += fmt::format(" ({})", fmt::join(g, " "));
  body += "</p>\n";
  body += fmt::format("<p>Dead senses (never changed: in no group and no formation): {}.</p>\n",
                      index_list(model.dead));
  body += scaling_html(model);
  figure(sweep_figure(model),
         "Number of groups and size of the largest group against the "
         "threshold; the chosen interval is shaded.");
  figure(distance_figure(model), "The metrics d1, d2, d3 and d between every two senses (§4.2).");
  for (std::size_t k = 0; k < model.sensoria.size(); ++k) {
    const auto& s = model.sensoria[k];
    section(fmt::format("Sensorium {}: senses {}", k, fmt::join(s.formation.sensors, " ")));
    figure(formation_figure(model, k), "Formation (Figure 3): initial and final layout (§4.4).");
    body += s.motion_levels == 1
                ? std::string(
                      "<p>Motion detectors (§4.5): the paper's alone (a step moves the "
                      "pattern by at most about a spacing).</p>\n")
                : fmt::format(
                      "<p>Motion detectors (§4.5): {} levels, the coarsest blurred over {} "
                      "spacings (a step moves the pattern by more than a spacing).</p>\n",
                      s.motion_levels, std::size_t{1} << (s.motion_levels - 1));
    if (!s.action_space) continue;
    figure(amvf_figure(model, k), "Average motion vector fields (Figure 4, §4.6).");
    figure(components_figure(model, k), "Principal fields (Figure 6, §4.7).");
    figure(spectrum_figure(model, k), "Singular value spectrum.");
    figure(coefficient_figure(model, k), "Coefficients of every box on b1 and b2.");
    body += box_count_html(model, *s.action_space);
    body +=
        "<table><tr><th>component</th><th>sign</th><th>action</th><th>cosine</th>"
        "<th>share</th></tr>\n";
    for (const auto& p : s.action_space->primitives) {
      body += fmt::format(
          "<tr><td>PC{}</td><td>{}</td><td>{}</td><td>{:.3f}</td><td>{:.3f}</td>"
          "</tr>\n",
          p.component + 1, p.sign > 0 ? "+" : "&minus;", format_action(p.action), p.cosine,
          p.share);
    }
    body += fmt::format("</table>\n<p>{} degrees of freedom.</p>\n", s.action_space->dof);
  }
  if (inputs.diagnosis) {
    section("Turn or travel (§4.8)");
    body +=
        "<table><tr><th>action</th><th>verdict</th><th>period (steps)</th><th>spread</th>"
        "<th>periodic starts</th><th>after travelling</th></tr>\n";
    for (const auto& p : inputs.diagnosis->primitives) {
      const ActionDiagnosis& d = p.result;
      std::string elsewhere = "&mdash;";
      if (p.elsewhere) {
        const ActionDiagnosis& e = *p.elsewhere;
        elsewhere = fmt::format("{}, period {:.3f}, {} of {} periodic", to_string(e.verdict),
                                e.period, e.periodic_starts, e.starts.size());
      }
      body += fmt::format(
          "<tr><td>{}</td><td>{}</td><td>{:.3f}</td><td>{:.2f}%</td><td>{} of {}</td><td>{}</td>"
          "</tr>\n",
          format_action(d.action), to_string(d.verdict), d.period, 100 * d.period_spread,
          d.periodic_starts, d.starts.size(), elsewhere);
    }
    body += "</table>\n";
  }
  return fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
      "<title>critter report</title>\n<style>\n"
      "body {{ font-family: sans-serif; max-width: 1250px; margin: 2em auto; color: #222; }}\n"
      "table {{ border-collapse: collapse; margin: 0.5em 0; }}\n"
      "td, th {{ border: 1px solid #ccc; padding: 3px 8px; text-align: left; }}\n"
      "tr.met td:last-child {{ color: #1a7f37; }} tr.unmet td:last-child {{ color: #c0392b; }}\n"
      "figure {{ margin: 1em 0; }} figcaption {{ font-size: 0.9em; color: #555; }}\n"
      "</style></head><body>\n{}</body></html>\n",
      body);
}

}  // namespace critter
