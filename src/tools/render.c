/* Software rendering of frames, contact sheets and animated previews, so
 * interpolated frames can be judged by eye as in the paper's Fig. 3
 * (Xu, Yamasaki and Aizawa, "Frame Rate Up-conversion in Time-Varying Mesh
 * by Motion Information").
 *
 * A z-buffer scan converter (Catmull 1974) over orthographic views: each
 * triangle is filled by edge functions at the sample centres (Pineda 1988),
 * with depth and vertex colours interpolated barycentrically; Lambert
 * shading with |n.l| because reconstructed meshes are not consistently
 * oriented, plus ambient; 2x2 supersampling for anti-aliasing. Skeleton
 * bones and joints are drawn over the shaded surface without a depth test.
 * Image files and captions are in render_image.c.
 */
#include <assert.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/mathx.h"
#include "tools/render_internal.h"

enum {
    DEFAULT_CELL_SIZE = 256,
    MAX_CELL_SIDE = 8192,
    DEFAULT_SUPERSAMPLE = 2,
    MAX_SUPERSAMPLE = 4,
    DEFAULT_MAX_COLUMNS = 8,
    MAX_SAMPLES = 1 << 26, /* 448 MiB of colour and depth for one frame */
};

static const double DEFAULT_FPS = 24.0;
static const double MARGIN_SHARE = 0.06;
static const double AMBIENT = 0.3;
static const uint8_t FLAT_GREY[3] = {200, 200, 200};
static const uint8_t UNLABELLED_GREY[3] = {150, 150, 150};

/* Ten hues that stay apart next to each other (the tab10 set, with its grey
 * replaced by gold so no segment looks unlabelled). */
static const uint8_t SEGMENT_COLORS[MF_SEGMENT_COUNT][3] = {
    {31, 119, 180},  /* torso: blue */
    {255, 127, 14},  /* head: orange */
    {44, 160, 44},   /* left upper arm: green */
    {214, 39, 40},   /* left forearm: red */
    {148, 103, 189}, /* right upper arm: purple */
    {140, 86, 75},   /* right forearm: brown */
    {227, 119, 194}, /* left thigh: pink */
    {255, 205, 0},   /* left shin: gold */
    {188, 189, 34},  /* right thigh: olive */
    {23, 190, 207},  /* right shin: cyan */
};

static const uint8_t BONE_COLOR[3] = {25, 25, 25};
static const uint8_t JOINT_COLOR[3] = {235, 30, 30};
static const uint8_t END_COLOR[3] = {255, 210, 40};
/* Skeleton sizes in output pixels. */
static const double BONE_RADIUS = 1.25;
static const double JOINT_RADIUS = 3.5;
static const double END_RADIUS = 3.0;
static const double DOT_OUTLINE = 1.0;

/* By frame kind (none, input, mid), on light and on dark backgrounds. */
static const uint8_t CAPTION_COLORS[2][3][3] = {
    {{60, 60, 60}, {25, 90, 210}, {220, 95, 0}},
    {{200, 200, 200}, {110, 165, 255}, {255, 150, 60}},
};
enum { CAPTION_PADDING = 4, CAPTION_SIZE = 64 };

static const char *const VIEW_NAMES[] = {"front", "side", "back", "top", "three-quarter"};

const char *mf_render_view_name(mf_render_view view)
{
    if ((unsigned)view < sizeof VIEW_NAMES / sizeof VIEW_NAMES[0])
        return VIEW_NAMES[view];
    return "unknown";
}

int mf_render_view_from_name(const char *name)
{
    for (size_t i = 0; i < sizeof VIEW_NAMES / sizeof VIEW_NAMES[0]; i++)
        if (strcmp(name, VIEW_NAMES[i]) == 0)
            return (int)i;
    return -1;
}

void mf_render_segment_color(int segment, uint8_t out_rgb[3])
{
    const uint8_t *rgb = segment >= 0 && segment < MF_SEGMENT_COUNT ? SEGMENT_COLORS[segment] : UNLABELLED_GREY;
    memcpy(out_rgb, rgb, 3);
}

/* ---------------------------------------------------------------------
 * Options
 * ------------------------------------------------------------------- */

void mf_render_options_default(mf_render_options *options)
{
    assert(options);
    *options = (mf_render_options){
        .view = MF_RENDER_VIEW_FRONT,
        .color = MF_RENDER_COLOR_MESH,
        .width = DEFAULT_CELL_SIZE,
        .height = DEFAULT_CELL_SIZE,
        .margin = MF_RENDER_AUTO,
        .columns = MF_RENDER_AUTO,
        .supersample = DEFAULT_SUPERSAMPLE,
        .background = {255, 255, 255}, /* white */
        .fps = DEFAULT_FPS,
    };
}

