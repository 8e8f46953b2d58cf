/* Tests for the non-rigid endpoint refinement (refine.c): the corrected
 * mesh lies on mesh t2 (a sphere grown, a sphere shifted), outliers are not
 * snapped to (a far-away part, a surface facing the other way), rejected
 * vertices are filled from their neighbours, the smoothing keeps the field
 * smooth, colour blending ends on t2's colours, the result is the same to
 * the bit as a plain reference of the algorithm, and it does not depend on
 * the thread count. */
#include "test_support.h"

#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "base/mathx.h"
#include "model/model_internal.h"
#include "base/spatial_internal.h"

/* A welded latitude-longitude sphere: two poles and rings x segments
 * vertices between them, outward-facing triangles; the segments start at
 * angle `twist` (radians) so two spheres need not share vertices. Colours:
 * a smooth function of the direction when colored. */
static mf_mesh *make_sphere(double radius, const double centre[3], int rings, int segments, double twist,
                            int colored)
{
    uint32_t vertices = (uint32_t)(rings * segments + 2);
    uint32_t triangles = (uint32_t)(2 * segments * rings);
    mf_mesh *mesh = NULL;
    assert_int_equal(mf_mesh_create(vertices, triangles, colored, &mesh, NULL), MF_OK);
    double directions[3];
    for (uint32_t v = 0; v < vertices; v++) {
        if (v == 0) {
            mf_v3_set(directions, 0, 0, 1);
        } else if (v == vertices - 1) {
            mf_v3_set(directions, 0, 0, -1);
        } else {
            int ring = (int)(v - 1) / segments, segment = (int)(v - 1) % segments;
            double polar = MF_PI * (ring + 1) / (rings + 1), azimuth = twist + 2 * MF_PI * segment / segments;
            mf_v3_set(directions, sin(polar) * cos(azimuth), sin(polar) * sin(azimuth), cos(polar));
        }
        for (int k = 0; k < 3; k++)
            mesh->positions[3 * v + k] = (float)(centre[k] + radius * directions[k]);
        if (colored) {
            for (int k = 0; k < 3; k++)
                mesh->colors[3 * v + k] = (uint8_t)lround(127.5 + 100.0 * directions[k]);
        }
    }
    uint32_t *t = mesh->triangles;
    for (int s = 0; s < segments; s++) {
        uint32_t a = (uint32_t)(1 + s), b = (uint32_t)(1 + (s + 1) % segments);
        *t++ = 0, *t++ = a, *t++ = b;
        uint32_t c = (uint32_t)(1 + (rings - 1) * segments + s), d = (uint32_t)(1 + (rings - 1) * segments + (s + 1) % segments);
        *t++ = vertices - 1, *t++ = d, *t++ = c;
    }
    for (int r = 0; r + 1 < rings; r++) {
        for (int s = 0; s < segments; s++) {
            uint32_t a = (uint32_t)(1 + r * segments + s), b = (uint32_t)(1 + r * segments + (s + 1) % segments);
            uint32_t c = a + (uint32_t)segments, d = b + (uint32_t)segments;
            *t++ = a, *t++ = c, *t++ = d;
            *t++ = a, *t++ = d, *t++ = b;
        }
    }
    assert_int_equal(t - mesh->triangles, 3 * (ptrdiff_t)triangles);
    return mesh;
}

/* Two meshes as one (b's indices shifted), colours only when both have them. */
static mf_mesh *join_meshes(const mf_mesh *a, const mf_mesh *b)
{
    mf_mesh *mesh = NULL;
    int colored = a->colors && b->colors;
    assert_int_equal(mf_mesh_create(a->vertex_count + b->vertex_count, a->triangle_count + b->triangle_count, colored,
                                    &mesh, NULL),
                     MF_OK);
    memcpy(mesh->positions, a->positions, 3 * sizeof(float) * a->vertex_count);
    memcpy(mesh->positions + 3 * (size_t)a->vertex_count, b->positions, 3 * sizeof(float) * b->vertex_count);
    if (colored) {
        memcpy(mesh->colors, a->colors, 3 * (size_t)a->vertex_count);
        memcpy(mesh->colors + 3 * (size_t)a->vertex_count, b->colors, 3 * (size_t)b->vertex_count);
    }
    memcpy(mesh->triangles, a->triangles, 3 * sizeof(uint32_t) * a->triangle_count);
    for (size_t i = 0; i < 3 * (size_t)b->triangle_count; i++)
        mesh->triangles[3 * (size_t)a->triangle_count + i] = b->triangles[i] + a->vertex_count;
    return mesh;
}

static mf_surface_index *index_of(const mf_mesh *mesh)
{
    mf_surface_index *index = NULL;
    assert_int_equal(mf_surface_index_build(mesh, &index, NULL), MF_OK);
    return index;
}

