// GCC 12 at -O2/-O3 reports -Wmaybe-uninitialized inside Boost.Geometry 1.74's buffer (round
// join, rescale policy): false positives in third-party headers, which -Werror would turn into a
// broken release build.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "haven/routing/router.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <map>
#include <mutex>
#include <numbers>
#include <span>
#include <unordered_map>
#include <utility>

#include <boost/geometry/geometries/multi_polygon.hpp>
#include <boost/geometry/geometries/segment.hpp>
#include <boost/geometry/index/rtree.hpp>
#include <fmt/format.h>

#include "haven/routing/detail/geometry.hpp"

namespace haven::routing {

namespace bgi = boost::geometry::index;
using detail::cross;
using detail::distance;
using detail::kEpsM;

std::string_view to_string(RouteStatus status) {
  switch (status) {
    case RouteStatus::found: return "found";
    case RouteStatus::start_blocked: return "start_blocked";
    case RouteStatus::goal_blocked: return "goal_blocked";
    case RouteStatus::no_path: return "no_path";
    case RouteStatus::invalid_input: return "invalid_input";
  }
  return "unknown";
}

bool segment_enters_interior(const Point& a, const Point& b, const Polygon& polygon) {
  return detail::segment_enters_interior(a, b, polygon);
}
bool strictly_inside(const Point& p, const Polygon& polygon) {
  return detail::strictly_inside(p, polygon);
}

namespace {

using MultiPolygon = bg::model::multi_polygon<Polygon>;
using Segment2 = bg::model::segment<Point>;
using IndexValue = std::pair<Box, std::uint32_t>;
using Rtree = bgi::rtree<IndexValue, bgi::quadratic<16>>;
constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr double kInf = std::numeric_limits<double>::infinity();

bool finite(const Point& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); }

bool finite(const Polygon& polygon) {
  for (const Point& p : polygon.outer())
    if (!finite(p)) return false;
  for (const auto& ring : polygon.inners())
    for (const Point& p : ring)
      if (!finite(p)) return false;
  return true;
}

Polygon rectangle_around_segment(Point a, Point b, double margin_m) {
  // The Minkowski sum of a segment and a disk is inside this rectangle: flat ends one margin
  // beyond each endpoint, half-width one margin.
  double dx = b.x() - a.x();
  double dy = b.y() - a.y();
  double len = std::hypot(dx, dy);
  if (len <= 0.0) {
    dx = 1.0;
    dy = 0.0;
    len = 1.0;
  }
  const double ux = dx / len * margin_m, uy = dy / len * margin_m;
  const double nx = -uy, ny = ux;
  Polygon out;
  auto& r = out.outer();
  r.push_back(Point(a.x() - ux + nx, a.y() - uy + ny));
  r.push_back(Point(b.x() + ux + nx, b.y() + uy + ny));
  r.push_back(Point(b.x() + ux - nx, b.y() + uy - ny));
  r.push_back(Point(a.x() - ux - nx, a.y() - uy - ny));
  r.push_back(r.front());
  bg::correct(out);
  return out;
}

// The two points of a degenerate (area-free) point set that are farthest apart.
std::pair<Point, Point> extent(const Polygon& polygon) {
  const auto& ring = polygon.outer();
  std::pair<Point, Point> best{ring.front(), ring.front()};
  double best_d = -1.0;
  for (const Point& p : ring)
    for (const Point& q : ring)
      if (const double d = distance(p, q); d > best_d) {
        best_d = d;
        best = {p, q};
      }
  return best;
}

// Grows one keep-out by the margin (see the header's contract).
// Round joins put their points on the circle of the buffer distance and the chords between them
// cut inside it by a factor cos(pi / n); buffering by margin / cos(pi / n) keeps every chord at
// least one margin away. (Boost's clipped miter joins were found closer than the margin at sharp
// corners by the property test, so they are not used.)
double buffer_distance(double margin_m, int points_per_circle) {
  return margin_m / std::cos(std::numbers::pi / points_per_circle);
}

Polygon grow(const Polygon& input, double margin_m, int points_per_circle) {
  Polygon polygon = input;
  bg::correct(polygon);
  if (polygon.outer().size() < 2) {
    if (polygon.outer().empty() || margin_m <= 0.0) return {};
    return rectangle_around_segment(polygon.outer().front(), polygon.outer().front(), margin_m);
  }
  if (!bg::is_valid(polygon)) {
    // Self-intersecting, spiky or otherwise broken: its convex hull covers it (conservative).
    Polygon hull;
    bg::convex_hull(polygon.outer(), hull);
    bg::correct(hull);
    polygon = hull;
  }
  const double area = std::abs(bg::area(polygon));
  Box box(Point(0, 0), Point(0, 0));
  bg::envelope(polygon, box);
  const double scale = std::max(box.max_corner().x() - box.min_corner().x(),
                                box.max_corner().y() - box.min_corner().y());
  if (area <= 1e-12 * std::max(scale * scale, 1.0)) {
    if (margin_m <= 0.0) return {};  // no interior: nothing can enter it
    const auto [a, b] = extent(polygon);
    return rectangle_around_segment(a, b, margin_m);
  }
  if (margin_m <= 0.0) return polygon;
  MultiPolygon grown;
  bg::buffer(polygon, grown,
             bg::strategy::buffer::distance_symmetric<double>(
                 buffer_distance(margin_m, points_per_circle)),
             bg::strategy::buffer::side_straight(),
             bg::strategy::buffer::join_round(static_cast<std::size_t>(points_per_circle)),
             bg::strategy::buffer::end_flat(), bg::strategy::buffer::point_square());
  if (grown.size() == 1) return grown.front();
  // Unexpected from Boost for one valid polygon; fall back to the hull of everything, grown as a
  // rectangle-safe box: conservative.
  Polygon hull;
  if (grown.empty()) {
    bg::convex_hull(polygon.outer(), hull);
  } else {
    bg::convex_hull(grown, hull);
  }
  bg::correct(hull);
  return hull;
}

struct Vertex {
  Point p;
  Point prev;
  Point next;
  std::uint32_t shape = 0;
  bool candidate = false;  // convex from the free side: may be a bend of a shortest path
  // Position-independent facts, found once at build: the other keep-outs the vertex lies
  // strictly inside (a range of Impl::vertex_inside) and whether it is outside the inclusion.
  std::uint32_t inside_begin = 0;
  std::uint32_t inside_count = 0;
  bool outside_inclusion = false;
  std::uint32_t candidate_index = std::numeric_limits<std::uint32_t>::max();
};

struct Shape {
  Polygon polygon;
  Box box{Point(0, 0), Point(0, 0)};
  bool inclusion = false;
  std::uint32_t v_begin = 0;
  std::uint32_t v_end = 0;
  Point inner{0, 0};  // a point strictly inside (winding-number homotopy test)
  bool has_inner = false;
  std::vector<Point> hole_inners;  // inclusion parts: a point strictly inside each hole
};

// An A* heap entry; the order is total (f, then node, then parent), so runs are reproducible.
struct Entry {
  double f;
  double g;
  std::uint32_t node;
  std::uint32_t parent;
  bool operator>(const Entry& o) const {
    if (f != o.f) return f > o.f;
    if (node != o.node) return node > o.node;
    return parent > o.parent;
  }
};

}  // namespace

