// png.hpp: 8-bit RGB/RGBA PNG images through libpng: an atomic writer for rendered previews and a reader
// (for tests and golden images) that expands palette, grey and 16-bit images to 8-bit channels.
#pragma once

#include <string>
#include <vector>

namespace skirt::io {

struct PngImage {
  int width = 0, height = 0;
  int channels = 0;                   // 1 grey, 2 grey+alpha, 3 RGB, 4 RGBA
  std::vector<unsigned char> pixels;  // height rows of width*channels bytes, top row first
};

// `pixels` holds height*width*channels bytes, rows top first. channels must be 3 or 4; throws
// kInvalidArgument/kInvalidSize for bad arguments and kIo when the file cannot be written.
void write_png(const std::string& path, int width, int height, int channels, const std::vector<unsigned char>& pixels);

// Throws kIo if unreadable and kFormat for a damaged or non-PNG file.
PngImage read_png(const std::string& path);
// The same from the file's bytes in memory; `where` names it in errors.
PngImage decode_png(const unsigned char* bytes, size_t n, const std::string& where);

}  // namespace skirt::io
