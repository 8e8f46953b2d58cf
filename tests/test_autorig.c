/* Tests for the automatic rig (autorig.c, autorig_volume.c): axes and
 * options, the rig of synthetic bodies in many orientations and scales
 * against their true joints, non-human shapes refused with what was found,
 * the segmentation a rig implies, and CesiumMan's front and sides. */
#include "test_support.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/mathx.h"
#include "shapes.h"
#include "tools/synth_internal.h"

static void test_axis_names(void **state)
{
    (void)state;
    assert_int_equal(mf_axis_from_name("y"), MF_AXIS_POS_Y);
    assert_int_equal(mf_axis_from_name("+Y"), MF_AXIS_POS_Y);
    assert_int_equal(mf_axis_from_name("-z"), MF_AXIS_NEG_Z);
    assert_int_equal(mf_axis_from_name("auto"), MF_AXIS_AUTO);
    assert_int_equal(mf_axis_from_name("w"), -1);
    assert_int_equal(mf_axis_from_name("xx"), -1);
    assert_int_equal(mf_axis_from_name(""), -1);
    for (int a = MF_AXIS_POS_X; a <= MF_AXIS_NEG_Z; a++) {
        assert_int_equal(mf_axis_from_name(mf_axis_name((mf_axis)a)), a);
        double v[3];
        mf_axis_vector((mf_axis)a, v);
        assert_float_equal(mf_v3_length(v), 1.0, 0.0);
        double sign = (a - 1) % 2 ? -1.0 : 1.0;
        assert_float_equal(v[(a - 1) / 2], sign, 0.0);
    }
}

/* A synthetic body's frame 0 and its true rig. */
/* Frame 0 of a synthetic body (options o, 2 frames at least) and its rig. */
static mf_mesh *synth_first_frame(const mf_synth_options *o, mf_rig *out_truth)
{
    mf_synth *synth = NULL;
    mf_mesh *mesh = NULL;
    mf_error err;
    if (mf_synth_create(o, &synth, &err) != MF_OK || mf_synth_frame(synth, 0, &mesh, NULL, &err) != MF_OK)
        fail_msg("synth: %s", err.message);
    mf_synth_rest_rig(synth, out_truth);
    mf_synth_free(synth);
    return mesh;
}

/* Frame 0 of the default motion from a start pose, in an outfit. */
static mf_mesh *synth_start(mf_synth_start_pose pose, mf_synth_outfit outfit, mf_rig *out_truth)
{
    mf_synth_options o;
    mf_synth_options_default(&o);
    o.frames = 2;
    o.start_pose = pose;
    o.outfit = outfit;
    return synth_first_frame(&o, out_truth);
}

static mf_mesh *synth_frame0(mf_synth_motion motion, mf_rig *out_truth)
{
    mf_synth_options o;
    mf_synth_options_default(&o);
    o.motion = motion;
    o.frames = 4;
    return synth_first_frame(&o, out_truth);
}

static void test_options_refused(void **state)
{
    (void)state;
    mf_rig truth;
    mf_mesh *mesh = synth_frame0(MF_SYNTH_MOTION_WALK, &truth);
    mf_autorig_options o;
    mf_autorig_result r;
    mf_error err;
    mf_autorig_options_default(&o);
    o.resolution = 8;
    assert_int_equal(mf_autorig(mesh, &o, &r, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "`resolution`"));
    mf_autorig_options_default(&o);
    o.up = MF_AXIS_POS_Y;
    o.facing = MF_AXIS_NEG_Y;
    assert_int_equal(mf_autorig(mesh, &o, &r, &err), MF_ERROR_INVALID);
    assert_non_null(strstr(err.message, "`facing`"));
    mf_mesh_free(mesh);
}

static void rotate(const double m[9], double p[3])
{
    double q[3];
    mf_mat3_apply(m, p, q);
    mf_v3_copy(p, q);
}

