/* Tests for the software renderer, contact sheets, PNG and GIF output
 * (render.c, render_image.c) and the `midframe render` command. They look at
 * pixels (decoded with stb_image and giflib), not at file bytes. */
#include "test_support.h"
#include "tools/render_internal.h"
#include "tools/synth_internal.h"
#include "base/mathx.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gif_lib.h>
#include <omp.h>

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wmissing-braces"
#endif
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

static const uint8_t WHITE[3] = {255, 255, 255};

/* ---- helpers ---- */

typedef struct pixel_box {
    int min_x, min_y, max_x, max_y; /* inclusive; min > max when empty */
    long count;
} pixel_box;

static const uint8_t *pixel_at(const uint8_t *pixels, int width, int x, int y)
{
    return pixels + 3 * ((size_t)y * (size_t)width + (size_t)x);
}

static int differs(const uint8_t *rgb, const uint8_t background[3])
{
    return rgb[0] != background[0] || rgb[1] != background[1] || rgb[2] != background[2];
}

/* Bounding box of the pixels that differ from the background within a region. */
static pixel_box covered(const uint8_t *pixels, int width, int x0, int y0, int x1, int y1,
                         const uint8_t background[3])
{
    pixel_box box = {x1, y1, x0 - 1, y0 - 1, 0};
    for (int y = y0; y < y1; y++) {
        for (int x = x0; x < x1; x++) {
            if (!differs(pixel_at(pixels, width, x, y), background))
                continue;
            box.count++;
            if (x < box.min_x)
                box.min_x = x;
            if (x > box.max_x)
                box.max_x = x;
            if (y < box.min_y)
                box.min_y = y;
            if (y > box.max_y)
                box.max_y = y;
        }
    }
    return box;
}

/* Centroid of the pixels where one channel clearly dominates the others. */
static int dominant_centroid(const mf_image *image, int channel, double *out_x, double *out_y)
{
    double sx = 0, sy = 0;
    long n = 0;
    for (int y = 0; y < image->height; y++) {
        for (int x = 0; x < image->width; x++) {
            const uint8_t *p = pixel_at(image->pixels, image->width, x, y);
            int other = channel == 0 ? (p[1] > p[2] ? p[1] : p[2])
                        : channel == 1 ? (p[0] > p[2] ? p[0] : p[2])
                                       : (p[0] > p[1] ? p[0] : p[1]);
            if (p[channel] > 120 && other < 60) {
                sx += x;
                sy += y;
                n++;
            }
        }
    }
    if (n == 0)
        return 0;
    *out_x = sx / (double)n;
    *out_y = sy / (double)n;
    return 1;
}

static mf_mesh *make_box(float x0, float y0, float z0, float x1, float y1, float z1)
{
    const float lo[3] = {x0, y0, z0}, hi[3] = {x1, y1, z1};
    return mf_test_make_box(lo, hi);
}

/* A box with all vertices in one colour. */
static mf_mesh *make_colored_box(const float lo[3], const float hi[3], const uint8_t rgb[3])
{
    mf_mesh *box = mf_test_make_box(lo, hi);
    mf_mesh *colored = NULL;
    assert_int_equal(mf_mesh_create(box->vertex_count, box->triangle_count, 1, &colored, NULL), MF_OK);
    memcpy(colored->positions, box->positions, 3 * sizeof(float) * box->vertex_count);
    memcpy(colored->triangles, box->triangles, 3 * sizeof(uint32_t) * box->triangle_count);
    for (uint32_t v = 0; v < colored->vertex_count; v++)
        memcpy(colored->colors + 3 * v, rgb, 3);
    mf_mesh_free(box);
    return colored;
}

/* Joins several meshes into one. */
static mf_mesh *merge(mf_mesh *const *parts, int count)
{
    uint32_t vertices = 0, triangles = 0;
    for (int i = 0; i < count; i++) {
        vertices += parts[i]->vertex_count;
        triangles += parts[i]->triangle_count;
    }
    mf_mesh *out = NULL;
    assert_int_equal(mf_mesh_create(vertices, triangles, 1, &out, NULL), MF_OK);
    uint32_t v = 0, t = 0;
    for (int i = 0; i < count; i++) {
        const mf_mesh *m = parts[i];
        memcpy(out->positions + 3 * v, m->positions, 3 * sizeof(float) * m->vertex_count);
        for (uint32_t k = 0; k < m->vertex_count; k++) {
            static const uint8_t grey[3] = {128, 128, 128};
            memcpy(out->colors + 3 * (v + k), m->colors ? m->colors + 3 * k : grey, 3);
        }
        for (uint32_t k = 0; k < 3 * m->triangle_count; k++)
            out->triangles[3 * t + k] = m->triangles[k] + v;
        v += m->vertex_count;
        t += m->triangle_count;
    }
    return out;
}

/* One triangle in the plane z = depth, facing +z, with per-vertex colours. */
static mf_mesh *make_triangle(const float xy[3][2], float depth, const uint8_t colors[3][3])
{
    mf_mesh *mesh = NULL;
    assert_int_equal(mf_mesh_create(3, 1, 1, &mesh, NULL), MF_OK);
    for (int k = 0; k < 3; k++) {
        mesh->positions[3 * k + 0] = xy[k][0];
        mesh->positions[3 * k + 1] = xy[k][1];
        mesh->positions[3 * k + 2] = depth;
        memcpy(mesh->colors + 3 * k, colors[k], 3);
        mesh->triangles[k] = (uint32_t)k;
    }
    return mesh;
}

/* The defaults with another cell size: every options struct here starts
 * from mf_render_options_default. */
static mf_render_options cell_options(int32_t width, int32_t height)
{
    mf_render_options options;
    mf_render_options_default(&options);
    options.width = width;
    options.height = height;
    return options;
}

static mf_image *render_one(const mf_render_frame *frame, const mf_render_options *options)
{
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    mf_render_extend_bounds(frame, lo, hi);
    mf_render_camera camera;
    mf_error err;
    assert_int_equal(mf_render_fit_camera(lo, hi, options, &camera, &err), MF_OK);
    mf_image *image = NULL;
    mf_status status = mf_render_image(frame, &camera, options, &image, &err);
    if (status != MF_OK)
        fail_msg("mf_render_image: %s", err.message);
    return image;
}

/* ---- camera and rasterizer ---- */

