#pragma once
// Tool files: YAML (formats.md), read with yaml-cpp into an otrack::Tool.
//
// Two kinds of markers: a set of spheres (radius, HSV colour, centres) or ArUco markers (one
// as a map, several as a list with T_tool_marker each); and an edge model (`model:`, for
// edge tracking: a mesh file read with assimp, io/mesh_file.hpp, or vertices and faces
// inline), with the markers or instead of them (MarkerKind::none). All lengths in mm, in
// the tool frame.
// Everything is checked on load, so that a tracker never starts with a tool that cannot
// work (an id its dictionary lacks, an HSV range OpenCV would clamp, two spheres in one
// place, one marker listed twice, a typo in a key, a "tip:" without a value): each problem
// is a FileError naming the file, the 1-based line and the key, e.g.
// "pointer.yaml:5: key 'markers.radius': must be > 0, got -10" (formats.md, "What a loader
// refuses"). Nothing but FileError escapes, whatever the bytes.

#include <filesystem>
#include <string>
#include <string_view>

#include <otrack/core/config.hpp>
#include <otrack/core/tool.hpp>
#include <otrack/io/errors.hpp>

namespace otrack {

// Parses a tool from YAML text (e.g. a default compiled into a program); errors name
// `name_for_errors` as the file, and a mesh file is found from the current folder. Throws
// FileError.
OTRACK_INLINE Tool parse_tool(std::string_view yaml_text, std::string_view name_for_errors);

// Reads a tool file; a mesh file it names is found from the tool file's folder. Throws
// FileError.
OTRACK_INLINE Tool load_tool(const std::filesystem::path& path);

// A tool as formats.md's YAML (the single-marker ArUco form when there is one marker at
// the tool origin, the list form otherwise; an edge model as its mesh file's name, or
// inline); parse_tool reads it back exactly (a mesh file found again from where the
// written file is read).
OTRACK_INLINE std::string format_tool(const Tool& tool);

// Writes a tool file. Throws FileError.
OTRACK_INLINE void save_tool(const std::filesystem::path& path, const Tool& tool);

}  // namespace otrack

#if OTRACK_HEADER_DEFINITIONS
#include <otrack/io/detail/tool_yaml_impl.hpp>
#endif