static mf_refinement *refine(const mf_mesh *t1, const mf_mesh *t2, const mf_surface_index *index, double scale,
                             const mf_refine_options *options)
{
    mf_refinement *r = NULL;
    mf_error err;
    mf_status status = mf_refine_compute(t1, t1->positions, t2, index, scale, options, &r, &err);
    if (status != MF_OK)
        fail_msg("%s", err.message);
    assert_non_null(r);
    assert_int_equal(r->vertex_count, t1->vertex_count);
    return r;
}

/* Mesh t1 with the correction added (what a mid-frame is at s = 1 when t1 did not move). */
static mf_mesh *corrected(const mf_mesh *t1, const mf_refinement *r)
{
    mf_mesh *mesh = NULL;
    assert_int_equal(mf_mesh_copy(t1, &mesh, NULL), MF_OK);
    for (size_t i = 0; i < 3 * (size_t)t1->vertex_count; i++)
        mesh->positions[i] += r->displacements[i];
    return mesh;
}

static double chamfer(const mf_mesh *a, const mf_mesh *b)
{
    mf_metrics_options metrics = {4000, 0};
    mf_surface_distance d;
    assert_int_equal(mf_surface_compare(a, b, &metrics, &d, NULL), MF_OK);
    return d.chamfer;
}

/* Largest distance from a vertex of mesh to the surface. */
static double farthest_vertex(const mf_mesh *mesh, const mf_surface_index *surface, uint32_t first, uint32_t count)
{
    double worst = 0;
    for (uint32_t v = first; v < first + count; v++) {
        const double p[3] = {mesh->positions[3 * v], mesh->positions[3 * v + 1], mesh->positions[3 * v + 2]};
        mf_surface_hit hit;
        assert_true(mf_surface_index_nearest(surface, p, INFINITY, &hit));
        worst = fmax(worst, hit.distance);
    }
    return worst;
}

static const double origin[3] = {0, 0, 0};

static void test_grown_sphere_lands_on_the_larger_sphere(void **state)
{
    (void)state;
    mf_mesh *t1 = make_sphere(1.0, origin, 24, 48, 0.0, 0);
    mf_mesh *t2 = make_sphere(1.06, origin, 31, 57, 0.1, 0);
    mf_surface_index *index = index_of(t2);
    mf_refinement *r = refine(t1, t2, index, 0.05, NULL); /* 3 voxels = 0.15 > 0.06 */
    assert_int_equal(r->matched, t1->vertex_count);
    /* A zero struct is taken literally: 0 iterations are refused, not read as the default. */
    mf_refine_options zero = {0};
    mf_refinement *none = NULL;
    assert_int_equal(mf_refine_compute(t1, t1->positions, t2, index, 0.05, &zero, &none, NULL), MF_ERROR_INVALID);
    assert_null(none);
    assert_true(fabs(r->first_distance - 0.06) < 0.01);
    assert_true(r->last_distance < r->first_distance * 0.1);
    mf_mesh *end = corrected(t1, r);
    /* Every vertex on the t2 surface to a small fraction of the gap ... */
    assert_true(farthest_vertex(end, index, 0, end->vertex_count) < 0.004);
    /* ... and the surfaces agree as a whole. */
    double before = chamfer(t1, t2), after = chamfer(end, t2);
    assert_true(before > 0.05);
    assert_true(after < 0.1 * before);
    mf_mesh_free(end);
    mf_refinement_free(r);
    mf_surface_index_free(index);
    mf_mesh_free(t1);
    mf_mesh_free(t2);
}

static void test_shifted_sphere_is_followed(void **state)
{
    (void)state;
    /* A translation: closest points slide along the surface, but the
     * rounds and the smoothing still bring the surface onto t2. */
    const double shifted[3] = {0.04, -0.02, 0.01};
    mf_mesh *t1 = make_sphere(0.5, origin, 20, 40, 0.0, 0);
    mf_mesh *t2 = make_sphere(0.5, shifted, 23, 45, 0.3, 0);
    mf_surface_index *index = index_of(t2);
    mf_refine_options options;
    mf_refine_options_default(&options);
    options.iterations = 4;
    mf_refinement *r = refine(t1, t2, index, 0.04, &options);
    mf_mesh *end = corrected(t1, r);
    double before = chamfer(t1, t2), after = chamfer(end, t2);
    assert_true(after < 0.15 * before);
    assert_true(farthest_vertex(end, index, 0, end->vertex_count) < 0.01);
    mf_mesh_free(end);
    mf_refinement_free(r);
    mf_surface_index_free(index);
    mf_mesh_free(t1);
    mf_mesh_free(t2);
}