static void test_unit_cube_front_covers_expected_rectangle(void **state)
{
    (void)state;
    mf_mesh *cube = make_box(-0.5f, -0.5f, -0.5f, 0.5f, 0.5f, 0.5f);
    mf_render_options options = cell_options(200, 160);
    options.margin = 20;
    mf_render_frame frame = {.mesh = cube};
    mf_image *image = render_one(&frame, &options);
    assert_int_equal(image->width, 200);
    assert_int_equal(image->height, 160);
    /* 120 free pixels on the short side for a side of 1: the cube spans pixels 40..159 across, 20..139 down. */
    pixel_box box = covered(image->pixels, image->width, 0, 0, image->width, image->height, WHITE);
    assert_true(abs(box.min_x - 40) <= 1 && abs(box.max_x - 159) <= 1);
    assert_true(abs(box.min_y - 20) <= 1 && abs(box.max_y - 139) <= 1);
    /* Filled, not just outlined, and lit grey. */
    assert_true(box.count >= 118L * 118L);
    const uint8_t *centre = pixel_at(image->pixels, image->width, 100, 80);
    assert_true(centre[0] == centre[1] && centre[1] == centre[2]);
    assert_true(centre[0] > 120 && centre[0] < 255);
    mf_image_free(image);

    /* A portrait cell: now the width binds, 100 free pixels: 30..129 across, 50..149 down. */
    options = cell_options(160, 200);
    options.margin = 30;
    image = render_one(&frame, &options);
    box = covered(image->pixels, image->width, 0, 0, image->width, image->height, WHITE);
    assert_true(abs(box.min_x - 30) <= 1 && abs(box.max_x - 129) <= 1);
    assert_true(abs(box.min_y - 50) <= 1 && abs(box.max_y - 149) <= 1);
    mf_image_free(image);
    mf_mesh_free(cube);
}

static void test_views_look_from_the_documented_sides(void **state)
{
    (void)state;
    /* Red marker at +X, green at +Y, blue at +Z, around an empty centre. */
    const uint8_t red[3] = {255, 0, 0}, green[3] = {0, 255, 0}, blue[3] = {0, 0, 255};
    const float rx0[3] = {0.8f, -0.1f, -0.1f}, rx1[3] = {1.0f, 0.1f, 0.1f};
    const float gy0[3] = {-0.1f, 0.8f, -0.1f}, gy1[3] = {0.1f, 1.0f, 0.1f};
    const float bz0[3] = {-0.1f, -0.1f, 0.8f}, bz1[3] = {0.1f, 0.1f, 1.0f};
    const float o0[3] = {-1, -1, -1}, o1[3] = {-0.9f, -0.9f, -0.9f}; /* fixes the box to [-1, 1] */
    const uint8_t grey[3] = {128, 128, 128};
    mf_mesh *parts[4] = {make_colored_box(rx0, rx1, red), make_colored_box(gy0, gy1, green),
                         make_colored_box(bz0, bz1, blue), make_colored_box(o0, o1, grey)};
    mf_mesh *mesh = merge(parts, 4);
    mf_render_frame frame = {.mesh = mesh};
    struct {
        mf_render_view view;
        int red_side, green_side, blue_side; /* -1 left/top, 0 centre, +1 right/bottom; x for red/blue, y for green */
        int blue_vertical;                   /* blue: compare y instead of x */
    } cases[] = {
        {MF_RENDER_VIEW_FRONT, +1, -1, 0, 0},
        {MF_RENDER_VIEW_BACK, -1, -1, 0, 0},
        {MF_RENDER_VIEW_SIDE, 0, -1, -1, 0},
        {MF_RENDER_VIEW_TOP, +1, 0, +1, 1},
        {MF_RENDER_VIEW_THREE_QUARTER, +1, -1, -1, 0},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        mf_render_options options = cell_options(120, 120);
        options.view = cases[i].view;
        mf_image *image = render_one(&frame, &options);
        double x = 0, y = 0, centre = 60.0;
        if (cases[i].red_side != 0) {
            assert_true(dominant_centroid(image, 0, &x, &y));
            assert_true(cases[i].red_side * (x - centre) > 10);
        }
        if (cases[i].green_side != 0) {
            assert_true(dominant_centroid(image, 1, &x, &y));
            assert_true(cases[i].green_side * (y - centre) > 10);
        }
        if (cases[i].blue_side != 0) {
            assert_true(dominant_centroid(image, 2, &x, &y));
            double along = cases[i].blue_vertical ? y : x;
            assert_true(cases[i].blue_side * (along - centre) > 10);
        }
        static const char *const names[] = {"front", "back", "side", "top", "three-quarter"};
        assert_string_equal(mf_render_view_name(cases[i].view), names[i]);
        assert_int_equal(mf_render_view_from_name(mf_render_view_name(cases[i].view)), (int)cases[i].view);
        mf_image_free(image);
    }
    assert_int_equal(mf_render_view_from_name("diagonal"), -1);
    for (int i = 0; i < 4; i++)
        mf_mesh_free(parts[i]);
    mf_mesh_free(mesh);
}

static void test_nearer_triangle_hides_farther(void **state)
{
    (void)state;
    const float xy[3][2] = {{-1, -1}, {1, -1}, {0, 1}};
    const uint8_t red[3][3] = {{255, 0, 0}, {255, 0, 0}, {255, 0, 0}};
    const uint8_t blue[3][3] = {{0, 0, 255}, {0, 0, 255}, {0, 0, 255}};
    mf_mesh *far_red = make_triangle(xy, 0.0f, red), *near_blue = make_triangle(xy, 1.0f, blue);
    for (int order = 0; order < 2; order++) {
        mf_mesh *parts[2] = {order ? near_blue : far_red, order ? far_red : near_blue};
        mf_mesh *both = merge(parts, 2);
        mf_render_frame frame = {.mesh = both};
        mf_render_options front = cell_options(64, 64);
        mf_image *image = render_one(&frame, &front);
        const uint8_t *p = pixel_at(image->pixels, 64, 32, 36);
        assert_true(p[2] > 150 && p[0] < 20);
        mf_image_free(image);
        /* From behind, the red one is nearer. */
        mf_render_options back = cell_options(64, 64);
        back.view = MF_RENDER_VIEW_BACK;
        image = render_one(&frame, &back);
        p = pixel_at(image->pixels, 64, 32, 36);
        assert_true(p[0] > 150 && p[2] < 20);
        mf_image_free(image);
        mf_mesh_free(both);
    }
    mf_mesh_free(far_red);
    mf_mesh_free(near_blue);
}

