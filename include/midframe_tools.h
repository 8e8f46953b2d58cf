/*
 * midframe tools: the parts of midframe that are not the up-conversion
 * pipeline itself -- synthetic sequences with exact ground truth, and
 * rendering of frames to images, contact sheets and animated GIFs.
 *
 * Link with the midframe_tools library (pkg-config midframe-tools), which
 * brings the core midframe library along; it alone depends on giflib and
 * stb. Conventions as in midframe.h.
 */
#ifndef MIDFRAME_TOOLS_H
#define MIDFRAME_TOOLS_H

#include "midframe.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ======================================================================
 * Synthetic sequences (synth.c)
 * ==================================================================== */

/* A synthetic time-varying mesh with exact ground truth: an implicit
 * 10-segment body (capsules, tapered capsules and ellipsoids joined by a
 * smooth union), posed by the model's own forward kinematics and extracted
 * frame by frame on its own randomly shifted grid, so frames share no
 * vertices. Coordinates: metres, y up, the subject faces +z, its left is +x;
 * standing straight, the feet would rest on y = 0. */

typedef enum mf_synth_motion {
    MF_SYNTH_MOTION_ARMS = 0, /* both arms from the sides up by 120 deg and back (default) */
    MF_SYNTH_MOTION_WALK,     /* one gait cycle: legs +-30 deg, knees, counter arm swing, forward travel */
    MF_SYNTH_MOTION_TURN,     /* torso yaw of 90 deg with a forward bend and a step */
    MF_SYNTH_MOTION_DANCE,    /* every segment at once; elbows and knees cross in front of the body */
    MF_SYNTH_MOTION_COUNT
} mf_synth_motion;

/* The first frame's pose; the motion plays relative to it. */
typedef enum mf_synth_start_pose {
    MF_SYNTH_START_STAND = 0,    /* the construction pose: arms 20 deg out, legs slightly apart (default) */
    MF_SYNTH_START_A,            /* arms 45 deg out */
    MF_SYNTH_START_T,            /* arms level with the shoulders */
    MF_SYNTH_START_THIGHS,       /* arms straight down, hands touching the thighs */
    MF_SYNTH_START_HIPS,         /* hands on the hips, elbows out (arm and torso form a loop) */
    MF_SYNTH_START_CROSSED,      /* forearms crossed in front of the chest */
    MF_SYNTH_START_TOGETHER,     /* legs together, touching from half way down the thighs to the ankles */
    MF_SYNTH_START_STEP,         /* one leg forward, one back, as in a stride */
    MF_SYNTH_START_CROUCH,       /* knees and hips bent, torso leaning forward */
    MF_SYNTH_START_COUNT
} mf_synth_start_pose;

/* Clothing over the body: part of the surface, it moves with the body. */
typedef enum mf_synth_outfit {
    MF_SYNTH_OUTFIT_NONE = 0,   /* default */
    MF_SYNTH_OUTFIT_DRESS,      /* a skirt from the hips to below the knees, swinging with a lag */
    MF_SYNTH_OUTFIT_COAT,       /* a loose jacket over the torso and the arms */
    MF_SYNTH_OUTFIT_COUNT
} mf_synth_outfit;

typedef enum mf_synth_build {
    MF_SYNTH_BUILD_AVERAGE = 0,
    MF_SYNTH_BUILD_SLIM,
    MF_SYNTH_BUILD_BROAD,
    MF_SYNTH_BUILD_COUNT
} mf_synth_build;

/* Options of a synthetic sequence. Start from mf_synth_options_default and
 * change what you need: every field is read as given (0 means 0), so a
 * zero-initialised struct is not the defaults -- it has 0 frames and is
 * rejected with MF_ERROR_INVALID. A NULL options pointer means the defaults. */
typedef struct mf_synth_options {
    mf_synth_motion motion; /* default arms */
    int frames;             /* frames in the clip, >= 1; default 60. The motion plays once over the clip */
    double fps;             /* > 0; default 30 */
    double height;          /* body height in metres, > 0; default 1.7 */
    mf_synth_build build;   /* limb and trunk thickness; default average */
    double amplitude;       /* scales every angle and the travel, -2..2 (0: a still body); default 1 */
    int resolution;         /* grid cells along the height, 8..2048; default 160 */
    uint64_t seed;          /* seeds the per-frame sub-cell grid offsets (0 is a seed like any other);
                             * default 0 */
    mf_synth_start_pose start_pose; /* frame 0's pose (--pose); default stand */
    mf_synth_outfit outfit; /* default none */
} mf_synth_options;

