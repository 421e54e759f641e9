#pragma once
// The on-board topology (house rule 2: the one place that wires the stages): the monitor,
// diagnosis, decision and executive apps of the paper's Figure 2 on one message bus. The
// scheduler calls each app at its rate (monitor 1 Hz, diagnosis 0.5 Hz, decision every 2 s,
// executive 10 Hz); the apps talk only through the bus:
//
//   SensorFrame ─► monitor ─► TestResults ─► diagnosis ─► Health ─► decision ─► Decision
//        ▲                                                               ▲          │
//   vehicle ◄── Command ◄── executive ◄──────────────────────────────────┼──────────┘
//                               └──► ExecutiveReport (where it is) ──────┘
//   ground station / UTM ─► WorldUpdate (a volume reserved, a site closed, a new mission)
//
// The DM stays active while a contingency plan is flown, so a second fault or a change of the
// world is answered by a new plan, which the executive adopts at its next safe point.
//
// Active-diagnosis evidence: the result of an active test is the monitor's verdict for the first
// step of its procedure (e.g. "the LIDAR rose ≥ 3 m within 6 s of the start of the climb"); it is
// kept after the procedure ends, since what it showed does not stop being true when the
// maneuver is over. The procedure counts as active for the diagnosis from then on.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "haven/core/error.hpp"
#include "haven/diagnosis/reasoner.hpp"
#include "haven/fml/compiled_model.hpp"
#include "haven/monitor/monitor.hpp"
#include "haven/planning/plan.hpp"
#include "haven/planning/world_adapter.hpp"
#include "haven/prognostics/aircraft.hpp"
#include "haven/runtime/bus.hpp"
#include "haven/runtime/executive.hpp"
#include "haven/world/world.hpp"

namespace haven::runtime {

// The navigation estimate and the sensor samples of one tick, from the vehicle.
struct SensorFrame {
  static constexpr const char* kTopic = "sensors";
  double t_s = 0;
  std::vector<std::pair<std::string, double>> signals;  // monitor inputs by name; NaN = error
  VehicleEstimate nav;
  double soc_fraction = 1;  // the battery monitor's estimate
};

struct TestResults {
  static constexpr const char* kTopic = "test_results";
  std::int64_t step = 0;
  std::vector<diagnosis::TestResult> results;  // per model test
};

struct HealthReport {
  static constexpr const char* kTopic = "health";
  diagnosis::Diagnosis diagnosis;
};

struct DecisionReport {
  static constexpr const char* kTopic = "decision";
  planning::Decision decision;
  bool offered = false;  // different from the plan being flown, so offered to the executive
  double wall_s = 0;     // how long the decision took, when OnboardSetup::wall_clock_s is set
};

struct CommandMessage {
  static constexpr const char* kTopic = "command";
  VehicleCommand command;
};

struct ExecutiveReport {
  static constexpr const char* kTopic = "executive";
  ExecutiveEvent event;
};

struct WorldUpdate {
  static constexpr const char* kTopic = "ground";
  std::string what;                           // for the log: "volume reserved: …"
  std::shared_ptr<const world::World> world;  // the new world (replaces the old)
  std::optional<world::FlightPlan> mission;   // a new mission, flown from its first waypoint
};

struct OnboardSetup {
  std::shared_ptr<const fml::CompiledModel> model;
  std::shared_ptr<const monitor::Spec> spec;
  std::shared_ptr<const prognostics::Aircraft> aircraft;
  std::shared_ptr<const world::World> world;
  world::FlightPlan mission;
  std::size_t next_waypoint = 0;
  planning::SearchMode search = planning::SearchMode::first;
  std::size_t max_nodes = 200000;
  std::string mode = "auto";  // the FML mode the aircraft flies in
  // Live use and latency figures only: a wall clock to time each decision. The decision itself
  // never reads it (its budget is nodes), so a run stays deterministic.
  std::function<double()> wall_clock_s;
};

class Onboard {
 public:
  // Subscribes the apps to `bus`, which must outlive the Onboard.
  static core::Result<std::unique_ptr<Onboard>> create(OnboardSetup setup, Bus& bus);

  // The apps; each publishes its outputs on the bus.
  void monitor_step(double t_s);
  void diagnosis_step(double t_s);
  void decision_step(double t_s);
  void executive_step(double t_s);

  const Executive& executive() const { return executive_; }
  const std::optional<diagnosis::Diagnosis>& last_diagnosis() const { return diagnosis_; }
  std::size_t next_waypoint() const { return next_waypoint_; }
  const world::FlightPlan& mission() const { return setup_.mission; }
  std::size_t decisions() const { return decisions_; }

 private:
  Onboard(OnboardSetup setup, Bus& bus, monitor::Monitor monitor);
  void on_executive_event(const ExecutiveEvent& e);
  std::vector<diagnosis::ProcedureRef> procedure_refs(const std::set<std::string>& ids) const;
  bool same_as_flown(const planning::Plan& plan) const;

  OnboardSetup setup_;
  // The battery models of the aircraft (the planner's and the validator's), built once.
  const planning::PrognosticsEnergy energy_;
  const std::shared_ptr<const prognostics::Predictor> battery_;
  Bus& bus_;
  monitor::Monitor monitor_;
  diagnosis::Reasoner reasoner_;
  Executive executive_;

  std::optional<SensorFrame> last_frame_;
  std::optional<diagnosis::Diagnosis> diagnosis_;
  std::size_t next_waypoint_ = 0;
  std::size_t decisions_ = 0;
  // The decision's view of the world, kept across cycles so that its routers (which depend on
  // the world only) are built once, not every 2 s; rebuilt when a WorldUpdate replaces the world.
  std::shared_ptr<const world::World> airspace_world_;
  std::unique_ptr<planning::WorldAirspace> airspace_;

  // Active diagnosis bookkeeping.
  std::optional<std::string> running_procedure_;
  std::map<std::string, std::int64_t> procedure_start_step_;  // monitor step at its start
  std::set<std::string> procedures_with_evidence_;
  std::set<std::size_t> evidence_taken_;  // active tests whose result is fixed
  std::map<std::string, std::uint32_t> procedures_flown_;
  std::vector<std::string> recoveries_used_;
  std::vector<std::size_t> monitor_to_model_;  // monitor test index → model test index
};

}  // namespace haven::runtime