static void test_red_vertex_triangle_renders_red_and_colours_interpolate(void **state)
{
    (void)state;
    const float xy[3][2] = {{-1, -1}, {1, -1}, {0, 1}};
    const uint8_t red[3][3] = {{255, 0, 0}, {255, 0, 0}, {255, 0, 0}};
    mf_mesh *triangle = make_triangle(xy, 0.0f, red);
    mf_render_frame frame = {.mesh = triangle};
    mf_render_options options = cell_options(100, 100);
    options.margin = 0;
    mf_image *image = render_one(&frame, &options);
    const uint8_t *p = pixel_at(image->pixels, 100, 50, 60);
    assert_true(p[0] > 180);
    assert_int_equal(p[1], 0);
    assert_int_equal(p[2], 0);
    mf_image_free(image);
    mf_mesh_free(triangle);

    /* Red, green and blue corners: each corner's own colour dominates near it. */
    const uint8_t rgb[3][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}};
    triangle = make_triangle(xy, 0.0f, rgb);
    frame.mesh = triangle;
    image = render_one(&frame, &options);
    const int corners[3][2] = {{6, 96}, {93, 96}, {50, 6}};
    for (int k = 0; k < 3; k++) {
        p = pixel_at(image->pixels, 100, corners[k][0], corners[k][1]);
        for (int c = 0; c < 3; c++)
            if (c != k)
                assert_true(p[k] > p[c] + 100);
    }
    mf_image_free(image);
    mf_mesh_free(triangle);
}

static void test_segments_and_skeleton_colours(void **state)
{
    (void)state;
    mf_mesh *cube = make_box(-1, -1, -1, 1, 1, 1);
    uint8_t labels[8];
    memset(labels, MF_SEGMENT_LEFT_FOREARM, sizeof labels);
    mf_render_frame frame = {.mesh = cube, .labels = labels};
    mf_render_options options = cell_options(80, 80);
    options.color = MF_RENDER_COLOR_SEGMENTS;
    mf_image *image = render_one(&frame, &options);
    uint8_t expected[3];
    mf_render_segment_color(MF_SEGMENT_LEFT_FOREARM, expected);
    const uint8_t *p = pixel_at(image->pixels, 80, 40, 40);
    /* Shading scales the hue; the channel ratios stay. */
    for (int c = 1; c < 3; c++)
        assert_true(fabs((double)p[c] / p[0] - (double)expected[c] / expected[0]) < 0.03);
    mf_image_free(image);

    /* No labels: an error, not a guess. */
    frame.labels = NULL;
    mf_render_camera camera;
    double lo[3] = {-1, -1, -1}, hi[3] = {1, 1, 1};
    mf_error err;
    assert_int_equal(mf_render_fit_camera(lo, hi, &options, &camera, &err), MF_OK);
    assert_int_equal(mf_render_image(&frame, &camera, &options, &image, &err), MF_ERROR_INVALID);
    assert_null(image);
    assert_non_null(strstr(err.message, "label"));

    /* The skeleton is drawn over the surface although every joint is inside the cube. */
    mf_rig rig;
    memset(&rig, 0, sizeof rig);
    for (int j = 0; j < MF_JOINT_COUNT; j++) {
        rig.joints[j][0] = -0.8 + 0.16 * j;
        rig.joints[j][1] = (j % 2) ? 0.5 : -0.5;
        rig.joints[j][2] = 0.0;
    }
    rig.ends[MF_END_HEAD_TOP][1] = 0.9;
    rig.has_end[MF_END_HEAD_TOP] = 1;
    frame.skeleton = &rig;
    options.color = MF_RENDER_COLOR_MESH;
    options.width = options.height = 200;
    options.margin = 0; /* the cube fills the cell: 100 pixels a unit, centre (100, 100) */
    image = render_one(&frame, &options);
    for (int j = 0; j < MF_JOINT_COUNT; j++) {
        p = pixel_at(image->pixels, 200, (int)(100 + 100 * rig.joints[j][0]), (int)(100 - 100 * rig.joints[j][1]));
        assert_true(p[0] > 200 && p[1] < 80 && p[2] < 80);
    }
    /* Bone from the torso centre (joint 0) to the neck (joint 1), at its middle: dark. */
    double mx = 0.5 * (rig.joints[0][0] + rig.joints[1][0]), my = 0.5 * (rig.joints[0][1] + rig.joints[1][1]);
    p = pixel_at(image->pixels, 200, (int)(100 + 100 * mx), (int)(100 - 100 * my));
    assert_true(p[0] < 80 && p[1] < 80 && p[2] < 80);
    /* head_top dot, drawn because has_end is set. */
    p = pixel_at(image->pixels, 200, 100, 10);
    assert_true(p[0] > 200 && p[1] > 150 && p[2] < 100);
    mf_image_free(image);
    mf_mesh_free(cube);
}

/* ---- sheets ---- */

static void test_sheet_frames_share_one_scale(void **state)
{
    (void)state;
    mf_mesh *small = make_box(-0.5f, -0.5f, -0.5f, 0.5f, 0.5f, 0.5f);
    mf_mesh *large = make_box(-1, -1, -1, 1, 1, 1);
    mf_render_frame frames[2] = {{.mesh = small}, {.mesh = large}};
    mf_render_options options = cell_options(160, 160);
    options.no_captions = 1;
    mf_image *sheet = NULL;
    mf_error err;
    assert_int_equal(mf_render_sheet(frames, 2, &options, &sheet, &err), MF_OK);
    assert_int_equal(sheet->width, 320);
    assert_int_equal(sheet->height, 160);
    pixel_box a = covered(sheet->pixels, sheet->width, 0, 0, 160, 160, WHITE);
    pixel_box b = covered(sheet->pixels, sheet->width, 160, 0, 320, 160, WHITE);
    double wa = a.max_x - a.min_x + 1, wb = b.max_x - b.min_x + 1;
    double ha = a.max_y - a.min_y + 1, hb = b.max_y - b.min_y + 1;
    assert_true(fabs(wb / wa - 2.0) < 0.04);
    assert_true(fabs(hb / ha - 2.0) < 0.04);
    /* Both centred on the same spot of their cells: the frames line up. */
    assert_true(fabs(0.5 * (a.min_x + a.max_x) - (0.5 * (b.min_x + b.max_x) - 160)) <= 1.0);
    assert_true(fabs(0.5 * (a.min_y + a.max_y) - 0.5 * (b.min_y + b.max_y)) <= 1.0);
    mf_image_free(sheet);

    /* Rows: 5 frames in 2 columns make 3 rows. */
    mf_render_frame five[5] = {{.mesh = small}, {.mesh = large}, {.mesh = small}, {.mesh = large}, {.mesh = small}};
    options.columns = 2;
    assert_int_equal(mf_render_sheet(five, 5, &options, &sheet, &err), MF_OK);
    assert_int_equal(sheet->width, 320);
    assert_int_equal(sheet->height, 480);
    pixel_box empty_cell = covered(sheet->pixels, sheet->width, 160, 320, 320, 480, WHITE);
    assert_int_equal(empty_cell.count, 0);
    pixel_box last = covered(sheet->pixels, sheet->width, 0, 320, 160, 480, WHITE);
    assert_true(last.count > 0);
    mf_image_free(sheet);
    mf_mesh_free(small);
    mf_mesh_free(large);
}

