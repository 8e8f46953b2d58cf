/* libFuzzer target: the midframe-joints/1 and midframe-motion/1 reader
 * (src/rig.c, mf_motion_read_memory). An accepted motion has a positive fps,
 * at least one frame, finite joints, times and translations, and rotations of unit
 * length to the reader's tolerance.
 * Seed corpus: tests/corpus/motion/. Run with `make fuzz` (scripts/fuzz.sh). */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "fuzz_json.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    mf_motion *motion = NULL;
    mf_error err;
    memset(&err, 0, sizeof err);
    mf_status status = mf_motion_read_memory(data, size, "fuzz", &motion, &err);
    if (status != MF_OK) {
        fuzz_check_failure(status, &err);
        fuzz_require(motion == NULL, "no motion on failure");
        return 0;
    }
    fuzz_require(motion->fps > 0 && isfinite(motion->fps), "positive fps");
    fuzz_require(motion->frame_count >= 1 && motion->frames != NULL, "at least one frame");
    for (size_t i = 0; i < motion->frame_count; i++) {
        const mf_motion_frame *frame = &motion->frames[i];
        fuzz_check_rig(&frame->posed);
        fuzz_require(isfinite(frame->time), "finite time");
        for (int a = 0; a < 3; a++)
            fuzz_require(isfinite(frame->pose.translation[a]), "finite translation");
        for (int s = 0; s < MF_SEGMENT_COUNT; s++) {
            const double *q = frame->pose.rotations[s];
            double norm = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
            fuzz_require(fabs(norm - 1) <= 1e-3, "unit rotations");
        }
    }
    mf_motion_free(motion);
    return 0;
}
