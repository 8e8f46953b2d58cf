/* The preview of an automatic rig (issue 15): a picture a person checks at
 * a glance before a run is built on the rig. The frame of the rig is the
 * body's own -- x' the subject's left (up x facing), y' up, z' the facing --
 * so the mesh is turned into it and drawn by the existing renderer (the
 * z-buffer scan converter of render.c, after Catmull 1974 and Pineda 1988)
 * in its front and side views, whatever the capture's orientation; the
 * bones, joints and arrows are drawn on the same samples through its overlay
 * hook, the labels with the caption font of render_image.c. Labels are placed
 * greedily (the first free spot of a few around the joint, as in the simplest
 * point-feature labelling schemes; Christensen, Marks and Shieber 1995). */
#include <assert.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/mathx.h"
#include "tools/render_internal.h"

enum {
    MIN_SIZE = 64,
    MAX_SIZE = 4096,
    WRITE_SIZE = 512,
    POINT_COUNT = MF_JOINT_COUNT + MF_END_COUNT, /* joints, then ends */
    MAX_POINTS = POINT_COUNT > MF_AUTORIG_MAX_EXTREMITIES ? POINT_COUNT : MF_AUTORIG_MAX_EXTREMITIES,
    MAX_LABELS = MAX_POINTS + 8,
    LINE_SIZE = 320,
    MAX_LINES = 4,
};

/* Pixel sizes at 512 pixels a view; they scale with the view. */
static const double MARGIN_SHARE = 0.11;
static const double BONE_RADIUS = 1.6;
static const double JOINT_RADIUS = 4.5;
static const double RING_RADIUS = 9.0;
static const double EXTREMITY_RADIUS = 8.0;
static const double ARROW_RADIUS = 1.4;
static const double ARROW_HEAD = 11.0;
/* The facing arrow, from the middle of the torso, as a share of the height. */
static const double FACING_ARROW_SHARE = 0.3;
/* up and facing closer than this (|cos|) give no frame. */
static const double MAX_UP_FACING_COS = 0.99;

static const uint8_t WHITE[3] = {255, 255, 255};
static const uint8_t LEFT_COLOR[3] = {20, 90, 235};   /* the subject's left: blue */
static const uint8_t RIGHT_COLOR[3] = {225, 30, 30};  /* the subject's right: red */
static const uint8_t CENTRE_COLOR[3] = {20, 150, 60}; /* pelvis, neck, head: green */
static const uint8_t RING_COLOR[3] = {255, 140, 0};   /* unsure: orange */
static const uint8_t UNSURE_TEXT[3] = {215, 105, 0};
static const uint8_t EXTREMITY_COLOR[3] = {190, 0, 190};
static const uint8_t INK[3] = {45, 45, 45};
static const uint8_t FAILURE_TEXT[3] = {200, 20, 20};
static const uint8_t SEPARATOR[3] = {210, 210, 210};

/* The 15 points: label and side (+1 the subject's left, -1 right, 0 centre). */
static const struct {
    const char *label;
    int side;
} POINTS[POINT_COUNT] = {
    {"pelvis", 0},     {"neck", 0},      {"L shoulder", 1}, {"L elbow", 1}, {"R shoulder", -1},
    {"R elbow", -1},   {"L hip", 1},     {"L knee", 1},     {"R hip", -1},  {"R knee", -1},
    {"head", 0},       {"L hand", 1},    {"R hand", -1},    {"L foot", 1},  {"R foot", -1},
};