/* The colour that most non-background pixels of a region have. */
static void most_common_color(const mf_image *image, int x0, int y0, int x1, int y1, uint8_t out[3])
{
    long best = 0;
    memset(out, 0, 3);
    for (int y = y0; y < y1; y++) {
        for (int x = x0; x < x1; x++) {
            const uint8_t *c = pixel_at(image->pixels, image->width, x, y);
            if (!differs(c, WHITE))
                continue;
            long n = 0;
            for (int yy = y0; yy < y1; yy++)
                for (int xx = x0; xx < x1; xx++)
                    n += memcmp(pixel_at(image->pixels, image->width, xx, yy), c, 3) == 0;
            if (n > best) {
                best = n;
                memcpy(out, c, 3);
            }
        }
    }
}

static void test_captions_appear_and_differ_by_kind(void **state)
{
    (void)state;
    mf_mesh *box = make_box(-1, -1, -1, 1, 1, 1);
    mf_render_frame frames[3] = {
        {.mesh = box, .number = 12, .kind = MF_FRAME_KIND_INPUT},
        {.mesh = box, .number = 13, .kind = MF_FRAME_KIND_MID},
        {.mesh = box, .number = 14, .caption = "custom"},
    };
    mf_render_options options = cell_options(100, 100);
    mf_image *sheet = NULL;
    mf_error err;
    assert_int_equal(mf_render_sheet(frames, 3, &options, &sheet, &err), MF_OK);
    assert_int_equal(sheet->width, 300);
    assert_true(sheet->height > 100);
    pixel_box strips[3];
    for (int i = 0; i < 3; i++) {
        strips[i] = covered(sheet->pixels, sheet->width, 100 * i, 100, 100 * (i + 1), sheet->height, WHITE);
        assert_true(strips[i].count > 20);
        /* Centred text, inside its own cell. */
        assert_true(strips[i].min_x >= 100 * i && strips[i].max_x < 100 * (i + 1));
        assert_true(abs((strips[i].min_x + strips[i].max_x) / 2 - (100 * i + 50)) <= 3);
    }
    /* "frame 12 · input" is longer than "custom". */
    assert_true(strips[0].max_x - strips[0].min_x > strips[2].max_x - strips[2].min_x);
    uint8_t input[3], mid[3];
    most_common_color(sheet, 0, 100, 100, sheet->height, input);
    most_common_color(sheet, 100, 100, 200, sheet->height, mid);
    assert_true(input[2] > input[0] + 80); /* blue */
    assert_true(mid[0] > mid[2] + 80);     /* orange */
    mf_image_free(sheet);

    /* Without captions the cells are exactly the requested size. */
    options.no_captions = 1;
    assert_int_equal(mf_render_sheet(frames, 3, &options, &sheet, &err), MF_OK);
    assert_int_equal(sheet->height, 100);
    mf_image_free(sheet);
    mf_mesh_free(box);
}

/* A caption's control characters and non-ASCII letters are drawn as '?'
 * (the font has printable ASCII only), the middle dot as itself. */
static void test_caption_draws_unprintable_characters_as_question_marks(void **state)
{
    (void)state;
    mf_mesh *box = make_box(-1, -1, -1, 1, 1, 1);
    mf_render_frame frames[2] = {{.mesh = box, .caption = "a\x01" "b\x7f" "\xc3\xa9"}, {.mesh = box, .caption = "a?b??"}};
    mf_render_options options;
    mf_render_options_default(&options);
    options.width = 100;
    options.height = 100;
    mf_image *odd = NULL, *plain = NULL;
    assert_int_equal(mf_render_sheet(&frames[0], 1, &options, &odd, NULL), MF_OK);
    assert_int_equal(mf_render_sheet(&frames[1], 1, &options, &plain, NULL), MF_OK);
    assert_int_equal(odd->width, plain->width);
    assert_int_equal(odd->height, plain->height);
    assert_memory_equal(odd->pixels, plain->pixels, 3 * (size_t)odd->width * (size_t)odd->height);
    mf_image_free(odd);
    mf_image_free(plain);
    mf_mesh_free(box);
}

/* ---- files ---- */

static void test_png_written_is_decodable_and_sized(void **state)
{
    (void)state;
    const char *dir = mf_test_make_tmpdir("render-png");
    char path[1024];
    snprintf(path, sizeof path, "%s/image.png", dir);

    /* Lossless round trip of an arbitrary image. */
    mf_image *image = NULL;
    const uint8_t fill[3] = {10, 20, 30};
    assert_int_equal(mf_image_create(37, 23, fill, &image, NULL), MF_OK);
    for (size_t i = 0; i < 3u * 37 * 23; i++)
        image->pixels[i] = (uint8_t)(i * 7 + i / 3);
    mf_error err;
    assert_int_equal(mf_image_write_png(path, image, &err), MF_OK);
    int w, h, channels;
    uint8_t *decoded = stbi_load(path, &w, &h, &channels, 3);
    assert_non_null(decoded);
    assert_int_equal(w, 37);
    assert_int_equal(h, 23);
    assert_memory_equal(decoded, image->pixels, 3u * 37 * 23);
    stbi_image_free(decoded);
    mf_image_free(image);
    assert_int_equal((int)mf_test_count_entries(dir), 1); /* no temporary file left behind */

    /* A sheet: 3 cells of 90x70 in 2 columns, with caption strips. */
    mf_mesh *box = make_box(0, 0, 0, 1, 2, 1);
    mf_render_frame frames[3] = {{.mesh = box}, {.mesh = box}, {.mesh = box}};
    mf_render_options options = cell_options(90, 70);
    options.columns = 2;
    snprintf(path, sizeof path, "%s/sheet.png", dir);
    assert_int_equal(mf_render_write_sheet(path, frames, 3, &options, &err), MF_OK);
    decoded = stbi_load(path, &w, &h, &channels, 3);
    assert_non_null(decoded);
    assert_int_equal(w, 180);
    assert_true(h > 140 && (h - 140) % 2 == 0 && (h - 140) / 2 < 40);
    stbi_image_free(decoded);

    /* Unwritable place: an I/O error naming the file, nothing left behind. */
    snprintf(path, sizeof path, "%s/missing/sheet.png", dir);
    assert_int_equal(mf_render_write_sheet(path, frames, 1, &options, &err), MF_ERROR_IO);
    assert_non_null(strstr(err.message, "missing/sheet.png"));
    assert_int_equal((int)mf_test_count_entries(dir), 2);
    mf_mesh_free(box);

    /* Invalid options are reported, not clamped. */
    mf_render_options bad = cell_options(256, 256);
    bad.supersample = 9;
    assert_int_equal(mf_render_sheet(frames, 1, &bad, &image, &err), MF_ERROR_INVALID);
    bad = cell_options(20, 20);
    bad.margin = 10;
    assert_int_equal(mf_render_sheet(frames, 1, &bad, &image, &err), MF_ERROR_INVALID);
    /* 0 means 0: a zero-initialised struct (cells of 0 x 0) and 0 columns are rejected, a
     * negative margin other than MF_RENDER_AUTO too. */
    bad = (mf_render_options){0};
    assert_int_equal(mf_render_sheet(frames, 1, &bad, &image, &err), MF_ERROR_INVALID);
    bad = cell_options(64, 64);
    bad.columns = 0;
    assert_int_equal(mf_render_sheet(frames, 1, &bad, &image, &err), MF_ERROR_INVALID);
    bad = cell_options(64, 64);
    bad.margin = -2;
    assert_int_equal(mf_render_sheet(frames, 1, &bad, &image, &err), MF_ERROR_INVALID);
    assert_int_equal(mf_image_create(0, 5, NULL, &image, &err), MF_ERROR_INVALID);
    assert_int_equal(mf_image_create(40000, 5, NULL, &image, &err), MF_ERROR_LIMIT);
    mf_image_free(NULL);
}

