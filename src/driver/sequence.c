/* The streaming driver of `midframe run`: the whole method of Xu, Yamasaki
 * and Aizawa, "Frame Rate Up-conversion in Time-Varying Mesh by Motion
 * Information", frame after frame:
 *   read -> voxelize (parity count) -> distance field -> track (section 3)
 *   -> bind + interpolate (section 4; plus the non-rigid endpoint refinement and
 *   colour matching of refine.c, beyond the paper) -> write.
 * A first pass reads only the frames' bounds to fit one lattice of voxels
 * (grid.c); each frame is voxelized in its own window of it. The loop then holds the previous frame (mesh, pose, vertex binding) and the
 * current one, never the sequence, so memory stays bounded however long
 * the sequence is; the tracked motion (about 1 kB a frame) is kept for
 * motion.json. Progress goes to a callback: the library never prints. */
#include <assert.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <time.h>

#include "base/internal.h"
#include "base/mathx.h"
#include "driver/run_folder.h"
#include "io/mesh_formats.h"

#define MOTION_FILE_NAME MF__MOTION_FILE_NAME

static const char *const stage_names[MF_STAGE_COUNT] = {
    "read", "voxelize", "distance", "track", "bind", "refine", "interpolate", "write",
};

const char *mf_sequence_stage_name(mf_sequence_stage stage)
{
    assert(stage >= 0 && stage < MF_STAGE_COUNT);
    return stage_names[stage];
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e3 * (double)ts.tv_sec + 1e-6 * (double)ts.tv_nsec;
}

static const char *format_extension(mf_mesh_format format)
{
    switch (format) {
    case MF_MESH_FORMAT_OBJ: return "obj";
    case MF_MESH_FORMAT_OFF: return "off";
    default: return "ply";
    }
}

int mf_sequence_frame_name(uint64_t index, mf_mesh_format format, char *out, size_t size)
{
    return snprintf(out, size, "frame_%06llu.%s", (unsigned long long)index, format_extension(format));
}

/* ------------------------------------------------------ the output folder */

/* The folder a path lies in, by device and inode. */
static int stat_parent(const char *path, struct stat *out)
{
    const char *slash = strrchr(path, '/');
    if (!slash)
        return stat(".", out);
    if (slash == path)
        return stat("/", out);
    size_t length = (size_t)(slash - path);
    char *dir = malloc(length + 1);
    if (!dir)
        return -1;
    memcpy(dir, path, length);
    dir[length] = '\0';
    int result = stat(dir, out);
    free(dir);
    return result;
}

mf_status mf_sequence_check_output(const char *output_dir, const char *const *inputs, size_t input_count,
                                   int force, mf_error *err)
{
    assert(output_dir && (inputs || input_count == 0));
    struct stat out_info;
    if (stat(output_dir, &out_info) != 0) {
        if (errno == ENOENT)
            return MF_OK;
        return mf__error_set(err, MF_ERROR_IO, "%s: cannot examine the output folder: %s", output_dir,
                             strerror(errno));
    }
    if (!S_ISDIR(out_info.st_mode))
        return mf__error_set(err, MF_ERROR_INVALID, "%s: the output exists and is not a folder", output_dir);
    for (size_t i = 0; i < input_count; i++) {
        struct stat parent;
        if (stat_parent(inputs[i], &parent) == 0 && parent.st_dev == out_info.st_dev &&
            parent.st_ino == out_info.st_ino)
            return mf__error_set(err, MF_ERROR_INVALID,
                                 "%s: the output folder holds the input %s; choose another folder", output_dir,
                                 inputs[i]);
    }
    mf__run_folder folder;
    mf_status status = mf__run_folder_inspect(output_dir, &folder, err);
    if (status != MF_OK)
        return status;
    if (folder.writer_alive)
        return mf__error_set(err, MF_ERROR_IO, "%s: a run (process %ld, state %s) is writing into this folder now",
                             output_dir, folder.writer_pid, folder.state);
    if (force || (!folder.has_marker && !folder.first_output[0]))
        return MF_OK;
    if (folder.has_motion)
        return mf__error_set(err, MF_ERROR_IO, "%s: already holds a complete earlier run (motion.json; --force "
                             "replaces it)", output_dir);
    if (folder.has_marker)
        return mf__error_set(err, MF_ERROR_IO, "%s: already holds an interrupted earlier run (%llu frames, no "
                             "motion.json; --resume continues it, --force replaces it)", output_dir,
                             (unsigned long long)folder.frames);
    return mf__error_set(err, MF_ERROR_IO, "%s: already holds %s from an earlier run of unknown origin (no run "
                         "marker; --force replaces it)", output_dir, folder.first_output);
}

static mf_status make_output_dir(const char *output_dir, mf_error *err)
{
    if (mkdir(output_dir, 0755) == 0 || errno == EEXIST)
        return MF_OK;
    return mf__error_set(err, MF_ERROR_IO, "%s: cannot create the output folder: %s", output_dir,
                         strerror(errno));
}

/* ------------------------------------------------------------ the run */

