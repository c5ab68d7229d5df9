#!/usr/bin/env python3
"""Accuracy and its cost in time (issue #7), driven through the voxpack CLI.

Run by study.sh (which builds voxpack first). Modes:
  study.py             the full study: scenes into scenes/, runs into out/accuracy/,
                       extracted results into results/, plots into plots/, and the
                       tables of README.md (between <!-- table:NAME --> markers)
  study.py --quick     the same on a small setting, everything under out/accuracy-quick/
                       (README.md untouched)
  study.py --analyse   tables and plots again from results/, without running anything

What is run (full study; --quick shrinks counts and seeds):
  spheres   monodisperse spheres, d = 6, 8, 12, 16, 24, 32 voxels, 3000 each, box
            12d x 12d x 26d (periodic x, y), 4 particles every d/2 steps, settle window
            25d steps and tolerance d/160 voxels (the same scene in units of d), seeds 1-3
  rotation  an ellipsoid 16 x 8 x 8 (long axis x: all three angles turn), 1500 in a
            periodic 96 x 96 x 224 box, random entry orientation, free turning, at
            steps 15, 10, 5, 2 degrees:
              A  max_change = step (the default), seeds 1-2, plus the same ellipsoid
                 without rotation as the baseline
              B  max_change = 30 degrees at every step (the same turning amplitude), seed 1
              C  the same ellipsoid with its long axis along z (8 x 8 x 16), which
                 voxpack turns with two angles only, max_change = step, seed 1
  freefall  600 of each ellipsoid (8 x 8 x 16 and 16 x 8 x 8), random entry, 15 degree
            lattice, falling 2500 steps through an empty 160 x 160 x 3000 box: the
            orientation statistics of the rotation rule alone
Every run is `voxpack run SCENE --out DIR -j1 --quiet` under /usr/bin/time.
"""

import csv
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
BUILT = os.path.join(ROOT, "target", "release", "voxpack")

DIAMETERS = [6, 8, 12, 16, 24, 32]
STEPS = [15, 10, 5, 2]


def config(mode):
    if mode == "quick":
        base = os.path.join(ROOT, "out", "accuracy-quick")
        return dict(
            mode=mode,
            runs=os.path.join(base, "runs"),
            scenes=os.path.join(base, "scenes"),
            results=os.path.join(base, "results"),
            plots=os.path.join(base, "plots"),
            readme=None,
            n_spheres=400,
            sphere_box=(6, 16),
            sphere_seeds=[1],
            n_ell=400,
            ell_box=(64, 64, 200),
            seeds_a=[1],
            seeds_b=[1],
            seeds_c=[1],
            n_freefall=300,
            so3_samples=20000,
            axis_samples=2000,
        )
    return dict(
        mode=mode,
        runs=os.path.join(ROOT, "out", "accuracy"),
        scenes=os.path.join(HERE, "scenes"),
        results=os.path.join(HERE, "results"),
        plots=os.path.join(HERE, "plots"),
        readme=os.path.join(HERE, "README.md"),
        n_spheres=3000,
        sphere_box=(12, 26),
        sphere_seeds=[1, 2, 3],
        n_ell=1500,
        ell_box=(96, 96, 224),
        seeds_a=[1, 2],
        seeds_b=[1],
        seeds_c=[1],
        n_freefall=600,
        so3_samples=200000,
        axis_samples=10000,
    )


# --------------------------------------------------------------------------
# Scenes


def sphere_scene(d, n, box=(12, 26)):
    side, height = box
    return f"""# Accuracy study (runs/accuracy/study.py): monodisperse spheres of diameter {d},
# the same scene in units of d at every diameter: box {side}d x {side}d x {height}d,
# 4 particles every d/2 steps, settle window 25d steps, tolerance d/160 voxels.
seed = 1
rebound = 0.1

[box]
nx = {side * d}
ny = {side * d}
nz = {height * d}
x = "periodic"
y = "periodic"

[insertion]
per_event = 4
every = {d // 2}

[stop]
max_steps = {2000 * d}
settle_window = {25 * d}
settle_tolerance = {d / 160}

[checkpoint]
every_seconds = 0

[[species]]
name = "sphere{d}"
shape = "sphere"
diameter = {d}
count = {n}
"""


def ellipsoid_scene(size, n, box, step=None, max_change=None):
    rot = ""
    if step is not None:
        rot = f"\n[species.rotation]\nstep = {step}\n"
        if max_change is not None:
            rot += f"max_change = {max_change}\n"
        rot += 'initial = "random"\n'
    what = "without rotation" if step is None else (
        f"turning freely on a {step} degree lattice, at most "
        f"{max_change if max_change is not None else step} degrees per angle and step")
    return f"""# Accuracy study (runs/accuracy/study.py): ellipsoids {size[0]} x {size[1]} x {size[2]}
# {what}.
seed = 1
rebound = 0.1

[box]
nx = {box[0]}
ny = {box[1]}
nz = {box[2]}
x = "periodic"
y = "periodic"

[insertion]
per_event = 2
every = 4

[checkpoint]
every_seconds = 0

[[species]]
name = "ellipsoid"
shape = "ellipsoid"
size = [{size[0]}, {size[1]}, {size[2]}]
count = {n}
{rot}"""


def freefall_scene(size, n):
    return f"""# Accuracy study (runs/accuracy/study.py): ellipsoids {size[0]} x {size[1]} x {size[2]} entering at
# uniformly random orientations and turning freely (15 degree lattice) while they
# fall through a tall, empty box for 2500 steps: none reaches the floor, so the
# orientations at the end are those of the rotation rule alone.
seed = 5
rebound = 0.1

[box]
nx = 160
ny = 160
nz = 3000
x = "periodic"
y = "periodic"

[insertion]
per_event = 100
every = 5

[stop]
max_steps = 2500

[checkpoint]
every_seconds = 0

[[species]]
name = "ellipsoid"
shape = "ellipsoid"
size = [{size[0]}, {size[1]}, {size[2]}]
count = {n}

[species.rotation]
step = 15
initial = "random"
"""


