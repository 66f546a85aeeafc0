"""Draws worlds/maps/office.pgm, a small SLAM-style occupancy grid (0.05 m cells) of a made-up office floor.

    python worlds/maps/draw_office.py        # then: python -m sfw_rl.worlds import-map worlds/maps/office.yaml ...

Layout (x east, y north, metres; map origin at the lower-left pixel): a 12 x 9 m floor inside 0.15 m walls,
an east-west corridor (y 3.6-6.0) with two rooms to the south (1.6 m doors), an open lab to the north with
a desk block, a pillar, a chamfered corner and a closed store room the scan never saw (unknown), unknown
space around the building, and a few clutter pixels. Deterministic: no randomness.
"""

from pathlib import Path

import numpy as np
from PIL import Image

RES = 0.05
MARGIN = 0.5  # unknown border around the building, metres
W, H = 12.0, 9.0
FREE, OCC, UNKNOWN = 254, 0, 205


def main() -> None:
    nx, ny = int(round((W + 2 * MARGIN) / RES)), int(round((H + 2 * MARGIN) / RES))
    img = np.full((ny, nx), UNKNOWN, dtype=np.uint8)
    xs = (np.arange(nx) + 0.5) * RES - MARGIN
    ys = (np.arange(ny) + 0.5) * RES - MARGIN
    x, y = np.meshgrid(xs, ys[::-1])  # row 0 = top of the image = largest y

    def box(x0, y0, x1, y1, value):
        img[(x >= x0) & (x < x1) & (y >= y0) & (y < y1)] = value

    t = 0.15  # wall thickness
    box(-t, -t, W + t, H + t, OCC)
    box(0, 0, W, H, FREE)
    # corridor walls, with doors into the south rooms and an opening to the lab
    box(0, 3.6 - t, W, 3.6, OCC)
    box(1.8, 3.6 - t, 3.4, 3.6, FREE)  # door, room A
    box(8.2, 3.6 - t, 9.8, 3.6, FREE)  # door, room B
    box(6.0 - t / 2, 0, 6.0 + t / 2, 3.6, OCC)  # wall between the rooms
    box(0, 6.0, 4.0, 6.0 + t, OCC)  # lab wall, west part; the lab opens onto the corridor from x 4 to 9.5
    box(9.5, 6.0, W, 6.0 + t, OCC)
    # store room in the north-east corner, never scanned inside
    box(10.0, 7.0, W, H, OCC)
    box(10.0 + t, 7.0 + t, W, H, UNKNOWN)
    # chamfered north-west corner of the lab (a diagonal wall)
    rows, cols = np.indices(img.shape)
    k = (rows - round(MARGIN / RES)) + (cols - round(MARGIN / RES))  # pixel steps from the inner corner
    inside = (rows >= round(MARGIN / RES) - 3) & (cols >= round(MARGIN / RES) - 3)
    img[inside & (k < 30)] = OCC  # a 45-degree wall 1.5 m from the corner, 3 pixels thick
    img[inside & (k < 26) & (x > 0) & (y < H)] = UNKNOWN
    # desk block and pillar in the lab, a cabinet in room A
    box(5.0, 7.4, 7.0, 8.2, OCC)
    img[(x - 8.5) ** 2 + (y - 7.6) ** 2 < 0.25**2] = OCC
    box(0.0, 0.0, 1.2, 0.6, OCC)
    # clutter: a few single occupied pixels (chair legs) in room B
    for cx, cy in ((7.025, 1.025), (7.425, 1.025), (7.025, 1.425), (7.425, 1.425)):
        img[(np.abs(x - cx) < RES / 2) & (np.abs(y - cy) < RES / 2)] = OCC
    out = Path(__file__).with_name("office.pgm")
    Image.fromarray(img).save(out)
    print(out, img.shape)


if __name__ == "__main__":
    main()
