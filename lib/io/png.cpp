// png.cpp: libpng encode/decode in memory. libpng reports errors by longjmp, so each libpng session runs
// in a function whose only locals with destructors live in the caller; messages are copied out and
// rethrown as skirt::Error after the jump.
#include "io/png.hpp"

#include <png.h>

#include <csetjmp>
#include <cstring>

#include "base/error.hpp"
#include "base/fsutil.hpp"

namespace skirt::io {
namespace {

struct PngContext {
  char message[256] = "";
  // Writing: output bytes. Reading: the input and a cursor.
  std::vector<unsigned char>* out = nullptr;
  const unsigned char* in = nullptr;
  size_t in_size = 0, in_pos = 0;
};

void on_error(png_structp png, png_const_charp msg) {
  auto* ctx = static_cast<PngContext*>(png_get_error_ptr(png));
  std::strncpy(ctx->message, msg ? msg : "libpng error", sizeof ctx->message - 1);
  png_longjmp(png, 1);
}
void on_warning(png_structp, png_const_charp) {}

void on_write(png_structp png, png_bytep data, png_size_t n) {
  auto* ctx = static_cast<PngContext*>(png_get_io_ptr(png));
  ctx->out->insert(ctx->out->end(), data, data + n);
}
void on_flush(png_structp) {}

void on_read(png_structp png, png_bytep data, png_size_t n) {
  auto* ctx = static_cast<PngContext*>(png_get_io_ptr(png));
  if (n > ctx->in_size - ctx->in_pos) png_error(png, "file ends early (truncated)");
  std::memcpy(data, ctx->in + ctx->in_pos, n);
  ctx->in_pos += n;
}

// Returns false with ctx.message set when libpng failed. `rows` must outlive the call.
bool encode(PngContext& ctx, int w, int h, int channels, std::vector<png_bytep>& rows) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &ctx, on_error, on_warning);
  if (!png) return false;
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_set_write_fn(png, &ctx, on_write, on_flush);
  png_set_IHDR(png, info, w, h, 8, channels == 4 ? PNG_COLOR_TYPE_RGBA : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_rows(png, info, rows.data());
  png_write_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

bool decode(PngContext& ctx, PngImage& img) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &ctx, on_error, on_warning);
  if (!png) return false;
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_set_read_fn(png, &ctx, on_read);
  png_read_png(png, info, PNG_TRANSFORM_STRIP_16 | PNG_TRANSFORM_PACKING | PNG_TRANSFORM_EXPAND, nullptr);
  img.width = static_cast<int>(png_get_image_width(png, info));
  img.height = static_cast<int>(png_get_image_height(png, info));
  img.channels = png_get_channels(png, info);
  const size_t stride = png_get_rowbytes(png, info);
  png_bytepp rows = png_get_rows(png, info);
  img.pixels.resize(stride * img.height);
  for (int y = 0; y < img.height; ++y) std::memcpy(img.pixels.data() + y * stride, rows[y], stride);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

}  // namespace

void write_png(const std::string& path, int width, int height, int channels, const std::vector<unsigned char>& pixels) {
  if (width <= 0 || height <= 0 || (channels != 3 && channels != 4)) {
    fail(ErrorCode::kInvalidArgument, "write_png " + path + ": need width, height > 0 and 3 or 4 channels (got " +
                                          std::to_string(width) + "x" + std::to_string(height) + "x" +
                                          std::to_string(channels) + ")");
  }
  const size_t stride = static_cast<size_t>(width) * channels;
  if (pixels.size() != stride * height) {
    fail(ErrorCode::kInvalidSize, "write_png " + path + ": " + std::to_string(pixels.size()) + " bytes, " +
                                      std::to_string(width) + "x" + std::to_string(height) + "x" +
                                      std::to_string(channels) + " needs " + std::to_string(stride * height));
  }
  std::vector<png_bytep> rows(height);
  for (int y = 0; y < height; ++y) rows[y] = const_cast<png_bytep>(pixels.data() + y * stride);
  std::vector<unsigned char> out;
  PngContext ctx;
  ctx.out = &out;
  if (!encode(ctx, width, height, channels, rows)) {
    fail(ErrorCode::kInternal, "write_png " + path + ": libpng failed: " + ctx.message);
  }
  write_file_atomic(path, out.data(), out.size());
}

PngImage read_png(const std::string& path) {
  const std::vector<unsigned char> bytes = read_file(path);
  return decode_png(bytes.data(), bytes.size(), path);
}

PngImage decode_png(const unsigned char* bytes, size_t n, const std::string& path) {
  if (n < 8 || png_sig_cmp(bytes, 0, 8) != 0) {
    fail(ErrorCode::kFormat, path + ": not a PNG file (bad signature)");
  }
  PngContext ctx;
  ctx.in = bytes;
  ctx.in_size = n;
  PngImage img;
  if (!decode(ctx, img)) fail(ErrorCode::kFormat, path + ": " + ctx.message);
  return img;
}

}  // namespace skirt::io