static mf_mesh *transformed(const mf_mesh *mesh, const double m[9], double scale)
{
    mf_mesh *copy = mf_shape_transform(mesh, (const double[3]){1, 1, 1}, (const double[3]){0, 0, 0});
    for (size_t v = 0; v < copy->vertex_count; v++) {
        double p[3] = {mesh->positions[3 * v], mesh->positions[3 * v + 1], mesh->positions[3 * v + 2]};
        rotate(m, p);
        for (int a = 0; a < 3; a++)
            copy->positions[3 * v + a] = (float)(scale * p[a]);
    }
    return copy;
}

static void transform_rig(mf_rig *rig, const double m[9], double scale)
{
    for (int j = 0; j < MF_JOINT_COUNT; j++) {
        rotate(m, rig->joints[j]);
        mf_v3_scale(rig->joints[j], rig->joints[j], scale);
    }
    for (int e = 0; e < MF_END_COUNT; e++) {
        rotate(m, rig->ends[e]);
        mf_v3_scale(rig->ends[e], rig->ends[e], scale);
    }
}

/* Mean and max distance of the 15 points, in units of `unit`; with
 * swapped, the subject's left and right exchanged in `got` first. */
static void rig_error(const mf_rig *got, const mf_rig *truth, double unit, int swapped, double *mean, double *max)
{
    static const int joint_mirror[MF_JOINT_COUNT] = {0, 1, 4, 5, 2, 3, 8, 9, 6, 7};
    static const int end_mirror[MF_END_COUNT] = {0, 2, 1, 4, 3};
    double sum = 0, worst = 0;
    for (int j = 0; j < MF_JOINT_COUNT; j++) {
        double d = mf_v3_distance(got->joints[swapped ? joint_mirror[j] : j], truth->joints[j]) / unit;
        sum += d;
        worst = fmax(worst, d);
    }
    for (int e = 0; e < MF_END_COUNT; e++) {
        double d = mf_v3_distance(got->ends[swapped ? end_mirror[e] : e], truth->ends[e]) / unit;
        sum += d;
        worst = fmax(worst, d);
    }
    *mean = sum / (MF_JOINT_COUNT + MF_END_COUNT);
    *max = worst;
}

/* The largest error (units of `unit`) of the two knees. */
static double knees_error(const mf_rig *got, const mf_rig *truth, double unit)
{
    return fmax(mf_v3_distance(got->joints[MF_JOINT_LEFT_KNEE], truth->joints[MF_JOINT_LEFT_KNEE]),
                mf_v3_distance(got->joints[MF_JOINT_RIGHT_KNEE], truth->joints[MF_JOINT_RIGHT_KNEE])) /
           unit;
}

/* The largest error (units of `unit`) of the pelvis, the hips and the knees. */
static double legs_error(const mf_rig *got, const mf_rig *truth, double unit)
{
    static const int joints[5] = {MF_JOINT_TORSO_CENTER, MF_JOINT_LEFT_HIP, MF_JOINT_RIGHT_HIP, MF_JOINT_LEFT_KNEE,
                                  MF_JOINT_RIGHT_KNEE};
    double worst = 0;
    for (int k = 0; k < 5; k++)
        worst = fmax(worst, mf_v3_distance(got->joints[joints[k]], truth->joints[joints[k]]) / unit);
    return worst;
}

/* A rig's errors against the truth, in voxels of a 128 grid over the
 * synthetic body: mean and max of the 15 points, the mean with left and
 * right exchanged, the largest of the pelvis, hips and knees. */
typedef struct rig_errors {
    double mean, max, swapped_mean, legs, knees;
} rig_errors;

/* The rotation by the Euler angles turn (degrees, x y z). */
static void euler_matrix(const double turn[3], double m[9])
{
    double q[4];
    mf_quat_from_euler_xyz(q, turn[0] * MF_PI / 180, turn[1] * MF_PI / 180, turn[2] * MF_PI / 180);
    mf_quat_to_matrix(q, m);
}

