/* Mesh file dispatch: format by extension, checked by content; atomic writes. */
#include <string.h>
#include <strings.h>

#include "internal.h"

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
