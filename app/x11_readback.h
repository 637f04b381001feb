// What the X server shows in a window: the photodiode of relief run's
// tests reads it after every swap (the GL front buffer is not the X
// server's picture under Mesa's software rasterizer on Xvfb: it kept the
// first frame there). Xlib stays inside x11_readback.cc (its macros clash
// with relief::Status).
#ifndef RELIEF_APP_X11_READBACK_H_
#define RELIEF_APP_X11_READBACK_H_

#include <cstdint>
#include <vector>

struct GLFWwindow;

namespace relief::app {

/// The window's `width` x `height` pixels from the top-left, as 8-bit RGB
/// rows from the top, read from the X server (a round trip: every request
/// sent before, such as the swap's image, is done). False where the window
/// is not an X11 window (Wayland) or the read fails.
bool ReadWindowFromX11(GLFWwindow* window, int width, int height,
                       std::vector<uint8_t>* rgb);

}  // namespace relief::app

#endif  // RELIEF_APP_X11_READBACK_H_