/* The rig of mesh turned by m into r, its errors against truth0 turned. */
static void rig_turned(const mf_mesh *mesh, const mf_rig *truth0, const double m[9], mf_autorig_result *r,
                       rig_errors *e)
{
    double unit = 1.05 * 1.7 / 128, swapped_max;
    mf_mesh *turned = transformed(mesh, m, 1.0);
    mf_rig truth = *truth0;
    transform_rig(&truth, m, 1.0);
    mf_error err;
    if (mf_autorig(turned, NULL, r, &err) != MF_OK)
        fail_msg("turned: %s", err.message);
    rig_error(&r->rig, &truth, unit, 0, &e->mean, &e->max);
    rig_error(&r->rig, &truth, unit, 1, &e->swapped_mean, &swapped_max);
    e->legs = legs_error(&r->rig, &truth, unit);
    e->knees = knees_error(&r->rig, &truth, unit);
    mf_mesh_free(turned);
}

static double degrees_between(const double a[3], const double b[3])
{
    double c = mf_v3_dot(a, b) / (mf_v3_length(a) * mf_v3_length(b));
    return acos(fmin(fmax(c, -1), 1)) * 180 / MF_PI;
}

/* The pelvis, hips and knees of the bodies without contact, in voxels of a
 * 128 grid over the body: within this in every case here (measured up to
 * 2.5; with the hips on the legs' paths, which turn in towards each other
 * above the crotch, 3.5 in the crouch and 3.0 in the walk turned). */
#define LEGS_MAX 2.8
/* The knees alone: measured up to 1.0 (at the corners of the legs' paths,
 * which round a bend off on its inner side, 2.5 in the walk and 2.3 in the
 * crouch). */
#define KNEES_MAX 1.4

/* The synthetic walk's frame 0 rigged in axis-aligned and oblique
 * orientations: close to the truth (in voxels of a 128 grid over the body),
 * the subject's left as the left, up and front found. The bounds are those
 * measured with margin (mean 1.3-1.85 voxels, max 6.0, the right elbow;
 * bench/bench_rig.c reports the figures). */
static void test_synth_rig_in_any_orientation(void **state)
{
    (void)state;
    mf_rig truth0;
    mf_mesh *mesh = synth_frame0(MF_SYNTH_MOTION_WALK, &truth0);
    const double turns[][3] = {{0, 0, 0},    {90, 0, 0},    {-90, 0, 0},          {0, 0, 90},
                               {180, 0, 0}, {33, 71, 12}, {-90, 20, 45}, {-63.4, -62.8, 54.3}};
    for (size_t t = 0; t < sizeof turns / sizeof turns[0]; t++) {
        double m[9], up[3] = {0, 1, 0}, front[3] = {0, 0, 1};
        mf_autorig_result r;
        rig_errors e;
        euler_matrix(turns[t], m);
        rig_turned(mesh, &truth0, m, &r, &e);
        rotate(m, up);
        rotate(m, front);
        if (e.mean > 2.0 || e.max > 7.0 || e.legs > LEGS_MAX || e.knees > KNEES_MAX || e.swapped_mean < e.mean ||
            degrees_between(r.up, up) > 15 || degrees_between(r.facing, front) > 30)
            fail_msg("turn %g %g %g: mean %.2f max %.2f voxels (swapped %.2f, pelvis, hips and knees %.2f, knees "
                     "%.2f), up off by %.1f deg, front %.1f deg",
                     turns[t][0], turns[t][1], turns[t][2], e.mean, e.max, e.swapped_mean, e.legs, e.knees,
                     degrees_between(r.up, up), degrees_between(r.facing, front));
        assert_true(r.height > 1.5 && r.height < 1.9);
        assert_int_equal(r.extremity_count >= 5, 1);
        for (int k = 0; k < MF_END_COUNT; k++)
            assert_true(r.rig.has_end[k]);
    }
    mf_mesh_free(mesh);
}

/* The hips' height where the crotch is found below the legs' corners, and
 * where the legs' paths run together below the crotch's level: the
 * standing body turned by bench_rig's rotations 5 and 14 (Shoemake
 * quaternions w x y z). Before: the legs' left and right swapped (the hips
 * at the corners, where the paths had run together into one point: 17
 * voxels off), and the hips low at the legs' corners (8.3 voxels off). */
