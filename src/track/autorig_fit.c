/* The automatic rig's template fit (autorig.c): a standard human of the
 * body's height -- joint heights and limb lengths as shares of the stature
 * (D. A. Winter, Biomechanics and Motor Control of Human Movement, 4th ed.,
 * 2009, fig. 4.1, after Drillis and Contini), built of capsules, its
 * thickness scaled to the body's volume -- is voxelized on the body's
 * lattice and made the reference body, then tracked to the body's own
 * volume (track.c: two-sided cost, lost-limb recovery). The tracker turns
 * each of the template's limbs into the body's pose, also where a limb
 * touches the body or another limb and so has no extremity of its own
 * (hands on the thighs or the hips, arms crossed, legs together), which the
 * extremities cannot show. This is template embedding as in Baran and
 * Popovic's Pinocchio (SIGGRAPH 2007), with the tracker's search over the
 * 10 segments in place of their discrete embedding. The template is tried
 * facing both ways along the body's thinner horizontal axis (its feet point
 * forward), and the better fit is kept. */
#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/internal.h"
#include "base/mathx.h"
#include "track/autorig_internal.h"
#include "volume/volume_internal.h"

/* Heights (shares of the stature) and half widths of the template's joints. */
#define HEAD_TOP 1.0
#define NECK 0.84
#define SHOULDER 0.818
#define SHOULDER_HALF_WIDTH 0.11
#define UPPER_ARM 0.186
#define FOREARM 0.146
#define HAND 0.08 /* wrist to the middle of the fingers */
#define PELVIS 0.563
#define HIP 0.53
#define HIP_HALF_WIDTH 0.056
#define KNEE 0.285
#define ANKLE 0.039
#define FOOT_FORWARD 0.11
/* The arms hang this far out from the body (degrees), so that they start
 * apart from the torso. */
#define ARM_ABDUCTION 12.0
/* Empty border around the template's window, shares of the stature: the
 * template's arms and feet reach beyond a tight body. */
#define TEMPLATE_PAD 0.15
/* Weight of the unexplained surface share against the cost per voxel when
 * the two facings are compared. */
#define UNEXPLAINED_WEIGHT 10.0
#define MAX_CAPSULES 24
/* The fit runs on a grid this many times coarser than the rig's, where the
 * tracker is fast enough (a fit on the rig's own grid from where the coarse
 * one ends moved the joints by as much as it corrected them). */
#define COARSE 2

typedef struct capsule {
    double a[3], b[3], radius; /* voxel coordinates of the body's grid */
} capsule;

typedef struct template_body {
    mf_rig rig;                     /* voxel coordinates of the body's grid until placed */
    capsule parts[MAX_CAPSULES];
    int count;
} template_body;

typedef struct body_frame {
    double base[3];           /* under the centroid, at the body's lowest level (voxels) */
    double up[3], left[3], front[3];
    double height;            /* voxels */
} body_frame;

static void frame_point(const body_frame *f, double height, double left, double forward, double out[3])
{
    for (int a = 0; a < 3; a++)
        out[a] = f->base[a] + f->height * (height * f->up[a] + left * f->left[a] + forward * f->front[a]);
}

static void add_capsule(template_body *t, const double a[3], const double b[3], double radius)
{
    assert(t->count < MAX_CAPSULES);
    capsule *c = &t->parts[t->count++];
    mf_v3_copy(c->a, a);
    mf_v3_copy(c->b, b);
    c->radius = radius;
}

