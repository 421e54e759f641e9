#pragma once
// Exact-as-doubles-allow plane predicates for the router. Boost's `relate` gave false positives
// on nearly collinear vertices (TOOLCHAIN.md), so "does segment ab enter the interior" is answered
// by splitting ab at every crossing with the polygon's boundary and testing each piece of
// positive length at its midpoint for being strictly inside (farther than kEpsM from the edge).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <optional>
#include <vector>

#include "haven/routing/router.hpp"

namespace haven::routing::detail {

// A point closer than this to a boundary is on it (a micrometre: far below any margin, far above
// the rounding of coordinates of a few hundred kilometres).
inline constexpr double kEpsM = 1e-6;

inline double cross(double ax, double ay, double bx, double by) { return ax * by - ay * bx; }
inline double distance(const Point& a, const Point& b) {
  return std::hypot(b.x() - a.x(), b.y() - a.y());
}

Point closest_on_segment(const Point& p, const Point& a, const Point& b);
double distance_to_segment(const Point& p, const Point& a, const Point& b);

// Parameters t in [0, 1] along a segment; small inline buffer, no allocation in the common case.
class Params {
 public:
  void push(double t) {
    if (size_ < inline_.size())
      inline_[size_] = t;
    else {
      if (heap_.empty()) heap_.assign(inline_.begin(), inline_.end());
      heap_.push_back(t);
    }
    ++size_;
  }
  std::size_t size() const { return size_; }
  double operator[](std::size_t i) const { return heap_.empty() ? inline_[i] : heap_[i]; }
  void sort() {
    if (heap_.empty())
      std::sort(inline_.begin(), inline_.begin() + static_cast<std::ptrdiff_t>(size_));
    else
      std::sort(heap_.begin(), heap_.end());
  }

 private:
  std::array<double, 32> inline_{};
  std::vector<double> heap_;
  std::size_t size_ = 0;
};

// Appends the parameters where segment ab meets the polygon's boundary (crossings, touching
// vertices, ends of collinear overlaps).
void crossing_params(const Point& a, const Point& b, const Polygon& polygon, Params& params);

// Point-in-polygon by crossing number, holes excluded; boundary points give either answer.
bool inside_raw(const Point& p, const Polygon& polygon);
double distance_to_boundary(const Point& p, const Polygon& polygon);
// Inside and more than kEpsM from the boundary.
bool strictly_inside(const Point& p, const Polygon& polygon);
// Inside or within kEpsM of the boundary.
bool inside_or_on(const Point& p, const Polygon& polygon);
bool segment_enters_interior(const Point& a, const Point& b, const Polygon& polygon);

// A point strictly inside the polygon (holes excluded), as far from the boundary as a few
// horizontal scan lines find; nullopt when the polygon has no interior. Boost's
// `point_on_surface` returned a point ON the boundary for a box whose edges are a few
// micro-radians off the axes (every world polygon after the ENU projection), which silently
// turned off the homotopy test of alternatives (issue 6, RouteCli "other side" bug).
std::optional<Point> interior_point(const Polygon& polygon);
// The same for the region inside one ring (e.g. a hole of an inclusion area).
template <typename Ring>
std::optional<Point> interior_point_of_ring(const Ring& ring) {
  Polygon polygon;
  polygon.outer().assign(ring.begin(), ring.end());
  return interior_point(polygon);
}

}  // namespace haven::routing::detail