#define TURNED_LEGS_MAX 3.8 /* measured up to 3.2 */
static void test_hips_in_turned_bodies(void **state)
{
    (void)state;
    mf_rig truth0;
    mf_mesh *mesh = synth_frame0(MF_SYNTH_MOTION_ARMS, &truth0);
    const double turns[2][4] = {{-0.110416102576798, 0.184061490701122, 0.880644361143512, -0.422368513408335},
                                {0.246809878639825, -0.546998940254084, -0.795152970242047, -0.087228419004092}};
    for (int t = 0; t < 2; t++) {
        double m[9];
        mf_quat_to_matrix(turns[t], m);
        mf_autorig_result r;
        rig_errors e;
        rig_turned(mesh, &truth0, m, &r, &e);
        if (e.legs > TURNED_LEGS_MAX || e.swapped_mean < e.mean)
            fail_msg("bench rotation %d: mean %.2f voxels (swapped %.2f), pelvis, hips and knees %.2f", t ? 14 : 5,
                     e.mean, e.swapped_mean, e.legs);
    }
    mf_mesh_free(mesh);
}

/* Units do not matter: the body scaled by 1000 or 1/1000 gets the same rig, scaled. */
static void test_rig_follows_the_scale(void **state)
{
    (void)state;
    mf_rig truth;
    mf_mesh *mesh = synth_frame0(MF_SYNTH_MOTION_ARMS, &truth);
    const double identity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    mf_autorig_result upright, scaled;
    mf_error err;
    assert_int_equal(mf_autorig(mesh, NULL, &upright, &err), MF_OK);
    const double scales[] = {1000.0, 0.001};
    for (int k = 0; k < 2; k++) {
        mf_mesh *copy = transformed(mesh, identity, scales[k]);
        assert_int_equal(mf_autorig(copy, NULL, &scaled, &err), MF_OK);
        double mean, max;
        mf_rig expect = upright.rig;
        transform_rig(&expect, identity, scales[k]);
        rig_error(&scaled.rig, &expect, scales[k] * upright.voxel_size, 0, &mean, &max);
        assert_true(max < 0.5);
        assert_float_equal(scaled.height / scales[k], upright.height, 1e-3 * upright.height);
        mf_mesh_free(copy);
    }
    mf_mesh_free(mesh);
}

/* --up and --facing win over what the body says, and name the sides by them. */
static void test_given_axes(void **state)
{
    (void)state;
    mf_rig truth;
    mf_mesh *mesh = synth_frame0(MF_SYNTH_MOTION_WALK, &truth);
    mf_autorig_options o;
    mf_autorig_options_default(&o);
    o.up = MF_AXIS_POS_Y;
    o.facing = MF_AXIS_NEG_Z; /* the wrong way round: left and right trade places */
    mf_autorig_result r;
    mf_error err;
    assert_int_equal(mf_autorig(mesh, &o, &r, &err), MF_OK);
    assert_int_equal(r.facing_cue, MF_FACING_CUE_GIVEN);
    assert_true(r.facing[2] < -0.9);
    assert_true(r.up[1] > 0.99);
    assert_true(r.rig.joints[MF_JOINT_LEFT_HIP][0] < r.rig.joints[MF_JOINT_RIGHT_HIP][0]);
    o.facing = MF_AXIS_AUTO;
    assert_int_equal(mf_autorig(mesh, &o, &r, &err), MF_OK);
    assert_true(r.rig.joints[MF_JOINT_LEFT_HIP][0] > r.rig.joints[MF_JOINT_RIGHT_HIP][0]);
    assert_int_not_equal(r.facing_cue, MF_FACING_CUE_GIVEN);
    mf_mesh_free(mesh);
}

static void assert_no_person(const mf_mesh *mesh, const char *what)
{
    mf_autorig_result r;
    mf_error err;
    mf_status s = mf_autorig(mesh, NULL, &r, &err);
    if (s != MF_ERROR_INVALID || !strstr(err.message, "no person found"))
        fail_msg("%s: status %d, %s", what, (int)s, s ? err.message : "rigged");
    assert_true(r.extremity_count >= 0 && r.extremity_count <= MF_AUTORIG_MAX_EXTREMITIES);
    char count[32];
    snprintf(count, sizeof count, "%d extremit", r.extremity_count);
    assert_non_null(strstr(err.message, count));
}

