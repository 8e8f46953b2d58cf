/*
 * midframe: frame rate up-conversion of time-varying meshes (TVM) by tracking
 * an articulated 10-segment human model through the sequence.
 *
 * Method: Xu, Yamasaki and Aizawa, "Frame Rate Up-conversion in Time-Varying
 * Mesh by Motion Information" (University of Tokyo), with the extensions
 * described in README.md.
 *
 * This is the only public header. It is ordered like the data flow:
 *   errors -> meshes and their files -> grid -> voxelization -> distance field
 *   -> human model, rig and motion files -> synthetic sequences -> tracking
 *   -> interpolation -> metrics -> rendering -> the streaming driver.
 *
 * Conventions
 * - Every function that can fail returns mf_status (MF_OK = 0) and, when the
 *   caller passes a non-NULL mf_error, a message naming the file and the
 *   place (line or byte offset). Programmer errors are assert()s.
 * - A function that creates an object returns it through out_* and the
 *   caller owns it and frees it with the matching mf_*_free (NULL is fine).
 * - A zero-initialised options struct means the defaults; a NULL options
 *   pointer means the same.
 * - Meshes are in their own units; volumes in voxel units, where voxel
 *   (i, j, k) has its centre at the integer coordinates (i, j, k). Only
 *   mf_grid converts between the two.
 * - Segment order everywhere: 0 torso, 1 head, 2 left_upper_arm,
 *   3 left_forearm, 4 right_upper_arm, 5 right_forearm, 6 left_thigh,
 *   7 left_shin, 8 right_thigh, 9 right_shin ("left" = the subject's left).
 * - Results never depend on the number of OpenMP threads.
 */
#ifndef MIDFRAME_H
#define MIDFRAME_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define MF_VERSION_MAJOR 0
#define MF_VERSION_MINOR 1
#define MF_VERSION_PATCH 0
#define MF_VERSION_STRING "0.1.0"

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
const char *mf_status_string(mf_status status);

/* Returns the library version, e.g. "0.1.0". */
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
mf_status mf_mesh_create(uint32_t vertex_count, uint32_t triangle_count, int with_colors,
                         mf_mesh **out_mesh, mf_error *err);

/* Makes a deep copy of a mesh.
 * mesh: not NULL. out_copy: receives the copy, owned by the caller. */
mf_status mf_mesh_copy(const mf_mesh *mesh, mf_mesh **out_copy, mf_error *err);

/* Frees a mesh and its arrays. mesh: may be NULL. */
void mf_mesh_free(mf_mesh *mesh);

/* Computes the axis-aligned bounding box of the vertices.
 * mesh: not NULL; with no vertices, min = +inf and max = -inf. */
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

/* Computes edge statistics. mesh: not NULL, indices in range. */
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
mf_mesh_format mf_mesh_format_from_path(const char *path);

/* Returns a short constant name: "ply binary_little_endian", "obj", ... */
const char *mf_mesh_format_name(mf_mesh_format format);

/* Reads a mesh file. Polygons are fan-triangulated.
 * path: not NULL. out_mesh: receives the mesh, owned by the caller.
 * out_format: may be NULL; receives the format actually found. */
mf_status mf_mesh_read(const char *path, mf_mesh **out_mesh, mf_mesh_format *out_format,
                       mf_error *err);

/* Reads a mesh from memory, as mf_mesh_read does from a file.
 * data: size bytes, not NUL-terminated necessarily. format: AUTO sniffs the content.
 * name: used in error messages only. */
mf_status mf_mesh_read_memory(const void *data, size_t size, mf_mesh_format format,
                              const char *name, mf_mesh **out_mesh, mf_mesh_format *out_format,
                              mf_error *err);

typedef struct mf_mesh_write_options {
    mf_mesh_format format; /* AUTO: from the extension (.ply writes binary little-endian) */
} mf_mesh_write_options;

/* Writes a mesh to a temporary file beside path and renames it into place,
 * so no half-written file ever carries the final name.
 * mesh: not NULL. options: may be NULL. */