static void test_far_away_part_is_not_snapped_to(void **state)
{
    (void)state;
    /* t1: a body and a small part beside it; in t2 the part sits 1.0 away
     * (a limb the articulated fit lost): far beyond 3 voxels of 0.05. */
    const double part_t1[3] = {2.0, 0, 0}, part_t2[3] = {2.0, 0, 1.0};
    mf_mesh *body_t1 = make_sphere(1.0, origin, 16, 32, 0.0, 0), *body_t2 = make_sphere(1.05, origin, 19, 37, 0.2, 0);
    mf_mesh *small_t1 = make_sphere(0.2, part_t1, 8, 16, 0.0, 0), *small_t2 = make_sphere(0.2, part_t2, 9, 17, 0.1, 0);
    mf_mesh *t1 = join_meshes(body_t1, small_t1), *t2 = join_meshes(body_t2, small_t2);
    mf_surface_index *index = index_of(t2);
    mf_refinement *r = refine(t1, t2, index, 0.05, NULL);
    assert_int_equal(r->matched, body_t1->vertex_count);
    for (uint32_t v = body_t1->vertex_count; v < t1->vertex_count; v++) {
        for (int k = 0; k < 3; k++)
            assert_true(r->displacements[3 * v + k] == 0.0f);
    }
    mf_mesh *end = corrected(t1, r);
    mf_surface_index *body_index = index_of(body_t2);
    assert_true(farthest_vertex(end, body_index, 0, body_t1->vertex_count) < 0.004);
    /* A wider tolerance snaps the part after all. */
    mf_refine_options wide;
    mf_refine_options_default(&wide);
    wide.max_distance = 40; /* voxels: 2.0 */
    mf_refinement *snapped = refine(t1, t2, index, 0.05, &wide);
    double moved = 0;
    for (uint32_t v = body_t1->vertex_count; v < t1->vertex_count; v++)
        moved = fmax(moved, fabs(snapped->displacements[3 * v + 2]));
    assert_true(moved > 0.3);
    mf_refinement_free(snapped);
    mf_surface_index_free(body_index);
    mf_mesh_free(end);
    mf_refinement_free(r);
    mf_surface_index_free(index);
    mf_mesh_free(t1);
    mf_mesh_free(t2);
    mf_mesh_free(body_t1);
    mf_mesh_free(body_t2);
    mf_mesh_free(small_t1);
    mf_mesh_free(small_t2);
}

static void test_surface_facing_away_is_rejected(void **state)
{
    (void)state;
    mf_mesh *t1 = make_sphere(1.0, origin, 12, 24, 0.0, 0);
    mf_mesh *t2 = make_sphere(1.05, origin, 13, 25, 0.1, 0);
    /* Turned inside out: every t2 triangle faces the other way. */
    for (uint32_t t = 0; t < t2->triangle_count; t++) {
        uint32_t swap = t2->triangles[3 * t + 1];
        t2->triangles[3 * t + 1] = t2->triangles[3 * t + 2];
        t2->triangles[3 * t + 2] = swap;
    }
    mf_surface_index *index = index_of(t2);
    mf_refinement *r = refine(t1, t2, index, 0.05, NULL);
    assert_int_equal(r->matched, 0);
    for (size_t i = 0; i < 3 * (size_t)t1->vertex_count; i++)
        assert_true(r->displacements[i] == 0.0f);
    mf_refinement_free(r);
    /* Without the normal test the same matches are taken. */
    mf_refine_options any_side;
    mf_refine_options_default(&any_side);
    any_side.min_normal_dot = -1;
    r = refine(t1, t2, index, 0.05, &any_side);
    assert_int_equal(r->matched, t1->vertex_count);
    mf_refinement_free(r);
    mf_surface_index_free(index);
    mf_mesh_free(t1);
    mf_mesh_free(t2);
}

static void test_rejected_vertices_take_their_neighbours_offset(void **state)
{
    (void)state;
    /* t2 has no cap above z = 0.8 (a part of the body the capture missed). */
    mf_mesh *t1 = make_sphere(1.0, origin, 20, 40, 0.0, 0);
    mf_mesh *full = make_sphere(1.05, origin, 23, 41, 0.1, 0);
    mf_mesh *t2 = NULL;
    assert_int_equal(mf_mesh_copy(full, &t2, NULL), MF_OK);
    uint32_t kept = 0;
    for (uint32_t t = 0; t < full->triangle_count; t++) {
        const uint32_t *tri = full->triangles + 3 * t;
        int high = 0;
        for (int k = 0; k < 3; k++)
            high |= full->positions[3 * tri[k] + 2] > 0.8f;
        if (!high)
            memcpy(t2->triangles + 3 * kept++, tri, 3 * sizeof *tri);
    }
    t2->triangle_count = kept;
    mf_surface_index *index = index_of(t2);
    mf_refinement *r = refine(t1, t2, index, 0.05, NULL);
    assert_true(r->matched < t1->vertex_count);
    /* Vertex 0, the top pole, is 0.7 from the rim, the nearest t2 has: no
     * match of its own. It moves with the ring around it (the rim's outward
     * push, carried up the cap), rather than staying behind or being
     * pulled down to the rim. */
    const float *top = r->displacements;
    double ring_mean[3] = {0, 0, 0};
    for (uint32_t v = 1; v <= 40; v++) {
        for (int k = 0; k < 3; k++)
            ring_mean[k] += r->displacements[3 * v + k] / 40.0;
    }
    assert_true(top[2] > 0.005f);
    for (int k = 0; k < 3; k++)
        assert_true(fabs(top[k] - ring_mean[k]) < 0.002);
    mf_refinement_free(r);
    mf_surface_index_free(index);
    mf_mesh_free(t1);
    mf_mesh_free(t2);
    mf_mesh_free(full);
}

