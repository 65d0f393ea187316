#!/usr/bin/python3
"""Writes smallpt's scenes as scene files (docs/SCENES.md): the Cornell box of smallpt.cpp and the
eight scenes of Kevin Beason's extraScenes.txt (sky, nightsky, island, vista, overlap, wada, wada2,
forest).

Only the numbers are taken from smallpt; the expressions that give them (Cen+Vec(0,0,-200),
Vec(1,.9,.8)*1.2e1*1.56*2, R*2*sqrt(2./3.), ...) are written out below and evaluated here, in double
precision and in C++'s order of operations (left to right, one component at a time), so that every
number in the files is the double smallpt computes. Python's repr of a float round-trips exactly,
so the files hold those doubles bit for bit. Run it again after changing a scene:

    pathtracer/scenes/make_smallpt_scenes.py            # rewrites pathtracer/scenes/*.json
"""

import json
import math
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent


class Vec:
    """smallpt's Vec with the operations the scenes use, evaluated as C++ does."""

    def __init__(self, x=0.0, y=0.0, z=0.0):
        self.x, self.y, self.z = float(x), float(y), float(z)

    def __add__(self, o):
        return Vec(self.x + o.x, self.y + o.y, self.z + o.z)

    def __mul__(self, s):
        return Vec(self.x * s, self.y * s, self.z * s)

    def list(self):
        return [self.x, self.y, self.z]


DIFF, SPEC, REFR = "diffuse", "specular", "glass"
sin, cos, sqrt, M_PI = math.sin, math.cos, math.sqrt, math.pi


def S(radius, position, emission, colour, material, name):
    """One sphere, in smallpt's argument order (radius, position, emission, colour, material)."""
    return {"name": name, "radius": float(radius), "position": position.list(),
            "emission": emission.list(), "colour": colour.list(), "material": material}


def cornell():
    # smallpt.cpp's spheres, in its order.
    return [
        S(1e5, Vec(1e5 + 1, 40.8, 81.6), Vec(), Vec(.75, .25, .25), DIFF, "left"),
        S(1e5, Vec(-1e5 + 99, 40.8, 81.6), Vec(), Vec(.25, .25, .75), DIFF, "right"),
        S(1e5, Vec(50, 40.8, 1e5), Vec(), Vec(.75, .75, .75), DIFF, "back"),
        S(1e5, Vec(50, 40.8, -1e5 + 170), Vec(), Vec(), DIFF, "front"),
        S(1e5, Vec(50, 1e5, 81.6), Vec(), Vec(.75, .75, .75), DIFF, "bottom"),
        S(1e5, Vec(50, -1e5 + 81.6, 81.6), Vec(), Vec(.75, .75, .75), DIFF, "top"),
        S(16.5, Vec(27, 16.5, 47), Vec(), Vec(1, 1, 1) * .999, SPEC, "mirror"),
        S(16.5, Vec(73, 16.5, 78), Vec(), Vec(1, 1, 1) * .999, REFR, "glass"),
        S(600, Vec(50, 681.6 - .27, 81.6), Vec(12, 12, 12), Vec(), DIFF, "light"),
    ]


def sky():
    Cen = Vec(50, 40.8, -860)
    return [
        S(1600, Vec(1, 0, 2) * 3000, Vec(1, .9, .8) * 1.2e1 * 1.56 * 2, Vec(), DIFF, "sun"),
        S(1560, Vec(1, 0, 2) * 3500, Vec(1, .5, .05) * 4.8e1 * 1.56 * 2, Vec(), DIFF, "horizon sun2"),
        S(10000, Cen + Vec(0, 0, -200), Vec(0.00063842, 0.02001478, 0.28923243) * 6e-2 * 8,
          Vec(.7, .7, 1) * .25, DIFF, "sky"),
        S(100000, Vec(50, -100000, 0), Vec(), Vec(.3, .3, .3), DIFF, "ground"),
        S(110000, Vec(50, -110048.5, 0), Vec(.9, .5, .05) * 4, Vec(), DIFF, "horizon brightener"),
        S(4e4, Vec(50, -4e4 - 30, -3000), Vec(), Vec(.2, .2, .2), DIFF, "mountains"),
        S(26.5, Vec(22, 26.5, 42), Vec(), Vec(1, 1, 1) * .596, SPEC, "white mirror"),
        S(13, Vec(75, 13, 82), Vec(), Vec(.96, .96, .96) * .96, REFR, "glass"),
        S(22, Vec(87, 22, 24), Vec(), Vec(.6, .6, .6) * .696, REFR, "glass 2"),
    ]