mf_status mf_mesh_write(const char *path, const mf_mesh *mesh,
                        const mf_mesh_write_options *options, mf_error *err);

/* ======================================================================
 * The sequence grid (grid.c)
 * ==================================================================== */

/* A regular grid of cubic voxels. Voxel (i, j, k) covers
 * [origin + i*s, origin + (i+1)*s) per axis and its centre, origin + (i+0.5)*s,
 * is at voxel coordinates (i, j, k). Linear index: i + dims[0]*(j + dims[1]*k). */
typedef struct mf_grid {
    double origin[3];
    double voxel_size;
    int32_t dims[3];
} mf_grid;

typedef struct mf_grid_options {
    int resolution;      /* voxels along the longest side of the padded box; 0 = 128 */
    double voxel_size;   /* > 0: use this size (mesh units) instead of resolution */
    int margin;          /* empty voxels added on every side; 0 = 8, negative = none */
    double max_memory;   /* bytes a frame's volumes may take; 0 = half the machine's RAM */
} mf_grid_options;

/* Fits a grid around a bounding box (e.g. the union of a sequence's boxes).
 * bounds_min/max: finite, min <= max. options: may be NULL. */
mf_status mf_grid_fit(const float bounds_min[3], const float bounds_max[3],
                      const mf_grid_options *options, mf_grid *out_grid, mf_error *err);

/* Number of voxels in a grid. */
size_t mf_grid_voxel_count(const mf_grid *grid);

/* World (mesh) coordinates to continuous voxel coordinates. */
void mf_grid_world_to_voxel(const mf_grid *grid, const double world[3], double out_voxel[3]);

/* Continuous voxel coordinates to world (mesh) coordinates. */
void mf_grid_voxel_to_world(const mf_grid *grid, const double voxel[3], double out_world[3]);

/* ======================================================================
 * Voxelization by parity counting (voxelize.c)
 * ==================================================================== */

typedef struct mf_voxelize_options {
    int directions;      /* ray directions voted over: 0 = 3 (the axes) */
    int no_surface;      /* non-zero: do not add the voxels that triangles pass through */
} mf_voxelize_options;

/* A voxelized frame. Arrays are owned by the volume. */
typedef struct mf_volume {
    mf_grid grid;
    uint8_t *occupancy;     /* one byte per voxel (linear index): 1 occupied, 0 empty */
    uint32_t *occupied;     /* linear indices of the occupied voxels, ascending */
    size_t occupied_count;
    uint32_t *surface;      /* occupied voxels with an empty 6-neighbour (or on the grid border), ascending */
    size_t surface_count;
} mf_volume;

/* Voxelizes a mesh on a grid: a voxel is inside where the majority of the
 * ray directions cross the surface an odd number of times before reaching it.
 * mesh: not NULL, indices in range. grid: not NULL. options: may be NULL.
 * out_volume: receives the volume, owned by the caller. */
mf_status mf_volume_build(const mf_mesh *mesh, const mf_grid *grid,
                          const mf_voxelize_options *options, mf_volume **out_volume,
                          mf_error *err);

/* Frees a volume. volume: may be NULL. */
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

/* Builds the distance field of a volume in linear time.
 * volume: not NULL. out_field: receives the field, owned by the caller.
 * With no occupied voxel every distance is the saturation value (65535). */
mf_status mf_distance_build(const mf_volume *volume, mf_distance_metric metric,
                            mf_distance_field **out_field, mf_error *err);

/* Frees a distance field. field: may be NULL. */
void mf_distance_free(mf_distance_field *field);

/* L1 distance transform of a raw occupancy grid into a caller buffer.
 * occupancy: dims[0]*dims[1]*dims[2] bytes, non-zero = occupied. out: same count. */
void mf_distance_compute_l1(const uint8_t *occupancy, const int32_t dims[3], uint16_t *out);

/* Exact Euclidean distance transform (Felzenszwalb-Huttenlocher) into a caller buffer.
 * occupancy: as above. out: same count, distances in voxels. */
mf_status mf_distance_compute_euclidean(const uint8_t *occupancy, const int32_t dims[3],
                                        float *out, mf_error *err);

