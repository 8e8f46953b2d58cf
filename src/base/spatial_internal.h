/* Functions of spatial.c that are not in the public API (they are used only
 * by the tests and benches, which link the static library): here so that the
 * public headers stay the pipeline a program needs. Not stable. */
#ifndef MF_SPATIAL_INTERNAL_H
#define MF_SPATIAL_INTERNAL_H

#include "midframe.h"

/* Closest point on triangle (a, b, c) to p (Ericson, "Real-Time Collision
 * Detection", 5.1.5); degenerate triangles fall back to their edges.
 * Returns the squared distance. out_point: receives the closest point.
 * out_barycentric: may be NULL; receives weights of a, b, c (sum 1). */
double mf_triangle_closest_point(const double p[3], const double a[3], const double b[3],
                                 const double c[3], double out_point[3], double out_barycentric[3]);

/* Total surface area of the indexed mesh (mesh units squared). */
double mf_surface_index_area(const mf_surface_index *index);

/* Draws count area-weighted uniform points on the indexed surface with a
 * splitmix64 generator seeded by seed; the same index, count and seed give
 * the same points. out_points: 3 * count doubles. */
void mf_surface_index_sample(const mf_surface_index *index, uint32_t count, uint64_t seed,
                             double *out_points);

#endif
