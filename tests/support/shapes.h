/* Analytic test meshes: closed, outward-facing (counter-clockwise seen from
 * outside) unless said otherwise. Every function returns a new mesh owned by
 * the caller (mf_mesh_free), or NULL when out of memory. */
#ifndef MF_SHAPES_H
#define MF_SHAPES_H

#include "midframe.h"

/* Axis-aligned box; each face split into divisions x divisions quads (>= 1),
 * vertices shared between faces. */
mf_mesh *mf_shape_box(const double min[3], const double max[3], int divisions);

/* Sphere of slices (>= 3) x stacks (>= 2) quads, poles on the z axis. */
mf_mesh *mf_shape_uv_sphere(const double centre[3], double radius, int slices, int stacks);

/* Icosphere: the icosahedron split subdivisions times (20 * 4^n triangles),
 * vertices on the sphere. */
mf_mesh *mf_shape_ico_sphere(const double centre[3], double radius, int subdivisions);

/* Torus around the z axis: tube of minor_radius whose centre line is a circle of
 * major_radius; major_segments x minor_segments quads. Volume 2 pi^2 R r^2. */
mf_mesh *mf_shape_torus(const double centre[3], double major_radius, double minor_radius, int major_segments,
                        int minor_segments);

/* An open sheet (not closed): the parallelogram corner + s*edge_u + t*edge_v,
 * s, t in [0, 1], in divisions x divisions quads, displaced along edge_u x edge_v
 * (normalised) by wave * sin(pi s) * sin(pi t). */
mf_mesh *mf_shape_sheet(const double corner[3], const double edge_u[3], const double edge_v[3], int divisions,
                        double wave);

/* Both meshes in one (vertices not shared). */
mf_mesh *mf_shape_merge(const mf_mesh *a, const mf_mesh *b);

/* Each triangle split in four at its edge midpoints (shared midpoints). */
mf_mesh *mf_shape_subdivide(const mf_mesh *mesh);

/* Each triangle split in three at its centroid (3x the triangles, same surface). */
mf_mesh *mf_shape_split_centroids(const mf_mesh *mesh);

/* A copy without triangle `triangle` (a hole). */
mf_mesh *mf_shape_remove_triangle(const mf_mesh *mesh, uint32_t triangle);

/* A copy with every triangle listed twice: the second shell has its own copy
 * of the vertices and starts each triangle at its second corner. */
mf_mesh *mf_shape_duplicate_shell(const mf_mesh *mesh);

/* A copy with every vertex scaled about the origin by scale[] and moved by offset[]. */
mf_mesh *mf_shape_transform(const mf_mesh *mesh, const double scale[3], const double offset[3]);

/* Signed volume by the divergence theorem (positive for outward faces). */
double mf_shape_signed_volume(const mf_mesh *mesh);

#endif
