/*
 * midframe: frame rate up-conversion of time-varying meshes (TVM) by tracking
 * an articulated 10-segment human model through the sequence.
 *
 * Method: Xu, Yamasaki and Aizawa, "Frame Rate Up-conversion in Time-Varying
 * Mesh by Motion Information" (University of Tokyo), with the extensions
 * described in README.md.
 *
 * This is the header of the up-conversion pipeline (library midframe); the
 * tools -- synthetic sequences and rendering -- are in midframe_tools.h
 * (library midframe_tools). It is ordered like the data flow:
 *   errors -> meshes and their files -> grid -> voxelization -> distance field
 *   -> human model, rig and motion files -> tracking -> interpolation and
 *   refinement -> the surface index and surface comparison -> the streaming
 *   driver.
 *
 * Conventions
 * - Every function that can fail returns mf_status (MF_OK = 0) and, when the
 *   caller passes a non-NULL mf_error, a message naming the file and the
 *   place (line or byte offset). Programmer errors are assert()s.
 * - A function that creates an object returns it through out_* and the
 *   caller owns it and frees it with the matching mf_*_free (NULL is fine).
 * - Options of the pipeline (mesh writing, grid, voxelization, tracking,
 *   binding, interpolation, refinement, the run): a NULL options pointer
 *   means the defaults. To change a field, fill the struct with its
 *   mf_*_options_default() and set the field: every value, 0 included, then
 *   means what it says (a margin of 0 is no margin). The defaults are written
 *   once, in those functions. A zero-initialised struct is taken literally
 *   too: it never crashes, and where a zero is out of range (a resolution or
 *   an angle step of 0) the call that receives it fails with
 *   MF_ERROR_INVALID. The tools' options (midframe_tools.h) follow the
 *   same rule.
 * - Meshes are in their own units; volumes in voxel units, where voxel
 *   (i, j, k) has its centre at the integer coordinates (i, j, k). Only
 *   mf_grid converts between the two.
 * - Segment order everywhere: 0 torso, 1 head, 2 left_upper_arm,
 *   3 left_forearm, 4 right_upper_arm, 5 right_forearm, 6 left_thigh,
 *   7 left_shin, 8 right_thigh, 9 right_shin ("left" = the subject's left).
 * - Results never depend on the number of OpenMP threads.
 *
 * Stability: the functions declared here and in midframe_tools.h, each
 * marked MF_API, are the API, and the only symbols the shared libraries
 * export; the soname (libmidframe.so.0.1 before 1.0: MAJOR.MINOR) changes
 * with any incompatible change. Everything under src/ (the mf__ helpers and
 * the src/<layer>/ internal headers) is internal. See docs/api.md.
 */
#ifndef MIDFRAME_H
#define MIDFRAME_H

#include <stddef.h>
#include <stdint.h>

#include "midframe_export.h"
#include "midframe_version.h" /* MF_VERSION_MAJOR/MINOR/PATCH/STRING, generated */

