#include "haven/planning/plan.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "haven/planning/environment.hpp"

namespace haven::planning {

std::string_view to_string(Terminal terminal) {
  switch (terminal) {
    case Terminal::mission_complete: return "mission_complete";
    case Terminal::divert: return "divert";
    case Terminal::land_now: return "land_now";
    case Terminal::parachute: return "parachute";
  }
  return "parachute";
}

std::string_view to_string(StepKind kind) {
  switch (kind) {
    case StepKind::go_to: return "goto";
    case StepKind::maneuver: return "maneuver";
    case StepKind::reconfigure: return "reconfigure";
    case StepKind::land: return "land";
    case StepKind::deploy: return "deploy";
  }
  return "goto";
}

std::string_view to_string(Verdict verdict) {
  switch (verdict) {
    case Verdict::accepted: return "accepted";
    case Verdict::rejected: return "rejected";
    case Verdict::not_applicable: return "not_applicable";
    case Verdict::pruned: return "pruned";
    case Verdict::chosen: return "chosen";
  }
  return "rejected";
}

std::string_view to_string(SearchStatus status) {
  switch (status) {
    case SearchStatus::found: return "found";
    case SearchStatus::best_so_far: return "best_so_far";
    case SearchStatus::timeout: return "timeout";
    case SearchStatus::infeasible: return "infeasible";
  }
  return "infeasible";
}

bool better(const Plan& a, const Plan& b) {
  auto key = [](const Plan& p) {
    const int rank = static_cast<int>(p.terminal);
    return std::make_tuple(rank, rank == 0 ? p.goals_lost : 0, -p.diagnoses, p.severity,
                           -p.energy_margin, p.duration_s);
  };
  return key(a) < key(b);
}

ConstantPowerEnergy::ConstantPowerEnergy(double hover_power_w, double capacity_j, double mass_kg)
    : hover_power_w_(hover_power_w), capacity_j_(capacity_j), mass_kg_(mass_kg) {}

SegmentEnergy ConstantPowerEnergy::fly(const Battery& start, double horizontal_m, double speed_mps,
                                       double climb_m, double vertical_rate_mps,
                                       double hover_s) const {
  constexpr double kClimbEfficiency = 0.5;
  constexpr double kG = 9.81;
  SegmentEnergy e;
  const double t_h = speed_mps > 0 ? horizontal_m / speed_mps : 0;
  const double t_v = vertical_rate_mps > 0 ? std::abs(climb_m) / vertical_rate_mps : 0;
  const double t_move = std::max(t_h, t_v);
  e.duration_s = t_move + hover_s;
  const double climb_j = climb_m > 0 ? mass_kg_ * kG * climb_m / kClimbEfficiency : 0;
  const double nominal_j = hover_power_w_ * e.duration_s + climb_j;
  const double pessimistic_j = 1.2 * hover_power_w_ * e.duration_s + climb_j;
  const double cap = capacity_j_ > 0 ? capacity_j_ : 1;
  e.end.soc_nominal = start.soc_nominal - nominal_j / cap;
  e.end.soc_pessimistic = start.soc_pessimistic - pessimistic_j / (0.9 * cap);
  e.min_soc_pessimistic = std::min(start.soc_pessimistic, e.end.soc_pessimistic);
  if (e.end.soc_pessimistic <= 0) {
    e.event = "battery depleted (pessimistic corner)";
    const double rate = 1.2 * hover_power_w_ / (0.9 * cap);
    e.event_t_s = rate > 0 ? std::max(0.0, start.soc_pessimistic / rate) : 0;
  }
  return e;
}

double ConstantPowerEnergy::min_soc_for_distance(double distance_m, double max_speed_mps) const {
  const double cap = capacity_j_ > 0 ? capacity_j_ : 1;
  if (!(max_speed_mps > 0) || !std::isfinite(distance_m)) return 0;
  // At the fastest allowed speed, level flight: never more than `fly` uses for that distance.
  return 1.2 * hover_power_w_ * (distance_m / max_speed_mps) / (0.9 * cap);
}

}  // namespace haven::planning
