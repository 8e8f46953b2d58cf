/* Images for the renderer: RGB buffers, captions, PNG and animated GIF files.
 *
 * - PNG: stb_image_write (Sean Barrett, public domain) through a write
 *   callback into a temporary file that is renamed into place.
 * - Captions: stb_easy_font's segment font; it emits axis-aligned quads,
 *   which are filled here as rectangles of scale x scale pixels.
 * - GIF: giflib, GIF89a with the NETSCAPE2.0 looping extension. One palette
 *   for the whole animation by median cut (Heckbert, "Color Image
 *   Quantization for Frame Buffer Display", SIGGRAPH 1982) over a 5-bit per
 *   channel histogram of every frame; ties are broken by bin index, so the
 *   output depends on the pixels only.
 */
#include <assert.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include <gif_lib.h>

#include "tools/render_internal.h"

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wmissing-prototypes"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wmissing-braces"
#endif
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STB_IMAGE_WRITE_STATIC
#include <stb_image_write.h>
#include <stb_easy_font.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

enum {
    MAX_IMAGE_SIDE = 32768,
    MAX_IMAGE_PIXELS = 1 << 28,
};

mf_status mf_image_create(int32_t width, int32_t height, const uint8_t fill[3], mf_image **out_image,
                          mf_error *err)
{
    *out_image = NULL;
    if (width < 1 || height < 1)
        return mf__error_set(err, MF_ERROR_INVALID, "image size %dx%d: both sides must be at least 1",
                             (int)width, (int)height);
    if (width > MAX_IMAGE_SIDE || height > MAX_IMAGE_SIDE ||
        (int64_t)width * height > MAX_IMAGE_PIXELS)
        return mf__error_set(err, MF_ERROR_LIMIT, "image size %dx%d: larger than %d pixels a side or %d in all",
                             (int)width, (int)height, MAX_IMAGE_SIDE, MAX_IMAGE_PIXELS);
    size_t bytes = (size_t)width * (size_t)height * 3;
    mf_image *image = malloc(sizeof *image);
    uint8_t *pixels = malloc(bytes);
    if (!image || !pixels) {
        free(image);
        free(pixels);
        return mf__error_set(err, MF_ERROR_NOMEM, "cannot allocate a %dx%d image", (int)width, (int)height);
    }
    if (!fill || (fill[0] == fill[1] && fill[1] == fill[2])) {
        memset(pixels, fill ? fill[0] : 0, bytes);
    } else {
        for (size_t i = 0; i < bytes; i += 3)
            memcpy(pixels + i, fill, 3);
    }
    image->width = width;
    image->height = height;
    image->pixels = pixels;
    *out_image = image;
    return MF_OK;
}

void mf_image_free(mf_image *image)
{
    if (!image)
        return;
    free(image->pixels);
    free(image);
}

/* ---------------------------------------------------------------------
 * PNG
 * ------------------------------------------------------------------- */

static void png_write_callback(void *context, void *data, int size)
{
    FILE *file = context;
    if (size > 0)
        fwrite(data, 1, (size_t)size, file); /* a short write shows in ferror() at commit */
}

mf_status mf_image_write_png(const char *path, const mf_image *image, mf_error *err)
{
    mf__atomic_file af;
    mf_status status = mf__atomic_open(&af, path, err);
    if (status != MF_OK)
        return status;
    if (!stbi_write_png_to_func(png_write_callback, af.file, image->width, image->height, 3, image->pixels,
                                image->width * 3)) {
        mf__atomic_abort(&af);
        return mf__error_set(err, MF_ERROR_NOMEM, "%s: cannot encode the %dx%d PNG (out of memory)", path,
                             (int)image->width, (int)image->height);
    }
    return mf__atomic_commit(&af, err);
}

/* ---------------------------------------------------------------------
 * Captions
 * ------------------------------------------------------------------- */

/* The middle dot of "frame 12 · mid" is not in the ASCII font: drawn as a
 * small square, in font units. */
enum { DOT_ADVANCE = 4, DOT_X = 1, DOT_Y = 4, DOT_SIZE = 2 };

/* Font units from the top of a line to below the descenders. */
enum { FONT_LINE_HEIGHT = 10 };

static int utf8_middle_dot(const char *text)
{
    return (unsigned char)text[0] == 0xC2 && (unsigned char)text[1] == 0xB7;
}

/* Returns the next character to draw (printable ASCII, '?', or 0 for the
 * middle dot) and how many bytes it took. */
static char next_glyph(const char *text, int *out_bytes)
{
    unsigned char c = (unsigned char)text[0];
    if (utf8_middle_dot(text)) {
        *out_bytes = 2;
        return 0;
    }
    int bytes = 1;
    if (c >= 0x80) /* skip the continuation bytes of any other UTF-8 sequence */
        while ((((unsigned char)text[bytes]) & 0xC0) == 0x80)
            bytes++;
    *out_bytes = bytes;
    return c >= 32 && c < 127 ? (char)c : '?';
}