static GifFileType *open_gif(const char *path)
{
    int error = 0;
    GifFileType *gif = DGifOpenFileName(path, &error);
    if (!gif)
        fail_msg("cannot open %s: %s", path, GifErrorString(error));
    if (DGifSlurp(gif) != GIF_OK)
        fail_msg("cannot read %s: %s", path, GifErrorString(gif->Error));
    return gif;
}

static int has_loop_extension(const GifFileType *gif)
{
    const SavedImage *first = &gif->SavedImages[0];
    for (int i = 0; i + 1 < first->ExtensionBlockCount; i++) {
        const ExtensionBlock *b = &first->ExtensionBlocks[i];
        const ExtensionBlock *next = &first->ExtensionBlocks[i + 1];
        if (b->Function == APPLICATION_EXT_FUNC_CODE && b->ByteCount == 11 &&
            memcmp(b->Bytes, "NETSCAPE2.0", 11) == 0 && next->ByteCount == 3 && next->Bytes[0] == 1 &&
            next->Bytes[1] == 0 && next->Bytes[2] == 0)
            return 1;
    }
    return 0;
}

/* The RGB of a pixel of GIF frame k. */
static void gif_pixel(const GifFileType *gif, int k, int x, int y, uint8_t out[3])
{
    const SavedImage *image = &gif->SavedImages[k];
    const ColorMapObject *map = image->ImageDesc.ColorMap ? image->ImageDesc.ColorMap : gif->SColorMap;
    int index = image->RasterBits[y * image->ImageDesc.Width + x];
    out[0] = map->Colors[index].Red;
    out[1] = map->Colors[index].Green;
    out[2] = map->Colors[index].Blue;
}

static void test_gif_has_frames_delays_and_loops(void **state)
{
    (void)state;
    const char *dir = mf_test_make_tmpdir("render-gif");
    char path[1024];
    snprintf(path, sizeof path, "%s/anim.gif", dir);
    mf_mesh *boxes[5];
    mf_render_frame frames[24];
    for (int i = 0; i < 5; i++) {
        boxes[i] = make_box(-1 + 0.2f * i, -1, -1, 0.2f * i, 1, 1); /* moves right */
        frames[i] = (mf_render_frame){.mesh = boxes[i], .number = i, .kind = i % 2 ? MF_FRAME_KIND_MID
                                                                                     : MF_FRAME_KIND_INPUT};
    }
    mf_render_options options = cell_options(64, 48);
    options.fps = 10;
    mf_error err;
    assert_int_equal(mf_render_write_gif(path, frames, 5, NULL, 0, &options, &err), MF_OK);
    GifFileType *gif = open_gif(path);
    assert_int_equal(gif->ImageCount, 5);
    assert_int_equal(gif->SWidth, 64);
    assert_true(gif->SHeight > 48); /* the caption strip */
    assert_true(has_loop_extension(gif));
    double previous = -1;
    for (int k = 0; k < 5; k++) {
        GraphicsControlBlock control;
        assert_int_equal(DGifSavedExtensionToGCB(gif, k, &control), GIF_OK);
        assert_int_equal(control.DelayTime, 10);
        /* The box moves right from frame to frame. */
        int left = -1;
        for (int x = 0; x < 64 && left < 0; x++) {
            uint8_t rgb[3];
            gif_pixel(gif, k, x, 24, rgb);
            if (differs(rgb, WHITE) && rgb[0] < 250)
                left = x;
        }
        assert_true(left > previous);
        previous = left;
    }
    DGifCloseFile(gif, NULL);

    /* 24 fps: the delays are not all 4 cs but add up to one second. */
    for (int i = 0; i < 24; i++)
        frames[i] = (mf_render_frame){.mesh = boxes[i % 5], .number = i};
    options.fps = 24;
    options.no_captions = 1;
    assert_int_equal(mf_render_write_gif(path, frames, 24, NULL, 0, &options, &err), MF_OK);
    gif = open_gif(path);
    assert_int_equal(gif->ImageCount, 24);
    assert_int_equal(gif->SHeight, 48);
    int total = 0;
    for (int k = 0; k < 24; k++) {
        GraphicsControlBlock control;
        assert_int_equal(DGifSavedExtensionToGCB(gif, k, &control), GIF_OK);
        assert_true(control.DelayTime == 4 || control.DelayTime == 5);
        total += control.DelayTime;
    }
    assert_int_equal(total, 100);
    DGifCloseFile(gif, NULL);
    for (int i = 0; i < 5; i++)
        mf_mesh_free(boxes[i]);
    assert_int_equal((int)mf_test_count_entries(dir), 1);
}

static void test_gif_compare_repeats_originals(void **state)
{
    (void)state;
    const char *dir = mf_test_make_tmpdir("render-gif-compare");
    char path[1024];
    snprintf(path, sizeof path, "%s/compare.gif", dir);
    const float lo[3] = {-1, -1, -1}, hi[3] = {1, 1, 1};
    const uint8_t colors[3][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}};
    mf_mesh *grey = mf_test_make_box(lo, hi);
    mf_mesh *originals_mesh[3];
    mf_render_frame frames[7], originals[3];
    for (int j = 0; j < 3; j++) {
        originals_mesh[j] = make_colored_box(lo, hi, colors[j]);
        originals[j] = (mf_render_frame){.mesh = originals_mesh[j], .number = j};
    }
    for (int k = 0; k < 7; k++)
        frames[k] = (mf_render_frame){.mesh = grey, .number = k};
    mf_render_options options = cell_options(40, 40);
    options.fps = 7;
    options.no_captions = 1;
    mf_error err;
    assert_int_equal(mf_render_write_gif(path, frames, 7, originals, 3, &options, &err), MF_OK);
    GifFileType *gif = open_gif(path);
    assert_int_equal(gif->ImageCount, 7);
    assert_int_equal(gif->SWidth, 80);
    assert_int_equal(gif->SHeight, 40);
    for (int k = 0; k < 7; k++) {
        uint8_t left[3], right[3];
        gif_pixel(gif, k, 20, 20, left);
        gif_pixel(gif, k, 60, 20, right);
        assert_true(left[0] == left[1] && left[1] == left[2]);
        int shown = k * 3 / 7; /* floor(k A / B) */
        for (int c = 0; c < 3; c++)
            if (c != shown)
                assert_true(right[shown] > right[c] + 100);
    }
    DGifCloseFile(gif, NULL);
    mf_mesh_free(grey);
    for (int j = 0; j < 3; j++)
        mf_mesh_free(originals_mesh[j]);
}