/* The bones, as pairs of points; a bone takes the side of its second point. */
#define END_POINT(e) (MF_JOINT_COUNT + (e))
static const int BONES[][2] = {
    {MF_JOINT_TORSO_CENTER, MF_JOINT_NECK},          {MF_JOINT_TORSO_CENTER, MF_JOINT_LEFT_HIP},
    {MF_JOINT_TORSO_CENTER, MF_JOINT_RIGHT_HIP},     {MF_JOINT_NECK, MF_JOINT_LEFT_SHOULDER},
    {MF_JOINT_NECK, MF_JOINT_RIGHT_SHOULDER},        {MF_JOINT_NECK, END_POINT(MF_END_HEAD_TOP)},
    {MF_JOINT_LEFT_SHOULDER, MF_JOINT_LEFT_ELBOW},   {MF_JOINT_LEFT_ELBOW, END_POINT(MF_END_LEFT_HAND)},
    {MF_JOINT_RIGHT_SHOULDER, MF_JOINT_RIGHT_ELBOW}, {MF_JOINT_RIGHT_ELBOW, END_POINT(MF_END_RIGHT_HAND)},
    {MF_JOINT_LEFT_HIP, MF_JOINT_LEFT_KNEE},         {MF_JOINT_LEFT_KNEE, END_POINT(MF_END_LEFT_FOOT)},
    {MF_JOINT_RIGHT_HIP, MF_JOINT_RIGHT_KNEE},       {MF_JOINT_RIGHT_KNEE, END_POINT(MF_END_RIGHT_FOOT)},
};

/* What is drawn, in the rig's frame. */
typedef struct scene {
    int failed;
    int mesh_axes;               /* failed with no up and facing: drawn in the mesh's axes */
    int count;                   /* POINT_COUNT, or the extremities when failed */
    double points[MAX_POINTS][3];
    uint8_t present[MAX_POINTS]; /* an end the rig does not have is not drawn */
    uint8_t unsure[MAX_POINTS];
    double facing_from[3], facing_to[3];
    double k;                    /* pixel sizes: view side / 512 */
    int text_scale;
} scene;

/* One view being drawn: the overlay hook's argument. */
typedef struct view_pass {
    const scene *scene;
    mf_render_view view;
} view_pass;

typedef struct rect {
    int x0, y0, x1, y1; /* x1, y1 exclusive */
} rect;

static const uint8_t *side_color(int side)
{
    return side > 0 ? LEFT_COLOR : side < 0 ? RIGHT_COLOR : CENTRE_COLOR;
}

void mf__rig_preview_get_color(mf__rig_ink ink, uint8_t out_rgb[3])
{
    static const uint8_t *const inks[] = {LEFT_COLOR, RIGHT_COLOR, CENTRE_COLOR, RING_COLOR, EXTREMITY_COLOR};
    assert((unsigned)ink < sizeof inks / sizeof inks[0]);
    memcpy(out_rgb, inks[ink], 3);
}

static int finite3(const double p[3])
{
    return isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2]);
}

/* ---------------------------------------------------------------------
 * The rig's frame
 * ------------------------------------------------------------------- */

/* axes[0] = the subject's left, axes[1] = up, axes[2] = facing (rows of
 * the rotation into the rig's frame). The facing is made perpendicular to up,
 * and left = up x facing keeps the frame right-handed (a rotation, never a
 * mirror: for up +y and facing +z the left is +x). Returns 0 when up and
 * facing give no frame. */
static int rig_frame(const double up[3], const double facing[3], double axes[3][3])
{
    if (!finite3(up) || !finite3(facing))
        return 0;
    double u[3], f[3];
    mf_v3_copy(u, up);
    mf_v3_copy(f, facing);
    if (mf_v3_normalize(u) == 0.0 || mf_v3_normalize(f) == 0.0 || fabs(mf_v3_dot(u, f)) > MAX_UP_FACING_COS)
        return 0;
    double along[3];
    mf_v3_scale(along, u, mf_v3_dot(u, f));
    mf_v3_sub(f, f, along);
    mf_v3_normalize(f);
    mf_v3_cross(axes[0], u, f);
    mf_v3_copy(axes[1], u);
    mf_v3_copy(axes[2], f);
    return 1;
}

static void to_frame(const double axes[3][3], const double p[3], double out[3])
{
    double q[3] = {p[0], p[1], p[2]};
    for (int a = 0; a < 3; a++)
        out[a] = mf_v3_dot(axes[a], q);
}