def nightsky():
    return [
        S(2.5e3, Vec(.82, .92, -2) * 1e4, Vec(1, 1, 1) * .8e2, Vec(), DIFF, "moon"),
        S(2.5e4, Vec(50, 0, 0), Vec(0.114, 0.133, 0.212) * 1e-2, Vec(.216, .384, 1) * 0.003, DIFF, "sky"),
        S(5e0, Vec(-.2, 0.16, -1) * 1e4, Vec(1.00, 0.843, 0.698) * 1e2, Vec(), DIFF, "star"),
        S(5e0, Vec(0, 0.18, -1) * 1e4, Vec(1.00, 0.851, 0.710) * 1e2, Vec(), DIFF, "star"),
        S(5e0, Vec(.3, 0.15, -1) * 1e4, Vec(0.671, 0.780, 1.00) * 1e2, Vec(), DIFF, "star"),
        S(3.5e4, Vec(600, -3.5e4 + 1, 300), Vec(), Vec(.6, .8, 1) * .01, REFR, "pool"),
        S(5e4, Vec(-500, -5e4 + 0, 0), Vec(), Vec(1, 1, 1) * .35, DIFF, "hill"),
        S(16.5, Vec(27, 0, 47), Vec(), Vec(1, 1, 1) * .33, DIFF, "hut"),
        S(7, Vec(27 + 8 * sqrt(2), 0, 47 + 8 * sqrt(2)), Vec(), Vec(1, 1, 1) * .33, DIFF, "door"),
        S(500, Vec(-1e3, -300, -3e3), Vec(), Vec(1, 1, 1) * .351, DIFF, "mountain"),
        S(830, Vec(0, -500, -3e3), Vec(), Vec(1, 1, 1) * .354, DIFF, "mountain"),
        S(490, Vec(1e3, -300, -3e3), Vec(), Vec(1, 1, 1) * .352, DIFF, "mountain"),
    ]


def island():
    Cen = Vec(50, -20, -860)
    return [
        S(160, Cen + Vec(0, 600, -500), Vec(1, 1, 1) * 2e2, Vec(), DIFF, "sun"),
        S(800, Cen + Vec(0, -880, -9120), Vec(1, 1, 1) * 2e1, Vec(), DIFF, "horizon"),
        S(10000, Cen + Vec(0, 0, -200), Vec(0.0627, 0.188, 0.569) * 1e0, Vec(1, 1, 1) * .4, DIFF, "sky"),
        S(800, Cen + Vec(0, -720, -200), Vec(), Vec(0.110, 0.898, 1.00) * .996, REFR, "water"),
        S(790, Cen + Vec(0, -720, -200), Vec(), Vec(.4, .3, .04) * .6, DIFF, "earth"),
        S(325, Cen + Vec(0, -255, -50), Vec(), Vec(.4, .3, .04) * .8, DIFF, "island"),
        S(275, Cen + Vec(0, -205, -33), Vec(), Vec(.02, .3, .02) * .75, DIFF, "grass"),
    ]


def vista():
    Cen = Vec(50, -20, -860)
    grey, cloud = Vec(1, 1, 1) * .3, Vec(1, 1, 1) * .8
    return [
        S(8000, Cen + Vec(0, -8000, -900), Vec(1, .4, .1) * 5e-1, Vec(), DIFF, "sun"),
        S(1e4, Cen + Vec(), Vec(0.631, 0.753, 1.00) * 3e-1, Vec(1, 1, 1) * .5, DIFF, "sky"),
        S(150, Cen + Vec(-350, 0, -100), Vec(), grey, DIFF, "mountain"),
        S(200, Cen + Vec(-210, 0, -100), Vec(), grey, DIFF, "mountain"),
        S(145, Cen + Vec(-210, 85, -100), Vec(), Vec(1, 1, 1) * .8, DIFF, "snow"),
        S(150, Cen + Vec(-50, 0, -100), Vec(), grey, DIFF, "mountain"),
        S(150, Cen + Vec(100, 0, -100), Vec(), grey, DIFF, "mountain"),
        S(125, Cen + Vec(250, 0, -100), Vec(), grey, DIFF, "mountain"),
        S(150, Cen + Vec(375, 0, -100), Vec(), grey, DIFF, "mountain"),
        S(2500, Cen + Vec(0, -2400, -500), Vec(), Vec(1, 1, 1) * .1, DIFF, "mountain base"),
        S(8000, Cen + Vec(0, -8000, 200), Vec(), Vec(.2, .2, 1), REFR, "water"),
        S(8000, Cen + Vec(0, -8000, 1100), Vec(), Vec(0, .3, 0), DIFF, "grass"),
        S(8, Cen + Vec(-75, -5, 850), Vec(), Vec(0, .3, 0), DIFF, "bush"),
        S(30, Cen + Vec(0, 23, 825), Vec(), Vec(1, 1, 1) * .996, REFR, "ball"),
        S(30, Cen + Vec(200, 280, -400), Vec(), cloud, DIFF, "cloud"),
        S(37, Cen + Vec(237, 280, -400), Vec(), cloud, DIFF, "cloud"),
        S(28, Cen + Vec(267, 280, -400), Vec(), cloud, DIFF, "cloud"),
        S(40, Cen + Vec(150, 280, -1000), Vec(), cloud, DIFF, "cloud"),
        S(37, Cen + Vec(187, 280, -1000), Vec(), cloud, DIFF, "cloud"),
        S(40, Cen + Vec(600, 280, -1100), Vec(), cloud, DIFF, "cloud"),
        S(37, Cen + Vec(637, 280, -1100), Vec(), cloud, DIFF, "cloud"),
        S(37, Cen + Vec(-800, 280, -1400), Vec(), cloud, DIFF, "cloud"),
        S(37, Cen + Vec(0, 280, -1600), Vec(), cloud, DIFF, "cloud"),
        S(37, Cen + Vec(537, 280, -1800), Vec(), cloud, DIFF, "cloud"),
    ]