static void test_non_human_shapes_fail(void **state)
{
    (void)state;
    mf_mesh *cube = mf_shape_box((const double[3]){0, 0, 0}, (const double[3]){1, 1, 1}, 4);
    mf_mesh *sphere = mf_shape_ico_sphere((const double[3]){0, 0, 0}, 1.0, 3);
    mf_mesh *other = mf_shape_ico_sphere((const double[3]){3, 0, 0}, 0.8, 3);
    mf_mesh *two = mf_shape_merge(sphere, other);
    assert_no_person(cube, "a cube");
    assert_no_person(sphere, "a sphere");
    assert_no_person(two, "two spheres");
    mf_mesh_free(cube);
    mf_mesh_free(sphere);
    mf_mesh_free(other);
    mf_mesh_free(two);
}

/* The segmentation a rig implies: by the true rig, most vertices get the
 * segment the synthetic body gives them. */
static void test_labels_from_the_rig(void **state)
{
    (void)state;
    mf_synth_options o;
    mf_synth_options_default(&o);
    o.frames = 2;
    mf_synth *synth = NULL;
    mf_mesh *mesh = NULL;
    uint8_t *truth = NULL;
    mf_error err;
    assert_int_equal(mf_synth_create(&o, &synth, &err), MF_OK);
    assert_int_equal(mf_synth_frame(synth, 0, &mesh, &truth, &err), MF_OK);
    mf_rig rig;
    mf_synth_rest_rig(synth, &rig);
    uint8_t *labels = malloc(mesh->vertex_count);
    mf_rig_label_vertices(mesh, &rig, labels);
    size_t same = 0, seen[MF_SEGMENT_COUNT] = {0};
    for (size_t v = 0; v < mesh->vertex_count; v++) {
        same += labels[v] == truth[v];
        seen[labels[v]]++;
    }
    assert_true(same > 0.85 * mesh->vertex_count);
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        assert_true(seen[s] > 0);
    free(labels);
    free(truth);
    mf_mesh_free(mesh);
    mf_synth_free(synth);
}

/* The same rig whatever the thread count. */
static void test_rig_is_deterministic(void **state)
{
    (void)state;
    mf_rig truth;
    mf_mesh *mesh = synth_frame0(MF_SYNTH_MOTION_DANCE, &truth);
    mf_autorig_result one, two;
    mf_error err;
    int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    assert_int_equal(mf_autorig(mesh, NULL, &one, &err), MF_OK);
    omp_set_num_threads(2);
    assert_int_equal(mf_autorig(mesh, NULL, &two, &err), MF_OK);
    omp_set_num_threads(threads);
    assert_memory_equal(&one, &two, sizeof one);
    mf_mesh_free(mesh);
}

/* CesiumMan (it has a face and feet): up +y, front +z, no left/right swap,
 * within measured bounds (mean 3.6 voxels). */