/* A copy of the mesh turned into the rig's frame, without colours so that
 * it is drawn flat grey and the bones stand out. */
static mf_status turned_mesh(const mf_mesh *mesh, const double axes[3][3], mf_mesh **out_mesh, mf_error *err)
{
    mf_status status = mf_mesh_create(mesh->vertex_count, mesh->triangle_count, 0, out_mesh, err);
    if (status != MF_OK)
        return status;
    mf_mesh *copy = *out_mesh;
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        const float *p = mesh->positions + 3 * (size_t)v;
        double world[3] = {p[0], p[1], p[2]}, local[3];
        to_frame(axes, world, local);
        for (int a = 0; a < 3; a++)
            copy->positions[3 * (size_t)v + a] = (float)local[a];
    }
    if (mesh->triangle_count)
        memcpy(copy->triangles, mesh->triangles, 3 * sizeof(uint32_t) * (size_t)mesh->triangle_count);
    return MF_OK;
}

/* ---------------------------------------------------------------------
 * Checks and the scene
 * ------------------------------------------------------------------- */

static mf_status check_points(const mf_rig_preview *preview, mf_error *err)
{
    const mf_autorig_result *r = preview->result;
    if (preview->failed) {
        if (r->extremity_count < 0 || r->extremity_count > MF_AUTORIG_MAX_EXTREMITIES)
            return mf__error_set(err, MF_ERROR_INVALID, "rig preview: %d extremities (at most %d)",
                                 r->extremity_count, MF_AUTORIG_MAX_EXTREMITIES);
        for (int i = 0; i < r->extremity_count; i++)
            if (!finite3(r->extremities[i]))
                return mf__error_set(err, MF_ERROR_INVALID, "rig preview: extremity %d is not finite", i + 1);
        return MF_OK;
    }
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        if (!finite3(r->rig.joints[j]))
            return mf__error_set(err, MF_ERROR_INVALID, "rig preview: joint %s is not finite", mf_joint_name(j));
    for (int e = 0; e < MF_END_COUNT; e++)
        if (r->rig.has_end[e] && !finite3(r->rig.ends[e]))
            return mf__error_set(err, MF_ERROR_INVALID, "rig preview: end %s is not finite", mf_end_name(e));
    return MF_OK;
}

/* The frame of the views: the result's up and facing; when no person was
 * found they may be unset, and the preview is drawn in the mesh's axes. */
