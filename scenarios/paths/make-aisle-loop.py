"""Writes aisle-loop.csv: the waypoints (x_m, y_m) of a loop around a 12 m x 3 m rack, from
(0, 0) along +x, turning left through four 90-degree corners rounded to a radius of 1 m and
back to (0, 0) along the first aisle (so that it starts and stops on a straight), a waypoint
every 0.5 m on the straights and every 15 degrees on the arcs. Standard library only.

usage: python3 make-aisle-loop.py > aisle-loop.csv
"""
import math

LENGTH_M, WIDTH_M, RADIUS_M = 12.0, 3.0, 1.0
STEP_M, ARC_STEP_DEG = 0.5, 15


def straight(start, direction, length):
    n = round(length / STEP_M)
    return [(start[0] + direction[0] * length * k / n, start[1] + direction[1] * length * k / n)
            for k in range(n)]


def arc(center, start_deg):
    return [(center[0] + RADIUS_M * math.cos(math.radians(start_deg + a)),
             center[1] + RADIUS_M * math.sin(math.radians(start_deg + a)))
            for a in range(0, 90, ARC_STEP_DEG)]


L, W, R = LENGTH_M, WIDTH_M, RADIUS_M
X0 = -3.0  # where the aisle begins: the loop starts and ends 3 m into it
points = (straight((0, 0), (1, 0), L + X0) + arc((L + X0, R), -90)
          + straight((L + X0 + R, R), (0, 1), W) + arc((L + X0, R + W), 0)
          + straight((L + X0, 2 * R + W), (-1, 0), L) + arc((X0, R + W), 90)
          + straight((X0 - R, R + W), (0, -1), W) + arc((X0, R), 180)
          + straight((X0, 0), (1, 0), -X0) + [(0.0, 0.0)])
print("x_m,y_m")
for x, y in points:
    print(f"{x + 0.0:.6f},{y + 0.0:.6f}")