/* Value at the voxel nearest to a voxel-space point; outside the grid: outside_value. */
double mf_distance_sample_nearest(const mf_distance_field *field, const double voxel[3],
                                  double outside_value);

/* Trilinear value at a voxel-space point; outside the grid: outside_value. */
double mf_distance_sample_trilinear(const mf_distance_field *field, const double voxel[3],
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
const char *mf_segment_name(int segment);
const char *mf_joint_name(int joint);
const char *mf_end_name(int end);

/* Index for a name, or -1 when the name is unknown. name: not NULL. */
int mf_segment_from_name(const char *name);
int mf_joint_from_name(const char *name);
int mf_end_from_name(const char *name);

/* Parent segment of a segment (-1 for the torso). */
int mf_segment_parent(int segment);

/* Segment that carries an end (head_top -> head, left_hand -> left_forearm, ...). */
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
void mf_pose_set_identity(mf_pose *pose);

/* Forward kinematics (the paper's Eq. 1): moves a rest-pose point that belongs
 * to a segment. The torso turns about torso_center and translates; each other
 * segment turns about its joint, which its parent carries.
 * rest: the frame-0 rig. pose: not NULL. point/out_point may alias. */
void mf_pose_transform_point(const mf_rig *rest, const mf_pose *pose, int segment,
                             const double point[3], double out_point[3]);

/* The rigid transform of one segment: moved = rotation * point + translation.
 * out_rotation: row-major 3x3. */
void mf_pose_segment_transform(const mf_rig *rest, const mf_pose *pose, int segment,
                               double out_rotation[9], double out_translation[3]);

/* Joints and ends of the posed body (ends only where rest->has_end). */
void mf_pose_apply_rig(const mf_rig *rest, const mf_pose *pose, mf_rig *out_posed);

/* ======================================================================
 * Rig, labels and motion files (rig.c)
 * ==================================================================== */

/* Reads a midframe-rig/1 file. Every joint is required; ends are optional.
 * path: not NULL. out_rig: filled on success. */
mf_status mf_rig_read(const char *path, mf_rig *out_rig, mf_error *err);

/* Writes a midframe-rig/1 file (atomically). */
mf_status mf_rig_write(const char *path, const mf_rig *rig, mf_error *err);

/* Reads a labels file: one segment index (0..9) per line, one line per vertex.
 * out_labels: receives out_count bytes, owned by the caller (free()). */
mf_status mf_labels_read(const char *path, uint8_t **out_labels, size_t *out_count, mf_error *err);

/* Writes a labels file (atomically). labels: count values in 0..9. */
mf_status mf_labels_write(const char *path, const uint8_t *labels, size_t count, mf_error *err);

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
mf_status mf_motion_create(size_t frame_count, mf_motion **out_motion, mf_error *err);

/* Frees a motion. motion: may be NULL. */
void mf_motion_free(mf_motion *motion);

/* Reads a midframe-joints/1 or midframe-motion/1 file. */
mf_status mf_motion_read(const char *path, mf_motion **out_motion, mf_error *err);

/* Writes motion->kind's format (atomically). */
mf_status mf_motion_write(const char *path, const mf_motion *motion, mf_error *err);

/* ======================================================================
 * Synthetic sequences (synth.c)  -- section owned by the synth stage
 * ==================================================================== */

/* ======================================================================
 * First-frame segmentation and tracking (segment.c, track.c)
 * -- section owned by the tracking stage
 * ==================================================================== */

/* ======================================================================
 * Interpolation (interpolate.c) -- section owned by the interpolation stage
 * ==================================================================== */

/* ======================================================================
 * Metrics (metrics.c) -- section owned by the metrics stage
 * ==================================================================== */

/* ======================================================================
 * Rendering (render.c) -- section owned by the render stage
 * ==================================================================== */

/* ======================================================================
 * The streaming driver (sequence.c) -- section owned by the run stage
 * ==================================================================== */

#ifdef __cplusplus
}
#endif

#endif /* MIDFRAME_H */
