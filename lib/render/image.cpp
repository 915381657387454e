// image.cpp: RGBA image construction, grid/side-by-side composition and PNG saving.
#include "render/image.hpp"

#include <algorithm>
#include <cstring>

#include "base/error.hpp"
#include "io/png.hpp"

namespace skirt::render {

namespace {

void check_image(const char* who, const Image& im, size_t index) {
  require(im.width >= 0 && im.height >= 0 &&
              im.rgba.size() == 4 * static_cast<size_t>(im.width) * static_cast<size_t>(im.height),
          ErrorCode::kInvalidArgument,
          std::string(who) + ": image " + std::to_string(index) + " is " + std::to_string(im.width) + "x" +
              std::to_string(im.height) + " but holds " + std::to_string(im.rgba.size()) + " bytes");
}

}  // namespace

Image::Image(int w, int h, std::array<unsigned char, 4> fill) : width(w), height(h) {
  require(w >= 0 && h >= 0, ErrorCode::kInvalidArgument, "Image: negative size");
  rgba.resize(4 * static_cast<size_t>(w) * static_cast<size_t>(h));
  for (size_t i = 0; i < rgba.size(); i += 4) std::memcpy(&rgba[i], fill.data(), 4);
}

Image grid(const std::vector<Image>& images, int columns, int gap, Rgba fill) {
  require(!images.empty(), ErrorCode::kInvalidArgument, "grid: no images");
  require(columns >= 1, ErrorCode::kInvalidArgument, "grid: columns must be at least 1");
  require(gap >= 0, ErrorCode::kInvalidArgument, "grid: gap must not be negative");
  int cw = 0, ch = 0;
  for (size_t i = 0; i < images.size(); ++i) {
    check_image("grid", images[i], i);
    cw = std::max(cw, images[i].width);
    ch = std::max(ch, images[i].height);
  }
  const int n = static_cast<int>(images.size());
  const int cols = std::min(columns, n), rows = (n + cols - 1) / cols;
  Image out(cols * cw + (cols - 1) * gap, rows * ch + (rows - 1) * gap, fill);
  for (int i = 0; i < n; ++i) {
    const Image& im = images[i];
    if (im.width == 0 || im.height == 0) continue;
    const int x0 = (i % cols) * (cw + gap) + (cw - im.width) / 2;
    const int y0 = (i / cols) * (ch + gap) + (ch - im.height) / 2;
    for (int y = 0; y < im.height; ++y) std::memcpy(out.pixel(x0, y0 + y), im.pixel(0, y), 4 * size_t(im.width));
  }
  return out;
}

Image side_by_side(const std::vector<Image>& images, int gap, Rgba fill) {
  return grid(images, static_cast<int>(std::max<size_t>(1, images.size())), gap, fill);
}

void save_png(const std::string& path, const Image& image) {
  check_image("save_png", image, 0);
  require(image.width > 0 && image.height > 0, ErrorCode::kInvalidArgument, "save_png: " + path + ": empty image");
  io::write_png(path, image.width, image.height, 4, image.rgba);
}

}  // namespace skirt::render