static mf_status frame_of(const mf_rig_preview *preview, double axes[3][3], int *out_mesh_axes, mf_error *err)
{
    const mf_autorig_result *r = preview->result;
    *out_mesh_axes = 0;
    if (rig_frame(r->up, r->facing, axes))
        return MF_OK;
    if (!preview->failed)
        return mf__error_set(err, MF_ERROR_INVALID, "rig preview: up (%g, %g, %g) and facing (%g, %g, %g) are "
                             "not two directions at an angle", r->up[0], r->up[1], r->up[2], r->facing[0],
                             r->facing[1], r->facing[2]);
    static const double identity[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    memcpy(axes, identity, sizeof identity);
    *out_mesh_axes = 1;
    return MF_OK;
}

static void build_scene(const mf_rig_preview *preview, const double axes[3][3], int size, scene *s)
{
    const mf_autorig_result *r = preview->result;
    memset(s, 0, sizeof *s);
    s->failed = preview->failed != 0;
    s->k = size / (double)WRITE_SIZE;
    s->text_scale = size >= 256 ? size / 256 : 1;
    if (s->failed) {
        s->count = r->extremity_count;
        for (int i = 0; i < s->count; i++) {
            to_frame(axes, r->extremities[i], s->points[i]);
            s->present[i] = 1;
        }
        return;
    }
    s->count = POINT_COUNT;
    for (int p = 0; p < POINT_COUNT; p++) {
        int end = p - MF_JOINT_COUNT;
        to_frame(axes, end < 0 ? r->rig.joints[p] : r->rig.ends[end], s->points[p]);
        s->present[p] = end < 0 || r->rig.has_end[end];
        s->unsure[p] = end < 0 ? r->joint_unsure[p] != 0 : r->end_unsure[end] != 0;
    }
    /* From the middle of the torso towards the front (+z'); a result
     * without a height gets one of about three torsos. */
    double height = r->height;
    if (!(height > 0) || !isfinite(height))
        height = 3.0 * mf_v3_distance(s->points[MF_JOINT_TORSO_CENTER], s->points[MF_JOINT_NECK]);
    mf_v3_lerp(s->facing_from, s->points[MF_JOINT_TORSO_CENTER], s->points[MF_JOINT_NECK], 0.5);
    mf_v3_copy(s->facing_to, s->facing_from);
    s->facing_to[2] += FACING_ARROW_SHARE * height;
}

/* ---------------------------------------------------------------------
 * Cameras
 * ------------------------------------------------------------------- */

static void grow(double lo[3], double hi[3], const double p[3])
{
    for (int a = 0; a < 3; a++) {
        lo[a] = fmin(lo[a], p[a]);
        hi[a] = fmax(hi[a], p[a]);
    }
}

/* The front and the side views framed on one box with one scale, so a
 * length looks the same in both. */
static mf_status fit_views(const mf_mesh *turned, const scene *s, int size, mf_render_options *opts,
                           mf_render_camera cams[2], mf_error *err)
{
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    mf_render_frame frame = {.mesh = turned};
    mf_render_extend_bounds(&frame, lo, hi);
    for (int p = 0; p < s->count; p++)
        if (s->present[p])
            grow(lo, hi, s->points[p]);
    if (!s->failed)
        grow(lo, hi, s->facing_to);
    mf_render_options_default(opts);
    opts->width = opts->height = size;
    opts->margin = (int32_t)floor(MARGIN_SHARE * size + 0.5);
    /* Above 2048 pixels the edges are smooth enough without, and the samples
     * of a 4096-pixel view would take 470 MB. */
    opts->supersample = size > 2048 ? 1 : 2;
    for (int v = 0; v < 2; v++) {
        opts->view = v == 0 ? MF_RENDER_VIEW_FRONT : MF_RENDER_VIEW_SIDE;
        mf_status status = mf_render_fit_camera(lo, hi, opts, &cams[v], err);
        if (status != MF_OK)
            return status;
    }
    double scale = fmin(cams[0].pixels_per_unit, cams[1].pixels_per_unit);
    cams[0].pixels_per_unit = cams[1].pixels_per_unit = scale;
    return MF_OK;
}

/* ---------------------------------------------------------------------
 * Drawing on the samples (the overlay hook)
 * ------------------------------------------------------------------- */

static void project_all(const scene *s, const mf_render_camera *cam, int samples, double out[MAX_POINTS][3])
{
    for (int p = 0; p < s->count; p++)
        mf__render_project(cam, samples, s->points[p], out[p]);
}

/* An arrow from a to b (sample coordinates), its head two strokes. */
static void draw_arrow(mf__raster *r, const double a[3], const double b[3], double k, const uint8_t rgb[3])
{
    double radius = ARROW_RADIUS * k * r->samples, head = ARROW_HEAD * k * r->samples;
    mf__raster_fill_capsule(r, a, b, radius, rgb);
    double dx = a[0] - b[0], dy = a[1] - b[1], length = hypot(dx, dy);
    if (!(length > 0))
        return;
    dx /= length;
    dy /= length;
    for (int sign = -1; sign <= 1; sign += 2) {
        double c = cos(0.45), sn = sign * sin(0.45); /* 26 degrees off the shaft */
        double tip[3] = {b[0] + head * (c * dx - sn * dy), b[1] + head * (sn * dx + c * dy), 0};
        mf__raster_fill_capsule(r, b, tip, radius, rgb);
    }
}

/* The up arrow sits at the left edge of each view, pointing up the image
 * (y' is up in the rig's frame); the facing arrow only in the side view,
 * where the front is in the image's plane. */
static void draw_arrows(mf__raster *r, const mf_render_camera *cam, const view_pass *pass)
{
    const scene *s = pass->scene;
    double x = 0.5 * MARGIN_SHARE * cam->width * r->samples;
    double bottom[3] = {x, 0.34 * cam->height * r->samples, 0}, top[3] = {x, 0.14 * cam->height * r->samples, 0};
    draw_arrow(r, bottom, top, s->k, INK);
    if (s->failed || pass->view != MF_RENDER_VIEW_SIDE)
        return;
    double a[3], b[3];
    mf__render_project(cam, r->samples, s->facing_from, a);
    mf__render_project(cam, r->samples, s->facing_to, b);
    draw_arrow(r, a, b, s->k, INK);
}

/* Points and bones, the subject's right first, so that in the side view
 * (seen from the left) the near side is on top. */
static void draw_rig(mf__raster *r, const mf_render_camera *cam, const scene *s)
{
    double at[MAX_POINTS][3];
    project_all(s, cam, r->samples, at);
    for (int side = -1; side <= 1; side++)
        for (size_t b = 0; b < sizeof BONES / sizeof BONES[0]; b++) {
            int p = BONES[b][0], q = BONES[b][1];
            if (POINTS[q].side == side && s->present[p] && s->present[q])
                mf__raster_fill_capsule(r, at[p], at[q], BONE_RADIUS * s->k * r->samples, side_color(side));
        }
    for (int side = -1; side <= 1; side++)
        for (int p = 0; p < POINT_COUNT; p++) {
            if (POINTS[p].side != side || !s->present[p])
                continue;
            if (s->unsure[p])
                mf__raster_draw_dot(r, at[p], RING_RADIUS * s->k + 1.0, RING_COLOR);
            mf__raster_draw_dot(r, at[p], JOINT_RADIUS * s->k + 1.0, side_color(side));
        }
}

static void draw_overlay(mf__raster *r, const mf_render_camera *cam, void *user)
{
    const view_pass *pass = user;
    const scene *s = pass->scene;
    draw_arrows(r, cam, pass);
    if (!s->failed) {
        draw_rig(r, cam, s);
        return;
    }
    double at[MAX_POINTS][3];
    project_all(s, cam, r->samples, at);
    for (int p = 0; p < s->count; p++)
        mf__raster_draw_dot(r, at[p], EXTREMITY_RADIUS * s->k + 1.0, EXTREMITY_COLOR);
}

/* ---------------------------------------------------------------------
 * Text on a view
 * ------------------------------------------------------------------- */

/* Text with a white halo, readable over the mesh and the bones. */
static void draw_label(mf_image *image, int x, int y, int scale, const char *text, const uint8_t rgb[3])
{
    for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++)
            if (dx || dy)
                mf__image_draw_text(image, x + dx * scale, y + dy * scale, scale, text, WHITE);
    mf__image_draw_text(image, x, y, scale, text, rgb);
}