static void test_output_is_deterministic(void **state)
{
    (void)state;
    mf_mesh *a = make_box(-1, -1, -1, 1, 2, 1), *b = make_box(-0.5f, 0, -2, 1, 1, 0);
    mf_render_frame frames[4] = {{.mesh = a}, {.mesh = b}, {.mesh = a, .kind = MF_FRAME_KIND_MID}, {.mesh = b}};
    mf_render_options options = cell_options(64, 64);
    options.view = MF_RENDER_VIEW_THREE_QUARTER;
    mf_image *first = NULL, *second = NULL;
    /* Frames are rendered in parallel: one thread and several give the same pixels. */
    int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    assert_int_equal(mf_render_sheet(frames, 4, &options, &first, NULL), MF_OK);
    omp_set_num_threads(threads > 1 ? threads : 3);
    assert_int_equal(mf_render_sheet(frames, 4, &options, &second, NULL), MF_OK);
    omp_set_num_threads(threads);
    assert_int_equal(first->width, second->width);
    assert_memory_equal(first->pixels, second->pixels, 3u * (size_t)first->width * (size_t)first->height);
    mf_image_free(first);
    mf_image_free(second);
    mf_mesh_free(a);
    mf_mesh_free(b);
}

/* ---- the walking figure (the command's own behaviour is in tests/cli/render.sh) ---- */

/* CesiumMan frames 0..3 in segment colours with their skeletons, as
 * `midframe render --color segments --labels --skeleton --input-every 3` draws
 * them: every segment's hue shows, shaded, in the first cell. */
static void test_walking_figure_shows_every_segment(void **state)
{
    (void)state;
    const char *shared = mf_test_shared("cesiumman-walk/frames");
    MF_TEST_SKIP_UNLESS(shared != NULL);
    char frames_dir[2048], labels_path[2048];
    snprintf(frames_dir, sizeof frames_dir, "%s", shared);
    shared = mf_test_shared("cesiumman-walk/labels.txt");
    MF_TEST_SKIP_UNLESS(shared != NULL);
    snprintf(labels_path, sizeof labels_path, "%s", shared);
    shared = mf_test_shared("cesiumman-walk/joints.json");
    MF_TEST_SKIP_UNLESS(shared != NULL);
    mf_motion *joints = NULL;
    assert_int_equal(mf_motion_read(shared, &joints, NULL), MF_OK);
    uint8_t *labels = NULL;
    size_t label_count = 0;
    assert_int_equal(mf_labels_read(labels_path, &labels, &label_count, NULL), MF_OK);
    mf_mesh *meshes[4];
    mf_render_frame frames[4];
    memset(frames, 0, sizeof frames);
    for (int i = 0; i < 4; i++) {
        char path[2100];
        snprintf(path, sizeof path, "%s/frame_%03d.ply", frames_dir, i);
        assert_int_equal(mf_mesh_read(path, &meshes[i], NULL, NULL), MF_OK);
        assert_int_equal(label_count, meshes[i]->vertex_count);
        frames[i].mesh = meshes[i];
        frames[i].labels = labels;
        frames[i].skeleton = &joints->frames[i].posed;
        frames[i].number = i;
        frames[i].kind = i % 3 == 0 ? MF_FRAME_KIND_INPUT : MF_FRAME_KIND_MID;
    }
    mf_render_options options;
    mf_render_options_default(&options);
    options.color = MF_RENDER_COLOR_SEGMENTS;
    options.width = 100;
    options.height = 120;
    mf_image *sheet = NULL;
    assert_int_equal(mf_render_sheet(frames, 4, &options, &sheet, NULL), MF_OK);
    int w = sheet->width;
    assert_int_equal(w, 400);
    assert_true(sheet->height > 120);
    for (int segment = 0; segment < MF_SEGMENT_COUNT; segment++) {
        uint8_t hue[3];
        mf_render_segment_color(segment, hue);
        int found = 0;
        for (int y = 0; y < 120 && !found; y++)
            for (int x = 0; x < 100 && !found; x++) {
                const uint8_t *p = pixel_at(sheet->pixels, w, x, y);
                /* Shaded: a common factor on all three channels. */
                double f = (double)p[0] / hue[0];
                found = f > 0.3 && fabs(p[1] - f * hue[1]) < 4 && fabs(p[2] - f * hue[2]) < 4;
            }
        if (!found)
            fail_msg("segment %d's colour is not in the first cell", segment);
    }
    mf_image_free(sheet);
    for (int i = 0; i < 4; i++)
        mf_mesh_free(meshes[i]);
    free(labels);
    mf_motion_free(joints);
}

/* ---- the rig preview (render_rig.c) ---- */

enum { PREVIEW_SIZE = 256 };

/* A synthetic body (y up, facing +z, its left +x) and a result filled by
 * hand with its true rig, as mf_autorig would fill it. */
static mf_mesh *preview_body(mf_autorig_result *result)
{
    mf_synth_options options;
    mf_synth_options_default(&options);
    options.frames = 1;
    options.resolution = 64;
    mf_synth *synth = NULL;
    assert_int_equal(mf_synth_create(&options, &synth, NULL), MF_OK);
    mf_mesh *mesh = NULL;
    assert_int_equal(mf_synth_frame(synth, 0, &mesh, NULL, NULL), MF_OK);
    memset(result, 0, sizeof *result);
    mf_synth_rest_rig(synth, &result->rig);
    result->up[1] = 1.0;
    result->facing[2] = 1.0;
    result->height = options.height;
    result->facing_cue = MF_FACING_CUE_FEET;
    mf_synth_free(synth);
    return mesh;
}

static mf_image *render_preview(const mf_mesh *mesh, const mf_autorig_result *result, int failed)
{
    mf_rig_preview preview = {.mesh = mesh, .result = result, .failed = failed, .caption = "test body"};
    mf_image *image = NULL;
    mf_error err;
    if (mf_render_rig_preview(&preview, PREVIEW_SIZE, &image, &err) != MF_OK)
        fail_msg("mf_render_rig_preview: %s", err.message);
    return image;
}

