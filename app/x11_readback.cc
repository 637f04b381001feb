#include "x11_readback.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <X11/Xlib.h>
#include <X11/Xutil.h>

// GLFW's X11 native access, as <GLFW/glfw3native.h> declares it (that
// header also wants the XRandR headers, which nothing here needs).
extern "C" {
Display* glfwGetX11Display(void);
::Window glfwGetX11Window(GLFWwindow* window);
}

namespace relief::app {

namespace {

// The shift that brings a colour mask's lowest bit to bit 0.
int Shift(unsigned long mask) {
  int shift = 0;
  while (mask != 0 && (mask & 1) == 0) {
    mask >>= 1;
    ++shift;
  }
  return shift;
}

}  // namespace

bool ReadWindowFromX11(GLFWwindow* window, int width, int height,
                       std::vector<uint8_t>* rgb) {
  Display* display = glfwGetX11Display();
  const ::Window x_window = glfwGetX11Window(window);
  if (display == nullptr || x_window == 0 || width <= 0 || height <= 0) {
    return false;
  }
  XImage* image = XGetImage(display, x_window, 0, 0, unsigned(width),
                            unsigned(height), AllPlanes, ZPixmap);
  if (image == nullptr) return false;
  const int rs = Shift(image->red_mask), gs = Shift(image->green_mask),
            bs = Shift(image->blue_mask);
  rgb->resize(size_t(width) * size_t(height) * 3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const unsigned long p = XGetPixel(image, x, y);
      uint8_t* out = &(*rgb)[(size_t(y) * size_t(width) + size_t(x)) * 3];
      out[0] = uint8_t((p & image->red_mask) >> rs);
      out[1] = uint8_t((p & image->green_mask) >> gs);
      out[2] = uint8_t((p & image->blue_mask) >> bs);
    }
  }
  XDestroyImage(image);
  return true;
}

}  // namespace relief::app