/* Fills options with the defaults (the values above). options: not NULL. */
MF_API
void mf_synth_options_default(mf_synth_options *options);

/* A body and a motion, ready to produce frames. Immutable once created, so
 * frames may be made from several threads at once. */
typedef struct mf_synth mf_synth;

/* Names as on the command line ("arms", "walk", "turn", "dance"; "slim",
 * "average", "broad"); from_name returns -1 for an unknown name. */
MF_API
const char *mf_synth_motion_name(mf_synth_motion motion);
MF_API
int mf_synth_motion_from_name(const char *name);
MF_API
const char *mf_synth_start_pose_name(mf_synth_start_pose pose);   /* "stand", "a-pose", "t-pose", "thighs", "hips",
                                                        * "crossed", "together", "step", "crouch" */
MF_API
int mf_synth_start_pose_from_name(const char *name);
MF_API
const char *mf_synth_outfit_name(mf_synth_outfit outfit); /* "none", "dress", "coat" */
MF_API
int mf_synth_outfit_from_name(const char *name);
MF_API
const char *mf_synth_build_name(mf_synth_build build);
MF_API
int mf_synth_build_from_name(const char *name);

/* Builds the body and the motion. options: may be NULL (defaults); values
 * out of the ranges above (frames < 1, fps or height <= 0, resolution < 8
 * or > 2048, ...) are MF_ERROR_INVALID. out_synth: owned by the caller
 * (mf_synth_free). */
MF_API
mf_status mf_synth_create(const mf_synth_options *options, mf_synth **out_synth, mf_error *err);

/* Frees a generator. synth: may be NULL. */
MF_API
void mf_synth_free(mf_synth *synth);

/* The options in effect (the defaults where mf_synth_create had NULL). */
MF_API
void mf_synth_get_options(const mf_synth *synth, mf_synth_options *out_options);

/* Called after each frame written; returning non-zero stops with MF_ERROR_INTERRUPTED. */
typedef int (*mf_synth_progress_fn)(void *user, size_t done, size_t total);

/* Writes the whole sequence into dir (created when missing): frame_0000.ply ...
 * (binary little-endian PLY), rig.json, labels.txt (frame 0) and joints.json.
 * Frames are made in parallel (OpenMP) and written in order; the files do not
 * depend on the thread count. progress: may be NULL. */
MF_API
mf_status mf_synth_write(const mf_synth *synth, const char *dir, mf_synth_progress_fn progress, void *user,
                         mf_error *err);

/* ======================================================================
 * Rendering (render.c, render_image.c)
 * ==================================================================== */

/* An RGB image, 8 bits a channel, rows top to bottom. Owns its pixels. */
typedef struct mf_image {
    int32_t width;
    int32_t height;
    uint8_t *pixels; /* 3 * width * height bytes: r g b */
} mf_image;

/* Allocates an image filled with one colour.
 * width, height: >= 1 (MF_ERROR_LIMIT above 32768 or 2^28 pixels).
 * fill: r g b, or NULL for black. out_image: owned by the caller (mf_image_free). */
MF_API
mf_status mf_image_create(int32_t width, int32_t height, const uint8_t fill[3], mf_image **out_image,
                          mf_error *err);

/* Frees an image. image: may be NULL. */
MF_API
void mf_image_free(mf_image *image);

/* Writes an image as PNG (stb_image_write) to a temporary file beside path
 * and renames it into place. image: not NULL. */
MF_API
mf_status mf_image_write_png(const char *path, const mf_image *image, mf_error *err);

/* Writes an animated, endlessly looping GIF (NETSCAPE2.0) of equally sized
 * images, with one deterministic median-cut palette for all frames, atomically.
 * images: count >= 1 pointers, all of the same size.
 * fps: > 0; the delays (centiseconds) add up to the exact frame times. */
MF_API
mf_status mf_image_write_gif(const char *path, const mf_image *const *images, size_t count, double fps,
                             mf_error *err);