/* Everything one run holds; released in one place. */
typedef struct run_state {
    const char *const *inputs;
    size_t input_count;
    const mf_rig *rest;
    const uint8_t *labels;
    size_t label_count;
    const char *output_dir;
    mf_sequence_options options;
    double blend_width;        /* mesh units */
    uint64_t output_count;
    uint64_t next_output;      /* the next output frame to write */
    char *path_buffer;
    size_t path_size;

    mf_sequence_grid grid;     /* the lattice; frame i is voxelized in its own window */
    mf_reference_body *body;
    mf_tracker *tracker;
    mf_motion *motion;

    /* The pair waiting for its mid-frames is (previous, current); they are
     * written once the input after it is tracked (incoming), whose pose the
     * smooth timing needs. */
    mf_mesh *previous;         /* the pair's t1, bound to the reference */
    mf_binding *previous_binding;
    mf_mesh *current;          /* the pair's t2, or NULL before the second input */
    mf_mesh *incoming;         /* the input just read and tracked */
    const mf_pose *pose_before; /* the pending pair's neighbouring poses, or NULL (none) */
    const mf_pose *pose_after;
    mf_mesh *midframe;         /* scratch: the previous frame's triangles and colours */
    double *posed_points;      /* scratch: the reference deformed to one frame */
    mf_refinement *refinement; /* the current pair's endpoint correction and colours, or NULL */
    double endpoint_before, endpoint_after; /* the current pair's, NaN unless measured */
    double endpoint_sum_before, endpoint_sum_after;
    size_t endpoint_pairs;

    size_t inputs_done;        /* input frames tracked and reported */
    size_t first_input;        /* where run_frames starts: 0, or after a checkpoint */
    int wrote_rig;             /* OUT/rig.json is this run's (not the rig file it was given) */
    char *identity;            /* the run's identity (run_folder.c), in its marker */
    uint64_t identity_hash;
    mf_sequence_summary summary;
    double stage_ms[MF_STAGE_COUNT]; /* this input frame */
} run_state;

static void run_release(run_state *run)
{
    mf_reference_free(run->body);
    mf_tracker_free(run->tracker);
    mf_motion_free(run->motion);
    mf_mesh_free(run->previous);
    mf_binding_free(run->previous_binding);
    mf_mesh_free(run->current);
    mf_mesh_free(run->incoming);
    mf_mesh_free(run->midframe);
    mf_refinement_free(run->refinement);
    free(run->posed_points);
    free(run->path_buffer);
    free(run->identity);
}

/* Puts "path: " before a message that does not name the file yet. */
static mf_status blame_file(mf_status status, const char *path, mf_error *err)
{
    if (status == MF_OK || !err || strstr(err->message, path))
        return status;
    char message[MF_ERROR_MESSAGE_SIZE];
    snprintf(message, sizeof message, "%s", err->message);
    return mf__error_set(err, status, "%s: %s", path, message);
}

void mf_sequence_options_default(mf_sequence_options *out_options)
{
    memset(out_options, 0, sizeof *out_options);
    mf_grid_options_default(&out_options->grid);
    mf_voxelize_options_default(&out_options->voxelize);
    out_options->metric = MF_DISTANCE_L1;
    mf_track_options_default(&out_options->track);
    mf_rate_from_factor(3, &out_options->rate);
    out_options->fps_in = 8.0;
    mf_interpolate_options_default(&out_options->interpolate);
    out_options->blend_voxels = 1.5;
    out_options->refine_mode = MF_REFINE_ON;
    mf_refine_options_default(&out_options->refine_options);
    out_options->color = MF_COLOR_BLEND;
    out_options->format = MF_MESH_FORMAT_PLY;
    out_options->checkpoint_every = 8;
    out_options->max_output_frames = 1000000; /* 4.6 hours at 60 fps; about 100 GB of 100 kB frames */
}

void mf_sequence_options_paper(mf_sequence_options *options)
{
    mf_track_options_paper(&options->track);
    options->interpolate.mode = MF_INTERP_LINEAR;
    options->interpolate.timing = MF_INTERP_TIMING_CONSTANT;
    options->blend_voxels = 0;
    options->refine_mode = MF_REFINE_OFF;
    options->color = MF_COLOR_KEEP;
}

mf_status mf_sequence_options_check(const mf_sequence_options *options, size_t input_count, mf_error *err)
{
    mf_sequence_options defaults;
    if (!options) {
        mf_sequence_options_default(&defaults);
        options = &defaults;
    }
    const mf_sequence_options *o = options;
    if (o->rate.step_num == 0 || o->rate.step_den == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "the output `rate` %llu/%llu is not a positive ratio",
                             (unsigned long long)o->rate.step_num, (unsigned long long)o->rate.step_den);
    if (!(o->fps_in > 0 && isfinite(o->fps_in)))
        return mf__error_set(err, MF_ERROR_INVALID, "an input frame rate `fps_in` of %g (it must be > 0)",
                             o->fps_in);
    if (!(o->blend_voxels >= 0 && isfinite(o->blend_voxels)))
        return mf__error_set(err, MF_ERROR_INVALID, "`blend_voxels` %g must be a number of voxels >= 0",
                             o->blend_voxels);
    if (o->checkpoint_every < 0)
        return mf__error_set(err, MF_ERROR_INVALID, "a checkpoint every %d inputs (`checkpoint_every` must be >= 0)",
                             o->checkpoint_every);
    if (o->resume && o->force)
        return mf__error_set(err, MF_ERROR_INVALID, "`resume` and `force` exclude each other");
    if (o->resume && o->track.reanchor)
        return mf__error_set(err, MF_ERROR_INVALID, "a re-anchoring run cannot be `resume`d (its reference body, "
                             "rebuilt from every frame so far, is not checkpointed): run it again with `force`");
    if (o->max_output_frames < 1)
        return mf__error_set(err, MF_ERROR_INVALID, "`max_output_frames` %d must be >= 1", o->max_output_frames);
    uint64_t count = mf_rate_output_count(&o->rate, input_count);
    if (count > (uint64_t)o->max_output_frames)
        return mf__error_set(err, MF_ERROR_LIMIT,
                             "%zu input frames at an output `rate` of %llu/%llu input frames plan %llu output "
                             "frames, above `max_output_frames` %d",
                             input_count, (unsigned long long)o->rate.step_num, (unsigned long long)o->rate.step_den,
                             (unsigned long long)count, o->max_output_frames);
    mf_status status = mf_grid_options_check(&o->grid, err);
    return status == MF_OK ? mf_track_options_check(&o->track, err) : status;
}

