#pragma once
// Inline SVG for reports. Coordinates in: local ENU metres (map) or (t_s, value) (chart); out:
// SVG user units with the y axis flipped so north / larger values are up. Every number is
// printed with two decimals so the same figure gives the same bytes.
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace haven::report {

struct Point2 {
  double x = 0;
  double y = 0;
};

struct Style {
  std::string stroke = "#333";
  std::string fill = "none";
  double stroke_width = 1.5;
  double opacity = 1.0;
  std::string dash;   // e.g. "6 4"; empty = solid
  std::string title;  // tooltip (<title>), e.g. the reason a route was rejected
};

// The axis-aligned box the figure must show, grown as elements are added.
struct Bounds {
  double min_x = 0, min_y = 0, max_x = 0, max_y = 0;
  bool empty = true;
  void include(Point2 p);
  void pad(double fraction);
};

class SvgFigure {
 public:
  // width × height pixels; `equal_aspect` keeps metres square (maps), charts stretch.
  SvgFigure(double width_px, double height_px, bool equal_aspect);

  void polygon(const std::vector<Point2>& ring, const Style& style);
  void polyline(const std::vector<Point2>& points, const Style& style);
  void circle(Point2 centre, double radius_px, const Style& style);
  // A text whose baseline starts at `at`, moved by `offset_px` on the page (e.g. beside a
  // marker; positive y is down).
  void label(Point2 at, std::string_view text, double size_px = 11, std::string_view color = "#222",
             Point2 offset_px = {});
  // A vertical line across the whole plot at x (a chart's event time), with a label on top;
  // `label_row` moves the label down by that many lines so that close marks stay readable.
  void vertical_marker(double x, std::string_view text, std::string_view color, int label_row = 0);

  // Axes with ticks and labels (charts), a scale bar (maps).
  void axes(std::string_view x_label, std::string_view y_label);
  void scale_bar_m();

  // Fixes the data bounds instead of fitting them to the elements.
  void set_bounds(Bounds bounds) {
    bounds_ = bounds;
    fixed_bounds_ = true;
  }

  // For inline use in HTML (no namespace attribute, so the page names no URL at all);
  // `render_standalone` adds the SVG namespace for a file of its own.
  std::string render() const;
  std::string render_standalone() const;

 private:
  struct Element {
    enum class Kind { polygon, polyline, circle, label, vline } kind;
    std::vector<Point2> points;
    Style style;
    double size = 0;
    std::string text;
    Point2 offset_px{};
  };
  std::pair<double, double> to_px(Point2 p, const Bounds& b) const;
  Bounds effective_bounds() const;
  std::string render_with(std::string_view namespace_attribute) const;

  double width_px_, height_px_;
  bool equal_aspect_;
  bool fixed_bounds_ = false;
  bool draw_axes_ = false, draw_scale_ = false;
  std::string x_label_, y_label_;
  Bounds bounds_;
  std::vector<Element> elements_;
};

// XML/HTML escaping of text and attribute values.
std::string escape(std::string_view text);

}  // namespace haven::report