static int glyph_advance(char glyph)
{
    if (!glyph)
        return DOT_ADVANCE;
    return stb_easy_font_charinfo[glyph - 32].advance & 15;
}

int mf__text_width(const char *text, int scale)
{
    int width = 0;
    while (*text) {
        int bytes;
        width += glyph_advance(next_glyph(text, &bytes));
        text += bytes;
    }
    return width * scale;
}

int mf__text_height(int scale)
{
    return FONT_LINE_HEIGHT * scale;
}

static void fill_rect(mf_image *image, int x0, int y0, int x1, int y1, const uint8_t rgb[3])
{
    if (x0 < 0)
        x0 = 0;
    if (y0 < 0)
        y0 = 0;
    if (x1 > image->width)
        x1 = image->width;
    if (y1 > image->height)
        y1 = image->height;
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++)
            memcpy(image->pixels + 3 * ((size_t)y * (size_t)image->width + (size_t)x), rgb, 3);
}

static void draw_glyph(mf_image *image, int x, int y, int scale, char glyph, const uint8_t rgb[3])
{
    if (!glyph) {
        fill_rect(image, x + DOT_X * scale, y + DOT_Y * scale, x + (DOT_X + DOT_SIZE) * scale,
                  y + (DOT_Y + DOT_SIZE) * scale, rgb);
        return;
    }
    /* A vertex is 16 bytes (x, y, z floats and 4 colour bytes), four a quad;
     * the busiest glyph has fewer than 30 quads. */
    char vertices[64 * 64];
    char text[2] = {glyph, '\0'};
    int quads = stb_easy_font_print(0.0f, 0.0f, text, NULL, vertices, (int)sizeof vertices);
    for (int q = 0; q < quads; q++) {
        float corner0[2], corner2[2];
        memcpy(corner0, vertices + 64 * q, sizeof corner0);
        memcpy(corner2, vertices + 64 * q + 32, sizeof corner2);
        fill_rect(image, x + (int)corner0[0] * scale, y + (int)corner0[1] * scale, x + (int)corner2[0] * scale,
                  y + (int)corner2[1] * scale, rgb);
    }
}

void mf__image_draw_text(mf_image *image, int x, int y, int scale, const char *text, const uint8_t rgb[3])
{
    while (*text) {
        int bytes;
        char glyph = next_glyph(text, &bytes);
        draw_glyph(image, x, y, scale, glyph, rgb);
        x += glyph_advance(glyph) * scale;
        text += bytes;
    }
}

/* ---------------------------------------------------------------------
 * GIF palette: median cut over a 5-bit histogram
 * ------------------------------------------------------------------- */

enum { BIN_BITS = 5, BIN_COUNT = 1 << (3 * BIN_BITS), PALETTE_SIZE = 256 };

typedef struct color_bin {
    uint64_t count;
    uint64_t sum[3];
} color_bin;

/* A box of the median cut: the bins order[start, end) of the sorted list. */
typedef struct color_box {
    uint32_t start, end;
    uint64_t count;
    int longest_axis;
    int longest_range;
} color_box;

static uint32_t bin_of(const uint8_t rgb[3])
{
    return ((uint32_t)(rgb[0] >> (8 - BIN_BITS)) << (2 * BIN_BITS)) |
           ((uint32_t)(rgb[1] >> (8 - BIN_BITS)) << BIN_BITS) | (uint32_t)(rgb[2] >> (8 - BIN_BITS));
}

static int bin_coordinate(uint32_t bin, int axis)
{
    return (int)((bin >> ((2 - axis) * BIN_BITS)) & ((1u << BIN_BITS) - 1));
}

static void measure_box(color_box *box, const uint32_t *order, const color_bin *bins)
{
    int low[3] = {INT_MAX, INT_MAX, INT_MAX}, high[3] = {-1, -1, -1};
    box->count = 0;
    for (uint32_t i = box->start; i < box->end; i++) {
        box->count += bins[order[i]].count;
        for (int a = 0; a < 3; a++) {
            int c = bin_coordinate(order[i], a);
            if (c < low[a])
                low[a] = c;
            if (c > high[a])
                high[a] = c;
        }
    }
    box->longest_axis = 0;
    box->longest_range = high[0] - low[0];
    for (int a = 1; a < 3; a++) {
        if (high[a] - low[a] > box->longest_range) {
            box->longest_axis = a;
            box->longest_range = high[a] - low[a];
        }
    }
}

static int compare_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : x > y;
}

/* Sorts a box's bins along an axis: the key puts the axis coordinate above
 * the bin index, which makes the order total. */