/* Mean over mesh edges of the difference of the field at the two ends. */
static double roughness(const mf_mesh *mesh, const float *field)
{
    double sum = 0;
    size_t count = 0;
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        for (int e = 0; e < 3; e++) {
            uint32_t a = mesh->triangles[3 * t + e], b = mesh->triangles[3 * t + (e + 1) % 3];
            double d2 = 0;
            for (int k = 0; k < 3; k++) {
                double d = field[3 * a + k] - field[3 * b + k];
                d2 += d * d;
            }
            sum += sqrt(d2);
            count++;
        }
    }
    return sum / (double)count;
}

static void test_smoothing_keeps_the_field_smooth(void **state)
{
    (void)state;
    /* A bumpy t2: every vertex pushed in or out at random by up to 0.02,
     * so closest points jump from vertex to vertex. */
    mf_mesh *t1 = make_sphere(1.0, origin, 24, 48, 0.0, 0);
    mf_mesh *t2 = make_sphere(1.05, origin, 27, 53, 0.2, 0);
    uint64_t seed = 12345;
    for (uint32_t v = 0; v < t2->vertex_count; v++) {
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        double bump = 1.0 + 0.02 * ((double)(seed >> 11) * 0x1.0p-53 * 2 - 1);
        for (int k = 0; k < 3; k++)
            t2->positions[3 * v + k] = (float)(t2->positions[3 * v + k] * bump);
    }
    mf_surface_index *index = index_of(t2);
    mf_refine_options raw, smooth;
    mf_refine_options_default(&raw);
    mf_refine_options_default(&smooth);
    raw.smoothing_passes = 0;
    raw.iterations = 1;
    smooth.iterations = 1;
    mf_refinement *rough = refine(t1, t2, index, 0.05, &raw);
    mf_refinement *smoothed = refine(t1, t2, index, 0.05, &smooth);
    double rough_edges = roughness(t1, rough->displacements), smooth_edges = roughness(t1, smoothed->displacements);
    assert_true(smooth_edges < 0.5 * rough_edges);
    /* Smoothing keeps the common outward growth. */
    double mean_radial = 0;
    for (uint32_t v = 0; v < t1->vertex_count; v++) {
        const float *p = t1->positions + 3 * v, *d = smoothed->displacements + 3 * v;
        mean_radial += (p[0] * d[0] + p[1] * d[1] + p[2] * d[2]) / 1.0;
    }
    mean_radial /= t1->vertex_count;
    print_message("mean radial displacement %.6f\n", mean_radial);
    /* 0.05 apart, less the faceting of the two spheres: 0.0440 measured (was 0.035 .. 0.065). */
    assert_true(mean_radial > 0.040 && mean_radial < 0.048);
    mf_refinement_free(rough);
    mf_refinement_free(smoothed);
    mf_surface_index_free(index);
    mf_mesh_free(t1);
    mf_mesh_free(t2);
}

/* t2's barycentric colour at the point of its surface nearest to p. */
static void surface_color(const mf_mesh *t2, const mf_surface_index *index, const float p[3], double out[3])
{
    const double q[3] = {p[0], p[1], p[2]};
    mf_surface_hit hit;
    assert_true(mf_surface_index_nearest(index, q, INFINITY, &hit));
    const uint32_t *tri = t2->triangles + 3 * (size_t)hit.triangle;
    for (int k = 0; k < 3; k++) {
        out[k] = 0;
        for (int c = 0; c < 3; c++)
            out[k] += hit.barycentric[c] * t2->colors[3 * tri[c] + k];
    }
}

