/* Internal interface between the mesh file dispatcher (mesh_io.c) and the
 * format readers/writers (ply.c, obj.c, off.c); the text scanning they share
 * is io/scan.h. Not part of the public API. */
#ifndef MF_MESH_FORMATS_H
#define MF_MESH_FORMATS_H

#include <stdint.h>
#include <stdio.h>

#include "base/internal.h"

/* Readers parse size bytes at data (not NUL-terminated; never read past
 * data + size). name appears in error messages. On success *out_mesh is a new
 * mesh owned by the caller and *out_format the exact format found. */
mf_status mf__ply_read(const uint8_t *data, size_t size, const char *name, mf_mesh **out_mesh,
                       mf_mesh_format *out_format, mf_error *err);
mf_status mf__obj_read(const uint8_t *data, size_t size, const char *name, mf_mesh **out_mesh,
                       mf_error *err);
mf_status mf__off_read(const uint8_t *data, size_t size, const char *name, mf_mesh **out_mesh,
                       mf_error *err);

/* Writers emit the whole file to an open stream; name is used in messages.
 * Stream errors are detected by the caller's mf__atomic_commit. */
mf_status mf__ply_write(FILE *file, const mf_mesh *mesh, mf_mesh_format format, const char *name,
                        mf_error *err);
mf_status mf__obj_write(FILE *file, const mf_mesh *mesh, const char *name, mf_error *err);
mf_status mf__off_write(FILE *file, const mf_mesh *mesh, const char *name, mf_error *err);

/* The bytes mf_mesh_write would write for mesh in format (AUTO = binary PLY),
 * written to memory and counted (mesh_io.c); for the driver's disk-space check. */
mf_status mf__mesh_written_size(const mf_mesh *mesh, mf_mesh_format format, uint64_t *out_bytes, mf_error *err);

#endif