static int overlaps(const rect *a, const rect *b)
{
    return a->x0 < b->x1 && b->x0 < a->x1 && a->y0 < b->y1 && b->y0 < a->y1;
}

static rect clamp_rect(rect c, int size)
{
    int w = c.x1 - c.x0, h = c.y1 - c.y0;
    c.x0 = c.x0 < 2 ? 2 : c.x0 + w > size - 2 ? size - 2 - w : c.x0;
    c.y0 = c.y0 < 2 ? 2 : c.y0 + h > size - 2 ? size - 2 - h : c.y0;
    c.x1 = c.x0 + w;
    c.y1 = c.y0 + h;
    return c;
}

/* Where a label of w x h pixels goes beside a dot of the given radius at
 * (x, y): on the preferred side (dir +1 right, -1 left) level with it, a line
 * above or below, further, then the other side; the first spot that covers
 * no other label or dot, else level on the preferred side. */
static rect place_label(double x, double y, double radius, int w, int h, int dir, const rect *taken, int count,
                        int size)
{
    static const int shifts[] = {0, -1, 1, -2, 2};
    rect first = {0, 0, 0, 0};
    for (int turn = 0; turn < 2; turn++, dir = -dir)
        for (size_t i = 0; i < sizeof shifts / sizeof shifts[0]; i++) {
            int x0 = (int)lround(dir > 0 ? x + radius + 3 : x - radius - 3 - w);
            int y0 = (int)lround(y - 0.5 * h + shifts[i] * (h + 2));
            rect c = clamp_rect((rect){x0, y0, x0 + w, y0 + h}, size);
            if (turn == 0 && i == 0)
                first = c;
            int clear = 1;
            for (int t = 0; t < count && clear; t++)
                clear = !overlaps(&c, &taken[t]);
            if (clear)
                return c;
        }
    return first;
}