/* The caller's options (the defaults for NULL), checked before any frame is read. */
static mf_status resolve_options(const mf_sequence_options *given, size_t input_count, mf_sequence_options *out,
                                 mf_error *err)
{
    if (given)
        *out = *given;
    else
        mf_sequence_options_default(out);
    if (out->format == MF_MESH_FORMAT_AUTO)
        out->format = MF_MESH_FORMAT_PLY;
    return mf_sequence_options_check(out, input_count, err);
}

/* The run stops: asked to by the caller. */
static mf_status stop_run(const run_state *run, mf_error *err)
{
    return mf__error_set(err, MF_ERROR_INTERRUPTED, "stopped after %zu of %zu input frames (%llu of %llu output "
                         "frames written)", run->inputs_done, run->input_count,
                         (unsigned long long)run->next_output, (unsigned long long)run->output_count);
}

static mf_status poll_cancel(const run_state *run, mf_error *err)
{
    if (run->options.cancel && run->options.cancel(run->options.cancel_user))
        return stop_run(run, err);
    return MF_OK;
}

/* Pass 1: every frame's bounds, checked to belong together (a frame in
 * other units is named), for the sequence's lattice; the caller's cancel is
 * polled between the frames. */
static int poll_cancel_between_frames(void *user, size_t done, size_t total)
{
    const run_state *run = user;
    if (done == total)
        return 0; /* the bounds are read: the next poll is the first frame's */
    return run->options.cancel && run->options.cancel(run->options.cancel_user);
}

static mf_status fit_grid(run_state *run, mf_error *err)
{
    mf_status status = mf_grid_fit_sequence(run->inputs, run->input_count, &run->options.grid,
                                            poll_cancel_between_frames, run, &run->grid, err);
    return status == MF_ERROR_INTERRUPTED ? stop_run(run, err) : status;
}

/* The free space of the file system the output folder is (or will be) on:
 * the folder's own, else its parent's. Returns 0 when it cannot be told. */
static int free_output_bytes(const char *output_dir, double *out_bytes)
{
    struct statvfs info;
    int known = statvfs(output_dir, &info) == 0;
    if (!known) {
        const char *slash = strrchr(output_dir, '/');
        size_t length = slash ? (size_t)(slash - output_dir) : 0;
        char *parent = malloc(length + 2);
        if (!parent)
            return 0;
        if (!slash)
            strcpy(parent, ".");
        else if (length == 0)
            strcpy(parent, "/");
        else
            snprintf(parent, length + 1, "%s", output_dir);
        known = statvfs(parent, &info) == 0;
        free(parent);
    }
    if (known)
        *out_bytes = (double)info.f_bavail * (double)info.f_frsize;
    return known;
}

/* Every planned output must fit on the output's file system: input 0 written
 * in the output format (each output keeps one input's vertices and
 * triangles) times the output count, against the space free to this user;
 * refused before the first write, with the figures. */
static mf_status check_disk_space(run_state *run, mf_error *err)
{
    mf_mesh *mesh = NULL;
    uint64_t frame_bytes = 0;
    mf_status status = mf_mesh_read(run->inputs[0], &mesh, NULL, err);
    if (status == MF_OK)
        status = mf__mesh_written_size(mesh, run->options.format, &frame_bytes, err);
    mf_mesh_free(mesh);
    double free_bytes = 0;
    if (status != MF_OK || !free_output_bytes(run->output_dir, &free_bytes))
        return status; /* unknown free space: the writes themselves will tell */
    double need = (double)frame_bytes * (double)run->output_count;
    if (need > free_bytes) {
        run->summary.failed_writing = 1;
        return mf__error_set(err, MF_ERROR_IO,
                             "%s: %llu output frames of about %.1f kB each (%s, measured on %s) need about %.1f "
                             "MiB, but its file system has %.1f MiB free",
                             run->output_dir, (unsigned long long)run->output_count, (double)frame_bytes / 1e3,
                             format_extension(run->options.format), run->inputs[0], need / 1048576.0,
                             free_bytes / 1048576.0);
    }
    return MF_OK;
}

static const char *output_path(run_state *run, const char *name)
{
    snprintf(run->path_buffer, run->path_size, "%s/%s", run->output_dir, name);
    return run->path_buffer;
}

static mf_status write_frame(run_state *run, uint64_t index, const mf_mesh *mesh, mf_error *err)
{
    char name[64];
    mf_sequence_frame_name(index, run->options.format, name, sizeof name);
    mf_mesh_write_options write_options = {run->options.format};
    mf_status status = mf_mesh_write(output_path(run, name), mesh, &write_options, err);
    if (status != MF_OK)
        run->summary.failed_writing = 1;
    return status;
}