struct Router::Impl {
  Scene scene;
  RouterOptions options;
  std::vector<Polygon> grown;
  std::optional<Polygon> grown_inclusion;
  std::vector<Shape> shapes;  // [0, n): keep-outs; then inclusion parts
  std::size_t keep_out_count = 0;
  std::vector<Vertex> vertices;
  Rtree index;  // keep-out shapes

  void add_vertices(std::uint32_t shape_index);
  // Fills the vertices' position-independent facts and, for a small graph, the bitangent matrix.
  void index_vertices();
  std::vector<std::uint32_t> vertex_inside;  // see Vertex::inside_begin
  // Bitangent matrix of the candidate vertices (row = candidate index, one bit per candidate):
  // whether leaving one towards the other is a tangent at both ends. Built only up to
  // RouterOptions::bitangent_matrix_max_candidates; larger graphs test tangents as they go.
  std::size_t bitangent_words = 0;  // per row; 0 = no matrix
  std::vector<std::uint64_t> bitangent;
  bool bitangent_pair(const Vertex& u, const Vertex& w) const {
    const std::uint32_t j = w.candidate_index;
    return (bitangent[u.candidate_index * bitangent_words + j / 64] >> (j % 64)) & 1u;
  }
  // With the matrix, each candidate's bitangent partners and their distances (a range of
  // `partners` per candidate index): the edges an A* run relaxes from a vertex, without a scan
  // of every node and a distance each time.
  struct Partner {
    std::uint32_t vertex;
    double distance_m;
  };
  std::vector<std::uint32_t> partners_begin;  // per candidate index, one past the last too
  std::vector<Partner> partners;
  std::vector<std::uint32_t> containing(const Point& p) const;
  bool outside_inclusion(const Point& p) const;
  bool inside_inclusion_or_on(const Point& p) const;
  bool segment_leaves_inclusion(const Point& a, const Point& b) const;
  // Keep-outs (shape indices) whose interior segment ab enters.
  void entered(const Point& a, const Point& b, std::vector<std::uint32_t>& out) const;

  struct Search {
    bool found = false;
    std::vector<std::uint32_t> nodes;  // vertex ids, kNone for start/goal
    std::vector<Point> points;
    double length_m = 0.0;
    std::size_t considered = 0;
  };
  // What one query learns about the segments between its points (vertices, start, goal), kept
  // for its many A* runs (growing working sets, alternatives): per segment, the keep-outs whose
  // boxes it meets, each with its verdict once tested, and whether it leaves the inclusion. So a
  // (segment, keep-out) test runs at most once per query, and only when the working set asks.
  struct SegmentMemo {
    struct Hit {
      std::uint32_t shape;
      std::int8_t enters;  // -1 not tested yet
    };
    struct Facts {
      std::uint32_t begin = 0;
      std::uint32_t count = 0;
      std::int8_t leaves_inclusion = -1;  // -1 not tested yet
    };
    std::unordered_map<std::uint64_t, std::uint32_t> index;  // segment key -> facts
    std::vector<Facts> facts;
    std::vector<Hit> hits;
    std::uint32_t goal = 0;  // a query's memo: its goal's key (goal_key_for)
    // A query's memo: the distance of every vertex to its goal (the A* heuristic), kept by the
    // router for a shared goal key (goal_distances_for); null: computed in each run.
    const std::vector<double>* goal_distances = nullptr;
  };
  // Facts about vertex-to-vertex segments hold for every query: kept across queries (the planner
  // keeps a router while the keep-outs stay the same, and asks it again every decision cycle),
  // up to a bound on memory. Guarded, since `route` may run concurrently on one Router.
  static constexpr std::size_t kSharedMemoMaxSegments = std::size_t{1} << 18;  // ~20 MiB
  mutable std::mutex shared_memo_mutex;
  mutable SegmentMemo shared_memo;
  // For a small graph the shared memo finds a vertex-to-vertex segment's facts by the vertex
  // pair in a table (slot + 1; 0 = none yet) rather than by hashing its key: that lookup comes
  // on every A* pop, and a table of a few thousand cells stays in cache where the hash map's
  // buckets do not. Made on first use; guarded by shared_memo_mutex.
  static constexpr std::size_t kDensePairsMaxVertices = 256;  // a table of at most 256 KiB
  mutable std::vector<std::uint32_t> dense_pairs;
  // Memo keys of the query's two free points (vertex ids come first). A goal asked for again and
  // again — the planner's landing sites, fixed in the world — gets a key of its own above these,
  // so that what a vertex-to-goal segment meets is kept across queries like vertex-to-vertex
  // facts; the start, where the aircraft is now, never is.
  std::uint32_t start_key() const { return static_cast<std::uint32_t>(vertices.size()); }
  std::uint32_t query_goal_key() const { return static_cast<std::uint32_t>(vertices.size() + 1); }
  bool shared_key(std::uint32_t k) const { return k < start_key() || k > query_goal_key(); }
  static constexpr std::size_t kSharedGoalsMax = 4096;
  mutable std::map<std::pair<double, double>, std::uint32_t> goal_keys;  // shared_memo_mutex
  std::uint32_t goal_key_for(const Point& goal) const {
    const std::lock_guard lock(shared_memo_mutex);
    const auto [it, fresh] = goal_keys.try_emplace(
        {goal.x(), goal.y()}, static_cast<std::uint32_t>(vertices.size() + 2 + goal_keys.size()));
    if (fresh && goal_keys.size() > kSharedGoalsMax) {
      goal_keys.erase(it);
      return query_goal_key();
    }
    return it->second;
  }

  // Per shared goal key, every vertex's distance to that goal: the same in every query to a
  // landing site, so computed once instead of in each A* run (up to a bound on memory).
  // Guarded by shared_memo_mutex; entries are never erased, so a pointer to one stays valid.
  static constexpr std::size_t kGoalDistancesMax = std::size_t{1} << 20;  // doubles, 8 MiB
  mutable std::unordered_map<std::uint32_t, std::vector<double>> goal_distances;
  const std::vector<double>* goal_distances_for(std::uint32_t goal_key, const Point& goal) const {
    if (!shared_key(goal_key)) return nullptr;  // the start, or a goal not kept
    const std::lock_guard lock(shared_memo_mutex);
    if (auto it = goal_distances.find(goal_key); it != goal_distances.end()) return &it->second;
    // Every entry holds one distance per vertex.
    if ((goal_distances.size() + 1) * vertices.size() > kGoalDistancesMax) return nullptr;
    std::vector<double> d(vertices.size());
    for (std::size_t v = 0; v < vertices.size(); ++v) d[v] = distance(vertices[v].p, goal);
    return &goal_distances.emplace(goal_key, std::move(d)).first->second;
  }