/* Pixels of one mark's colour (within 6 a channel) in a region, and their mean x. */
static long count_ink(const mf_image *image, mf__rig_ink ink, int x0, int y0, int x1, int y1, double *out_mean_x)
{
    uint8_t rgb[3];
    mf__rig_preview_get_color(ink, rgb);
    long n = 0;
    double sum = 0;
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++) {
            const uint8_t *p = pixel_at(image->pixels, image->width, x, y);
            if (abs(p[0] - rgb[0]) <= 6 && abs(p[1] - rgb[1]) <= 6 && abs(p[2] - rgb[2]) <= 6) {
                n++;
                sum += x;
            }
        }
    if (out_mean_x)
        *out_mean_x = n ? sum / (double)n : -1.0;
    return n;
}

/* Front and side views side by side with a caption below; in the front view
 * the subject faces us, so its left is on the image's right. */
static void test_rig_preview_shows_left_on_the_right_of_the_front_view(void **state)
{
    (void)state;
    mf_autorig_result result;
    mf_mesh *mesh = preview_body(&result);
    mf_image *image = render_preview(mesh, &result, 0);
    assert_int_equal(image->width, 2 * PREVIEW_SIZE);
    assert_true(image->height > PREVIEW_SIZE + 2 * mf__text_height(1));
    double left_x, right_x, centre_x;
    long left = count_ink(image, MF__RIG_INK_LEFT, 0, 0, PREVIEW_SIZE, PREVIEW_SIZE, &left_x);
    long right = count_ink(image, MF__RIG_INK_RIGHT, 0, 0, PREVIEW_SIZE, PREVIEW_SIZE, &right_x);
    long centre = count_ink(image, MF__RIG_INK_CENTRE, 0, 0, PREVIEW_SIZE, PREVIEW_SIZE, &centre_x);
    assert_true(left > 50 && right > 50 && centre > 20);
    assert_true(left_x > PREVIEW_SIZE / 2 + 10);
    assert_true(right_x < PREVIEW_SIZE / 2 - 10);
    assert_true(fabs(centre_x - PREVIEW_SIZE / 2) < 30);
    /* The side view has both sides' joints, and no ring: nothing is unsure. */
    assert_true(count_ink(image, MF__RIG_INK_LEFT, PREVIEW_SIZE, 0, 2 * PREVIEW_SIZE, PREVIEW_SIZE, NULL) > 20);
    assert_int_equal(count_ink(image, MF__RIG_INK_RING, 0, 0, 2 * PREVIEW_SIZE, PREVIEW_SIZE, NULL), 0);
    /* The mesh is drawn too: the views are far from blank. */
    pixel_box drawn = covered(image->pixels, image->width, 0, 0, PREVIEW_SIZE, PREVIEW_SIZE, WHITE);
    assert_true(drawn.count > PREVIEW_SIZE * PREVIEW_SIZE / 20);
    mf_image_free(image);
    mf_mesh_free(mesh);
}

static void rotate_point(const double m[9], const double shift[3], double p[3])
{
    double q[3] = {p[0], p[1], p[2]};
    for (int a = 0; a < 3; a++)
        p[a] = m[3 * a] * q[0] + m[3 * a + 1] * q[1] + m[3 * a + 2] * q[2] + shift[a];
}

/* The views are in the rig's own frame: the body turned (up along a slanted
 * axis) and moved, with its rig, up and facing turned alike, looks the same. */
static void test_rig_preview_is_drawn_in_the_rig_frame(void **state)
{
    (void)state;
    mf_autorig_result upright, turned;
    mf_mesh *mesh = preview_body(&upright);
    mf_image *reference = render_preview(mesh, &upright, 0);
    /* A rotation about a slanted axis: no coordinate axis stays up. */
    double axis[3] = {0.3, -0.8, 0.52}, q[4], m[9];
    const double shift[3] = {4.0, -7.5, 2.25};
    mf_v3_normalize(axis);
    mf_quat_from_axis_angle(q, axis, 2.1);
    mf_quat_to_matrix(q, m);
    turned = upright;
    for (int j = 0; j < MF_JOINT_COUNT; j++)
        rotate_point(m, shift, turned.rig.joints[j]);
    for (int e = 0; e < MF_END_COUNT; e++)
        rotate_point(m, shift, turned.rig.ends[e]);
    const double none[3] = {0, 0, 0};
    rotate_point(m, none, turned.up);
    rotate_point(m, none, turned.facing);
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        double p[3] = {mesh->positions[3 * v], mesh->positions[3 * v + 1], mesh->positions[3 * v + 2]};
        rotate_point(m, shift, p);
        for (int a = 0; a < 3; a++)
            mesh->positions[3 * v + a] = (float)p[a];
    }
    mf_image *image = render_preview(mesh, &turned, 0);
    assert_int_equal(image->width, reference->width);
    /* The views only: the caption names the (turned) axes. */
    long different = 0;
    for (int y = 0; y < PREVIEW_SIZE; y++)
        for (int x = 0; x < image->width; x++) {
            const uint8_t *a = pixel_at(image->pixels, image->width, x, y);
            const uint8_t *b = pixel_at(reference->pixels, image->width, x, y);
            different += abs(a[0] - b[0]) > 48 || abs(a[1] - b[1]) > 48 || abs(a[2] - b[2]) > 48;
        }
    if (different > 2 * PREVIEW_SIZE * PREVIEW_SIZE / 200)
        fail_msg("%ld of %d pixels differ from the upright body's preview", different, 2 * PREVIEW_SIZE * PREVIEW_SIZE);
    mf_image_free(image);
    mf_image_free(reference);
    mf_mesh_free(mesh);
}

/* An unsure joint or end is ringed, in both views. */
static void test_rig_preview_rings_unsure_points(void **state)
{
    (void)state;
    mf_autorig_result result;
    mf_mesh *mesh = preview_body(&result);
    result.joint_unsure[MF_JOINT_LEFT_KNEE] = 1;
    mf_image *knee = render_preview(mesh, &result, 0);
    long front = count_ink(knee, MF__RIG_INK_RING, 0, 0, PREVIEW_SIZE, PREVIEW_SIZE, NULL);
    long side = count_ink(knee, MF__RIG_INK_RING, PREVIEW_SIZE, 0, 2 * PREVIEW_SIZE, PREVIEW_SIZE, NULL);
    assert_true(front > 10 && side > 10);
    result.end_unsure[MF_END_HEAD_TOP] = 1;
    mf_image *both = render_preview(mesh, &result, 0);
    assert_true(count_ink(both, MF__RIG_INK_RING, 0, 0, PREVIEW_SIZE, PREVIEW_SIZE, NULL) > front + 10);
    mf_image_free(knee);
    mf_image_free(both);
    mf_mesh_free(mesh);
}

/* No person found: the mesh and the extremities as dots, no bones; up and
 * facing may be unset (then the mesh's own axes). */