/* The reference body moved to a frame's pose, in mesh coordinates. */
static void pose_reference(const run_state *run, const mf_pose *pose, double *out_points)
{
    const mf_reference_body *body = run->body;
    double rotation[MF_SEGMENT_COUNT][9], translation[MF_SEGMENT_COUNT][3];
    for (int s = 0; s < MF_SEGMENT_COUNT; s++)
        mf_pose_segment_transform(run->rest, pose, s, rotation[s], translation[s]);
    const long long count = (long long)body->point_count;
    /* Threads pay off on large reference bodies only. */
#pragma omp parallel for schedule(static) if (count > 16384)
    for (long long i = 0; i < count; i++) {
        const double voxel[3] = {body->points[3 * i], body->points[3 * i + 1], body->points[3 * i + 2]};
        double world[3], moved[3];
        mf_grid_voxel_to_world(&body->grid, voxel, world);
        int s = body->labels[i];
        mf_mat3_apply(rotation[s], world, moved);
        mf_v3_add(out_points + 3 * i, moved, translation[s]);
    }
}

/* Binds the current frame's vertices to the reference at its pose; it
 * becomes the previous frame of the next pair. */
static mf_status bind_current(run_state *run, const mf_pose *pose, mf_binding **out_binding, mf_error *err)
{
    const mf_reference_body *body = run->body;
    if (!run->posed_points) {
        size_t bytes;
        if (mf__mul_size(body->point_count, 3 * sizeof(double), &bytes) ||
            !(run->posed_points = malloc(bytes + 1)))
            return mf__error_set(err, MF_ERROR_NOMEM, "out of memory for %zu reference points", body->point_count);
    }
    pose_reference(run, pose, run->posed_points);
    mf_binding_options options;
    mf_binding_options_default(&options);
    options.blend_width = run->blend_width;
    return mf_binding_compute(run->current, run->posed_points, body->labels, body->point_count, &options,
                              out_binding, err);
}

/* Writes every output frame that lies in [t(pair_start), t(pair_start + 1)):
 * the input itself at its own time, mid-frames of the pair after it. With
 * no next frame (the last input) only an output exactly on it is written. */
static mf_status write_pair_outputs(run_state *run, size_t pair_start, const mf_pose *pose_a,
                                    const mf_pose *pose_b, mf_error *err)
{
    const mf_mesh *mesh = run->previous;
    while (run->next_output < run->output_count) {
        uint64_t input;
        double fraction;
        int is_input;
        mf_rate_locate(&run->options.rate, run->next_output, &input, &fraction, &is_input);
        if (input != pair_start)
            break;
        mf_status status = poll_cancel(run, err);
        if (status != MF_OK)
            return status;
        if (is_input) {
            double start = now_ms();
            status = write_frame(run, run->next_output, mesh, err);
            run->stage_ms[MF_STAGE_WRITE] += now_ms() - start;
        } else {
            assert(pose_b);
            if (!run->midframe) {
                status = mf_mesh_create(mesh->vertex_count, mesh->triangle_count, mesh->colors != NULL,
                                        &run->midframe, err);
                if (status != MF_OK)
                    return status;
                memcpy(run->midframe->triangles, mesh->triangles,
                       (size_t)mesh->triangle_count * 3 * sizeof(uint32_t));
                if (mesh->colors)
                    memcpy(run->midframe->colors, mesh->colors, (size_t)mesh->vertex_count * 3);
            }
            double start = now_ms();
            const mf_refinement *refinement = run->refinement;
            mf_interpolate_positions_refined(mesh, run->previous_binding, run->rest, run->pose_before, pose_a, pose_b,
                                             run->pose_after, fraction, &run->options.interpolate,
                                             refinement ? refinement->displacements : NULL,
                                             run->midframe->positions);
            if (refinement && refinement->target_colors && run->midframe->colors)
                mf_refine_blend_colors(mesh, refinement, fraction, run->midframe->colors);
            double written = now_ms();
            run->stage_ms[MF_STAGE_INTERPOLATE] += written - start;
            status = write_frame(run, run->next_output, run->midframe, err);
            run->stage_ms[MF_STAGE_WRITE] += now_ms() - written;
        }
        if (status != MF_OK)
            return status;
        run->next_output++;
        run->summary.output_count = run->next_output;
    }
    mf_mesh_free(run->midframe);
    run->midframe = NULL;
    return MF_OK;
}

/* Does the pair starting at input pair_start get a mid-frame? */
static int pair_has_midframes(const run_state *run, size_t pair_start)
{
    for (uint64_t k = run->next_output; k < run->output_count; k++) {
        uint64_t input;
        int is_input;
        mf_rate_locate(&run->options.rate, k, &input, NULL, &is_input);
        if (input != pair_start)
            return 0;
        if (!is_input)
            return 1;
    }
    return 0;
}

/* Chamfer distance between mesh t2 (indexed) and mesh t1 at the given positions. */
static mf_status endpoint_chamfer(const mf_mesh *mesh_t1, const float *positions, const mf_surface_index *index_t2,
                                  double *out, mf_error *err)
{
    mf_mesh moved = *mesh_t1;
    moved.positions = (float *)positions;
    moved.colors = NULL;
    mf_surface_index *index = NULL;
    mf_status status = mf_surface_index_build(&moved, &index, err);
    mf_surface_distance distance;
    if (status == MF_OK)
        status = mf_surface_compare_indexed(index, index_t2, NULL, &distance, err);
    mf_surface_index_free(index);
    *out = status == MF_OK ? distance.chamfer : NAN;
    return status;
}