  // Goals a query found no path to, with the vertices that connect to them when every keep-out
  // counts: the usable candidate vertices reached from the goal over the edges A* relaxes (free
  // segments, a tangent at each vertex end, bitangent partners), breadth first. A path that A*
  // finds is free of every keep-out and bends only at usable vertices, so it reaches the goal
  // through that set: a later query to the goal whose start has no free tangent segment to one of
  // them (nor to the goal) has no path, known without a search. Kept for a landing site's shared
  // key in a tabulated graph, and used only when the goal's set is small (a pocket of the
  // keep-outs, as a site behind others' volumes): then the test costs a few segments, never more
  // than the search it replaces. Only a tabulated graph learns: there finding the set relaxes
  // partner lists, while a large graph would test the goal's segment to every vertex (measured:
  // 1,000 polygons, the first no-path query 3.4 -> 7.6 ms), once per goal that fails, and a start
  // walled in fails every goal. Guarded by shared_memo_mutex; entries are never erased.
  static constexpr std::size_t kPocketMaxVertices = 64;
  struct Pocket {
    bool small = false;                   // at most kPocketMaxVertices reach the goal
    std::vector<std::uint32_t> vertices;  // those vertices, when small
  };
  mutable std::unordered_map<std::uint32_t, Pocket> pockets;
  const Pocket* pocket_of(std::uint32_t goal_key) const {
    const std::lock_guard lock(shared_memo_mutex);
    const auto it = pockets.find(goal_key);
    return it == pockets.end() ? nullptr : &it->second;
  }
  void learn_pocket(const Point& goal, SegmentMemo& memo) const;
  // Whether a start can reach the goal of `pocket` (a small one): a free segment to the goal or,
  // tangent at the vertex, to one of the pocket's vertices.
  bool reaches(const Point& start, const Point& goal, const Pocket& pocket,
               SegmentMemo& memo) const;
  bool usable_with_all(const Vertex& v) const {
    return v.candidate && !v.outside_inclusion && v.inside_count == 0;
  }
  std::vector<char> all_shapes() const { return std::vector<char>(shapes.size(), 1); }

  // The buffers of one query's A* runs and working sets, kept from run to run so that the many
  // runs of a query (growing working sets, alternatives) allocate only while they grow.
  // `node_of` holds kNone everywhere between runs (each run resets the entries it set).
  struct Workspace {
    std::vector<std::uint32_t> ids, node_of, parent, chain, set_list, hit;
    std::vector<double> to_goal, best;
    std::vector<char> closed, in_set;
    std::vector<Entry> heap;
  };
  // Workspaces outlive their queries: a query takes one of these (or a new one) and gives it back
  // when it ends, so the planner's queries, a few every decision, stop allocating once warm.
  // Bounded by the most queries ever alive at once. Guarded: `route` may run concurrently.
  mutable std::mutex spare_workspaces_mutex;
  mutable std::vector<std::unique_ptr<Workspace>> spare_workspaces;
  std::unique_ptr<Workspace> take_workspace() const {
    const std::lock_guard lock(spare_workspaces_mutex);
    if (spare_workspaces.empty()) return std::make_unique<Workspace>();
    auto w = std::move(spare_workspaces.back());
    spare_workspaces.pop_back();
    return w;
  }
  void give_back(std::unique_ptr<Workspace> w) const {
    const std::lock_guard lock(spare_workspaces_mutex);
    spare_workspaces.push_back(std::move(w));
  }
  Search shortest(const Point& s, const Point& g, const std::vector<char>& blocked,
                  SegmentMemo& memo, Workspace& work) const;
  // One A* run over the working set held in `work` (in_set, set_list).
  Search astar(const Point& s, const Point& g, const std::vector<char>& blocked, SegmentMemo& memo,
               Workspace& work) const;
  // Segment (a, b), whose ends have memo keys ka and kb, enters no keep-out of the working set
  // and stays inside the inclusion.
  bool visible(const Point& a, const Point& b, std::uint32_t ka, std::uint32_t kb,
               const std::vector<char>& in_set, SegmentMemo& memo) const;
  // The keep-outs segment (a, b) enters, as `entered`, from the memo.
  void entered(const Point& a, const Point& b, std::uint32_t ka, std::uint32_t kb,
               SegmentMemo& memo, std::vector<std::uint32_t>& out) const;
  // Runs f(facts, hits, lo, hi) on the memo entry of segment (a, b), created on first use: ends
  // in one orientation (lower key first, so a fact never depends on which end a query reached
  // first); the shared memo when both ends are vertices, else the query's.
  template <typename F>
  auto with_facts(const Point& a, const Point& b, std::uint32_t ka, std::uint32_t kb,
                  SegmentMemo& local, F&& f) const;
  bool enters(SegmentMemo::Hit& hit, const Point& lo, const Point& hi) const {
    if (hit.enters < 0)
      hit.enters = detail::segment_enters_interior(lo, hi, shapes[hit.shape].polygon) ? 1 : 0;
    return hit.enters == 1;
  }
  int winding(const std::vector<Point>& loop, const Point& p) const;
  bool same_homotopy(const std::vector<Point>& a, const std::vector<Point>& b) const;
};

void Router::Impl::add_vertices(std::uint32_t shape_index) {
  Shape& shape = shapes[shape_index];
  shape.v_begin = static_cast<std::uint32_t>(vertices.size());
  auto add_ring = [&](const auto& ring, bool free_inside) {
    // Closed ring: the last point repeats the first.
    const std::size_t n = ring.size() >= 1 ? ring.size() - 1 : 0;
    if (n < 3) return;
    for (std::size_t i = 0; i < n; ++i) {
      const Point& p = ring[(i + n - 1) % n];
      const Point& v = ring[i];
      const Point& q = ring[(i + 1) % n];
      // Boost rings: outer clockwise (interior on the right), inner counter-clockwise. A right
      // turn on a clockwise outer ring is a convex corner of the region.
      const double turn = cross(v.x() - p.x(), v.y() - p.y(), q.x() - v.x(), q.y() - v.y());
      bool candidate = false;
      if (free_inside)
        candidate = turn > 0.0;  // reflex corner of the region = convex from free side
      else
        candidate = turn < 0.0;
      vertices.push_back({v, p, q, shape_index, candidate});
    }
  };
  const bool inclusion = shape.inclusion;
  add_ring(shape.polygon.outer(), inclusion);
  // Holes: inner rings run the other way; a hole of a keep-out is free space (free inside the
  // ring) and a hole of the inclusion is an obstacle.
  for (const auto& ring : shape.polygon.inners()) add_ring(ring, inclusion);
  shape.v_end = static_cast<std::uint32_t>(vertices.size());
}

