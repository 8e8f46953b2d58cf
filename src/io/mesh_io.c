/* Mesh file dispatch: the format is chosen by the extension and checked by
 * the content (PLY and OFF carry a magic word, OBJ does not); writes go to a
 * temporary file that is renamed into place. */
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "io/mesh_formats.h"
#include "io/scan.h"

mf_mesh_format mf_mesh_format_from_path(const char *path)
{
    const char *dot = strrchr(path, '.');
    const char *slash = strrchr(path, '/');
    if (!dot || (slash && dot < slash))
        return MF_MESH_FORMAT_AUTO;
    if (strcasecmp(dot, ".ply") == 0)
        return MF_MESH_FORMAT_PLY;
    if (strcasecmp(dot, ".obj") == 0)
        return MF_MESH_FORMAT_OBJ;
    if (strcasecmp(dot, ".off") == 0)
        return MF_MESH_FORMAT_OFF;
    return MF_MESH_FORMAT_AUTO;
}

const char *mf_mesh_format_name(mf_mesh_format format)
{
    switch (format) {
    case MF_MESH_FORMAT_AUTO: return "auto";
    case MF_MESH_FORMAT_PLY: return "ply binary_little_endian";
    case MF_MESH_FORMAT_PLY_ASCII: return "ply ascii";
    case MF_MESH_FORMAT_PLY_BIG_ENDIAN: return "ply binary_big_endian";
    case MF_MESH_FORMAT_OBJ: return "obj";
    case MF_MESH_FORMAT_OFF: return "off";
    }
    return "unknown";
}

/* ---------------------------------------------------------------------
 * Dispatch
 * ------------------------------------------------------------------- */

static int starts_with_word(const uint8_t *data, size_t size, const char *word)
{
    size_t n = strlen(word);
    return size >= n && memcmp(data, word, n) == 0 && (size == n || mf__is_space(data[n]));
}

/* The format the content announces, or AUTO when it carries no magic word. */
static mf_mesh_format sniff_format(const uint8_t *data, size_t size)
{
    if (size >= 3 && memcmp(data, "ply", 3) == 0 && (size == 3 || data[3] == '\n' || data[3] == '\r'))
        return MF_MESH_FORMAT_PLY;
    size_t first = mf__skip_comment_lines(data, size);
    const uint8_t *p = data + first;
    size_t left = size - first;
    while (left && (*p == ' ' || *p == '\t')) {
        p++;
        left--;
    }
    if (starts_with_word(p, left, "OFF") || starts_with_word(p, left, "COFF"))
        return MF_MESH_FORMAT_OFF;
    return MF_MESH_FORMAT_AUTO;
}

/* Whether the first statement is one that only OBJ files start with. */
static int looks_like_obj(const uint8_t *data, size_t size)
{
    static const char *const statements[] = {"v", "vt", "vn", "vp", "f", "o", "g", "s", "mtllib", "usemtl"};
    size_t first = mf__skip_comment_lines(data, size);
    const uint8_t *p = data + first;
    size_t left = size - first;
    while (left && (*p == ' ' || *p == '\t')) {
        p++;
        left--;
    }
    for (size_t i = 0; i < sizeof statements / sizeof statements[0]; i++) {
        if (starts_with_word(p, left, statements[i]))
            return 1;
    }
    return 0;
}

static int is_ply_format(mf_mesh_format format)
{
    return format == MF_MESH_FORMAT_PLY || format == MF_MESH_FORMAT_PLY_ASCII ||
           format == MF_MESH_FORMAT_PLY_BIG_ENDIAN;
}

/* Reads with a format already decided (never AUTO). */
static mf_status read_as(const uint8_t *data, size_t size, mf_mesh_format format, const char *name,
                         mf_mesh **out_mesh, mf_mesh_format *out_format, mf_error *err)
{
    mf_mesh_format found = format;
    mf_status status;
    size_t bom = mf__utf8_bom_length(data, size); /* a text editor's mark before "ply", "OFF" or "v" */
    data += bom;
    size -= bom;
    if (is_ply_format(format))
        status = mf__ply_read(data, size, name, out_mesh, &found, err);
    else if (format == MF_MESH_FORMAT_OBJ)
        status = mf__obj_read(data, size, name, out_mesh, err);
    else if (format == MF_MESH_FORMAT_OFF)
        status = mf__off_read(data, size, name, out_mesh, err);
    else
        return mf__error_set(err, MF_ERROR_INVALID, "%s: unknown mesh format", name);
    if (status == MF_OK && out_format)
        *out_format = found;
    return status;
}

/* The format to read: the content's magic word wins over the hint (an
 * extension or the caller's choice); OBJ has none, so the hint decides. */
static mf_status choose_format(const uint8_t *data, size_t size, mf_mesh_format hint, const char *name,
                               mf_mesh_format *out, mf_error *err)
{
    size_t bom = mf__utf8_bom_length(data, size);
    mf_mesh_format sniffed = sniff_format(data + bom, size - bom);
    if (sniffed != MF_MESH_FORMAT_AUTO)
        *out = sniffed; /* any PLY encoding: the reader reports which one it found */
    else if (hint != MF_MESH_FORMAT_AUTO)
        *out = hint;
    else if (looks_like_obj(data + bom, size - bom))
        *out = MF_MESH_FORMAT_OBJ;
    else
        return mf__error_set(err, MF_ERROR_PARSE,
                             "%s: unknown mesh format (not PLY, OBJ or OFF content; use .ply, .obj or .off)",
                             name);
    return MF_OK;
}

