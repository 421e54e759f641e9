#!/usr/bin/env python3
"""Writes traces/lidar_stuck.csv: a recorded-style 1 Hz trace of the S1000 survey (paper,
Section 6) in which the LIDAR altimeter freezes at t = 120 s and the Decision Maker later flies
the Altitude Check (climb 4 m, hold 2 s, come back; 10 s with ad_active_altitude_check on).

Deterministic: a fixed seed, so the same file comes out every time. Run from anywhere:
    python3 examples/s1000/make_trace.py
"""
import os
import random

SEED = 20261213
DURATION_S = 200
SURVEY_ALT_M = 4.0
LIDAR_STUCK_AT_S = 120
# The frozen LIDAR repeats the return it took off a ~2 m bush just before it froze.
LIDAR_FROZEN_READING_M = 2.05
CHECK_START_S = 135          # the procedure signal is on for steps 135..144
CHECK_DURATION_S = 10
CLIMB_M = 4.0
CLIMB_RATE_MPS = 1.0
HOLD_S = 2
GPS_DROPOUT_S = 50           # one missing GPS sample (held by the monitor's staleness limit)
TURNS_S = [40, 80, 160]      # survey turns: the heading command changes


def true_alt_m(t):
    """Altitude above the take-off point, metres."""
    if t < 8:
        return SURVEY_ALT_M * t / 8.0
    c = t - (CHECK_START_S + 1)  # the climb starts one step after the procedure begins
    climb_s = CLIMB_M / CLIMB_RATE_MPS
    if 0 <= c < climb_s:
        return SURVEY_ALT_M + CLIMB_RATE_MPS * c
    if climb_s <= c < climb_s + HOLD_S:
        return SURVEY_ALT_M + CLIMB_M
    if climb_s + HOLD_S <= c < 2 * climb_s + HOLD_S:
        return SURVEY_ALT_M + CLIMB_M - CLIMB_RATE_MPS * (c - climb_s - HOLD_S)
    return SURVEY_ALT_M


def main():
    rng = random.Random(SEED)
    here = os.path.dirname(os.path.abspath(__file__))
    out_path = os.path.join(here, "traces", "lidar_stuck.csv")
    rows = ["t_s,alt_baro_m,alt_gps_m,alt_lidar_m,mode_auto,hdg_achieved,hdg_changed,"
            "ad_active_altitude_check,gps_fix"]
    baro_bias_m = 0.0
    for t in range(DURATION_S + 1):
        alt = true_alt_m(t)
        baro_bias_m += rng.gauss(0.0, 0.01)           # slow barometric wander
        baro = alt + baro_bias_m + rng.gauss(0.0, 0.12)
        gps = alt + rng.gauss(0.0, 0.25)
        if t < LIDAR_STUCK_AT_S:
            lidar = max(0.0, alt + rng.gauss(0.0, 0.03))
            lidar_cell = f"{lidar:.2f}"
        else:
            lidar_cell = f"{LIDAR_FROZEN_READING_M:.2f}"
        gps_cell = "" if t == GPS_DROPOUT_S else f"{gps:.2f}"
        changed = 1 if t in TURNS_S else 0
        # after a heading change the aircraft needs two seconds to settle on the new heading
        settling = any(0 <= t - s < 2 for s in TURNS_S)
        achieved = 0 if settling else 1
        active = 1 if CHECK_START_S <= t < CHECK_START_S + CHECK_DURATION_S else 0
        # The receiver keeps its fix; a missing GPS message leaves its fix flag missing too.
        fix_cell = "" if t == GPS_DROPOUT_S else "1"
        rows.append(f"{t},{baro:.2f},{gps_cell},{lidar_cell},1,{achieved},{changed},{active},"
                    f"{fix_cell}")
    os.makedirs(os.path.dirname(out_path), exist_ok=True)
    with open(out_path, "w", encoding="utf-8") as f:
        f.write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