std::vector<std::uint32_t> Router::Impl::containing(const Point& p) const {
  std::vector<std::uint32_t> out;
  std::vector<IndexValue> hits;
  index.query(bgi::intersects(p), std::back_inserter(hits));
  for (const auto& [box, i] : hits)
    if (detail::strictly_inside(p, shapes[i].polygon)) out.push_back(i);
  std::sort(out.begin(), out.end());
  return out;
}

bool Router::Impl::inside_inclusion_or_on(const Point& p) const {
  for (std::size_t i = keep_out_count; i < shapes.size(); ++i)
    if (detail::inside_or_on(p, shapes[i].polygon)) return true;
  return false;
}

bool Router::Impl::outside_inclusion(const Point& p) const {
  if (!scene.inclusion) return false;
  return !inside_inclusion_or_on(p);
}

bool Router::Impl::segment_leaves_inclusion(const Point& a, const Point& b) const {
  if (!scene.inclusion) return false;
  detail::Params params;
  params.push(0.0);
  params.push(1.0);
  for (std::size_t i = keep_out_count; i < shapes.size(); ++i)
    detail::crossing_params(a, b, shapes[i].polygon, params);
  params.sort();
  for (std::size_t k = 0; k + 1 < params.size(); ++k) {
    const double t0 = params[k], t1 = params[k + 1];
    if (t1 - t0 <= 0.0) continue;
    const double tm = 0.5 * (t0 + t1);
    const Point m(a.x() + tm * (b.x() - a.x()), a.y() + tm * (b.y() - a.y()));
    if (!inside_inclusion_or_on(m)) return true;
  }
  return false;
}

void Router::Impl::entered(const Point& a, const Point& b, std::vector<std::uint32_t>& out) const {
  std::vector<IndexValue> hits;
  index.query(bgi::intersects(Segment2(a, b)), std::back_inserter(hits));
  for (const auto& [box, i] : hits)
    if (detail::segment_enters_interior(a, b, shapes[i].polygon)) out.push_back(i);
}

template <typename F>
auto Router::Impl::with_facts(const Point& a, const Point& b, std::uint32_t ka, std::uint32_t kb,
                              SegmentMemo& local, F&& f) const {
  const bool swap = kb < ka;
  const Point& lo = swap ? b : a;
  const Point& hi = swap ? a : b;
  const std::uint64_t key = swap ? (std::uint64_t{kb} << 32) | ka : (std::uint64_t{ka} << 32) | kb;
  // The segment's facts, new in `memo` (the keep-outs whose boxes it meets, none tested yet).
  auto add_facts = [&](SegmentMemo& memo) {
    SegmentMemo::Facts facts;
    facts.begin = static_cast<std::uint32_t>(memo.hits.size());
    for (auto it = index.qbegin(bgi::intersects(Segment2(lo, hi))); it != index.qend(); ++it)
      memo.hits.push_back({it->second, -1});
    facts.count = static_cast<std::uint32_t>(memo.hits.size()) - facts.begin;
    memo.facts.push_back(facts);
    return static_cast<std::uint32_t>(memo.facts.size() - 1);
  };
  auto apply = [&](SegmentMemo& memo, std::uint32_t slot) {
    SegmentMemo::Facts& facts = memo.facts[slot];
    return f(facts, std::span(memo.hits).subspan(facts.begin, facts.count), lo, hi);
  };
  auto run = [&](SegmentMemo& memo) {
    const auto [slot, fresh] =
        memo.index.try_emplace(key, static_cast<std::uint32_t>(memo.facts.size()));
    if (fresh) add_facts(memo);
    return apply(memo, slot->second);
  };
  if (shared_key(ka) && shared_key(kb)) {
    const std::lock_guard lock(shared_memo_mutex);
    const std::uint32_t lo_key = swap ? kb : ka, hi_key = swap ? ka : kb;
    if (hi_key < vertices.size() && vertices.size() <= kDensePairsMaxVertices) {
      // Both ends vertices of a small graph: the slot from the table by vertex pair.
      if (dense_pairs.empty()) dense_pairs.assign(vertices.size() * vertices.size(), 0);
      std::uint32_t& cell = dense_pairs[lo_key * vertices.size() + hi_key];
      if (cell == 0) {
        if (shared_memo.facts.size() >= kSharedMemoMaxSegments) return run(local);
        cell = add_facts(shared_memo) + 1;
      }
      return apply(shared_memo, cell - 1);
    }
    if (shared_memo.facts.size() < kSharedMemoMaxSegments || shared_memo.index.count(key))
      return run(shared_memo);
  }
  return run(local);
}

bool Router::Impl::visible(const Point& a, const Point& b, std::uint32_t ka, std::uint32_t kb,
                           const std::vector<char>& in_set, SegmentMemo& memo) const {
  return with_facts(a, b, ka, kb, memo,
                    [&](SegmentMemo::Facts& facts, std::span<SegmentMemo::Hit> hits,
                        const Point& lo, const Point& hi) {
                      for (SegmentMemo::Hit& hit : hits)
                        if (in_set[hit.shape] && enters(hit, lo, hi)) return false;
                      if (facts.leaves_inclusion < 0)
                        facts.leaves_inclusion = segment_leaves_inclusion(lo, hi) ? 1 : 0;
                      return facts.leaves_inclusion == 0;
                    });
}

void Router::Impl::entered(const Point& a, const Point& b, std::uint32_t ka, std::uint32_t kb,
                           SegmentMemo& memo, std::vector<std::uint32_t>& out) const {
  with_facts(
      a, b, ka, kb, memo,
      [&](SegmentMemo::Facts&, std::span<SegmentMemo::Hit> hits, const Point& lo, const Point& hi) {
        for (SegmentMemo::Hit& hit : hits)
          if (enters(hit, lo, hi)) out.push_back(hit.shape);
      });
}

namespace {
// Whether leaving vertex v towards w keeps v's two neighbours on one side of the line (v, w):
// a bend of a shortest path is only ever at such a tangent (the reduced visibility graph).
bool tangent(const Vertex& v, const Point& w) {
  const double dx = w.x() - v.p.x(), dy = w.y() - v.p.y();
  const double sp = cross(dx, dy, v.prev.x() - v.p.x(), v.prev.y() - v.p.y());
  const double sn = cross(dx, dy, v.next.x() - v.p.x(), v.next.y() - v.p.y());
  // A tolerance relative to the lengths keeps collinear neighbours acceptable.
  const double tol = 1e-12 * (std::abs(dx) + std::abs(dy) + 1.0) *
                     (std::abs(v.prev.x() - v.p.x()) + std::abs(v.prev.y() - v.p.y()) +
                      std::abs(v.next.x() - v.p.x()) + std::abs(v.next.y() - v.p.y()) + 1.0);
  return !(sp > tol && sn < -tol) && !(sp < -tol && sn > tol);
}

}  // namespace

