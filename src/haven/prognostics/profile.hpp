#pragma once
// Energy profiles (docs/formats/energy-profile.md): a CSV timeline that `haven energy` replays.
// Two forms, told apart by the header line:
//   t_s,power_w                          electrical power at each time
//   t_s,speed_mps,climb_mps[,wind_mps]   ground speed, vertical speed, headwind
// Each row holds from its t_s until the next row's; the last row marks the end (its values are
// not flown). Blank lines and lines starting with '#' are skipped. Every bad cell is reported
// with line and column, all at once.
#include <string_view>
#include <vector>

#include "haven/core/error.hpp"
#include "haven/prognostics/energy.hpp"

namespace haven::prognostics {

enum class ProfileForm { power, kinematic };

struct Profile {
  ProfileForm form = ProfileForm::power;
  double start_t_s = 0.0;  // t_s of the first row (segments start there)
  std::vector<Segment> segments;
};

core::Result<Profile> parse_profile(std::string_view text, std::string_view file);
core::Result<Profile> load_profile(const std::string& path);

}  // namespace haven::prognostics