/* Labels of the front view: the joint names, each on the side of the body
 * it lies on; or the extremities' numbers. The side view has none (the left
 * and right points fall on each other there). */
static void draw_point_labels(mf_image *image, const mf_render_camera *cam, const scene *s, int label_names)
{
    double at[MAX_POINTS][3];
    project_all(s, cam, 1, at);
    double radius = (s->failed ? EXTREMITY_RADIUS : JOINT_RADIUS) * s->k + 1.0;
    rect taken[2 * MAX_LABELS];
    int count = 0;
    for (int p = 0; p < s->count; p++)
        if (s->present[p])
            taken[count++] = (rect){(int)(at[p][0] - radius), (int)(at[p][1] - radius),
                                    (int)(at[p][0] + radius) + 1, (int)(at[p][1] + radius) + 1};
    int h = mf__text_height(s->text_scale);
    double middle = s->failed || !s->count ? 0.5 * cam->width : at[MF_JOINT_TORSO_CENTER][0];
    for (int p = 0; p < s->count; p++) {
        if (!s->present[p] || (!s->failed && !label_names))
            continue;
        char number[16];
        snprintf(number, sizeof number, "%d", p + 1);
        const char *text = s->failed ? number : POINTS[p].label;
        int side = s->failed ? 0 : POINTS[p].side;
        int dir = side == 0 || at[p][0] >= middle ? 1 : -1;
        rect c = place_label(at[p][0], at[p][1], radius, mf__text_width(text, s->text_scale), h, dir, taken, count,
                             cam->width);
        draw_label(image, c.x0, c.y0, s->text_scale, text, s->failed ? INK : side_color(side));
        taken[count++] = c;
    }
}

static void draw_view_text(mf_image *image, const mf_render_camera *cam, const view_pass *pass)
{
    const scene *s = pass->scene;
    int scale = s->text_scale, h = mf__text_height(scale), pad = 4 * scale;
    int front = pass->view == MF_RENDER_VIEW_FRONT;
    /* A failed search may have no subject to face: no claim about one. */
    const char *title = s->failed ? (front ? "front view" : "side view")
                                  : front ? "front view (the subject faces you)" : "side view (from the left)";
    if (mf__text_width(title, scale) > cam->width - 2 * pad)
        title = front ? "front" : "side";
    draw_label(image, pad, pad, scale, title, INK);
    /* Beside the up arrow's tip (draw_arrows). */
    int x = (int)(0.5 * MARGIN_SHARE * cam->width) + (int)(6 * s->k) + 2;
    draw_label(image, x, (int)(0.14 * cam->height) - h / 2, scale, "up", INK);
    if (!s->failed && !front) {
        double tip[3];
        mf__render_project(cam, 1, s->facing_to, tip);
        int w = mf__text_width("front", scale);
        draw_label(image, (int)tip[0] - w / 2, (int)tip[1] - h - (int)(ARROW_HEAD * s->k) - 2, scale, "front", INK);
    }
    draw_point_labels(image, cam, s, front);
}

/* ---------------------------------------------------------------------
 * The caption under the views
 * ------------------------------------------------------------------- */

