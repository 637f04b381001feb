// The C interface of the image module (relief_image_oiio.so): the formats
// that relief::stimuli does not decode itself (EXR, TIFF, JPEG, GIF, HDR,
// ...), through OpenImageIO, in a library of its own that is loaded with
// dlopen only when such a file is met (internal/image_module.h), so that no
// other command pays for loading OpenImageIO.
//
// Plain C types only, so that the module and the library need not agree on
// a C++ ABI. Every function that can fail writes a one-line message (no
// file name in it; the caller adds that) into `error` (NUL-terminated,
// truncated to `error_size`) and returns 0 or NULL.
#ifndef RELIEF_STIMULI_INTERNAL_IMAGE_MODULE_ABI_H_
#define RELIEF_STIMULI_INTERNAL_IMAGE_MODULE_ABI_H_

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/// Bumped on every change to this file; the library refuses a module of
/// another version.
#define RELIEF_IMAGE_MODULE_ABI_VERSION 2

/// Sample types: what a file stores (header.sample) and what a buffer
/// holds. 0 in a header means a type Relief does not read (its name is in
/// header.sample_name).
enum relief_image_sample {
  RELIEF_IMAGE_SAMPLE_UNSUPPORTED = 0,
  RELIEF_IMAGE_SAMPLE_U8 = 1,
  RELIEF_IMAGE_SAMPLE_U16 = 2,
  RELIEF_IMAGE_SAMPLE_F32 = 3, /* half, float and double files */
  RELIEF_IMAGE_SAMPLE_F16 = 4  /* for writing only: the file stores half */
};

/// What an opened file declares (its first subimage), before any pixel is
/// decoded.
typedef struct relief_image_header {
  int32_t width;
  int32_t height;
  int32_t depth; /* > 1 for volume images */
  int32_t channels;
  int32_t alpha_channel; /* as the reader says; may be -1 or out of range */
  int32_t sample;        /* relief_image_sample */
  char format[32];       /* the reader's name, e.g. "openexr" */
  char sample_name[32];  /* the stored type, e.g. "half", "int16" */
} relief_image_header;

/// RELIEF_IMAGE_MODULE_ABI_VERSION of the module.
typedef int (*relief_image_abi_fn)(void);
#define RELIEF_IMAGE_ABI_SYMBOL "relief_image_abi"

/// Opens `path` and reads its header, with the reader named `format` (e.g.
/// "targa"; NULL or "": the reader its first bytes say, else its
/// extension's). Returns a reader handle, or NULL.
typedef void* (*relief_image_open_fn)(const char* path, const char* format,
                                      relief_image_header* header, char* error,
                                      size_t error_size);
#define RELIEF_IMAGE_OPEN_SYMBOL "relief_image_open"

/// Decodes the whole first subimage into `pixels` (width x height x
/// channels samples of type `sample`, interleaved, rows top to bottom;
/// `size` bytes, which must be exactly that). Stored values: no
/// premultiplication by alpha, no colour conversion. Returns 1 or 0.
typedef int (*relief_image_read_fn)(void* reader, int sample, void* pixels,
                                    size_t size, char* error,
                                    size_t error_size);
#define RELIEF_IMAGE_READ_SYMBOL "relief_image_read"

/// Closes a reader (NULL is ignored).
typedef void (*relief_image_close_fn)(void* reader);
#define RELIEF_IMAGE_CLOSE_SYMBOL "relief_image_close"

/// The name of the writer for files named like `path` (by its extension),
/// e.g. "openexr", "tiff", "jpeg" into `format`. Returns 1, or 0 when no
/// writer handles that extension.
typedef int (*relief_image_writer_fn)(const char* path, char* format,
                                      size_t format_size, char* error,
                                      size_t error_size);
#define RELIEF_IMAGE_WRITER_SYMBOL "relief_image_writer"

/// Writes `pixels` (width x height x channels samples of `data_sample`,
/// interleaved) to `path` with the writer named `format`, storing
/// `file_sample` (F16 stores half from F32 data). The path's own extension
/// does not matter (temporary names). Returns 1 or 0; a failure may leave a
/// partial file at `path`, which the caller removes.
typedef int (*relief_image_write_fn)(const char* path, const char* format,
                                     int width, int height, int channels,
                                     int file_sample, int data_sample,
                                     const void* pixels, char* error,
                                     size_t error_size);
#define RELIEF_IMAGE_WRITE_SYMBOL "relief_image_write"

#ifdef __cplusplus
}
#endif

#endif  // RELIEF_STIMULI_INTERNAL_IMAGE_MODULE_ABI_H_
