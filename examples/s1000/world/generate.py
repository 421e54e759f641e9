#!/usr/bin/env python3
"""Writes the S1000 case-study world (paper Section 6) from its layout in local metres.

The layout is defined here in East/North metres from the home point; positions are converted to
WGS-84 with a local tangent-plane approximation (error < 1 cm over this 1 km field, far below
the metres that matter). Run from anywhere: it writes next to itself and to ../mission.plan.
Outputs are deterministic (same layout, same bytes).
"""
import json
import math
import os

HOME = (37.41220, -122.05560)  # open field east of the NASA Ames campus, south of Moffett Field
HOME_AMSL = 10.0               # ground elevation, m AMSL (flat terrain)
GEOID = -32.4                  # EGM96 undulation N at Moffett Field: h_W84 = H_AMSL + N

A = 6378137.0
F = 1 / 298.257223563
E2 = F * (2 - F)
_lat0 = math.radians(HOME[0])
_M = A * (1 - E2) / (1 - E2 * math.sin(_lat0) ** 2) ** 1.5   # meridian radius
_N = A / math.sqrt(1 - E2 * math.sin(_lat0) ** 2)           # prime-vertical radius


def ll(e, n):
    lat = HOME[0] + math.degrees(n / _M)
    lon = HOME[1] + math.degrees(e / (_N * math.cos(_lat0)))
    return round(lat, 8), round(lon, 8)


def lonlat(e, n):
    lat, lon = ll(e, n)
    return [lon, lat]


def rect(x0, y0, x1, y1):
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def polygon(points):
    ring = [lonlat(*p) for p in points]
    return {"type": "Polygon", "coordinates": [ring + [ring[0]]]}


def feature(geometry, **props):
    return {"type": "Feature", "geometry": geometry, "properties": props}


def point(e, n):
    return {"type": "Point", "coordinates": lonlat(e, n)}


# --- the layout (metres east, north of home) ----------------------------------------------
FIELD = rect(-450, -250, 650, 450)                    # keep-in: the test field
BLUE = rect(-40, -30, 140, 120)                       # own operating volume
YELLOW = rect(-480, 130, -60, 200)                    # other aircraft 1: south of the NW pad
ORANGE = [(-100, 190), (40, 190), (40, 380), (-480, 380), (-480, 320), (-100, 320)]  # aircraft 2: east and north of it
WEST_NOFLY = rect(-560, -300, -430, 500)              # the highway edge of the field
HANGAR_NOFLY = rect(170, -40, 260, 180)               # between the survey and the east pad
FENCE = rect(-500, -75, 700, -60)                     # the exclusion fence across the field
ACROSS_EAST_ROUTE = rect(300, 40, 340, 260)           # counterfactual: reserved mid-flight
SURVEY = [(0, 0), (100, 0), (100, 20), (0, 20), (0, 40), (100, 40), (100, 60), (0, 60),
          (0, 80), (100, 80)]                         # boustrophedon, W1..W10
AD_ALLOWED = {3, 5, 7, 9}                             # waypoints where the 4 m climb may be flown
PADS = {
    "SOUTH": ((50, -150), [[(50, 40), (50, -150)]]),  # stored route straight over the fence
    "NORTHWEST": ((-180, 260), [[(0, 100), (-180, 260)]]),  # stored route through YELLOW
    "EAST": ((420, 60), [[(150, 110), (165, 190), (265, 190), (420, 60)]]),  # around the hangar
}
SURVEY_AGL = 4.0
SURVEY_SPEED = 3.0
CRUISE = 5.0
ROUTE_AGL = 15.0  # emergency routes fly above the 9.144 m minimum that applies without LIDAR
OTHERS_TOP_AGL = 122.0  # 400 ft: the small-UAS ceiling; nobody flies over the others' volumes


def field_geojson():
    feats = [
        feature(polygon(FIELD), kind="geofence_include", id="field", name="test field boundary"),
        feature(polygon(BLUE), kind="own_operating", id="blue", name="own operating volume",
                owner="S1000", uomDimensions="M", lowerLimit=0, lowerVerticalReference="AGL",
                upperLimit=40, upperVerticalReference="AGL"),
        feature(polygon(WEST_NOFLY), kind="no_fly", id="nofly-west", name="highway edge",
                restriction="PROHIBITED", uomDimensions="M", lowerLimit=0,
                lowerVerticalReference="AGL"),
        feature(polygon(HANGAR_NOFLY), kind="no_fly", id="nofly-hangar", name="hangar apron",
                restriction="PROHIBITED", uomDimensions="M", lowerLimit=0,
                lowerVerticalReference="AGL"),
    ]
    for i, (e, n) in enumerate(SURVEY, start=1):
        feats.append(feature(point(e, n), kind="waypoint", name=f"W{i}", altitude=SURVEY_AGL,
                             altitudeReference="AGL"))
    for pad, ((e, n), routes) in PADS.items():
        feats.append(feature(point(e, n), kind="landing_site", id=pad, name=f"helipad {pad}",
                             siteKind="helipad", elevation=HOME_AMSL, open=True,
                             routes=[{"name": f"{pad}-stored", "altitudeReference": "AGL",
                                      "coordinates": [lonlat(x, y) + [ROUTE_AGL] for x, y in r]}
                                     for r in routes]))
    return {"type": "FeatureCollection",
            "haven": {"name": "s1000-ames", "origin": [HOME[1], HOME[0]], "geoidOffset": GEOID,
                      "homeAmsl": HOME_AMSL, "terrainElevation": HOME_AMSL},
            "features": feats}