/* Scores the pair's s = 1 mesh against t2, without and with the correction. */
static mf_status measure_endpoints(run_state *run, const float *moved, const mf_surface_index *index_t2,
                                   mf_error *err)
{
    const mf_mesh *mesh = run->previous;
    size_t count = 3 * (size_t)mesh->vertex_count;
    float *corrected = malloc((count + 1) * sizeof *corrected);
    if (!corrected)
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory measuring the end point");
    for (size_t i = 0; i < count; i++)
        corrected[i] = moved[i] + (run->refinement ? run->refinement->displacements[i] : 0.0f);
    mf_status status = endpoint_chamfer(mesh, moved, index_t2, &run->endpoint_before, err);
    if (status == MF_OK)
        status = endpoint_chamfer(mesh, corrected, index_t2, &run->endpoint_after, err);
    free(corrected);
    if (status == MF_OK) {
        run->endpoint_sum_before += run->endpoint_before;
        run->endpoint_sum_after += run->endpoint_after;
        run->endpoint_pairs++;
    }
    return status;
}

/* The pair (previous, current)'s endpoint correction and target colours:
 * mesh t1 moved to t2 by the tracked motion, matched against mesh t2.
 * Nothing to do without mid-frames or when neither is asked for. */
static mf_status refine_pair(run_state *run, size_t pair_start, const mf_pose *pose_a, const mf_pose *pose_b,
                             mf_error *err)
{
    mf_refinement_free(run->refinement);
    run->refinement = NULL;
    run->endpoint_before = run->endpoint_after = NAN;
    const mf_sequence_options *o = &run->options;
    const mf_mesh *mesh = run->previous;
    int displace = o->refine_mode == MF_REFINE_ON;
    int colors = o->color == MF_COLOR_BLEND && mesh->colors && run->current->colors;
    if ((!displace && !colors && !o->measure_endpoints) || !pair_has_midframes(run, pair_start))
        return MF_OK;
    double start = now_ms();
    size_t count = 3 * (size_t)mesh->vertex_count;
    float *moved = malloc((count + 1) * sizeof *moved);
    if (!moved)
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory refining %u vertices", mesh->vertex_count);
    mf_interpolate_positions(mesh, run->previous_binding, run->rest, run->pose_before, pose_a, pose_b, run->pose_after,
                             1.0, &run->options.interpolate, moved);
    mf_surface_index *index_t2 = NULL;
    mf_status status = mf_surface_index_build(run->current, &index_t2, err);
    if (status == MF_ERROR_INVALID) {
        /* No surface to match (every triangle degenerate): the articulated motion alone. */
        free(moved);
        run->stage_ms[MF_STAGE_REFINE] += now_ms() - start;
        return MF_OK;
    }
    if (status == MF_OK && (displace || colors)) {
        mf_refine_options refine = o->refine_options;
        refine.no_displacement = !displace;
        refine.no_colors = !colors;
        status = mf_refine_compute(mesh, moved, run->current, index_t2, run->grid.lattice.voxel_size, &refine,
                                   &run->refinement, err);
    }
    run->stage_ms[MF_STAGE_REFINE] += now_ms() - start;
    if (status == MF_OK && o->measure_endpoints)
        status = measure_endpoints(run, moved, index_t2, err);
    mf_surface_index_free(index_t2);
    free(moved);
    return status;
}

/* Frame 0: the reference body (from the labels or the rig, the files named
 * as in midframe track) and the tracker. */
static mf_status start_tracking(run_state *run, const mf_volume *volume, mf_error *err)
{
    mf_reference_source source = {volume,          run->incoming,          run->rest,
                                  run->labels,     run->label_count,       run->inputs[0],
                                  run->options.rig_name, run->options.labels_name};
    mf_status status = mf_reference_build(&source, &run->body, err);
    if (status != MF_OK)
        return status;
    run->summary.reference_points = run->body->point_count;
    return mf_tracker_create(run->body, &run->options.track, &run->tracker, err);
}

/* Reads, voxelizes and tracks frame i into run->incoming and its motion record. */
static mf_status track_input(run_state *run, size_t i, mf_error *err)
{
    const char *path = run->inputs[i];
    mf_volume *volume = NULL;
    mf_distance_field *field = NULL;
    mf_status status = poll_cancel(run, err);
    if (status != MF_OK)
        return status;
    double start = now_ms();
    status = mf_mesh_read(path, &run->incoming, NULL, err);
    double t1 = now_ms();
    run->stage_ms[MF_STAGE_READ] += t1 - start;
    if (status != MF_OK)
        return status;
    status = poll_cancel(run, err);
    mf_grid window;
    if (status == MF_OK)
        status = blame_file(mf_grid_window(&run->grid.lattice, run->incoming, &window, err), path, err);
    if (status == MF_OK)
        status = blame_file(mf_volume_build(run->incoming, &window, &run->options.voxelize, &volume, err), path,
                            err);
    double t2 = now_ms();
    run->stage_ms[MF_STAGE_VOXELIZE] += t2 - t1;
    if (status == MF_OK)
        status = poll_cancel(run, err);
    if (status == MF_OK)
        status = blame_file(mf_distance_build(volume, run->options.metric, &field, err), path, err);
    double t3 = now_ms();
    run->stage_ms[MF_STAGE_DISTANCE] += t3 - t2;
    if (status == MF_OK)
        status = poll_cancel(run, err);
    if (status == MF_OK && i == 0)
        status = start_tracking(run, volume, err);
    mf_motion_frame *record = &run->motion->frames[i];
    if (status == MF_OK)
        status = blame_file(mf_tracker_track_frame(run->tracker, volume, field, record, err), path, err);
    record->index = (int32_t)i;
    record->time = (double)i / run->options.fps_in;
    run->stage_ms[MF_STAGE_TRACK] += now_ms() - t3;
    mf_distance_free(field);
    mf_volume_free(volume);
    return status;
}