/* "+y" for a coordinate axis, else the vector. */
static void direction_name(const double v[3], char *out, size_t size)
{
    for (int axis = MF_AXIS_POS_X; axis <= MF_AXIS_NEG_Z; axis++) {
        double a[3];
        mf_axis_vector((mf_axis)axis, a);
        if (mf_v3_distance(a, v) < 1e-6) {
            snprintf(out, size, "%s", mf_axis_name((mf_axis)axis));
            return;
        }
    }
    snprintf(out, size, "(%.2f, %.2f, %.2f)", v[0], v[1], v[2]);
}

typedef struct caption {
    int count;
    char lines[MAX_LINES][LINE_SIZE];
    const uint8_t *colors[MAX_LINES];
} caption;

static void add_line(caption *c, const uint8_t *rgb, const char *format, ...) MF_PRINTF(3, 4);

static void add_line(caption *c, const uint8_t *rgb, const char *format, ...)
{
    assert(c->count < MAX_LINES);
    va_list args;
    va_start(args, format);
    vsnprintf(c->lines[c->count], LINE_SIZE, format, args);
    va_end(args);
    c->colors[c->count++] = rgb;
}

/* The unsure points, by label; empty when there are none. */
static void unsure_list(const scene *s, char *out, size_t size)
{
    size_t used = 0;
    out[0] = '\0';
    for (int p = 0; p < POINT_COUNT && used < size; p++)
        if (s->unsure[p])
            used += (size_t)snprintf(out + used, size - used, "%s%s", used ? ", " : "", POINTS[p].label);
}

/* The lines after the legend (which draw_legend writes in colours). */
static void build_caption(const mf_rig_preview *preview, const scene *s, caption *c)
{
    const mf_autorig_result *r = preview->result;
    c->count = 0;
    char text[LINE_SIZE], up[64], facing[64];
    if (s->failed) {
        add_line(c, FAILURE_TEXT, "no person found: %d extremities%s", r->extremity_count,
                 r->extremity_count ? " (numbered, farthest first)" : "");
        if (s->mesh_axes) {
            add_line(c, INK, "drawn in the mesh's axes: +y up, the front view from +z");
        } else {
            direction_name(r->up, up, sizeof up);
            direction_name(r->facing, facing, sizeof facing);
            add_line(c, INK, "drawn with up %s, the front view from %s", up, facing);
        }
    }
    if (preview->caption)
        add_line(c, INK, "%s", preview->caption);
    if (s->failed)
        return;
    direction_name(r->up, up, sizeof up);
    direction_name(r->facing, facing, sizeof facing);
    snprintf(text, sizeof text, "height %.4g \xc2\xb7 up %s \xc2\xb7 facing %s (cue: %s)%s%s", r->height, up, facing,
             mf_facing_cue_name(r->facing_cue), r->cues_disagree ? " \xc2\xb7 cues disagree" : "",
             r->headless ? " \xc2\xb7 headless" : "");
    add_line(c, INK, "%s", text);
    unsure_list(s, text, sizeof text);
    if (text[0])
        add_line(c, UNSURE_TEXT, "unsure (ringed): %s", text);
}

/* "the subject's left  right  centre", each word in its colour. */
static void draw_legend(mf_image *image, int x, int y, int scale)
{
    static const char *const names[] = {"the subject's ", "left", "right", "centre"};
    const uint8_t *colors[] = {INK, LEFT_COLOR, RIGHT_COLOR, CENTRE_COLOR};
    for (int i = 0; i < 4; i++) {
        mf__image_draw_text(image, x, y, scale, names[i], colors[i]);
        x += mf__text_width(names[i], scale) + (i ? mf__text_width("   ", scale) : 0);
    }
}

/* The failed preview has no sides, so no legend line. */
static int caption_lines(const caption *c, const scene *s)
{
    return c->count + !s->failed;
}

static int caption_height(const caption *c, const scene *s)
{
    return caption_lines(c, s) * (mf__text_height(s->text_scale) + 3 * s->text_scale) + 6 * s->text_scale;
}