def plan(cfg):
    """Every run: (name, kind, scene file, scene text, seed, params)."""
    runs = []
    for d in DIAMETERS:
        scene = f"sphere-d{d:02d}.toml"
        for seed in cfg["sphere_seeds"]:
            runs.append(dict(name=f"sphere-d{d:02d}-s{seed}", kind="sphere", scene=scene,
                             text=sphere_scene(d, cfg["n_spheres"], cfg["sphere_box"]), seed=seed, d=d))
    long_x, long_z = (16, 8, 8), (8, 8, 16)
    n, box = cfg["n_ell"], cfg["ell_box"]
    for seed in cfg["seeds_a"]:
        runs.append(dict(name=f"ell-fixed-s{seed}", kind="rotation", series="fixed",
                         scene="ellipsoid-16x8x8-fixed.toml",
                         text=ellipsoid_scene(long_x, n, box), seed=seed, step=0, max_change=0,
                         shape="16x8x8"))
    for series, size, mc, seeds in (("A", long_x, None, cfg["seeds_a"]),
                                    ("B", long_x, 30, cfg["seeds_b"]),
                                    ("C", long_z, None, cfg["seeds_c"])):
        for step in STEPS:
            tag = f"{size[0]}x{size[1]}x{size[2]}-step{step:02d}" + ("" if mc is None else f"-change{mc}")
            for seed in seeds:
                runs.append(dict(name=f"ell-{series}-step{step:02d}-s{seed}", kind="rotation",
                                 series=series, scene=f"ellipsoid-{tag}.toml",
                                 text=ellipsoid_scene(size, n, box, step, mc), seed=seed,
                                 step=step, max_change=mc if mc is not None else step,
                                 shape=f"{size[0]}x{size[1]}x{size[2]}"))
    for size in (long_z, long_x):
        tag = f"{size[0]}x{size[1]}x{size[2]}"
        runs.append(dict(name=f"freefall-{tag}", kind="freefall", scene=f"freefall-{tag}.toml",
                         text=freefall_scene(size, cfg["n_freefall"]), seed=5, shape=tag))
    return runs


# --------------------------------------------------------------------------
# Running


def machine_info(binary):
    def sh(cmd):
        try:
            return subprocess.run(cmd, shell=True, capture_output=True, text=True, cwd=ROOT).stdout.strip()
        except OSError:
            return ""
    cpu = ""
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    flags = ""
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("flags"):
                fl = line.split(":", 1)[1].split()
                flags = " ".join(x for x in ("avx2", "avx512f", "bmi2") if x in fl)
                break
    return dict(
        date=time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        nproc=sh("nproc"),
        cpu=cpu,
        cpu_flags=flags,
        mem=sh("free -g | awk '/Mem:/ {print $2\" GiB\"}'"),
        kernel=platform.release(),
        rustc=sh("rustc --version"),
        python=platform.python_version(),
        numpy=np.__version__,
        commit=sh("git rev-parse --short HEAD"),
        dirty=sh("git status --short -- src Cargo.toml Cargo.lock | tr '\\n' ' '"),
        binary_sha256=sh(f"sha256sum {binary} | cut -c1-16"),
        loadavg_start=" ".join(f"{x:.2f}" for x in os.getloadavg()),
    )


def run_one(binary, cfg, r):
    scene_path = os.path.join(cfg["scenes"], r["scene"])
    out = os.path.join(cfg["runs"], r["name"])
    if os.path.exists(out):
        shutil.rmtree(out)
    tfile = out + ".time"
    load = os.getloadavg()[0]
    cmd = ["/usr/bin/time", "-f", "%e %M", "-o", tfile, binary, "run", scene_path,
           "--out", out, "--seed", str(r["seed"]), "-j1", "--quiet"]
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stdout}\n{p.stderr}")
    with open(tfile) as f:
        elapsed, rss = f.read().split()[-2:]
    os.remove(tfile)
    print(f"  {r['name']:24s} {time.time() - t0:7.1f} s  ({p.stdout.strip().splitlines()[0][:90]})",
          flush=True)
    return out, dict(process_seconds=float(elapsed), peak_rss_kib=int(rss), loadavg_1min=round(load, 2))


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def sphere_row(r, out, timing):
    s = json.load(open(os.path.join(out, "summary.json")))
    d = r["d"]
    sp = s["species"][0]
    bulk = s["bed"]["bulk"]
    nominal = math.pi * d ** 3 / 6
    parts = read_csv(os.path.join(out, "particles.csv"))
    pstats = read_csv(os.path.join(out, "particle_stats.csv"))
    # Centroids inside the bulk region (half-open bounds), checked against voxpack's own flag.
    lo = [bulk["x"][0], bulk["y"][0], bulk["z"][0]]
    hi = [bulk["x"][1], bulk["y"][1], bulk["z"][1]]
    mine = sum(all(lo[a] <= float(p[k]) < hi[a] for a, k in enumerate(("cx", "cy", "cz"))) for p in parts)
    theirs = sum(int(p["in_bulk"]) for p in pstats)
    assert mine == theirs, (r["name"], mine, theirs)
    assert abs(sp["nominal_volume"] - nominal) < 1e-9 * nominal
    return dict(
        name=r["name"], d=d, seed=r["seed"], particles=s["particles"]["inserted"],
        nx=s["box"]["nx"], ny=s["box"]["ny"], nz=s["box"]["nz"],
        steps=s["steps"], stop=s["stop"]["kind"], wall_seconds=s["wall_seconds"],
        trials=s["moves"]["trials"], accepted=s["moves"]["accepted"],
        ns_per_trial=1e9 * s["wall_seconds"] / s["moves"]["trials"],
        voxels_per_particle=sp["voxels_per_particle"], voxels_over_nominal=sp["voxels_over_nominal"],
        bulk_voxels=bulk["voxels"], bulk_z0=bulk["z"][0], bulk_z1=bulk["z"][1],
        bulk_fraction_voxels=bulk["fraction"],
        bulk_fraction_nominal=bulk["fraction"] / sp["voxels_over_nominal"],
        bulk_particles=theirs,
        bulk_fraction_nominal_count=theirs * nominal / bulk["voxels"],
        bed_fraction=s["bed"]["bed_fraction"], surface_mean=s["bed"]["surface_mean"],
        coordination_bulk=s["contacts"]["bulk"]["mean"],
        still_moving=s["particles"]["still_moving"], **timing)


