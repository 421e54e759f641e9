#include "haven/world/detail/geometry.hpp"

#include <algorithm>
#include <cmath>

namespace haven::world::detail {

namespace {

// Crossing-number test on the closed outer ring (strictly inside; the boundary is decided by
// the caller where it matters).
bool inside_ring(const Polygon2::ring_type& ring, double x, double y) {
  bool in = false;
  const std::size_t n = ring.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const double xi = ring[i].x(), yi = ring[i].y();
    const double xj = ring[j].x(), yj = ring[j].y();
    if ((yi > y) != (yj > y)) {
      const double xc = xi + (y - yi) * (xj - xi) / (yj - yi);
      if (x < xc) in = !in;
    }
  }
  return in;
}

bool on_ring(const Polygon2::ring_type& ring, double x, double y) {
  for (std::size_t i = 0; i + 1 < ring.size(); ++i) {
    const double ax = ring[i].x(), ay = ring[i].y();
    const double bx = ring[i + 1].x(), by = ring[i + 1].y();
    const double dx = bx - ax, dy = by - ay;
    const double len2 = dx * dx + dy * dy;
    double t = len2 > 0 ? ((x - ax) * dx + (y - ay) * dy) / len2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    const double ex = ax + t * dx - x, ey = ay + t * dy - y;
    if (ex * ex + ey * ey <= 1e-18) return true;
  }
  return false;
}

}  // namespace

bool covers(const Footprint& f, const Point2& p) {
  if (f.shape == Shape::circle) {
    const double dx = p.x() - f.enu_center.x(), dy = p.y() - f.enu_center.y();
    return dx * dx + dy * dy <= f.radius_m * f.radius_m;
  }
  const auto& ring = f.enu_polygon.outer();
  if (ring.size() < 4) return false;
  return inside_ring(ring, p.x(), p.y()) || on_ring(ring, p.x(), p.y());
}

void inside_pieces(const Footprint& f, const Point2& a, const Point2& b, Pieces& pieces) {
  const double dx = b.x() - a.x(), dy = b.y() - a.y();
  if (f.shape == Shape::circle) {
    // |a + s d − c|² = r²
    const double fx = a.x() - f.enu_center.x(), fy = a.y() - f.enu_center.y();
    const double qa = dx * dx + dy * dy;
    const double qb = 2 * (fx * dx + fy * dy);
    const double qc = fx * fx + fy * fy - f.radius_m * f.radius_m;
    if (qa == 0.0) {
      if (qc <= 0) pieces.push_back({0.0, 1.0});
      return;
    }
    const double disc = qb * qb - 4 * qa * qc;
    if (disc <= 0) return;
    const double root = std::sqrt(disc);
    const double s0 = std::max(0.0, (-qb - root) / (2 * qa));
    const double s1 = std::min(1.0, (-qb + root) / (2 * qa));
    if (s1 > s0) pieces.push_back({s0, s1});
    return;
  }
  const auto& ring = f.enu_polygon.outer();
  if (ring.size() < 4) return;
  if (dx == 0.0 && dy == 0.0) {
    if (covers(f, a)) pieces.push_back({0.0, 1.0});
    return;
  }
  // Parameters where the segment meets an edge, then test the midpoint of each sub-piece.
  double cuts[64];
  std::vector<double> many;
  std::size_t count = 0;
  auto add = [&](double s) {
    if (count < 64)
      cuts[count++] = s;
    else {
      if (many.empty()) many.assign(cuts, cuts + 64);
      many.push_back(s);
      ++count;
    }
  };
  add(0.0);
  add(1.0);
  for (std::size_t i = 0; i + 1 < ring.size(); ++i) {
    const double ex = ring[i + 1].x() - ring[i].x(), ey = ring[i + 1].y() - ring[i].y();
    const double denom = dx * ey - dy * ex;
    if (denom == 0.0) continue;  // parallel: the midpoint tests decide
    const double wx = ring[i].x() - a.x(), wy = ring[i].y() - a.y();
    const double s = (wx * ey - wy * ex) / denom;
    const double u = (wx * dy - wy * dx) / denom;
    if (s > 0.0 && s < 1.0 && u >= 0.0 && u <= 1.0) add(s);
  }
  double* begin = many.empty() ? cuts : many.data();
  double* end = begin + count;
  std::sort(begin, end);
  for (double* it = begin; it + 1 < end; ++it) {
    const double s0 = it[0], s1 = it[1];
    if (s1 <= s0) continue;
    const double m = 0.5 * (s0 + s1);
    if (!inside_ring(ring, a.x() + m * dx, a.y() + m * dy)) continue;
    if (!pieces.empty() && pieces.back().to >= s0)
      pieces.back().to = s1;
    else
      pieces.push_back({s0, s1});
  }
}

}  // namespace haven::world::detail
