#include "haven/report/tree.hpp"

#include <algorithm>
#include <map>
#include <vector>

#include <fmt/format.h>

#include "haven/report/map.hpp"
#include "haven/report/svg.hpp"

namespace haven::report {

namespace {

constexpr double kBoxW = 112, kBoxH = 44, kSlotW = 120, kRowH = 74, kMargin = 12;
constexpr std::size_t kLineChars = 18;

// The argument that names what a schema tried, in this order of preference.
constexpr const char* kMainArgs[] = {"site", "waypoint", "procedure", "recovery", "route"};

std::string clip(std::string text, std::size_t chars = kLineChars) {
  if (text.size() <= chars) return text;
  // Cut at a UTF-8 boundary so that the page stays valid UTF-8.
  std::size_t cut = chars - 1;
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  return text.substr(0, cut) + "…";
}

std::string main_arg(const planning::TraceNode& n) {
  for (const char* key : kMainArgs)
    if (auto it = n.args.find(key); it != n.args.end()) return it->second;
  return n.args.empty() ? std::string() : n.args.begin()->second;
}

}  // namespace

std::string verdict_color(planning::Verdict verdict) {
  switch (verdict) {
    case planning::Verdict::chosen: return "#00a000";
    case planning::Verdict::accepted: return "#111111";
    case planning::Verdict::pruned: return "#1f5fbf";
    case planning::Verdict::rejected:
    case planning::Verdict::not_applicable: return "#d00000";
  }
  return "#d00000";
}

std::string node_label(const planning::TraceNode& n) {
  std::string out = n.schema.empty() ? "root" : n.schema;
  for (const auto& [k, v] : n.args) out += fmt::format(" {}={}", k, v);
  return out;
}

TreeDrawing draw_tree(const planning::Trace& trace, std::size_t max_nodes) {
  TreeDrawing out;
  // Select: exploration order, parent already selected (the root has parent == id).
  std::map<std::size_t, std::size_t> slot_of_id;  // id → index into `kept`
  std::vector<const planning::TraceNode*> kept;
  for (const auto& n : trace.nodes) {
    if (kept.size() >= max_nodes) break;
    const bool root = n.parent == n.id;
    if (!root && !slot_of_id.count(n.parent)) continue;
    if (slot_of_id.count(n.id)) continue;  // a repeated id: keep the first
    slot_of_id[n.id] = kept.size();
    kept.push_back(&n);
  }
  out.drawn = kept.size();
  out.left_out = trace.nodes.size() - kept.size();

  // Children in exploration order; depth from the parent chain.
  const std::size_t count = kept.size();
  std::vector<std::vector<std::size_t>> children(count);
  std::vector<std::size_t> level(count, 0);
  std::vector<std::size_t> roots;
  for (std::size_t i = 0; i < count; ++i) {
    const auto* n = kept[i];
    if (n->parent == n->id) {
      roots.push_back(i);
      continue;
    }
    const std::size_t p = slot_of_id.at(n->parent);
    children[p].push_back(i);
    level[i] = level[p] + 1;
  }
  // Leaves take successive columns; a parent sits over the middle of its children.
  std::vector<double> column(count, 0);
  double next_column = 0;
  std::vector<std::pair<std::size_t, bool>> stack;  // (node, children done)
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, false});
  while (!stack.empty()) {
    auto [i, done] = stack.back();
    stack.pop_back();
    if (children[i].empty()) {
      column[i] = next_column++;
    } else if (done) {
      column[i] = (column[children[i].front()] + column[children[i].back()]) / 2;
    } else {
      stack.push_back({i, true});
      for (auto c = children[i].rbegin(); c != children[i].rend(); ++c)
        stack.push_back({*c, false});
    }
  }
  std::size_t levels = 0;
  for (auto l : level) levels = std::max(levels, l + 1);
  const double width = std::max(1.0, next_column) * kSlotW + 2 * kMargin;
  const double height = static_cast<double>(std::max<std::size_t>(levels, 1)) * kRowH + 2 * kMargin;
  const auto x_of = [&](std::size_t i) {
    return kMargin + column[i] * kSlotW + (kSlotW - kBoxW) / 2;
  };
  const auto y_of = [&](std::size_t i) { return kMargin + static_cast<double>(level[i]) * kRowH; };

  std::string svg = fmt::format(
      R"(<svg width="{:.0f}" height="{:.0f}" viewBox="0 0 {:.0f} {:.0f}" font-family="sans-serif">)"
      "\n",
      width, height, width, height);
  svg += fmt::format(R"(<rect x="0" y="0" width="{:.0f}" height="{:.0f}" fill="#fafafa"/>)"
                     "\n",
                     width, height);
  for (std::size_t i = 0; i < count; ++i)
    for (auto c : children[i])
      svg += fmt::format(
          R"(<line x1="{:.2f}" y1="{:.2f}" x2="{:.2f}" y2="{:.2f}" stroke="{}" stroke-width="1.2"/>)"
          "\n",
          x_of(i) + kBoxW / 2, y_of(i) + kBoxH, x_of(c) + kBoxW / 2, y_of(c),
          verdict_color(kept[c]->verdict));
  for (std::size_t i = 0; i < count; ++i) {
    const auto& n = *kept[i];
    const std::string color = verdict_color(n.verdict);
    const bool chosen = n.verdict == planning::Verdict::chosen;
    std::string tooltip = fmt::format("node {} (depth {}): {} — {}", n.id, n.depth, node_label(n),
                                      planning::to_string(n.verdict));
    const std::string reason = rejection_text(n);
    if (!reason.empty()) tooltip += ": " + reason;
    const double x = x_of(i), y = y_of(i);
    svg += fmt::format(
        R"(<g><title>{}</title><rect x="{:.2f}" y="{:.2f}" width="{:.0f}" height="{:.0f}" rx="4" fill="#fff" stroke="{}" stroke-width="{}"{}/>)",
        escape(tooltip), x, y, kBoxW, kBoxH, color, chosen ? "2.5" : "1.2",
        n.verdict == planning::Verdict::not_applicable ? R"( stroke-dasharray="4 3")" : "");
    const std::string line1 = fmt::format("#{} {}", n.id, n.schema.empty() ? "root" : n.schema);
    const std::string line3 =
        n.rejection ? n.rejection->check : std::string(planning::to_string(n.verdict));
    svg += fmt::format(
        R"(<text x="{:.2f}" y="{:.2f}" font-size="11" font-weight="bold" fill="{}">{}</text>)",
        x + 5, y + 13, color, escape(clip(line1)));
    svg += fmt::format(R"(<text x="{:.2f}" y="{:.2f}" font-size="10" fill="#222">{}</text>)", x + 5,
                       y + 26, escape(clip(main_arg(n))));
    svg += fmt::format(R"(<text x="{:.2f}" y="{:.2f}" font-size="10" fill="{}">{}</text></g>)"
                       "\n",
                       x + 5, y + 39, color, escape(clip(line3)));
  }
  svg += "</svg>\n";
  out.svg = std::move(svg);
  return out;
}

}  // namespace haven::report
