#!/usr/bin/python3
"""Compares midframe's L1 distance field with scipy's.

usage: /usr/bin/python3 bench/scipy_distance.py OCCUPANCY.raw OURS.raw NX NY NZ OURS_MS [REPEATS]

OCCUPANCY.raw: NX*NY*NZ bytes (x fastest), non-zero = occupied.
OURS.raw: midframe's uint16 little-endian distances for the same voxels
(bench_volume writes both). Runs scipy.ndimage.distance_transform_cdt with
metric='taxicab' (distance of every empty voxel to the nearest occupied one),
checks that the values are equal (ours saturate at 65535) and prints scipy's
median CPU time over REPEATS runs (default 7) and the ratio scipy / ours.
OURS_MS: bench_volume's median CPU time over as many runs of the same work:
the output array allocated in each run, as scipy allocates its own, one
thread on both sides. Exit status 1 when the values differ.
"""
import sys
import time

import numpy as np
from scipy import ndimage


def main(argv):
    if len(argv) not in (7, 8):
        print(__doc__.strip(), file=sys.stderr)
        return 2
    occ_path, ours_path = argv[1], argv[2]
    nx, ny, nz = (int(v) for v in argv[3:6])
    ours_ms = float(argv[6])
    repeats = int(argv[7]) if len(argv) == 8 else 7
    occupied = np.fromfile(occ_path, dtype=np.uint8).reshape(nz, ny, nx) != 0
    ours = np.fromfile(ours_path, dtype="<u2").reshape(nz, ny, nx)
    empty = ~occupied
    times = []
    scipy_field = None
    for _ in range(repeats):
        scipy_field = None  # the previous output freed first, as bench_volume frees its own
        start = time.process_time()  # CPU time, as bench_volume measures its own
        scipy_field = ndimage.distance_transform_cdt(empty, metric="taxicab")
        times.append(time.process_time() - start)
    median = sorted(times)[len(times) // 2]
    if not occupied.any():
        expected = np.full(ours.shape, 65535, dtype=np.int64)
    else:
        expected = np.minimum(scipy_field.astype(np.int64), 65535)
    equal = np.array_equal(expected, ours.astype(np.int64))
    mismatches = int(np.count_nonzero(expected != ours))
    scipy_ms = median * 1e3
    print(f"scipy distance_transform_cdt(taxicab) {nx}x{ny}x{nz}: {scipy_ms:.1f} ms (median of {repeats}), "
          f"midframe L1 with its output allocated: {ours_ms:.1f} ms (median of {repeats}), ratio scipy/midframe: {scipy_ms / ours_ms:.1f}x, "
          f"values equal: {'yes' if equal else f'NO ({mismatches} voxels differ)'}")
    return 0 if equal else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