static void test_color_blend_goes_from_t1_to_t2_colours(void **state)
{
    (void)state;
    mf_mesh *t1 = make_sphere(1.0, origin, 16, 32, 0.0, 1);
    mf_mesh *t2 = make_sphere(1.04, origin, 19, 35, 0.1, 1);
    /* t1 in one flat colour, t2 with the smooth one. */
    memset(t1->colors, 30, 3 * (size_t)t1->vertex_count);
    mf_surface_index *index = index_of(t2);
    uint8_t *colors = malloc(3 * (size_t)t1->vertex_count);
    assert_non_null(colors);

    /* Colours only: matches from the uncorrected vertices. */
    mf_refine_options colors_only;
    mf_refine_options_default(&colors_only);
    colors_only.no_displacement = 1;
    mf_refinement *r = refine(t1, t2, index, 0.05, &colors_only);
    assert_non_null(r->target_colors);
    for (size_t i = 0; i < 3 * (size_t)t1->vertex_count; i++)
        assert_true(r->displacements[i] == 0.0f);
    mf_refine_blend_colors(t1, r, 0.0, colors);
    assert_memory_equal(colors, t1->colors, 3 * (size_t)t1->vertex_count);
    mf_refine_blend_colors(t1, r, 1.0, colors);
    for (uint32_t v = 0; v < t1->vertex_count; v++) {
        double expected[3];
        surface_color(t2, index, t1->positions + 3 * v, expected);
        for (int k = 0; k < 3; k++)
            assert_true(fabs(colors[3 * v + k] - expected[k]) <= 0.5 + 1e-9);
    }
    mf_refine_blend_colors(t1, r, 0.5, colors);
    for (size_t i = 0; i < 3 * (size_t)t1->vertex_count; i++)
        assert_true(fabs(colors[i] - 0.5 * (t1->colors[i] + r->target_colors[i])) <= 0.5 + 1e-9);
    mf_refinement_free(r);

    /* With the correction: at s = 1 the colours are t2's where the corrected vertices lie. */
    r = refine(t1, t2, index, 0.05, NULL);
    mf_mesh *end = corrected(t1, r);
    mf_refine_blend_colors(t1, r, 1.0, colors);
    for (uint32_t v = 0; v < t1->vertex_count; v++) {
        double expected[3];
        surface_color(t2, index, end->positions + 3 * v, expected);
        for (int k = 0; k < 3; k++)
            assert_true(fabs(colors[3 * v + k] - expected[k]) <= 3.0);
    }
    mf_mesh_free(end);
    mf_refinement_free(r);

    /* No colours asked for, or none on t1: none given. */
    mf_refine_options no_colors;
    mf_refine_options_default(&no_colors);
    no_colors.no_colors = 1;
    r = refine(t1, t2, index, 0.05, &no_colors);
    assert_null(r->target_colors);
    mf_refinement_free(r);
    free(colors);
    mf_surface_index_free(index);
    mf_mesh_free(t1);
    mf_mesh_free(t2);
}

/* --- A plain reference of the documented algorithm (refine.c's opening
 * comment), written for clarity, not speed: the library's result must be
 * the same to the bit. */

typedef struct reference_rows {
    uint32_t *start, *items; /* each vertex's neighbours, ascending, no repeats */
} reference_rows;

static int compare_u32(const void *x, const void *y)
{
    uint32_t a = *(const uint32_t *)x, b = *(const uint32_t *)y;
    return (a > b) - (a < b);
}

static reference_rows reference_adjacency(const mf_mesh *mesh)
{
    uint32_t n = mesh->vertex_count;
    reference_rows rows = {calloc(n + 1, sizeof(uint32_t)), malloc((6 * (size_t)mesh->triangle_count + 1) * sizeof(uint32_t))};
    uint32_t *count = calloc(n, sizeof *count), *pairs = malloc(12 * (size_t)mesh->triangle_count * sizeof *pairs);
    assert_true(rows.start && rows.items && count && pairs);
    size_t used = 0;
    for (uint32_t t = 0; t < mesh->triangle_count; t++)
        for (int e = 0; e < 3; e++) {
            uint32_t a = mesh->triangles[3 * t + e], b = mesh->triangles[3 * t + (e + 1) % 3];
            if (a == b)
                continue;
            pairs[used++] = a, pairs[used++] = b;
            pairs[used++] = b, pairs[used++] = a;
        }
    uint32_t write = 0;
    for (uint32_t v = 0; v < n; v++) {
        rows.start[v] = write;
        for (size_t i = 0; i < used; i += 2)
            if (pairs[i] == v)
                rows.items[write++] = pairs[i + 1];
        qsort(rows.items + rows.start[v], write - rows.start[v], sizeof(uint32_t), compare_u32);
        uint32_t unique = rows.start[v];
        for (uint32_t i = rows.start[v]; i < write; i++)
            if (i == rows.start[v] || rows.items[i] != rows.items[i - 1])
                rows.items[unique++] = rows.items[i];
        write = unique;
    }
    rows.start[n] = write;
    free(count);
    free(pairs);
    return rows;
}

static void corner_of(const mf_mesh *mesh, uint32_t triangle, int corner, double out[3])
{
    const float *p = mesh->positions + 3 * (size_t)mesh->triangles[3 * (size_t)triangle + (size_t)corner];
    mf_v3_set(out, p[0], p[1], p[2]);
}