static void sort_box(uint32_t *order, const color_box *box, int axis)
{
    for (uint32_t i = box->start; i < box->end; i++)
        order[i] |= (uint32_t)bin_coordinate(order[i], axis) << (3 * BIN_BITS);
    qsort(order + box->start, box->end - box->start, sizeof *order, compare_u32);
    for (uint32_t i = box->start; i < box->end; i++)
        order[i] &= BIN_COUNT - 1;
}

/* Splits boxes until there are PALETTE_SIZE or none can be split; returns the box count. */
static int median_cut(uint32_t *order, uint32_t used_bins, const color_bin *bins, color_box *boxes)
{
    int box_count = 1;
    boxes[0].start = 0;
    boxes[0].end = used_bins;
    measure_box(&boxes[0], order, bins);
    while (box_count < PALETTE_SIZE) {
        /* The box with the most pixels times its longest side: big, varied regions first. */
        int best = -1;
        double best_priority = 0.0;
        for (int b = 0; b < box_count; b++) {
            double priority = (double)boxes[b].count * (double)boxes[b].longest_range;
            if (boxes[b].longest_range > 0 && priority > best_priority) {
                best = b;
                best_priority = priority;
            }
        }
        if (best < 0)
            break;
        color_box *box = &boxes[best];
        sort_box(order, box, box->longest_axis);
        uint64_t half = box->count / 2, running = 0;
        uint32_t split = box->start + 1;
        for (uint32_t i = box->start; i + 1 < box->end; i++) {
            running += bins[order[i]].count;
            split = i + 1;
            if (running >= half)
                break;
        }
        color_box *upper = &boxes[box_count++];
        upper->start = split;
        upper->end = box->end;
        box->end = split;
        measure_box(box, order, bins);
        measure_box(upper, order, bins);
    }
    return box_count;
}

/* Builds the palette of a set of images and each histogram bin's index in it. */
static mf_status build_palette(const mf_image *const *images, size_t count, GifColorType palette[PALETTE_SIZE],
                               uint8_t *bin_index, mf_error *err)
{
    color_bin *bins = calloc(BIN_COUNT, sizeof *bins);
    uint32_t *order = malloc(BIN_COUNT * sizeof *order);
    color_box *boxes = malloc(PALETTE_SIZE * sizeof *boxes);
    if (!bins || !order || !boxes) {
        free(bins);
        free(order);
        free(boxes);
        return mf__error_set(err, MF_ERROR_NOMEM, "cannot allocate the GIF palette tables");
    }
    for (size_t i = 0; i < count; i++) {
        size_t pixels = (size_t)images[i]->width * (size_t)images[i]->height;
        for (size_t p = 0; p < pixels; p++) {
            const uint8_t *rgb = images[i]->pixels + 3 * p;
            color_bin *bin = &bins[bin_of(rgb)];
            bin->count++;
            for (int c = 0; c < 3; c++)
                bin->sum[c] += rgb[c];
        }
    }
    uint32_t used = 0;
    for (uint32_t b = 0; b < BIN_COUNT; b++)
        if (bins[b].count)
            order[used++] = b;
    memset(palette, 0, PALETTE_SIZE * sizeof *palette);
    int box_count = median_cut(order, used, bins, boxes);
    for (int b = 0; b < box_count; b++) {
        uint64_t sum[3] = {0, 0, 0};
        for (uint32_t i = boxes[b].start; i < boxes[b].end; i++) {
            bin_index[order[i]] = (uint8_t)b;
            for (int c = 0; c < 3; c++)
                sum[c] += bins[order[i]].sum[c];
        }
        uint64_t n = boxes[b].count;
        palette[b].Red = (GifByteType)((sum[0] + n / 2) / n);
        palette[b].Green = (GifByteType)((sum[1] + n / 2) / n);
        palette[b].Blue = (GifByteType)((sum[2] + n / 2) / n);
    }
    free(bins);
    free(order);
    free(boxes);
    return MF_OK;
}

/* ---------------------------------------------------------------------
 * GIF file
 * ------------------------------------------------------------------- */

static int gif_write_callback(GifFileType *gif, const GifByteType *data, int size)
{
    FILE *file = gif->UserData;
    return (int)fwrite(data, 1, (size_t)size, file);
}

/* Centiseconds frame k stays: differences of the rounded frame start times,
 * so rounding errors do not add up (24 fps gives 4, 4, 4, 5, ...). */
static int frame_delay(size_t k, double fps)
{
    double start = floor(100.0 * (double)k / fps + 0.5);
    double end = floor(100.0 * (double)(k + 1) / fps + 0.5);
    int delay = (int)(end - start);
    return delay < 1 ? 1 : delay > 65535 ? 65535 : delay;
}

static mf_status gif_failure(mf_error *err, const char *path, const char *what, int code)
{
    const char *reason = GifErrorString(code);
    return mf__error_set(err, MF_ERROR_IO, "%s: %s: %s", path, what, reason ? reason : "giflib error");
}

