#pragma once
// Exact segment-against-outline geometry for the world's queries (only the world uses it).
// Hand-written rather than boost::geometry::intersection: it is on the planner's hot path and
// Boost 1.74's relate gave false positives near collinear vertices (TOOLCHAIN.md).
#include <boost/container/small_vector.hpp>

#include "haven/world/world.hpp"

namespace haven::world::detail {

struct Interval {
  double from = 0.0;
  double to = 0.0;
};

// Whether the point is inside the outline or on its boundary.
bool covers(const Footprint& footprint, const Point2& p);

// The pieces of one segment inside one outline: a few, almost always, so they live on the stack
// (the planner asks for them on every leg, for every volume and fence near it).
using Pieces = boost::container::small_vector<Interval, 16>;

// The parts of the segment a → b inside the outline, as sorted, disjoint fractions of [0, 1].
void inside_pieces(const Footprint& footprint, const Point2& a, const Point2& b, Pieces& pieces);

}  // namespace haven::world::detail