void Router::Impl::index_vertices() {
  std::vector<std::uint32_t> candidates;
  std::vector<IndexValue> hits;
  for (std::uint32_t v = 0; v < vertices.size(); ++v) {
    Vertex& vx = vertices[v];
    if (!vx.candidate) continue;
    vx.candidate_index = static_cast<std::uint32_t>(candidates.size());
    candidates.push_back(v);
    vx.outside_inclusion = outside_inclusion(vx.p);
    hits.clear();
    index.query(bgi::intersects(vx.p), std::back_inserter(hits));
    std::sort(hits.begin(), hits.end(),
              [](const IndexValue& a, const IndexValue& b) { return a.second < b.second; });
    vx.inside_begin = static_cast<std::uint32_t>(vertex_inside.size());
    for (const auto& [box, other] : hits)
      if (other != vx.shape && detail::strictly_inside(vx.p, shapes[other].polygon))
        vertex_inside.push_back(other);
    vx.inside_count = static_cast<std::uint32_t>(vertex_inside.size()) - vx.inside_begin;
  }
  if (candidates.empty() || candidates.size() > options.bitangent_matrix_max_candidates) return;
  bitangent_words = (candidates.size() + 63) / 64;
  bitangent.assign(candidates.size() * bitangent_words, 0);
  for (std::size_t i = 0; i < candidates.size(); ++i)
    for (std::size_t j = 0; j < candidates.size(); ++j) {
      const Vertex& u = vertices[candidates[i]];
      const Vertex& w = vertices[candidates[j]];
      if (i != j && tangent(u, w.p) && tangent(w, u.p))
        bitangent[i * bitangent_words + j / 64] |= std::uint64_t{1} << (j % 64);
    }
  partners_begin.assign(candidates.size() + 1, 0);
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    partners_begin[i] = static_cast<std::uint32_t>(partners.size());
    for (std::size_t j = 0; j < candidates.size(); ++j)
      if ((bitangent[i * bitangent_words + j / 64] >> (j % 64)) & 1u)
        partners.push_back(
            {candidates[j], distance(vertices[candidates[i]].p, vertices[candidates[j]].p)});
  }
  partners_begin[candidates.size()] = static_cast<std::uint32_t>(partners.size());
}

Router::Impl::Search Router::Impl::astar(const Point& s, const Point& g,
                                         const std::vector<char>& blocked, SegmentMemo& memo,
                                         Workspace& work) const {
  const std::vector<char>& in_set = work.in_set;
  const std::vector<std::uint32_t>& set_list = work.set_list;
  // Nodes: 0 = start, 1 = goal, 2.. = the usable candidate vertices of the working set.
  std::vector<std::uint32_t>& ids = work.ids;  // node -> vertex id
  ids.clear();
  ids.push_back(kNone);
  ids.push_back(kNone);
  auto add_shape = [&](std::uint32_t si) {
    const Shape& shape = shapes[si];
    for (std::uint32_t v = shape.v_begin; v < shape.v_end; ++v) {
      const Vertex& vx = vertices[v];
      if (!vx.candidate || blocked[v]) continue;
      // Usable only if not strictly inside another shape of the working set, nor outside the
      // inclusion.
      bool unusable = vx.outside_inclusion;
      for (std::uint32_t k = 0; k < vx.inside_count && !unusable; ++k)
        unusable = in_set[vertex_inside[vx.inside_begin + k]] != 0;
      if (!unusable) ids.push_back(v);
    }
  };
  for (std::uint32_t si : set_list) add_shape(si);
  for (std::size_t si = keep_out_count; si < shapes.size(); ++si)
    add_shape(static_cast<std::uint32_t>(si));

  const std::size_t n = ids.size();
  std::vector<std::uint32_t>& node_of = work.node_of;  // vertex id -> node (partner lists)
  if (bitangent_words > 0) {
    if (node_of.size() != vertices.size()) node_of.assign(vertices.size(), kNone);
    for (std::uint32_t w = 2; w < n; ++w) node_of[ids[w]] = w;
  }
  auto point_of = [&](std::uint32_t node) -> const Point& {
    return node == 0 ? s : node == 1 ? g : vertices[ids[node]].p;
  };
  auto key_of = [&](std::uint32_t node) {
    return node == 0 ? start_key() : node == 1 ? memo.goal : ids[node];
  };
  std::vector<double>& to_goal = work.to_goal;  // the heuristic, once per node
  to_goal.resize(n);
  for (std::uint32_t w = 0; w < n; ++w)
    to_goal[w] =
        w >= 2 && memo.goal_distances ? (*memo.goal_distances)[ids[w]] : distance(point_of(w), g);
  std::vector<double>& best = work.best;
  best.assign(n, kInf);
  std::vector<std::uint32_t>& parent = work.parent;
  parent.assign(n, kNone);
  std::vector<char>& closed = work.closed;
  closed.assign(n, 0);
  // A binary heap (std::push_heap / pop_heap with std::greater<>) on the kept buffer.
  std::vector<Entry>& open = work.heap;
  open.clear();
  auto push = [&](const Entry& e) {
    open.push_back(e);
    std::push_heap(open.begin(), open.end(), std::greater<>());
  };
  push({to_goal[0], 0.0, 0, kNone});
  Search out;
  while (!open.empty()) {
    std::pop_heap(open.begin(), open.end(), std::greater<>());
    const Entry e = open.back();
    open.pop_back();
    if (closed[e.node]) continue;
    if (e.parent != kNone) {
      const Point& a = point_of(e.parent);
      const Point& b = point_of(e.node);
      if (!visible(a, b, key_of(e.parent), key_of(e.node), in_set, memo)) continue;
    }
    closed[e.node] = 1;
    best[e.node] = e.g;
    parent[e.node] = e.parent;
    if (e.node == 1) break;
    const Point& u = point_of(e.node);
    const Vertex* uv = e.node >= 2 ? &vertices[ids[e.node]] : nullptr;
    if (uv && bitangent_words > 0) {
      // The same entries as the scan below pushes (the heap's order is total, so the order of
      // pushes does not matter): the goal if leaving u towards it is a tangent, and u's
      // bitangent partners among this run's nodes, at the same distances.
      if (!closed[1] && tangent(*uv, g)) {
        const double gw = e.g + distance(u, g);
        push({gw + to_goal[1], gw, 1, e.node});
      }
      const std::uint32_t c = uv->candidate_index;
      for (std::uint32_t k = partners_begin[c]; k < partners_begin[c + 1]; ++k) {
        const std::uint32_t w = node_of[partners[k].vertex];
        if (w == kNone || closed[w] || w == e.node) continue;
        const double gw = e.g + partners[k].distance_m;
        push({gw + to_goal[w], gw, w, e.node});
      }
      continue;
    }
    for (std::uint32_t w = 1; w < n; ++w) {
      if (closed[w] || w == e.node) continue;
      const Point& wp = point_of(w);
      if (uv && w >= 2 && bitangent_words > 0) {
        if (!bitangent_pair(*uv, vertices[ids[w]])) continue;
      } else {
        if (uv && !tangent(*uv, wp)) continue;
        if (w >= 2 && !tangent(vertices[ids[w]], u)) continue;
      }
      const double gw = e.g + distance(u, wp);
      push({gw + to_goal[w], gw, w, e.node});
    }
  }
  if (bitangent_words > 0)
    for (std::uint32_t w = 2; w < n; ++w) node_of[ids[w]] = kNone;
  out.considered = n;
  if (!closed[1]) return out;
  out.found = true;
  out.length_m = best[1];
  std::vector<std::uint32_t>& chain = work.chain;
  chain.clear();
  for (std::uint32_t v = 1; v != kNone; v = parent[v]) chain.push_back(v);
  std::reverse(chain.begin(), chain.end());
  out.nodes.reserve(chain.size());
  out.points.reserve(chain.size());
  for (std::uint32_t node : chain) {
    out.nodes.push_back(ids[node]);
    out.points.push_back(point_of(node));
  }
  return out;
}

