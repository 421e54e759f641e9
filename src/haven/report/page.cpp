// The flight report page: summary, map, profiles, search trees, D-matrix, events — in that
// order, each a section with a fixed anchor (#summary, #map, #profiles, #trees, #dmatrix,
// #events) so that readers and tests can find them.
#include <algorithm>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "haven/report/dmatrix.hpp"
#include "haven/report/flight_report.hpp"
#include "haven/report/html.hpp"
#include "haven/report/map.hpp"
#include "haven/report/profile.hpp"
#include "haven/report/svg.hpp"
#include "haven/report/tree.hpp"

namespace haven::report {

namespace {

std::string seconds(double t_s) { return fmt::format("{:.1f}", t_s); }

std::string verdict_class(planning::Verdict v) { return std::string(planning::to_string(v)); }

void contents(HtmlPage& page) {
  page.markup(
      "<p><a href=\"#map\">Map</a> · <a href=\"#profiles\">Profiles</a> · <a "
      "href=\"#trees\">Search trees</a> · <a href=\"#dmatrix\">D-matrix</a> · <a "
      "href=\"#events\">Events</a></p>\n");
}

void summary_section(HtmlPage& page, const FlightReport& r) {
  page.heading("Summary", "summary");
  std::vector<std::vector<std::string>> rows;
  for (const auto& [k, v] : r.summary) rows.push_back({k, v});
  page.table({"item", "value"}, rows);
}

void map_section(HtmlPage& page, const FlightReport& r) {
  page.heading("Map", "map");
  page.figure(draw_map(r),
              "The world in its local frame (east right, north up, metres), the planned and the "
              "flown track and every route the Decision Maker considered (the paper's Figure "
              "8B). Hover a shape for its name or a route for its verdict and reason.");
  page.markup(map_legend_html());
  const auto routes = considered_routes(r.decisions);
  page.subheading(fmt::format("Routes considered ({})", routes.size()));
  if (routes.empty()) {
    page.paragraph("No decision considered a route.");
    return;
  }
  std::vector<std::vector<Cell>> rows;
  for (const auto& c : routes)
    rows.push_back({{std::to_string(c.decision + 1), ""},
                    {seconds(c.decision_t_s), ""},
                    {std::to_string(c.node), ""},
                    {c.schema, ""},
                    {c.site, ""},
                    {c.route, ""},
                    {std::string(planning::to_string(c.verdict)), verdict_class(c.verdict)},
                    {c.reason, ""}});
  page.styled_table({"decision", "t [s]", "node", "schema", "site", "route", "verdict", "reason"},
                    rows);
}

void profile_section(HtmlPage& page, const FlightReport& r) {
  page.heading("Profiles", "profiles");
  for (const auto& f : draw_profiles(r)) page.figure(f.svg, f.caption);
  const auto marks = marks_from_events(r.events);
  if (marks.empty()) return;
  std::vector<std::vector<std::string>> rows;
  for (const auto& m : marks) rows.push_back({seconds(m.t_s), m.label, m.text});
  page.subheading("Marked times");
  page.table({"t [s]", "mark", "event"}, rows);
}

void tree_section(HtmlPage& page, const FlightReport& r, const ReportOptions& options) {
  page.heading("Search trees", "trees");
  if (r.decisions.empty()) {
    page.paragraph("The Decision Maker offered no plan change during the flight.");
    return;
  }
  page.paragraph(
      "One tree per decision that changed the plan (the paper's Figure 7): chosen green, "
      "accepted black, rejected red, not applicable red dashed, pruned blue. Hover a node for "
      "its arguments and reason.");
  for (std::size_t d = 0; d < r.decisions.size(); ++d) {
    const auto& offered = r.decisions[d];
    const auto& dec = offered.decision;
    const auto& plan = dec.plan;
    std::string what = fmt::format("Decision {} at t = {} s: {} ({}), schemas [{}]", d + 1,
                                   seconds(offered.t_s), planning::to_string(plan.terminal),
                                   planning::to_string(dec.status), fmt::join(plan.schemas, " "));
    if (!plan.site.empty()) what += " to " + plan.site;
    if (!plan.route.empty()) what += " via " + plan.route;
    page.subheading(what);
    const auto tree = draw_tree(dec.trace, options.tree_nodes_drawn);
    std::string note = fmt::format(
        "{} schema candidates evaluated, {} nodes in the trace{}, depth {}; {} drawn",
        dec.trace.expanded, dec.trace.nodes.size(),
        dec.trace.truncated ? " (trace cap reached)" : "", dec.trace.max_depth, tree.drawn);
    if (tree.left_out > 0) note += fmt::format(", {} left out of the drawing", tree.left_out);
    page.paragraph(note + ".");
    page.markup("<div class=\"scroll\">\n" + tree.svg + "</div>\n");

    std::vector<std::vector<Cell>> rows;
    const std::size_t listed = std::min(dec.trace.nodes.size(), options.tree_nodes_listed);
    for (std::size_t i = 0; i < listed; ++i) {
      const auto& n = dec.trace.nodes[i];
      std::string args;
      for (const auto& [k, v] : n.args)
        args += fmt::format("{}{}={}", args.empty() ? "" : " ", k, v);
      rows.push_back({{std::to_string(n.id), ""},
                      {std::to_string(n.parent), ""},
                      {std::to_string(n.depth), ""},
                      {n.schema, ""},
                      {args, ""},
                      {std::string(planning::to_string(n.verdict)), verdict_class(n.verdict)},
                      {rejection_text(n), ""}});
    }
    page.styled_table({"node", "parent", "depth", "schema", "arguments", "verdict", "reason"},
                      rows);
    if (listed < dec.trace.nodes.size())
      page.paragraph(fmt::format("{} more nodes not listed.", dec.trace.nodes.size() - listed));
  }
}

void dmatrix_section(HtmlPage& page, const FlightReport& r, const ReportOptions& options) {
  page.heading("D-matrix", "dmatrix");
  if (!r.model) {
    page.paragraph("No model.");
    return;
  }
  const auto table =
      dmatrix_table(*r.model, r.mode, options.dmatrix_max_tests, options.dmatrix_max_faults);
  if (table.html.empty()) {
    page.paragraph("The model has no mode.");
    return;
  }
  std::string note =
      fmt::format("Model {}, mode {}: {} tests × {} faults; 1 = the test detects the fault.",
                  r.model->system, table.mode, r.model->tests.size(), r.model->faults.size());
  if (table.mode != r.mode) note += fmt::format(" (the run's mode {} is not in the model)", r.mode);
  if (table.tests_left_out || table.faults_left_out)
    note += fmt::format(" {} tests and {} faults left out.", table.tests_left_out,
                        table.faults_left_out);
  page.paragraph(note);
  page.markup("<div class=\"scroll\">\n" + table.html + "</div>\n");
}

void event_section(HtmlPage& page, const FlightReport& r) {
  page.heading("Events", "events");
  std::vector<std::vector<std::string>> rows;
  for (const auto& e : r.events) rows.push_back({seconds(e.t_s), e.kind, e.text});
  page.table({"t [s]", "event", "text"}, rows);
}

}  // namespace

std::string render_flight_report(const FlightReport& report, const ReportOptions& options) {
  HtmlPage page(report.title.empty() ? "Flight report" : "Flight report: " + report.title);
  contents(page);
  summary_section(page, report);
  map_section(page, report);
  profile_section(page, report);
  tree_section(page, report, options);
  dmatrix_section(page, report, options);
  event_section(page, report);
  return page.render();
}

}  // namespace haven::report