static void test_cesiumman_front_and_sides(void **state)
{
    (void)state;
    const char *frame = mf_test_shared("cesiumman-walk/frames/frame_000.ply");
    MF_TEST_SKIP_UNLESS(frame != NULL);
    char mesh_path[2048], rig_path[2048];
    snprintf(mesh_path, sizeof mesh_path, "%s", frame);
    snprintf(rig_path, sizeof rig_path, "%s", mf_test_shared("cesiumman-walk/rig.json"));
    mf_mesh *mesh = NULL;
    mf_rig truth;
    mf_error err;
    assert_int_equal(mf_mesh_read(mesh_path, &mesh, NULL, &err), MF_OK);
    assert_int_equal(mf_rig_read(rig_path, &truth, &err), MF_OK);
    mf_autorig_result r;
    assert_int_equal(mf_autorig(mesh, NULL, &r, &err), MF_OK);
    double up[3] = {0, 1, 0}, front[3] = {0, 0, 1}, mean, max, swapped_mean, swapped_max;
    assert_true(degrees_between(r.up, up) < 15);
    assert_true(degrees_between(r.facing, front) < 30);
    assert_int_equal(r.facing_cue, MF_FACING_CUE_FEET);
    rig_error(&r.rig, &truth, 0.01326, 0, &mean, &max);
    rig_error(&r.rig, &truth, 0.01326, 1, &swapped_mean, &swapped_max);
    double knees = knees_error(&r.rig, &truth, 0.01326);
    if (mean > 4.0 || knees > 2.4 || swapped_mean < mean) /* knees: measured 1.8, 3.2 at the path's corners */
        fail_msg("CesiumMan frame 0: mean %.2f voxels (swapped %.2f), knees %.2f", mean, swapped_mean, knees);
    /* Its large hands end at the wrists, not a hand's length from the
     * fingertips (measured 1.7 and 1.0 voxels); the neck's base where the
     * neck widens into the torso (0.8), not a share above the shoulders. */
    const int ends[] = {MF_END_LEFT_HAND, MF_END_RIGHT_HAND};
    for (int i = 0; i < 2; i++) {
        double e = mf_v3_distance(r.rig.ends[ends[i]], truth.ends[ends[i]]) / 0.01326;
        if (e > 3.0)
            fail_msg("CesiumMan frame 0: %s %.2f voxels off (bound 3)", mf_end_name(ends[i]), e);
    }
    double neck = mf_v3_distance(r.rig.joints[MF_JOINT_NECK], truth.joints[MF_JOINT_NECK]) / 0.01326;
    if (neck > 2.0)
        fail_msg("CesiumMan frame 0: neck %.2f voxels off (bound 2)", neck);
    mf_mesh_free(mesh);
}

/* Start poses without contact, upright: within bounds measured with margin
 * (the T-pose's hips need the crotch: by the legs' corners alone they sit
 * 16 cm low, 4.9 voxels on average). */
static void test_start_poses(void **state)
{
    (void)state;
    const mf_synth_start_pose poses[] = {MF_SYNTH_START_STAND, MF_SYNTH_START_A, MF_SYNTH_START_T,
                                         MF_SYNTH_START_STEP, MF_SYNTH_START_CROUCH};
    const double shoulder_bounds[] = {1.5, 2.0, 2.5, 5.5, 2.0};
    for (size_t k = 0; k < sizeof poses / sizeof poses[0]; k++) {
        mf_rig truth;
        mf_mesh *mesh = synth_start(poses[k], MF_SYNTH_OUTFIT_NONE, &truth);
        mf_autorig_result r;
        mf_error err;
        assert_int_equal(mf_autorig(mesh, NULL, &r, &err), MF_OK);
        double mean, max, swapped_mean, swapped_max;
        double unit = 1.05 * 1.7 / 128;
        rig_error(&r.rig, &truth, unit, 0, &mean, &max);
        rig_error(&r.rig, &truth, unit, 1, &swapped_mean, &swapped_max);
        double legs = legs_error(&r.rig, &truth, unit), knees = knees_error(&r.rig, &truth, unit);
        if (mean > 3.0 || max > 14.0 || legs > LEGS_MAX || knees > KNEES_MAX || swapped_mean < mean)
            fail_msg("pose %s: mean %.2f max %.2f voxels (swapped %.2f, pelvis, hips and knees %.2f, knees %.2f)",
                     mf_synth_start_pose_name(poses[k]), mean, max, swapped_mean, legs, knees);
        /* The shoulders, the neck and the wrists point by point (measured:
         * shoulders 0.1-1.8 voxels, 4.8 the step's right arm, whose elbow is
         * not found; the neck 0.3-1.0; the wrists 0.6-2.4): an arm held out
         * enters the torso at its shoulder, one by the chest at the armpit,
         * below it; the neck's base is where the neck widens. */
        const int points[] = {MF_JOINT_LEFT_SHOULDER, MF_JOINT_RIGHT_SHOULDER, MF_JOINT_NECK};
        for (int i = 0; i < 3; i++) {
            double e = mf_v3_distance(r.rig.joints[points[i]], truth.joints[points[i]]) / unit;
            double bound = points[i] == MF_JOINT_NECK ? 1.5 : shoulder_bounds[k];
            if (e > bound)
                fail_msg("pose %s: %s %.2f voxels off (bound %.1f)", mf_synth_start_pose_name(poses[k]),
                         mf_joint_name(points[i]), e, bound);
        }
        for (int end = MF_END_LEFT_HAND; end <= MF_END_RIGHT_HAND; end++) {
            double e = mf_v3_distance(r.rig.ends[end], truth.ends[end]) / unit;
            if (e > 2.75)
                fail_msg("pose %s: %s %.2f voxels off (bound 2.75)", mf_synth_start_pose_name(poses[k]),
                         mf_end_name(end), e);
        }
        mf_mesh_free(mesh);
    }
}