def fence_geojson():
    return {"type": "FeatureCollection", "features": [
        feature(polygon(FENCE), kind="geofence_exclude", id="fence", name="south fence",
                requiresFunction="precision_altitude")]}


def vertices(points):
    return [{"lat": ll(*p)[0], "lng": ll(*p)[1]} for p in points]


def intent(uuid, manager, points):
    return {"operational_intent": {
        "reference": {"id": uuid, "manager": manager, "uss_availability": "Normal",
                      "version": 1, "state": "Activated",
                      "uss_base_url": f"https://{manager}.example",
                      "subscription_id": "00000000-0000-4000-8000-000000000000"},
        "details": {"priority": 0, "off_nominal_volumes": [], "volumes": [
            {"volume": {"outline_polygon": {"vertices": vertices(points)},
                        "altitude_lower": {"value": round(HOME_AMSL + GEOID, 3),
                                           "reference": "W84", "units": "M"},
                        "altitude_upper": {"value": round(HOME_AMSL + OTHERS_TOP_AGL + GEOID, 3),
                                           "reference": "W84", "units": "M"}}}]}}}


def others_f3548():
    return [intent("6f1c1e0a-3b7d-4c55-9a2e-1d8f00a0c001", "yellow", YELLOW),
            intent("6f1c1e0a-3b7d-4c55-9a2e-1d8f00a0c002", "orange", ORANGE)]


def across_east_route_f3548():
    """Counterfactual: a volume UTM reserves during the flight across the east pad's approach."""
    return [intent("6f1c1e0a-3b7d-4c55-9a2e-1d8f00a0c003", "green", ACROSS_EAST_ROUTE)]


def mission_plan():
    items = [{"type": "SimpleItem", "command": 178, "frame": 2, "autoContinue": True,
              "doJumpId": 1, "params": [1, SURVEY_SPEED, -1, 0, 0, 0, 0]}]
    for i, (e, n) in enumerate(SURVEY, start=1):
        lat, lon = ll(e, n)
        # The leg into W1 is the transit to the survey; every later leg is a survey leg.
        tags = ["no_skip"] + (["survey"] if i > 1 else []) + (["ad_allowed"] if i in AD_ALLOWED else [])
        items.append({"type": "SimpleItem", "command": 16, "frame": 10, "autoContinue": True,
                      "doJumpId": i + 1, "params": [0, 0, 0, None, lat, lon, SURVEY_AGL],
                      "AltitudeMode": 4, "Altitude": SURVEY_AGL, "AMSLAltAboveTerrain": None,
                      "haven": {"name": f"W{i}", "tags": sorted(tags), "value": 1}})
    return {"fileType": "Plan", "version": 1, "groundStation": "haven",
            "mission": {"version": 2, "firmwareType": 3, "vehicleType": 14,
                        "cruiseSpeed": CRUISE, "hoverSpeed": CRUISE, "globalPlanAltitudeMode": 1,
                        "plannedHomePosition": [HOME[0], HOME[1], HOME_AMSL], "items": items,
                        "haven": {"name": "survey", "allow_shortcuts": False,
                                  "cruise_speed_mps": CRUISE,
                                  "survey_functions": ["precision_altitude"]}},
            "geoFence": {"version": 2, "circles": [], "polygons": []},
            "rallyPoints": {"version": 2, "points": []}}


def write(path, data):
    with open(path, "w") as f:
        json.dump(data, f, indent=2)
        f.write("\n")


here = os.path.dirname(os.path.abspath(__file__))
write(os.path.join(here, "field.geojson"), field_geojson())
write(os.path.join(here, "fence.geojson"), fence_geojson())
write(os.path.join(here, "others.f3548.json"), others_f3548())
write(os.path.join(here, "..", "mission.plan"), mission_plan())
write(os.path.join(here, "..", "counterfactuals", "across-east-route.f3548.json"),
      across_east_route_f3548())
