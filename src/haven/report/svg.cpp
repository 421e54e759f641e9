#include "haven/report/svg.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace haven::report {

namespace {
constexpr double kMarginPx = 40;

std::string style_attributes(const Style& s) {
  std::string out = fmt::format(R"(stroke="{}" fill="{}" stroke-width="{:.2f}")", escape(s.stroke),
                                escape(s.fill), s.stroke_width);
  if (s.opacity < 1.0) out += fmt::format(R"( opacity="{:.2f}")", s.opacity);
  if (!s.dash.empty()) out += fmt::format(R"( stroke-dasharray="{}")", escape(s.dash));
  return out;
}

std::string title_element(const Style& s) {
  return s.title.empty() ? std::string() : fmt::format("<title>{}</title>", escape(s.title));
}

// 1, 2 or 5 × 10^k: the tick step that gives about `count` ticks over `span`.
double nice_step(double span, int count) {
  if (!(span > 0)) return 1;
  const double raw = span / count;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * magnitude) return m * magnitude;
  return 10 * magnitude;
}
}  // namespace

void Bounds::include(Point2 p) {
  if (!std::isfinite(p.x) || !std::isfinite(p.y)) return;
  if (empty) {
    min_x = max_x = p.x;
    min_y = max_y = p.y;
    empty = false;
    return;
  }
  min_x = std::min(min_x, p.x);
  max_x = std::max(max_x, p.x);
  min_y = std::min(min_y, p.y);
  max_y = std::max(max_y, p.y);
}

void Bounds::pad(double fraction) {
  const double dx = std::max(max_x - min_x, 1.0) * fraction;
  const double dy = std::max(max_y - min_y, 1.0) * fraction;
  min_x -= dx;
  max_x += dx;
  min_y -= dy;
  max_y += dy;
}

SvgFigure::SvgFigure(double width_px, double height_px, bool equal_aspect)
    : width_px_(width_px), height_px_(height_px), equal_aspect_(equal_aspect) {}

void SvgFigure::polygon(const std::vector<Point2>& ring, const Style& style) {
  elements_.push_back({Element::Kind::polygon, ring, style, 0, {}});
}
void SvgFigure::polyline(const std::vector<Point2>& points, const Style& style) {
  elements_.push_back({Element::Kind::polyline, points, style, 0, {}});
}
void SvgFigure::circle(Point2 centre, double radius_px, const Style& style) {
  elements_.push_back({Element::Kind::circle, {centre}, style, radius_px, {}});
}
void SvgFigure::label(Point2 at, std::string_view text, double size_px, std::string_view color,
                      Point2 offset_px) {
  Style s;
  s.fill = std::string(color);
  elements_.push_back({Element::Kind::label, {at}, s, size_px, std::string(text), offset_px});
}
void SvgFigure::vertical_marker(double x, std::string_view text, std::string_view color,
                                int label_row) {
  Style s;
  s.stroke = std::string(color);
  s.dash = "5 3";
  elements_.push_back(
      {Element::Kind::vline, {{x, 0}}, s, static_cast<double>(label_row), std::string(text)});
}
void SvgFigure::axes(std::string_view x_label, std::string_view y_label) {
  draw_axes_ = true;
  x_label_ = x_label;
  y_label_ = y_label;
}
void SvgFigure::scale_bar_m() { draw_scale_ = true; }

Bounds SvgFigure::effective_bounds() const {
  if (fixed_bounds_) return bounds_;
  Bounds b;
  for (const auto& e : elements_)
    if (e.kind != Element::Kind::vline)
      for (const auto& p : e.points) b.include(p);
  if (b.empty) b.include({0, 0});
  b.pad(0.04);
  return b;
}

std::pair<double, double> SvgFigure::to_px(Point2 p, const Bounds& b) const {
  const double w = width_px_ - 2 * kMarginPx, h = height_px_ - 2 * kMarginPx;
  double sx = w / std::max(b.max_x - b.min_x, 1e-9), sy = h / std::max(b.max_y - b.min_y, 1e-9);
  double ox = kMarginPx, oy = kMarginPx;
  if (equal_aspect_) {
    const double s = std::min(sx, sy);
    ox += (w - s * (b.max_x - b.min_x)) / 2;
    oy += (h - s * (b.max_y - b.min_y)) / 2;
    sx = sy = s;
  }
  return {ox + (p.x - b.min_x) * sx, height_px_ - oy - (p.y - b.min_y) * sy};
}

std::string SvgFigure::render() const { return render_with(""); }

