/* The output folder of `midframe run` (run_folder.c): which files are a
 * run's, the run marker, the checkpoint and the clearing of an earlier
 * run's files. Internal to the library; sequence.c is its one user. */
#ifndef MF_RUN_FOLDER_H
#define MF_RUN_FOLDER_H

#include <stddef.h>
#include <stdint.h>

#include "midframe.h"

#define MF__MOTION_FILE_NAME "motion.json"
#define MF__MARKER_FILE_NAME ".midframe-run.json"
#define MF__CHECKPOINT_FILE_NAME ".midframe-checkpoint"
#define MF__RIG_FILE_NAME "rig.json"          /* the rig the run used (midframe-rig/1) */
#define MF__RIG_PREVIEW_FILE_NAME "rig.png"   /* the automatic rig's preview (the CLI draws it) */

/* What an output folder holds, as far as runs go. */
typedef struct mf__run_folder {
    int has_marker;     /* .midframe-run.json is there and reads as one */
    int writer_alive;   /* the marker's writer runs now, on this host (not this process) */
    long writer_pid;
    char state[16];     /* the marker's: "running", "stopped" or "complete" */
    int has_motion;     /* motion.json: a complete run */
    uint64_t frames;    /* output frame files (any format) */
    char first_output[64]; /* the first output file met, for messages */
} mf__run_folder;

/* Examines output_dir (which exists and is a folder). */
mf_status mf__run_folder_inspect(const char *output_dir, mf__run_folder *out, mf_error *err);

/* The identity of a run, one line per item: the version, the rig and labels
 * (by content), every option that shapes the output, and each input by real
 * path, size and modification time. labels: NULL without labels.
 * out_text: owned by the caller (free()). */
mf_status mf__run_identity_build(const char *const *inputs, size_t input_count, const mf_rig *rest,
                                 const uint8_t *labels, size_t label_count, const mf_sequence_options *options,
                                 char **out_text, mf_error *err);

/* Writes output_dir's marker (atomically): identity, this process as its
 * writer, and state. */
mf_status mf__run_marker_write(const char *output_dir, const char *identity, const char *state, mf_error *err);

/* MF_ERROR_INVALID, naming what differs, unless output_dir's marker holds
 * identity. */
mf_status mf__run_marker_match(const char *output_dir, const char *identity, mf_error *err);

/* Removes the output frames whose index is keep_count or more, or that are
 * in another format than keep_format, and the temporaries of writers that
 * are gone (mf__temp_owner_gone). A live writer's temporary stays. */
mf_status mf__run_folder_clear(const char *output_dir, uint64_t keep_count, mf_mesh_format keep_format,
                               mf_error *err);

/* Writes rest to output_dir/rig.json (atomically), unless the file there
 * already reads as this rig (it may be the rig file the run was given, which
 * is then left as it is). *out_wrote: whether it was written. */
mf_status mf__run_folder_write_rig(const char *output_dir, const mf_rig *rest, int *out_wrote, mf_error *err);

/* Removes output_dir/name; a missing file is no error. */
mf_status mf__run_folder_remove(const char *output_dir, const char *name, mf_error *err);

/* The state a run continues from: after input inputs_done - 1 was tracked
 * and the outputs before next_output were written. */
typedef struct mf__checkpoint {
    uint64_t identity_hash;   /* of the run's identity text */
    uint64_t inputs_done;
    uint64_t next_output;
    double endpoint_sum_before, endpoint_sum_after;
    uint64_t endpoint_pairs;
    mf_tracker_state tracker;
    const mf_motion_frame *frames; /* inputs_done records (written; read into the caller's motion) */
} mf__checkpoint;

/* Writes output_dir's checkpoint (atomically, native byte order). */
mf_status mf__checkpoint_write(const char *output_dir, const mf__checkpoint *checkpoint, mf_error *err);

/* Reads output_dir's checkpoint into out (its records into motion, which has
 * room for them). *out_found: 0 when there is none, or it belongs to another
 * run (identity_hash) and so cannot be used. */
mf_status mf__checkpoint_read(const char *output_dir, uint64_t identity_hash, mf_motion *motion, mf__checkpoint *out,
                              int *out_found, mf_error *err);

#endif /* MF_RUN_FOLDER_H */