/* Copies options (the defaults for NULL) with the margin resolved, or
 * explains what is wrong. */
static mf_status resolve_options(const mf_render_options *options, mf_render_options *out, mf_error *err)
{
    if (options)
        *out = *options;
    else
        mf_render_options_default(out);
    if ((unsigned)out->view > MF_RENDER_VIEW_THREE_QUARTER)
        return mf__error_set(err, MF_ERROR_INVALID, "render: unknown view %d", (int)out->view);
    if ((unsigned)out->color > MF_RENDER_COLOR_SEGMENTS)
        return mf__error_set(err, MF_ERROR_INVALID, "render: unknown colour mode %d", (int)out->color);
    if (out->width < 1 || out->height < 1 || out->width > MAX_CELL_SIDE || out->height > MAX_CELL_SIDE)
        return mf__error_set(err, MF_ERROR_INVALID, "render: cell size %dx%d is not within 1..%d a side",
                             (int)out->width, (int)out->height, MAX_CELL_SIDE);
    if (out->supersample < 1 || out->supersample > MAX_SUPERSAMPLE)
        return mf__error_set(err, MF_ERROR_INVALID, "render: supersampling %d is not within 1..%d",
                             (int)out->supersample, MAX_SUPERSAMPLE);
    int smaller = out->width < out->height ? out->width : out->height;
    if (out->margin == MF_RENDER_AUTO)
        out->margin = (int32_t)floor(MARGIN_SHARE * smaller + 0.5);
    else if (out->margin < 0)
        return mf__error_set(err, MF_ERROR_INVALID, "render: a margin of %d pixels (MF_RENDER_AUTO is %d)",
                             (int)out->margin, MF_RENDER_AUTO);
    if (2 * out->margin >= smaller)
        return mf__error_set(err, MF_ERROR_INVALID, "render: a margin of %d pixels leaves nothing of a %dx%d cell",
                             (int)out->margin, (int)out->width, (int)out->height);
    if (out->columns < 1 && out->columns != MF_RENDER_AUTO)
        return mf__error_set(err, MF_ERROR_INVALID, "render: %d columns", (int)out->columns);
    if (!(out->fps > 0) || !isfinite(out->fps))
        return mf__error_set(err, MF_ERROR_INVALID, "render: frame rate %g is not positive", out->fps);
    return MF_OK;
}

/* ---------------------------------------------------------------------
 * Camera
 * ------------------------------------------------------------------- */

/* The direction from the subject towards the camera, and the world direction
 * that should point up in the image. */
static void view_directions(mf_render_view view, double toward[3], double up_hint[3])
{
    double azimuth = 0.0, elevation = 0.0; /* degrees: azimuth 0 = +Z, 90 = +X */
    mf_v3_set(up_hint, 0, 1, 0);
    switch (view) {
    case MF_RENDER_VIEW_FRONT: break;
    case MF_RENDER_VIEW_SIDE: azimuth = 90.0; break;
    case MF_RENDER_VIEW_BACK: azimuth = 180.0; break;
    case MF_RENDER_VIEW_TOP:
        elevation = 90.0;
        mf_v3_set(up_hint, 0, 0, -1); /* the subject's front at the bottom of the image */
        break;
    case MF_RENDER_VIEW_THREE_QUARTER:
        azimuth = 45.0;
        elevation = 20.0;
        break;
    }
    double a = azimuth * MF_PI / 180.0, e = elevation * MF_PI / 180.0;
    mf_v3_set(toward, sin(a) * cos(e), sin(e), cos(a) * cos(e));
    /* Exact axes where they should be exact (cos(pi/2) is not 0 in doubles). */
    for (int i = 0; i < 3; i++)
        if (fabs(toward[i]) < 1e-15)
            toward[i] = 0.0;
}

