#pragma once
// RFC 3339 timestamps (ASTM F3548 `Time.value`, GeoJSON properties) ↔ UTC seconds since the
// Unix epoch, the world's time base. No clock is read; leap seconds are not modelled (POSIX).
#include <optional>
#include <string>
#include <string_view>

namespace haven::io {

// "2025-06-01T10:00:00Z", "2025-06-01T10:00:00.250Z", "2025-06-01T12:00:00+02:00"
// (also 't'/'z', and a space for 'T'). nullopt when malformed.
std::optional<double> parse_rfc3339(std::string_view text);
// UTC with 'Z'; milliseconds only when the time has a fraction.
std::string format_rfc3339(double t_s);

}  // namespace haven::io