typedef enum mf_render_view {
    MF_RENDER_VIEW_FRONT = 0,     /* camera on +Z looking along -Z, Y up (the subject's front) */
    MF_RENDER_VIEW_SIDE,          /* camera on +X (the subject's left), Y up */
    MF_RENDER_VIEW_BACK,          /* camera on -Z, Y up */
    MF_RENDER_VIEW_TOP,           /* camera on +Y looking down, +Z (the front) at the bottom */
    MF_RENDER_VIEW_THREE_QUARTER  /* front-left: 45 degrees towards +X, 20 degrees above */
} mf_render_view;

/* View for a name, or -1 when the name is unknown. name: not NULL. */
MF_API
int mf_render_view_from_name(const char *name);

typedef enum mf_render_color {
    MF_RENDER_COLOR_MESH = 0,  /* the mesh's vertex colours; flat grey without them */
    MF_RENDER_COLOR_SEGMENTS   /* one hue per segment label (mf_render_frame.labels) */
} mf_render_color;

/* Whether a frame is one of the inputs or a synthesised mid-frame: decides
 * the caption's wording and colour. */
typedef enum mf_frame_kind {
    MF_FRAME_KIND_NONE = 0, /* caption "frame 12" */
    MF_FRAME_KIND_INPUT,    /* caption "frame 12 · input", blue */
    MF_FRAME_KIND_MID       /* caption "frame 13 · mid", orange */
} mf_frame_kind;

/* One frame to draw. Nothing is owned. */
typedef struct mf_render_frame {
    const mf_mesh *mesh;     /* not NULL; triangles with an index out of range are skipped */
    const uint8_t *labels;   /* MF_RENDER_COLOR_SEGMENTS: mesh->vertex_count segment indices
                                (values over 9 draw grey); otherwise ignored, may be NULL */
    const mf_rig *skeleton;  /* NULL, or the posed joints and ends drawn over the mesh */
    int32_t number;          /* frame number shown in the caption */
    mf_frame_kind kind;
    const char *caption;     /* NULL: "frame N", "frame N · input" or "frame N · mid" */
} mf_render_frame;

/* Chosen from the rest: margin 6 % of the cell's smaller side, columns
 * min(frame count, 8). */
#define MF_RENDER_AUTO (-1)

/* Options of the renderer. Start from mf_render_options_default and change
 * what you need: every field is read as given (0 means 0: a margin of 0 is
 * no margin), so a zero-initialised struct is not the defaults -- its cells
 * of 0 x 0 pixels are rejected with MF_ERROR_INVALID. A NULL options pointer
 * means the defaults. */
typedef struct mf_render_options {
    mf_render_view view;     /* default front */
    mf_render_color color;   /* default the mesh's colours */
    int32_t width, height;   /* one cell (one frame) in pixels, 1..8192; default 256 x 256 */
    int32_t margin;          /* free pixels around the framed box, >= 0, or MF_RENDER_AUTO (default) */
    int32_t columns;         /* contact sheet columns, >= 1, or MF_RENDER_AUTO (default) */
    int32_t supersample;     /* anti-aliasing samples per pixel side, 1..4; default 2 */
    int no_captions;         /* non-zero: no caption strip under the cells of sheets and GIFs; default 0 */
    uint8_t background[3];   /* r g b; default white */
    double fps;              /* GIF frame rate, > 0; default 24 */
} mf_render_options;

/* Fills options with the defaults (the values above). options: not NULL. */
MF_API
void mf_render_options_default(mf_render_options *options);

/* An orthographic camera for one cell: pixel (x, y) of a width x height
 * cell shows world points p with
 *   x + 0.5 = width / 2 + pixels_per_unit * dot(p - center, right),
 *   y + 0.5 = height / 2 - pixels_per_unit * dot(p - center, up);
 * larger dot(p - center, toward) is nearer. */
typedef struct mf_render_camera {
    double right[3], up[3], toward[3];
    double center[3];
    double pixels_per_unit;
    int32_t width, height;
} mf_render_camera;

/* Grows a bounding box to hold a frame's finite vertices and its skeleton.
 * Start from min = +HUGE_VAL, max = -HUGE_VAL. frame: not NULL. */
MF_API
void mf_render_extend_bounds(const mf_render_frame *frame, double bounds_min[3], double bounds_max[3]);

/* Fits the camera of options->view so the box, seen from that view, fills
 * the cell less the margin, centred. An empty box (min > max) frames the unit
 * cube. options: may be NULL. */