mf_status mf_mesh_read_memory(const void *data, size_t size, mf_mesh_format format, const char *name,
                              mf_mesh **out_mesh, mf_mesh_format *out_format, mf_error *err)
{
    *out_mesh = NULL;
    if (!name)
        name = "(memory)";
    if (size == 0)
        return mf__error_set(err, MF_ERROR_PARSE, "%s: empty file", name);
    mf_mesh_format chosen = format;
    if (format == MF_MESH_FORMAT_AUTO) {
        mf_status status = choose_format(data, size, MF_MESH_FORMAT_AUTO, name, &chosen, err);
        if (status != MF_OK)
            return status;
    }
    return read_as(data, size, chosen, name, out_mesh, out_format, err);
}

mf_status mf_mesh_read(const char *path, mf_mesh **out_mesh, mf_mesh_format *out_format, mf_error *err)
{
    *out_mesh = NULL;
    char *data = NULL;
    size_t size = 0;
    mf_status status = mf__file_read_all(path, &data, &size, err);
    if (status != MF_OK)
        return status;
    mf_mesh_format chosen = MF_MESH_FORMAT_AUTO;
    if (size == 0)
        status = mf__error_set(err, MF_ERROR_PARSE, "%s: empty file", path);
    else
        status = choose_format((const uint8_t *)data, size, mf_mesh_format_from_path(path), path, &chosen, err);
    if (status == MF_OK)
        status = read_as((const uint8_t *)data, size, chosen, path, out_mesh, out_format, err);
    free(data);
    return status;
}

/* Writers index the arrays blindly, so a broken mesh is refused up front. */
static mf_status check_mesh(const mf_mesh *mesh, const char *path, mf_error *err)
{
    if (mesh->vertex_count && !mesh->positions)
        return mf__error_set(err, MF_ERROR_INVALID, "%s: mesh has vertices but no positions", path);
    if (mesh->triangle_count && !mesh->triangles)
        return mf__error_set(err, MF_ERROR_INVALID, "%s: mesh has triangles but no index array", path);
    const size_t n = (size_t)mesh->triangle_count * 3;
    for (size_t i = 0; i < n; i++) {
        if (mesh->triangles[i] >= mesh->vertex_count)
            return mf__error_set(err, MF_ERROR_INVALID,
                                 "%s: triangle %zu has index %u but the mesh has %u vertices", path, i / 3,
                                 mesh->triangles[i], mesh->vertex_count);
    }
    return MF_OK;
}

void mf_mesh_write_options_default(mf_mesh_write_options *out_options)
{
    memset(out_options, 0, sizeof *out_options);
    out_options->format = MF_MESH_FORMAT_AUTO;
}

/* The one writer switch (format is never AUTO). */
static mf_status write_as(FILE *file, const mf_mesh *mesh, mf_mesh_format format, const char *name, mf_error *err)
{
    if (is_ply_format(format))
        return mf__ply_write(file, mesh, format, name, err);
    if (format == MF_MESH_FORMAT_OBJ)
        return mf__obj_write(file, mesh, name, err);
    return mf__off_write(file, mesh, name, err);
}

mf_status mf__mesh_written_size(const mf_mesh *mesh, mf_mesh_format format, uint64_t *out_bytes, mf_error *err)
{
    *out_bytes = 0;
    const char *name = "(size of an output frame)";
    mf_status status = check_mesh(mesh, name, err);
    if (status != MF_OK)
        return status;
    char *buffer = NULL;
    size_t size = 0;
    FILE *file = open_memstream(&buffer, &size);
    if (!file)
        return mf__error_set(err, MF_ERROR_NOMEM, "out of memory measuring an output frame");
    status = write_as(file, mesh, format == MF_MESH_FORMAT_AUTO ? MF_MESH_FORMAT_PLY : format, name, err);
    if (fclose(file) != 0 && status == MF_OK)
        status = mf__error_set(err, MF_ERROR_NOMEM, "out of memory measuring an output frame");
    if (status == MF_OK)
        *out_bytes = size;
    free(buffer);
    return status;
}

mf_status mf_mesh_write(const char *path, const mf_mesh *mesh, const mf_mesh_write_options *options,
                        mf_error *err)
{
    mf_mesh_format format = options ? options->format : MF_MESH_FORMAT_AUTO;
    if (format == MF_MESH_FORMAT_AUTO)
        format = mf_mesh_format_from_path(path);
    if (format == MF_MESH_FORMAT_AUTO)
        return mf__error_set(err, MF_ERROR_INVALID,
                             "%s: cannot tell the mesh format from the extension (use .ply, .obj or .off)", path);
    mf_status status = check_mesh(mesh, path, err);
    if (status != MF_OK)
        return status;
    mf__atomic_file af;
    status = mf__atomic_open(&af, path, err);
    if (status != MF_OK)
        return status;
    status = write_as(af.file, mesh, format, path, err);
    if (status != MF_OK) {
        mf__atomic_abort(&af);
        return status;
    }
    return mf__atomic_commit(&af, err);
}
