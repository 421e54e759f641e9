#pragma once
// Adapters from the other modules' types to the planner's ports and inputs:
//   WorldAirspace     Airspace over world::World's indexed queries and routing::Router
//   PrognosticsEnergy EnergyModel over prognostics' power model and battery (nominal + corner)
//   mission_from_plan / limits_from_aircraft / health_from_diagnosis
// They hold references: the world, aircraft and model must outlive them.
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "haven/diagnosis/diagnosis.hpp"
#include "haven/fml/compiled_model.hpp"
#include "haven/planning/environment.hpp"
#include "haven/planning/types.hpp"
#include "haven/prognostics/aircraft.hpp"
#include "haven/routing/router.hpp"
#include "haven/routing/world_scene.hpp"
#include "haven/world/world.hpp"

namespace haven::planning {

struct AirspaceOptions {
  double route_margin_m = 5;           // keep-outs grown by this for generated routes
  std::size_t route_alternatives = 3;  // generated routes beyond the shortest
  double horizon_s = 1800;             // a volume active within [t, t + horizon] is a keep-out
  double terrain_step_m = 10;          // sampling of the terrain ceiling check
  // Routers kept (one per set of keep-outs met): a long flight through changing time windows
  // meets ever new sets, so the cache starts afresh when it is full.
  std::size_t max_cached_routers = 16;
};

class WorldAirspace final : public Airspace {
 public:
  explicit WorldAirspace(const world::World& world, AirspaceOptions options = {});
  ~WorldAirspace() override;

  double terrain_amsl_m(double east_m, double north_m) const override;
  TerrainProfile terrain_along(const Leg& leg) const override;
  std::optional<Hit> first_obstacle(const Leg& leg) const override;
  std::optional<Hit> first_foreign_volume(const Leg& leg,
                                          const std::vector<std::string>& exempt) const override;
  std::optional<Hit> leaves_own_volume(const Leg& leg) const override;
  std::vector<FenceCrossing> fence_crossings(const Leg& leg) const override;
  std::vector<std::string> foreign_volumes_at(const Position& p, double t_s) const override;
  std::vector<LandingSiteInfo> landing_sites(const Position& from) const override;
  std::unique_ptr<RouteSource> routes(const LandingSiteInfo& site, const Position& from, double t_s,
                                      double cruise_agl_m) const override;

  const world::World& world() const { return world_; }

 private:
  class SiteRoutes;
  // The router for the keep-outs that matter at this height and time (null when it cannot be
  // built), from the cache or built now.
  std::shared_ptr<const routing::Router> router_for(double cruise_amsl_m, double t_s) const;

  const world::World& world_;
  AirspaceOptions options_;
  bool has_own_volume_ = false;
  // Routers by the set of keep-outs they were built for: built once per set and kept across
  // decisions as long as this airspace lives (they depend on the world, never on the state).
  mutable std::map<std::vector<routing::KeepOutRef>, std::shared_ptr<const routing::Router>>
      routers_;
  routing::WorldSceneOptions scene_options_;  // what every router's scene is built with
};

class PrognosticsEnergy final : public EnergyModel {
 public:
  explicit PrognosticsEnergy(const prognostics::Aircraft& aircraft);
  SegmentEnergy fly(const Battery& start, double horizontal_m, double speed_mps, double climb_m,
                    double vertical_rate_mps, double hover_s) const override;
  double min_soc_for_distance(double distance_m, double max_speed_mps) const override;
  PessimisticSegment fly_pessimistic(const Battery& start, double horizontal_m, double speed_mps,
                                     double climb_m, double vertical_rate_mps,
                                     double hover_s) const override;
  SegmentEnergy fly_with(const Battery& start, double horizontal_m, double speed_mps,
                         double climb_m, double vertical_rate_mps, double hover_s,
                         const PessimisticSegment& pessimistic) const override;

 private:
  // What `fly` flies: its prognostics segments (at most two: the move, then the hover) and
  // their duration.
  struct Segments {
    prognostics::Segment segments[2];
    std::size_t count = 0;
    double duration_s = 0;
    std::span<const prognostics::Segment> span() const { return {segments, count}; }
  };
  static Segments segments_of(double horizontal_m, double speed_mps, double climb_m,
                              double vertical_rate_mps, double hover_s);
  // fly's halves over those segments: the pessimistic run, then the nominal one given it.
  PessimisticSegment pessimistic_half(const Segments& segs, const Battery& start) const;
  SegmentEnergy nominal_half(const Segments& segs, const Battery& start,
                             const PessimisticSegment& pessimistic) const;
  // The pessimistic corner's prediction from `start` (fly's and fly_pessimistic's).
  prognostics::Prediction pessimistic_run(std::span<const prognostics::Segment> segments,
                                          const Battery& start) const;
  prognostics::Predictor predictor_;
  prognostics::Limits nominal_;
  prognostics::Limits pessimistic_;
  prognostics::Perturbation corner_;
};

// The remaining mission from `first` on (an index into the plan's waypoints).
Mission mission_from_plan(const world::FlightPlan& plan, std::size_t first = 0);

AircraftLimits limits_from_aircraft(const prognostics::Aircraft& aircraft);

// Labels per fault and the groups with their procedures, best-ranked first.
Health health_from_diagnosis(const diagnosis::Diagnosis& diagnosis,
                             const fml::CompiledModel& model);

}  // namespace haven::planning