void Router::Impl::learn_pocket(const Point& goal, SegmentMemo& memo) const {
  if (bitangent_words == 0 || !shared_key(memo.goal) || pocket_of(memo.goal)) return;
  const std::vector<char> all = all_shapes();
  Pocket pocket;
  std::vector<char> reached(vertices.size(), 0);
  std::vector<std::uint32_t>& queue = pocket.vertices;  // breadth first, in the order reached
  auto reach = [&](std::uint32_t v) {
    reached[v] = 1;
    queue.push_back(v);
    return queue.size() <= kPocketMaxVertices;
  };
  bool small = true;
  for (std::uint32_t v = 0; v < vertices.size() && small; ++v)
    if (usable_with_all(vertices[v]) && tangent(vertices[v], goal) &&
        visible(vertices[v].p, goal, v, memo.goal, all, memo))
      small = reach(v);
  for (std::size_t head = 0; head < queue.size() && small; ++head) {
    const std::uint32_t u = queue[head];
    const std::uint32_t c = vertices[u].candidate_index;
    for (std::uint32_t k = partners_begin[c]; k < partners_begin[c + 1] && small; ++k) {
      const std::uint32_t w = partners[k].vertex;
      if (reached[w] || !usable_with_all(vertices[w])) continue;
      if (visible(vertices[u].p, vertices[w].p, u, w, all, memo)) small = reach(w);
    }
  }
  pocket.small = small;
  if (!small) pocket.vertices.clear();
  std::sort(pocket.vertices.begin(), pocket.vertices.end());
  const std::lock_guard lock(shared_memo_mutex);
  pockets.try_emplace(memo.goal, std::move(pocket));
}

bool Router::Impl::reaches(const Point& start, const Point& goal, const Pocket& pocket,
                           SegmentMemo& memo) const {
  const std::vector<char> all = all_shapes();
  if (visible(start, goal, start_key(), memo.goal, all, memo)) return true;
  for (std::uint32_t v : pocket.vertices)
    if (tangent(vertices[v], start) && visible(start, vertices[v].p, start_key(), v, all, memo))
      return true;
  return false;
}

Router::Impl::Search Router::Impl::shortest(const Point& s, const Point& g,
                                            const std::vector<char>& blocked, SegmentMemo& memo,
                                            Workspace& work) const {
  std::vector<char>& in_set = work.in_set;
  in_set.assign(shapes.size(), 0);
  std::vector<std::uint32_t>& set_list = work.set_list;
  set_list.clear();
  std::vector<std::uint32_t>& hit = work.hit;
  hit.clear();
  entered(s, g, start_key(), memo.goal, memo, hit);
  for (;;) {
    for (std::uint32_t i : hit)
      if (!in_set[i]) {
        in_set[i] = 1;
        set_list.push_back(i);
      }
    std::sort(set_list.begin(), set_list.end());
    Search result = astar(s, g, blocked, memo, work);
    result.considered = set_list.size();
    if (!result.found) return result;
    hit.clear();
    // The path's memo keys: its ends are the start and the goal, its bends vertices.
    auto key_at = [&](std::size_t k) {
      return k == 0 ? start_key() : k + 1 == result.nodes.size() ? memo.goal : result.nodes[k];
    };
    for (std::size_t k = 0; k + 1 < result.points.size(); ++k)
      entered(result.points[k], result.points[k + 1], key_at(k), key_at(k + 1), memo, hit);
    bool fresh = false;
    for (std::uint32_t i : hit) fresh = fresh || !in_set[i];
    if (!fresh) return result;
  }
}

int Router::Impl::winding(const std::vector<Point>& loop, const Point& p) const {
  int wn = 0;
  for (std::size_t i = 0; i + 1 < loop.size(); ++i) {
    const Point& a = loop[i];
    const Point& b = loop[i + 1];
    const double side = cross(b.x() - a.x(), b.y() - a.y(), p.x() - a.x(), p.y() - a.y());
    if (a.y() <= p.y()) {
      if (b.y() > p.y() && side > 0) ++wn;
    } else if (b.y() <= p.y() && side < 0) {
      --wn;
    }
  }
  return wn;
}

bool Router::Impl::same_homotopy(const std::vector<Point>& a, const std::vector<Point>& b) const {
  std::vector<Point> loop = a;
  loop.insert(loop.end(), b.rbegin(), b.rend());
  Box box(Point(0, 0), Point(0, 0));
  bg::envelope(bg::model::linestring<Point>(loop.begin(), loop.end()), box);
  std::vector<IndexValue> hits;
  index.query(bgi::intersects(box), std::back_inserter(hits));
  for (const auto& [bx, i] : hits)
    if (shapes[i].has_inner && winding(loop, shapes[i].inner) != 0) return false;
  // Obstacles inside the inclusion area (its holes) count as well.
  for (std::size_t i = keep_out_count; i < shapes.size(); ++i)
    for (const Point& inner : shapes[i].hole_inners)
      if (winding(loop, inner) != 0) return false;
  return true;
}