/* Limbs that touch the body or each other, and a coat over the arms: the
 * extremities alone label these upside down (15 to 60 voxels off); the
 * template fit finds them, upright and turned obliquely, within bounds
 * measured with margin (crossed forearms the loosest: the fit leaves the
 * forearms hanging, 13 voxels off). */
static void test_touching_limbs(void **state)
{
    (void)state;
    /* feet: the ankles' bound where the fit relabels the toes (found 0.7 to
     * 1.6 voxels; the template's own ankles 4 to 5.6). */
    const struct {
        int pose, outfit;
        double mean, max, feet;
    } cases[] = {{MF_SYNTH_START_THIGHS, MF_SYNTH_OUTFIT_NONE, 3.0, 7.0, 2.5},
                 {MF_SYNTH_START_HIPS, MF_SYNTH_OUTFIT_NONE, 3.0, 7.0, 2.5},
                 {MF_SYNTH_START_TOGETHER, MF_SYNTH_OUTFIT_NONE, 3.4, 8.0, 8.0},
                 {MF_SYNTH_START_STAND, MF_SYNTH_OUTFIT_COAT, 3.2, 8.0, 2.5},
                 {MF_SYNTH_START_CROSSED, MF_SYNTH_OUTFIT_NONE, 6.5, 17.0, 2.5}};
    const double turns[][3] = {{0, 0, 0}, {33, 71, 12}};
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        mf_rig truth0;
        mf_mesh *mesh = synth_start((mf_synth_start_pose)cases[k].pose, (mf_synth_outfit)cases[k].outfit, &truth0);
        for (size_t t = 0; t < sizeof turns / sizeof turns[0]; t++) {
            double m[9], unit = 1.05 * 1.7 / 128;
            mf_autorig_result r;
            rig_errors e;
            euler_matrix(turns[t], m);
            rig_turned(mesh, &truth0, m, &r, &e);
            mf_rig truth = truth0;
            transform_rig(&truth, m, 1.0);
            double feet = fmax(mf_v3_distance(r.rig.ends[MF_END_LEFT_FOOT], truth.ends[MF_END_LEFT_FOOT]),
                               mf_v3_distance(r.rig.ends[MF_END_RIGHT_FOOT], truth.ends[MF_END_RIGHT_FOOT])) /
                          unit;
            if (e.mean > cases[k].mean || e.max > cases[k].max || e.swapped_mean < e.mean || feet > cases[k].feet)
                fail_msg("pose %s, outfit %s, turn %g: mean %.2f max %.2f voxels (swapped %.2f), feet %.2f",
                         mf_synth_start_pose_name((mf_synth_start_pose)cases[k].pose),
                         mf_synth_outfit_name((mf_synth_outfit)cases[k].outfit), turns[t][0], e.mean, e.max,
                         e.swapped_mean, feet);
        }
        mf_mesh_free(mesh);
    }
}

/* Measured up to 2.3 and 3.6 voxels (see test_dress). */
#define DRESS_MEAN 2.6
#define DRESS_LEGS_MAX 4.2

/* A dress from the hips to below the knees hides the thighs (the legs'
 * paths meet at its hem): the knees from the visible shins, the hips and
 * the pelvis by the proportions, upright and turned. The hips on the
 * legs' corners inside the skirt (near its hem) were 20 to 34 voxels off,
 * the rig's mean 5 to 10. */
