#pragma once
// The planner's two ports to the outside: the airspace (world + routing) and the energy model
// (prognostics). The planner's safety checks (predict.hpp) are written against these narrow
// queries; world_adapter.hpp implements them with the world's indexes, the router and the
// prognostics battery model. Tests may implement them with toy geometry. No implementation may
// read a clock or do I/O.
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "haven/planning/types.hpp"

namespace haven::planning {

// A straight leg in space-time: from → to between t0_s and t1_s (linear in between).
struct Leg {
  Position from;
  Position to;
  double t0_s = 0;
  double t1_s = 0;
};

// Where and when something was found along a leg.
struct Hit {
  std::string id;  // volume, fence or obstacle id
  Position where;
  double t_s = 0;
};

struct FenceCrossing {
  std::string id;
  bool exclusion = false;         // an exclusion fence may never be crossed
  std::string requires_function;  // non-empty: crossing allowed only with this function
  Position where;
  double t_s = 0;
};

struct TerrainProfile {
  double min_agl_m = 0;
  Position min_at;
  double max_agl_m = 0;
  Position max_at;
};

struct LandingSiteInfo {
  std::string id;
  Position position;      // touchdown point (alt = ground AMSL)
  double distance_m = 0;  // horizontal, from the query point
  bool usable = true;     // false e.g. inside a no-fly zone (never chosen)
  std::string unusable_reason;
};

struct Route {
  std::string id;                // "site/stored:0", "site/generated:1", …
  std::vector<Position> points;  // from the first waypoint after the start to the site (last)
  bool stored = false;           // an emergency route kept with the site
};

// Candidate routes to one site, one at a time, in the order of Airspace::routes. A generated
// route costs router searches, so the divert schema takes only as many as the search wants.
class RouteSource {
 public:
  virtual ~RouteSource() = default;
  virtual std::optional<Route> next() = 0;
};

// A RouteSource over routes made beforehand.
class ListedRoutes final : public RouteSource {
 public:
  explicit ListedRoutes(std::vector<Route> routes) : routes_(std::move(routes)) {}
  std::optional<Route> next() override {
    if (next_ >= routes_.size()) return std::nullopt;
    return std::move(routes_[next_++]);
  }