void mf_render_extend_bounds(const mf_render_frame *frame, double bounds_min[3], double bounds_max[3])
{
    const mf_mesh *mesh = frame->mesh;
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        const float *p = mesh->positions + 3 * (size_t)v;
        if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2]))
            continue;
        for (int a = 0; a < 3; a++) {
            if (p[a] < bounds_min[a])
                bounds_min[a] = p[a];
            if (p[a] > bounds_max[a])
                bounds_max[a] = p[a];
        }
    }
    const mf_rig *rig = frame->skeleton;
    if (!rig)
        return;
    for (int j = 0; j < MF_JOINT_COUNT + MF_END_COUNT; j++) {
        const double *p = j < MF_JOINT_COUNT ? rig->joints[j] : rig->ends[j - MF_JOINT_COUNT];
        if (j >= MF_JOINT_COUNT && !rig->has_end[j - MF_JOINT_COUNT])
            continue;
        for (int a = 0; a < 3; a++) {
            if (!isfinite(p[a]))
                continue;
            if (p[a] < bounds_min[a])
                bounds_min[a] = p[a];
            if (p[a] > bounds_max[a])
                bounds_max[a] = p[a];
        }
    }
}

/* mf_render_fit_camera with resolved options. */
static void fit_camera(const double bounds_min[3], const double bounds_max[3], const mf_render_options *opts,
                       mf_render_camera *out_camera)
{
    double lo[3], hi[3];
    int empty = 0;
    for (int a = 0; a < 3; a++)
        empty |= !(bounds_min[a] <= bounds_max[a]) || !isfinite(bounds_min[a]) || !isfinite(bounds_max[a]);
    for (int a = 0; a < 3; a++) {
        lo[a] = empty ? -0.5 : bounds_min[a];
        hi[a] = empty ? 0.5 : bounds_max[a];
    }
    mf_render_camera *cam = out_camera;
    double up_hint[3];
    view_directions(opts->view, cam->toward, up_hint);
    mf_v3_cross(cam->right, up_hint, cam->toward);
    mf_v3_normalize(cam->right);
    mf_v3_cross(cam->up, cam->toward, cam->right);
    mf_v3_normalize(cam->up);

    /* Extent of the box's eight corners across and up the image. */
    double low_x = HUGE_VAL, high_x = -HUGE_VAL, low_y = HUGE_VAL, high_y = -HUGE_VAL;
    for (int corner = 0; corner < 8; corner++) {
        double p[3] = {corner & 1 ? hi[0] : lo[0], corner & 2 ? hi[1] : lo[1], corner & 4 ? hi[2] : lo[2]};
        double x = mf_v3_dot(p, cam->right), y = mf_v3_dot(p, cam->up);
        low_x = fmin(low_x, x);
        high_x = fmax(high_x, x);
        low_y = fmin(low_y, y);
        high_y = fmax(high_y, y);
    }
    double box_centre[3];
    for (int a = 0; a < 3; a++)
        box_centre[a] = 0.5 * (lo[a] + hi[a]);
    /* The centre across and up is the middle of the projected extents; along
     * the view it is the box centre (depth only needs to be consistent). */
    double depth = mf_v3_dot(box_centre, cam->toward);
    for (int a = 0; a < 3; a++)
        cam->center[a] = 0.5 * (low_x + high_x) * cam->right[a] + 0.5 * (low_y + high_y) * cam->up[a] +
                         depth * cam->toward[a];
    double free_x = opts->width - 2.0 * opts->margin, free_y = opts->height - 2.0 * opts->margin;
    double extent_x = high_x - low_x, extent_y = high_y - low_y;
    double scale = HUGE_VAL;
    if (extent_x > 0)
        scale = free_x / extent_x;
    if (extent_y > 0)
        scale = fmin(scale, free_y / extent_y);
    if (!isfinite(scale)) /* a single point: any scale shows it */
        scale = 1.0;
    cam->pixels_per_unit = scale;
    cam->width = opts->width;
    cam->height = opts->height;
}

mf_status mf_render_fit_camera(const double bounds_min[3], const double bounds_max[3],
                               const mf_render_options *options, mf_render_camera *out_camera, mf_error *err)
{
    mf_render_options opts;
    mf_status status = resolve_options(options, &opts, err);
    if (status == MF_OK)
        fit_camera(bounds_min, bounds_max, &opts, out_camera);
    return status;
}

/* ---------------------------------------------------------------------
 * Rasterizer
 * ------------------------------------------------------------------- */

typedef mf__raster raster;

void mf__render_project(const mf_render_camera *cam, int samples, const double p[3], double out[3])
{
    double d[3];
    mf_v3_sub(d, p, cam->center);
    out[0] = samples * (0.5 * cam->width + cam->pixels_per_unit * mf_v3_dot(d, cam->right));
    out[1] = samples * (0.5 * cam->height - cam->pixels_per_unit * mf_v3_dot(d, cam->up));
    out[2] = mf_v3_dot(d, cam->toward);
}