#ifdef __cplusplus
extern "C" {
#endif

/* ======================================================================
 * Errors (error.c)
 * ==================================================================== */

typedef enum mf_status {
    MF_OK = 0,
    MF_ERROR_IO,          /* a file cannot be opened, read, written or renamed */
    MF_ERROR_PARSE,       /* malformed input file */
    MF_ERROR_NOMEM,       /* out of memory */
    MF_ERROR_INVALID,     /* well-formed but unusable input or option */
    MF_ERROR_LIMIT,       /* would exceed a size or memory limit */
    MF_ERROR_INTERRUPTED, /* stopped by the caller (progress callback) */
    MF_ERROR_INTERNAL     /* a bug: should never happen */
} mf_status;

#define MF_ERROR_MESSAGE_SIZE 512

/* Where a failing call explains itself. */
typedef struct mf_error {
    mf_status status;
    char message[MF_ERROR_MESSAGE_SIZE]; /* "file: line 14: what went wrong" */
} mf_error;

/* Returns a short constant name for a status ("ok", "parse error", ...). */
MF_API
const char *mf_status_string(mf_status status);

/* Returns the library version, e.g. "0.1.0". */
MF_API
const char *mf_version_string(void);

/* ======================================================================
 * Meshes (mesh.c)
 * ==================================================================== */

/* A triangle mesh. All arrays are owned by the mesh. */
typedef struct mf_mesh {
    uint32_t vertex_count;
    uint32_t triangle_count;
    float *positions;    /* 3 * vertex_count floats, x y z */
    uint8_t *colors;     /* 3 * vertex_count bytes, r g b; NULL when the mesh has none */
    uint32_t *triangles; /* 3 * triangle_count vertex indices, counter-clockwise seen from outside */
} mf_mesh;

/* Allocates a mesh with uninitialised arrays of the given sizes.
 * with_colors: non-zero to allocate the colour array.
 * out_mesh: receives the mesh, owned by the caller (mf_mesh_free). */
MF_API
mf_status mf_mesh_create(uint32_t vertex_count, uint32_t triangle_count, int with_colors,
                         mf_mesh **out_mesh, mf_error *err);

/* Frees a mesh and its arrays. mesh: may be NULL. */
MF_API
void mf_mesh_free(mf_mesh *mesh);

/* Computes the axis-aligned bounding box of the vertices.
 * mesh: not NULL; with no vertices, min = +inf and max = -inf. */
MF_API
void mf_mesh_compute_bounds(const mf_mesh *mesh, float out_min[3], float out_max[3]);

/* Edge and topology figures of a mesh, as `midframe info` prints them. */
typedef struct mf_mesh_stats {
    uint64_t edge_count;              /* distinct undirected edges */
    uint64_t boundary_edge_count;     /* edges used by one triangle */
    uint64_t nonmanifold_edge_count;  /* edges used by three or more triangles */
    uint64_t misoriented_edge_count;  /* two-triangle edges traversed the same way by both */
    uint64_t degenerate_triangle_count; /* triangles with a repeated vertex index */
    uint32_t component_count;         /* connected components over shared vertices */
    int is_closed;                    /* no boundary and no non-manifold edges */
} mf_mesh_stats;

/* Computes edge statistics by sorting the edges. Degenerate triangles are
 * counted but left out of the edge figures; components count only vertices
 * used by a triangle; a mesh without triangles is not closed.
 * mesh: not NULL; an index out of range gives MF_ERROR_INVALID. */
MF_API
mf_status mf_mesh_compute_stats(const mf_mesh *mesh, mf_mesh_stats *out_stats, mf_error *err);

/* ======================================================================
 * Mesh files (ply.c, obj.c, off.c, mesh_io.c)
 * ==================================================================== */

typedef enum mf_mesh_format {
    MF_MESH_FORMAT_AUTO = 0,     /* reading: from the extension, checked by content; writing: from the extension */
    MF_MESH_FORMAT_PLY,          /* binary little-endian PLY (the default for .ply) */
    MF_MESH_FORMAT_PLY_ASCII,
    MF_MESH_FORMAT_PLY_BIG_ENDIAN,
    MF_MESH_FORMAT_OBJ,
    MF_MESH_FORMAT_OFF
} mf_mesh_format;

/* Returns the format named by a path's extension (.ply .obj .off, any case),
 * or MF_MESH_FORMAT_AUTO when the extension is unknown. path: not NULL. */
MF_API
mf_mesh_format mf_mesh_format_from_path(const char *path);

/* Returns a short constant name: "ply binary_little_endian", "obj", ... */
MF_API
const char *mf_mesh_format_name(mf_mesh_format format);

/* Reads a mesh file. Polygons are fan-triangulated.
 * path: not NULL. out_mesh: receives the mesh, owned by the caller.
 * out_format: may be NULL; receives the format actually found. */
MF_API
mf_status mf_mesh_read(const char *path, mf_mesh **out_mesh, mf_mesh_format *out_format,
                       mf_error *err);

/* Reads a mesh from memory, as mf_mesh_read does from a file.
 * data: size bytes, not NUL-terminated necessarily. format: AUTO sniffs the content.
 * name: used in error messages only. */
MF_API
mf_status mf_mesh_read_memory(const void *data, size_t size, mf_mesh_format format,
                              const char *name, mf_mesh **out_mesh, mf_mesh_format *out_format,
                              mf_error *err);

typedef struct mf_mesh_write_options {
    mf_mesh_format format; /* AUTO: from the extension (.ply writes binary little-endian) */
} mf_mesh_write_options;

/* The defaults of mf_mesh_write: the format from the extension. */
MF_API
void mf_mesh_write_options_default(mf_mesh_write_options *out_options);

/* Writes a mesh to a temporary file beside path and renames it into place,
 * so no half-written file ever carries the final name. Text formats print
 * %.9g, so every float position reads back exactly. OFF becomes COFF when the
 * mesh has colours; a mesh without triangles gets a PLY without a face element.
 * mesh: not NULL; indices out of range give MF_ERROR_INVALID. options: may be NULL. */
MF_API
mf_status mf_mesh_write(const char *path, const mf_mesh *mesh,
                        const mf_mesh_write_options *options, mf_error *err);

/* ======================================================================
 * The voxel grid (grid.c)
 * ==================================================================== */

/* A regular grid of cubic voxels. Voxel (i, j, k) covers
 * [origin + i*s, origin + (i+1)*s) per axis and its centre, origin + (i+0.5)*s,
 * is at voxel coordinates (i, j, k). Linear index: i + dims[0]*(j + dims[1]*k). */
typedef struct mf_grid {
    double origin[3];
    double voxel_size;
    int32_t dims[3];
} mf_grid;

/* A sequence's voxels: one global lattice (an origin and a voxel size), and
 * each frame's volume a window of it -- a translated sub-grid around that
 * frame's own box plus the margin, whose origin lies a whole number of voxels
 * from the lattice origin, so the voxel centres of every frame coincide and a
 * point in one window's voxel coordinates is in another's after adding the
 * integer offset of their origins (what the tracker does). The voxel size
 * follows the body, not the path: options->resolution voxels along the
 * largest side of a frame's own padded box, the median over the frames (an
 * explicit voxel_size wins). A subject crossing a large stage keeps its full
 * resolution, memory is per window, and a frame far off the others costs
 * only its own window (mf_sequence_grid.far_frames lists it). */
typedef struct mf_grid_options {
    int resolution;      /* voxels along the longest side of a frame's padded box (> 2 * margin) */
    double voxel_size;   /* > 0: use this size (mesh units) instead of resolution; 0: resolution */
    int margin;          /* empty voxels added on every side of a frame's box, >= 0 */
    double max_memory;   /* bytes a frame's volumes (its window) may take; 0 = half the machine's RAM */
    double outlier_ratio; /* mf_grid_fit_frames: how much larger or smaller than the median frame's
                           * a frame's box may be; <= 0 = no check */
    double far_ratio;    /* mf_grid_fit_frames: a frame whose box centre jumps more than far_ratio
                          * median box diagonals from both neighbours' is listed as far;
                          * <= 0 = no check */
} mf_grid_options;

/* The default grid options (what NULL means): the resolution and margin of
 * midframe run, no voxel size, half the RAM, the size check at 10 times, far
 * frames at 2 body sizes. */
MF_API
void mf_grid_options_default(mf_grid_options *out_options);

/* Checks grid options on their own and together, before any frame is read:
 * resolution 2 to 65536 and more than twice the margin (unless voxel_size is
 * given), margin 0 to 65536, voxel_size and max_memory finite and >= 0.
 * MF_ERROR_INVALID with a message naming the fields in backquotes
 * (`resolution`), so that a program can name its own options for them. */
MF_API
mf_status mf_grid_options_check(const mf_grid_options *options, mf_error *err);

/* The global lattice of a sequence: voxel corners at origin + n * voxel_size
 * for integer n, per axis. */
typedef struct mf_lattice {
    double origin[3];
    double voxel_size;   /* mesh units, > 0 */
    int margin;          /* empty voxels a window keeps around its frame's box, >= 0 */
    double max_memory;   /* bytes a window's volumes may take; 0 = half the machine's RAM */
} mf_lattice;

#define MF_GRID_FAR_LISTED 8

/* A fitted sequence: the lattice, frame 0's window and what the fit found. */
typedef struct mf_sequence_grid {
    mf_lattice lattice;
    mf_grid first;               /* frame 0's window (the reference body's grid) */
    int32_t largest[3];          /* dims of the window that takes the most memory */
    double window_bytes;         /* the most a window's volumes take (bytes, worst case) */
    double body_size;            /* the median frame's box diagonal, mesh units */
    size_t far_count;            /* frames far from their neighbours (options->far_ratio) */
    size_t far_frames[MF_GRID_FAR_LISTED]; /* the first min(far_count, 8) of them, ascending */
    double far_jumps[MF_GRID_FAR_LISTED];  /* each one's jump to its nearer neighbour, in body sizes */
} mf_sequence_grid;

/* Fits the lattice of a sequence to its frames' boxes and places every
 * frame's window on it (see mf_grid_options). MF_ERROR_INVALID, naming the
 * frame, when a frame has no vertices (an empty or non-finite box) or its box
 * diagonal is more than R = options->outlier_ratio times larger or smaller
 * than the median frame's (e.g. one frame in millimetres among frames in
 * metres); MF_ERROR_LIMIT naming the frame when its window exceeds the
 * voxel limits or options->max_memory. A frame whose box centre jumps more
 * than options->far_ratio median diagonals from both neighbours' while they
 * stay near each other (at either end: from its neighbour, which stays near
 * the next one) is not refused but listed in far_frames, for the caller to
 * warn about; steady motion, however far it goes, is never listed.
 * The lattice is phased so that frame 0's box is centred in its window.
 * bounds_min, bounds_max: 3 * count floats, frame i's box at [3i, 3i + 3),
 * as mf_mesh_compute_bounds gives it. count: >= 1.
 * names: count names for messages (e.g. the file paths), or NULL ("frame i").
 * options: may be NULL. out_grid: filled on success. */
MF_API
mf_status mf_grid_fit_frames(const float *bounds_min, const float *bounds_max, size_t count,
                             const char *const *names, const mf_grid_options *options,
                             mf_sequence_grid *out_grid, mf_error *err);

/* Called by mf_grid_fit_sequence before it reads frame `done` (of total)
 * and once after the last (done == total); a non-zero return stops the fit
 * with MF_ERROR_INTERRUPTED. */
typedef int (*mf_grid_progress_fn)(void *user, size_t done, size_t total);

/* The lattice of a sequence of mesh files: reads every frame once for its
 * bounding box, then mf_grid_fit_frames. MF_ERROR_INVALID naming the file
 * for a frame without triangles; the reader's error for an unreadable one.
 * paths: count mesh files (count >= 1). options: may be NULL.
 * progress: may be NULL. */
MF_API
mf_status mf_grid_fit_sequence(const char *const *paths, size_t count, const mf_grid_options *options,
                               mf_grid_progress_fn progress, void *progress_user, mf_sequence_grid *out_grid,
                               mf_error *err);

/* A frame's window on the lattice: the lattice voxels its mesh's bounding
 * box touches, plus lattice->margin voxels on every side (a flat side gets
 * one voxel inside the margins); its origin is the lattice origin plus whole
 * voxels. The one rule that run, track and voxelize place volumes by.
 * MF_ERROR_INVALID for a mesh without vertices or a bad lattice;
 * MF_ERROR_LIMIT when the window exceeds 65536 voxels a side, 2^32 - 1
 * voxels, lattice->max_memory, or lies over 2^31 voxels from the origin.
 * lattice, mesh: not NULL. out_window: filled on success. */
MF_API
mf_status mf_grid_window(const mf_lattice *lattice, const mf_mesh *mesh, mf_grid *out_window, mf_error *err);

/* Number of voxels in a grid. */
MF_API
size_t mf_grid_voxel_count(const mf_grid *grid);

/* World (mesh) coordinates to continuous voxel coordinates. */
MF_API
void mf_grid_world_to_voxel(const mf_grid *grid, const double world[3], double out_voxel[3]);

/* Continuous voxel coordinates to world (mesh) coordinates. */
MF_API
void mf_grid_voxel_to_world(const mf_grid *grid, const double voxel[3], double out_world[3]);

/* ======================================================================
 * Voxelization by parity counting (voxelize.c)
 * ==================================================================== */

typedef struct mf_voxelize_options {
    int directions;      /* ray directions voted over, 1 to 3: x, then y, then z */
    int no_surface;      /* non-zero: do not add the voxels that triangles pass through */
} mf_voxelize_options;

/* The default voxelization (what NULL means): all three directions, surface
 * voxels added. */
MF_API
void mf_voxelize_options_default(mf_voxelize_options *out_options);

/* A voxelized frame. Arrays are owned by the volume. */
typedef struct mf_volume {
    mf_grid grid;
    uint8_t *occupancy;     /* one byte per voxel (linear index): 1 occupied, 0 empty */
    uint32_t *occupied;     /* linear indices of the occupied voxels, ascending */
    size_t occupied_count;
    size_t inside_count;    /* voxels voted inside by the rays (surface voxels not added): the solid's volume */
    uint32_t *surface;      /* occupied voxels with an empty 6-neighbour (or on the grid border), ascending */
    size_t surface_count;
} mf_volume;

/* Voxelizes a mesh on a grid: a voxel is inside where the majority of the
 * ray directions cross the surface an odd number of times before reaching it
 * (a ray with an odd total, leaking through a hole, votes for nothing; exactly
 * coincident crossings of one orientation, a duplicated shell, count once).
 * Ties are exact and consistent: a ray through an edge or vertex is counted
 * once, and an axis-aligned box [a, b] holds the voxel centres a < c <= b.
 * Then (unless options->no_surface) every voxel a triangle touches is added.
 * Parts of the mesh outside the grid are clipped.
 * mesh: not NULL; vertices within 98304 voxels of the grid origin, else
 * MF_ERROR_INVALID (as for non-finite vertices or indices out of range).
 * grid: not NULL. options: may be NULL.
 * out_volume: receives the volume, owned by the caller; NULL on failure. */
MF_API
mf_status mf_volume_build(const mf_mesh *mesh, const mf_grid *grid,
                          const mf_voxelize_options *options, mf_volume **out_volume,
                          mf_error *err);

/* Frees a volume. volume: may be NULL. */
MF_API
void mf_volume_free(mf_volume *volume);

/* ======================================================================
 * Distance fields (distance.c)
 * ==================================================================== */

typedef enum mf_distance_metric {
    MF_DISTANCE_L1 = 0,    /* shortest 6-neighbour path (city block), the paper's */
    MF_DISTANCE_EUCLIDEAN  /* exact Euclidean distance to the nearest occupied voxel centre */
} mf_distance_metric;

/* Distance from every voxel to the nearest occupied voxel, in voxel units,
 * 0 on and inside the body. Exactly one of the arrays is set. */
typedef struct mf_distance_field {
    mf_grid grid;
    mf_distance_metric metric;
    uint16_t *l1;         /* MF_DISTANCE_L1: saturates at 65535 */
    float *euclidean;     /* MF_DISTANCE_EUCLIDEAN */
} mf_distance_field;

/* Builds the distance field of a volume in linear time (OpenMP over rows and
 * planes; the result does not depend on the thread count).
 * volume: not NULL. out_field: receives the field, owned by the caller.
 * Both metrics saturate at 65535, so with no occupied voxel every distance is 65535. */
MF_API
mf_status mf_distance_build(const mf_volume *volume, mf_distance_metric metric,
                            mf_distance_field **out_field, mf_error *err);

/* Frees a distance field. field: may be NULL. */
MF_API
void mf_distance_free(mf_distance_field *field);

/* L1 distance transform of a raw occupancy grid into a caller buffer.
 * occupancy: dims[0]*dims[1]*dims[2] bytes, non-zero = occupied. out: same count. */
MF_API
void mf_distance_compute_l1(const uint8_t *occupancy, const int32_t dims[3], uint16_t *out);

/* Exact Euclidean distance transform (Felzenszwalb-Huttenlocher) into a caller buffer
 * (squared distances are kept in float: exact below 4096 voxels).
 * occupancy: as above. out: same count, distances in voxels. Fails only for memory. */
MF_API
mf_status mf_distance_compute_euclidean(const uint8_t *occupancy, const int32_t dims[3],
                                        float *out, mf_error *err);

/* Value at the voxel nearest to a voxel-space point (rounding halves up);
 * outside the half-open box [-0.5, dims - 0.5) per axis (the far face
 * belongs to the voxel beyond the grid), or NaN: outside_value. The
 * tracker's own rule (volume/sample.h). */
MF_API
double mf_distance_sample_nearest(const mf_distance_field *field, const double voxel[3],
                                  double outside_value);

/* ======================================================================
 * The human model (body.c)
 * ==================================================================== */

enum {
    MF_SEGMENT_TORSO = 0,
    MF_SEGMENT_HEAD,
    MF_SEGMENT_LEFT_UPPER_ARM,
    MF_SEGMENT_LEFT_FOREARM,
    MF_SEGMENT_RIGHT_UPPER_ARM,
    MF_SEGMENT_RIGHT_FOREARM,
    MF_SEGMENT_LEFT_THIGH,
    MF_SEGMENT_LEFT_SHIN,
    MF_SEGMENT_RIGHT_THIGH,
    MF_SEGMENT_RIGHT_SHIN,
    MF_SEGMENT_COUNT
};

/* Joint j is the pivot of segment j: torso_center for the torso, neck for
 * the head, left_shoulder for left_upper_arm, and so on. */
enum {
    MF_JOINT_TORSO_CENTER = 0,
    MF_JOINT_NECK,
    MF_JOINT_LEFT_SHOULDER,
    MF_JOINT_LEFT_ELBOW,
    MF_JOINT_RIGHT_SHOULDER,
    MF_JOINT_RIGHT_ELBOW,
    MF_JOINT_LEFT_HIP,
    MF_JOINT_LEFT_KNEE,
    MF_JOINT_RIGHT_HIP,
    MF_JOINT_RIGHT_KNEE,
    MF_JOINT_COUNT
};

/* Segment ends: the far ends of the segments that have no child. */
enum {
    MF_END_HEAD_TOP = 0,
    MF_END_LEFT_HAND,
    MF_END_RIGHT_HAND,
    MF_END_LEFT_FOOT,
    MF_END_RIGHT_FOOT,
    MF_END_COUNT
};

/* Names as used in the JSON files ("left_upper_arm", "torso_center", "head_top"). */
MF_API
const char *mf_segment_name(int segment);
MF_API
const char *mf_joint_name(int joint);
MF_API
const char *mf_end_name(int end);

/* Parent segment of a segment (-1 for the torso). */
MF_API
int mf_segment_parent(int segment);

/* Segment that carries an end (head_top -> head, left_hand -> left_forearm, ...). */
MF_API
int mf_end_segment(int end);

/* Joint and end positions of the body in one frame (mesh units). */
typedef struct mf_rig {
    double joints[MF_JOINT_COUNT][3];
    double ends[MF_END_COUNT][3];
    uint8_t has_end[MF_END_COUNT]; /* 0 where the rig file gave no such end */
} mf_rig;

/* The 33 degrees of freedom of one frame relative to the rest (frame 0) rig:
 * each segment's global rotation (unit quaternion w, x, y, z, about its joint)
 * and the translation of torso_center. */
typedef struct mf_pose {
    double rotations[MF_SEGMENT_COUNT][4];
    double translation[3];
} mf_pose;

/* Sets every rotation to identity and the translation to zero. */
MF_API
void mf_pose_set_identity(mf_pose *pose);

/* The rigid transform of one segment: moved = rotation * point + translation.
 * out_rotation: row-major 3x3. */
MF_API
void mf_pose_segment_transform(const mf_rig *rest, const mf_pose *pose, int segment,
                               double out_rotation[9], double out_translation[3]);

/* Joints and ends of the posed body (ends only where rest->has_end). */
MF_API
void mf_pose_apply_rig(const mf_rig *rest, const mf_pose *pose, mf_rig *out_posed);

/* ======================================================================
 * Rig, labels and motion files (rig.c)
 * ==================================================================== */

/* Reads a midframe-rig/1 file. Every joint is required; ends are optional.
 * A file over 1 MiB is refused (MF_ERROR_LIMIT) before it is read; a
 * leading UTF-8 byte order mark is skipped (in every reader of rig.c).
 * path: not NULL. out_rig: filled on success. */
MF_API
mf_status mf_rig_read(const char *path, mf_rig *out_rig, mf_error *err);

/* Reads a midframe-rig/1 text from memory, as mf_rig_read does from a file.
 * data: size bytes (not NUL-terminated necessarily). name: used in messages
 * only; NULL gives "(memory)". */
MF_API
mf_status mf_rig_read_memory(const void *data, size_t size, const char *name, mf_rig *out_rig,
                             mf_error *err);

/* Writes a midframe-rig/1 file (atomically). */
MF_API
mf_status mf_rig_write(const char *path, const mf_rig *rig, mf_error *err);

/* Rounds every joint and end (the ends it has; the others become 0) to what a
 * midframe-rig/1 file written by mf_rig_write holds, so that a rig found in
 * memory (mf_autorig) and the one read back from its file are the same
 * numbers: a run with the automatic rig equals a run given its rig.json.
 * rig: not NULL. */
MF_API
void mf_rig_round(mf_rig *rig);

/* Reads a labels file: one segment index (0..9) per line, one line per vertex.
 * out_labels: receives out_count bytes, owned by the caller (free()). */
MF_API
mf_status mf_labels_read(const char *path, uint8_t **out_labels, size_t *out_count, mf_error *err);

/* Reads a labels text from memory, as mf_labels_read does from a file.
 * data, size, name: as for mf_rig_read_memory. */
MF_API
mf_status mf_labels_read_memory(const void *data, size_t size, const char *name, uint8_t **out_labels,
                                size_t *out_count, mf_error *err);

/* Writes a labels file (atomically). labels: count values in 0..9. */
MF_API
mf_status mf_labels_write(const char *path, const uint8_t *labels, size_t count, mf_error *err);

/* How well the pose found explains a tracked frame, against the frames
 * before it (mf_track_options.refit_ratio and poor_fit_ratio). NaN / 0
 * where not measured. */
typedef struct mf_frame_fit {
    double cost;                /* cost per voxel of the body at the pose found: each segment's cost
                                 * (mf_motion_frame.cost) weighted by its reference voxels */
    double unexplained;         /* share of the frame's surface voxels farther than 2.5 voxels from
                                 * every moved reference voxel: a part the body does not explain */
    double typical_cost;        /* median of cost over the frames before (the last 15, frame 0 not
                                 * counted); NaN before frame 4 */
    double typical_unexplained; /* the same median of unexplained */
    int refit;                  /* 1: the torso re-search explained the frame better, and was kept */
    int poor;                   /* 1: still far worse than the typical fit (a second body, a part the
                                 * body model lacks, or a motion the search did not follow) */
} mf_frame_fit;

/* Per-frame record of a motion (tracked) or joints (ground truth) file. */
typedef struct mf_motion_frame {
    int32_t index;                          /* frame number in the input sequence */
    double time;                            /* seconds */
    mf_pose pose;                           /* rotations relative to frame 0, torso translation */
    mf_rig posed;                           /* joints and ends in this frame */
    /* Diagnostics, written to midframe-motion/1 only (NaN / 0 when absent): */
    double cost[MF_SEGMENT_COUNT];          /* cost per voxel of each segment */
    double inside_share[MF_SEGMENT_COUNT];  /* share of moved voxels inside another segment's region */
    uint64_t evaluations;                   /* cost evaluations spent on this frame */
    double milliseconds;                    /* time spent tracking this frame */
    uint32_t recovered;                     /* bit s: segment s moved by the lost-limb wide search
                                             * (not written to files) */
    mf_frame_fit fit;                       /* the frame's fit against the typical one ("fit") */
} mf_motion_frame;

typedef enum mf_motion_kind {
    MF_MOTION_JOINTS = 0,  /* midframe-joints/1: ground truth */
    MF_MOTION_TRACKED      /* midframe-motion/1: tracker output with diagnostics */
} mf_motion_kind;

/* A sequence of frame poses. */
typedef struct mf_motion {
    mf_motion_kind kind;
    double fps;
    size_t frame_count;
    mf_motion_frame *frames;
} mf_motion;

/* Allocates a motion of frame_count frames, all identity poses.
 * out_motion: owned by the caller (mf_motion_free). */
MF_API
mf_status mf_motion_create(size_t frame_count, mf_motion **out_motion, mf_error *err);

/* Frees a motion. motion: may be NULL. */
MF_API
void mf_motion_free(mf_motion *motion);

/* Reads a midframe-joints/1 or midframe-motion/1 file. Rotations are kept as
 * written (unit to the file's 6 decimals; body.c normalises before use), so
 * reading and writing again gives the same text. Without "translation" a
 * frame's translation is its torso_center minus frame 0's; without "index"
 * it is the frame's position in the list; without "t" it is index / fps.
 * A file over 512 MiB is refused (MF_ERROR_LIMIT) before it is read. */
MF_API
mf_status mf_motion_read(const char *path, mf_motion **out_motion, mf_error *err);

/* Reads a midframe-joints/1 or midframe-motion/1 text from memory, as
 * mf_motion_read does from a file. data, size, name: as for mf_rig_read_memory. */
MF_API
mf_status mf_motion_read_memory(const void *data, size_t size, const char *name, mf_motion **out_motion,
                                mf_error *err);

/* Writes motion->kind's format (atomically): one frame per line, 6 decimals,
 * rotations with w >= 0; cost/inside_share/ms that are NaN are written as null. */
MF_API
mf_status mf_motion_write(const char *path, const mf_motion *motion, mf_error *err);

/* ======================================================================
 * First-frame segmentation and tracking (segment.c, track.c and the files beside it)
 * ==================================================================== */

/* The reference body: frame 0's occupied voxels, each labelled with its
 * segment, at voxel coordinates (float, never re-rounded), grouped by
 * segment, plus the rest rig. The tracker moves these points by each
 * frame's pose; it never changes them. */
typedef struct mf_reference_body {
    mf_grid grid;                    /* frame 0's window, the grid the points live on */
    mf_rig rest;                     /* frame-0 rig, mesh units */
    size_t point_count;
    float *points;                   /* 3 * point_count voxel coordinates */
    uint8_t *labels;                 /* point_count segment indices, ascending */
    size_t segment_start[MF_SEGMENT_COUNT + 1]; /* segment s owns points [start[s], start[s+1]) */
} mf_reference_body;

/* Labels frame 0's occupied voxels by their nearest labelled vertex (the
 * user's manual segmentation of frame 0's mesh).
 * frame0: frame 0's volume. mesh0: frame 0's mesh. labels: one segment
 * index (0..9) per vertex; label_count must equal mesh0->vertex_count.
 * rest: frame 0's rig (mesh units), checked against the body as
 * mf_reference_build says. out_body: owned by the caller (mf_reference_free).
 * Fails with MF_ERROR_INVALID naming the joints or segments when the rig
 * does not fit the body or the labels, or when a segment gets no voxel. */
MF_API
mf_status mf_reference_build_from_labels(const mf_volume *frame0, const mf_mesh *mesh0,
                                         const uint8_t *labels, size_t label_count,
                                         const mf_rig *rest, mf_reference_body **out_body,
                                         mf_error *err);

/* Labels frame 0's occupied voxels by their nearest bone: the line from a
 * segment's joint to its child joint(s) or end (the torso: torso_center to
 * neck and both hips, neck to both shoulders). A voxel behind a limb's joint
 * (on its parent's side) never goes to that limb. A missing end is
 * extrapolated along the parent bone. Fails with MF_ERROR_INVALID when the
 * rig does not fit the body (mf_reference_build) or a segment gets no voxel.
 * frame0, rest: as above. out_body: owned by the caller. */
MF_API
mf_status mf_reference_build_from_rig(const mf_volume *frame0, const mf_rig *rest,
                                      mf_reference_body **out_body, mf_error *err);

/* What a reference body is built from, and the names its messages give.
 * Nothing is owned. */
typedef struct mf_reference_source {
    const mf_volume *frame0;  /* frame 0's volume; not NULL */
    const mf_mesh *mesh0;     /* frame 0's mesh; not NULL with labels */
    const mf_rig *rest;       /* frame 0's rig (mesh units); not NULL */
    const uint8_t *labels;    /* label_count segment indices (one per vertex of mesh0), or NULL: nearest bone */
    size_t label_count;
    const char *frame_name;   /* frame 0's file, or NULL ("frame 0") */
    const char *rig_name;     /* the rig's file, or NULL ("the rig") */
    const char *labels_name;  /* the labels' file, or NULL ("the labels") */
} mf_reference_source;

/* Builds the reference body as midframe run and track do: from the labels
 * (mf_reference_build_from_labels) when source->labels is set, else from the
 * rig's bones (mf_reference_build_from_rig). Either way the rig is first
 * checked against frame 0's body: every joint and end inside the grid and
 * within 15% of the body's size of its voxels, no two joints (nor an end
 * and its joint) closer than 1.5% of that size, and with labels each
 * labelled segment lying for at least a quarter nearest its own bone (a
 * labelled left arm at the rig's right arm names both: left and right
 * swapped); a rig over 30 times larger or smaller than the body also asks
 * whether the rig and the frames are in different units. A failure's
 * message starts "FRAME with RIG: " or "FRAME with LABELS and RIG: ", so it
 * names the files that disagree. source: not NULL. out_body: owned by the
 * caller (mf_reference_free); NULL on failure. */
MF_API
mf_status mf_reference_build(const mf_reference_source *source, mf_reference_body **out_body, mf_error *err);

/* Number of reference voxels of a segment. body: not NULL. */
MF_API
size_t mf_reference_segment_count(const mf_reference_body *body, int segment);

/* Frees a reference body. body: may be NULL. */
MF_API
void mf_reference_free(mf_reference_body *body);

/* ======================================================================
 * Automatic rig (autorig.c): frame 0's joints found from the body itself
 * ==================================================================== */

/* A signed coordinate axis, for the up and facing directions. */
typedef enum mf_axis {
    MF_AXIS_AUTO = 0, /* found from the body */
    MF_AXIS_POS_X,
    MF_AXIS_NEG_X,
    MF_AXIS_POS_Y,
    MF_AXIS_NEG_Y,
    MF_AXIS_POS_Z,
    MF_AXIS_NEG_Z
} mf_axis;

/* The axis for a name: "x", "+x", "-x", ... "z" (case-insensitive), "auto";
 * -1 for anything else. name: not NULL. */
MF_API
int mf_axis_from_name(const char *name);

/* "+x", "-x", ... "-z", or "auto". */
MF_API
const char *mf_axis_name(mf_axis axis);

/* The unit vector of an axis (zero for MF_AXIS_AUTO). */
MF_API
void mf_axis_vector(mf_axis axis, double out[3]);

/* Options of the automatic rig. Start from mf_autorig_options_default. */
typedef struct mf_autorig_options {
    int resolution;   /* voxels along the body's longest side, 32..1024; default 128 */
    mf_axis up;       /* the body's up direction, or MF_AXIS_AUTO (default): from the body */
    mf_axis facing;   /* the direction the subject faces, or MF_AXIS_AUTO (default); not along up */
} mf_autorig_options;

/* Fills options with the defaults (the values above). options: not NULL. */
MF_API
void mf_autorig_options_default(mf_autorig_options *options);

/* Which cue decided the subject's front (the facing direction). */
typedef enum mf_facing_cue {
    MF_FACING_CUE_NONE = 0, /* no cue: the facing is a guess */
    MF_FACING_CUE_GIVEN,    /* options->facing */
    MF_FACING_CUE_FEET,     /* the feet point forward */
    MF_FACING_CUE_KNEES,    /* the knees bend forward */
    MF_FACING_CUE_ELBOWS,   /* the elbows bend backward */
    MF_FACING_CUE_FACE      /* the nose and face (not yet used: no face cue is read yet) */
} mf_facing_cue;

/* "none", "given", "feet", "knees", "elbows", "face". */
MF_API
const char *mf_facing_cue_name(mf_facing_cue cue);

#define MF_AUTORIG_MAX_EXTREMITIES 8

/* What the automatic rig found. On failure (no person) the fields up to and
 * including the extremities are still filled as far as the search got, so a
 * preview can show what was found. */
typedef struct mf_autorig_result {
    mf_rig rig;                       /* every joint and all five ends, mesh units */
    double up[3];                     /* unit, from the feet to the head */
    double facing[3];                 /* unit, perpendicular to up: the subject's front */
    double height;                    /* the body's extent along up, mesh units */
    double voxel_size;                /* of the volume the rig was found in, mesh units */
    mf_facing_cue facing_cue;         /* the cue that decided the facing */
    int cues_disagree;                /* non-zero: another cue pointed the other way */
    int headless;                     /* non-zero: no head above the neck (head_top at the neck end) */
    uint8_t joint_unsure[MF_JOINT_COUNT]; /* non-zero: a joint placed by proportion, not by the shape
                                           * (also a limb the template fit placed: one that touches the
                                           * body, with the template's lengths) */
    uint8_t end_unsure[MF_END_COUNT];
    int extremity_count;              /* the body's extremities (5 for a person: head, hands, feet) */
    double extremities[MF_AUTORIG_MAX_EXTREMITIES][3]; /* mesh units, farthest first */
} mf_autorig_result;

/* Estimates frame 0's rig from its mesh: the 10 joints and the 5 ends, with
 * the meaning they have in a midframe-rig/1 file (torso_center the pelvis,
 * the hand ends the wrists, the foot ends the ankles, head_top the top of
 * the head; every joint inside the body). The mesh may lie in any
 * orientation, placement and units; open meshes, several components and an
 * extra object are allowed. Deterministic.
 * mesh: not NULL. options: may be NULL (the defaults). out_result: filled;
 * on MF_ERROR_INVALID (no person found: the message says what was found) it
 * holds what was found so far. MF_ERROR_INVALID also for bad options or a
 * mesh without triangles. */
MF_API
mf_status mf_autorig(const mf_mesh *mesh, const mf_autorig_options *options, mf_autorig_result *out_result,
                     mf_error *err);

/* The segmentation a rig implies: every vertex labelled with its nearest
 * bone by the rule of mf_reference_build_from_rig. mesh, rig: not NULL.
 * out_labels: mesh->vertex_count bytes, caller-owned. */
MF_API
void mf_rig_label_vertices(const mf_mesh *mesh, const mf_rig *rig, uint8_t *out_labels);

typedef enum mf_track_cost {
    MF_TRACK_COST_TWO_SIDED = 0, /* one-sided term + reverse_weight x mirror term (default) */
    MF_TRACK_COST_ONE_SIDED      /* the paper's: reference voxels pay the frame's distance */
} mf_track_cost;

typedef enum mf_track_sample {
    MF_TRACK_SAMPLE_NEAREST = 0, /* nearest voxel, as in the paper */
    MF_TRACK_SAMPLE_TRILINEAR
} mf_track_sample;

typedef enum mf_track_voxels {
    MF_TRACK_VOXELS_SURFACE = 0, /* the one-sided term runs over frame 0's surface voxels (default) */
    MF_TRACK_VOXELS_ALL          /* over every reference voxel, as in the paper */
} mf_track_voxels;

typedef enum mf_track_search {
    MF_TRACK_SEARCH_GRADIENT = 0, /* the paper's 5x5x5 window descent */
    MF_TRACK_SEARCH_FULL          /* exhaustive +-range at step (the baseline) */
} mf_track_search;

/* Tracking options: start from mf_track_options_default.
 * Rotation convention: a segment's candidate rotation is R_new = R_delta *
 * R_current, where R_delta = mf_quat_from_euler_xyz(rx, ry, rz) (about the
 * fixed world x, then y, then z axes) turns about the segment's current joint
 * position, and (rx, ry, rz) are whole multiples of step_degrees. Poses are
 * stored as quaternions; Euler angles exist only inside one search. */
typedef struct mf_track_options {
    mf_track_cost cost;
    mf_track_sample sample;
    mf_track_search search;
    mf_track_voxels voxels; /* which reference voxels pay the one-sided term */
    double step_degrees;   /* angle step, > 0 */
    double range_degrees;  /* half-width of the full search, and how far (per Euler angle) the
                            * gradient descent may turn a segment within one frame; > 0 */
    double reverse_weight; /* weight of the mirror term, >= 0 */
    double cap;            /* mirror term cap in voxels, > 0 */
    int predict;           /* non-zero: start each frame from a constant-velocity guess */
    int passes;            /* sweeps over the body per frame, >= 1 (1 = the paper's single sweep):
                            * a later sweep re-assigns the frame's surface voxels with the
                            * pose found so far and searches every segment again from it */
    int max_iterations;    /* window moves per descent, and torso translation/rotation rounds; >= 1 */
    /* Lost-limb recovery: after its own search, a segment whose cost per voxel,
     * scored together with the children it carries and with the frame surface
     * that no segment explains near it, exceeds recover_threshold gets a wide
     * search: every rotation within +-recover_range_degrees at
     * recover_step_degrees (a multiple of step_degrees), then the descent from
     * the best one; kept when it costs less. Two-sided cost only. */
    double recover_threshold;     /* negative = never (the paper) */
    double recover_range_degrees; /* > 0 */
    double recover_step_degrees;  /* > 0 */
    /* The fit of each frame against the typical one (mf_frame_fit: medians
     * over the frames before, judged from frame 4 on). A frame is far worse
     * than the typical one at ratio R when its cost per voxel exceeds R times
     * the typical cost, or its unexplained share exceeds R times the typical
     * share plus 0.05. Far worse at refit_ratio, a frame gets the torso
     * re-search: from the frame's start pose, the whole body turned about
     * torso_center over the lattice of the lost-limb recovery (every rotation
     * within +-recover_range_degrees at recover_step_degrees), the descent
     * from the best one, then the frame's sweeps again; kept when the body
     * costs less (a turn too fast for the window search). Still far worse at
     * poor_fit_ratio, the frame is poor (mf_frame_fit.poor). Each ratio >= 0
     * is taken as given; negative = never (the paper re-searches nothing). */
    double refit_ratio;
    double poor_fit_ratio;
    int reanchor; /* non-zero: after each frame, the frame's own occupied voxels, labelled by
                   * their nearest moved reference voxel and carried back to rest coordinates,
                   * become the reference (the joints stay); 0: frame 0's voxels throughout */
    int threads;           /* OpenMP threads for the candidates; 0 = the OpenMP default */
    int max_candidates;    /* most rotations one full search (or one lost-limb search) may list,
                            * >= 1; each takes about 100 bytes while the search runs */
    double max_memory;     /* bytes a frame's volumes and the tracker's arrays may take together
                            * (mf_tracker_create refuses more before allocating); 0 = half the
                            * machine's RAM, as mf_grid_options.max_memory */
} mf_track_options;

/* The default tracking options (what NULL means): midframe's search, the
 * two-sided cost over frame 0's surface voxels with lost-limb recovery and
 * the torso re-search of frames far worse than the typical one. */
MF_API
void mf_track_options_default(mf_track_options *out_options);

/* Switches options to the paper's search: the one-sided cost over every
 * reference voxel, one sweep, no lost-limb recovery, no torso re-search
 * (poor fits are still judged). The other fields keep their values. */
MF_API
void mf_track_options_paper(mf_track_options *options);

/* Checks tracking options on their own and together, before any frame is
 * read (mf_tracker_create checks them the same way): the ranges of the
 * fields' comments, range / step and recover_range / step at most 1000 steps,
 * step below 45 degrees (the 5x5x5 window spans under 180), the recovery step
 * a whole multiple of the step with at most 101 steps a side (when recovery
 * is on), and the candidates a full search ((2 floor(range / step) + 1)^3) or
 * the recovery lists at most max_candidates. MF_ERROR_INVALID (MF_ERROR_LIMIT
 * for too many candidates, with the count) and a message naming the fields
 * in backquotes (`step_degrees`). */
MF_API
mf_status mf_track_options_check(const mf_track_options *options, mf_error *err);

/* Tracks a reference body through a sequence, one frame after the other. */
typedef struct mf_tracker mf_tracker;

/* Creates a tracker. body: must outlive the tracker. options: may be NULL.
 * MF_ERROR_LIMIT, with the figures, when the tracker's arrays (per voxel of
 * the body's window and per reference voxel) and the volumes of a frame on
 * that window would take more than options->max_memory.
 * out_tracker: owned by the caller (mf_tracker_free). */
MF_API
mf_status mf_tracker_create(const mf_reference_body *body, const mf_track_options *options,
                            mf_tracker **out_tracker, mf_error *err);

/* Estimates the pose of the next frame. The first call is frame 0 (the
 * reference), whose pose is the identity; each later frame starts from the
 * previous frame's pose (or its constant-velocity prediction) and searches
 * the torso, then each segment parent before child (a correction carries the
 * segment's descendants along), options->passes times. A segment none of
 * whose moved voxels lands on an occupied voxel of the frame at the pose
 * found (it left the grid, or the frame lacks that part) is lost: it is held
 * at the previous frame's rotation (the torso also at its translation) and
 * its cost is NaN.
 * volume, field: the frame's volume and distance field, on one window (any
 * window of body->grid's lattice: same voxel size, origin a whole number of
 * voxels from body->grid's; else MF_ERROR_INVALID naming the frame). The
 * reference is looked up in the frame's window, so the pose does not depend
 * on where the window sits. When the box of the frame's occupied voxels
 * jumps by more than the reference body's size from the last frame's, the
 * start pose jumps with it (whole voxels), out of the search's reach
 * otherwise.
 * out_frame: receives pose and posed rig (mesh units, relative to frame 0),
 * per-segment cost per voxel and inside share, evaluations and milliseconds;
 * index and time are left for the caller. */
MF_API
mf_status mf_tracker_track_frame(mf_tracker *tracker, const mf_volume *volume,
                                 const mf_distance_field *field, mf_motion_frame *out_frame,
                                 mf_error *err);

/* Frees a tracker. tracker: may be NULL. */
MF_API
void mf_tracker_free(mf_tracker *tracker);

/* What a tracker carries from one frame to the next (without re-anchoring):
 * enough to continue a sequence in a new tracker on the same body, as
 * `midframe run --resume` does. Translations are in voxels of the body's grid. */
#define MF_FIT_HISTORY 15 /* frames the typical fit is the median of (mf_frame_fit) */

typedef struct mf_tracker_state {
    mf_pose pose;         /* the latest frame's pose, where the next search starts */
    mf_pose previous;     /* the frame before it (the constant-velocity guess) */
    uint64_t frames_done; /* frames tracked so far */
    double fit_history[MF_FIT_HISTORY][2]; /* the recent frames' fit (cost, unexplained), a ring */
    uint64_t fit_count;   /* frames remembered in fit_history in all */
    double last_centre[3]; /* the latest frame's occupied box centre, reference-window voxels
                            * (a jump of the body beyond its size is followed from it) */
} mf_tracker_state;

/* Copies the tracker's cross-frame state into out_state. */
MF_API
void mf_tracker_get_state(const mf_tracker *tracker, mf_tracker_state *out_state);

/* Sets the cross-frame state of a tracker created on the same body with the
 * same options as the one state came from: the next mf_tracker_track_frame
 * then gives what that tracker's next call gave. MF_ERROR_INVALID with
 * re-anchoring (its reference body is not part of the state). */
MF_API
mf_status mf_tracker_set_state(mf_tracker *tracker, const mf_tracker_state *state, mf_error *err);

/* Position errors of one tracked frame against the truth, in mesh units. */
typedef struct mf_joint_error {
    double joints[MF_JOINT_COUNT];
    double ends[MF_END_COUNT]; /* NaN where either side has no such end */
} mf_joint_error;

/* Compares a tracked motion with ground truth: tracked frame i is matched
 * with truth frame tracked->frames[i].index * truth_step (e.g. truth_step 3
 * when every 3rd frame was tracked and indices count the tracked frames).
 * out_errors: tracked->frame_count entries. Fails with MF_ERROR_INVALID when
 * a matched truth frame does not exist. */
MF_API
mf_status mf_motion_compare_joints(const mf_motion *tracked, const mf_motion *truth,
                                   size_t truth_step, mf_joint_error *out_errors, mf_error *err);

/* Mean and maximum errors over frames [first, count). */
typedef struct mf_joint_error_summary {
    size_t frame_count;
    double joint_mean[MF_JOINT_COUNT], joint_max[MF_JOINT_COUNT];
    double end_mean[MF_END_COUNT], end_max[MF_END_COUNT]; /* NaN without data */
    double mean, max;         /* over every joint of every frame summarised */
    int max_joint;            /* the joint with that max (the first in order on a tie; 0 when all are 0) */
    double end_mean_all, end_max_all; /* over every end present */
} mf_joint_error_summary;

/* Summarises per-frame errors (e.g. first = 1 leaves out the reference frame). */
MF_API
void mf_joint_error_summarize(const mf_joint_error *errors, size_t count, size_t first,
                              mf_joint_error_summary *out_summary);

/* ======================================================================
 * Interpolation (binding.c, timing.c, interpolate.c)
 * ==================================================================== */

/* The output rate, as an exact ratio: output frame k lies at input time
 * k * step_num / step_den, in input frames (frame i of the input at time i).
 * --factor K is 1/K; --fps-in A --fps-out B is A/B. ("Timing" is the
 * pacing of the mid-frames between two inputs, mf_interp_timing.) */
typedef struct mf_rate {
    uint64_t step_num; /* > 0, at most 2^31 */
    uint64_t step_den; /* > 0, at most 2^31 */
} mf_rate;

/* The rate of K output frames per input frame (K - 1 mid-frames per pair).
 * factor: >= 1. */
MF_API
void mf_rate_from_factor(uint32_t factor, mf_rate *out_rate);

/* The rate of any frame-rate ratio (e.g. 25 -> 60), exact to 1e-6 fps.
 * fps_in, fps_out: in (0, 1000]; MF_ERROR_INVALID otherwise. */
MF_API
mf_status mf_rate_from_fps(double fps_in, double fps_out, mf_rate *out_rate, mf_error *err);

/* Number of output frames for input_count inputs: the output starts at the
 * first input frame and ends at the last one (0 inputs give 0). */
MF_API
uint64_t mf_rate_output_count(const mf_rate *rate, uint64_t input_count);

/* Where output frame k lies: between inputs *out_input and *out_input + 1, at
 * fraction *out_fraction in [0, 1); *out_is_input is non-zero (and the
 * fraction exactly 0) when k falls exactly on input frame *out_input.
 * Any pointer may be NULL. */
MF_API
void mf_rate_locate(const mf_rate *rate, uint64_t output_index, uint64_t *out_input,
                    double *out_fraction, int *out_is_input);

/* How each vertex of a mesh follows the body: the segment of its nearest
 * reference point and, near a joint, the adjacent segment (parent or child)
 * whose motion it blends in. Arrays are owned by the binding. */
typedef struct mf_binding {
    uint32_t vertex_count;
    uint8_t *segments;       /* segment of the nearest reference point */
    uint8_t *partners;       /* adjacent segment blended in; == segments[v] where none */
    float *partner_weights;  /* weight of the partner in [0, 0.5]; 0 where none */
} mf_binding;

typedef struct mf_binding_options {
    /* Mesh units: vertices closer than this to the boundary between their
     * segment and an adjacent one blend the two motions; 0 = hard assignment
     * (the paper's: every vertex moves with its nearest reference point). */
    double blend_width;
} mf_binding_options;

/* The default binding (what NULL means): hard assignment. */
MF_API
void mf_binding_options_default(mf_binding_options *out_options);

/* Binds every vertex of mesh (frame t1) to the reference body deformed to t1.
 * mesh: not NULL. points: 3 * point_count doubles, the reference points at t1
 * in the mesh's coordinates. labels: point_count segment indices (0..9).
 * point_count: >= 1 (MF_ERROR_INVALID otherwise). options: may be NULL.
 * out_binding: receives the binding, owned by the caller (mf_binding_free). */
MF_API
mf_status mf_binding_compute(const mf_mesh *mesh, const double *points, const uint8_t *labels,
                             size_t point_count, const mf_binding_options *options,
                             mf_binding **out_binding, mf_error *err);

/* Frees a binding. binding: may be NULL. */
MF_API
void mf_binding_free(mf_binding *binding);

typedef enum mf_interp_mode {
    MF_INTERP_RIGID = 0, /* per segment: slerp of the rotation, joints from the parent chain */
    MF_INTERP_LINEAR     /* the paper's Eq. 3: (1 - s) x1 + s x2 */
} mf_interp_mode;

typedef enum mf_interp_timing {
    MF_INTERP_TIMING_SMOOTH = 0, /* Catmull-Rom through the poses of the inputs around the pair (default) */
    MF_INTERP_TIMING_CONSTANT    /* constant angular speed from t1 to t2 */
} mf_interp_timing;

typedef struct mf_interpolate_options {
    mf_interp_mode mode;
    mf_interp_timing timing; /* MF_INTERP_RIGID only */
} mf_interpolate_options;

/* The default interpolation (what NULL means): rigid, smooth timing, no
 * neighbouring poses. */
MF_API
void mf_interpolate_options_default(mf_interpolate_options *out_options);

/* The pose at fraction s on the rigid path from pose a to pose b: the torso's
 * rotation slerped and its translation lerped; each limb's (and the head's)
 * change of rotation split into a swing of its bone and a twist about it,
 * each slerped, so the bone sweeps the great circle between its two
 * directions; forward kinematics (mf_pose_apply_rig) then places every joint
 * from its parent. rest: the frame-0 rig (for the bone directions).
 * a, b, out: not NULL (out may alias either). fraction: in [0, 1]. */
MF_API
void mf_pose_interpolate(const mf_rig *rest, const mf_pose *a, const mf_pose *b, double fraction,
                         mf_pose *out);

/* mf_pose_interpolate along a path that also follows the motion's changes of
 * speed and direction: per segment, the rotations of the inputs around the
 * pair, relative to a's (limbs: split into swing and twist about the bone),
 * are joined by a uniform Catmull-Rom spline in rotation-vector space, and
 * the torso's translation by the same spline; the pose is a at 0 and b at 1.
 * before, after: the inputs' poses before a and after b, or NULL (that side
 * keeps the pair's own speed; both NULL: the same path as
 * mf_pose_interpolate). Other arguments as for mf_pose_interpolate. */
MF_API
void mf_pose_interpolate_smooth(const mf_rig *rest, const mf_pose *before, const mf_pose *a, const mf_pose *b,
                                const mf_pose *after, double fraction, mf_pose *out);

/* Positions of mesh t1's vertices at fraction s between frames t1 and t2:
 * each vertex moves with its segment's motion T(t2) o T(t1)^-1 (poses as
 * body.c defines them), either along the rigid arc (with the smooth timing:
 * mf_pose_interpolate_smooth's through pose_before and pose_after) or along
 * the chord.
 * mesh_t1, binding (computed on mesh_t1), rest, pose_t1, pose_t2: not NULL.
 * pose_before, pose_after: the poses of the inputs before t1 and after t2,
 * or NULL where the sequence has none (its first and last pair: that side
 * keeps the pair's own speed); read by the smooth timing only.
 * fraction: in [0, 1]. options: may be NULL.
 * out_positions: 3 * vertex_count floats, written. */
MF_API
void mf_interpolate_positions(const mf_mesh *mesh_t1, const mf_binding *binding, const mf_rig *rest,
                              const mf_pose *pose_before, const mf_pose *pose_t1, const mf_pose *pose_t2,
                              const mf_pose *pose_after, double fraction, const mf_interpolate_options *options,
                              float *out_positions);

/* mf_interpolate_positions plus the fraction s of a non-rigid correction
 * (an mf_refinement's displacements): a vertex adds s R(s) R(1)^-1 d, R(s)
 * being the rotation its (blended) motion has reached at s, so the offset
 * turns with the limb along the rigid arc (MF_INTERP_LINEAR adds s d: the
 * chord to the corrected end point). At s = 1 the vertex lands on x2 + d.
 * displacements: 3 * vertex_count floats, world offsets at t2 in mesh units,
 * or NULL (none: the same as mf_interpolate_positions). Other arguments as
 * for mf_interpolate_positions. */
MF_API
void mf_interpolate_positions_refined(const mf_mesh *mesh_t1, const mf_binding *binding, const mf_rig *rest,
                                      const mf_pose *pose_before, const mf_pose *pose_t1, const mf_pose *pose_t2,
                                      const mf_pose *pose_after, double fraction,
                                      const mf_interpolate_options *options, const float *displacements,
                                      float *out_positions);

/* ----------------------------------------------------------------------
 * Non-rigid endpoint refinement (refine.c) -- interpolation stage
 *
 * The articulated motion moves mesh t1 onto mesh t2 only as far as ten
 * rigid segments can (clothing, skin and breathing are not rigid). The
 * refinement measures what is left: each moved vertex is matched with its
 * closest point on mesh t2; matches too far away or facing another way are
 * rejected; the field of offsets is filled in over rejected vertices from
 * their neighbours and smoothed over mesh t1's edges; match and smooth
 * repeat a few times from the corrected positions. Adding the fraction s of
 * the field at mid-frame fraction s (mf_interpolate_positions_refined) puts
 * the mid-frame at s = 1 on mesh t2, so the switch to the real t2 does not
 * pop. The same matches give the colour of mesh t2 under every vertex, for
 * blending colours towards t2 (mf_refine_blend_colors).
 * ---------------------------------------------------------------------- */

struct mf_surface_index; /* spatial.c's nearest-surface index, declared below */

typedef struct mf_refine_options {
    double max_distance;   /* a match farther than this is an outlier, in units of the scale
                            * argument (the voxel size in a run); >= 0 */
    double min_normal_dot; /* a match whose t2 triangle normal has a cosine below this with the
                            * moved vertex's normal (at the articulated pose, before any
                            * correction) is rejected; <= -1: no normal test */
    int smoothing_passes;  /* Laplacian passes over the field per round; 0 = none */
    int iterations;        /* match-and-smooth rounds (the first searches mesh t2, the others
                            * re-project onto the triangle matched first); >= 1 */
    int no_displacement;   /* non-zero: match for colours only; the field stays zero */
    int no_colors;         /* non-zero: no target colours */
} mf_refine_options;

/* The default refinement (what NULL means). */
MF_API
void mf_refine_options_default(mf_refine_options *out_options);

/* A correction of mesh t1 moved to t2, one entry per vertex of mesh t1. */
typedef struct mf_refinement {
    uint32_t vertex_count;
    float *displacements;   /* 3 * vertex_count: offsets at t2, world axes, mesh units */
    uint8_t *target_colors; /* 3 * vertex_count rgb of mesh t2 at each vertex's last match
                             * (barycentric), mesh t1's own colour where it was rejected;
                             * NULL when either mesh has no colours or options->no_colors */
    uint32_t matched;       /* vertices whose last match passed both tests */
    double first_distance;  /* mean distance to mesh t2 of the vertices matched in the first
                             * round (before any correction), mesh units; 0 when none */
    double last_distance;   /* the same in the last round (after the earlier rounds' corrections) */
} mf_refinement;

/* Computes the correction of mesh t1, moved to t2 by the articulated
 * motion, towards mesh t2. Deterministic and independent of the thread
 * count (matches run in parallel, each vertex on its own; the smoothing is
 * Jacobi, in vertex order).
 * mesh_t1: its triangles give the adjacency and normals, its colours the
 * fallback colour. moved: 3 * mesh_t1->vertex_count floats, mesh t1's
 * vertices at s = 1 (mf_interpolate_positions at fraction 1).
 * mesh_t2, index_t2: mesh t2 and mf_surface_index_build of it.
 * scale: > 0, the unit of options->max_distance (mesh units per voxel).
 * options: may be NULL. out_refinement: owned by the caller
 * (mf_refinement_free); MF_ERROR_INVALID for indices out of range. */
MF_API
mf_status mf_refine_compute(const mf_mesh *mesh_t1, const float *moved, const mf_mesh *mesh_t2,
                            const struct mf_surface_index *index_t2, double scale,
                            const mf_refine_options *options, mf_refinement **out_refinement,
                            mf_error *err);

/* Frees a refinement. refinement: may be NULL. */
MF_API
void mf_refinement_free(mf_refinement *refinement);

/* Colours at fraction s: (1 - s) mesh t1's colour + s the target colour,
 * rounded to the nearest integer. mesh_t1: with colours. refinement: from
 * mesh_t1, with target_colors. fraction: in [0, 1].
 * out_colors: 3 * vertex_count bytes, written. */
MF_API
void mf_refine_blend_colors(const mf_mesh *mesh_t1, const mf_refinement *refinement, double fraction,
                            uint8_t *out_colors);

/* ======================================================================
 * Surface index and metrics (spatial.c, surface_compare.c)
 * ==================================================================== */

/* A bounding-volume hierarchy over a mesh's triangles answering exact
 * nearest-surface queries. It copies the geometry (the mesh may be freed
 * afterwards) and is read-only once built: queries may run in parallel. */
typedef struct mf_surface_index mf_surface_index;

/* The nearest point on an indexed surface. */
typedef struct mf_surface_hit {
    double point[3];       /* closest point on the surface */
    double distance;       /* Euclidean distance from the query point to it */
    double barycentric[3]; /* weights of the triangle's three vertices */
    uint32_t triangle;     /* triangle index in the mesh (lowest index on exact ties) */
} mf_surface_hit;

/* Builds the index of a mesh's triangles.
 * mesh: not NULL; MF_ERROR_INVALID for indices out of range, coordinates
 * that are not finite, or no triangle of non-zero area.
 * out_index: owned by the caller (mf_surface_index_free). */
MF_API
mf_status mf_surface_index_build(const mf_mesh *mesh, mf_surface_index **out_index, mf_error *err);

/* Frees an index. index: may be NULL. */
MF_API
void mf_surface_index_free(mf_surface_index *index);

/* Finds the exact nearest point of the surface to point, the same as a
 * brute-force search over every triangle with mf_triangle_closest_point.
 * max_distance: only points closer than this count (INFINITY: no limit).
 * Returns 1 and fills out_hit when found, 0 when nothing lies within
 * max_distance (or point is not finite). */
MF_API
int mf_surface_index_nearest(const mf_surface_index *index, const double point[3], double max_distance,
                             mf_surface_hit *out_hit);

/* The closest point to point on one triangle of the indexed mesh: the
 * same as mf_triangle_closest_point on its corners (out_hit->triangle is
 * triangle), from the index's copy, so without the mesh.
 * triangle: below the mesh's triangle count. */
MF_API
void mf_surface_index_project(const mf_surface_index *index, uint32_t triangle, const double point[3],
                              mf_surface_hit *out_hit);

/* The unit normal of one triangle of the indexed mesh, (b - a) x (c - a)
 * normalised. Returns 1, or 0 with out_normal zero for a sliver (an angle
 * so small that the direction is not reliable: sin^2 below 1e-10).
 * triangle: below the mesh's triangle count. */
MF_API
int mf_surface_index_triangle_normal(const mf_surface_index *index, uint32_t triangle, double out_normal[3]);

/* Options of the surface comparison. Start from mf_metrics_options_default:
 * every field is read as given, so a zero-initialised struct (0 samples) is
 * rejected with MF_ERROR_INVALID. A NULL options pointer means the defaults. */
typedef struct mf_metrics_options {
    uint32_t samples; /* points drawn on each surface, >= 1; default 20000 */
    uint64_t seed;    /* sampling seed (0 is a seed like any other); default 0 */
} mf_metrics_options;

/* Fills options with the defaults (the values above). options: not NULL. */
MF_API
void mf_metrics_options_default(mf_metrics_options *options);

/* Distances from the samples on one surface to the other surface. */
typedef struct mf_directed_distance {
    double mean; /* mean point-to-surface distance */
    double p95;  /* 95th percentile, nearest rank: the ceil(0.95 n)-th smallest */
    double max;  /* largest sampled distance */
} mf_directed_distance;

/* Symmetric surface distances between meshes a and b, in mesh units. */
typedef struct mf_surface_distance {
    double chamfer;       /* (a_to_b.mean + b_to_a.mean) / 2 */
    double hausdorff95;   /* max(a_to_b.p95, b_to_a.p95) */
    mf_directed_distance a_to_b; /* samples on a, nearest points on b's triangles */
    mf_directed_distance b_to_a;
    uint32_t samples;     /* samples drawn on each surface */
} mf_surface_distance;

/* Compares two indexed surfaces (see mf_surface_compare). The per-sample
 * queries run in parallel; sums are taken in sample order afterwards, so
 * the result does not depend on the thread count. a, b: not NULL. */
MF_API
mf_status mf_surface_compare_indexed(const mf_surface_index *a, const mf_surface_index *b,
                                     const mf_metrics_options *options, mf_surface_distance *out,
                                     mf_error *err);

/* Symmetric Chamfer and 95th-percentile Hausdorff distances between two
 * meshes: area-weighted samples on each surface take their exact distance
 * to the nearest point of the other surface's triangles (point-to-surface,
 * so identical surfaces score 0). a, b: not NULL, with non-zero area.
 * options: may be NULL. Samples on a use options->seed, samples on b a
 * seed derived from it. */
MF_API
mf_status mf_surface_compare(const mf_mesh *a, const mf_mesh *b, const mf_metrics_options *options,
                             mf_surface_distance *out, mf_error *err);

/* The nearest-rank percentile of count values (base/stats.c): reorders
 * values in place (a selection) and returns the one of rank ceil(fraction * count)
 * (1-based; the smallest when that is 0), as the figures of midframe eval
 * use it (fraction 0.95). values: count >= 1 finite numbers. fraction: in [0, 1]. */
MF_API
double mf_percentile(double *values, size_t count, double fraction);

/* ======================================================================
 * The streaming driver (sequence.c)
 * ==================================================================== */

/* The stages of one input frame, as timed in mf_sequence_progress. */
typedef enum mf_sequence_stage {
    MF_STAGE_READ = 0,    /* reading the mesh file */
    MF_STAGE_VOXELIZE,
    MF_STAGE_DISTANCE,
    MF_STAGE_TRACK,       /* includes building the reference body on frame 0 */
    MF_STAGE_BIND,        /* deforming the reference and binding the vertices */
    MF_STAGE_REFINE,      /* the pair's endpoint refinement and colour matches (refine.c) */
    MF_STAGE_INTERPOLATE,
    MF_STAGE_WRITE,       /* writing the output frames of the pair */
    MF_STAGE_COUNT
} mf_sequence_stage;

/* Name of a stage ("read", "voxelize", ...). */
MF_API
const char *mf_sequence_stage_name(mf_sequence_stage stage);

/* What the driver reports after each input frame. Nothing is owned. */
typedef struct mf_sequence_progress {
    size_t inputs_done;              /* input frames finished (tracked, their outputs written) */
    size_t input_count;
    uint64_t outputs_written;        /* output frames written so far */
    uint64_t output_count;
    const char *path;                /* the input frame just finished */
    const mf_motion_frame *frame;    /* its tracked pose and diagnostics */
    double stage_ms[MF_STAGE_COUNT]; /* time this frame spent in each stage */
    /* With options->measure_endpoints, for the pair that ends at this frame
     * (NaN otherwise, and for frame 0): Chamfer distance (mf_surface_compare,
     * 20,000 samples) between mesh t2 and mesh t1 moved to t2 (s = 1) by the
     * articulated motion alone, and with the refinement added. */
    double endpoint_chamfer_before;
    double endpoint_chamfer_after;
} mf_sequence_progress;

/* Called after each input frame; a non-zero return stops the run with
 * MF_ERROR_INTERRUPTED (files already written stay, all complete). */
typedef int (*mf_sequence_progress_fn)(void *user, const mf_sequence_progress *progress);

/* Polled often (between the frames of the bounds pass, between the stages of
 * each frame and before each output frame): a non-zero return stops the run
 * soon with MF_ERROR_INTERRUPTED, as a progress return does. Must be cheap;
 * e.g. it reads a flag that a signal handler sets. */
typedef int (*mf_sequence_cancel_fn)(void *user);

typedef enum mf_refine_mode {
    MF_REFINE_ON = 0,      /* non-rigid endpoint refinement (refine.c) */
    MF_REFINE_OFF          /* articulated motion only (the paper's) */
} mf_refine_mode;

typedef enum mf_color_mode {
    MF_COLOR_BLEND = 0,    /* blended by s towards mesh t2's colour under each vertex */
    MF_COLOR_KEEP          /* mid-frames carry mesh t1's colours (the paper's) */
} mf_color_mode;

/* Options of a whole run: start from mf_sequence_options_default. */
typedef struct mf_sequence_options {
    mf_grid_options grid;            /* the lattice and windows fitted to the frames' bounds */
    mf_voxelize_options voxelize;
    mf_distance_metric metric;
    mf_track_options track;
    mf_rate rate;                    /* output frame k at input time k * rate */
    double fps_in;                   /* input frame rate, for motion.json; > 0 */
    mf_interpolate_options interpolate;
    double blend_voxels;             /* joint blend width in voxels; 0 = hard assignment (the paper's) */
    mf_refine_mode refine_mode;      /* the endpoint refinement on or off */
    mf_refine_options refine_options; /* max_distance in voxels */
    mf_color_mode color;
    int measure_endpoints;           /* non-zero: score every pair's s = 1 mesh against t2 (slower) */
    mf_mesh_format format;           /* output frames; AUTO = binary PLY */
    int force;                       /* non-zero: replace an earlier run in output_dir */
    int resume;                      /* non-zero: continue the interrupted run in output_dir (same
                                      * inputs and options) from its checkpoint; excludes force */
    int checkpoint_every;            /* write the resume checkpoint after every this many inputs;
                                      * 0 = never (a resume then starts over), >= 0 */
    int max_output_frames;           /* the most output frames a run may plan, >= 1 */
    const char *rig_name;            /* the rig's and labels' files, named in messages; may be NULL */
    const char *labels_name;
    mf_sequence_progress_fn progress; /* may be NULL */
    void *progress_user;
    mf_sequence_cancel_fn cancel;    /* may be NULL */
    void *cancel_user;
} mf_sequence_options;

/* The default run (what NULL means): every stage's defaults, 3 output
 * frames per input frame, binary PLY, no callbacks. */
MF_API
void mf_sequence_options_default(mf_sequence_options *out_options);

/* Switches options to the paper's method: mf_track_options_paper, linear
 * interpolation at constant speed, hard assignment, no refinement, mesh t1's
 * colours. The other fields keep their values. */
MF_API
void mf_sequence_options_paper(mf_sequence_options *options);

/* Checks a run's options before any frame is read (mf_sequence_run checks
 * them the same way): mf_grid_options_check, mf_track_options_check, the
 * rate, fps_in, blend_voxels, and that input_count inputs at options->rate
 * plan at most max_output_frames output frames (MF_ERROR_LIMIT with the
 * count). Messages name the fields in backquotes (`max_output_frames`).
 * options: may be NULL (the defaults). */
MF_API
mf_status mf_sequence_options_check(const mf_sequence_options *options, size_t input_count, mf_error *err);

/* What a run did. */
typedef struct mf_sequence_summary {
    size_t input_count;
    uint64_t output_count;
    mf_sequence_grid grid;           /* the lattice, frame 0's window and the far frames found */
    size_t reference_points;         /* occupied voxels of frame 0 */
    double stage_ms[MF_STAGE_COUNT]; /* totals over the run */
    double total_ms;                 /* wall clock, including the bounds pass */
    int failed_writing;              /* non-zero when the run failed writing an output */
    size_t resumed_inputs;           /* a resumed run: the inputs its checkpoint covered (0: none,
                                      * the run started from the first input) */
    /* Means over the pairs of mf_sequence_progress's figures (NaN unless measured). */
    double endpoint_chamfer_before;
    double endpoint_chamfer_after;
} mf_sequence_summary;

/* Name of output frame `index` in format (AUTO = PLY): "frame_000012.ply".
 * Returns the length snprintf would write; out: size bytes. */
MF_API
int mf_sequence_frame_name(uint64_t index, mf_mesh_format format, char *out, size_t size);

/* Checks that a run may write into output_dir: MF_ERROR_INVALID when the
 * folder holds one of the inputs (or is not a folder); MF_ERROR_IO when a
 * run's writer is alive there (on this host), or, with force 0, when it
 * already holds a run marker, output frames or motion.json (the message says
 * whether that run is complete or interrupted). A missing folder passes.
 * force: non-zero for a run that replaces or resumes the folder's run.
 * inputs: input_count paths. */
MF_API
mf_status mf_sequence_check_output(const char *output_dir, const char *const *inputs, size_t input_count,
                                   int force, mf_error *err);

/* The whole job of `midframe run`, streaming: a first pass reads every
 * frame's bounds to fit the lattice (mf_grid_fit_frames); then, frame by frame:
 * read -> window (mf_grid_window) -> voxelize -> distance -> track -> bind -> refine -> interpolate -> write, holding only
 * the previous and the current frame. Writes output_dir/frame_NNNNNN.<ext>
 * (frames at input times are the input meshes themselves; mid-frames keep the
 * earlier input's triangles, move by the tracked motion plus the fraction s
 * of the pair's endpoint refinement unless options->refine_mode is off, and carry
 * the earlier input's colours, blended by s towards the later input's under
 * each vertex unless options->color is MF_COLOR_KEEP) and output_dir/motion.json
 * (midframe-motion/1, one record per input frame), every file atomically.
 * output_dir/rig.json holds rest, the rig the run used (left as it is when it
 * already reads as rest: it may be the rig file given), written after the run
 * marker; a fresh run removes an earlier run's rig.png (the preview of an
 * automatic rig, which the caller draws). Before the first write, the plan (input 0 written in options->format times
 * the output count) is checked against the output file system's free space
 * (MF_ERROR_IO with both figures, summary.failed_writing set).
 * The bounds pass reads every frame first, so an unreadable frame or one
 * in other units (mf_grid_fit_frames) stops the run, named, before anything
 * is written; a frame far from its neighbours does not, and is listed in
 * out_summary->grid.far_frames. A run that fails or is stopped later leaves
 * output frames 0 .. out_summary->output_count - 1, each complete, and no
 * motion.json: motion.json is written last and marks a complete run, and its
 * records carry no wall-clock times (ms null), so equal inputs and options
 * give equal bytes. Before the first frame the run marker
 * output_dir/.midframe-run.json (identity, writer, state) is written and an
 * earlier run's files (motion.json, frames, checkpoint, rig.png; the temporaries of
 * writers that are gone) are removed: the folder never mixes two runs, even
 * when the process is killed. Every options->checkpoint_every inputs the
 * state to resume from goes to output_dir/.midframe-checkpoint; with
 * options->resume the run continues the folder's interrupted run from it
 * (MF_ERROR_INVALID, naming what differs, when the inputs or options differ
 * from the marker's; when the run there is complete or there is no marker),
 * and writes what an uninterrupted run writes, byte for byte.
 * inputs: input_count >= 1 mesh paths in time order. rest: frame 0's rig.
 * labels: label_count = frame 0's vertex count segment indices, or NULL to
 * segment frame 0 from the rig. output_dir: created when missing (its parent
 * must exist); MF_ERROR_INVALID when it holds one of the inputs, and
 * MF_ERROR_IO when it already holds a run unless options->force or resume.
 * options: may be NULL. out_summary: may be NULL. */
MF_API
mf_status mf_sequence_run(const char *const *inputs, size_t input_count, const mf_rig *rest,
                          const uint8_t *labels, size_t label_count, const char *output_dir,
                          const mf_sequence_options *options, mf_sequence_summary *out_summary,
                          mf_error *err);

#ifdef __cplusplus
}
#endif

#endif /* MIDFRAME_H */
