/* Marching cubes over a sampled field (marching_cubes.c), for synth.c.
 * Internal to the library. */
#ifndef MF_MARCHING_CUBES_H
#define MF_MARCHING_CUBES_H

#include <stddef.h>
#include <stdint.h>

#include "midframe.h"

/* A sampling grid: node (i, j, k) at origin + h * (i, j, k), x fastest. */
typedef struct mf__sample_grid {
    double origin[3];
    double h;
    int32_t dims[3];
    size_t nodes;
} mf__sample_grid;

/* The case tables of the extractor (read-only once built, so shared by threads). */
typedef struct mf__marching_cubes mf__marching_cubes;

/* Builds the case tables; free with mf__marching_cubes_free. */
mf_status mf__marching_cubes_create(mf__marching_cubes **out_tables, mf_error *err);

void mf__marching_cubes_free(mf__marching_cubes *tables);

/* Extracts the surface where field (one value per node of grid) changes
 * sign, negative inside, as a new mesh whose triangles run counter-clockwise
 * seen from outside; with_colors: the mesh gets a (zeroed) colour array.
 * The caller owns *out_mesh. */
mf_status mf__marching_cubes_extract(const mf__marching_cubes *tables, const mf__sample_grid *grid, const float *field,
                                     int with_colors, mf_mesh **out_mesh, mf_error *err);

#endif