static double edge(const double *a, const double *b, double px, double py)
{
    return (b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0]);
}

/* Colour of a vertex before shading. */
static void vertex_color(const mf_render_frame *frame, mf_render_color mode, uint32_t v, double out[3])
{
    const uint8_t *rgb = FLAT_GREY;
    if (mode == MF_RENDER_COLOR_SEGMENTS)
        rgb = frame->labels[v] < MF_SEGMENT_COUNT ? SEGMENT_COLORS[frame->labels[v]] : UNLABELLED_GREY;
    else if (frame->mesh->colors)
        rgb = frame->mesh->colors + 3 * (size_t)v;
    for (int c = 0; c < 3; c++)
        out[c] = rgb[c];
}

/* Fills one triangle given in sample coordinates; colours already shaded. */
static void fill_triangle(raster *r, const double s[3][3], const double color[3][3])
{
    double area = edge(s[0], s[1], s[2][0], s[2][1]);
    if (!(fabs(area) > 1e-12)) /* edge-on, degenerate, or not finite */
        return;
    double min_x = fmin(s[0][0], fmin(s[1][0], s[2][0])), max_x = fmax(s[0][0], fmax(s[1][0], s[2][0]));
    double min_y = fmin(s[0][1], fmin(s[1][1], s[2][1])), max_y = fmax(s[0][1], fmax(s[1][1], s[2][1]));
    /* Samples whose centre i + 0.5 lies in [min, max], clipped before the
     * conversion to int so far-away triangles cannot overflow it. */
    double fx0 = fmax(0.0, ceil(min_x - 0.5)), fx1 = fmin(r->width - 1.0, floor(max_x - 0.5));
    double fy0 = fmax(0.0, ceil(min_y - 0.5)), fy1 = fmin(r->height - 1.0, floor(max_y - 0.5));
    if (!(fx0 <= fx1 && fy0 <= fy1))
        return;
    int x0 = (int)fx0, x1 = (int)fx1, y0 = (int)fy0, y1 = (int)fy1;
    /* Barycentric weights as affine functions of the sample position,
     * stepped across each row; positive inside whichever way the triangle winds. */
    double inverse = 1.0 / area;
    double step0 = (s[1][1] - s[2][1]) * inverse, step1 = (s[2][1] - s[0][1]) * inverse;
    for (int y = y0; y <= y1; y++) {
        double py = y + 0.5, px = x0 + 0.5;
        double w0 = edge(s[1], s[2], px, py) * inverse;
        double w1 = edge(s[2], s[0], px, py) * inverse;
        size_t index = (size_t)y * (size_t)r->width + (size_t)x0;
        for (int x = x0; x <= x1; x++, w0 += step0, w1 += step1, index++) {
            double w2 = 1.0 - w0 - w1;
            if (w0 < 0 || w1 < 0 || w2 < 0)
                continue;
            float z = (float)(w0 * s[0][2] + w1 * s[1][2] + w2 * s[2][2]);
            if (!(z > r->depth[index]))
                continue;
            r->depth[index] = z;
            uint8_t *out = r->color + 3 * index;
            for (int c = 0; c < 3; c++) {
                double value = w0 * color[0][c] + w1 * color[1][c] + w2 * color[2][c];
                out[c] = (uint8_t)(value < 0 ? 0 : value > 255 ? 255 : value + 0.5);
            }
        }
    }
}

static void draw_mesh(raster *r, const mf_render_frame *frame, const mf_render_camera *cam, mf_render_color mode,
                      const double light[3])
{
    const mf_mesh *mesh = frame->mesh;
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const uint32_t *tri = mesh->triangles + 3 * (size_t)t;
        if (tri[0] >= mesh->vertex_count || tri[1] >= mesh->vertex_count || tri[2] >= mesh->vertex_count)
            continue;
        double world[3][3], screen[3][3], color[3][3];
        for (int k = 0; k < 3; k++) {
            const float *p = mesh->positions + 3 * (size_t)tri[k];
            mf_v3_set(world[k], p[0], p[1], p[2]);
            mf__render_project(cam, r->samples, world[k], screen[k]);
        }
        double e1[3], e2[3], normal[3];
        mf_v3_sub(e1, world[1], world[0]);
        mf_v3_sub(e2, world[2], world[0]);
        mf_v3_cross(normal, e1, e2);
        if (mf_v3_normalize(normal) == 0.0)
            continue;
        double shade = AMBIENT + (1.0 - AMBIENT) * fabs(mf_v3_dot(normal, light));
        for (int k = 0; k < 3; k++) {
            vertex_color(frame, mode, tri[k], color[k]);
            mf_v3_scale(color[k], color[k], shade);
        }
        fill_triangle(r, screen, color);
    }
}

