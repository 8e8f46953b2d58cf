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

/* Not in the public API: used only by the tests and benches (which link
 * the static library). Not stable. */

/* Name of a view ("front", "side", "back", "top", "three-quarter"). */
const char *mf_render_view_name(mf_render_view view);

/* Colour of a segment (0..9) in MF_RENDER_COLOR_SEGMENTS; grey for other values. */
void mf_render_segment_color(int segment, uint8_t out_rgb[3]);

#endif