static void test_rig_preview_of_a_failure_draws_the_extremities(void **state)
{
    (void)state;
    mf_autorig_result result;
    mf_mesh *mesh = preview_body(&result);
    result.extremity_count = 0;
    memset(result.up, 0, sizeof result.up);
    memset(result.facing, 0, sizeof result.facing);
    mf_image *none = render_preview(mesh, &result, 1);
    assert_int_equal(count_ink(none, MF__RIG_INK_EXTREMITY, 0, 0, 2 * PREVIEW_SIZE, PREVIEW_SIZE, NULL), 0);
    result.extremity_count = 3;
    memcpy(result.extremities[0], result.rig.ends[MF_END_HEAD_TOP], sizeof result.extremities[0]);
    memcpy(result.extremities[1], result.rig.ends[MF_END_LEFT_HAND], sizeof result.extremities[0]);
    memcpy(result.extremities[2], result.rig.ends[MF_END_RIGHT_FOOT], sizeof result.extremities[0]);
    mf_image *three = render_preview(mesh, &result, 1);
    double front_x;
    assert_true(count_ink(three, MF__RIG_INK_EXTREMITY, 0, 0, PREVIEW_SIZE, PREVIEW_SIZE, &front_x) > 60);
    assert_true(count_ink(three, MF__RIG_INK_EXTREMITY, PREVIEW_SIZE, 0, 2 * PREVIEW_SIZE, PREVIEW_SIZE, NULL) > 60);
    /* Head and left hand (+x, the image's right) outweigh the right foot. */
    assert_true(front_x > PREVIEW_SIZE / 2);
    for (int ink = MF__RIG_INK_LEFT; ink <= MF__RIG_INK_RING; ink++)
        assert_int_equal(count_ink(three, (mf__rig_ink)ink, 0, 0, 2 * PREVIEW_SIZE, PREVIEW_SIZE, NULL), 0);
    mf_image_free(none);
    mf_image_free(three);
    mf_mesh_free(mesh);
}

static void expect_refusal(const mf_mesh *mesh, const mf_autorig_result *result, int failed, int32_t size,
                           const char *message)
{
    mf_rig_preview preview = {.mesh = mesh, .result = result, .failed = failed};
    mf_image *image = (mf_image *)&preview; /* not NULL: the call must clear it */
    mf_error err;
    assert_int_equal(mf_render_rig_preview(&preview, size, &image, &err), MF_ERROR_INVALID);
    assert_null(image);
    if (!strstr(err.message, message))
        fail_msg("\"%s\" does not say \"%s\"", err.message, message);
}

static void test_rig_preview_refuses_bad_results_and_sizes(void **state)
{
    (void)state;
    mf_autorig_result result;
    mf_mesh *mesh = preview_body(&result);
    expect_refusal(mesh, &result, 0, 63, "63 pixels");
    expect_refusal(mesh, &result, 0, 4097, "4097 pixels");
    mf_autorig_result bad = result;
    bad.rig.joints[MF_JOINT_RIGHT_ELBOW][1] = NAN;
    expect_refusal(mesh, &bad, 0, 64, "right_elbow");
    bad = result;
    bad.rig.ends[MF_END_LEFT_FOOT][2] = INFINITY;
    expect_refusal(mesh, &bad, 0, 64, "left_foot");
    bad = result;
    memset(bad.facing, 0, sizeof bad.facing);
    expect_refusal(mesh, &bad, 0, 64, "facing");
    bad = result;
    bad.extremity_count = 2;
    bad.extremities[1][0] = NAN;
    expect_refusal(mesh, &bad, 1, 64, "extremity 2");
    bad.extremity_count = MF_AUTORIG_MAX_EXTREMITIES + 1;
    expect_refusal(mesh, &bad, 1, 64, "extremities");
    /* The smallest and largest sizes are taken. */
    mf_rig_preview preview = {.mesh = mesh, .result = &result};
    mf_image *image = NULL;
    assert_int_equal(mf_render_rig_preview(&preview, 64, &image, NULL), MF_OK);
    assert_int_equal(image->width, 128);
    mf_image_free(image);
    mf_mesh_free(mesh);
}

/* The file: 512-pixel views, a PNG, written atomically. */
static void test_rig_preview_file_is_a_png_of_512_pixel_views(void **state)
{
    (void)state;
    mf_autorig_result result;
    mf_mesh *mesh = preview_body(&result);
    const char *dir = mf_test_make_tmpdir("rig-preview");
    char path[1024];
    snprintf(path, sizeof path, "%s/rig.png", dir);
    mf_rig_preview preview = {.mesh = mesh, .result = &result};
    mf_error err;
    assert_int_equal(mf_render_write_rig_preview(path, &preview, &err), MF_OK);
    int w, h, channels;
    uint8_t *decoded = stbi_load(path, &w, &h, &channels, 3);
    assert_non_null(decoded);
    assert_int_equal(w, 1024);
    assert_true(h > 512);
    stbi_image_free(decoded);
    assert_int_equal((int)mf_test_count_entries(dir), 1);
    snprintf(path, sizeof path, "%s/missing/rig.png", dir);
    assert_int_equal(mf_render_write_rig_preview(path, &preview, &err), MF_ERROR_IO);
    assert_non_null(strstr(err.message, "missing/rig.png"));
    assert_int_equal((int)mf_test_count_entries(dir), 1);
    mf_mesh_free(mesh);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_unit_cube_front_covers_expected_rectangle),
        cmocka_unit_test(test_views_look_from_the_documented_sides),
        cmocka_unit_test(test_nearer_triangle_hides_farther),
        cmocka_unit_test(test_red_vertex_triangle_renders_red_and_colours_interpolate),
        cmocka_unit_test(test_segments_and_skeleton_colours),
        cmocka_unit_test(test_sheet_frames_share_one_scale),
        cmocka_unit_test(test_captions_appear_and_differ_by_kind),
        cmocka_unit_test(test_caption_draws_unprintable_characters_as_question_marks),
        cmocka_unit_test(test_png_written_is_decodable_and_sized),
        cmocka_unit_test(test_gif_has_frames_delays_and_loops),
        cmocka_unit_test(test_gif_compare_repeats_originals),
        cmocka_unit_test(test_output_is_deterministic),
        cmocka_unit_test(test_walking_figure_shows_every_segment),
        cmocka_unit_test(test_rig_preview_shows_left_on_the_right_of_the_front_view),
        cmocka_unit_test(test_rig_preview_is_drawn_in_the_rig_frame),
        cmocka_unit_test(test_rig_preview_rings_unsure_points),
        cmocka_unit_test(test_rig_preview_of_a_failure_draws_the_extremities),
        cmocka_unit_test(test_rig_preview_refuses_bad_results_and_sizes),
        cmocka_unit_test(test_rig_preview_file_is_a_png_of_512_pixel_views),
    };
    return MF_TEST_RUN(tests);
}