void mf__raster_fill_capsule(raster *r, const double a[3], const double b[3], double radius, const uint8_t rgb[3])
{
    if (!isfinite(a[0]) || !isfinite(a[1]) || !isfinite(b[0]) || !isfinite(b[1]))
        return;
    double fx0 = fmax(0.0, floor(fmin(a[0], b[0]) - radius));
    double fx1 = fmin(r->width - 1.0, ceil(fmax(a[0], b[0]) + radius));
    double fy0 = fmax(0.0, floor(fmin(a[1], b[1]) - radius));
    double fy1 = fmin(r->height - 1.0, ceil(fmax(a[1], b[1]) + radius));
    if (!(fx0 <= fx1 && fy0 <= fy1))
        return;
    int x0 = (int)fx0, x1 = (int)fx1, y0 = (int)fy0, y1 = (int)fy1;
    double dx = b[0] - a[0], dy = b[1] - a[1], length2 = dx * dx + dy * dy;
    for (int y = y0; y <= y1; y++) {
        for (int x = x0; x <= x1; x++) {
            double px = x + 0.5 - a[0], py = y + 0.5 - a[1];
            double t = length2 > 0 ? (px * dx + py * dy) / length2 : 0.0;
            t = t < 0 ? 0 : t > 1 ? 1 : t;
            double ex = px - t * dx, ey = py - t * dy;
            if (ex * ex + ey * ey <= radius * radius)
                memcpy(r->color + 3 * ((size_t)y * (size_t)r->width + (size_t)x), rgb, 3);
        }
    }
}

void mf__raster_draw_dot(raster *r, const double at[3], double radius, const uint8_t rgb[3])
{
    mf__raster_fill_capsule(r, at, at, radius * r->samples, BONE_COLOR);
    mf__raster_fill_capsule(r, at, at, (radius - DOT_OUTLINE) * r->samples, rgb);
}

/* Bones run from each segment's joint to its children's joints and to its
 * end; drawn after the mesh with no depth test, so always visible. */
static void draw_skeleton(raster *r, const mf_rig *rig, const mf_render_camera *cam)
{
    double joints[MF_JOINT_COUNT][3], ends[MF_END_COUNT][3];
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        mf__render_project(cam, r->samples, rig->joints[j], joints[j]);
    for (int e = 0; e < MF_END_COUNT; e++)
        mf__render_project(cam, r->samples, rig->ends[e], ends[e]);
    double bone = BONE_RADIUS * r->samples;
    for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
        int parent = mf_segment_parent(s);
        if (parent >= 0)
            mf__raster_fill_capsule(r, joints[parent], joints[s], bone, BONE_COLOR);
    }
    for (int e = 0; e < MF_END_COUNT; e++)
        if (rig->has_end[e])
            mf__raster_fill_capsule(r, joints[mf_end_segment(e)], ends[e], bone, BONE_COLOR);
    for (int e = 0; e < MF_END_COUNT; e++)
        if (rig->has_end[e])
            mf__raster_draw_dot(r, ends[e], END_RADIUS, END_COLOR);
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        mf__raster_draw_dot(r, joints[j], JOINT_RADIUS, JOINT_COLOR);
}

/* Averages each s x s block of samples into one output pixel. */
static void resolve_samples(const raster *r, mf_image *image)
{
    int s = r->samples, n = s * s;
    for (int y = 0; y < image->height; y++) {
        for (int x = 0; x < image->width; x++) {
            unsigned sum[3] = {0, 0, 0};
            for (int sy = 0; sy < s; sy++) {
                const uint8_t *row = r->color + 3 * ((size_t)(y * s + sy) * (size_t)r->width + (size_t)(x * s));
                for (int sx = 0; sx < s; sx++)
                    for (int c = 0; c < 3; c++)
                        sum[c] += row[3 * sx + c];
            }
            uint8_t *out = image->pixels + 3 * ((size_t)y * (size_t)image->width + (size_t)x);
            for (int c = 0; c < 3; c++)
                out[c] = (uint8_t)((sum[c] + (unsigned)n / 2) / (unsigned)n);
        }
    }
}

static mf_status check_frame(const mf_render_frame *frame, const mf_render_options *opts, mf_error *err)
{
    if (opts->color == MF_RENDER_COLOR_SEGMENTS && !frame->labels && frame->mesh->vertex_count > 0)
        return mf__error_set(err, MF_ERROR_INVALID, "frame %d: colouring by segment needs a label per vertex",
                             (int)frame->number);
    return MF_OK;
}

