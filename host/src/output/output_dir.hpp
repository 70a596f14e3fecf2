// The --out folder: created if missing, refused if it already holds a previous run
// (unless overwriting), and never touched beyond drape's own files.
#pragma once

#include <filesystem>
#include <string>

namespace drape {

// True for the names drape writes into an output folder: frame_<digits>.ply|vtp|csv,
// stats.json, frames.pvd, preview.png, preview_<digits>.png, preview.mp4, checkpoint*,
// surface_<digits>.ply,
// and the NAME.tmp-<pid> temp files an interrupted atomic write leaves behind.
bool is_drape_output_name(const std::string& file_name);

// Deletes the NAME.tmp-<pid> files of atomic writes cut short (a killed run) in `dir`,
// before a resumed run writes there again; drape's finished files and the user's stay.
void remove_interrupted_writes(const std::filesystem::path& dir);

// Makes `path` ready for a run. Creates it (and parents) when missing. Throws
// drape::Error(BadInput) when it is not a directory, when it cannot be created or
// written into (with the reason), or when it already holds drape output and
// !overwrite. With overwrite, deletes drape's own files there first, so no stale frame
// of an earlier, longer run is left to mix with the new one; the user's other files
// are never touched.
void prepare_output_dir(const std::filesystem::path& path, bool overwrite);

}  // namespace drape