static mf_status write_gif_stream(GifFileType *gif, const char *path, const mf_image *const *images,
                                  size_t count, double fps, const GifColorType *palette,
                                  const uint8_t *bin_index, mf_error *err)
{
    int width = images[0]->width, height = images[0]->height;
    ColorMapObject *map = GifMakeMapObject(PALETTE_SIZE, palette);
    GifByteType *line = malloc((size_t)width);
    mf_status status = MF_OK;
    if (!map || !line) {
        status = mf__error_set(err, MF_ERROR_NOMEM, "%s: out of memory", path);
        goto cleanup;
    }
    EGifSetGifVersion(gif, true);
    if (EGifPutScreenDesc(gif, width, height, 8, 0, map) == GIF_ERROR) {
        status = gif_failure(err, path, "cannot write the screen descriptor", gif->Error);
        goto cleanup;
    }
    /* NETSCAPE2.0: sub-block 1, loop count 0 = forever. */
    static const GifByteType loop_forever[3] = {1, 0, 0};
    if (EGifPutExtensionLeader(gif, APPLICATION_EXT_FUNC_CODE) == GIF_ERROR ||
        EGifPutExtensionBlock(gif, 11, "NETSCAPE2.0") == GIF_ERROR ||
        EGifPutExtensionBlock(gif, 3, loop_forever) == GIF_ERROR || EGifPutExtensionTrailer(gif) == GIF_ERROR) {
        status = gif_failure(err, path, "cannot write the loop extension", gif->Error);
        goto cleanup;
    }
    for (size_t k = 0; k < count; k++) {
        GraphicsControlBlock control = {
            .DisposalMode = DISPOSE_DO_NOT,
            .UserInputFlag = false,
            .DelayTime = frame_delay(k, fps),
            .TransparentColor = NO_TRANSPARENT_COLOR,
        };
        GifByteType extension[4];
        size_t extension_size = EGifGCBToExtension(&control, extension);
        if (EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, (int)extension_size, extension) == GIF_ERROR ||
            EGifPutImageDesc(gif, 0, 0, width, height, false, NULL) == GIF_ERROR) {
            status = gif_failure(err, path, "cannot write a frame header", gif->Error);
            goto cleanup;
        }
        for (int y = 0; y < height; y++) {
            const uint8_t *row = images[k]->pixels + 3 * (size_t)y * (size_t)width;
            for (int x = 0; x < width; x++)
                line[x] = bin_index[bin_of(row + 3 * x)];
            if (EGifPutLine(gif, line, width) == GIF_ERROR) {
                status = gif_failure(err, path, "cannot write a frame", gif->Error);
                goto cleanup;
            }
        }
    }
cleanup:
    GifFreeMapObject(map);
    free(line);
    return status;
}

mf_status mf_image_write_gif(const char *path, const mf_image *const *images, size_t count, double fps,
                             mf_error *err)
{
    assert(images && count >= 1 && fps > 0);
    for (size_t k = 1; k < count; k++)
        if (images[k]->width != images[0]->width || images[k]->height != images[0]->height)
            return mf__error_set(err, MF_ERROR_INVALID, "%s: GIF frame %zu is %dx%d, frame 0 is %dx%d", path, k,
                                 (int)images[k]->width, (int)images[k]->height, (int)images[0]->width,
                                 (int)images[0]->height);
    if (images[0]->width > 65535 || images[0]->height > 65535)
        return mf__error_set(err, MF_ERROR_LIMIT, "%s: GIF frames are at most 65535 pixels a side", path);
    GifColorType palette[PALETTE_SIZE];
    uint8_t *bin_index = calloc(BIN_COUNT, 1);
    if (!bin_index)
        return mf__error_set(err, MF_ERROR_NOMEM, "%s: out of memory", path);
    mf_status status = build_palette(images, count, palette, bin_index, err);
    if (status != MF_OK) {
        free(bin_index);
        return status;
    }
    mf__atomic_file af;
    status = mf__atomic_open(&af, path, err);
    if (status != MF_OK) {
        free(bin_index);
        return status;
    }
    int code = 0;
    GifFileType *gif = EGifOpen(af.file, gif_write_callback, &code);
    if (!gif) {
        status = gif_failure(err, path, "cannot start the GIF", code);
    } else {
        status = write_gif_stream(gif, path, images, count, fps, palette, bin_index, err);
        /* Closing writes the trailer; it frees gif even when it fails. */
        if (EGifCloseFile(gif, &code) == GIF_ERROR && status == MF_OK)
            status = gif_failure(err, path, "cannot finish the GIF", code);
    }
    free(bin_index);
    if (status != MF_OK) {
        mf__atomic_abort(&af);
        return status;
    }
    return mf__atomic_commit(&af, err);
}