static mf_status render_with(const mf_render_frame *frame, const mf_render_camera *cam,
                             const mf_render_options *opts, mf__render_overlay_fn overlay, void *user,
                             mf_image **out_image, mf_error *err)
{
    *out_image = NULL;
    mf_status status = check_frame(frame, opts, err);
    if (status != MF_OK)
        return status;
    mf_image *image = NULL;
    raster r = {0};
    status = mf_image_create(cam->width, cam->height, opts->background, &image, err);
    if (status != MF_OK)
        return status;
    r.samples = opts->supersample;
    r.width = cam->width * r.samples;
    r.height = cam->height * r.samples;
    size_t count = (size_t)r.width * (size_t)r.height;
    if (count > MAX_SAMPLES) {
        status = mf__error_set(err, MF_ERROR_LIMIT, "frame %d: %dx%d pixels with %dx%d samples each is more than %d "
                               "samples; lower the size or the supersampling", (int)frame->number,
                               (int)cam->width, (int)cam->height, r.samples, r.samples, MAX_SAMPLES);
        goto cleanup;
    }
    r.color = malloc(3 * count);
    r.depth = malloc(count * sizeof *r.depth);
    if (!r.color || !r.depth) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "frame %d: cannot allocate a %dx%d sample buffer",
                               (int)frame->number, r.width, r.height);
        goto cleanup;
    }
    for (int x = 0; x < r.width; x++)
        memcpy(r.color + 3 * (size_t)x, opts->background, 3);
    for (int y = 1; y < r.height; y++)
        memcpy(r.color + 3 * (size_t)y * (size_t)r.width, r.color, 3 * (size_t)r.width);
    for (size_t i = 0; i < count; i++)
        r.depth[i] = -HUGE_VALF;
    /* The light sits a little above and to the right of the camera, so faces
     * seen head-on are not all equally bright. */
    double light[3];
    for (int a = 0; a < 3; a++)
        light[a] = cam->toward[a] + 0.35 * cam->up[a] + 0.2 * cam->right[a];
    mf_v3_normalize(light);
    draw_mesh(&r, frame, cam, opts->color, light);
    if (frame->skeleton)
        draw_skeleton(&r, frame->skeleton, cam);
    if (overlay)
        overlay(&r, cam, user);
    resolve_samples(&r, image);
    *out_image = image;
    image = NULL;
cleanup:
    free(r.color);
    free(r.depth);
    mf_image_free(image);
    return status;
}

mf_status mf_render_image(const mf_render_frame *frame, const mf_render_camera *camera,
                          const mf_render_options *options, mf_image **out_image, mf_error *err)
{
    return mf__render_image_overlay(frame, camera, options, NULL, NULL, out_image, err);
}

mf_status mf__render_image_overlay(const mf_render_frame *frame, const mf_render_camera *camera,
                                   const mf_render_options *options, mf__render_overlay_fn overlay, void *user,
                                   mf_image **out_image, mf_error *err)
{
    *out_image = NULL;
    mf_render_options opts;
    mf_status status = resolve_options(options, &opts, err);
    if (status != MF_OK)
        return status;
    if (camera->width < 1 || camera->height < 1 || camera->width > MAX_CELL_SIDE ||
        camera->height > MAX_CELL_SIDE)
        return mf__error_set(err, MF_ERROR_INVALID, "render: camera size %dx%d is not within 1..%d a side",
                             (int)camera->width, (int)camera->height, MAX_CELL_SIDE);
    return render_with(frame, camera, &opts, overlay, user, out_image, err);
}

/* ---------------------------------------------------------------------
 * Cells with captions, sheets, GIFs
 * ------------------------------------------------------------------- */

static void caption_text(const mf_render_frame *frame, char out[CAPTION_SIZE]);

/* One font scale for every caption of a sheet: 2 where all of them fit, else
 * 1; 0 with no_captions. */
static int caption_scale(const mf_render_frame *frames, size_t count, const mf_render_options *opts)
{
    if (opts->no_captions)
        return 0;
    if (opts->width < 160)
        return 1;
    for (size_t i = 0; i < count; i++) {
        char text[CAPTION_SIZE];
        caption_text(&frames[i], text);
        if (mf__text_width(text, 2) > opts->width - 2 * CAPTION_PADDING)
            return 1;
    }
    return 2;
}

