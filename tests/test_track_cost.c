/* Tests for the tracker's cost of one candidate motion (track_cost.c): the
 * mirror term's cap in every sampling mode (nearest / trilinear, L1 /
 * Euclidean), and the trilinear samples between voxels, on hand-made
 * one-row fields whose values are known exactly. */
#include "test_support.h"

#include <math.h>
#include <string.h>

#include "track/track_internal.h"

#define ROW 16

/* A row of ROW voxels along x: the frame's field is 0 everywhere (the
 * segment's one reference voxel, at the joint, costs nothing), the segment
 * box's field is the distance x to the segment at x = 0. The float fields
 * are followed by NaNs: a sample that reads past the row's end, even with
 * weight 0, turns the cost into NaN. */
typedef struct cost_fixture {
    uint16_t frame_l1[ROW], box_l1[ROW];
    float frame_euclidean[4 * ROW], box_euclidean[4 * ROW];
    double reference[3], surface[3];
    mf__segment_problem problem;
} cost_fixture;

static void fixture_init(cost_fixture *f, int euclidean, int trilinear, double surface_x, double cap)
{
    memset(f, 0, sizeof *f);
    for (int i = 0; i < ROW; i++) {
        f->frame_l1[i] = 0;
        f->box_l1[i] = (uint16_t)i;
    }
    for (int i = 0; i < 4 * ROW; i++) {
        f->frame_euclidean[i] = i < ROW ? 0.0f : NAN;
        f->box_euclidean[i] = i < ROW ? (float)i : NAN;
    }
    const int32_t dims[3] = {ROW, 1, 1};
    mf__segment_problem *p = &f->problem;
    p->point_count = 1;
    p->relative_points = f->reference;
    p->trilinear = trilinear;
    memcpy(p->frame.dims, dims, sizeof dims);
    for (int a = 0; a < 3; a++)
        p->frame_top[a] = dims[a] - 1;
    memcpy(p->box.dims, dims, sizeof dims);
    if (euclidean) {
        p->frame.euclidean = f->frame_euclidean;
        p->box.euclidean = f->box_euclidean;
    } else {
        p->frame.l1 = f->frame_l1;
        p->box.l1 = f->box_l1;
    }
    f->surface[0] = surface_x;
    p->surface_count = 1;
    p->relative_surface = f->surface;
    p->reverse_weight = 0.5;
    p->cap = cap;
}