static void test_dress(void **state)
{
    (void)state;
    mf_rig truth0;
    mf_mesh *mesh = synth_start(MF_SYNTH_START_STAND, MF_SYNTH_OUTFIT_DRESS, &truth0);
    const double turns[][3] = {{0, 0, 0}, {90, 0, 0}, {33, 71, 12}, {-63.4, -62.8, 54.3}};
    for (size_t t = 0; t < sizeof turns / sizeof turns[0]; t++) {
        double m[9];
        mf_autorig_result r;
        rig_errors e;
        euler_matrix(turns[t], m);
        rig_turned(mesh, &truth0, m, &r, &e);
        if (e.mean > DRESS_MEAN || e.legs > DRESS_LEGS_MAX || e.swapped_mean < e.mean)
            fail_msg("dress, turn %g %g %g: mean %.2f voxels (swapped %.2f), pelvis, hips and knees %.2f", turns[t][0],
                     turns[t][1], turns[t][2], e.mean, e.swapped_mean, e.legs);
        assert_true(r.joint_unsure[MF_JOINT_LEFT_KNEE] && r.joint_unsure[MF_JOINT_RIGHT_KNEE]);
    }
    mf_mesh_free(mesh);
}

/* pjump-72 is cut at the neck: rigged all the same, said to be headless,
 * its head top at the neck's end and marked unsure; bodies with heads are
 * not. */
static void test_headless_body(void **state)
{
    (void)state;
    const char *frame = mf_test_shared("pjump-72/frames/frame_000.ply");
    MF_TEST_SKIP_UNLESS(frame != NULL);
    mf_mesh *mesh = NULL;
    mf_error err;
    assert_int_equal(mf_mesh_read(frame, &mesh, NULL, &err), MF_OK);
    mf_autorig_result r;
    assert_int_equal(mf_autorig(mesh, NULL, &r, &err), MF_OK);
    assert_true(r.headless);
    assert_true(r.end_unsure[MF_END_HEAD_TOP]);
    const double up[3] = {0, 1, 0};
    assert_true(degrees_between(r.up, up) < 10);
    /* The neck's end lies within a tenth of the height of the body's top. */
    float lo[3], hi[3];
    mf_mesh_compute_bounds(mesh, lo, hi);
    assert_true(r.rig.ends[MF_END_HEAD_TOP][1] > hi[1] - 0.1 * r.height);
    mf_mesh_free(mesh);
    /* A body with a head is not headless. */
    mf_rig truth;
    mesh = synth_frame0(MF_SYNTH_MOTION_WALK, &truth);
    assert_int_equal(mf_autorig(mesh, NULL, &r, &err), MF_OK);
    assert_false(r.headless);
    assert_false(r.end_unsure[MF_END_HEAD_TOP]);
    mf_mesh_free(mesh);
    /* Nor in a dress, whose hips the skirt puts low, so that the head rises
     * only 0.36 trunks above the shoulders, as little as a neck's stub: its
     * skull tells. */
    mf_synth_options o;
    mf_synth_options_default(&o);
    o.frames = 2;
    o.outfit = MF_SYNTH_OUTFIT_DRESS;
    mf_synth *synth = NULL;
    assert_int_equal(mf_synth_create(&o, &synth, &err), MF_OK);
    assert_int_equal(mf_synth_frame(synth, 0, &mesh, NULL, &err), MF_OK);
    assert_int_equal(mf_autorig(mesh, NULL, &r, &err), MF_OK);
    assert_false(r.headless);
    mf_mesh_free(mesh);
    mf_synth_free(synth);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_axis_names),
        cmocka_unit_test(test_options_refused),
        cmocka_unit_test(test_synth_rig_in_any_orientation),
        cmocka_unit_test(test_hips_in_turned_bodies),
        cmocka_unit_test(test_rig_follows_the_scale),
        cmocka_unit_test(test_given_axes),
        cmocka_unit_test(test_non_human_shapes_fail),
        cmocka_unit_test(test_labels_from_the_rig),
        cmocka_unit_test(test_rig_is_deterministic),
        cmocka_unit_test(test_cesiumman_front_and_sides),
        cmocka_unit_test(test_headless_body),
        cmocka_unit_test(test_start_poses),
        cmocka_unit_test(test_touching_limbs),
        cmocka_unit_test(test_dress),
    };
    return MF_TEST_RUN(tests);
}
