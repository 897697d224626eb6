#pragma once
// Is there a display to open a window on? Asked before any highgui call: on a headless
// machine (a CI runner, a robot's computer over ssh) highgui would abort the program.

#include <cstdlib>

namespace otrack {

// True when an X11 or Wayland display is named in the environment.
inline bool has_display() {
  const char* x11 = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  return (x11 != nullptr && *x11 != '\0') || (wayland != nullptr && *wayland != '\0');
}

}  // namespace otrack
