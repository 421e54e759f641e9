// fuzz-depends: prognostics core
// The energy-profile CSV reader on arbitrary bytes; an accepted profile is then predicted.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string_view>

#include "haven/prognostics/energy.hpp"
#include "haven/prognostics/profile.hpp"

namespace {
const haven::prognostics::Predictor& predictor() {
  static const haven::prognostics::Predictor p = [] {
    haven::prognostics::RotorcraftParams r{.mass_kg = 9.5,
                                           .rotor_count = 8,
                                           .rotor_radius_m = 0.1905,
                                           .hover_efficiency = 0.42,
                                           .climb_efficiency = 0.5,
                                           .drag_area_m2 = 0.08,
                                           .avionics_power_w = 70};
    haven::prognostics::BatteryParams b;
    b.form = haven::prognostics::BatteryForm::parametric;
    b.parametric = haven::prognostics::sierra_2019_3s();
    return haven::prognostics::Predictor(haven::prognostics::PowerModel(r), b);
  }();
  return p;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto profile = haven::prognostics::parse_profile(text, "fuzz.csv");
  if (!profile) {
    if (!profile.error().details.has_errors()) std::abort();
    return 0;
  }
  if (profile->segments.empty()) std::abort();
  // Bound the work: huge durations are fine (closed form), many segments are not the point here.
  const std::size_t n = std::min<std::size_t>(profile->segments.size(), 64);
  const auto result = predictor().predict(std::span(profile->segments.data(), n), 1.0,
                                          haven::prognostics::Limits{});
  if (!(result.end_soc_fraction >= 0.0 && result.end_soc_fraction <= 1.0)) std::abort();
  return 0;
}