static void place_joints(const body_frame *f, mf_rig *rig)
{
    double ca = cos(ARM_ABDUCTION * MF_PI / 180), sa = sin(ARM_ABDUCTION * MF_PI / 180);
    memset(rig, 0, sizeof *rig);
    frame_point(f, PELVIS, 0, 0, rig->joints[MF_JOINT_TORSO_CENTER]);
    frame_point(f, NECK, 0, 0, rig->joints[MF_JOINT_NECK]);
    frame_point(f, HEAD_TOP, 0, 0, rig->ends[MF_END_HEAD_TOP]);
    for (int side = 0; side < 2; side++) {
        double s = side == 0 ? 1 : -1; /* the left side first */
        int shoulder = side ? MF_JOINT_RIGHT_SHOULDER : MF_JOINT_LEFT_SHOULDER;
        int hip = side ? MF_JOINT_RIGHT_HIP : MF_JOINT_LEFT_HIP;
        int hand = side ? MF_END_RIGHT_HAND : MF_END_LEFT_HAND, foot = side ? MF_END_RIGHT_FOOT : MF_END_LEFT_FOOT;
        frame_point(f, SHOULDER, s * SHOULDER_HALF_WIDTH, 0, rig->joints[shoulder]);
        frame_point(f, SHOULDER - UPPER_ARM * ca, s * (SHOULDER_HALF_WIDTH + UPPER_ARM * sa), 0,
                    rig->joints[shoulder + 1]);
        frame_point(f, SHOULDER - (UPPER_ARM + FOREARM) * ca, s * (SHOULDER_HALF_WIDTH + (UPPER_ARM + FOREARM) * sa),
                    0, rig->ends[hand]);
        frame_point(f, HIP, s * HIP_HALF_WIDTH, 0, rig->joints[hip]);
        frame_point(f, KNEE, s * HIP_HALF_WIDTH, 0, rig->joints[hip + 1]);
        frame_point(f, ANKLE, s * HIP_HALF_WIDTH, 0, rig->ends[foot]);
    }
    memset(rig->has_end, 1, sizeof rig->has_end);
}

/* The flesh on a rig (voxel coordinates of the body's grid): capsules along
 * the bones, radii shares of the stature (height, voxels) times thickness;
 * the head a ball between the neck and the head top, the hands beyond the
 * wrists along the forearms, the feet ahead of the ankles along front. */
static void add_flesh(template_body *t, const double up[3], const double front[3], double height, double thickness)
{
    const double r = thickness * height;
    const mf_rig *g = &t->rig;
    t->count = 0;
    add_capsule(t, g->joints[MF_JOINT_TORSO_CENTER], g->joints[MF_JOINT_NECK], 0.075 * r);
    add_capsule(t, g->joints[MF_JOINT_LEFT_SHOULDER], g->joints[MF_JOINT_RIGHT_SHOULDER], 0.05 * r);
    add_capsule(t, g->joints[MF_JOINT_LEFT_HIP], g->joints[MF_JOINT_RIGHT_HIP], 0.065 * r);
    double head[3], chin[3], neck_up[3];
    mf_v3_sub(neck_up, g->ends[MF_END_HEAD_TOP], g->joints[MF_JOINT_NECK]);
    double head_height = mf_v3_normalize(neck_up);
    for (int a = 0; a < 3; a++) {
        head[a] = g->joints[MF_JOINT_NECK][a] + 0.5625 * head_height * neck_up[a];
        chin[a] = g->joints[MF_JOINT_NECK][a] + 0.06 * height * neck_up[a];
    }
    add_capsule(t, head, head, 0.39 * thickness * head_height);
    add_capsule(t, g->joints[MF_JOINT_NECK], chin, 0.035 * r);
    for (int side = 0; side < 2; side++) {
        int shoulder = side ? MF_JOINT_RIGHT_SHOULDER : MF_JOINT_LEFT_SHOULDER;
        int hip = side ? MF_JOINT_RIGHT_HIP : MF_JOINT_LEFT_HIP;
        int hand = side ? MF_END_RIGHT_HAND : MF_END_LEFT_HAND, foot = side ? MF_END_RIGHT_FOOT : MF_END_LEFT_FOOT;
        double along[3], fingers[3], heel[3], toe[3];
        add_capsule(t, g->joints[shoulder], g->joints[shoulder + 1], 0.028 * r);
        add_capsule(t, g->joints[shoulder + 1], g->ends[hand], 0.022 * r);
        mf_v3_sub(along, g->ends[hand], g->joints[shoulder + 1]);
        mf_v3_normalize(along);
        for (int a = 0; a < 3; a++)
            fingers[a] = g->ends[hand][a] + HAND * height * along[a];
        add_capsule(t, g->ends[hand], fingers, 0.018 * r);
        add_capsule(t, g->joints[hip], g->joints[hip + 1], 0.045 * r);
        add_capsule(t, g->joints[hip + 1], g->ends[foot], 0.03 * r);
        for (int a = 0; a < 3; a++) {
            heel[a] = g->ends[foot][a] - 0.02 * height * up[a];
            toe[a] = heel[a] + FOOT_FORWARD * height * front[a];
        }
        add_capsule(t, heel, toe, 0.02 * r);
    }
}