static mf_status report_progress(run_state *run, size_t inputs_done, mf_error *err)
{
    run->inputs_done = inputs_done;
    for (int s = 0; s < MF_STAGE_COUNT; s++)
        run->summary.stage_ms[s] += run->stage_ms[s];
    if (run->options.progress) {
        mf_sequence_progress progress;
        memset(&progress, 0, sizeof progress);
        progress.inputs_done = inputs_done;
        progress.input_count = run->input_count;
        progress.outputs_written = run->next_output;
        progress.output_count = run->output_count;
        progress.path = run->inputs[inputs_done - 1];
        progress.frame = &run->motion->frames[inputs_done - 1];
        memcpy(progress.stage_ms, run->stage_ms, sizeof progress.stage_ms);
        progress.endpoint_chamfer_before = run->endpoint_before;
        progress.endpoint_chamfer_after = run->endpoint_after;
        if (run->options.progress(run->options.progress_user, &progress))
            return stop_run(run, err);
    }
    memset(run->stage_ms, 0, sizeof run->stage_ms);
    return MF_OK;
}

/* A neighbour of a pair across a jump of the body by more than its size (a
 * frame moved far away, or back from one; the tracker follows it) would
 * throw the smooth path through the pair off: it is left out. */
static const mf_pose *smooth_neighbour(const run_state *run, const mf_pose *neighbour, const mf_pose *end)
{
    double d[3];
    mf_v3_sub(d, neighbour->translation, end->translation);
    return sqrt(mf_v3_dot(d, d)) > run->grid.body_size ? NULL : neighbour;
}

/* Writes the pending pair (previous, current) = inputs (pair_start,
 * pair_start + 1); the inputs tracked so far give its neighbouring poses. */
static mf_status write_pair(run_state *run, size_t pair_start, size_t tracked, mf_error *err)
{
    const mf_motion_frame *frames = run->motion->frames;
    const mf_pose *pose_a = &frames[pair_start].pose, *pose_b = &frames[pair_start + 1].pose;
    run->pose_before = pair_start > 0 ? smooth_neighbour(run, &frames[pair_start - 1].pose, pose_a) : NULL;
    run->pose_after = pair_start + 2 < tracked ? smooth_neighbour(run, &frames[pair_start + 2].pose, pose_b) : NULL;
    mf_status status = blame_file(refine_pair(run, pair_start, pose_a, pose_b, err), run->inputs[pair_start + 1], err);
    if (status == MF_OK)
        status = write_pair_outputs(run, pair_start, pose_a, pose_b, err);
    mf_mesh_free(run->previous);
    mf_binding_free(run->previous_binding);
    mf_refinement_free(run->refinement);
    run->previous = NULL;
    run->previous_binding = NULL;
    run->refinement = NULL;
    return status;
}

/* Makes the mesh in run->current (input i) the next pair's bound t1. */
static mf_status promote_current(run_state *run, size_t i, mf_error *err)
{
    double start = now_ms();
    mf_status status = bind_current(run, &run->motion->frames[i].pose, &run->previous_binding, err);
    run->stage_ms[MF_STAGE_BIND] += now_ms() - start;
    if (status != MF_OK)
        return blame_file(status, run->inputs[i], err);
    run->previous = run->current;
    run->current = NULL;
    return MF_OK;
}

/* After input i (pair (i - 1, i) pending, mesh i - 1 bound): every
 * checkpoint_every inputs, what the run carries that the input files cannot
 * give back. Not after input 0 (a resume there is a fresh start) nor the last. */
static mf_status maybe_checkpoint(run_state *run, size_t i, mf_error *err)
{
    int every = run->options.checkpoint_every;
    if (every == 0 || i == 0 || i + 1 >= run->input_count || (i + 1) % (size_t)every != 0)
        return MF_OK;
    mf__checkpoint checkpoint;
    memset(&checkpoint, 0, sizeof checkpoint);
    checkpoint.identity_hash = run->identity_hash;
    checkpoint.inputs_done = i + 1;
    checkpoint.next_output = run->next_output;
    checkpoint.endpoint_sum_before = run->endpoint_sum_before;
    checkpoint.endpoint_sum_after = run->endpoint_sum_after;
    checkpoint.endpoint_pairs = run->endpoint_pairs;
    mf_tracker_get_state(run->tracker, &checkpoint.tracker);
    checkpoint.frames = run->motion->frames;
    mf_status status = mf__checkpoint_write(run->output_dir, &checkpoint, err);
    if (status != MF_OK)
        run->summary.failed_writing = 1;
    return status;
}

/* Brings the run to the checkpoint's state: frame 0 gives the reference
 * body and the tracker again, the checkpoint the tracker's state and the
 * motion so far; inputs i - 1 (bound at its pose) and i are read again. */
static mf_status resume_frames(run_state *run, const mf__checkpoint *checkpoint, mf_error *err)
{
    mf_motion_frame frame0 = run->motion->frames[0];
    mf_status status = track_input(run, 0, err);
    mf_mesh_free(run->incoming);
    run->incoming = NULL;
    run->motion->frames[0] = frame0; /* as checkpointed */
    if (status == MF_OK)
        status = mf_tracker_set_state(run->tracker, &checkpoint->tracker, err);
    if (status != MF_OK)
        return status;
    size_t i = (size_t)checkpoint->inputs_done - 1;
    run->next_output = checkpoint->next_output;
    run->summary.output_count = run->next_output;
    run->endpoint_sum_before = checkpoint->endpoint_sum_before;
    run->endpoint_sum_after = checkpoint->endpoint_sum_after;
    run->endpoint_pairs = (size_t)checkpoint->endpoint_pairs;
    status = mf_mesh_read(run->inputs[i - 1], &run->current, NULL, err);
    if (status == MF_OK)
        status = promote_current(run, i - 1, err);
    if (status == MF_OK)
        status = mf_mesh_read(run->inputs[i], &run->current, NULL, err);
    run->inputs_done = i + 1;
    run->first_input = i + 1;
    run->summary.resumed_inputs = i + 1;
    memset(run->stage_ms, 0, sizeof run->stage_ms);
    return status;
}

