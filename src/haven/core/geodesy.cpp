#include "haven/core/geodesy.hpp"

#include <array>
#include <cctype>
#include <cmath>

#include <GeographicLib/Geodesic.hpp>
#include <fmt/format.h>

namespace haven::core {

bool is_valid(LatLon p) {
  return std::isfinite(p.lat_deg) && std::isfinite(p.lon_deg) && p.lat_deg >= -90.0 &&
         p.lat_deg <= 90.0 && p.lon_deg >= -180.0 && p.lon_deg <= 180.0;
}

std::string_view to_string(AltitudeReference reference) {
  switch (reference) {
    case AltitudeReference::amsl: return "AMSL";
    case AltitudeReference::agl: return "AGL";
    case AltitudeReference::above_home: return "HOME";
    case AltitudeReference::ellipsoid: return "W84";
  }
  return "AMSL";
}

std::optional<AltitudeReference> parse_altitude_reference(std::string_view text) {
  std::string upper;
  upper.reserve(text.size());
  for (char c : text)
    upper.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
  struct Name {
    std::string_view name;
    AltitudeReference reference;
  };
  static constexpr std::array<Name, 14> kNames{{
      {"AMSL", AltitudeReference::amsl},
      {"MSL", AltitudeReference::amsl},
      {"AGL", AltitudeReference::agl},
      {"SFC", AltitudeReference::agl},
      {"TERRAIN", AltitudeReference::agl},
      {"HOME", AltitudeReference::above_home},
      {"REL", AltitudeReference::above_home},
      {"RELATIVE", AltitudeReference::above_home},
      {"ATO", AltitudeReference::above_home},
      {"W84", AltitudeReference::ellipsoid},
      {"WGS84", AltitudeReference::ellipsoid},
      {"WGS-84", AltitudeReference::ellipsoid},
      {"ELLIPSOID", AltitudeReference::ellipsoid},
      {"HAE", AltitudeReference::ellipsoid},
  }};
  for (const auto& n : kNames) {
    if (n.name == upper) return n.reference;
  }
  return std::nullopt;
}

Result<HeightAmsl> to_amsl(const Altitude& altitude, const VerticalDatum& datum,
                           std::optional<HeightAmsl> terrain) {
  switch (altitude.reference) {
    case AltitudeReference::amsl: return HeightAmsl{altitude.value_m};
    case AltitudeReference::ellipsoid: return to_amsl(HeightEllipsoid{altitude.value_m}, datum);
    case AltitudeReference::above_home:
      if (!datum.home_amsl_m) {
        return fail(ErrorKind::invalid,
                    fmt::format("a height of {} m above home cannot be converted: the world has "
                                "no home elevation",
                                altitude.value_m));
      }
      return to_amsl(HeightAboveHome{altitude.value_m}, HeightAmsl{*datum.home_amsl_m});
    case AltitudeReference::agl:
      if (!terrain) {
        return fail(ErrorKind::invalid,
                    fmt::format("a height of {} m AGL cannot be converted without the terrain "
                                "elevation",
                                altitude.value_m));
      }
      return to_amsl(HeightAgl{altitude.value_m}, *terrain);
  }
  return fail(ErrorKind::internal, "unknown altitude reference");
}

Result<Altitude> from_amsl(HeightAmsl height, AltitudeReference reference,
                           const VerticalDatum& datum, std::optional<HeightAmsl> terrain) {
  switch (reference) {
    case AltitudeReference::amsl: return Altitude{height.m, reference};
    case AltitudeReference::ellipsoid: return Altitude{to_ellipsoid(height, datum).m, reference};
    case AltitudeReference::above_home:
      if (!datum.home_amsl_m) {
        return fail(ErrorKind::invalid,
                    "a height above home cannot be computed: the world has no home elevation");
      }
      return Altitude{to_above_home(height, HeightAmsl{*datum.home_amsl_m}).m, reference};
    case AltitudeReference::agl:
      if (!terrain) {
        return fail(ErrorKind::invalid,
                    "a height AGL cannot be computed without the terrain elevation");
      }
      return Altitude{to_agl(height, *terrain).m, reference};
  }
  return fail(ErrorKind::internal, "unknown altitude reference");
}

Result<Altitude> convert(const Altitude& altitude, AltitudeReference reference,
                         const VerticalDatum& datum, std::optional<HeightAmsl> terrain) {
  if (altitude.reference == reference) return altitude;
  auto amsl = to_amsl(altitude, datum, terrain);
  if (!amsl) return std::unexpected(amsl.error());
  return from_amsl(*amsl, reference, datum, terrain);
}

LocalFrame::LocalFrame() : LocalFrame(LatLon{}, HeightEllipsoid{}) {}

LocalFrame::LocalFrame(LatLon origin, HeightEllipsoid origin_height)
    : origin_(origin),
      origin_height_(origin_height),
      cartesian_(origin.lat_deg, origin.lon_deg, origin_height.m,
                 GeographicLib::Geocentric::WGS84()) {}

Enu LocalFrame::to_enu(LatLon position, HeightEllipsoid height) const {
  Enu out;
  cartesian_.Forward(position.lat_deg, position.lon_deg, height.m, out.east_m, out.north_m,
                     out.up_m);
  return out;
}

GeodeticPoint LocalFrame::to_geodetic(const Enu& local) const {
  GeodeticPoint out;
  cartesian_.Reverse(local.east_m, local.north_m, local.up_m, out.position.lat_deg,
                     out.position.lon_deg, out.height.m);
  return out;
}

LatLon LocalFrame::to_latlon(double east_m, double north_m) const {
  return to_geodetic(Enu{east_m, north_m, 0.0}).position;
}

namespace {
double normalise_bearing(double deg) {
  double b = std::fmod(deg, 360.0);
  if (b < 0) b += 360.0;
  if (b >= 360.0) b -= 360.0;
  return b;
}
}  // namespace

GeodesicInverse geodesic_inverse(LatLon from, LatLon to) {
  const auto& g = GeographicLib::Geodesic::WGS84();
  GeodesicInverse out;
  double azi1 = 0, azi2 = 0;
  g.Inverse(from.lat_deg, from.lon_deg, to.lat_deg, to.lon_deg, out.distance_m, azi1, azi2);
  out.initial_bearing_deg = normalise_bearing(azi1);
  out.final_bearing_deg = normalise_bearing(azi2);
  return out;
}

double geodesic_distance_m(LatLon from, LatLon to) { return geodesic_inverse(from, to).distance_m; }

double initial_bearing_deg(LatLon from, LatLon to) {
  return geodesic_inverse(from, to).initial_bearing_deg;
}

LatLon geodesic_destination(LatLon from, double bearing_deg, double distance_m) {
  const auto& g = GeographicLib::Geodesic::WGS84();
  LatLon out;
  g.Direct(from.lat_deg, from.lon_deg, bearing_deg, distance_m, out.lat_deg, out.lon_deg);
  return out;
}

}  // namespace haven::core