static double distance_to_segment(const double p[3], const double a[3], const double b[3])
{
    double ab[3], ap[3], closest[3];
    mf_v3_sub(ab, b, a);
    mf_v3_sub(ap, p, a);
    double length2 = mf_v3_dot(ab, ab);
    double t = length2 > 0 ? mf_v3_dot(ap, ab) / length2 : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    mf_v3_scale(closest, ab, t);
    return mf_v3_distance(ap, closest);
}

/* A point of the rig's grid in voxel coordinates of a grid `scale` times
 * coarser (the voxel centres of scale x scale x scale blocks). */
static void to_coarse(const double p[3], int scale, double out[3])
{
    for (int a = 0; a < 3; a++)
        out[a] = (p[a] + 0.5) / scale - 0.5;
}

/* Marks the template's voxels in occupancy (window: the rig's grid scale
 * times coarser, shifted by pad voxels) and returns their count. */
static size_t rasterize(const template_body *t, int scale, const mf_grid *window, int pad, uint8_t *occupancy)
{
    const int32_t *d = window->dims;
    memset(occupancy, 0, mf_grid_voxel_count(window));
    size_t count = 0;
    for (int c = 0; c < t->count; c++) {
        capsule coarse, *k = &coarse;
        to_coarse(t->parts[c].a, scale, coarse.a);
        to_coarse(t->parts[c].b, scale, coarse.b);
        coarse.radius = t->parts[c].radius / scale;
        int32_t lo[3], hi[3];
        for (int a = 0; a < 3; a++) {
            lo[a] = (int32_t)floor(fmin(k->a[a], k->b[a]) - k->radius) + pad;
            hi[a] = (int32_t)ceil(fmax(k->a[a], k->b[a]) + k->radius) + pad;
            lo[a] = lo[a] < 0 ? 0 : lo[a];
            hi[a] = hi[a] >= d[a] ? d[a] - 1 : hi[a];
        }
        for (int32_t z = lo[2]; z <= hi[2]; z++)
            for (int32_t y = lo[1]; y <= hi[1]; y++)
                for (int32_t x = lo[0]; x <= hi[0]; x++) {
                    size_t i = (size_t)x + (size_t)d[0] * ((size_t)y + (size_t)d[1] * (size_t)z);
                    const double p[3] = {x - pad, y - pad, z - pad};
                    if (!occupancy[i] && distance_to_segment(p, k->a, k->b) <= k->radius) {
                        occupancy[i] = 1;
                        count++;
                    }
                }
    }
    return count;
}

static void rig_to_world(const mf_grid *grid, mf_rig *rig)
{
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        mf_grid_voxel_to_world(grid, rig->joints[j], rig->joints[j]);
    for (int e = 0; e < MF_END_COUNT; e++)
        mf_grid_voxel_to_world(grid, rig->ends[e], rig->ends[e]);
}

/* What one fit needs besides the template: the body on the fit's coarser
 * grid, its volume and distance field, the template's window and a buffer
 * on it. */
typedef struct fit_scene {
    const mf__autorig_volume *v;
    int scale;                 /* the fit's grid is the body's, scale times coarser */
    mf_grid grid;
    uint8_t *inside;           /* the body on it */
    size_t count;
    mf_volume *body;
    mf_distance_field *body_field;
    mf_grid window;
    int pad;
    uint8_t *occupancy;
} fit_scene;

