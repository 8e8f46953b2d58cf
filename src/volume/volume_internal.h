/* Internal pieces shared by grid.c, voxelize.c and distance.c, and the
 * tracker's thread-count-aware distance transforms; not public. */
#ifndef MF_VOLUME_INTERNAL_H
#define MF_VOLUME_INTERNAL_H

#include "midframe.h"

/* Voxels along one axis at most: keeps ray-plane coordinates well inside the
 * exact range of the voxelizer's 64-bit edge functions. */
#define MF__GRID_MAX_DIM 65536

/* Checks a grid built by hand: finite origin, positive size, dims in range,
 * voxel count within 32-bit linear indices. */
mf_status mf__grid_check(const mf_grid *grid, mf_error *err);

/* The offset of grid `to`'s origin from grid `from`'s, in whole voxels of
 * their one lattice: 1 when both have the same voxel size (up to rounding)
 * and the offset is an integer within 1e-6 voxels, else 0. */
int mf__grid_lattice_offset(const mf_grid *from, const mf_grid *to, double out_offset[3]);

/* Allocates a per-voxel array (zero-filled when zeroed), freed with free().
 * Large ones are aligned and marked for transparent huge pages where the
 * system has them: one page fault per 2 MiB instead of per 4 KiB. */
void *mf__volume_alloc(size_t size, int zeroed);

/* A volume from an occupancy grid built by hand (non-zero = occupied): the
 * occupied and surface lists as mf_volume_build makes them, every occupied
 * voxel counted inside. occupancy: mf_grid_voxel_count(grid) bytes.
 * out_volume: owned by the caller (mf_volume_free); NULL on failure. */
mf_status mf__volume_from_occupancy(const mf_grid *grid, const uint8_t *occupancy, mf_volume **out_volume,
                                    mf_error *err);

/* Upper bound of the bytes one frame's volume and distance field take. */
double mf__grid_frame_bytes(const int32_t dims[3]);

/* The memory limit a max_memory option means: itself, or for 0 half the
 * machine's RAM. */
double mf__grid_memory_limit(double max_memory);

/* mf_distance_compute_l1 / _euclidean on a team of `threads` threads
 * (0: the OpenMP default); the result never depends on the count. */
void mf__distance_compute_l1_threads(const uint8_t *occupancy, const int32_t dims[3], uint16_t *out, int threads);
mf_status mf__distance_compute_euclidean_threads(const uint8_t *occupancy, const int32_t dims[3], float *out,
                                                 int threads, mf_error *err);

/* Not in the public API: used only by the tests and benches (which link
 * the static library). Not stable. */

/* Fits a grid around a bounding box (e.g. the union of a sequence's boxes),
 * centred on it. MF_ERROR_LIMIT, before anything is allocated, when a side would
 * exceed 65536 voxels, the voxel count 2^32 - 1, or a frame's volumes
 * (occupancy, lists and distance field, worst case) options->max_memory.
 * bounds_min/max: finite, min <= max. options: may be NULL. */
mf_status mf_grid_fit(const float bounds_min[3], const float bounds_max[3],
                      const mf_grid_options *options, mf_grid *out_grid, mf_error *err);

/* Trilinear value between the 8 voxel centres around a voxel-space point;
 * outside the box of the voxel centres, [0, dims - 1] per axis, or NaN:
 * outside_value. The tracker's own rule (volume/sample.h). */
double mf_distance_sample_trilinear(const mf_distance_field *field, const double voxel[3],
                                    double outside_value);

#endif
