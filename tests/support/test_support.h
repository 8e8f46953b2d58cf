/* Helpers for the cmocka test programs. Include after <cmocka.h>'s prerequisites.
 * The C tests test the library; the midframe program is tested by the scripts
 * in tests/cli/. */
#ifndef MF_TEST_SUPPORT_H
#define MF_TEST_SUPPORT_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "midframe_tools.h"

/* Creates a fresh, empty temporary directory for one test; returns its path
 * (static storage, valid until the next call). */
const char *mf_test_make_tmpdir(const char *tag);

/* Joins dir and name into a static buffer (valid until the next call, 4 slots rotate). */
const char *mf_test_join(const char *dir, const char *name);

/* Writes size bytes to path; fails the test on error. */
void mf_test_write_file(const char *path, const void *data, size_t size);
/* Writes a NUL-terminated string to path. */
void mf_test_write_text(const char *path, const char *text);

/* Copies a file byte for byte; fails the test on error. */
void mf_test_copy_file(const char *from, const char *to);

/* 1 when the two files exist and hold the same bytes, else 0. */
int mf_test_same_file(const char *a, const char *b);

/* 1 when the two folders hold the same names, and files of the same bytes
 * (sub-folders compared likewise), else 0. */
int mf_test_same_tree(const char *a, const char *b);

/* 1 when path is a regular file. */
int mf_test_is_file(const char *path);

/* Entries of a folder, "." and ".." not counted; fails the test if it cannot be read. */
size_t mf_test_count_entries(const char *dir);

/* The shared data folder: $MF_SHARED_DATA_DIR when set, else ../shared/data beside the checkout. */
const char *mf_test_shared_dir(void);

/* Path of a file under the shared data folder, or NULL when that file or folder is absent. */
const char *mf_test_shared(const char *relative);

/* A reader's refusal of a corrupted file (attempt number `round`): no mesh,
 * a parse, size or validity error, and a message that starts with the file's
 * name and says more. */
void mf_test_check_refusal(mf_status status, const mf_mesh *mesh, const mf_error *err, const char *name, int round);

/* An axis-aligned closed box: 8 vertices, 12 outward-facing triangles. Caller frees. */
mf_mesh *mf_test_make_box(const float min[3], const float max[3]);

/* The exit code CTest reads as "skipped" (SKIP_RETURN_CODE in CMakeLists.txt). */
#define MF_TEST_SKIP_CODE 77

/* Records one skipped test; when MF_REQUIRE_SHARED_DATA=1 (CI, which has the
 * shared data) fails it instead, naming what was missing. */
void mf_test_note_skip(const char *what);

/* Skips the current test unless cond holds (e.g. ../shared/data is there). */
#define MF_TEST_SKIP_UNLESS(cond)                                                                    \
    do {                                                                                            \
        if (!(cond)) {                                                                              \
            mf_test_note_skip(#cond);                                                               \
            skip();                                                                                 \
        }                                                                                           \
    } while (0)

/* The program's exit status from cmocka's count of failed tests: the failures
 * when there are any, else MF_TEST_SKIP_CODE when a test was skipped, else 0. */
int mf_test_exit_status(int failed);

/* Runs the program's cmocka group; its skips show in CTest as "Skipped". */
#define MF_TEST_RUN(tests) mf_test_exit_status(cmocka_run_group_tests(tests, NULL, NULL))

#endif