/* The body's volume and distance field on the fit's grid, made on the
 * first fit (the overlap of the unfitted template needs neither). */
static mf_status body_volume(fit_scene *sc, mf_error *err)
{
    if (sc->body_field)
        return MF_OK;
    mf_status s = sc->body ? MF_OK : mf__volume_from_occupancy(&sc->grid, sc->inside, &sc->body, err);
    if (s == MF_OK)
        s = mf_distance_build(sc->body, MF_DISTANCE_L1, &sc->body_field, err);
    return s;
}

/* Tracks the template from its own volume (frame 0) to the body's. */
static mf_status track_template(fit_scene *sc, const mf_rig *rest, mf_motion_frame *out, mf_error *err)
{
    mf_volume *volume = NULL;
    mf_distance_field *field = NULL;
    mf_reference_body *reference = NULL;
    mf_tracker *tracker = NULL;
    mf_track_options o;
    mf_track_options_default(&o);
    o.threads = 1;
    mf_motion_frame first;
    mf_status s = body_volume(sc, err);
    if (s == MF_OK)
        s = mf__volume_from_occupancy(&sc->window, sc->occupancy, &volume, err);
    if (s == MF_OK)
        s = mf_distance_build(volume, MF_DISTANCE_L1, &field, err);
    if (s == MF_OK)
        s = mf_reference_build_from_rig(volume, rest, &reference, err);
    if (s == MF_OK)
        s = mf_tracker_create(reference, &o, &tracker, err);
    if (s == MF_OK)
        s = mf_tracker_track_frame(tracker, volume, field, &first, err);
    if (s == MF_OK)
        s = mf_tracker_track_frame(tracker, sc->body, sc->body_field, out, err);
    mf_tracker_free(tracker);
    mf_reference_free(reference);
    mf_distance_free(field);
    mf_volume_free(volume);
    return s;
}

/* Fleshes out t->rig (voxel coordinates) as thick as the body -- capsule
 * volumes grow with the square of their radius -- into sc->occupancy.
 * Returns the thickness; out_count: the template's voxels. */
static double flesh_like_body(const fit_scene *sc, template_body *t, const double up[3], const double front[3],
                              double height, size_t *out_count)
{
    double thickness = 1.0;
    for (int round = 0; round < 3; round++) {
        add_flesh(t, up, front, height, thickness);
        size_t count = rasterize(t, sc->scale, &sc->window, sc->pad, sc->occupancy);
        thickness *= sqrt((double)sc->count / (double)(count ? count : 1));
    }
    add_flesh(t, up, front, height, thickness);
    *out_count = rasterize(t, sc->scale, &sc->window, sc->pad, sc->occupancy);
    return thickness;
}

/* The template of t->rig, as thick as the body, fitted. */
static mf_status fit_flesh(fit_scene *sc, template_body *t, const double up[3], const double front[3],
                           double height, mf__autorig_fit *out, mf_error *err)
{
    size_t count;
    double thickness = flesh_like_body(sc, t, up, front, height, &count);
    mf_rig rest = t->rig;
    rig_to_world(&sc->v->grid, &rest);
    mf_motion_frame fitted;
    mf_status s = track_template(sc, &rest, &fitted, err);
    if (s != MF_OK)
        return s;
    out->rig = fitted.posed;
    memset(out->rig.has_end, 1, sizeof out->rig.has_end);
    out->cost = fitted.fit.cost;
    out->unexplained = fitted.fit.unexplained;
    memcpy(out->segment_cost, fitted.cost, sizeof out->segment_cost);
    mf_v3_copy(out->front, front);
    out->thickness = thickness;
    return MF_OK;
}

/* The standard template facing along the frame's front, fitted. */
static mf_status fit_facing(fit_scene *sc, const body_frame *frame, mf__autorig_fit *out, mf_error *err)
{
    template_body t;
    place_joints(frame, &t.rig);
    return fit_flesh(sc, &t, frame->up, frame->front, frame->height, out, err);
}