def overlap():
    return [
        S(150, Vec(50 + 75, 28, 62), Vec(1, 1, 1) * 0e-3, Vec(1, .9, .8) * .93, REFR, "glass"),
        S(28, Vec(50 + 5, -28, 62), Vec(1, 1, 1) * 1e1, Vec(1, 1, 1) * 0, DIFF, "light"),
        S(300, Vec(50, 28, 62), Vec(1, 1, 1) * 0e-3, Vec(1, 1, 1) * .93, SPEC, "mirror"),
    ]


def wada():
    R = 60.0
    T = 30 * M_PI / 180.
    D = R / cos(T)
    c = Vec(50, 40.8, 62)
    return [
        S(1e5, Vec(50, 100, 0), Vec(1, 1, 1) * 3e0, Vec(), DIFF, "sky"),
        S(1e5, Vec(50, -1e5 - D - R, 0), Vec(), Vec(.1, .1, .1), DIFF, "ground"),
        S(R, c + Vec(cos(T), sin(T), 0) * D, Vec(), Vec(1, .3, .3) * .999, SPEC, "red"),
        S(R, c + Vec(-cos(T), sin(T), 0) * D, Vec(), Vec(.3, 1, .3) * .999, SPEC, "green"),
        S(R, c + Vec(0, -1, 0) * D, Vec(), Vec(.3, .3, 1) * .999, SPEC, "blue"),
        S(R, c + Vec(0, 0, -1) * D, Vec(), Vec(.53, .53, .53) * .999, SPEC, "back"),
        S(R, c + Vec(0, 0, 1) * D, Vec(), Vec(1, 1, 1) * .999, REFR, "front"),
    ]


def wada2():
    R = 120.0
    T = 30 * M_PI / 180.
    D = R / cos(T)
    Z = 62
    C = Vec(0.275, 0.612, 0.949)
    c = Vec(50, 28, Z)
    return [
        S(R, c + Vec(cos(T), sin(T), 0) * D, C * 6e-2, Vec(1, 1, 1) * .996, SPEC, "red"),
        S(R, c + Vec(-cos(T), sin(T), 0) * D, C * 6e-2, Vec(1, 1, 1) * .996, SPEC, "green"),
        S(R, c + Vec(0, -1, 0) * D, C * 6e-2, Vec(1, 1, 1) * .996, SPEC, "blue"),
        S(R, c + Vec(0, 0, -1) * R * 2 * sqrt(2. / 3.), C * 0e-2, Vec(1, 1, 1) * .996, SPEC, "back"),
        S(2 * 2 * R * 2 * sqrt(2. / 3.) - R * 2 * sqrt(2. / 3.) / 3.,
          c + Vec(0, 0, -R * 2 * sqrt(2. / 3.) / 3.), Vec(1, 1, 1) * 0, Vec(1, 1, 1) * .5, SPEC, "front"),
    ]