static mf_status run_frames(run_state *run, mf_error *err)
{
    for (size_t i = run->first_input; i < run->input_count; i++) {
        mf_status status = track_input(run, i, err);
        if (status != MF_OK && status != MF_ERROR_INTERRUPTED && run->current) {
            /* Input i is unusable: the pending pair still gets its mid-frames
             * (without the pose after it), so every input before i is covered. */
            mf_error ignored;
            write_pair(run, i - 2, i, &ignored);
        }
        if (status == MF_OK && run->current) {
            /* Input i is the one after the pending pair (i - 2, i - 1). */
            status = write_pair(run, i - 2, i + 1, err);
            if (status == MF_OK)
                status = promote_current(run, i - 1, err);
        }
        if (status != MF_OK)
            return status;
        run->current = run->incoming;
        run->incoming = NULL;
        if (!run->previous && i + 1 < run->input_count)
            status = promote_current(run, i, err); /* input 0 */
        if (status == MF_OK && i + 1 < run->input_count)
            status = report_progress(run, i + 1, err); /* the last one once its outputs are written */
        if (status == MF_OK)
            status = maybe_checkpoint(run, i, err);
        if (status != MF_OK)
            return status;
    }
    size_t last = run->input_count - 1;
    mf_status status = MF_OK;
    if (run->previous) /* else a single input */
        status = write_pair(run, last - 1, run->input_count, err);
    run->previous = run->current;
    run->current = NULL;
    if (status == MF_OK) /* the last input's own output: no mid-frame, so no interpolation */
        status = write_pair_outputs(run, last, &run->motion->frames[last].pose, NULL, err);
    if (status == MF_OK)
        status = report_progress(run, run->input_count, err);
    return status;
}

/* A resume needs an interrupted run of the same inputs and options in the folder. */
static mf_status check_resumable(const run_state *run, mf_error *err)
{
    struct stat info;
    if (stat(run->output_dir, &info) != 0)
        return mf__error_set(err, MF_ERROR_INVALID, "%s: nothing to resume: the folder does not exist",
                             run->output_dir);
    mf__run_folder folder;
    mf_status status = mf__run_folder_inspect(run->output_dir, &folder, err);
    if (status != MF_OK)
        return status;
    if (folder.has_motion)
        return mf__error_set(err, MF_ERROR_INVALID, "%s: nothing to resume: the run there is complete (motion.json)",
                             run->output_dir);
    if (!folder.has_marker)
        return mf__error_set(err, MF_ERROR_INVALID, "%s: nothing to resume: no run marker (%s) there",
                             run->output_dir, MF__MARKER_FILE_NAME);
    return mf__run_marker_match(run->output_dir, run->identity, err);
}

/* Are output frames 0 .. count - 1 all there? */
static int frames_present(run_state *run, uint64_t count)
{
    struct stat info;
    for (uint64_t k = 0; k < count; k++) {
        char name[64];
        mf_sequence_frame_name(k, run->options.format, name, sizeof name);
        if (stat(output_path(run, name), &info) != 0 || !S_ISREG(info.st_mode))
            return 0;
    }
    return 1;
}

/* Before the first frame: the folder is made this run's. A fresh run drops
 * the earlier run's checkpoint, motion.json and rig preview, marks the folder,
 * writes the rig it uses (rig.json), then
 * removes every earlier frame: whenever it is killed, the folder holds one
 * run (an unfinished one has a marker and no motion.json). A resume with a
 * usable checkpoint keeps the frames before the checkpoint's next output.
 * Temporaries of writers that are gone go too. */
static mf_status prepare_folder(run_state *run, mf__checkpoint *checkpoint, int *out_resumed, mf_error *err)
{
    const char *dir = run->output_dir;
    *out_resumed = 0;
    memset(checkpoint, 0, sizeof *checkpoint);
    mf_status status = make_output_dir(dir, err);
    if (status == MF_OK && run->options.resume)
        status = mf__checkpoint_read(dir, run->identity_hash, run->motion, checkpoint, out_resumed, err);
    if (status == MF_OK && *out_resumed && !frames_present(run, checkpoint->next_output)) {
        *out_resumed = 0; /* a frame the checkpoint counts on is gone: start over */
        memset(checkpoint, 0, sizeof *checkpoint);
    }
    if (status == MF_OK && !*out_resumed)
        status = mf__run_folder_remove(dir, MF__CHECKPOINT_FILE_NAME, err);
    if (status == MF_OK && !*out_resumed)
        status = mf__run_folder_remove(dir, MOTION_FILE_NAME, err);
    if (status == MF_OK && !*out_resumed) /* an earlier automatic rig's preview */
        status = mf__run_folder_remove(dir, MF__RIG_PREVIEW_FILE_NAME, err);
    if (status == MF_OK)
        status = mf__run_marker_write(dir, run->identity, "running", err);
    if (status == MF_OK) /* after the marker: the folder is this run's */
        status = mf__run_folder_write_rig(dir, run->rest, &run->wrote_rig, err);
    if (status == MF_OK)
        status = mf__run_folder_clear(dir, checkpoint->next_output, run->options.format, err);
    return status;
}

