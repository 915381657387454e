// image.hpp: the renderer's 8-bit RGBA image, layout helpers for report pages (images side by side,
// or a caption-free grid such as frames x {prediction, ground truth}), and PNG output.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace skirt::render {

struct Image {
  int width = 0, height = 0;
  std::vector<unsigned char> rgba;  // height rows of width RGBA pixels, top row first

  Image() = default;
  // A width x height image filled with one colour.
  Image(int w, int h, std::array<unsigned char, 4> fill = {0, 0, 0, 255});

  unsigned char* pixel(int x, int y) { return &rgba[4 * (static_cast<size_t>(y) * width + x)]; }
  const unsigned char* pixel(int x, int y) const { return &rgba[4 * (static_cast<size_t>(y) * width + x)]; }
};

using Rgba = std::array<unsigned char, 4>;

// Images laid out in rows of `columns` cells, row-major, `gap` pixels of `fill` between cells (none
// around the edge). Every cell is as large as the largest image; each image is centred in its cell
// (an empty image leaves its cell blank). Throws kInvalidArgument for columns < 1, a negative gap, an
// empty list, or an image whose rgba size does not match its width and height.
Image grid(const std::vector<Image>& images, int columns, int gap, Rgba fill = {255, 255, 255, 255});

// One row: grid(images, images.size(), gap, fill).
Image side_by_side(const std::vector<Image>& images, int gap, Rgba fill = {255, 255, 255, 255});

// Writes an RGBA PNG through io::write_png (atomically). Throws kInvalidArgument for an empty or
// inconsistent image and kIo when the file cannot be written.
void save_png(const std::string& path, const Image& image);

}  // namespace skirt::render
