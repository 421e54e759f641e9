#include "haven/routing/detail/geometry.hpp"

#include <utility>

namespace haven::routing::detail {

Point closest_on_segment(const Point& p, const Point& a, const Point& b) {
  const double dx = b.x() - a.x(), dy = b.y() - a.y();
  const double len2 = dx * dx + dy * dy;
  if (len2 <= 0.0) return a;
  const double t = std::clamp(((p.x() - a.x()) * dx + (p.y() - a.y()) * dy) / len2, 0.0, 1.0);
  return Point(a.x() + t * dx, a.y() + t * dy);
}

double distance_to_segment(const Point& p, const Point& a, const Point& b) {
  return distance(p, closest_on_segment(p, a, b));
}

namespace {

// Squared distance from p to segment ab: the tolerance tests compare it with kEpsM squared, so
// the hot loops need no square root (hypot was a fifth of a planning decision).
double squared_distance_to_segment(const Point& p, const Point& a, const Point& b) {
  const Point c = closest_on_segment(p, a, b);
  const double dx = p.x() - c.x(), dy = p.y() - c.y();
  return dx * dx + dy * dy;
}

constexpr double kEpsM2 = kEpsM * kEpsM;

}  // namespace

namespace {

template <typename Ring, typename F>
void for_each_edge(const Polygon& polygon, F&& f) {
  auto ring_edges = [&](const auto& ring) {
    for (std::size_t i = 0; i + 1 < ring.size(); ++i) f(ring[i], ring[i + 1]);
  };
  ring_edges(polygon.outer());
  for (const auto& ring : polygon.inners()) ring_edges(ring);
}

template <typename RingT>
bool ring_contains(const Point& p, const RingT& ring) {
  bool in = false;
  for (std::size_t i = 0, n = ring.size(); i + 1 < n; ++i) {
    const Point& a = ring[i];
    const Point& b = ring[i + 1];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x) in = !in;
    }
  }
  return in;
}

}  // namespace

void crossing_params(const Point& a, const Point& b, const Polygon& polygon, Params& params) {
  const double rx = b.x() - a.x(), ry = b.y() - a.y();
  const double len2 = rx * rx + ry * ry;
  if (len2 <= 0.0) return;
  for_each_edge<void>(polygon, [&](const Point& c, const Point& d) {
    const double sx = d.x() - c.x(), sy = d.y() - c.y();
    const double denom = cross(rx, ry, sx, sy);
    const double qx = c.x() - a.x(), qy = c.y() - a.y();
    if (denom != 0.0) {
      const double t = cross(qx, qy, sx, sy) / denom;
      const double u = cross(qx, qy, rx, ry) / denom;
      if (t > 0.0 && t < 1.0 && u >= 0.0 && u <= 1.0) params.push(t);
    }
    // A vertex on (or within kEpsM of) the segment: a touch, or an end of a collinear overlap.
    if (squared_distance_to_segment(c, a, b) <= kEpsM2) {
      const double t = (qx * rx + qy * ry) / len2;
      if (t > 0.0 && t < 1.0) params.push(t);
    }
  });
}

bool inside_raw(const Point& p, const Polygon& polygon) {
  if (!ring_contains(p, polygon.outer())) return false;
  for (const auto& ring : polygon.inners())
    if (ring_contains(p, ring)) return false;
  return true;
}

double distance_to_boundary(const Point& p, const Polygon& polygon) {
  double best = std::numeric_limits<double>::infinity();
  for_each_edge<void>(polygon, [&](const Point& c, const Point& d) {
    best = std::min(best, distance_to_segment(p, c, d));
  });
  return best;
}

namespace {

// Within kEpsM of some edge; stops at the first such edge.
bool near_boundary(const Point& p, const Polygon& polygon) {
  auto ring_near = [&](const auto& ring) {
    for (std::size_t i = 0; i + 1 < ring.size(); ++i)
      if (squared_distance_to_segment(p, ring[i], ring[i + 1]) <= kEpsM2) return true;
    return false;
  };
  if (ring_near(polygon.outer())) return true;
  for (const auto& ring : polygon.inners())
    if (ring_near(ring)) return true;
  return false;
}

}  // namespace

bool strictly_inside(const Point& p, const Polygon& polygon) {
  return inside_raw(p, polygon) && !near_boundary(p, polygon);
}

bool inside_or_on(const Point& p, const Polygon& polygon) {
  return inside_raw(p, polygon) || near_boundary(p, polygon);
}

bool segment_enters_interior(const Point& a, const Point& b, const Polygon& polygon) {
  if (polygon.outer().size() < 4) return false;
  // Bounding box of the outer ring (holes lie inside it).
  double x0 = polygon.outer().front().x(), x1 = x0;
  double y0 = polygon.outer().front().y(), y1 = y0;
  for (const Point& p : polygon.outer()) {
    x0 = std::min(x0, p.x());
    x1 = std::max(x1, p.x());
    y0 = std::min(y0, p.y());
    y1 = std::max(y1, p.y());
  }
  if (std::max(a.x(), b.x()) < x0 || std::min(a.x(), b.x()) > x1 || std::max(a.y(), b.y()) < y0 ||
      std::min(a.y(), b.y()) > y1)
    return false;
  Params params;
  params.push(0.0);
  params.push(1.0);
  crossing_params(a, b, polygon, params);
  params.sort();
  for (std::size_t k = 0; k + 1 < params.size(); ++k) {
    const double t0 = params[k], t1 = params[k + 1];
    if (t1 - t0 <= 0.0) continue;
    const double tm = 0.5 * (t0 + t1);
    const Point m(a.x() + tm * (b.x() - a.x()), a.y() + tm * (b.y() - a.y()));
    if (strictly_inside(m, polygon)) return true;
  }
  return false;
}

std::optional<Point> interior_point(const Polygon& polygon) {
  std::vector<double> ys;
  auto collect = [&](const auto& ring) {
    for (const Point& p : ring) ys.push_back(p.y());
  };
  collect(polygon.outer());
  for (const auto& ring : polygon.inners()) collect(ring);
  std::sort(ys.begin(), ys.end());
  ys.erase(std::unique(ys.begin(), ys.end()), ys.end());
  if (ys.size() < 2) return std::nullopt;
  // Scan lines halfway between consecutive vertex heights cross edges transversally, never at a
  // vertex; along each, the crossings pair up into inside spans (even-odd, so holes are out).
  // The widest gaps first; a few dozen lines are plenty for the router's polygons.
  std::vector<std::pair<double, double>> lines;  // (gap height, y)
  for (std::size_t i = 0; i + 1 < ys.size(); ++i)
    lines.emplace_back(ys[i + 1] - ys[i], 0.5 * (ys[i] + ys[i + 1]));
  std::stable_sort(lines.begin(), lines.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  if (lines.size() > 32) lines.resize(32);
  std::optional<Point> best;
  double best_clearance = kEpsM;
  std::vector<double> xs;
  for (const auto& [gap, y] : lines) {
    xs.clear();
    for_each_edge<void>(polygon, [&](const Point& a, const Point& b) {
      if ((a.y() > y) != (b.y() > y))
        xs.push_back(a.x() + (y - a.y()) * (b.x() - a.x()) / (b.y() - a.y()));
    });
    std::sort(xs.begin(), xs.end());
    for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
      const Point m(0.5 * (xs[k] + xs[k + 1]), y);
      if (!inside_raw(m, polygon)) continue;
      if (const double c = distance_to_boundary(m, polygon); c > best_clearance) {
        best_clearance = c;
        best = m;
      }
    }
  }
  return best;
}

}  // namespace haven::routing::detail