def rotation_row(r, out, timing):
    s = json.load(open(os.path.join(out, "summary.json")))
    sp = s["species"][0]
    parts = read_csv(os.path.join(out, "particles.csv"))
    vox = np.array([int(p["voxels"]) for p in parts], float)
    q = np.array([[float(p[k]) for k in ("qw", "qx", "qy", "qz")] for p in parts])
    off = None
    if r["step"]:
        # Every orientation in the table must be a point of the lattice.
        off = float(np.degrees(rounding_error(q, r["step"])).max())
        assert off < 1e-4, (r["name"], off)
    o = s["orientation"]["species"][0]
    c = s["sprite_cache"]
    return dict(
        name=r["name"], series=r["series"], shape=r["shape"], step=r["step"],
        max_change=r["max_change"], seed=r["seed"], particles=s["particles"]["inserted"],
        steps=s["steps"], stop=s["stop"]["kind"], wall_seconds=s["wall_seconds"],
        trials=s["moves"]["trials"], accepted=s["moves"]["accepted"],
        ns_per_trial=1e9 * s["wall_seconds"] / s["moves"]["trials"],
        cache_bytes=c["bytes"], cache_peak_bytes=c["peak_bytes"], cache_sprites=c["sprites"],
        sprites_built=c["built"], evictions=c["evictions"],
        bulk_fraction_voxels=s["bed"]["bulk"]["fraction"],
        order_p2=o["order_parameter_p2"], mean_angle_deg=o["mean_angle_deg"],
        nominal_volume=sp["nominal_volume"], reference_voxels=sp["voxels_per_particle"],
        mean_voxels=vox.mean(), min_voxels=vox.min(), max_voxels=vox.max(),
        mean_abs_volume_error=float(np.mean(np.abs(vox / sp["nominal_volume"] - 1))),
        off_lattice_max_deg=off, **timing)


def freefall_row(r, out, timing):
    s = json.load(open(os.path.join(out, "summary.json")))
    parts = read_csv(os.path.join(out, "particles.csv"))
    q = np.array([[float(p[k]) for k in ("qw", "qx", "qy", "qz")] for p in parts])
    body = {"8x8x16": 2, "16x8x8": 0}[r["shape"]]
    # The shape axis in the box: column `body` of R; cos theta = its z component.
    cz = quat_matrix(q)[:, 2, body]
    o = s["orientation"]["species"][0]
    p2 = 1.5 * cz ** 2 - 0.5
    # What a walk whose stationary law is uniform in the Euler angles (a, b, c) gives.
    rng = np.random.default_rng(3)
    e = rng.uniform(0, 2 * np.pi, size=(3, 1_000_000))
    ce = quat_matrix(euler_quat(*e))[:, 2, body]
    return dict(
        name=r["name"], shape=r["shape"], particles=len(parts), steps=s["steps"],
        lowest_centroid_z=min(float(p["cz"]) for p in parts), contact_pairs=s["contacts"]["pairs"],
        order_p2=o["order_parameter_p2"], order_p2_check=float(p2.mean()),
        order_p2_sd=float(p2.std(ddof=1) / math.sqrt(len(p2))),
        mean_angle_deg=o["mean_angle_deg"],
        order_p2_uniform_euler=float((1.5 * ce ** 2 - 0.5).mean()),
        mean_angle_uniform_euler=float(np.degrees(np.arccos(np.abs(ce))).mean()), **timing)


def write_csv(path, rows):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        for row in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})