/* motion.json (last: it marks a complete run), then the marker says so and
 * the checkpoint goes. The records carry no wall-clock times, so that the
 * output is a function of the inputs and options alone (a resumed run writes
 * the bytes of an uninterrupted one). */
static mf_status finish_folder(run_state *run, mf_error *err)
{
    for (size_t i = 0; i < run->motion->frame_count; i++)
        run->motion->frames[i].milliseconds = NAN;
    mf_status status = mf_motion_write(output_path(run, MOTION_FILE_NAME), run->motion, err);
    if (status == MF_OK)
        status = mf__run_folder_remove(run->output_dir, MF__CHECKPOINT_FILE_NAME, err);
    if (status == MF_OK)
        status = mf__run_marker_write(run->output_dir, run->identity, "complete", err);
    if (status != MF_OK)
        run->summary.failed_writing = 1;
    return status;
}

/* A run that failed or was stopped: the frames so far stay (all complete)
 * under a "stopped" marker; with none written the folder holds no run at
 * all (e.g. a rig refused at frame 0), so the marker, any checkpoint, the
 * rig.json it wrote and the rig preview go too and a plain rerun needs no
 * --force. */
static void stop_folder(const run_state *run)
{
    if (run->next_output == 0) {
        mf__run_folder_remove(run->output_dir, MF__CHECKPOINT_FILE_NAME, NULL);
        mf__run_folder_remove(run->output_dir, MF__MARKER_FILE_NAME, NULL);
        if (run->wrote_rig) /* never the rig file the run was given */
            mf__run_folder_remove(run->output_dir, MF__RIG_FILE_NAME, NULL);
        mf__run_folder_remove(run->output_dir, MF__RIG_PREVIEW_FILE_NAME, NULL);
    }
    else
        mf__run_marker_write(run->output_dir, run->identity, "stopped", NULL);
}

/* What comes before any frame is read: the options, the output folder's
 * check, the run's identity and, for a resume, the folder's run. */
static mf_status start_run(run_state *run, const mf_sequence_options *options, mf_error *err)
{
    if (run->input_count == 0)
        return mf__error_set(err, MF_ERROR_INVALID, "no input frames");
    mf_status status = resolve_options(options, run->input_count, &run->options, err);
    if (status != MF_OK)
        return status;
    run->output_count = mf_rate_output_count(&run->options.rate, run->input_count);
    run->path_size = strlen(run->output_dir) + 64;
    run->path_buffer = malloc(run->path_size);
    if (!run->path_buffer)
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory");
    status = mf_sequence_check_output(run->output_dir, run->inputs, run->input_count,
                                      run->options.force || run->options.resume, err);
    if (status != MF_OK) {
        run->summary.failed_writing = 1;
        return status;
    }
    status = mf__run_identity_build(run->inputs, run->input_count, run->rest, run->labels, run->label_count,
                                    &run->options, &run->identity, err);
    if (status != MF_OK)
        return status;
    run->identity_hash = mf__hash_bytes(run->identity, strlen(run->identity));
    return run->options.resume ? check_resumable(run, err) : MF_OK;
}

mf_status mf_sequence_run(const char *const *inputs, size_t input_count, const mf_rig *rest,
                          const uint8_t *labels, size_t label_count, const char *output_dir,
                          const mf_sequence_options *options, mf_sequence_summary *out_summary,
                          mf_error *err)
{
    assert(inputs && rest && output_dir);
    double start = now_ms();
    run_state run;
    memset(&run, 0, sizeof run);
    run.inputs = inputs;
    run.input_count = input_count;
    run.rest = rest;
    run.labels = labels;
    run.label_count = label_count;
    run.output_dir = output_dir;
    run.summary.input_count = input_count;
    run.endpoint_before = run.endpoint_after = NAN;
    mf_status status = start_run(&run, options, err);
    if (status == MF_OK)
        status = fit_grid(&run, err);
    if (status == MF_OK)
        status = check_disk_space(&run, err);
    if (status != MF_OK)
        goto cleanup;
    run.summary.grid = run.grid;
    run.blend_width = run.options.blend_voxels * run.grid.lattice.voxel_size;
    status = mf_motion_create(input_count, &run.motion, err);
    if (status != MF_OK)
        goto cleanup;
    run.motion->kind = MF_MOTION_TRACKED;
    run.motion->fps = run.options.fps_in;
    mf__checkpoint checkpoint;
    int resumed = 0;
    status = prepare_folder(&run, &checkpoint, &resumed, err);
    if (status != MF_OK) {
        run.summary.failed_writing = 1;
        goto cleanup;
    }
    if (resumed)
        status = resume_frames(&run, &checkpoint, err);
    if (status == MF_OK)
        status = run_frames(&run, err);
    if (status == MF_OK)
        status = finish_folder(&run, err);
    else
        stop_folder(&run);
cleanup:
    run.summary.total_ms = now_ms() - start;
    run.summary.endpoint_chamfer_before = run.endpoint_pairs ? run.endpoint_sum_before / (double)run.endpoint_pairs : NAN;
    run.summary.endpoint_chamfer_after = run.endpoint_pairs ? run.endpoint_sum_after / (double)run.endpoint_pairs : NAN;
    if (out_summary)
        *out_summary = run.summary;
    run_release(&run);
    return status;
}