void mf__autorig_principal_axes(const mf__autorig_volume *v, double centroid[3], double axes[3][3])
{
    double sum[3] = {0, 0, 0}, m[9] = {0}, values[3];
    for (size_t i = 0; i < v->count; i++) {
        double p[3];
        mf__autorig_voxel_point(v, v->voxels[i], p);
        mf_v3_add(sum, sum, p);
    }
    mf_v3_scale(centroid, sum, 1.0 / (double)v->count);
    for (size_t i = 0; i < v->count; i++) {
        double p[3];
        mf__autorig_voxel_point(v, v->voxels[i], p);
        mf_v3_sub(p, p, centroid);
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                m[3 * a + b] += p[a] * p[b];
    }
    mf_mat3_symmetric_eigen(m, values, axes);
}

/* The body's frame for the template: up as given, the front along the
 * body's thinner horizontal axis (sign as front_sign), the base under the
 * centroid at the lowest body voxel along up. */
static void body_frame_for(const mf__autorig_volume *v, const double up[3], const double *front, double front_sign,
                           body_frame *out)
{
    double centroid[3], axes[3][3];
    mf__autorig_principal_axes(v, centroid, axes);
    mf_v3_copy(out->up, up);
    mf_v3_normalize(out->up);
    if (front) {
        mf_v3_copy(out->front, front);
    } else {
        /* The horizontal axis with less spread: of the two principal axes
         * least along up, the one of smaller spread that still stands across
         * up (axes are sorted by spread). */
        int pick = fabs(mf_v3_dot(axes[2], out->up)) < 0.7 ? 2 : 1;
        mf_v3_copy(out->front, axes[pick]);
    }
    double along = mf_v3_dot(out->front, out->up);
    for (int a = 0; a < 3; a++)
        out->front[a] = front_sign * (out->front[a] - along * out->up[a]);
    mf_v3_normalize(out->front);
    mf_v3_cross(out->left, out->up, out->front);
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < v->count; i++) {
        double p[3];
        mf__autorig_voxel_point(v, v->voxels[i], p);
        double h = mf_v3_dot(p, out->up);
        lo = fmin(lo, h);
        hi = fmax(hi, h);
    }
    /* The lowest and highest voxel centres lie half a voxel inside the surface. */
    out->height = hi - lo + 1;
    double c = mf_v3_dot(centroid, out->up);
    for (int a = 0; a < 3; a++)
        out->base[a] = centroid[a] + (lo - 0.5 - c) * out->up[a];
}

/* The body on the fit's grid: a coarse voxel is in it when at least half
 * of its block is. */
static size_t coarsen(const mf__autorig_volume *v, int scale, const mf_grid *coarse, uint8_t *out)
{
    const int32_t *f = v->grid.dims, *c = coarse->dims;
    size_t count = 0;
    for (int32_t z = 0; z < c[2]; z++)
        for (int32_t y = 0; y < c[1]; y++)
            for (int32_t x = 0; x < c[0]; x++) {
                int in = 0;
                for (int32_t k = scale * z; k < scale * (z + 1) && k < f[2]; k++)
                    for (int32_t j = scale * y; j < scale * (y + 1) && j < f[1]; j++)
                        for (int32_t i = scale * x; i < scale * (x + 1) && i < f[0]; i++)
                            in += v->inside[(size_t)i + (size_t)f[0] * ((size_t)j + (size_t)f[1] * (size_t)k)] != 0;
                int keep = 2 * in >= scale * scale * scale;
                out[(size_t)x + (size_t)c[0] * ((size_t)y + (size_t)c[1] * (size_t)z)] = (uint8_t)keep;
                count += (size_t)keep;
            }
    return count;
}