 private:
  std::vector<Route> routes_;
  std::size_t next_ = 0;
};

class Airspace {
 public:
  virtual ~Airspace() = default;
  virtual double terrain_amsl_m(double east_m, double north_m) const = 0;
  // Height above terrain along the whole leg (sampled by the world's own rule).
  virtual TerrainProfile terrain_along(const Leg& leg) const = 0;
  // The first obstacle the leg does not clear.
  virtual std::optional<Hit> first_obstacle(const Leg& leg) const = 0;
  // The first volume reserved for others, or no-fly zone, that the leg enters while it is
  // active; `exempt` ids are ignored (a start inside a volume leaves it on the first leg).
  virtual std::optional<Hit> first_foreign_volume(const Leg& leg,
                                                  const std::vector<std::string>& exempt) const = 0;
  // The first point of the leg outside every own operating volume, if any.
  virtual std::optional<Hit> leaves_own_volume(const Leg& leg) const = 0;
  virtual std::vector<FenceCrossing> fence_crossings(const Leg& leg) const = 0;
  // Foreign volumes (reserved, no-fly) that contain the point at time t.
  virtual std::vector<std::string> foreign_volumes_at(const Position& p, double t_s) const = 0;
  // Landing sites by increasing horizontal distance from `from`.
  virtual std::vector<LandingSiteInfo> landing_sites(const Position& from) const = 0;
  // Candidate routes to a site: stored emergency routes first, then generated ones around the
  // keep-outs active at t_s, shortest first. Points are at `cruise_agl_m` above terrain except
  // the last. The source may refer to this Airspace, which must outlive it.
  virtual std::unique_ptr<RouteSource> routes(const LandingSiteInfo& site, const Position& from,
                                              double t_s, double cruise_agl_m) const = 0;
};

// Battery prediction of one flight segment, nominal and pessimistic corner together.
struct Battery {
  double soc_nominal = 1;
  double soc_pessimistic = 1;
  friend bool operator==(const Battery&, const Battery&) = default;
};

struct SegmentEnergy {
  double duration_s = 0;
  Battery end;
  double min_soc_pessimistic = 1;    // lowest along the segment
  std::optional<std::string> event;  // e.g. "voltage below cut-off"; the segment is unsafe
  double event_t_s = 0;              // seconds after the segment start
};

// The pessimistic corner of one segment, as `fly` computes it.
struct PessimisticSegment {
  double duration_s = 0;
  double soc_pessimistic = 1;        // at the end
  std::optional<std::string> event;  // the pessimistic run's, worded as `fly` words it
  double event_t_s = 0;
  bool completed = true;  // false: the run stopped where the pack cannot deliver the power
};

class EnergyModel {
 public:
  virtual ~EnergyModel() = default;
  // Fly `horizontal_m` at `speed_mps` while changing height by `climb_m` at the given vertical
  // rate, then hover `hover_s`.
  virtual SegmentEnergy fly(const Battery& start, double horizontal_m, double speed_mps,
                            double climb_m, double vertical_rate_mps, double hover_s) const = 0;
  // Energy-per-metre lower bound used to cut branches early (requirements flowing backwards):
  // the SoC fraction a straight flight of `distance_m` at no more than `max_speed_mps` needs
  // at least, in the pessimistic corner. Must never exceed what `fly` would use.
  virtual double min_soc_for_distance(double distance_m, double max_speed_mps) const = 0;
  // `fly`'s pessimistic corner alone: its duration_s and end.soc_pessimistic, bit for bit, for
  // the reads that need nothing else (the landing's hover allowance, best mode's exact margin
  // of a candidate before its checks), so that a model may skip its nominal run. A model that
  // does not split its runs (this default) leaves `event` empty.
  virtual PessimisticSegment fly_pessimistic(const Battery& start, double horizontal_m,
                                             double speed_mps, double climb_m,
                                             double vertical_rate_mps, double hover_s) const {
    const auto e = fly(start, horizontal_m, speed_mps, climb_m, vertical_rate_mps, hover_s);
    PessimisticSegment p;
    p.duration_s = e.duration_s;
    p.soc_pessimistic = e.end.soc_pessimistic;
    return p;
  }
  // `fly` when its pessimistic half is known: `pessimistic` is fly_pessimistic's answer for the
  // same start and segment. The same answer as `fly`, bit for bit; a model that splits its runs
  // then runs only the nominal one (this default runs both). A model overrides both halves or
  // neither: this one reads the event that only its own fly_pessimistic records.
  virtual SegmentEnergy fly_with(const Battery& start, double horizontal_m, double speed_mps,
                                 double climb_m, double vertical_rate_mps, double hover_s,
                                 const PessimisticSegment& pessimistic) const {
    (void)pessimistic;
    return fly(start, horizontal_m, speed_mps, climb_m, vertical_rate_mps, hover_s);
  }
};

// A simple constant-power model (hover power for everything, climb adds m·g·h/η): used when no
// aircraft profile is given, and in unit tests. Pessimistic corner: power × 1.2, capacity × 0.9.
class ConstantPowerEnergy final : public EnergyModel {
 public:
  ConstantPowerEnergy(double hover_power_w, double capacity_j, double mass_kg = 10);
  SegmentEnergy fly(const Battery& start, double horizontal_m, double speed_mps, double climb_m,
                    double vertical_rate_mps, double hover_s) const override;
  double min_soc_for_distance(double distance_m, double max_speed_mps) const override;

 private:
  double hover_power_w_;
  double capacity_j_;
  double mass_kg_;
};

}  // namespace haven::planning