static int caption_strip_height(int scale)
{
    return scale ? mf__text_height(scale) + 2 * CAPTION_PADDING : 0;
}

static void caption_text(const mf_render_frame *frame, char out[CAPTION_SIZE])
{
    static const char *const suffix[] = {"", " \xc2\xb7 input", " \xc2\xb7 mid"};
    if (frame->caption) {
        snprintf(out, CAPTION_SIZE, "%s", frame->caption);
        return;
    }
    unsigned kind = (unsigned)frame->kind <= MF_FRAME_KIND_MID ? (unsigned)frame->kind : 0;
    snprintf(out, CAPTION_SIZE, "frame %d%s", (int)frame->number, suffix[kind]);
}

void mf__image_blit(mf_image *dst, const mf_image *src, int x, int y)
{
    assert(x >= 0 && y >= 0 && x + src->width <= dst->width && y + src->height <= dst->height);
    for (int row = 0; row < src->height; row++)
        memcpy(dst->pixels + 3 * ((size_t)(y + row) * (size_t)dst->width + (size_t)x),
               src->pixels + 3 * (size_t)row * (size_t)src->width, 3 * (size_t)src->width);
}

/* Renders one frame with its caption strip below it (none when scale is 0). */
static mf_status render_cell(const mf_render_frame *frame, const mf_render_camera *cam,
                             const mf_render_options *opts, int scale, mf_image **out_cell, mf_error *err)
{
    *out_cell = NULL;
    mf_image *picture = NULL, *cell = NULL;
    mf_status status = render_with(frame, cam, opts, NULL, NULL, &picture, err);
    if (status != MF_OK || scale == 0) {
        *out_cell = picture;
        return status;
    }
    int strip = caption_strip_height(scale);
    status = mf_image_create(cam->width, cam->height + strip, opts->background, &cell, err);
    if (status != MF_OK) {
        mf_image_free(picture);
        return status;
    }
    mf__image_blit(cell, picture, 0, 0);
    mf_image_free(picture);
    char text[CAPTION_SIZE];
    caption_text(frame, text);
    int x = (cam->width - mf__text_width(text, scale)) / 2;
    if (x < CAPTION_PADDING)
        x = CAPTION_PADDING;
    unsigned kind = (unsigned)frame->kind <= MF_FRAME_KIND_MID ? (unsigned)frame->kind : 0;
    int y = cam->height + (strip - mf__text_height(scale)) / 2;
    const uint8_t *bg = opts->background;
    int dark = 299 * bg[0] + 587 * bg[1] + 114 * bg[2] < 128 * 1000;
    mf__image_draw_text(cell, x, y, scale, text, CAPTION_COLORS[dark][kind]);
    *out_cell = cell;
    return MF_OK;
}

/* Renders every frame as a cell, in parallel over frames. On failure the
 * error is that of the first failing frame (in frame order), whatever the
 * thread count. cells: count slots, all NULL on failure. */
static mf_status render_cells(const mf_render_frame *frames, size_t count, const mf_render_camera *cam,
                              const mf_render_options *opts, int scale, mf_image **cells, mf_error *err)
{
    size_t first_failure = count;
    mf_error failure = {MF_OK, ""};
    long n = (long)count;
#pragma omp parallel for schedule(dynamic, 1)
    for (long i = 0; i < n; i++) {
        mf_error local = {MF_OK, ""};
        if (render_cell(&frames[i], cam, opts, scale, &cells[i], &local) != MF_OK) {
#pragma omp critical(mf_render_failure)
            {
                if ((size_t)i < first_failure) {
                    first_failure = (size_t)i;
                    failure = local;
                }
            }
        }
    }
    if (first_failure == count)
        return MF_OK;
    for (size_t i = 0; i < count; i++) {
        mf_image_free(cells[i]);
        cells[i] = NULL;
    }
    if (err)
        *err = failure;
    return failure.status;
}

static void union_bounds(const mf_render_frame *frames, size_t count, double lo[3], double hi[3])
{
    for (size_t i = 0; i < count; i++)
        mf_render_extend_bounds(&frames[i], lo, hi);
}