static void draw_caption(mf_image *image, int top, const caption *c, const scene *s)
{
    int scale = s->text_scale, step = mf__text_height(scale) + 3 * scale, x = 6 * scale, y = top + 3 * scale;
    if (!s->failed) {
        draw_legend(image, x, y, scale);
        y += step;
    }
    for (int i = 0; i < c->count; i++)
        mf__image_draw_text(image, x, y + i * step, scale, c->lines[i], c->colors[i]);
}

/* ---------------------------------------------------------------------
 * The preview
 * ------------------------------------------------------------------- */

static mf_status render_view(const mf_mesh *turned, const mf_render_camera *cam, const mf_render_options *opts,
                             const view_pass *pass, mf_image **out_view, mf_error *err)
{
    mf_render_frame frame = {.mesh = turned, .number = 0};
    mf_status status = mf__render_image_overlay(&frame, cam, opts, draw_overlay, (void *)pass, out_view, err);
    if (status == MF_OK)
        draw_view_text(*out_view, cam, pass);
    return status;
}

/* The two views side by side, a thin line between them, the caption below. */
static mf_status compose(mf_image *const views[2], const caption *c, const scene *s, mf_image **out_image,
                         mf_error *err)
{
    int size = views[0]->width;
    mf_status status = mf_image_create(2 * size, size + caption_height(c, s), WHITE, out_image, err);
    if (status != MF_OK)
        return status;
    mf__image_blit(*out_image, views[0], 0, 0);
    mf__image_blit(*out_image, views[1], size, 0);
    for (int y = 0; y < size; y++)
        memcpy((*out_image)->pixels + 3 * ((size_t)y * (size_t)(2 * size) + (size_t)size), SEPARATOR, 3);
    draw_caption(*out_image, size, c, s);
    return MF_OK;
}

mf_status mf_render_rig_preview(const mf_rig_preview *preview, int32_t size, mf_image **out_image,
                                mf_error *err)
{
    assert(preview && preview->mesh && preview->result && out_image);
    *out_image = NULL;
    if (size < MIN_SIZE || size > MAX_SIZE)
        return mf__error_set(err, MF_ERROR_INVALID, "rig preview: a view of %d pixels (%d to %d)", (int)size,
                             MIN_SIZE, MAX_SIZE);
    double axes[3][3];
    int mesh_axes;
    mf_status status = check_points(preview, err);
    if (status == MF_OK)
        status = frame_of(preview, axes, &mesh_axes, err);
    if (status != MF_OK)
        return status;
    scene scene_data, *s = &scene_data;
    mf_mesh *turned = NULL;
    mf_image *views[2] = {NULL, NULL};
    build_scene(preview, axes, size, s);
    s->mesh_axes = mesh_axes;
    mf_render_options opts;
    mf_render_camera cams[2];
    status = turned_mesh(preview->mesh, axes, &turned, err);
    if (status == MF_OK)
        status = fit_views(turned, s, size, &opts, cams, err);
    for (int v = 0; v < 2 && status == MF_OK; v++) {
        view_pass pass = {s, v == 0 ? MF_RENDER_VIEW_FRONT : MF_RENDER_VIEW_SIDE};
        opts.view = pass.view;
        status = render_view(turned, &cams[v], &opts, &pass, &views[v], err);
    }
    if (status == MF_OK) {
        caption c;
        build_caption(preview, s, &c);
        status = compose(views, &c, s, out_image, err);
    }
    mf_image_free(views[0]);
    mf_image_free(views[1]);
    mf_mesh_free(turned);
    return status;
}

mf_status mf_render_write_rig_preview(const char *path, const mf_rig_preview *preview, mf_error *err)
{
    assert(path);
    mf_image *image = NULL;
    mf_status status = mf_render_rig_preview(preview, WRITE_SIZE, &image, err);
    if (status == MF_OK)
        status = mf_image_write_png(path, image, err);
    mf_image_free(image);
    return status;
}