static void reference_refine(const mf_mesh *t1, const float *moved, const mf_mesh *t2, const mf_surface_index *index,
                             double scale, int rounds, int passes, float *out_displacements, uint8_t *out_colors,
                             uint32_t *out_matched, double *out_first, double *out_last)
{
    const uint32_t n = t1->vertex_count;
    const double max_distance = 10 * scale, min_dot = 0.3, oblique_cos = cos(60.0 * MF_PI / 180.0),
                 oblique_floor = 0.05 * scale;
    reference_rows rows = reference_adjacency(t1);
    double *position = malloc(3 * n * sizeof(double)), *normal = malloc(3 * n * sizeof(double));
    double *offset = malloc(3 * n * sizeof(double)), *next = malloc(3 * n * sizeof(double));
    double *distance = malloc(n * sizeof(double));
    int *ring = malloc(n * sizeof(int));
    uint32_t *queue = malloc(n * sizeof(uint32_t));
    mf_surface_hit *hits = malloc(n * sizeof *hits);
    float *rounded = malloc(3 * n * sizeof(float));
    assert_true(position && normal && offset && next && distance && ring && queue && hits && rounded);
    for (uint32_t i = 0; i < 3 * n; i++)
        position[i] = moved[i];
    for (uint32_t v = 0; v < n; v++)
        hits[v].triangle = UINT32_MAX;
    /* Area-weighted normals at the moved positions, for every round. */
    {
        for (uint32_t i = 0; i < 3 * n; i++)
            rounded[i] = (float)position[i];
        memset(normal, 0, 3 * n * sizeof(double));
        for (uint32_t t = 0; t < t1->triangle_count; t++) {
            const uint32_t *tri = t1->triangles + 3 * t;
            double a[3], b[3], c[3], ab[3], ac[3], cross[3];
            for (int k = 0; k < 3; k++) {
                a[k] = rounded[3 * tri[0] + k];
                b[k] = rounded[3 * tri[1] + k];
                c[k] = rounded[3 * tri[2] + k];
            }
            mf_v3_sub(ab, b, a);
            mf_v3_sub(ac, c, a);
            mf_v3_cross(cross, ab, ac);
            for (int k = 0; k < 3; k++)
                mf_v3_add(normal + 3 * tri[k], normal + 3 * tri[k], cross);
        }
        for (uint32_t v = 0; v < n; v++)
            mf_v3_normalize(normal + 3 * v);
    }
    for (int round = 0; round < rounds; round++) {
        /* Match. */
        for (uint32_t v = 0; v < n; v++) {
            const double *x = position + 3 * v;
            mf_surface_hit *hit = &hits[v];
            distance[v] = NAN;
            mf_v3_set(offset + 3 * v, 0, 0, 0);
            int found;
            if (hit->triangle != UINT32_MAX) {
                double c[3][3];
                for (int k = 0; k < 3; k++)
                    corner_of(t2, hit->triangle, k, c[k]);
                hit->distance = sqrt(mf_triangle_closest_point(x, c[0], c[1], c[2], hit->point, hit->barycentric));
                found = hit->distance < max_distance;
            } else {
                found = mf_surface_index_nearest(index, x, max_distance, hit);
            }
            if (!found) {
                hit->triangle = UINT32_MAX;
                continue;
            }
            double c[3][3], ab[3], ac[3], target[3];
            for (int k = 0; k < 3; k++)
                corner_of(t2, hit->triangle, k, c[k]);
            mf_v3_sub(ab, c[1], c[0]);
            mf_v3_sub(ac, c[2], c[0]);
            mf_v3_cross(target, ab, ac);
            int has_normal = mf_v3_normalize(target) > 0;
            const double *own = normal + 3 * v;
            if (has_normal && mf_v3_dot(own, own) > 0 && mf_v3_dot(own, target) < min_dot)
                continue;
            mf_v3_sub(offset + 3 * v, hit->point, x);
            if (has_normal && hit->distance > oblique_floor &&
                fabs(mf_v3_dot(offset + 3 * v, target)) < oblique_cos * hit->distance) {
                mf_v3_set(offset + 3 * v, 0, 0, 0);
                continue;
            }
            distance[v] = hit->distance;
        }
        double sum = 0;
        uint32_t matched = 0;
        for (uint32_t v = 0; v < n; v++)
            if (!isnan(distance[v]))
                sum += distance[v], matched++;
        if (round == 0)
            *out_first = matched ? sum / matched : 0.0;
        *out_last = matched ? sum / matched : 0.0;
        *out_matched = matched;
        /* Fill: breadth first from every matched vertex. */
        uint32_t head = 0, tail = 0;
        for (uint32_t v = 0; v < n; v++) {
            ring[v] = isnan(distance[v]) ? -1 : 0;
            if (ring[v] == 0)
                queue[tail++] = v;
        }
        while (head < tail) {
            uint32_t v = queue[head++];
            for (uint32_t i = rows.start[v]; i < rows.start[v + 1]; i++)
                if (ring[rows.items[i]] < 0) {
                    ring[rows.items[i]] = ring[v] + 1;
                    queue[tail++] = rows.items[i];
                }
        }
        for (uint32_t q = 0; q < tail; q++) {
            uint32_t v = queue[q];
            if (ring[v] == 0)
                continue;
            double mean[3] = {0, 0, 0};
            int count = 0;
            for (uint32_t i = rows.start[v]; i < rows.start[v + 1]; i++) {
                uint32_t u = rows.items[i];
                if (ring[u] >= 0 && ring[u] < ring[v]) {
                    mf_v3_add(mean, mean, offset + 3 * u);
                    count++;
                }
            }
            mf_v3_scale(offset + 3 * v, mean, 1.0 / count);
        }
        /* Smooth: Jacobi passes of the umbrella operator, lambda 1/2. */
        for (int pass = 0; pass < passes; pass++) {
            for (uint32_t v = 0; v < n; v++) {
                uint32_t begin = rows.start[v], end = rows.start[v + 1];
                if (begin == end) {
                    mf_v3_copy(next + 3 * v, offset + 3 * v);
                    continue;
                }
                double mean[3] = {0, 0, 0};
                for (uint32_t i = begin; i < end; i++)
                    mf_v3_add(mean, mean, offset + 3 * rows.items[i]);
                mf_v3_scale(mean, mean, 1.0 / (double)(end - begin));
                for (int k = 0; k < 3; k++)
                    next[3 * v + k] = offset[3 * v + k] + 0.5 * (mean[k] - offset[3 * v + k]);
            }
            double *swap = offset;
            offset = next;
            next = swap;
        }
        for (uint32_t i = 0; i < 3 * n; i++)
            position[i] += offset[i];
    }
    for (uint32_t i = 0; i < 3 * n; i++)
        out_displacements[i] = (float)(position[i] - (double)moved[i]);
    for (uint32_t v = 0; v < n; v++) {
        for (int k = 0; k < 3; k++) {
            if (isnan(distance[v])) {
                out_colors[3 * v + k] = t1->colors[3 * v + k];
                continue;
            }
            double value = 0;
            for (int c = 0; c < 3; c++)
                value += hits[v].barycentric[c] * t2->colors[3 * t2->triangles[3 * hits[v].triangle + c] + k];
            value = floor(value + 0.5);
            out_colors[3 * v + k] = (uint8_t)(value < 0 ? 0 : value > 255 ? 255 : value);
        }
    }
    free(rows.start);
    free(rows.items);
    free(position);
    free(normal);
    free(offset);
    free(next);
    free(distance);
    free(ring);
    free(queue);
    free(hits);
    free(rounded);
}

