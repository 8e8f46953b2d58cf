/* Shared between render.c (the rasterizer and sheets) and render_image.c
 * (images, captions, PNG and GIF encoding); not part of the public API. */
#ifndef MF_RENDER_INTERNAL_H
#define MF_RENDER_INTERNAL_H

#include "base/internal.h"
#include "midframe_tools.h"

/* Width in pixels of a caption drawn at the given scale (font pixels are
 * scale x scale image pixels). text: UTF-8; printable ASCII and U+00B7 are
 * drawn, other characters as '?'. */
int mf__text_width(const char *text, int scale);

/* Height in pixels of one caption line (capitals and descenders) at a scale. */
int mf__text_height(int scale);

/* Draws a caption with its top-left corner at (x, y), clipped to the image. */
void mf__image_draw_text(mf_image *image, int x, int y, int scale, const char *text, const uint8_t rgb[3]);

/* The supersampled picture of one cell being drawn (render.c): s x s
 * samples per output pixel, sample (i, j) centred at (i + 0.5, j + 0.5). */
typedef struct mf__raster {
    int width, height, samples;
    uint8_t *color; /* 3 bytes a sample */
    float *depth;   /* larger is nearer */
} mf__raster;

/* Draws over a cell after the mesh and the skeleton, before the samples are
 * averaged into pixels (so what it draws is anti-aliased like the rest). */
typedef void (*mf__render_overlay_fn)(mf__raster *raster, const mf_render_camera *camera, void *user);

/* mf_render_image, then overlay (may be NULL) on the same samples. */
mf_status mf__render_image_overlay(const mf_render_frame *frame, const mf_render_camera *camera,
                                   const mf_render_options *options, mf__render_overlay_fn overlay, void *user,
                                   mf_image **out_image, mf_error *err);

/* Projects a world point into sample coordinates (x, y) and depth (larger
 * is nearer): samples = 1 gives output pixels. */
void mf__render_project(const mf_render_camera *camera, int samples, const double p[3], double out[3]);

/* Sets every sample within radius (in samples) of the segment a-b, a and b
 * in sample coordinates (a disc when a == b); no depth test. */
void mf__raster_fill_capsule(mf__raster *raster, const double a[3], const double b[3], double radius,
                             const uint8_t rgb[3]);

/* A dot of radius output pixels at a point in sample coordinates, with a
 * dark outline one pixel wide. */
void mf__raster_draw_dot(mf__raster *raster, const double at[3], double radius, const uint8_t rgb[3]);

/* Copies src into dst with its top-left corner at (x, y); src must fit. */
void mf__image_blit(mf_image *dst, const mf_image *src, int x, int y);

/* Not in the public API: used only by the tests and benches (which link
 * the static library). Not stable. */

/* Name of a view ("front", "side", "back", "top", "three-quarter"). */
const char *mf_render_view_name(mf_render_view view);

/* Colour of a segment (0..9) in MF_RENDER_COLOR_SEGMENTS; grey for other values. */
void mf_render_segment_color(int segment, uint8_t out_rgb[3]);

/* The colours of the rig preview (render_rig.c). */
typedef enum mf__rig_ink {
    MF__RIG_INK_LEFT = 0, /* the subject's left: joints, bones, labels */
    MF__RIG_INK_RIGHT,
    MF__RIG_INK_CENTRE,   /* pelvis, neck, head */
    MF__RIG_INK_RING,     /* the ring around an unsure joint or end */
    MF__RIG_INK_EXTREMITY /* the failed preview's extremity dots */
} mf__rig_ink;

/* The colour of one kind of mark in the rig preview. */
void mf__rig_preview_get_color(mf__rig_ink ink, uint8_t out_rgb[3]);

#endif