MF_API
mf_status mf_render_fit_camera(const double bounds_min[3], const double bounds_max[3],
                               const mf_render_options *options, mf_render_camera *out_camera,
                               mf_error *err);

/* Renders one frame into a camera->width x camera->height image, no caption:
 * z-buffer, colours interpolated across triangles, Lambert shading
 * (|n.l|, so either orientation is lit) from a light near the camera plus
 * ambient, supersampled; skeleton bones and joints on top.
 * out_image: owned by the caller. */
MF_API
mf_status mf_render_image(const mf_render_frame *frame, const mf_render_camera *camera,
                          const mf_render_options *options, mf_image **out_image, mf_error *err);

/* Renders a contact sheet: frames left to right in rows of options->columns
 * cells, all with one camera fitted to the union of their bounds (so they line
 * up and share one scale), each with a caption strip below unless
 * options->no_captions. Frames are rendered in parallel (OpenMP).
 * frames: count >= 1. out_sheet: owned by the caller. */
MF_API
mf_status mf_render_sheet(const mf_render_frame *frames, size_t count, const mf_render_options *options,
                          mf_image **out_sheet, mf_error *err);

/* mf_render_sheet, then mf_image_write_png to path. This is the call for
 * `midframe run --preview`: pass the first input pairs and their mid-frames
 * in time order, kind = MF_FRAME_KIND_INPUT or MF_FRAME_KIND_MID and number =
 * the frame number in the output sequence; set columns to a pair's length
 * (e.g. 4 for input, mid, mid, input at 3x) so each row shows one pair. */
MF_API
mf_status mf_render_write_sheet(const char *path, const mf_render_frame *frames, size_t count,
                                const mf_render_options *options, mf_error *err);

/* Writes an animated GIF of frames at options->fps (mf_image_write_gif),
 * one cell per frame plus its caption strip. With originals (original_count
 * >= 1, e.g. the input sequence), each GIF frame k shows frames[k] on the left
 * and originals[floor(k * original_count / count)] on the right, with one
 * camera for both; originals may be NULL when original_count is 0. */
MF_API
mf_status mf_render_write_gif(const char *path, const mf_render_frame *frames, size_t count,
                              const mf_render_frame *originals, size_t original_count,
                              const mf_render_options *options, mf_error *err);

/* The preview of an automatic rig (render_rig.c), for a person to check it
 * at a glance. Nothing is owned. */
typedef struct mf_rig_preview {
    const mf_mesh *mesh;              /* the rigged mesh; not NULL */
    const mf_autorig_result *result;  /* what mf_autorig found; not NULL */
    int failed;                       /* non-zero: no person was found: draw result->extremities, no bones */
    const char *caption;              /* NULL, or a line drawn under the views (e.g. the file's name) */
} mf_rig_preview;

/* Draws front and side views of the mesh in the rig's own frame (seen
 * from result->facing and from the subject's left, result->up at the top;
 * the left is up x facing), both at one scale, with the bones, the joints
 * labelled (the subject's left and right in two colours), the up and facing
 * arrows, and every unsure joint or end ringed; below them a caption (the
 * legend, preview->caption, the height, axes and facing cue, the unsure
 * points). When failed: the mesh and result->extremities numbered, no bones,
 * "no person found" in the caption; the frame is result->up and facing
 * where they are set, else the mesh's own axes.
 * Image: 2 * size wide, size plus the caption high.
 * size: pixels of one view's side, 64..4096, else MF_ERROR_INVALID; also
 * MF_ERROR_INVALID for a non-finite joint, end (with has_end) or extremity,
 * an extremity_count outside 0..MF_AUTORIG_MAX_EXTREMITIES when failed, or
 * up and facing that are zero or nearly parallel when not failed.
 * out_image: owned by the caller; NULL on failure. */
MF_API
mf_status mf_render_rig_preview(const mf_rig_preview *preview, int32_t size, mf_image **out_image,
                                mf_error *err);

/* mf_render_rig_preview at 512 pixels a view, written as a PNG to path (atomically). */
MF_API
mf_status mf_render_write_rig_preview(const char *path, const mf_rig_preview *preview, mf_error *err);

#ifdef __cplusplus
}
#endif

#endif /* MIDFRAME_TOOLS_H */
