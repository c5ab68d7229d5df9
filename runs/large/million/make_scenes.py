"""Writes the three scenes of the cost-against-work table (issue #9): the
same mixture and bed depth in boxes whose area grows with the particle
count, 10^4, 10^5 and 10^6 particles. Run from this folder:
python3 make_scenes.py"""

SCENE = """# {what}
# Spheres of diameter 10 and 14 and turning oblate ellipsoids 16 x 16 x 10
# (15-degree steps), 40 : 30 : 30 by number, in a periodic box of
# {nx} x {ny} x {nz} = {voxels:.3e} voxels; the bed is about 210 layers deep.
seed = 9
rebound = 0.1

[box]
nx = {nx}
ny = {ny}
nz = {nz}

[insertion]
per_event = {per_event}
every = 10
attempts = 20

[stop]
max_steps = 20000
# A deep bed keeps creeping by about 0.05 voxels per 200 steps long after
# it has formed; settled here means slower than 0.1 (see README.md).
settle_tolerance = 0.1

[checkpoint]
every_seconds = 300

[[species]]
name = "sphere10"
shape = "sphere"
diameter = 10
count = {a}

[[species]]
name = "sphere14"
shape = "sphere"
diameter = 14
count = {b}

[[species]]
name = "oblate16x10"
shape = "ellipsoid"
size = [16, 16, 10]
count = {c}
[species.rotation]
step = 15
"""

for n, side, name in [(10_000, 290, "1e4"), (100_000, 917, "1e5"), (1_000_000, 2900, "1e6")]:
    nz = 480
    text = SCENE.format(
        what=f"{n:,} particles: the {name} row of the cost-against-work table.",
        nx=side,
        ny=side,
        nz=nz,
        voxels=side * side * nz,
        per_event=max(1, round(n * 8000 / 1_000_000)),
        a=n * 4 // 10,
        b=n * 3 // 10,
        c=n * 3 // 10,
    )
    with open(f"scene-{name}.toml", "w") as f:
        f.write(text)