static const double IDENTITY[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
static const double NO_TRANSLATION[3] = {0, 0, 0};

/* A frame surface voxel 10 voxels from the segment costs the cap (3), not
 * 10: far-away parts cannot dominate. In all four sampling modes. */
static void test_mirror_term_is_capped_in_every_mode(void **state)
{
    (void)state;
    for (int euclidean = 0; euclidean < 2; euclidean++) {
        for (int trilinear = 0; trilinear < 2; trilinear++) {
            cost_fixture f;
            fixture_init(&f, euclidean, trilinear, 10.0, 3.0);
            double cost = mf__segment_cost(&f.problem, IDENTITY, NO_TRANSLATION, INFINITY);
            print_message("%s %s: cost %.9g (0 + 0.5 x min(10, cap 3))\n", euclidean ? "euclidean" : "l1",
                          trilinear ? "trilinear" : "nearest", cost);
            assert_true(fabs(cost - 0.5 * 3.0) < 1e-12);
            /* Below the cap the distance itself counts. */
            fixture_init(&f, euclidean, trilinear, 2.0, 3.0);
            cost = mf__segment_cost(&f.problem, IDENTITY, NO_TRANSLATION, INFINITY);
            assert_true(fabs(cost - 0.5 * 2.0) < 1e-12);
        }
    }
}

/* Trilinear sampling reads between voxels (2.25 at x = 2.25); nearest takes
 * the voxel the point rounds to (2). A bound below the cost gives INFINITY. */
static void test_trilinear_samples_between_voxels(void **state)
{
    (void)state;
    for (int euclidean = 0; euclidean < 2; euclidean++) {
        cost_fixture f;
        fixture_init(&f, euclidean, 1, 2.25, 3.0);
        double cost = mf__segment_cost(&f.problem, IDENTITY, NO_TRANSLATION, INFINITY);
        assert_true(fabs(cost - 0.5 * 2.25) < 1e-12);
        fixture_init(&f, euclidean, 0, 2.25, 3.0);
        cost = mf__segment_cost(&f.problem, IDENTITY, NO_TRANSLATION, INFINITY);
        assert_true(fabs(cost - 0.5 * 2.0) < 1e-12);
        /* At the row's last voxel (15) the sample blends with itself: capped at 20. */
        fixture_init(&f, euclidean, 1, 15.0, 20.0);
        cost = mf__segment_cost(&f.problem, IDENTITY, NO_TRANSLATION, INFINITY);
        assert_true(fabs(cost - 0.5 * 15.0) < 1e-12);
        fixture_init(&f, euclidean, 1, 10.0, 3.0);
        assert_true(isinf(mf__segment_cost(&f.problem, IDENTITY, NO_TRANSLATION, 1.0)));
    }
}

/* The reference voxel moved off the frame's row (its window) is charged the
 * nearest row voxel's distance plus its L1 steps to it; the surface voxel
 * moved by the inverse motion reads the box there. */
static void test_translation_moves_both_terms(void **state)
{
    (void)state;
    cost_fixture f;
    const double up[3] = {0, 5, 0}, along[3] = {2, 0, 0}, beyond[3] = {-3, 4, 0};
    /* Off the row in y: the reference voxel is 5 steps beyond the row's
     * voxel at distance 0 (5), the surface voxel maps back to y = -5,
     * outside the box too (charged the cap). The same in every mode, and in
     * the L1 ones by the L1 steps (3 + 4) off a corner of the row. */
    for (int mode = 0; mode < 4; mode++) {
        fixture_init(&f, mode / 2, mode % 2, 6.0, 8.0);
        double cost = mf__segment_cost(&f.problem, IDENTITY, up, INFINITY);
        assert_true(fabs(cost - (5 + 0.5 * 8.0)) < 1e-12);
        cost = mf__segment_cost(&f.problem, IDENTITY, beyond, INFINITY);
        assert_true(fabs(cost - ((mode / 2 ? 5 : 7) + 0.5 * 8.0)) < 1e-12);
    }
    fixture_init(&f, 0, 1, 6.0, 8.0);
    double cost;
    /* Along x by 2: the frame reads 0 at x = 2, the surface voxel maps back to 4. */
    cost = mf__segment_cost(&f.problem, IDENTITY, along, INFINITY);
    assert_true(fabs(cost - 0.5 * 4.0) < 1e-12);
}

/* The segment's own distance field is built in a box padded by more than
 * the cap: a one-voxel segment at (10, 10, 10) of a 24^3 grid, frame surface
 * voxels 4 and 5 (L1) away read 4 and 5 under a cap of 6, not the cap. */
static void test_segment_box_reaches_the_cap(void **state)
{
    (void)state;
    enum { N = 24 };
    static uint16_t frame_l1[N * N * N];
    static uint8_t rest_labels[N * N * N];
    memset(frame_l1, 0, sizeof frame_l1);
    memset(rest_labels, 255, sizeof rest_labels);
    const size_t centre = 10 + (size_t)N * (10 + (size_t)N * 10);
    rest_labels[centre] = MF_SEGMENT_TORSO;
    double reference[3] = {0, 0, 0};
    mf__segment_problem p;
    memset(&p, 0, sizeof p);
    p.point_count = 1;
    p.relative_points = reference;
    p.joint[0] = p.joint[1] = p.joint[2] = 10;
    p.frame.l1 = frame_l1;
    p.frame.dims[0] = p.frame.dims[1] = p.frame.dims[2] = N;
    p.frame_top[0] = p.frame_top[1] = p.frame_top[2] = N - 1;
    p.reverse_weight = 1;
    p.cap = 6;
    mf__segment_shape shape;
    memset(&shape, 0, sizeof shape);
    shape.rest_labels = rest_labels;
    shape.dims[0] = shape.dims[1] = shape.dims[2] = N;
    shape.member_count = 1;
    shape.segments[0] = MF_SEGMENT_TORSO;
    memcpy(shape.rotations[0], IDENTITY, sizeof IDENTITY);
    mf__segment_box box;
    memset(&box, 0, sizeof box);
    assert_int_equal(mf__segment_box_build(&box, &p, MF_DISTANCE_L1, &shape, 0, NULL), MF_OK);
    const double surfaces[3][3] = {{4, 0, 0}, {0, -3, 2}, {0, 0, 9}};
    const double expected[3] = {4, 5, 6};
    for (int k = 0; k < 3; k++) {
        p.surface_count = 1;
        p.relative_surface = surfaces[k];
        for (int trilinear = 0; trilinear < 2; trilinear++) {
            p.trilinear = trilinear;
            double cost = mf__segment_cost(&p, IDENTITY, NO_TRANSLATION, INFINITY);
            if (fabs(cost - expected[k]) > 1e-12)
                fail_msg("surface voxel %d (%s): cost %g, expected %g", k, trilinear ? "trilinear" : "nearest", cost,
                         expected[k]);
        }
    }
    mf__segment_box_free(&box);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mirror_term_is_capped_in_every_mode),
        cmocka_unit_test(test_trilinear_samples_between_voxels),
        cmocka_unit_test(test_translation_moves_both_terms),
        cmocka_unit_test(test_segment_box_reaches_the_cap),
    };
    return MF_TEST_RUN(tests);
}
