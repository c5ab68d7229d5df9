"""Pack a bed of spheres with voxpack and hand its pore space to PoreSpy:
porosity, local thickness and a pore network (snow2).

    python python/examples/porespy_bed.py [OUT]

Packs in memory (or into the run folder OUT when given), takes the bulk
region that voxpack's summary names (away from the floor and the top
surface), and measures it with PoreSpy when PoreSpy is installed; without
it, prints voxpack's own figures only. PoreSpy's images are True = pore
(``Packing.pores``), indexed [z, y, x] here; voxel_size is 1 unless the
scene's ``[box] voxel_size`` says otherwise.
"""

import sys
import time

import numpy as np

import voxpack

SCENE = {
    "seed": 2,
    "box": {"nx": 96, "ny": 96, "nz": 128},
    "insertion": {"per_event": 4, "every": 4},
    "species": [{"name": "sphere12", "shape": "sphere", "diameter": 12, "count": 600}],
}


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else None
    t = time.perf_counter()
    p = voxpack.run(SCENE, out)
    print(f"{p!r} in {time.perf_counter() - t:.1f} s")
    bulk = p.summary["bed"]["bulk"]
    (x0, x1), (y0, y1), (z0, z1) = bulk["x"], bulk["y"], bulk["z"]
    pores = p.pores[z0:z1, y0:y1, x0:x1]
    print(
        f"bulk region x {x0}:{x1}, y {y0}:{y1}, z {z0}:{z1} ({pores.size} voxels): "
        f"voxpack porosity {bulk['porosity']:.4f}, NumPy {pores.mean():.4f}"
    )
    try:
        import porespy as ps
    except ImportError:
        print("PoreSpy is not installed: pip install porespy for the figures below")
        return
    print(f"PoreSpy {ps.__version__}")
    print(f"porespy.metrics.porosity: {ps.metrics.porosity(pores):.4f}")
    t = time.perf_counter()
    lt = ps.filters.local_thickness(pores)
    d = 2 * lt[pores]
    print(
        f"local thickness (pore diameter, voxels): mean {d.mean():.2f}, median {np.median(d):.2f}, "
        f"max {d.max():.2f} ({time.perf_counter() - t:.1f} s)"
    )
    t = time.perf_counter()
    snow = ps.networks.snow2(pores, voxel_size=p.voxel_size)
    net = snow.network
    pores_n, throats_n = len(net["pore.coords"]), len(net["throat.conns"])
    coordination = 2 * throats_n / max(pores_n, 1)
    print(
        f"snow2 network: {pores_n} pores, {throats_n} throats, mean coordination "
        f"{coordination:.2f} ({time.perf_counter() - t:.1f} s)"
    )


if __name__ == "__main__":
    main()
