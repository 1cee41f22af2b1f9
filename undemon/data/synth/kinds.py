"""Object classes of the synthetic street (``Scene.kind`` values) and material parameter slots."""

from __future__ import annotations

__all__ = ["SKY", "GROUND", "BUILDING", "CAR", "CABIN", "POLE", "TRUNK", "CROWN", "BOX", "WALL", "WHEEL", "HEDGE",
           "SIGN", "ROOF", "AWNING", "SIGNAL", "PERSON", "BRIDGE", "RAIL", "N_PARAMS", "PHOTO", "PHOTO_SIZE", "PHOTO_V",
           "PHOTO_MODE", "SOLID_KINDS"]

SKY, GROUND, BUILDING, CAR, CABIN, POLE, TRUNK, CROWN, BOX, WALL = -1, 0, 1, 2, 3, 4, 5, 6, 7, 8
WHEEL, HEDGE, SIGN, ROOF = 9, 10, 11, 12
# shop awnings, traffic-light heads, people, bridges, guard rails
AWNING, SIGNAL, PERSON, BRIDGE, RAIL = 13, 14, 15, 16, 17
SOLID_KINDS = (BUILDING, CAR, CABIN, POLE, TRUNK, CROWN, BOX, WALL, WHEEL, HEDGE, SIGN, ROOF, AWNING, SIGNAL, PERSON,
               BRIDGE, RAIL)

N_PARAMS = 16  # material parameters a prism: buildings see street_parts._facade_params; others r, g, b, texture offset
PHOTO, PHOTO_SIZE = 12, 13  # parameter slots: photographic texture index (-1 = none), its size in metres
PHOTO_V = 14      # offset of the photo's vertical texture coordinate, metres (a random crop)
PHOTO_MODE = 15   # 0: the photo's colours, tinted; 1: its luminance only, as detail on the material colour
