#pragma once
// The names a tool goes by on OpenIGTLink, as PLUS names them and its receivers expect:
//
//   StylusToTracker      TRANSFORM, the tool's pose in the tracker (camera) frame
//   StylusTipToTracker   TRANSFORM, the tip: the tool's rotation, the tip's position
//   Tracker              TDATA, one element per transform above, named as the transform
//
// PLUS drops a transform whose name is not <From>To<To> with one "To" followed by a capital
// (so "ToolToTracker" works, its first "To" being followed by 'o'), and an OpenIGTLink device
// or TDATA element name has at most 20 characters: a longer one would be cut on the wire and
// no longer match. So the names are checked once, when the sink is made, never cut.

#include <cctype>
#include <cstddef>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>

namespace otrack {

inline constexpr std::size_t kIgtlNameMax = 20;  // IGTL_HEADER_NAME_SIZE, the TDATA name field

struct IgtlNames {
  std::string tool;   // "StylusToTracker"
  std::string tip;    // "StylusTipToTracker"
  std::string tdata;  // "Tracker": the TDATA message's device name
};

// A tool file's name as a PLUS frame name: "sphere_pointer" -> "SpherePointer" (the parts
// between non-alphanumerics, capitalised and joined).
inline std::string igtl_frame_name(std::string_view tool_name) {
  std::string frame;
  bool start = true;
  for (const char c : tool_name) {
    const auto u = static_cast<unsigned char>(c);
    if (!std::isalnum(u)) {
      start = true;
      continue;
    }
    frame += start ? static_cast<char>(std::toupper(u)) : c;
    start = false;
  }
  return frame;
}

namespace detail {
// How many "To"s are followed by a capital or a digit: PLUS's count of <From>To<To> splits.
inline int igtl_to_count(std::string_view name) {
  int count = 0;
  for (std::size_t i = 0; i + 2 < name.size(); ++i)
    if (name[i] == 'T' && name[i + 1] == 'o' && !std::islower(static_cast<unsigned char>(name[i + 2]))) ++count;
  return count;
}

inline void check_igtl_frame(std::string_view frame, std::string_view what) {
  const auto fail = [&](std::string_view problem) {
    throw std::invalid_argument("OpenIGTLink: " + std::string(what) + " '" + std::string(frame) + "': " +
                                std::string(problem));
  };
  if (frame.empty()) fail("is empty");
  if (!std::isupper(static_cast<unsigned char>(frame.front())))
    fail("must start with a capital letter (PLUS reads <From>To<To> names so)");
  for (const char c : frame)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') fail("may hold only letters, digits and '_'");
  if (detail::igtl_to_count(frame) != 0) fail("must not contain \"To\" followed by a capital or digit");
}

inline void check_igtl_length(const std::string& name, std::string_view hint) {
  if (name.size() > kIgtlNameMax)
    throw std::invalid_argument("OpenIGTLink: the device name '" + name + "' has " + std::to_string(name.size()) +
                                " characters, more than the protocol's " + std::to_string(kIgtlNameMax) +
                                " (receivers would see it cut); " + std::string(hint));
}
}  // namespace detail

// The names for a tool frame and a reference frame; throws std::invalid_argument naming the
// name and the rule it breaks.
inline IgtlNames igtl_names(std::string_view tool_frame, std::string_view reference_frame = "Tracker",
                            bool with_tip = true) {
  detail::check_igtl_frame(tool_frame, "the tool's frame name");
  detail::check_igtl_frame(reference_frame, "the reference frame name");
  IgtlNames n;
  n.tool = std::string(tool_frame) + "To" + std::string(reference_frame);
  n.tip = std::string(tool_frame) + "TipTo" + std::string(reference_frame);
  n.tdata = std::string(reference_frame);
  const char* hint = "give the tool a shorter OpenIGTLink name (IgtlOptions::tool_frame, otrack-track --igtl-name)";
  for (const std::string* name : {&n.tool, &n.tip}) {
    if (name == &n.tip && !with_tip) continue;
    detail::check_igtl_length(*name, hint);
    if (detail::igtl_to_count(*name) != 1)
      throw std::invalid_argument("OpenIGTLink: '" + *name + "' does not split into <From>To<To> in one way");
  }
  return n;
}

}  // namespace otrack