Router::Router(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Router::Router(Router&&) noexcept = default;
Router& Router::operator=(Router&&) noexcept = default;
Router::~Router() = default;

const std::vector<Polygon>& Router::grown_keep_outs() const { return impl_->grown; }
const std::optional<Polygon>& Router::grown_inclusion() const { return impl_->grown_inclusion; }
const Scene& Router::scene() const { return impl_->scene; }
const RouterOptions& Router::options() const { return impl_->options; }

core::Result<Router> Router::build(const Scene& scene, const RouterOptions& options) {
  if (!std::isfinite(options.margin_m) || options.margin_m < 0.0)
    return core::fail(
        core::ErrorKind::usage,
        fmt::format("routing margin must be a finite number >= 0, got {}", options.margin_m));
  for (const KeepOut& k : scene.keep_outs)
    if (!finite(k.area))
      return core::fail(core::ErrorKind::usage,
                        fmt::format("keep-out '{}' has a non-finite coordinate", k.id));
  if (scene.inclusion && !finite(*scene.inclusion))
    return core::fail(core::ErrorKind::usage, "the inclusion area has a non-finite coordinate");

  auto impl = std::make_unique<Impl>();
  impl->scene = scene;
  impl->options = options;
  const double margin = options.margin_m;
  const int points_per_circle = std::clamp(options.points_per_circle, 8, 256);
  impl->keep_out_count = scene.keep_outs.size();
  impl->grown.reserve(scene.keep_outs.size());
  std::vector<IndexValue> values;
  for (std::size_t i = 0; i < scene.keep_outs.size(); ++i) {
    Polygon grown;
    try {
      grown = grow(scene.keep_outs[i].area, margin, points_per_circle);
    } catch (const std::exception&) {
      // Boost.Geometry gave up on this input: its bounding box, grown, covers it (conservative).
      Box b(Point(0, 0), Point(0, 0));
      bg::envelope(scene.keep_outs[i].area, b);
      grown = rectangle_around_segment(
          Point(b.min_corner().x(), 0.5 * (b.min_corner().y() + b.max_corner().y())),
          Point(b.max_corner().x(), 0.5 * (b.min_corner().y() + b.max_corner().y())),
          std::max(margin, 0.5 * (b.max_corner().y() - b.min_corner().y()) + margin));
    }
    impl->grown.push_back(grown);
    Shape shape;
    shape.polygon = std::move(grown);
    if (!shape.polygon.outer().empty()) {
      bg::envelope(shape.polygon, shape.box);
      // A keep-out without an interior point has no area: nothing can wind around it.
      if (const auto inner = detail::interior_point(shape.polygon)) {
        shape.inner = *inner;
        shape.has_inner = true;
      }
      values.emplace_back(shape.box, static_cast<std::uint32_t>(i));
    }
    impl->shapes.push_back(std::move(shape));
  }
  if (scene.inclusion) {
    Polygon inclusion = *scene.inclusion;
    bg::correct(inclusion);
    if (inclusion.outer().size() < 4) {
      inclusion = Polygon{};  // nothing is inside
    } else if (!bg::is_valid(inclusion)) {
      Polygon hull;
      bg::convex_hull(inclusion.outer(), hull);
      bg::correct(hull);
      inclusion = hull;
    }
    MultiPolygon parts;
    if (margin > 0.0 && !inclusion.outer().empty()) {
      bg::buffer(inclusion, parts,
                 bg::strategy::buffer::distance_symmetric<double>(
                     -buffer_distance(margin, points_per_circle)),
                 bg::strategy::buffer::side_straight(),
                 bg::strategy::buffer::join_round(static_cast<std::size_t>(points_per_circle)),
                 bg::strategy::buffer::end_flat(), bg::strategy::buffer::point_square());
    } else if (!inclusion.outer().empty() && std::abs(bg::area(inclusion)) > 0.0) {
      parts.push_back(inclusion);
    }
    impl->grown_inclusion = parts.empty() ? Polygon{} : parts.front();
    for (Polygon& part : parts) {
      Shape shape;
      shape.polygon = std::move(part);
      shape.inclusion = true;
      bg::envelope(shape.polygon, shape.box);
      for (const auto& ring : shape.polygon.inners())
        if (const auto inner = detail::interior_point_of_ring(ring))
          shape.hole_inners.push_back(*inner);
      impl->shapes.push_back(std::move(shape));
    }
  }
  impl->index = Rtree(values.begin(), values.end());
  for (std::size_t i = 0; i < impl->shapes.size(); ++i)
    impl->add_vertices(static_cast<std::uint32_t>(i));
  impl->index_vertices();
  return Router(std::move(impl));
}

// The state of one query: the start (after its way out), the routes accepted so far, and the pool
// of candidate searches from which the next alternative is drawn.
struct RouteQuery::State {
  const Router::Impl& m;
  std::size_t max_alternatives;
  RouteStatus status = RouteStatus::no_path;
  std::string reason;
  std::size_t searches = 0;
  std::size_t polygons_considered = 0;
  Point from{0, 0};
  Point to{0, 0};
  Point start{0, 0};
  bool exit_leg = false;
  std::vector<std::uint32_t> inside;
  Router::Impl::SegmentMemo memo;
  std::unique_ptr<Router::Impl::Workspace> work = m.take_workspace();
  struct Candidate {
    Router::Impl::Search search;
    std::vector<char> blocked;
  };
  std::vector<Candidate> pool;
  std::vector<std::vector<char>> tried;
  std::vector<Router::Impl::Search> accepted;
  // The search whose alternatives are still to be generated (done on the next call, so that the
  // last route a caller takes costs no searches beyond its own).
  std::optional<Candidate> to_expand;
  std::size_t produced = 0;

  State(const Router::Impl& impl, std::size_t alternatives)
      : m(impl), max_alternatives(alternatives) {}
  ~State() { m.give_back(std::move(work)); }
  State(const State&) = delete;
  State& operator=(const State&) = delete;

  void begin(Point from_point, Point to_point);
  Route finish(const Router::Impl::Search& search) const;
  void expand(const Candidate& c);
  std::optional<Route> next();
};

void RouteQuery::State::begin(Point from_point, Point to_point) {
  from = from_point;
  to = to_point;
  if (!finite(from) || !finite(to)) {
    status = RouteStatus::invalid_input;
    reason = "start or goal has a non-finite coordinate";
    return;
  }
  // The goal: never inside a keep-out or outside the inclusion.
  if (auto in = m.containing(to); !in.empty()) {
    status = RouteStatus::goal_blocked;
    reason = fmt::format("goal is inside keep-out '{}' (grown by {} m)",
                         m.scene.keep_outs[in.front()].id, m.options.margin_m);
    return;
  }
  if (m.outside_inclusion(to)) {
    status = RouteStatus::goal_blocked;
    reason = fmt::format("goal is outside the inclusion area '{}' (shrunk by {} m)",
                         m.scene.inclusion_id, m.options.margin_m);
    return;
  }
  // The start: leave by the shortest straight way out when it is inside.
  start = from;
  inside = m.containing(from);
  const bool outside = m.outside_inclusion(from);
  exit_leg = false;
  if (!inside.empty() || outside) {
    const std::string where =
        !inside.empty() ? fmt::format("inside keep-out '{}'", m.scene.keep_outs[inside.front()].id)
                        : fmt::format("outside the inclusion area '{}'", m.scene.inclusion_id);
    if (m.options.start_policy == StartPolicy::reject) {
      status = RouteStatus::start_blocked;
      reason = fmt::format("start is {}", where);
      return;
    }
    std::vector<std::pair<double, Point>> candidates;
    auto add_ring_candidates = [&](const auto& ring) {
      for (std::size_t k = 0; k + 1 < ring.size(); ++k) {
        candidates.emplace_back(0.0, detail::closest_on_segment(from, ring[k], ring[k + 1]));
        candidates.emplace_back(0.0, ring[k]);
      }
    };
    auto add_shape = [&](const Shape& shape) {
      add_ring_candidates(shape.polygon.outer());
      for (const auto& ring : shape.polygon.inners()) add_ring_candidates(ring);
    };
    for (std::uint32_t i : inside) add_shape(m.shapes[i]);
    if (outside)
      for (std::size_t i = m.keep_out_count; i < m.shapes.size(); ++i) add_shape(m.shapes[i]);
    for (auto& [d, p] : candidates) d = distance(from, p);
    std::stable_sort(candidates.begin(), candidates.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    bool found = false;
    for (const auto& [d, q] : candidates) {
      if (!m.containing(q).empty() || m.outside_inclusion(q)) continue;
      std::vector<std::uint32_t> hit;
      m.entered(from, q, hit);
      bool legal = true;
      for (std::uint32_t h : hit)
        if (!std::binary_search(inside.begin(), inside.end(), h)) legal = false;
      if (!outside && m.segment_leaves_inclusion(from, q)) legal = false;
      if (legal) {
        start = q;
        found = true;
        break;
      }
    }
    if (!found) {
      status = RouteStatus::start_blocked;
      reason = fmt::format("start is {} and has no straight way out", where);
      return;
    }
    exit_leg = true;
  }

  memo.goal = m.goal_key_for(to);
  memo.goal_distances = m.goal_distances_for(memo.goal, to);
  auto no_path = [&] {
    status = RouteStatus::no_path;
    reason = fmt::format("no path: start and goal are separated by keep-outs (margin {} m)",
                         m.options.margin_m);
  };
  if (const auto* pocket = m.pocket_of(memo.goal);
      pocket && pocket->small && !m.reaches(start, to, *pocket, memo)) {
    no_path();  // searches stays 0: known from the goal's pocket
    return;
  }
  std::vector<char> none(m.vertices.size(), 0);
  Router::Impl::Search best = m.shortest(start, to, none, memo, *work);
  searches = 1;
  polygons_considered = best.considered;
  if (!best.found) {
    no_path();
    m.learn_pocket(to, memo);
    return;
  }
  status = RouteStatus::found;
  accepted.push_back(best);
  to_expand = Candidate{std::move(best), std::move(none)};
}

Route RouteQuery::State::finish(const Router::Impl::Search& search) const {
  auto names = [&](const std::vector<std::uint32_t>& shapes) {
    std::vector<std::string> out;
    for (std::uint32_t i : shapes) out.push_back(m.scene.keep_outs[i].id);
    return out;
  };
  Route route;
  if (exit_leg) {
    route.points.push_back(from);
    route.exit_leg = true;
    route.exited = names(inside);
  }
  for (const Point& p : search.points)
    if (route.points.empty() ||
        !(route.points.back().x() == p.x() && route.points.back().y() == p.y()))
      route.points.push_back(p);
  if (route.points.size() == 1) route.points.push_back(route.points.front());
  for (std::size_t k = 0; k + 1 < route.points.size(); ++k)
    route.length_m += distance(route.points[k], route.points[k + 1]);
  for (std::uint32_t v : search.nodes)
    if (v != kNone && m.vertices[v].shape < m.keep_out_count)
      route.wrapped.push_back(m.vertices[v].shape);
  std::sort(route.wrapped.begin(), route.wrapped.end());
  route.wrapped.erase(std::unique(route.wrapped.begin(), route.wrapped.end()), route.wrapped.end());
  return route;
}

// Alternatives: block, one wrapped keep-out at a time, the vertices at which a route bends around
// it; keep candidates homotopy-distinct from every accepted route.
void RouteQuery::State::expand(const Candidate& c) {
  const std::size_t budget = 4 * (max_alternatives + 1) + 4;
  std::vector<std::uint32_t> shapes_bent;
  for (std::uint32_t v : c.search.nodes)
    if (v != kNone) shapes_bent.push_back(m.vertices[v].shape);
  std::sort(shapes_bent.begin(), shapes_bent.end());
  shapes_bent.erase(std::unique(shapes_bent.begin(), shapes_bent.end()), shapes_bent.end());
  for (std::uint32_t shape : shapes_bent) {
    if (searches >= budget) return;
    std::vector<char> next = c.blocked;
    for (std::uint32_t v : c.search.nodes)
      if (v != kNone && m.vertices[v].shape == shape) next[v] = 1;
    if (std::find(tried.begin(), tried.end(), next) != tried.end()) continue;
    tried.push_back(next);
    Router::Impl::Search s = m.shortest(start, to, next, memo, *work);
    ++searches;
    polygons_considered = std::max(polygons_considered, s.considered);
    if (s.found) pool.push_back({std::move(s), std::move(next)});
  }
}

std::optional<Route> RouteQuery::State::next() {
  if (status != RouteStatus::found) return std::nullopt;
  if (produced == 0) {
    ++produced;
    return finish(accepted.front());
  }
  if (produced > max_alternatives) return std::nullopt;
  for (;;) {
    if (to_expand) expand(*to_expand);
    to_expand.reset();
    if (pool.empty()) return std::nullopt;
    auto it =
        std::min_element(pool.begin(), pool.end(), [](const Candidate& a, const Candidate& b) {
          return a.search.length_m < b.search.length_m;
        });
    Candidate c = std::move(*it);
    pool.erase(it);
    bool distinct = true;
    for (const Router::Impl::Search& a : accepted)
      if (m.same_homotopy(a.points, c.search.points)) {
        distinct = false;
        break;
      }
    to_expand = c;
    if (distinct) {
      accepted.push_back(c.search);
      ++produced;
      return finish(c.search);
    }
  }
}

RouteQuery::RouteQuery(std::unique_ptr<State> state) : state_(std::move(state)) {}
RouteQuery::RouteQuery(RouteQuery&&) noexcept = default;
RouteQuery& RouteQuery::operator=(RouteQuery&&) noexcept = default;
RouteQuery::~RouteQuery() = default;
RouteStatus RouteQuery::status() const { return state_->status; }
const std::string& RouteQuery::reason() const { return state_->reason; }
std::optional<Route> RouteQuery::next() { return state_->next(); }
std::size_t RouteQuery::searches() const { return state_->searches; }
std::size_t RouteQuery::polygons_considered() const { return state_->polygons_considered; }

RouteQuery Router::query(Point from, Point to, std::size_t max_alternatives) const {
  auto state = std::make_unique<RouteQuery::State>(*impl_, max_alternatives);
  state->begin(from, to);
  return RouteQuery(std::move(state));
}

RouteResult Router::route(Point from, Point to, std::size_t alternatives) const {
  RouteQuery q = query(from, to, alternatives);
  RouteResult result;
  result.status = q.status();
  result.reason = q.reason();
  while (auto r = q.next()) result.routes.push_back(std::move(*r));
  result.searches = q.searches();
  result.polygons_considered = q.polygons_considered();
  return result;
}

}  // namespace haven::routing