static mf_status scene_open(const mf__autorig_volume *v, int scale, double height, fit_scene *sc, mf_error *err)
{
    memset(sc, 0, sizeof *sc);
    sc->v = v;
    sc->scale = scale;
    sc->grid = v->grid;
    sc->grid.voxel_size *= scale;
    for (int a = 0; a < 3; a++)
        sc->grid.dims[a] = (v->grid.dims[a] + scale - 1) / scale;
    sc->pad = (int)ceil(TEMPLATE_PAD * height / scale);
    sc->window = sc->grid;
    for (int a = 0; a < 3; a++) {
        sc->window.origin[a] -= sc->pad * sc->grid.voxel_size;
        sc->window.dims[a] += 2 * sc->pad;
    }
    sc->inside = malloc(mf_grid_voxel_count(&sc->grid));
    sc->occupancy = malloc(mf_grid_voxel_count(&sc->window));
    if (!sc->inside || !sc->occupancy)
        return mf__error_set(err, MF_ERROR_NOMEM, "automatic rig: out of memory for the template");
    sc->count = coarsen(v, scale, &sc->grid, sc->inside);
    if (sc->count == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "automatic rig: the body is too thin for the template fit");
    return MF_OK;
}

static void scene_close(fit_scene *sc)
{
    mf_volume_free(sc->body);
    mf_distance_free(sc->body_field);
    free(sc->inside);
    free(sc->occupancy);
}

mf_status mf__autorig_fit_template(const mf__autorig_volume *v, const double up[3], const double *front,
                                   mf__autorig_fit *out, mf_error *err)
{
    body_frame frames[2];
    body_frame_for(v, up, front, 1, &frames[0]);
    body_frame_for(v, up, front, -1, &frames[1]);
    fit_scene sc;
    mf_status s = scene_open(v, COARSE, frames[0].height, &sc, err);
    double best = INFINITY;
    int found = 0;
    for (int k = 0; k < (front ? 1 : 2) && s == MF_OK; k++) {
        mf__autorig_fit fit;
        mf_status f = fit_facing(&sc, &frames[k], &fit, err);
        if (f == MF_ERROR_INVALID)
            continue; /* the tracker refused the template facing this way: the other may do */
        s = f;
        double score = s == MF_OK ? fit.cost + UNEXPLAINED_WEIGHT * fit.unexplained : INFINITY;
        if (score < best) {
            best = score;
            *out = fit;
            found = 1;
        }
    }
    scene_close(&sc);
    return s == MF_OK && !found ? MF_ERROR_INVALID : s;
}

mf_status mf__autorig_fit_rig(const mf__autorig_volume *v, const mf_rig *rig, const double up[3],
                              const double front[3], mf__autorig_fit *out, mf_error *err)
{
    body_frame frame;
    body_frame_for(v, up, front, 1, &frame);
    fit_scene sc;
    mf_status s = scene_open(v, COARSE, frame.height, &sc, err);
    if (s == MF_OK) {
        template_body t;
        t.rig = *rig;
        s = fit_flesh(&sc, &t, frame.up, frame.front, frame.height, out, err);
    }
    scene_close(&sc);
    return s;
}

double mf__autorig_template_overlap(const mf__autorig_volume *v, const double up[3], mf_error *err)
{
    body_frame frame;
    body_frame_for(v, up, NULL, 1, &frame);
    fit_scene sc;
    double overlap = -1;
    if (scene_open(v, COARSE, frame.height, &sc, err) == MF_OK) {
        template_body t;
        place_joints(&frame, &t.rig);
        size_t count;
        flesh_like_body(&sc, &t, frame.up, frame.front, frame.height, &count);
        /* The body's voxels are the window's, shifted by pad. */
        const int32_t *g = sc.grid.dims, *w = sc.window.dims;
        size_t both = 0;
        for (int32_t z = 0; z < g[2]; z++)
            for (int32_t y = 0; y < g[1]; y++)
                for (int32_t x = 0; x < g[0]; x++)
                    both += sc.inside[(size_t)x + (size_t)g[0] * ((size_t)y + (size_t)g[1] * (size_t)z)] &&
                            sc.occupancy[(size_t)(x + sc.pad) +
                                         (size_t)w[0] * ((size_t)(y + sc.pad) + (size_t)w[1] * (size_t)(z + sc.pad))];
        overlap = (double)both / (double)(count + sc.count - both);
    }
    scene_close(&sc);
    return overlap;
}