mf_status mf_render_sheet(const mf_render_frame *frames, size_t count, const mf_render_options *options,
                          mf_image **out_sheet, mf_error *err)
{
    *out_sheet = NULL;
    assert(frames && count >= 1);
    mf_render_options opts;
    mf_status status = resolve_options(options, &opts, err);
    if (status != MF_OK)
        return status;
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    union_bounds(frames, count, lo, hi);
    mf_render_camera cam;
    fit_camera(lo, hi, &opts, &cam);
    size_t columns = opts.columns != MF_RENDER_AUTO ? (size_t)opts.columns : count < DEFAULT_MAX_COLUMNS ? count : DEFAULT_MAX_COLUMNS;
    if (columns > count)
        columns = count;
    size_t rows = (count + columns - 1) / columns;
    int scale = caption_scale(frames, count, &opts);
    int cell_height = opts.height + caption_strip_height(scale);
    int64_t sheet_width = (int64_t)columns * opts.width, sheet_height = (int64_t)rows * cell_height;
    if (sheet_width > INT32_MAX || sheet_height > INT32_MAX)
        return mf__error_set(err, MF_ERROR_LIMIT, "render: a sheet of %zu x %zu cells is too large", columns, rows);
    mf_image *sheet = NULL;
    status = mf_image_create((int32_t)sheet_width, (int32_t)sheet_height, opts.background, &sheet, err);
    if (status != MF_OK)
        return status;
    mf_image **cells = calloc(count, sizeof *cells);
    if (!cells) {
        mf_image_free(sheet);
        return mf__error_set(err, MF_ERROR_NOMEM, "render: out of memory");
    }
    status = render_cells(frames, count, &cam, &opts, scale, cells, err);
    if (status == MF_OK) {
        for (size_t i = 0; i < count; i++)
            mf__image_blit(sheet, cells[i], (int)(i % columns) * opts.width, (int)(i / columns) * cell_height);
        *out_sheet = sheet;
        sheet = NULL;
    }
    for (size_t i = 0; i < count; i++)
        mf_image_free(cells[i]);
    free(cells);
    mf_image_free(sheet);
    return status;
}

mf_status mf_render_write_sheet(const char *path, const mf_render_frame *frames, size_t count,
                                const mf_render_options *options, mf_error *err)
{
    mf_image *sheet = NULL;
    mf_status status = mf_render_sheet(frames, count, options, &sheet, err);
    if (status == MF_OK)
        status = mf_image_write_png(path, sheet, err);
    mf_image_free(sheet);
    return status;
}

/* Which original a GIF frame shows: originals are repeated to the output rate. */
static size_t original_for(size_t k, size_t count, size_t original_count)
{
    return (size_t)(((uint64_t)k * original_count) / count);
}

mf_status mf_render_write_gif(const char *path, const mf_render_frame *frames, size_t count,
                              const mf_render_frame *originals, size_t original_count,
                              const mf_render_options *options, mf_error *err)
{
    assert(frames && count >= 1 && (originals || original_count == 0));
    mf_render_options opts;
    mf_status status = resolve_options(options, &opts, err);
    if (status != MF_OK)
        return status;
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    union_bounds(frames, count, lo, hi);
    union_bounds(originals, original_count, lo, hi);
    mf_render_camera cam;
    fit_camera(lo, hi, &opts, &cam);

    size_t total = count + original_count;
    mf_image **cells = calloc(total, sizeof *cells);
    mf_image **panels = calloc(count, sizeof *panels);
    if (!cells || !panels) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "%s: out of memory", path);
        goto cleanup;
    }
    int scale = caption_scale(frames, count, &opts), original_scale = caption_scale(originals, original_count, &opts);
    if (original_scale < scale)
        scale = original_scale;
    status = render_cells(frames, count, &cam, &opts, scale, cells, err);
    if (status == MF_OK && original_count)
        status = render_cells(originals, original_count, &cam, &opts, scale, cells + count, err);
    if (status != MF_OK)
        goto cleanup;
    if (original_count == 0) {
        status = mf_image_write_gif(path, (const mf_image *const *)cells, count, opts.fps, err);
        goto cleanup;
    }
    for (size_t k = 0; k < count && status == MF_OK; k++) {
        const mf_image *left = cells[k], *right = cells[count + original_for(k, count, original_count)];
        status = mf_image_create(left->width + right->width, left->height, opts.background, &panels[k], err);
        if (status == MF_OK) {
            mf__image_blit(panels[k], left, 0, 0);
            mf__image_blit(panels[k], right, left->width, 0);
        }
    }
    if (status == MF_OK)
        status = mf_image_write_gif(path, (const mf_image *const *)panels, count, opts.fps, err);
cleanup:
    if (cells)
        for (size_t i = 0; i < total; i++)
            mf_image_free(cells[i]);
    if (panels)
        for (size_t k = 0; k < count; k++)
            mf_image_free(panels[k]);
    free(cells);
    free(panels);
    return status;
}
