#include "haven/core/geodesy.hpp"

#include <cmath>

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

namespace haven::core {
namespace {

// Values printed by GeographicLib's own documented examples (example-Geodesic.cpp,
// example-LocalCartesian.cpp) and by Karney, "Algorithms for geodesics" (2013), Table 2.
TEST(Geodesy, InverseMatchesGeographicLibJfkToLhr) {
  const double d = geodesic_distance_m({40.6, -73.8}, {51.6, -0.5});
  EXPECT_NEAR(d, 5551759.400, 0.01);
}

// GeodSolve(1) manual, JFK to CDG: "40.63972222 -73.77888889 53.5 5850e3" → 49.01467 2.56106.
TEST(Geodesy, DirectMatchesGeodSolveManualJfkToCdg) {
  const LatLon p = geodesic_destination({40.63972222, -73.77888889}, 53.5, 5850e3);
  EXPECT_NEAR(p.lat_deg, 49.01467, 1e-5);
  EXPECT_NEAR(p.lon_deg, 2.56106, 1e-5);
}

TEST(Geodesy, DirectMatchesKarneyTable2) {
  const LatLon p = geodesic_destination({40.0, 0.0}, 30.0, 10'000'000.0);
  EXPECT_NEAR(p.lat_deg, 41.79331020506, 1e-10);
  EXPECT_NEAR(p.lon_deg, 137.84490004377, 1e-10);
  const GeodesicInverse back = geodesic_inverse({40.0, 0.0}, p);
  EXPECT_NEAR(back.distance_m, 10'000'000.0, 1e-6);
  EXPECT_NEAR(back.initial_bearing_deg, 30.0, 1e-9);
  EXPECT_NEAR(back.final_bearing_deg, 149.09016931807, 1e-9);
}

TEST(Geodesy, LocalCartesianMatchesGeographicLibParisCalais) {
  const LocalFrame paris({48 + 50 / 60.0, 2 + 20 / 60.0});
  const Enu calais = paris.to_enu({50.9, 1.8}, HeightEllipsoid{0});
  EXPECT_NEAR(calais.east_m, -37518.6, 0.1);
  EXPECT_NEAR(calais.north_m, 229950, 1);
  EXPECT_NEAR(calais.up_m, -4260.43, 0.01);
  const GeodeticPoint back = paris.to_geodetic({-38e3, 230e3, -4e3});
  EXPECT_NEAR(back.position.lat_deg, 50.9003, 1e-4);
  EXPECT_NEAR(back.height.m, 264.915, 1e-3);
}

TEST(Geodesy, BearingsAreClockwiseFromNorth) {
  const LatLon o{37.41, -122.06};
  EXPECT_NEAR(initial_bearing_deg(o, {37.42, -122.06}), 0.0, 1e-9);
  EXPECT_NEAR(initial_bearing_deg(o, {37.41, -122.05}), 90.0, 0.01);
  EXPECT_NEAR(initial_bearing_deg(o, {37.40, -122.06}), 180.0, 1e-9);
  EXPECT_NEAR(initial_bearing_deg(o, {37.41, -122.07}), 270.0, 0.01);
}

TEST(Geodesy, EnuAxesPointEastAndNorth) {
  const LocalFrame f({37.41, -122.06}, HeightEllipsoid{-20});
  const Enu north = f.to_enu({37.411, -122.06});
  EXPECT_GT(north.north_m, 100);
  EXPECT_NEAR(north.east_m, 0, 1e-6);
  const Enu east = f.to_enu({37.41, -122.059});
  EXPECT_GT(east.east_m, 80);
  EXPECT_NEAR(east.north_m, 0, 0.01);
}

TEST(Geodesy, HeightConversionsNeedWhatTheyNeed) {
  VerticalDatum datum{.geoid_offset_m = -32.0, .home_amsl_m = std::nullopt};
  EXPECT_DOUBLE_EQ(to_amsl(Altitude{10.0, AltitudeReference::ellipsoid}, datum)->m, 42.0);
  EXPECT_FALSE(to_amsl(Altitude{4.0, AltitudeReference::above_home}, datum).has_value());
  EXPECT_FALSE(to_amsl(Altitude{4.0, AltitudeReference::agl}, datum).has_value());
  EXPECT_DOUBLE_EQ(to_amsl(Altitude{4.0, AltitudeReference::agl}, datum, HeightAmsl{9})->m, 13.0);
  datum.home_amsl_m = 11.0;
  EXPECT_DOUBLE_EQ(to_amsl(Altitude{4.0, AltitudeReference::above_home}, datum)->m, 15.0);
  const auto agl = convert(Altitude{0.0, AltitudeReference::ellipsoid}, AltitudeReference::agl,
                           datum, HeightAmsl{2.0});
  ASSERT_TRUE(agl.has_value());
  EXPECT_DOUBLE_EQ(agl->value_m, 30.0);
}

TEST(Geodesy, ParsesAltitudeReferenceSpellings) {
  EXPECT_EQ(parse_altitude_reference("w84"), AltitudeReference::ellipsoid);
  EXPECT_EQ(parse_altitude_reference("AMSL"), AltitudeReference::amsl);
  EXPECT_EQ(parse_altitude_reference("agl"), AltitudeReference::agl);
  EXPECT_EQ(parse_altitude_reference("HOME"), AltitudeReference::above_home);
  EXPECT_FALSE(parse_altitude_reference("FL").has_value());
  for (auto r : {AltitudeReference::amsl, AltitudeReference::agl, AltitudeReference::above_home,
                 AltitudeReference::ellipsoid}) {
    EXPECT_EQ(parse_altitude_reference(to_string(r)), r);
  }
}

RC_GTEST_PROP(Geodesy, EnuRoundTripWithinMillimetre, ()) {
  const double lat0 = *rc::gen::inRange(-80'000, 80'000) / 1000.0;
  const double lon0 = *rc::gen::inRange(-179'000, 179'000) / 1000.0;
  const LocalFrame f({lat0, lon0}, HeightEllipsoid{*rc::gen::inRange(-100, 3000) * 1.0});
  const Enu p{*rc::gen::inRange(-20'000, 20'000) * 0.5, *rc::gen::inRange(-20'000, 20'000) * 0.5,
              *rc::gen::inRange(-500, 500) * 1.0};
  const GeodeticPoint g = f.to_geodetic(p);
  const Enu back = f.to_enu(g.position, g.height);
  RC_ASSERT(std::abs(back.east_m - p.east_m) < 1e-3);
  RC_ASSERT(std::abs(back.north_m - p.north_m) < 1e-3);
  RC_ASSERT(std::abs(back.up_m - p.up_m) < 1e-3);
}

RC_GTEST_PROP(Geodesy, DirectThenInverseRoundTrips, ()) {
  const LatLon from{*rc::gen::inRange(-80'000, 80'000) / 1000.0,
                    *rc::gen::inRange(-179'000, 179'000) / 1000.0};
  const double bearing = *rc::gen::inRange(0, 3599) / 10.0;
  const double distance = *rc::gen::inRange(1, 200'000) * 1.0;
  const LatLon to = geodesic_destination(from, bearing, distance);
  const GeodesicInverse inv = geodesic_inverse(from, to);
  RC_ASSERT(std::abs(inv.distance_m - distance) < 1e-6);
  double diff = std::abs(inv.initial_bearing_deg - bearing);
  diff = std::min(diff, 360.0 - diff);
  RC_ASSERT(diff < 1e-7);
}

RC_GTEST_PROP(Geodesy, HeightConversionsRoundTrip, ()) {
  const VerticalDatum datum{.geoid_offset_m = *rc::gen::inRange(-106, 85) * 1.0,
                            .home_amsl_m = *rc::gen::inRange(-50, 3000) * 1.0};
  const HeightAmsl terrain{*rc::gen::inRange(-50, 3000) * 1.0};
  const Altitude a{*rc::gen::inRange(-1000, 10'000) * 0.25,
                   *rc::gen::element(AltitudeReference::amsl, AltitudeReference::agl,
                                     AltitudeReference::above_home, AltitudeReference::ellipsoid)};
  const auto to = *rc::gen::element(AltitudeReference::amsl, AltitudeReference::agl,
                                    AltitudeReference::above_home, AltitudeReference::ellipsoid);
  const auto there = convert(a, to, datum, terrain);
  RC_ASSERT(there.has_value());
  const auto back = convert(*there, a.reference, datum, terrain);
  RC_ASSERT(back.has_value());
  RC_ASSERT(std::abs(back->value_m - a.value_m) < 1e-9);
}

}  // namespace
}  // namespace haven::core