def run_all(cfg):
    if not os.path.exists(BUILT):
        sys.exit(f"{BUILT} missing: run `cargo build --release` (study.sh does)")
    for d in (cfg["scenes"], cfg["runs"], cfg["results"]):
        os.makedirs(d, exist_ok=True)
    # Run a copy, so that a rebuild during the study cannot change the binary under it.
    binary = os.path.join(cfg["runs"], "voxpack")
    shutil.copy2(BUILT, binary)
    info = machine_info(binary)
    runs = plan(cfg)
    for r in runs:
        with open(os.path.join(cfg["scenes"], r["scene"]), "w") as f:
            f.write(r["text"])
    sums = os.path.join(cfg["results"], "summaries")
    os.makedirs(sums, exist_ok=True)
    spheres, rotation, freefall = [], [], []
    t0 = time.time()
    print(f"{len(runs)} runs, one thread each, into {os.path.relpath(cfg['runs'], ROOT)}/", flush=True)
    for r in runs:
        out, timing = run_one(binary, cfg, r)
        shutil.copy2(os.path.join(out, "summary.json"), os.path.join(sums, r["name"] + ".json"))
        if r["kind"] == "sphere":
            spheres.append(sphere_row(r, out, timing))
        elif r["kind"] == "freefall":
            freefall.append(freefall_row(r, out, timing))
        else:
            rotation.append(rotation_row(r, out, timing))
        # Keep the run folders small: the box and the checkpoint are not needed.
        for f in ("box.bits", "particles.bin"):
            p = os.path.join(out, f)
            if os.path.exists(p):
                os.remove(p)
    info["loadavg_end"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    info["study_seconds"] = round(time.time() - t0, 1)
    write_csv(os.path.join(cfg["results"], "sphere_runs.csv"), spheres)
    write_csv(os.path.join(cfg["results"], "rotation_runs.csv"), rotation)
    write_csv(os.path.join(cfg["results"], "freefall_runs.csv"), freefall)
    with open(os.path.join(cfg["results"], "machine.json"), "w") as f:
        json.dump(info, f, indent=1)
    print(f"runs took {info['study_seconds']} s", flush=True)


# --------------------------------------------------------------------------
# Digitised spheres: the voxel-centre rule of README.md, in NumPy


def digitised_sphere(d):
    n = math.ceil(d)
    c = (np.arange(n) + 0.5) - n / 2
    r2 = c[:, None, None] ** 2 + c[None, :, None] ** 2 + c[None, None, :] ** 2
    return r2 <= (d / 2) ** 2


def exposed_faces(v):
    p = np.pad(v, 1).astype(np.int8)
    return int(sum(np.abs(np.diff(p, axis=a)).sum() for a in range(3)))


def sphere_digitisation(d):
    v = digitised_sphere(d)
    vol, faces = int(v.sum()), exposed_faces(v)
    return dict(d=d, voxels=vol, nominal_volume=math.pi * d ** 3 / 6,
                volume_error=vol / (math.pi * d ** 3 / 6) - 1,
                faces=faces, nominal_area=math.pi * d ** 2,
                area_error=faces / (math.pi * d ** 2) - 1,
                area_error_two_thirds=(2 / 3) * faces / (math.pi * d ** 2) - 1)


# --------------------------------------------------------------------------
# Orientation lattice: R = Rx(a) Ry(b) Rz(c), a, b, c multiples of the step


def qmul(p, q):
    w1, x1, y1, z1 = np.moveaxis(p, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(q, -1, 0)
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=-1)


def axis_quat(angle, axis):
    q = np.zeros(np.shape(angle) + (4,))
    q[..., 0] = np.cos(angle / 2)
    q[..., 1 + axis] = np.sin(angle / 2)
    return q


def euler_quat(a, b, c):
    """Quaternion of Rx(a) Ry(b) Rz(c), angles in radians (broadcast)."""
    a, b, c = np.broadcast_arrays(a, b, c)
    return qmul(qmul(axis_quat(a, 0), axis_quat(b, 1)), axis_quat(c, 2))


def quat_matrix(q):
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


def euler_xyz(q):
    """Angles (a, b, c) with R = Rx(a) Ry(b) Rz(c), as voxpack's orient::euler_xyz."""
    r = quat_matrix(q)
    b = np.arcsin(np.clip(r[..., 0, 2], -1, 1))
    a = np.arctan2(-r[..., 1, 2], r[..., 2, 2])
    c = np.arctan2(-r[..., 0, 1], r[..., 0, 0])
    # Gimbal lock (b = +-90 degrees): only a +- c is defined; put it all in a.
    lock = np.abs(r[..., 0, 2]) > 1 - 1e-12
    a = np.where(lock, np.arctan2(r[..., 2, 1], r[..., 1, 1]), a)
    c = np.where(lock, 0.0, c)
    return a, b, c


def rot_distance(p, q):
    return 2 * np.arccos(np.clip(np.abs((p * q).sum(-1)), 0, 1))


def uniform_quats(m, seed):
    q = np.random.default_rng(seed).normal(size=(m, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def rounding_error(q, step):
    """Angle from q to the lattice point its Euler angles round to (voxpack's
    orient::Lattice::nearest, used for random entry orientations)."""
    s = math.radians(step)
    a, b, c = euler_xyz(q)
    r = euler_quat(*(np.round(x / s) * s for x in (a, b, c)))
    return rot_distance(q, r)


def nearest_error(q, step, chunk=4000):
    """Angle from q to the nearest lattice rotation: a window of 6 lattice values
    per angle around both Euler representations of q, (a, b, c) and
    (a + 180, 180 - b, c + 180)."""
    s = math.radians(step)
    ks = np.arange(-2, 4)
    best = np.full(len(q), np.inf)
    for i in range(0, len(q), chunk):
        qq = q[i:i + chunk]
        a, b, c = euler_xyz(qq)
        for rep in ((a, b, c), (a + math.pi, math.pi - b, c + math.pi)):
            base = [np.floor(x / s) for x in rep]
            ga = (base[0][:, None] + ks) * s
            gb = (base[1][:, None] + ks) * s
            gc = (base[2][:, None] + ks) * s
            cand = euler_quat(ga[:, :, None, None], gb[:, None, :, None], gc[:, None, None, :])
            dist = rot_distance(qq[:, None, None, None, :], cand).reshape(len(qq), -1).min(1)
            best[i:i + chunk] = np.minimum(best[i:i + chunk], dist)
    return best


def axis_error(u, w, step, chunk=200):
    """Angle between each unit axis line u and the nearest lattice axis Rx(a) w_j,
    a a multiple of the step, over every w_j (the body axis after Ry(b) Rz(c) on the
    lattice). For a given w_j the best a aligns the projections on the yz plane, so
    only the two lattice values around it are tried."""
    s = math.radians(step)
    wx, wr, wp = w[:, 0], np.hypot(w[:, 1], w[:, 2]), np.arctan2(w[:, 2], w[:, 1])
    ux, ur, up = u[:, 0], np.hypot(u[:, 1], u[:, 2]), np.arctan2(u[:, 2], u[:, 1])
    best = np.empty(len(u))
    for i in range(0, len(u), chunk):
        sl = slice(i, i + chunk)
        delta = np.mod(up[sl, None] - wp[None, :], s)
        cosang = ux[sl, None] * wx[None, :] + ur[sl, None] * wr[None, :] * np.cos(np.minimum(delta, s - delta))
        best[sl] = np.arccos(np.clip(np.abs(cosang).max(1), -1, 1))
    return best


def distinct_rotations(step):
    n = 360 // step
    ang = np.radians(np.arange(n) * step)
    q = euler_quat(ang[:, None, None], ang[None, :, None], ang[None, None, :]).reshape(-1, 4)
    # One sign per rotation: the first component clearly away from 0 is positive.
    lead = np.argmax(np.abs(q) > 1e-7, axis=1)
    q *= np.sign(q[np.arange(len(q)), lead])[:, None]
    return len(np.unique(np.round(q * 1e6).astype(np.int64), axis=0))


def orientation_errors(cfg):
    rows = []
    q = uniform_quats(cfg["so3_samples"], 7)
    rng = np.random.default_rng(11)
    u = rng.normal(size=(cfg["axis_samples"], 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    for step in STEPS:
        n = 360 // step
        s = math.radians(step)
        rnd = np.degrees(rounding_error(q, step))
        near = np.degrees(nearest_error(q, step))
        assert np.all(near <= rnd + 1e-9)
        ang = np.arange(n) * s
        # 16 x 8 x 8: body axis x; Ry(b) Rz(c) x = (cos b cos c, sin c, -sin b cos c).
        bb, cc = np.meshgrid(ang, ang, indexing="ij")
        w3 = np.stack([np.cos(bb) * np.cos(cc), np.sin(cc), -np.sin(bb) * np.cos(cc)], -1).reshape(-1, 3)
        # 8 x 8 x 16: body axis z, c stays 0; Ry(b) z = (sin b, 0, cos b).
        w2 = np.stack([np.sin(ang), np.zeros(n), np.cos(ang)], -1)
        ax3 = np.degrees(axis_error(u, w3, step))
        ax2 = np.degrees(axis_error(u, w2, step))
        rows.append(dict(
            step=step, lattice_indices=n ** 3, distinct_rotations=distinct_rotations(step),
            axis_indices_two_angles=n ** 2,
            so3_rounded_mean=rnd.mean(), so3_rounded_p99=np.percentile(rnd, 99), so3_rounded_max=rnd.max(),
            so3_nearest_mean=near.mean(), so3_nearest_p99=np.percentile(near, 99), so3_nearest_max=near.max(),
            so3_rounding_bound=1.5 * step,
            axis3_mean=ax3.mean(), axis3_max=ax3.max(),
            axis2_mean=ax2.mean(), axis2_max=ax2.max(),
            axis2_bound=math.degrees(math.acos(math.cos(s / 2) ** 2)),
        ))
        print(f"  orientation error, step {step}: done", flush=True)
    return rows


# --------------------------------------------------------------------------
# Analysis


def load_rows(path):
    rows = read_csv(path)
    for r in rows:
        for k, v in r.items():
            try:
                r[k] = float(v) if re.search(r"[.eE]", v) or k in ("ns_per_trial",) else int(v)
            except (ValueError, TypeError):
                pass
    return rows


def group(rows, key):
    out = {}
    for r in rows:
        out.setdefault(key(r), []).append(r)
    return out


def mean_sd(vals):
    a = np.array(vals, float)
    return a.mean(), (a.std(ddof=1) if len(a) > 1 else float("nan"))


def pm(vals, fmt="{:.4f}"):
    m, sd = mean_sd(vals)
    return fmt.format(m) + ("" if math.isnan(sd) else " ± " + fmt.replace("+", "").format(sd))


def power_fit(x, y):
    slope, icept = np.polyfit(np.log(x), np.log(y), 1)
    return slope, math.exp(icept)


def table(header, rows, align=None):
    align = align or ["---:"] * len(header)
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(align) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def analyse(cfg):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res, plots = cfg["results"], cfg["plots"]
    os.makedirs(plots, exist_ok=True)
    spheres = load_rows(os.path.join(res, "sphere_runs.csv"))
    rotation = load_rows(os.path.join(res, "rotation_runs.csv"))
    info = json.load(open(os.path.join(res, "machine.json")))
    tables = {}

    # ---- digitisation of one sphere
    digi = [sphere_digitisation(d) for d in DIAMETERS]
    for g in digi:
        runs = [r for r in spheres if r["d"] == g["d"]]
        assert all(r["voxels_per_particle"] == g["voxels"] for r in runs), ("voxel count differs from voxpack", g)
    write_csv(os.path.join(res, "sphere_digitisation.csv"), digi)
    curve = [sphere_digitisation(d) for d in np.arange(4, 48.01, 0.5)]

    # ---- orientation errors (deterministic; recomputed only when missing)
    oe_path = os.path.join(res, "orientation_error.csv")
    if not os.path.exists(oe_path):
        write_csv(oe_path, orientation_errors(cfg))
    oerr = load_rows(oe_path)

    # ---- spheres
    by_d = group(spheres, lambda r: r["d"])
    ref = by_d[max(by_d)]
    ref_nom = np.mean([r["bulk_fraction_nominal"] for r in ref])
    ref_vox = np.mean([r["bulk_fraction_voxels"] for r in ref])
    rows = []
    agg = []
    for g in digi:
        d = g["d"]
        rs = by_d[d]
        m = lambda k: np.mean([r[k] for r in rs])
        agg.append(dict(d=d, ns=m("ns_per_trial"), wall=m("wall_seconds"), steps=m("steps"),
                        trials=m("trials"), nom=m("bulk_fraction_nominal"), vox=m("bulk_fraction_voxels"),
                        nom_sd=mean_sd([r["bulk_fraction_nominal"] for r in rs])[1],
                        vox_sd=mean_sd([r["bulk_fraction_voxels"] for r in rs])[1],
                        cnt=m("bulk_fraction_nominal_count"),
                        cnt_sd=mean_sd([r["bulk_fraction_nominal_count"] for r in rs])[1],
                        rss=m("peak_rss_kib")))
        rows.append([
            d, f"{rs[0]['nx']} × {rs[0]['ny']} × {rs[0]['nz']}", g["voxels"], f"{100 * g['volume_error']:+.2f} %",
            f"{100 * g['area_error']:+.1f} %", f"{100 * g['area_error_two_thirds']:+.1f} %",
            pm([r["bulk_fraction_voxels"] for r in rs]),
            pm([r["bulk_fraction_nominal"] for r in rs]),
            pm([r["bulk_fraction_nominal_count"] for r in rs]),
            pm([r["steps"] for r in rs], "{:.0f}"),
            pm([r["wall_seconds"] for r in rs], "{:.2f}"),
            pm([r["ns_per_trial"] for r in rs], "{:.0f}"),
        ])
    tables["spheres"] = table(
        ["d", "box", "voxels / sphere", "volume error", "surface error (faces)", "surface error (⅔ faces)",
         "bulk φ, voxels", "bulk φ, nominal (φ / ratio)", "bulk φ, nominal (centroids)",
         "steps to settle", "wall s to settle", "ns / trial"], rows)

    acc_rows = []
    for g, a in zip(digi, agg):
        acc_rows.append([g["d"], f"{100 * abs(g['volume_error']):.2f} %",
                         f"{100 * (a['nom'] / ref_nom - 1):+.2f} %",
                         f"{100 * (a['vox'] / ref_vox - 1):+.2f} %",
                         f"{a['ns']:.0f}", f"{a['wall']:.1f}", f"{a['wall'] / agg[DIAMETERS.index(12)]['wall']:.2f}",
                         f"{a['rss'] / 1024:.0f}"])
    tables["tradeoff"] = table(
        ["d", "abs. volume error", f"nominal φ vs d = {max(by_d)}", f"voxel φ vs d = {max(by_d)}",
         "ns / trial", "wall s to settle", "wall vs d = 12", "peak RSS MiB"], acc_rows)

    ds = np.array([a["d"] for a in agg], float)
    fits = []
    for label, key in (("time per trial move", "ns"), ("wall time to settle", "wall"),
                       ("steps to settle", "steps"), ("trial moves to settle", "trials")):
        y = np.array([a[key] for a in agg])
        k_all, c_all = power_fit(ds, y)
        big = ds >= 12
        k_big, _ = power_fit(ds[big], y[big])
        small = ds <= 12
        k_small, _ = power_fit(ds[small], y[small])
        fits.append(dict(what=label, key=key, k_all=k_all, c_all=c_all, k_big=k_big, k_small=k_small))
    tables["fits"] = table(
        ["quantity", "exponent k, d = 6–32", "prefactor (d = 6–32)", "k, d = 6–12", "k, d = 12–32"],
        [[f["what"], f"{f['k_all']:.2f}", f"{f['c_all']:.3g}", f"{f['k_small']:.2f}", f"{f['k_big']:.2f}"]
         for f in fits], ["---", "---:", "---:", "---:", "---:"])
    write_csv(os.path.join(res, "fits.csv"), fits)

    # ---- rotation
    rot_rows = []
    by_s = group(rotation, lambda r: (r["series"], r["step"]))
    order = [("fixed", 0)] + [(s, st) for s in "ABC" for st in STEPS]
    label = {"fixed": "no rotation", "A": "A: 16×8×8, change ≤ step", "B": "B: 16×8×8, change ≤ 30°",
             "C": "C: 8×8×16, change ≤ step"}
    oe = {int(o["step"]): o for o in oerr}
    for key in order:
        if key not in by_s:
            continue
        rs = by_s[key]
        series, step = key
        if step:
            o = oe[step]
            if series == "C":
                err = f"{o['axis2_mean']:.2f}° / {o['axis2_max']:.2f}°"
            else:
                err = f"{o['so3_nearest_mean']:.2f}° / {o['so3_nearest_max']:.2f}° (axis {o['axis3_mean']:.2f}° / {o['axis3_max']:.2f}°)"
        else:
            err = "—"
        m = lambda k: np.mean([r[k] for r in rs])
        rot_rows.append([
            label[series], step or "—", len(rs), err,
            pm([r["ns_per_trial"] for r in rs], "{:.0f}"),
            pm([r["steps"] for r in rs], "{:.0f}"),
            pm([r["wall_seconds"] for r in rs], "{:.1f}"),
            f"{m('cache_peak_bytes') / 2 ** 20:.1f}", f"{m('sprites_built'):,.0f}", f"{m('evictions'):,.0f}",
            f"{m('peak_rss_kib') / 1024:.0f}",
            pm([r["bulk_fraction_voxels"] for r in rs], "{:.3f}"),
            pm([r["order_p2"] for r in rs], "{:+.3f}") if step else "—",
            f"{100 * m('mean_abs_volume_error'):.2f} %",
        ])
    tables["rotation"] = table(
        ["series", "step °", "seeds", "orientation error mean / worst", "ns / trial", "steps", "wall s",
         "cache peak MiB", "sprites built", "evicted", "peak RSS MiB", "bulk φ (voxels)", "S", "mean abs. volume error"],
        rot_rows, ["---"] + ["---:"] * 13)

    tables["orientation"] = table(
        ["step °", "lattice indices n³", "distinct rotations", "rounded Euler angles: mean / p99 / worst",
         "nearest lattice rotation: mean / p99 / worst", "bound (rounding)",
         "axis of 16×8×8 (3 angles): mean / worst", "axis of 8×8×16 (2 angles, n² indices): mean / worst"],
        [[int(o["step"]), f"{int(o['lattice_indices']):,}", f"{int(o['distinct_rotations']):,}",
          f"{o['so3_rounded_mean']:.2f} / {o['so3_rounded_p99']:.2f} / {o['so3_rounded_max']:.2f}°",
          f"{o['so3_nearest_mean']:.2f} / {o['so3_nearest_p99']:.2f} / {o['so3_nearest_max']:.2f}°",
          f"{o['so3_rounding_bound']:.1f}°",
          f"{o['axis3_mean']:.3f} / {o['axis3_max']:.3f}°",
          f"{o['axis2_mean']:.2f} / {o['axis2_max']:.2f}° ({int(o['axis_indices_two_angles']):,})"]
         for o in oerr])

    rot_fits = []
    for series in "ABC":
        pts = [(st, np.mean([r["ns_per_trial"] for r in by_s[(series, st)]]),
                np.mean([r["wall_seconds"] for r in by_s[(series, st)]]))
               for st in STEPS if (series, st) in by_s]
        if len(pts) >= 2:
            st, ns, wall = map(np.array, zip(*pts))
            rot_fits.append([label[series], f"{power_fit(st, ns)[0]:.2f}", f"{power_fit(st, wall)[0]:.2f}"])
    tables["rotation_fits"] = table(["series", "k of ns/trial ∝ stepᵏ", "k of wall s ∝ stepᵏ"], rot_fits,
                                    ["---", "---:", "---:"])

    ff = load_rows(os.path.join(res, "freefall_runs.csv"))
    tables["freefall"] = table(
        ["shape (long axis)", "particles", "steps", "lowest centroid z", "contact pairs",
         "S after the fall (± s.e.)", "mean θ", "S, uniform orientations", "S, uniform Euler angles",
         "mean θ, uniform Euler angles"],
        [[f"{f['shape']} ({'z' if f['shape'] == '8x8x16' else 'x'})", f["particles"], f["steps"],
          f"{f['lowest_centroid_z']:.0f}", f["contact_pairs"],
          f"{f['order_p2']:+.3f} ± {f['order_p2_sd']:.3f}", f"{f['mean_angle_deg']:.1f}°", "0.000 (57.3°)",
          f"{f['order_p2_uniform_euler']:+.3f}", f"{f['mean_angle_uniform_euler']:.1f}°"] for f in ff],
        ["---"] + ["---:"] * 9)

    tables["machine"] = table(
        ["what", "value"],
        [["CPU (`/proc/cpuinfo` model name)", f"{info['cpu']} ({info['cpu_flags']})"],
         ["`nproc`", info["nproc"]], ["memory", info["mem"]], ["kernel", info["kernel"]],
         ["rustc", info["rustc"]], ["Python, NumPy", f"{info['python']}, {info['numpy']}"],
         ["voxpack commit", f"{info['commit']}" + (f" (uncommitted changes in: {info['dirty'].strip()})" if info["dirty"].strip() else "")],
         ["binary (sha256, first 16)", info["binary_sha256"]],
         ["date", info["date"]],
         ["load average at start / end (1, 5, 15 min)", f"{info['loadavg_start']} / {info.get('loadavg_end', '?')}"],
         ["time for all runs", f"{info.get('study_seconds', '?')} s"]],
        ["---", "---"])

    with open(os.path.join(res, "tables.md"), "w") as f:
        for k, v in tables.items():
            f.write(f"## {k}\n\n{v}\n\n")

    # ---- plots
    def errbar(ax, x, m, sd, **kw):
        ax.errorbar(x, m, yerr=np.nan_to_num(sd), capsize=3, marker="o", **kw)

    fig, ax = plt.subplots(figsize=(7, 4.5))
    errbar(ax, ds, [a["vox"] for a in agg], [a["vox_sd"] for a in agg], label="voxels (bed.bulk.fraction)")
    errbar(ax, ds, [a["nom"] for a in agg], [a["nom_sd"] for a in agg],
           label="nominal: voxel φ / voxels_over_nominal")
    errbar(ax, ds * 1.03, [a["cnt"] for a in agg], [a["cnt_sd"] for a in agg], ls=":",
           label="nominal: centroids in bulk × πd³/6")
    ax.set_xscale("log")
    ax.set_xticks(DIAMETERS, [str(d) for d in DIAMETERS])
    ax.minorticks_off()
    ax.set_xlabel("sphere diameter d (voxels)")
    ax.set_ylabel("bulk packing fraction")
    ax.set_title(f"Monodisperse spheres, {spheres[0]['particles']} per bed (mean ± sd over seeds)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(plots, "spheres_fraction.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4.5))
    cd = [c["d"] for c in curve]
    ax.plot(cd, [100 * c["volume_error"] for c in curve], color="C0", lw=0.8, alpha=0.6)
    ax.plot(cd, [100 * c["area_error"] for c in curve], color="C1", lw=0.8, alpha=0.6)
    ax.plot(cd, [100 * c["area_error_two_thirds"] for c in curve], color="C2", lw=0.8, alpha=0.6)
    ax.plot(ds, [100 * g["volume_error"] for g in digi], "o", color="C0", label="volume: voxels / (πd³/6) − 1")
    ax.plot(ds, [100 * g["area_error"] for g in digi], "s", color="C1", label="surface: exposed faces / (πd²) − 1")
    ax.plot(ds, [100 * g["area_error_two_thirds"] for g in digi], "^", color="C2",
            label="surface: ⅔ × exposed faces / (πd²) − 1")
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xscale("log")
    ax.set_xticks(DIAMETERS + [48], [str(d) for d in DIAMETERS + [48]])
    ax.minorticks_off()
    ax.set_xlabel("sphere diameter d (voxels); lines: every d in steps of ½, markers: the study")
    ax.set_ylabel("digitisation error (%)")
    ax.set_title("One digitised sphere (voxel-centre rule)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(plots, "spheres_digitisation.png"), dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    xs = np.linspace(ds.min(), ds.max(), 50)
    for ax, key, ylabel in ((axes[0], "ns", "time per trial move (ns, one core)"),
                            (axes[1], "wall", "wall time to settle (s, one core)")):
        f = next(f for f in fits if f["key"] == key)
        for r in spheres:
            ax.plot(r["d"], r["ns_per_trial"] if key == "ns" else r["wall_seconds"], ".", color="0.6")
        ax.plot(ds, [a[key] for a in agg], "o", label="mean over seeds")
        ax.plot(xs, f["c_all"] * xs ** f["k_all"], "-", label=f"fit d = 6–32: ∝ d^{f['k_all']:.2f}")
        big = ds >= 12
        kb, cb = power_fit(ds[big], np.array([a[key] for a in agg])[big])
        xb = np.linspace(12, ds.max(), 30)
        ax.plot(xb, cb * xb ** kb, "--", label=f"fit d = 12–32: ∝ d^{kb:.2f}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks(DIAMETERS, [str(d) for d in DIAMETERS])
        ax.minorticks_off()
        ax.set_xlabel("sphere diameter d (voxels)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3, which="both")
        ax.legend()
    side, height = spheres[0]["nx"] // spheres[0]["d"], spheres[0]["nz"] // spheres[0]["d"]
    fig.suptitle(f"Cost of resolution: {spheres[0]['particles']} spheres, box {side}d × {side}d × {height}d, -j1")
    fig.tight_layout()
    fig.savefig(os.path.join(plots, "spheres_time.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    walls = np.array([a["wall"] for a in agg])
    ref_d = max(by_d)
    ax.plot(walls, [100 * abs(g["volume_error"]) for g in digi], "o-", label="|volume error| of one sphere")
    ax.plot(walls, [100 * abs(g["area_error_two_thirds"]) for g in digi], "^-",
            label="|surface error| of one sphere, ⅔ × exposed faces")
    keep = ds < ref_d
    ax.plot(walls[keep], [100 * abs(a["nom"] / ref_nom - 1) for a, k in zip(agg, keep) if k], "s-",
            label=f"|nominal bulk φ / φ(d = {ref_d}) − 1|")
    ax.plot(walls[keep], [100 * abs(a["vox"] / ref_vox - 1) for a, k in zip(agg, keep) if k], "D--",
            label=f"|voxel bulk φ / φ(d = {ref_d}) − 1|")
    for g, w in zip(digi, walls):
        ax.annotate(f"d = {g['d']}", (w, 100 * abs(g["volume_error"])), textcoords="offset points",
                    xytext=(4, 4), fontsize=8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(f"wall time to settle a bed of {spheres[0]['particles']} spheres (s, one core)")
    ax.set_ylabel("error (%)")
    ax.set_title("Accuracy against cost (lines join the diameters in order)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(plots, "accuracy_vs_cost.png"), dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(1, 3, figsize=(14, 4.3))
    for series, mk in (("A", "o-"), ("B", "s--"), ("C", "^-")):
        pts = [st for st in STEPS if (series, st) in by_s]
        if not pts:
            continue
        mean = lambda k: [np.mean([r[k] for r in by_s[(series, st)]]) for st in pts]
        axes[0].plot(pts, mean("ns_per_trial"), mk, label=label[series])
        axes[1].plot(pts, [x / 2 ** 20 for x in mean("cache_peak_bytes")], mk, label=label[series])
        axes[2].plot(pts, [x / 1024 for x in mean("peak_rss_kib")], mk, label=label[series])
    if ("fixed", 0) in by_s:
        f0 = by_s[("fixed", 0)]
        axes[0].axhline(np.mean([r["ns_per_trial"] for r in f0]), color="k", lw=0.8, ls=":", label="no rotation")
        axes[2].axhline(np.mean([r["peak_rss_kib"] for r in f0]) / 1024, color="k", lw=0.8, ls=":",
                        label="no rotation")
    for ax, yl in zip(axes, ("time per trial move (ns, one core)", "sprite cache peak (MiB, summary.json)",
                             "peak RSS of the process (MiB)")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks(STEPS, [str(s) for s in STEPS])
        ax.minorticks_off()
        ax.invert_xaxis()
        ax.set_xlabel("angular step (degrees)")
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3, which="both")
    axes[1].axhline(1024, color="r", lw=0.8, ls=":", label="cache budget (1 GiB)")
    axes[0].legend(fontsize=8)
    axes[1].legend(fontsize=8)
    fig.suptitle(f"Ellipsoids with rotation, {rotation[0]['particles']} per bed")
    fig.tight_layout()
    fig.savefig(os.path.join(plots, "rotation_cost.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4.5))
    st = [int(o["step"]) for o in oerr]
    ax.plot(st, [o["so3_rounded_max"] for o in oerr], "v--", color="C3", label="rotation, rounded Euler angles: worst")
    ax.plot(st, [o["so3_nearest_max"] for o in oerr], "v-", color="C0", label="rotation, nearest lattice point: worst")
    ax.plot(st, [o["so3_nearest_mean"] for o in oerr], "o-", color="C0", label="rotation, nearest: mean")
    ax.plot(st, [o["axis2_max"] for o in oerr], "v-", color="C2", label="axis, two angles (8×8×16): worst")
    ax.plot(st, [o["axis2_mean"] for o in oerr], "o-", color="C2", label="axis, two angles: mean")
    ax.plot(st, [o["axis3_max"] for o in oerr], "v-", color="C1", label="axis, three angles (16×8×8): worst")
    ax.plot(st, [o["axis3_mean"] for o in oerr], "o-", color="C1", label="axis, three angles: mean")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(STEPS, [str(s) for s in STEPS])
    ax.minorticks_off()
    ax.invert_xaxis()
    ax.set_xlabel("angular step (degrees)")
    ax.set_ylabel("angle to the nearest lattice orientation (degrees)")
    ax.set_title("Orientation error of the lattice R = Rx(a)·Ry(b)·Rz(c)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(plots, "orientation_error.png"), dpi=110)
    plt.close(fig)

    # ---- README tables
    if cfg["readme"] and os.path.exists(cfg["readme"]):
        text = open(cfg["readme"]).read()
        for k, v in tables.items():
            pat = re.compile(rf"(<!-- table:{k} -->\n).*?(<!-- /table:{k} -->)", re.S)
            text, n = pat.subn(lambda m: m.group(1) + v + "\n" + m.group(2), text)
            if n == 0:
                print(f"note: README.md has no <!-- table:{k} --> block", file=sys.stderr)
        open(cfg["readme"], "w").write(text)
    print(f"tables in {os.path.relpath(os.path.join(res, 'tables.md'), ROOT)}, plots in {os.path.relpath(plots, ROOT)}/")
    for k in ("spheres", "fits", "rotation", "orientation"):
        print(f"\n{k}:\n{tables[k]}")


def main():
    args = sys.argv[1:]
    mode = "quick" if "--quick" in args else "full"
    cfg = config(mode)
    if "--analyse" not in args:
        run_all(cfg)
        # Orientation errors are recomputed with every full run.
        p = os.path.join(cfg["results"], "orientation_error.csv")
        if os.path.exists(p):
            os.remove(p)
    analyse(cfg)


if __name__ == "__main__":
    main()
