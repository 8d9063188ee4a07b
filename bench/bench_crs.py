"""Accuracy of the local projection a lon/lat map is planned in (cdt_cli/io/crs.py).

For maps of 1 km to 200 km, prints the recorded scale-error bound (``MapCrs.distortion``), the
range of (planar length / WGS84 geodesic length - 1) over random point pairs (geodesics from
pyproj.Geod, independent of the projection), and the largest forward-inverse round trip in
metres. Run: python bench/bench_crs.py
"""

from __future__ import annotations

import numpy as np
from pyproj import Geod

from cdt_cli.io.crs import resolve_crs

MAPS = {  # (lon, lat, side in degrees)
    "campus 1 km": (-8.62, 41.14, 0.012),
    "city 20 km": (2.2, 48.75, 0.25),
    "region 200 km": (10.0, 60.0, 2.0),
    "near the pole": (0.0, 89.0, 0.5),
}


def main() -> None:
    geod = Geod(ellps="WGS84")
    rng = np.random.default_rng(0)
    print(f"{'map':<15} {'bound':>9} {'min ratio-1':>12} {'max ratio-1':>12} {'round trip':>11}")
    for name, (lon0, lat0, d) in MAPS.items():
        crs = resolve_crs("lonlat", (lon0, lat0, lon0 + d, lat0 + d))
        p = np.column_stack([lon0 + rng.uniform(0, d, 20000), lat0 + rng.uniform(0, d, 20000)])
        q = crs.forward(p)
        back = crs.inverse(q)
        trip = geod.inv(p[:, 0], p[:, 1], back[:, 0], back[:, 1])[2].max()
        i, j = rng.integers(0, len(p), (2, 5000))
        planar = np.hypot(*(q[i] - q[j]).T)
        geo = geod.inv(p[i, 0], p[i, 1], p[j, 0], p[j, 1])[2]
        r = planar[geo > 1] / geo[geo > 1] - 1
        print(f"{name:<15} {crs.distortion:9.2e} {r.min():12.2e} {r.max():12.2e} {trip:9.1e} m")


if __name__ == "__main__":
    main()