def forest():
    tc = Vec(0.0588, 0.361, 0.0941)
    sc = Vec(1, 1, 1) * .7
    mirror = Vec(1, 1, 1) * .99
    return [
        S(1e5, Vec(50, 1e5 + 130, 0), Vec(1, 1, 1) * 1.3, Vec(), DIFF, "light"),
        S(1e2, Vec(50, -1e2 + 2, 47), Vec(), Vec(1, 1, 1) * .7, DIFF, "ground"),
        S(1e4, Vec(50, -30, 300) + Vec(-sin(50 * M_PI / 180), 0, cos(50 * M_PI / 180)) * 1e4, Vec(), mirror,
          SPEC, "mirror left"),
        S(1e4, Vec(50, -30, 300) + Vec(sin(50 * M_PI / 180), 0, cos(50 * M_PI / 180)) * 1e4, Vec(), mirror,
          SPEC, "mirror right"),
        S(1e4, Vec(50, -30, -50) + Vec(-sin(30 * M_PI / 180), 0, -cos(30 * M_PI / 180)) * 1e4, Vec(), mirror,
          SPEC, "mirror front left"),
        S(1e4, Vec(50, -30, -50) + Vec(sin(30 * M_PI / 180), 0, -cos(30 * M_PI / 180)) * 1e4, Vec(), mirror,
          SPEC, "mirror front right"),
        S(4, Vec(50, 6 * .6, 47), Vec(), Vec(.13, .066, .033), DIFF, "trunk"),
        S(16, Vec(50, 6 * 2 + 16 * .6, 47), Vec(), tc, DIFF, "tree"),
        S(11, Vec(50, 6 * 2 + 16 * .6 * 2 + 11 * .6, 47), Vec(), tc, DIFF, "tree"),
        S(7, Vec(50, 6 * 2 + 16 * .6 * 2 + 11 * .6 * 2 + 7 * .6, 47), Vec(), tc, DIFF, "tree"),
        S(15.5, Vec(50, 1.8 + 6 * 2 + 16 * .6, 47), Vec(), sc, DIFF, "snow"),
        S(10.5, Vec(50, 1.8 + 6 * 2 + 16 * .6 * 2 + 11 * .6, 47), Vec(), sc, DIFF, "snow"),
        S(6.5, Vec(50, 1.8 + 6 * 2 + 16 * .6 * 2 + 11 * .6 * 2 + 7 * .6, 47), Vec(), sc, DIFF, "snow"),
    ]


# smallpt's camera: cam(Vec(50,52,295.6), Vec(0,-0.042612,-1).norm()), film half-height .5135.
# extraScenes.txt gives sphere tables only, no cameras, so every scene is seen through this one.
CAMERA = {"position": [50.0, 52.0, 295.6], "direction": [0.0, -0.042612, -1.0], "film_scale": 0.5135}

SCENES = {
    "cornell": (cornell, "smallpt's Cornell box (smallpt.cpp), the renderer's built-in default."),
    "sky": (sky, "smallpt extraScenes.txt 'sky': a sunset over a plain, after Picogen."),
    "nightsky": (nightsky, "smallpt extraScenes.txt 'nightsky': a hut under the moon and three stars."),
    "island": (island, "smallpt extraScenes.txt 'island': an island in the sea under a small sun."),
    "vista": (vista, "smallpt extraScenes.txt 'vista': mountains, clouds and a glass ball by the water."),
    "overlap": (overlap, "smallpt extraScenes.txt 'overlap': a light and a glass ball inside a mirror ball."),
    "wada": (wada, "smallpt extraScenes.txt 'wada': five mirror and glass balls under a bright sky."),
    "wada2": (wada2, "smallpt extraScenes.txt 'wada2': glowing mirror balls inside a mirror ball."),
    "forest": (forest, "smallpt extraScenes.txt 'forest': a snowy tree between four huge mirrors."),
}


def number(x):
    # repr is the shortest text that reads back as the same double; whole numbers lose their ".0".
    text = repr(float(x))
    return text[:-2] if text.endswith(".0") else text


def dump(value):
    if isinstance(value, float):
        return number(value)
    if isinstance(value, list):
        return "[" + ", ".join(dump(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(json.dumps(k) + ": " + dump(v) for k, v in value.items()) + "}"
    return json.dumps(value)


def scene_text(description, spheres):
    # One sphere a line, like smallpt's table.
    lines = ["{", '  "description": ' + json.dumps(description) + ",", '  "camera": ' + dump(CAMERA) + ",",
             '  "spheres": [']
    lines += ["    " + dump(s) + ("," if i + 1 < len(spheres) else "") for i, s in enumerate(spheres)]
    lines += ["  ]", "}"]
    return "\n".join(lines) + "\n"


def main():
    out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else HERE
    for name, (make, description) in SCENES.items():
        text = scene_text(description, make())
        json.loads(text)  # well-formed
        (out / (name + ".json")).write_text(text)
        print(out / (name + ".json"))


if __name__ == "__main__":
    main()