/* The library against the reference: a capped t2 (vertices without a
 * match, filled ring by ring) with a part facing the wrong way, t1 moved
 * off its own positions, colours. */
static void test_result_equals_the_plain_reference(void **state)
{
    (void)state;
    mf_mesh *t1 = make_sphere(1.0, origin, 24, 48, 0.0, 1);
    mf_mesh *full = make_sphere(1.04, origin, 27, 45, 0.1, 1);
    uint32_t kept = 0;
    for (uint32_t t = 0; t < full->triangle_count; t++) {
        const uint32_t *tri = full->triangles + 3 * t;
        int high = 0;
        for (int k = 0; k < 3; k++)
            high |= full->positions[3 * tri[k] + 2] > 0.75f;
        if (!high)
            memmove(full->triangles + 3 * kept++, tri, 3 * sizeof *tri);
    }
    full->triangle_count = kept;
    /* And a small inside-out sphere poking out below: nearest to the
     * bottom vertices, facing the wrong way (the facing test rejects it). */
    const double below[3] = {0, 0, -0.75};
    mf_mesh *inside_out = make_sphere(0.28, below, 8, 16, 0.0, 1);
    for (uint32_t t = 0; t < inside_out->triangle_count; t++) {
        uint32_t *tri = inside_out->triangles + 3 * t, swap = tri[1];
        tri[1] = tri[2], tri[2] = swap;
    }
    mf_mesh *t2 = join_meshes(full, inside_out);
    mf_mesh_free(inside_out);
    mf_mesh_free(full);
    full = t2;
    float *moved = malloc(3 * sizeof(float) * t1->vertex_count);
    assert_non_null(moved);
    for (uint32_t v = 0; v < t1->vertex_count; v++) {
        const float *p = t1->positions + 3 * v;
        moved[3 * v] = p[0] + 0.02f * p[1];
        moved[3 * v + 1] = p[1] - 0.02f * p[0];
        moved[3 * v + 2] = p[2] + 0.01f;
    }
    mf_surface_index *index = index_of(full);
    mf_refinement *r = NULL;
    /* Not the defaults, so the reference follows the options, not a copy of them. */
    mf_refine_options options;
    mf_refine_options_default(&options);
    options.iterations = 5;
    options.smoothing_passes = 3;
    assert_int_equal(mf_refine_compute(t1, moved, full, index, 0.04, &options, &r, NULL), MF_OK);
    float *displacements = malloc(3 * sizeof(float) * t1->vertex_count);
    uint8_t *colors = malloc(3 * (size_t)t1->vertex_count);
    assert_true(displacements && colors);
    uint32_t matched;
    double first = 0, last = 0;
    reference_refine(t1, moved, full, index, 0.04, options.iterations, options.smoothing_passes, displacements,
                     colors, &matched, &first, &last);
    assert_true(matched < t1->vertex_count && matched > t1->vertex_count / 2);
    assert_int_equal(r->matched, matched);
    assert_true(r->first_distance == first && r->last_distance == last);
    assert_memory_equal(r->displacements, displacements, 3 * sizeof(float) * t1->vertex_count);
    assert_memory_equal(r->target_colors, colors, 3 * (size_t)t1->vertex_count);
    /* The inside-out part did meet the facing test: without it, more match. */
    mf_refine_options no_facing_test;
    mf_refine_options_default(&no_facing_test);
    no_facing_test.min_normal_dot = -1;
    mf_refinement *unfiltered = NULL;
    assert_int_equal(mf_refine_compute(t1, moved, full, index, 0.04, &no_facing_test, &unfiltered, NULL), MF_OK);
    assert_true(unfiltered->matched > r->matched);
    mf_refinement_free(unfiltered);
    free(displacements);
    free(colors);
    free(moved);
    mf_refinement_free(r);
    mf_surface_index_free(index);
    mf_mesh_free(t1);
    mf_mesh_free(full);
}

