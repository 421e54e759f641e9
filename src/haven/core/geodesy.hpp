#pragma once
// WGS-84 geodesy at haven's edges and in its world model.
//
// - Positions are geodetic latitude/longitude in degrees (`LatLon`); inside the world every
//   geometry is also kept in a local East-North-Up frame in metres (`LocalFrame`, GeographicLib's
//   LocalCartesian, exact for any distance; "flat" only in the sense that the planner treats
//   east/north as a plane over a few kilometres).
// - Heights come in four references that must never mix silently, so each has its own type:
//   above mean sea level (EGM96 geoid; MAVLink GLOBAL frames, SRTM), above the ground below
//   (AGL), above the home / take-off point (MAVLink RELATIVE_ALT frames, QGC rally points),
//   and above the WGS-84 ellipsoid (GeoJSON, ASTM F3548 "W84"). Conversions are explicit
//   functions that take what they need (terrain elevation, home elevation, the world's geoid
//   offset) as arguments.
// - Geoid: one world covers a few kilometres, over which the EGM96 undulation N changes by
//   centimetres, so a world carries one constant `geoid_offset_m` = N = h_ellipsoid − H_amsl
//   (e.g. about −32 m at Moffett Field). No geoid grid is read here.
//
// Nothing here does I/O, reads a clock or throws.
#include <optional>
#include <string>
#include <string_view>

#include <GeographicLib/LocalCartesian.hpp>

#include "haven/core/error.hpp"

namespace haven::core {

struct LatLon {
  double lat_deg = 0.0;  // geodetic latitude, −90 … 90
  double lon_deg = 0.0;  // longitude, −180 … 180
  friend bool operator==(const LatLon&, const LatLon&) = default;
};

// True when both are finite and within their ranges.
bool is_valid(LatLon position);

// --- heights -------------------------------------------------------------------------------
struct HeightAmsl {
  double m = 0.0;
};
struct HeightAgl {
  double m = 0.0;
};
struct HeightAboveHome {
  double m = 0.0;
};
struct HeightEllipsoid {
  double m = 0.0;
};

// The reference of a height whose reference is only known at run time (file formats).
enum class AltitudeReference { amsl, agl, above_home, ellipsoid };

// "AMSL", "AGL", "HOME", "W84" — the spellings the writers use.
std::string_view to_string(AltitudeReference reference);
// Accepts (case-insensitive) AMSL, MSL; AGL, SFC, TERRAIN; HOME, REL, RELATIVE, ATO;
// W84, WGS84, ELLIPSOID, HAE. Anything else: nullopt.
std::optional<AltitudeReference> parse_altitude_reference(std::string_view text);

struct Altitude {
  double value_m = 0.0;
  AltitudeReference reference = AltitudeReference::amsl;
  friend bool operator==(const Altitude&, const Altitude&) = default;
};

// What converting between references needs, per world.
struct VerticalDatum {
  double geoid_offset_m = 0.0;        // N = h_ellipsoid − H_amsl over the world's area
  std::optional<double> home_amsl_m;  // elevation of home, for heights above home
  friend bool operator==(const VerticalDatum&, const VerticalDatum&) = default;
};

constexpr HeightEllipsoid to_ellipsoid(HeightAmsl h, const VerticalDatum& datum) {
  return {h.m + datum.geoid_offset_m};
}
constexpr HeightAmsl to_amsl(HeightEllipsoid h, const VerticalDatum& datum) {
  return {h.m - datum.geoid_offset_m};
}
constexpr HeightAmsl to_amsl(HeightAgl h, HeightAmsl terrain) { return {terrain.m + h.m}; }
constexpr HeightAgl to_agl(HeightAmsl h, HeightAmsl terrain) { return {h.m - terrain.m}; }
constexpr HeightAmsl to_amsl(HeightAboveHome h, HeightAmsl home) { return {home.m + h.m}; }
constexpr HeightAboveHome to_above_home(HeightAmsl h, HeightAmsl home) { return {h.m - home.m}; }

// Any reference to AMSL. Fails (ErrorKind::invalid) when the conversion lacks what it needs:
// an above-home height without `datum.home_amsl_m`, or an AGL height without `terrain`.
Result<HeightAmsl> to_amsl(const Altitude& altitude, const VerticalDatum& datum,
                           std::optional<HeightAmsl> terrain = std::nullopt);
// AMSL to any reference, with the same requirements.
Result<Altitude> from_amsl(HeightAmsl height, AltitudeReference reference,
                           const VerticalDatum& datum,
                           std::optional<HeightAmsl> terrain = std::nullopt);
// Any to any (through AMSL).
Result<Altitude> convert(const Altitude& altitude, AltitudeReference reference,
                         const VerticalDatum& datum,
                         std::optional<HeightAmsl> terrain = std::nullopt);

// --- local East-North-Up frame -------------------------------------------------------------
struct Enu {
  double east_m = 0.0;
  double north_m = 0.0;
  double up_m = 0.0;
};

struct GeodeticPoint {
  LatLon position;
  HeightEllipsoid height;
};

// A tangent-plane frame at `origin` (GeographicLib::LocalCartesian). Immutable, cheap to copy,
// thread-safe for reads.
class LocalFrame {
 public:
  LocalFrame();  // origin at 0°, 0°, 0 m
  explicit LocalFrame(LatLon origin, HeightEllipsoid origin_height = {});

  LatLon origin() const { return origin_; }
  HeightEllipsoid origin_height() const { return origin_height_; }

  Enu to_enu(LatLon position, HeightEllipsoid height) const;
  // Horizontal position at the origin's height (up is then the small curvature drop).
  Enu to_enu(LatLon position) const { return to_enu(position, origin_height_); }
  GeodeticPoint to_geodetic(const Enu& local) const;
  // The point `east_m`, `north_m` of the origin, on the tangent plane at the origin's height.
  LatLon to_latlon(double east_m, double north_m) const;

 private:
  LatLon origin_;
  HeightEllipsoid origin_height_;
  GeographicLib::LocalCartesian cartesian_;
};

// --- geodesics on the WGS-84 ellipsoid (GeographicLib::Geodesic) --------------------------
struct GeodesicInverse {
  double distance_m = 0.0;
  double initial_bearing_deg = 0.0;  // clockwise from true north, [0, 360)
  double final_bearing_deg = 0.0;    // at `to`, [0, 360)
};

GeodesicInverse geodesic_inverse(LatLon from, LatLon to);
double geodesic_distance_m(LatLon from, LatLon to);
double initial_bearing_deg(LatLon from, LatLon to);
// The point `distance_m` from `from` along the geodesic starting at `bearing_deg`.
LatLon geodesic_destination(LatLon from, double bearing_deg, double distance_m);

}  // namespace haven::core