std::string SvgFigure::render_standalone() const {
  return render_with(R"( xmlns="http://www.w3.org/2000/svg")");
}

std::string SvgFigure::render_with(std::string_view namespace_attribute) const {
  const Bounds b = effective_bounds();
  std::string out = fmt::format(
      R"(<svg{} width="{:.0f}" height="{:.0f}" viewBox="0 0 {:.0f} {:.0f}" font-family="sans-serif">)"
      "\n",
      namespace_attribute, width_px_, height_px_, width_px_, height_px_);
  out += fmt::format(R"(<rect x="0" y="0" width="{:.0f}" height="{:.0f}" fill="#fafafa"/>)"
                     "\n",
                     width_px_, height_px_);
  const auto points_attr = [&](const std::vector<Point2>& pts) {
    std::string s;
    for (const auto& p : pts) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
      const auto [x, y] = to_px(p, b);
      s += fmt::format("{:.2f},{:.2f} ", x, y);
    }
    if (!s.empty()) s.pop_back();
    return s;
  };
  if (draw_axes_) {
    const auto [x0, y0] = to_px({b.min_x, b.min_y}, b);
    const auto [x1, y1] = to_px({b.max_x, b.max_y}, b);
    out += fmt::format(
        R"(<g stroke="#999" stroke-width="1" fill="none"><line x1="{:.2f}" y1="{:.2f}" x2="{:.2f}" y2="{:.2f}"/><line x1="{:.2f}" y1="{:.2f}" x2="{:.2f}" y2="{:.2f}"/></g>)"
        "\n",
        x0, y0, x1, y0, x0, y0, x0, y1);
    const double xs = nice_step(b.max_x - b.min_x, 8), ys = nice_step(b.max_y - b.min_y, 5);
    for (double x = std::ceil(b.min_x / xs) * xs; x <= b.max_x + 1e-9; x += xs) {
      const auto [px, py] = to_px({x, b.min_y}, b);
      out += fmt::format(
          R"(<text x="{:.2f}" y="{:.2f}" font-size="10" text-anchor="middle" fill="#555">{:g}</text>)"
          "\n",
          px, py + 14, x);
    }
    for (double y = std::ceil(b.min_y / ys) * ys; y <= b.max_y + 1e-9; y += ys) {
      const auto [px, py] = to_px({b.min_x, y}, b);
      out += fmt::format(
          R"(<text x="{:.2f}" y="{:.2f}" font-size="10" text-anchor="end" fill="#555">{:g}</text>)"
          "\n",
          px - 4, py + 3, y);
    }
    out +=
        fmt::format(R"(<text x="{:.2f}" y="{:.2f}" font-size="11" text-anchor="middle">{}</text>)"
                    "\n",
                    (x0 + x1) / 2, height_px_ - 6, escape(x_label_));
    out += fmt::format(
        R"~(<text x="12" y="{:.2f}" font-size="11" transform="rotate(-90 12 {:.2f})" text-anchor="middle">{}</text>)~"
        "\n",
        (y0 + y1) / 2, (y0 + y1) / 2, escape(y_label_));
  }
  for (const auto& e : elements_) {
    switch (e.kind) {
      case Element::Kind::polygon:
        out +=
            fmt::format(R"(<polygon points="{}" {}>{}</polygon>)"
                        "\n",
                        points_attr(e.points), style_attributes(e.style), title_element(e.style));
        break;
      case Element::Kind::polyline:
        out +=
            fmt::format(R"(<polyline points="{}" {}>{}</polyline>)"
                        "\n",
                        points_attr(e.points), style_attributes(e.style), title_element(e.style));
        break;
      case Element::Kind::circle: {
        const auto [x, y] = to_px(e.points.front(), b);
        out += fmt::format(R"(<circle cx="{:.2f}" cy="{:.2f}" r="{:.2f}" {}>{}</circle>)"
                           "\n",
                           x, y, e.size, style_attributes(e.style), title_element(e.style));
        break;
      }
      case Element::Kind::label: {
        const auto [x, y] = to_px(e.points.front(), b);
        out += fmt::format(R"(<text x="{:.2f}" y="{:.2f}" font-size="{:.0f}" fill="{}">{}</text>)"
                           "\n",
                           x + e.offset_px.x, y + e.offset_px.y, e.size, escape(e.style.fill),
                           escape(e.text));
        break;
      }
      case Element::Kind::vline: {
        const auto [x, y_bottom] = to_px({e.points.front().x, b.min_y}, b);
        const auto [x_top, y_top] = to_px({e.points.front().x, b.max_y}, b);
        (void)x_top;
        out += fmt::format(R"(<line x1="{:.2f}" y1="{:.2f}" x2="{:.2f}" y2="{:.2f}" {}/>)"
                           "\n",
                           x, y_bottom, x, y_top, style_attributes(e.style));
        out += fmt::format(R"(<text x="{:.2f}" y="{:.2f}" font-size="10" fill="{}">{}</text>)"
                           "\n",
                           x + 3, y_top + 10 + 11 * e.size, escape(e.style.stroke), escape(e.text));
        break;
      }
    }
  }
  if (draw_scale_) {
    // A bar of a round number of metres, about a fifth of the plot width.
    const double span = b.max_x - b.min_x;
    const double metres = nice_step(span, 5);
    const auto [x0, y0] = to_px({b.min_x, b.min_y}, b);
    const auto [x1, y1] = to_px({b.min_x + metres, b.min_y}, b);
    (void)y1;
    out += fmt::format(
        R"(<g stroke="#222" stroke-width="2"><line x1="{:.2f}" y1="{:.2f}" x2="{:.2f}" y2="{:.2f}"/></g><text x="{:.2f}" y="{:.2f}" font-size="10">{:g} m</text>)"
        "\n",
        x0 + 10, y0 - 10, x1 + 10, y0 - 10, x0 + 10, y0 - 14, metres);
  }
  out += "</svg>\n";
  return out;
}

std::string escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace haven::report