static void test_result_does_not_depend_on_threads(void **state)
{
    (void)state;
    mf_mesh *t1 = make_sphere(1.0, origin, 60, 120, 0.0, 1); /* 7202 vertices: the parallel path */
    mf_mesh *t2 = make_sphere(1.05, origin, 63, 111, 0.2, 1);
    mf_surface_index *index = index_of(t2);
    mf_refinement *results[2];
    for (int run = 0; run < 2; run++) {
        omp_set_num_threads(run + 1);
        results[run] = refine(t1, t2, index, 0.05, NULL);
    }
    omp_set_num_threads(1);
    assert_memory_equal(results[0]->displacements, results[1]->displacements, 3 * sizeof(float) * t1->vertex_count);
    assert_memory_equal(results[0]->target_colors, results[1]->target_colors, 3 * (size_t)t1->vertex_count);
    assert_int_equal(results[0]->matched, results[1]->matched);
    for (int run = 0; run < 2; run++)
        mf_refinement_free(results[run]);
    mf_surface_index_free(index);
    mf_mesh_free(t1);
    mf_mesh_free(t2);
}

static void test_bad_meshes_are_refused(void **state)
{
    (void)state;
    mf_mesh *t1 = make_sphere(1.0, origin, 6, 12, 0.0, 0);
    mf_mesh *t2 = make_sphere(1.0, origin, 6, 12, 0.0, 0);
    mf_surface_index *index = index_of(t2);
    t1->triangles[4] = t1->vertex_count + 3;
    mf_refinement *r = NULL;
    mf_error err;
    assert_int_equal(mf_refine_compute(t1, t1->positions, t2, index, 0.05, NULL, &r, &err), MF_ERROR_INVALID);
    assert_null(r);
    assert_non_null(strstr(err.message, "triangle 1"));
    mf_refinement_free(NULL);
    mf_surface_index_free(index);
    mf_mesh_free(t1);
    mf_mesh_free(t2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_grown_sphere_lands_on_the_larger_sphere),
        cmocka_unit_test(test_shifted_sphere_is_followed),
        cmocka_unit_test(test_far_away_part_is_not_snapped_to),
        cmocka_unit_test(test_surface_facing_away_is_rejected),
        cmocka_unit_test(test_rejected_vertices_take_their_neighbours_offset),
        cmocka_unit_test(test_smoothing_keeps_the_field_smooth),
        cmocka_unit_test(test_color_blend_goes_from_t1_to_t2_colours),
        cmocka_unit_test(test_result_equals_the_plain_reference),
        cmocka_unit_test(test_result_does_not_depend_on_threads),
        cmocka_unit_test(test_bad_meshes_are_refused),
    };
    return MF_TEST_RUN(tests);
}
