// fuzz-depends: prognostics core
// The aircraft-profile reader on arbitrary bytes: never crash, never accept silently; a profile
// that is accepted must give a finite prediction.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "haven/prognostics/aircraft.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto aircraft = haven::prognostics::parse_aircraft(text, "fuzz.yaml");
  if (!aircraft) {
    if (!aircraft.error().details.has_errors()) std::abort();  // a failure must say why
    return 0;
  }
  const haven::prognostics::Predictor predictor = aircraft->predictor();
  haven::prognostics::Segment segments[2];
  segments[0].duration_s = 30;
  segments[0].ground_speed_mps = aircraft->speeds.cruise_speed_mps;
  segments[0].climb_mps = 1;
  segments[1].duration_s = 30;
  segments[1].power_w = 100;
  const auto pair =
      haven::prognostics::predict_pair(predictor, segments, 0.9, aircraft->nominal_limits(),
                                       aircraft->pessimistic_limits(), aircraft->uncertainty);
  for (const auto* p : {&pair.nominal, &pair.pessimistic})
    if (!(p->end_soc_fraction >= 0.0 && p->end_soc_fraction <= 1.0)) std::abort();
  return 0;
}
